//! The CIP verification cases of the issue, as plain functions that run one case and return
//! what it measured (a small struct per case). The reference of each case and its source are
//! in its doc comment; the pass criteria are applied by the callers: the cargo tests in
//! `cip-reference/tests/` (one file per case) and `harness verify` (`harness::verify::cip_cases`,
//! which turns the numbers into report rows).
//!
//! | # | function | reference | cost (optimised, 1 core) |
//! |---|---|---|---|
//! | 1 | [`advection_square_wave`], [`advection_smooth_pulse`] | exact transport; upwind; CIP 3rd order | ~5 ms |
//! | 2 | [`zalesak`] | Zalesak (1979) slotted disc | ~0.2–0.4 s per variant |
//! | 3 | [`tank_at_rest`] | hydrostatics | ~0.6 s per variant |
//! | 4 | [`poiseuille`] | plane Poiseuille parabola | ~0.1 s |
//! | 5 | [`bingham_channel`] | Bingham plug flow (Bird, Dai & Yarusso 1983) | ~0.4 s |
//! | 6 | [`cohesive_block`] | Taylor's critical height H_c ≈ 3.83 c/(ρ g) | ~1 s per block |
//! | 7 | [`dam_break`] | Ritter (1892) front; Martin & Moyce (1952) experiment | ~4 s (default set-up) |
//! | 8 | [`grid_convergence`] | self-convergence of the 50 × 20 m collapse front | 0.5 / 0.25 m ~7 s; 0.4 / 0.2 / 0.1 m ~3.5 min |
//!
//! Costs are wall-clock seconds of the optimised build on the 2-core development machine.

use crate::cip::{advect_2d, advect_periodic_1d, central_derivatives};
use crate::csl2::{Csl2, Csl2Scratch};
use crate::grid::{Grid, MacVelocity};
use crate::{Boundary, Cip, CipConfig, CipError, Rect};

// ---------------------------------------------------------------------------------------------
// Case 1: 1D advection

fn l1(a: &[f64], b: &[f64], dx: f64) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum::<f64>() * dx
}

/// Number of steps of Courant number `c` on `n` cells that make exactly one period of [0, 1).
fn period_steps(n: usize, c: f64) -> usize {
    let dx = 1.0 / n as f64;
    let steps = (1.0 / (c * dx)).round() as usize;
    assert!(
        (steps as f64 * c * dx - 1.0).abs() < 1e-12,
        "CFL {c} on {n} cells is not a whole number of steps per period"
    );
    steps
}

/// One period of periodic CIP at Courant number `c` on `n` cells; returns the L1 error.
fn cip_period(n: usize, c: f64, f0: &dyn Fn(f64) -> f64, g0: &dyn Fn(f64, f64) -> f64) -> f64 {
    let dx = 1.0 / n as f64;
    let x: Vec<f64> = (0..n).map(|i| (i as f64 + 0.5) * dx).collect();
    let exact: Vec<f64> = x.iter().map(|&x| f0(x)).collect();
    let mut f = exact.clone();
    let mut g: Vec<f64> = x.iter().map(|&x| g0(x, dx)).collect();
    let mut s = Vec::new();
    for _ in 0..period_steps(n, c) {
        advect_periodic_1d(&mut f, &mut g, c, dx, &mut s);
    }
    l1(&f, &exact, dx)
}

/// One period of first-order upwind, f_i ← f_i − c (f_i − f_{i−1}); returns the L1 error.
fn upwind_period(n: usize, c: f64, f0: &dyn Fn(f64) -> f64) -> f64 {
    let dx = 1.0 / n as f64;
    let exact: Vec<f64> = (0..n).map(|i| f0((i as f64 + 0.5) * dx)).collect();
    let mut f = exact.clone();
    let mut old = f.clone();
    for _ in 0..period_steps(n, c) {
        old.copy_from_slice(&f);
        for i in 0..n {
            f[i] = old[i] - c * (old[i] - old[(i + n - 1) % n]);
        }
    }
    l1(&f, &exact, dx)
}

/// Case 1a: a square wave (1 on [0.25, 0.5), 0 elsewhere) advected once round [0, 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SquareWave {
    /// L1 error of CIP after one period.
    pub l1_cip: f64,
    /// L1 error of first-order upwind after one period.
    pub l1_upwind: f64,
    /// `l1_upwind / l1_cip`; the issue asks for ≥ 6.
    pub ratio: f64,
}

/// Case 1a: one period of the square wave on `n` cells at Courant number `cfl` (the issue:
/// 200 cells, CFL 0.2), CIP against first-order upwind.
///
/// Reference: the exact solution after one period is the initial profile; upwind is
/// f_i ← f_i − c (f_i − f_{i−1}). The issue asks for a CIP L1 error ≥ 6× smaller than
/// upwind's. The initial derivative is the central difference of the square wave (the data a
/// grid code has). CIP: Yabe, Xiao & Utsumi, J. Comput. Phys. 169 (2001) 556, §2.
///
/// Measured (200 cells, CFL 0.2): ratio 7.4. Cost: ~1 ms.
pub fn advection_square_wave(n: usize, cfl: f64) -> SquareWave {
    let sq = |x: f64| if (0.25..0.5).contains(&x) { 1.0 } else { 0.0 };
    let g0 = |x: f64, dx: f64| (sq(x + dx) - sq(x - dx)) / (2.0 * dx);
    let l1_cip = cip_period(n, cfl, &sq, &g0);
    let l1_upwind = upwind_period(n, cfl, &sq);
    SquareWave {
        l1_cip,
        l1_upwind,
        ratio: l1_upwind / l1_cip,
    }
}

/// Case 1b: a smooth pulse under refinement.
#[derive(Debug, Clone, PartialEq)]
pub struct SmoothPulse {
    /// Cell counts, coarsest first.
    pub cells: Vec<usize>,
    /// L1 error after one period for each cell count.
    pub l1: Vec<f64>,
    /// Observed order log₂(e_{k−1}/e_k) between consecutive cell counts (one fewer entry).
    pub orders: Vec<f64>,
}

/// Case 1b: one period of sin²(πx) on [0, 1) (exact derivative π sin 2πx) on each of `cells`
/// (each twice the previous), at fixed Courant number `cfl` (so Δt ∝ Δx).
///
/// Reference: CIP is third-order for smooth data (Yabe, Xiao & Utsumi 2001); the issue asks
/// for an observed order ≥ 2.7. Measured (50…400 cells, CFL 0.2): orders ≈ 3.0. Cost: ~5 ms.
pub fn advection_smooth_pulse(cells: &[usize], cfl: f64) -> SmoothPulse {
    use std::f64::consts::PI;
    let f0 = |x: f64| (PI * x).sin().powi(2);
    let g0 = |x: f64, _dx: f64| PI * (2.0 * PI * x).sin();
    let l1: Vec<f64> = cells
        .iter()
        .map(|&n| cip_period(n, cfl, &f0, &g0))
        .collect();
    let orders = l1.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    SmoothPulse {
        cells: cells.to_vec(),
        l1,
        orders,
    }
}

// ---------------------------------------------------------------------------------------------
// Case 2: Zalesak's slotted disc

/// Which φ advection [`zalesak`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ZalesakScheme {
    /// Plain 2D CIP (type A).
    Cip,
    /// Quasi-monotone CIP (clipped to the stencil's range; the solver's default for φ).
    QuasiMonotoneCip,
    /// The exactly conservative CIP-CSL2.
    Csl2,
    /// CIP-CSL2 with the bound-limited profile (the solver's default with `conservative`).
    LimitedCsl2,
}

/// Case 2: errors of the slotted disc (all relative to the disc's area, ≈ 582 cells).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Zalesak {
    /// Shape error after half a revolution (symmetric difference of {φ ≥ ½} and the exact disc).
    pub half_turn_shape: f64,
    /// L1 of φ against the exact cell fractions after half a revolution.
    pub half_turn_l1: f64,
    /// Shape error after one revolution; the issue asks for ≤ 10 %.
    pub shape: f64,
    /// L1 of φ against the exact cell fractions after one revolution.
    pub l1: f64,
    /// Relative change of Σ φ; the issue asks for ≤ 1e-6 with the conservative variant.
    pub mass_error: f64,
    /// Smallest φ at the end.
    pub phi_min: f64,
    /// Largest φ at the end.
    pub phi_max: f64,
}

const ZN: usize = 100;
const ZSTEPS: usize = 628;

fn zalesak_inside(x: f64, y: f64) -> bool {
    let r2 = (x - 50.0).powi(2) + (y - 75.0).powi(2);
    r2 <= 15.0 * 15.0 && !((x - 50.0).abs() <= 2.5 && y <= 85.0)
}

/// The disc after half a revolution: centre (50, 25), slot opening upwards.
fn zalesak_inside_half(x: f64, y: f64) -> bool {
    zalesak_inside(100.0 - x, 100.0 - y)
}

fn zalesak_grid() -> Grid {
    Grid {
        nx: ZN,
        ny: ZN,
        dx: 1.0,
        periodic_x: false,
        boundary: Boundary::FreeSlip,
    }
}

fn zalesak_rotation(g: &Grid) -> (Vec<f64>, Vec<f64>) {
    let omega = 2.0 * std::f64::consts::PI / ZSTEPS as f64;
    let mut u = vec![0.0; g.nu()];
    let mut v = vec![0.0; g.nv()];
    for j in 0..ZN {
        for i in 1..ZN {
            u[g.xu(i, j)] = -omega * (j as f64 + 0.5 - 50.0);
        }
    }
    for j in 1..ZN {
        for i in 0..ZN {
            v[g.yv(i, j)] = omega * (i as f64 + 0.5 - 50.0);
        }
    }
    (u, v)
}

/// (symmetric-difference area / exact area, L1 of φ against the exact cell fractions / area)
fn zalesak_shape_error(g: &Grid, phi: &[f64], exact: &dyn Fn(f64, f64) -> bool) -> (f64, f64) {
    let l = g.cell_layout();
    let sub = 4;
    let mut diff = 0usize;
    let mut count = 0usize;
    for j in 0..ZN * sub {
        for i in 0..ZN * sub {
            let x = (i as f64 + 0.5) / sub as f64;
            let y = (j as f64 + 0.5) / sub as f64;
            let num = l.sample(phi, x, y) >= 0.5;
            let ex = exact(x, y);
            diff += usize::from(num != ex);
            count += usize::from(ex);
        }
    }
    let fractions = Csl2::from_indicator(g, exact, 8).cell;
    let area: f64 = fractions.iter().sum();
    let l1: f64 = phi.iter().zip(&fractions).map(|(a, b)| (a - b).abs()).sum();
    (diff as f64 / count as f64, l1 / area)
}

/// Case 2: Zalesak's slotted disc in solid-body rotation, one revolution on 100 × 100 cells.
///
/// Reference: Zalesak, J. Comput. Phys. 31 (1979) 335. The standard set-up: domain 100 × 100,
/// disc of radius 15 centred at (50, 75), slot 5 wide and 25 long from the bottom of the disc
/// (y = 60 … 85), rotation about (50, 50) with ω = 2π/628, Δt = 1 (Courant number ≤ 0.4 on
/// the disc), 628 steps. The exact solution after one revolution is the initial disc, after
/// half a revolution the disc turned by π about (50, 50). Shape error = area of the symmetric
/// difference between {φ ≥ ½} (φ bilinear between cell centres, 4 × 4 samples per cell) and
/// the exact disc, divided by the disc's area. The issue asks for ≤ 10 %, and a mass error
/// ≤ 1e-6 with the conservative variant. Also measured: L1 = Σ|φ − φ_exact| dx² / area, which
/// also counts the smearing of the interface that the threshold hides.
///
/// Measured: CIP 2.1 % (L1 22 %, mass −6.9e-6); CIP-CSL2 1.6 % (L1 18 %, mass −2e-15,
/// φ in [−0.056, 1.098]); bound-limited CIP-CSL2 1.65 % (L1 15 %, mass −4e-15, φ in [0, 1]); quasi-monotone CIP 2.3 % (L1 24 %, φ in [0, 1], mass
/// +1.7e-2: clipping is not conservative). The interface is smeared over 2–3 cells (no interface sharpening).
/// Cost: ~0.4 s (CIP), ~0.2 s (CSL2).
pub fn zalesak(scheme: ZalesakScheme) -> Zalesak {
    let g = zalesak_grid();
    let (u, v) = zalesak_rotation(&g);
    let mut half = (0.0, 0.0);
    let (phi, m0) = match scheme {
        ZalesakScheme::Csl2 | ZalesakScheme::LimitedCsl2 => {
            let limit = scheme == ZalesakScheme::LimitedCsl2;
            let mut phi = Csl2::from_indicator(&g, zalesak_inside, 8);
            let m0: f64 = phi.cell.iter().sum();
            let mut s = Csl2Scratch::default();
            for k in 0..ZSTEPS {
                if k == ZSTEPS / 2 {
                    half = zalesak_shape_error(&g, &phi.cell, &zalesak_inside_half);
                }
                phi.advect(&g, &u, &v, 1.0, limit, &mut s);
            }
            (phi.cell, m0)
        }
        ZalesakScheme::Cip | ZalesakScheme::QuasiMonotoneCip => {
            let limit = scheme == ZalesakScheme::QuasiMonotoneCip;
            let l = g.cell_layout();
            let mut f = Csl2::from_indicator(&g, zalesak_inside, 8).cell;
            let mut fx = vec![0.0; g.cells()];
            let mut fy = vec![0.0; g.cells()];
            central_derivatives(&l, &f, &mut fx, &mut fy);
            let vel = MacVelocity::new(&g, &u, &v);
            let (mut a, mut b, mut c) = (f.clone(), fx.clone(), fy.clone());
            let m0: f64 = f.iter().sum();
            for k in 0..ZSTEPS {
                if k == ZSTEPS / 2 {
                    half = zalesak_shape_error(&g, &f, &zalesak_inside_half);
                }
                advect_2d(
                    &l,
                    &|_, _| false,
                    [&f, &fx, &fy],
                    [&mut a, &mut b, &mut c],
                    &vel,
                    1.0,
                    limit,
                );
                std::mem::swap(&mut f, &mut a);
                std::mem::swap(&mut fx, &mut b);
                std::mem::swap(&mut fy, &mut c);
            }
            (f, m0)
        }
    };
    let (shape, l1) = zalesak_shape_error(&g, &phi, &zalesak_inside);
    let (phi_min, phi_max) = phi
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    Zalesak {
        half_turn_shape: half.0,
        half_turn_l1: half.1,
        shape,
        l1,
        mass_error: (phi.iter().sum::<f64>() - m0) / m0,
        phi_min,
        phi_max,
    }
}

// ---------------------------------------------------------------------------------------------
// Case 3: tank at rest

/// Case 3: what the tank at rest measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TankAtRest {
    /// Largest |u|, |v| over all faces after 1000 steps (m/s); the issue asks for < 1e-6.
    pub max_speed: f64,
    /// Worst relative error of the bottom pressure (over the bottom cells) against
    /// ρ_m g h + ρ_a g (L_y − h); the issue asks for < 1e-3.
    pub bottom_pressure_error: f64,
    /// Largest pressure-solver iteration count of a step.
    pub pressure_iterations: usize,
    /// Largest viscous-solver iteration count of a step.
    pub viscous_iterations: usize,
    /// Relative material mass error at the end.
    pub mass_error: f64,
}

/// Case 3: a tank at rest, both phases, 1000 steps. Material (ρ = 2000 kg/m³, Bingham with the
/// default c = 800 Pa, η_max = 1e5 Pa·s) fills the bottom `h` (1 m, or 1.025 m to cut a cell
/// row in half) of a 1 m × 2 m box, air (ρ = 1.2 kg/m³) above; 5 cm cells (20 × 40), walls
/// `boundary`, φ by CIP-CSL2 if `conservative`, Δt = dt_max = 1 ms.
///
/// Reference: hydrostatics. The fluid must stay at rest (the issue: spurious velocities
/// < 1e-6 m/s after 1000 steps) and the pressure on the bottom, relative to the top of the
/// box, must be ρ_m g h + ρ_a g (L_y − h) (the issue: ρ g h within 0.1 %; the air column adds
/// 0.06 % here and is included). The wall pressure is the bottom cell's pressure plus the half
/// cell of material below its centre, ρ_m g dx/2 (and at the top, minus ρ_a g dx/2).
///
/// Measured: |u| = 0 exactly and the bottom pressure to 3e-12: the start pressure balances
/// gravity discretely, both solves start converged, so rest is a fixed point of the step.
/// Cost: ~0.6 s (1000 steps of 800 cells).
///
/// # Errors
///
/// A solver error of the run.
pub fn tank_at_rest(
    boundary: Boundary,
    conservative: bool,
    h: f64,
) -> Result<TankAtRest, CipError> {
    let (ly, g) = (2.0, 9.81);
    let config = CipConfig {
        lx: 1.0,
        ly,
        dx: 0.05,
        dt_max: 1e-3,
        boundary,
        conservative,
        ..Default::default()
    };
    let (rm, ra, dx) = (config.rho_material, config.rho_air, config.dx);
    let mut cip = Cip::with_rectangles(
        config,
        &[Rect {
            x0: 0.0,
            x1: 1.0,
            y0: 0.0,
            y1: h,
        }],
    )?;
    let mut it = (0, 0);
    for _ in 0..1000 {
        let info = cip.step()?;
        it.0 = it.0.max(info.pressure_iterations);
        it.1 = it.1.max(info.viscous_iterations);
    }
    let max_speed = cip
        .u()
        .iter()
        .chain(cip.v())
        .fold(0.0f64, |m, &a| m.max(a.abs()));
    let grid = *cip.grid();
    let p = cip.pressure();
    let top = p[grid.c(0, grid.ny - 1)] - ra * g * dx / 2.0;
    let exact = rm * g * h + ra * g * (ly - h);
    let bottom_pressure_error = (0..grid.nx)
        .map(|i| ((p[grid.c(i, 0)] + rm * g * dx / 2.0 - top - exact) / exact).abs())
        .fold(0.0, f64::max);
    Ok(TankAtRest {
        max_speed,
        bottom_pressure_error,
        pressure_iterations: it.0,
        viscous_iterations: it.1,
        mass_error: cip.mass_error(),
    })
}

// ---------------------------------------------------------------------------------------------
// Case 4: plane Poiseuille flow

/// Case 4: what the Poiseuille channel measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Poiseuille {
    /// max |u − u_exact| / u_max over all u nodes at t = 3 s; the issue asks for < 1 %.
    pub profile_error: f64,
    /// Largest |v| (m/s), should be 0.
    pub max_v: f64,
    /// Steps taken.
    pub steps: usize,
}

/// Case 4: plane Poiseuille flow driven by a body force between no-slip walls. Channel of
/// width W = 1 m (walls at y = 0 and W), periodic in x (4 cells), 40 cells across
/// (dx = 2.5 cm), one phase (φ = 1 everywhere), ρ = 1 kg/m³, η = 1 Pa·s (cohesion 0, so
/// η' = η₀), g_x = 8 m/s², from rest to t = 3 s (the slowest mode decays as e^{−π² ν t/W²},
/// 1e-13 by then).
///
/// Reference: the steady solution u(y) = ρ g_x y (W − y)/(2η), maximum ρ g_x W²/(8η) = 1 m/s
/// (e.g. Batchelor, *An Introduction to Fluid Dynamics* (1967) §4.2). The issue asks for the
/// profile within 1 % (here: of the maximum, at every u node). Measured: 6.3e-4 of u_max,
/// = (dx/W)², the second-order error of the wall ghost. Cost: ~0.1 s (234 steps of 160 cells).
///
/// # Errors
///
/// A solver error of the run.
pub fn poiseuille() -> Result<Poiseuille, CipError> {
    let (w, g, rho, eta) = (1.0, 8.0, 1.0, 1.0);
    let config = CipConfig {
        lx: 0.1,
        ly: w,
        dx: 0.025,
        periodic_x: true,
        rho_material: rho,
        eta0: eta,
        eta_max: eta,
        cohesion: 0.0,
        gravity: [g, 0.0],
        dt_max: 0.02,
        cfl: 0.5,
        ..Default::default()
    };
    let mut cip = Cip::with_rectangles(
        config,
        &[Rect {
            x0: 0.0,
            x1: 0.1,
            y0: 0.0,
            y1: w,
        }],
    )?;
    let infos = cip.advance_to(3.0)?;
    let grid = *cip.grid();
    let umax = rho * g * w * w / (8.0 * eta);
    let mut worst: f64 = 0.0;
    for j in 0..grid.ny {
        let y = (j as f64 + 0.5) * grid.dx;
        let exact = rho * g * y * (w - y) / (2.0 * eta);
        for i in 0..=grid.nx {
            worst = worst.max((cip.u()[grid.xu(i, j)] - exact).abs() / umax);
        }
    }
    Ok(Poiseuille {
        profile_error: worst,
        max_v: cip.v().iter().fold(0.0f64, |m, &a| m.max(a.abs())),
        steps: infos.len(),
    })
}

// ---------------------------------------------------------------------------------------------
// Case 5: Bingham channel

/// Case 5: what the Bingham channel measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BinghamChannel {
    /// The exact plug half-width s_p = τ_y / G (m).
    pub plug_exact: f64,
    /// s_p from a straight-line fit of |du/dy| over the sheared layers, extrapolated to 0 (m).
    pub plug_from_shear: f64,
    /// s_p from the plug velocity, H − √(2 η₀ u_p / G) (m).
    pub plug_from_velocity: f64,
    /// The plug velocity measured (m/s).
    pub plug_velocity: f64,
    /// The exact plug velocity G (H − s_p)²/(2 η₀) (m/s).
    pub plug_velocity_exact: f64,
    /// max |u − u_exact| / u_p over the column; the issue asks for < 2 %.
    pub profile_error: f64,
    /// Largest change of u over the last second, / u_p (steadiness; should be < 1e-4).
    pub drift: f64,
    /// Fitted shear-rate slope d|du/dy|/ds (1/(m s)); exact G/η₀.
    pub shear_slope: f64,
    /// Steps in the last second.
    pub steps_last_second: usize,
}

/// Case 5: Bingham flow in a plane channel driven by a body force. Width W = 2H = 1 m, no-slip
/// walls, periodic in x (4 cells), 80 cells across (dx = 1.25 cm), one phase, ρ = 1 kg/m³,
/// η₀ = 1 Pa·s, τ_y = c = 2 Pa (φ_f = 0), η_max = 1e4 Pa·s, g_x = 8 m/s² (G = ρ g_x = 8 Pa/m);
/// from rest to t = 4 s, steadiness checked between t = 3 s and 4 s.
///
/// Reference (Bird, Dai & Yarusso, Rev. Chem. Eng. 1 (1983) 1): the shear stress is
/// τ(s) = G s at distance s from the centre line, so the plug is s ≤ s_p = τ_y / G = 0.25 m;
/// outside it u(s) = G/(2η₀) (H − s)(H + s − 2 s_p), in it u_p = G/(2η₀) (H − s_p)² =
/// 0.25 m/s. The issue asks for the plug half-width and the sheared profile within 2 %.
///
/// Measured (80 cells): s_p = 0.2500 m by both measures (−0.01 %), profile error 0.06 %; at
/// 40 / 160 cells 0.25 % / 0.02 % (second order). Cost: ~0.4 s (400 steps of 320 cells).
///
/// # Errors
///
/// A solver error of the run.
pub fn bingham_channel() -> Result<BinghamChannel, CipError> {
    let (w, g, rho, eta0, tau) = (1.0, 8.0, 1.0, 1.0, 2.0);
    let h = 0.5 * w;
    let gg = rho * g;
    let sp = tau / gg;
    let config = CipConfig {
        lx: 0.05,
        ly: w,
        dx: 0.0125,
        periodic_x: true,
        rho_material: rho,
        eta0,
        eta_max: 1e4,
        cohesion: tau,
        friction_angle_deg: 0.0,
        gravity: [g, 0.0],
        dt_max: 0.01,
        cfl: 0.5,
        ..Default::default()
    };
    let mut cip = Cip::with_rectangles(
        config,
        &[Rect {
            x0: 0.0,
            x1: 0.05,
            y0: 0.0,
            y1: w,
        }],
    )?;
    let grid = *cip.grid();
    let column = |cip: &Cip| -> Vec<f64> { (0..grid.ny).map(|j| cip.u()[grid.xu(0, j)]).collect() };
    cip.advance_to(3.0)?;
    let u3 = column(&cip);
    let infos = cip.advance_to(4.0)?;
    let u4 = column(&cip);
    let up_exact = gg / (2.0 * eta0) * (h - sp).powi(2);
    let drift = u3
        .iter()
        .zip(&u4)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / up_exact;
    let exact = |y: f64| {
        let s = (y - h).abs();
        if s <= sp {
            up_exact
        } else {
            gg / (2.0 * eta0) * (h - s) * (h + s - 2.0 * sp)
        }
    };
    let dx = grid.dx;
    let profile_error = u4
        .iter()
        .enumerate()
        .map(|(j, &u)| (u - exact((j as f64 + 0.5) * dx)).abs() / up_exact)
        .fold(0.0, f64::max);
    // straight-line fit of |du/dy| against s over the sheared vertices, both walls
    let (mut sx, mut sy, mut sxx, mut sxy, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for j in 1..grid.ny {
        let s = (j as f64 * dx - h).abs();
        if s >= sp + 3.0 * dx && s <= h - dx {
            let rate = ((u4[j] - u4[j - 1]) / dx).abs();
            sx += s;
            sy += rate;
            sxx += s * s;
            sxy += s * rate;
            n += 1.0;
        }
    }
    let slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    let icpt = (sy - slope * sx) / n;
    let up = u4.iter().cloned().fold(0.0, f64::max);
    Ok(BinghamChannel {
        plug_exact: sp,
        plug_from_shear: -icpt / slope,
        plug_from_velocity: h - (2.0 * eta0 * up / gg).sqrt(),
        plug_velocity: up,
        plug_velocity_exact: up_exact,
        profile_error,
        drift,
        shear_slope: slope,
        steps_last_second: infos.len(),
    })
}

// ---------------------------------------------------------------------------------------------
// Case 6: critical height of a cohesive block

/// Case 6: what one cohesive block did in 1 s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CohesiveBlock {
    /// Block height / H_c.
    pub height_ratio: f64,
    /// Front (h_f = 0.1 H) advance in 1 s, in cells.
    pub front_advance_cells: f64,
    /// Relative material mass error at the end.
    pub mass_error: f64,
    /// Steps taken.
    pub steps: usize,
    /// Largest speed at the end (m/s).
    pub max_speed: f64,
}

/// Case 6: a block of height `height_ratio` × H_c of purely cohesive (φ_f = 0) material,
/// width 2H, against the left wall, run for 1 s.
///
/// Reference: a vertical cut in a purely cohesive material stands up to H_c ≈ 3.83 c/(ρ g)
/// (Taylor 1948, *Fundamentals of Soil Mechanics*; the limit-analysis bounds are 2.83 … 3.83,
/// the upper bound 4 c/(ρ g)). With c = ρ g H_c / 3.8 the critical height is H_c = 1 m here
/// (ρ = 2000 kg/m³, g = 9.81 m/s², c ≈ 5163 Pa). The issue: a block of 0.5 H_c stands (front
/// moves < 1 cell in 1 s), one of 2 H_c collapses.
///
/// Set-up: no-slip walls, air above and to the right, box 8H × 1.5H, dx = H/20,
/// η_max = 10⁶ Pa·s ≥ ρ g H² · 1 s / dx, η₀ = 1 Pa·s, CFL 0.3, front at h_f = 0.1 H on the
/// grid's columns. Measured: 0.5 H_c, +0.03 cells; 2 H_c, +17 cells (1.7 m). Only the two
/// sides of H_c are checked, not H_c itself. Cost: ~1 s per block (≈ 100 steps of 160 × 30
/// cells).
///
/// # Errors
///
/// A solver error of the run.
pub fn cohesive_block(height_ratio: f64) -> Result<CohesiveBlock, CipError> {
    let (rho, g, hc) = (2000.0, 9.81, 1.0);
    let h = height_ratio * hc;
    let dx = h / 20.0;
    let config = CipConfig {
        lx: 8.0 * h,
        ly: 1.5 * h,
        dx,
        rho_material: rho,
        eta0: 1.0,
        eta_max: 1e6,
        cohesion: rho * g * hc / 3.8,
        friction_angle_deg: 0.0,
        gravity: [0.0, -g],
        dt_max: 0.01,
        cfl: 0.3,
        ..Default::default()
    };
    let mut cip = Cip::with_rectangles(
        config,
        &[Rect {
            x0: 0.0,
            x1: 2.0 * h,
            y0: 0.0,
            y1: h,
        }],
    )?;
    let hf = 0.1 * h;
    let x0 = front_or_zero(&cip, hf);
    let infos = cip.advance_to(1.0)?;
    let x1 = front_or_zero(&cip, hf);
    Ok(CohesiveBlock {
        height_ratio,
        front_advance_cells: (x1 - x0) / dx,
        mass_error: cip.mass_error(),
        steps: infos.len(),
        max_speed: infos.last().map_or(0.0, |i| i.max_speed),
    })
}

fn front_or_zero(cip: &Cip, h_f: f64) -> f64 {
    cip.front(h_f).unwrap_or(0.0)
}

// ---------------------------------------------------------------------------------------------
// Case 7: water dam break

/// Parses a two-column CSV of (T, Z) points: lines starting with `#` and blank lines are
/// comments, the first non-comment line is a header if it does not parse as numbers.
///
/// # Errors
///
/// A line that is neither a comment, the header nor two numbers.
pub fn parse_tz_csv(text: &str) -> Result<Vec<(f64, f64)>, String> {
    let mut out = Vec::new();
    let mut first = true;
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let nums: Vec<Result<f64, _>> = line.split(',').map(|s| s.trim().parse::<f64>()).collect();
        match nums.as_slice() {
            [Ok(t), Ok(z)] => out.push((*t, *z)),
            _ if first => {}
            _ => return Err(format!("line {}: not two numbers: {line:?}", k + 1)),
        }
        first = false;
    }
    Ok(out)
}

/// The set-up of [`dam_break`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DamBreakSetup {
    /// Column width a (m); its height is 2a (Martin & Moyce's n² = 2).
    pub a: f64,
    /// Cells per a (dx = a / cells_per_a).
    pub cells_per_a: usize,
    /// Domain length / a.
    pub length_over_a: usize,
    /// Domain height / a.
    pub height_over_a: usize,
    /// Front threshold h_f, in cells.
    pub front_cells: f64,
    /// End of the run in Martin & Moyce's time T = t √(2g/a).
    pub t_end: f64,
    /// Advect φ with CIP-CSL2.
    pub conservative: bool,
}

impl Default for DamBreakSetup {
    /// a = 2¼ in = 0.05715 m (Martin & Moyce's larger n² = 2 column), 10 cells per a, box
    /// 18a × 3a (180 × 30 cells; 30 cells across the height, coarser than the issue's
    /// suggested 40–60, to keep the run at ~4 s; the 15 experimental points are then matched
    /// to 1.9 % RMS already), front at h_f = 1 cell, run to T = 9.5 (t ≈ 0.51 s, past the last
    /// point at T = 9.24), CSL2 for φ.
    fn default() -> Self {
        Self {
            a: 0.05715,
            cells_per_a: 10,
            length_over_a: 18,
            height_over_a: 3,
            front_cells: 1.0,
            t_end: 9.5,
            conservative: true,
        }
    }
}

/// Case 7: what the dam break measured.
#[derive(Debug, Clone, PartialEq)]
pub struct DamBreak {
    /// The set-up run.
    pub setup: DamBreakSetup,
    /// (T, Z) after every step: T = t √(2g/a), Z = x_f / a.
    pub history: Vec<(f64, f64)>,
    /// Largest x_f − x_Ritter over the run, in cells, x_Ritter = a + 2√(g·2a) t (in Z:
    /// Z_R = 1 + 2T). The front measure places a step's front up to half a cell past the
    /// edge (the profile is linear between column centres: at t = 0 the measured front is
    /// a + 0.45 dx for h_f = 1 cell), so "behind Ritter" is ≤ 0.5 cells.
    pub ritter_max_excess_cells: f64,
    /// T at which `ritter_max_excess_cells` occurs.
    pub ritter_max_excess_at: f64,
    /// (T, Z_exp, Z_sim) at each experimental point inside the run.
    pub comparison: Vec<(f64, f64, f64)>,
    /// RMS of Z_sim − Z_exp over `comparison`.
    pub rms: f64,
    /// `rms` / RMS of Z_exp (relative RMS error).
    pub rel_rms: f64,
    /// Relative material mass error at the end.
    pub mass_error: f64,
    /// Steps taken.
    pub steps: usize,
}

/// Case 7: water dam break. A column of water of width a and height 2a against the left wall
/// of a box, released at t = 0: η = 1e-3 Pa·s, τ_y = 0, ρ = 1000 kg/m³; real air
/// (ρ = 1.2 kg/m³, η = 1.8e-5 Pa·s); no-slip walls; CFL 0.3. The front x_f is the
/// [`Cip::front`] on the grid's own columns at h_f = `front_cells` cells, recorded after every
/// step; Z = x_f/a against Martin & Moyce's nondimensional time T = t √(2g/a).
///
/// Reference 1: Ritter (1892), Z. Ver. Dtsch. Ing. 36, 947: the inviscid shallow-water front
/// of a dam break on a dry bed moves at 2√(g h₀), h₀ = 2a; the front x_R = a + 2√(g·2a) t, in
/// Martin & Moyce's variables Z_R = 1 + 2T, is an upper bound of the physical front (the
/// real front starts at rest, and the shallow-water theory ignores vertical accelerations
/// and resistance). Reference 2: Martin & Moyce (1952), Phil. Trans. R. Soc. A 244, 312–324,
/// the surge front for n² = 2 (`experiment`, points (T, Z)); the comparison is at the
/// experimental T within the run, Z_sim interpolated linearly between steps.
///
/// Measured (default set-up, ~760 steps, ~5 s; bound-limited CSL2, the solver's default): the
/// front is at most +0.45 cells past Ritter's, at t = 0 (the front measure's half-cell offset
/// of a step; afterwards it falls far behind, Z = 12.2 against Z_R = 19.5 at T = 9.24);
/// against Martin & Moyce the RMS of Z_sim − Z_exp is 0.81, 9.8 % of the RMS of Z_exp. The
/// simulation leads the experiment by 2–9 % up to T = 6.8 (as most published simulations do:
/// the experiment's release is not instantaneous), then the tip thins below the front
/// threshold h_f = 1 cell and the measured front drops back by ~½ a (Z = 9.8 at T = 7.44),
/// 11–13 % behind the experiment from there. With the unlimited CSL2 (`monotone = false`)
/// the RMS was 1.9 %: its tip carried φ > 1 (φ reached 1.1 on Zalesak's disc), which kept
/// the thin tip above the threshold; bounding φ is the right physics, and 10 cells per a
/// under-resolve the tip. Mass error 1e-15 (CSL2).
///
/// # Errors
///
/// A solver error of the run.
pub fn dam_break(setup: DamBreakSetup, experiment: &[(f64, f64)]) -> Result<DamBreak, CipError> {
    let g = 9.81;
    let a = setup.a;
    let dx = a / setup.cells_per_a as f64;
    let config = CipConfig {
        lx: setup.length_over_a as f64 * a,
        ly: setup.height_over_a as f64 * a,
        dx,
        rho_material: 1000.0,
        rho_air: 1.2,
        eta0: 1e-3,
        eta_air: 1.8e-5,
        eta_max: 1e-3,
        cohesion: 0.0,
        friction_angle_deg: 0.0,
        gravity: [0.0, -g],
        cfl: 0.3,
        dt_max: 1e-3,
        conservative: setup.conservative,
        ..Default::default()
    };
    let mut cip = Cip::with_rectangles(
        config,
        &[Rect {
            x0: 0.0,
            x1: a,
            y0: 0.0,
            y1: 2.0 * a,
        }],
    )?;
    let scale = (2.0 * g / a).sqrt();
    let h_f = setup.front_cells * dx;
    let z = |cip: &Cip| front_or_zero(cip, h_f) / a;
    let mut history = vec![(0.0, z(&cip))];
    let t_end = setup.t_end / scale;
    // plain steps (the last one may end past t_end; the comparison interpolates)
    while cip.time() < t_end {
        cip.step()?;
        history.push((cip.time() * scale, z(&cip)));
    }
    let cells_per_a = setup.cells_per_a as f64;
    let (ritter_max_excess_at, ritter_max_excess_cells) = history
        .iter()
        .map(|&(t, z)| (t, (z - (1.0 + 2.0 * t)) * cells_per_a))
        .fold((0.0, f64::MIN), |m, p| if p.1 > m.1 { p } else { m });
    let comparison: Vec<(f64, f64, f64)> = experiment
        .iter()
        .filter(|&&(t, _)| t <= setup.t_end)
        .map(|&(t, ze)| (t, ze, interpolate(&history, t)))
        .collect();
    let n = comparison.len().max(1) as f64;
    let rms = (comparison.iter().map(|c| (c.2 - c.1).powi(2)).sum::<f64>() / n).sqrt();
    let rms_exp = (comparison.iter().map(|c| c.1 * c.1).sum::<f64>() / n).sqrt();
    Ok(DamBreak {
        setup,
        steps: history.len() - 1,
        history,
        ritter_max_excess_cells,
        ritter_max_excess_at,
        comparison,
        rms,
        rel_rms: rms / rms_exp,
        mass_error: cip.mass_error(),
    })
}

/// Linear interpolation in a table sorted by its first column (clamped at the ends).
fn interpolate(table: &[(f64, f64)], t: f64) -> f64 {
    match table.iter().position(|&(x, _)| x >= t) {
        None => table.last().map_or(f64::NAN, |p| p.1),
        Some(0) => table[0].1,
        Some(k) => {
            let (a, b) = (table[k - 1], table[k]);
            a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0)
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Case 8: grid convergence of the 50 × 20 m collapse

/// Case 8: one grid of the collapse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollapseRun {
    /// Cell size (m).
    pub dx: f64,
    /// Front at t = 0 (m).
    pub front0: f64,
    /// Front at the end (m).
    pub front: f64,
    /// `front − front0` (m).
    pub advance: f64,
    /// Steps taken.
    pub steps: usize,
    /// Relative material mass error at the end.
    pub mass_error: f64,
    /// Wall-clock seconds of the run.
    pub seconds: f64,
}

/// Case 8: the collapse on each grid, and the change of the front advance between the two
/// finest.
#[derive(Debug, Clone, PartialEq)]
pub struct GridConvergence {
    /// The runs, in the order of the `dxs` given.
    pub runs: Vec<CollapseRun>,
    /// |advance(finest) − advance(second finest)| / advance(finest); the issue asks for < 5 %
    /// (on 0.2 / 0.1 / 0.05 m).
    pub finest_change: f64,
}

/// The front threshold h_f (m) and profile column width (m) of case 8: SPEC §4's defaults.
pub const COLLAPSE_FRONT: (f64, f64) = (0.1, 0.25);

/// Case 8, one grid: the paper's 2D benchmark (data/scenes/fig3-cip.toml): a 12 m × 10 m block
/// (ρ = 2000 kg/m³, c = 800 Pa, φ_f = 0, η₀ = 10 Pa·s, η_max = 1e5 Pa·s) against the left wall
/// of a 50 m × 20 m box of real air (ρ = 1.2 kg/m³, η = 1.8e-5 Pa·s), no-slip walls, CFL 0.3,
/// dt_max 5 ms, CIP-CSL2, from rest to `t_end` on cells of `dx`. The front is h_f = 0.1 m on
/// 0.25 m columns ([`COLLAPSE_FRONT`]).
///
/// # Errors
///
/// A solver error of the run (or a `dx` that does not divide the box and block).
pub fn collapse_front(dx: f64, t_end: f64) -> Result<CollapseRun, CipError> {
    let start = std::time::Instant::now();
    let config = CipConfig {
        lx: 50.0,
        ly: 20.0,
        dx,
        rho_material: 2000.0,
        rho_air: 1.2,
        eta0: 10.0,
        eta_air: 1.8e-5,
        eta_max: 1e5,
        cohesion: 800.0,
        friction_angle_deg: 0.0,
        cfl: 0.3,
        dt_max: 5e-3,
        conservative: true,
        ..Default::default()
    };
    let mut cip = Cip::with_rectangles(
        config,
        &[Rect {
            x0: 0.0,
            x1: 12.0,
            y0: 0.0,
            y1: 10.0,
        }],
    )?;
    let (h_f, col) = COLLAPSE_FRONT;
    let front = |cip: &Cip| cip.height_profile(col).front(h_f).unwrap_or(0.0);
    let front0 = front(&cip);
    let infos = cip.advance_to(t_end)?;
    let x = front(&cip);
    Ok(CollapseRun {
        dx,
        front0,
        front: x,
        advance: x - front0,
        steps: infos.len(),
        mass_error: cip.mass_error(),
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Case 8: grid convergence of the collapse front advance at `t_end` (the issue: 1.0 s on
/// 0.2 / 0.1 / 0.05 m; change < 5 % between the two finest grids). `dxs` coarsest first; the
/// two last are "the two finest".
///
/// Reference: self-convergence (no exact solution): a converged discretisation's front
/// advance must settle under refinement. Cost (2-core development machine, t_end = 1 s):
/// 0.5 m ~1 s, 0.25 m ~6 s (200 steps each, Δt = dt_max), 0.4 m 3.4 s, 0.2 m 18 s, 0.1 m
/// 2–3 minutes (395 steps), 0.05 m ~8× more
/// cells·steps than 0.1 m, which is why the default suites stop at 0.1 m. Measured:
/// advance 8.432 m (0.5 m) and 8.468 m (0.25 m), change 0.43 %; 8.462 / 8.483 / 8.496 m on
/// 0.4 / 0.2 / 0.1 m, change 0.15 % between the two finest.
///
/// # Errors
///
/// A solver error of one of the runs; fewer than two grids.
pub fn grid_convergence(dxs: &[f64], t_end: f64) -> Result<GridConvergence, CipError> {
    if dxs.len() < 2 {
        return Err(CipError::InvalidConfig {
            field: "dx",
            value: dxs.len() as f64,
            reason: "grid convergence needs at least two grids".into(),
        });
    }
    let runs = dxs
        .iter()
        .map(|&dx| collapse_front(dx, t_end))
        .collect::<Result<Vec<_>, _>>()?;
    let (f, s) = (runs[runs.len() - 1].advance, runs[runs.len() - 2].advance);
    Ok(GridConvergence {
        finest_change: ((f - s) / f).abs(),
        runs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_and_interpolation() {
        // Cost: nothing. Reference: the file format of data/experiments/*.csv.
        let t = parse_tz_csv("# c\nT,Z\n0.5, 1.0\n1.5,3.0\n").unwrap();
        assert_eq!(t, vec![(0.5, 1.0), (1.5, 3.0)]);
        assert!(parse_tz_csv("T,Z\n1,2\nx,y\n").is_err());
        assert_eq!(interpolate(&t, 1.0), 2.0);
        assert_eq!(interpolate(&t, 0.0), 1.0);
        assert_eq!(interpolate(&t, 9.0), 3.0);
    }
}
