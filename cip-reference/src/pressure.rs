//! Pressure projection for incompressible two-phase flow (Chorin 1968) with variable density,
//! on the MAC grid:
//!
//! ```text
//! ∇·(∇p / ρ) = ∇·ũ / Δt,     u = ũ − Δt ∇p / ρ
//! ```
//!
//! discretised with the five-point stencil, ρ on the faces (from the face φ, see
//! [`face_density`]), the normal velocity of the walls zero (so no pressure boundary value is
//! needed: ∂p/∂n is whatever makes the wall flux vanish). Units: p in Pa.
//!
//! A closed box leaves p defined up to a constant; the constant is fixed by a Dirichlet
//! condition p = 0 behind the top face of the top-left cell. Because the wall fluxes of ũ are
//! zero, the right-hand side sums to zero and the solution carries no flux through that face:
//! it is the Neumann solution with the gauge p(top-left cell) = 0, i.e. the pressure relative
//! to the air at the top of the box (which is what τ_y = c + p tan φ_f needs).
//!
//! Solved by CG preconditioned with one aggregation-multigrid V-cycle ([`crate::multigrid`]),
//! warm-started from the previous pressure, to ‖r‖₂ ≤ tol ‖b‖₂. (MIC(0)-PCG, the first
//! version, needed ~250 iterations at 500 × 200 cells where this needs ~15.)

use rayon::prelude::*;

use crate::grid::Grid;
use crate::multigrid::{Level, Multigrid};
use crate::pcg::{dot, pcg_with, IterationBytes, Operator, PcgWork, Preconditioner, SolveInfo};

/// The densities on the faces: ρ(φ_f) = φ_f ρ_m + (1 − φ_f) ρ_a with φ_f the mean of the two
/// cells' φ (clamped to [0, 1]); on a wall face the cell's own φ.
pub fn face_density(
    grid: &Grid,
    phi: &[f64],
    rho_m: f64,
    rho_a: f64,
    rho_u: &mut [f64],
    rho_v: &mut [f64],
) {
    let l = grid.cell_layout();
    let rho = |f: f64| {
        let f = f.clamp(0.0, 1.0);
        f * rho_m + (1.0 - f) * rho_a
    };
    let (nx, ny) = (grid.nx, grid.ny);
    rho_u
        .par_chunks_mut(nx + 1)
        .enumerate()
        .with_min_len(crate::grid::min_rows(nx + 1))
        .for_each(|(j, row)| {
            for (i, r) in row.iter_mut().enumerate() {
                let (ii, jj) = (i as isize, j as isize);
                *r = rho(0.5 * (l.value(phi, ii - 1, jj) + l.value(phi, ii, jj)));
            }
        });
    rho_v
        .par_chunks_mut(nx)
        .enumerate()
        .with_min_len(crate::grid::min_rows(nx))
        .for_each(|(j, row)| {
            for (i, r) in row.iter_mut().enumerate() {
                let (ii, jj) = (i as isize, j as isize);
                let below = l.value(phi, ii, (jj - 1).max(0));
                let above = l.value(phi, ii, jj.min(ny as isize - 1));
                *r = rho(0.5 * (below + above));
            }
        });
}

/// Adds `sign` × Δt ∇p / ρ to the interior faces of (u, v) (sign = −1: the projection's
/// correction; +1: undo an old pressure gradient).
pub fn add_gradient(
    grid: &Grid,
    rho_u: &[f64],
    rho_v: &[f64],
    p: &[f64],
    dt: f64,
    sign: f64,
    u: &mut [f64],
    v: &mut [f64],
) {
    let (nx, ny) = (grid.nx, grid.ny);
    let c = sign * dt / grid.dx;
    u.par_chunks_mut(nx + 1)
        .enumerate()
        .with_min_len(crate::grid::min_rows(nx + 1))
        .for_each(|(j, row)| {
            for i in 0..=nx {
                if grid.u_fixed(i) {
                    continue;
                }
                let left = if i == 0 { nx - 1 } else { i - 1 };
                let right = i % nx;
                row[i] += c * (p[grid.c(right, j)] - p[grid.c(left, j)]) / rho_u[grid.xu(i, j)];
            }
            if grid.periodic_x {
                row[nx] = row[0];
            }
        });
    v.par_chunks_mut(nx)
        .enumerate()
        .with_min_len(crate::grid::min_rows(nx))
        .for_each(|(j, row)| {
            if j == 0 || j == ny {
                return;
            }
            for (i, r) in row.iter_mut().enumerate() {
                *r += c * (p[grid.c(i, j)] - p[grid.c(i, j - 1)]) / rho_v[grid.yv(i, j)];
            }
        });
}

/// The variable-density Poisson system, its multigrid hierarchy and work space.
#[derive(Debug, Clone, Default)]
pub struct PressureSolver {
    mg: Multigrid,
    fine: Level,
    kx: Vec<f64>,
    ky: Vec<f64>,
    extra: Vec<f64>,
    w: PcgWork,
    b: Vec<f64>,
    partial: Vec<f64>,
}

struct FineOperator<'a>(&'a Level);

impl Operator for FineOperator<'_> {
    fn apply(&self, x: &[f64], y: &mut [f64]) {
        self.0.apply(x, y)
    }
}

struct MgPreconditioner<'a>(&'a mut Multigrid);

impl Preconditioner for MgPreconditioner<'_> {
    fn precondition(&mut self, r: &[f64], z: &mut [f64]) {
        self.0.apply(r, z)
    }
}

impl PressureSolver {
    /// The traffic of one CG iteration: the product with the fine operator, one V-cycle,
    /// the CG's vector passes (the fine operator's storage is what its product reads).
    pub fn iteration_bytes(&self) -> IterationBytes {
        let f = &self.fine;
        IterationBytes::cg(
            f.cells(),
            [f.apply_bytes(), f.apply_bytes() - (16 * f.cells()) as f64],
            [self.mg.cycle_bytes(), self.mg.storage_bytes()],
        )
    }

    /// The hierarchy for `grid`.
    pub fn new(grid: &Grid) -> Self {
        Self {
            mg: Multigrid::new(grid.nx, grid.ny, grid.periodic_x),
            kx: vec![0.0; grid.nu()],
            ky: vec![0.0; grid.nv()],
            extra: vec![0.0; grid.cells()],
            b: vec![0.0; grid.cells()],
            ..Default::default()
        }
    }

    /// Sets the face coefficients 1/ρ_f (zero on walls; the periodic wrap face is x-face
    /// 0), the gauge pin, and builds the multigrid levels.
    pub fn assemble(&mut self, grid: &Grid, rho_u: &[f64], rho_v: &[f64]) {
        let (nx, ny) = (grid.nx, grid.ny);
        for j in 0..ny {
            for i in 0..=nx {
                let k = grid.xu(i, j);
                self.kx[k] = if grid.u_fixed(i) || (!grid.periodic_x && i == 0) {
                    0.0
                } else {
                    1.0 / rho_u[k]
                };
            }
        }
        for j in 0..=ny {
            for i in 0..nx {
                let k = grid.yv(i, j);
                self.ky[k] = if grid.v_fixed(j) { 0.0 } else { 1.0 / rho_v[k] };
            }
        }
        // gauge: Dirichlet p = 0 behind the top face of the top-left cell
        self.extra[grid.c(0, ny - 1)] = 1.0 / rho_v[grid.yv(0, ny)];
        self.mg.set(&self.kx, &self.ky, &self.extra);
        self.fine.copy_operator_from(&self.mg.levels[0]);
    }

    /// Solves for p (warm start: the `p` passed in) with the right-hand side from ∇·ũ of the
    /// given (u, v) over `dt`. An all-zero right-hand side gives p = 0.
    pub fn solve(
        &mut self,
        grid: &Grid,
        u: &[f64],
        v: &[f64],
        dt: f64,
        p: &mut [f64],
        tol: f64,
        max_iter: usize,
    ) -> SolveInfo {
        let nx = grid.nx;
        let dx = grid.dx;
        self.b
            .par_chunks_mut(nx)
            .enumerate()
            .with_min_len(crate::grid::min_rows(nx))
            .for_each(|(j, row)| {
                for (i, b) in row.iter_mut().enumerate() {
                    let div = u[grid.xu(i + 1, j)] - u[grid.xu(i, j)] + v[grid.yv(i, j + 1)]
                        - v[grid.yv(i, j)];
                    *b = -dx * div / dt;
                }
            });
        let bn = dot(&self.b, &self.b, &mut self.partial).sqrt();
        if bn == 0.0 {
            p.iter_mut().for_each(|x| *x = 0.0);
            return SolveInfo {
                iterations: 0,
                residual: 0.0,
                converged: true,
            };
        }
        pcg_with(
            &FineOperator(&self.fine),
            &mut MgPreconditioner(&mut self.mg),
            &self.b,
            p,
            tol,
            bn,
            max_iter,
            &mut self.w,
        )
    }
}
