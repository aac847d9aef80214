//! CIP-CSL2, the exactly conservative semi-Lagrangian CIP (Yabe, Tanaka, Nakamura & Xiao,
//! Mon. Weather Rev. 129 (2001) 332), in 2D by directional splitting (Nakamura, Tanaka, Yabe
//! & Takizawa, J. Comput. Phys. 174 (2001) 171), for the colour function φ of
//! ∂φ/∂t + ∇·(u φ) = 0.
//!
//! **1D.** Each cell carries its average ρ̄ and each cell boundary a point value f. Inside the
//! upwind cell, with ζ ∈ [0, 1] from its left boundary, the profile is the parabola whose
//! integral is ρ̄ and whose end values are f_L, f_R (the derivative of the cubic CIP profile
//! of the integrated quantity):
//!
//! ```text
//! f(ζ) = f_L + (6 ρ̄ − 4 f_L − 2 f_R) ζ + (3 f_L + 3 f_R − 6 ρ̄) ζ²
//! ```
//!
//! The boundary value moves semi-Lagrangian, f_new = f(ζ_d) (1 − Δt ∂u/∂x) (the second factor
//! is the non-advective part −f ∂u/∂x of the conservative form), and the averages are updated
//! by the fluxes J = ∫ f over the swept interval: ρ̄_i += (J_{i−½} − J_{i+½}) / Δx. The sum of
//! the averages changes only by the wall fluxes, which are zero: mass is conserved to
//! round-off.
//!
//! **2D.** Four sets of values: cell averages, x-face line averages (over the face, along y),
//! y-face line averages (along x) and vertex point values. An x-sweep is two 1D problems
//! along x: (cell averages, x-face values) on every row of cells, with u on the x-faces, and
//! (y-face averages, vertex values) on every row of vertices, with u at the vertices; a
//! y-sweep is the same along y with v. Every quantity is thus moved in every sweep and stays a
//! consistent sub-cell description. Sweeps alternate x-y, y-x (Strang-like) from step to
//! step. For a divergence-free velocity the split intermediate state is slightly compressed;
//! the averages stay exactly conservative but can leave [0, 1] by a little (reported, not
//! clipped: clipping would break conservation).
//!
//! **Limiter** (`limit`, the solver's `monotone` setting). The CSL2 parabola is not bounded:
//! where the end values and the average are not monotone it overshoots, the overshoot is
//! carried into the next boundary value, and the compression factor (1 − Δt ∂u/∂x) amplifies
//! it where the flow converges — a jet hitting a wall drove φ to −3·10³ … 10⁴ (stability
//! case 6). With the limiter the profile *used* for the fluxes and the new boundary values is
//! scaled about the cell's average, r + θ (f − r), with the largest θ ≤ 1 that keeps it within
//! the colour function's bounds [0, 1] over the whole cell (the bound-preserving limiter of
//! Zhang & Shu, J. Comput. Phys. 229 (2010) 3091); an average on or outside a bound gives the
//! flat profile. Unlike a monotonicity limiter (PPM's, which flattens every local extremum;
//! tried: it smeared the dam break's thin tip, relative RMS 13.5 % against the experiment) it
//! leaves thin sheets their sub-cell shape. The averages are still updated by fluxes only, so
//! conservation is exact as before; a 1D step at Courant number ≤ 1 with uniform velocity is
//! then a convex combination of bounded values, and only the split compression can take φ out
//! of [0, 1] (by O(Δt ∂u/∂x)).

use serde::{Deserialize, Serialize};

use crate::grid::Grid;

/// The CIP-CSL2 state of φ.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Csl2 {
    /// Cell averages, nx × ny (the φ the solver sees).
    pub cell: Vec<f64>,
    /// Line averages over the x-faces, (nx + 1) × ny.
    pub xface: Vec<f64>,
    /// Line averages over the y-faces, nx × (ny + 1).
    pub yface: Vec<f64>,
    /// Point values at the vertices, (nx + 1) × (ny + 1).
    pub vert: Vec<f64>,
    /// The next step starts with the x-sweep.
    pub x_first: bool,
}

/// Work arrays for the sweeps (one line of each kind); allocated once.
#[derive(Debug, Clone, Default)]
pub struct Csl2Scratch {
    cells: Vec<f64>,
    faces: Vec<f64>,
    vel: Vec<f64>,
    flux: Vec<f64>,
    newf: Vec<f64>,
    /// The limited end values of each cell's profile (f_L, f_R); used when limiting.
    prof: Vec<(f64, f64)>,
}

impl Csl2 {
    /// Starts from cell averages only: each face and vertex value is the mean of the cells
    /// touching it (two, or four, or fewer at a wall).
    pub fn from_cells(grid: &Grid, cell: &[f64]) -> Self {
        let (nx, ny) = (grid.nx, grid.ny);
        let l = grid.cell_layout();
        let c = |i: isize, j: isize| l.value(cell, i, j);
        let mut xface = vec![0.0; grid.nu()];
        let mut yface = vec![0.0; grid.nv()];
        let mut vert = vec![0.0; grid.nvert()];
        for j in 0..ny {
            for i in 0..=nx {
                let (ii, jj) = (i as isize, j as isize);
                xface[grid.xu(i, j)] = 0.5 * (c(ii - 1, jj) + c(ii, jj));
            }
        }
        for j in 0..=ny {
            for i in 0..nx {
                let (ii, jj) = (i as isize, j as isize);
                yface[grid.yv(i, j)] = 0.5 * (c(ii, jj - 1) + c(ii, jj));
            }
            for i in 0..=nx {
                let (ii, jj) = (i as isize, j as isize);
                vert[grid.vx(i, j)] =
                    0.25 * (c(ii - 1, jj - 1) + c(ii, jj - 1) + c(ii - 1, jj) + c(ii, jj));
            }
        }
        Self {
            cell: cell.to_vec(),
            xface,
            yface,
            vert,
            x_first: true,
        }
    }

    /// Starts from an indicator function (1 inside the material): cell averages, face line
    /// averages and vertex values sampled with `sub` × `sub` (or `sub`) points per cell.
    pub fn from_indicator(grid: &Grid, inside: impl Fn(f64, f64) -> bool, sub: usize) -> Self {
        let (nx, ny, dx) = (grid.nx, grid.ny, grid.dx);
        let sub = sub.max(1);
        let frac = |k: usize| (k as f64 + 0.5) / sub as f64;
        let mut cell = vec![0.0; grid.cells()];
        for j in 0..ny {
            for i in 0..nx {
                let mut n = 0usize;
                for b in 0..sub {
                    for a in 0..sub {
                        let x = (i as f64 + frac(a)) * dx;
                        let y = (j as f64 + frac(b)) * dx;
                        n += usize::from(inside(x, y));
                    }
                }
                cell[grid.c(i, j)] = n as f64 / (sub * sub) as f64;
            }
        }
        let line = |x0: f64, y0: f64, along_x: bool| {
            let mut n = 0usize;
            for a in 0..sub {
                let t = frac(a) * dx;
                let (x, y) = if along_x { (x0 + t, y0) } else { (x0, y0 + t) };
                n += usize::from(inside(x, y));
            }
            n as f64 / sub as f64
        };
        let mut xface = vec![0.0; grid.nu()];
        for j in 0..ny {
            for i in 0..=nx {
                xface[grid.xu(i, j)] = line(i as f64 * dx, j as f64 * dx, false);
            }
        }
        let mut yface = vec![0.0; grid.nv()];
        let mut vert = vec![0.0; grid.nvert()];
        for j in 0..=ny {
            for i in 0..nx {
                yface[grid.yv(i, j)] = line(i as f64 * dx, j as f64 * dx, true);
            }
            for i in 0..=nx {
                vert[grid.vx(i, j)] = f64::from(u8::from(inside(i as f64 * dx, j as f64 * dx)));
            }
        }
        Self {
            cell,
            xface,
            yface,
            vert,
            x_first: true,
        }
    }

    /// One conservative advection step of φ by the MAC velocity (u, v) over `dt`:
    /// two sweeps, in alternating order. Needs max(|u|, |v|) Δt < Δx; the wall faces carry
    /// no flux whatever velocity is stored there. `limit`: the bound-limited profile (module
    /// doc: bound-preserving, φ ∈ [0, 1]), still exactly conservative.
    pub fn advect(
        &mut self,
        grid: &Grid,
        u: &[f64],
        v: &[f64],
        dt: f64,
        limit: bool,
        s: &mut Csl2Scratch,
    ) {
        if self.x_first {
            self.sweep_x(grid, u, dt, limit, s);
            self.sweep_y(grid, v, dt, limit, s);
        } else {
            self.sweep_y(grid, v, dt, limit, s);
            self.sweep_x(grid, u, dt, limit, s);
        }
        self.x_first = !self.x_first;
    }

    fn sweep_x(&mut self, grid: &Grid, u: &[f64], dt: f64, limit: bool, s: &mut Csl2Scratch) {
        let (nx, ny) = (grid.nx, grid.ny);
        let per = grid.periodic_x;
        let c = dt / grid.dx;
        let lu = grid.u_layout();
        // (cell averages, x-face values) along each row of cells
        for j in 0..ny {
            load(&mut s.cells, (0..nx).map(|i| self.cell[grid.c(i, j)]));
            load(&mut s.faces, (0..=nx).map(|i| self.xface[grid.xu(i, j)]));
            load(&mut s.vel, (0..=nx).map(|i| u[grid.xu(i, j)]));
            line(s, c, per, limit);
            for i in 0..nx {
                self.cell[grid.c(i, j)] = s.cells[i];
            }
            for i in 0..=nx {
                self.xface[grid.xu(i, j)] = s.faces[i];
            }
        }
        // (y-face averages, vertex values) along each row of vertices; u at a vertex is the
        // mean of the two x-faces above and below it (ghosts by the wall parity)
        for j in 0..=ny {
            let (jj, nxi) = (j as isize, nx as isize);
            load(&mut s.cells, (0..nx).map(|i| self.yface[grid.yv(i, j)]));
            load(&mut s.faces, (0..=nx).map(|i| self.vert[grid.vx(i, j)]));
            load(
                &mut s.vel,
                (0..=nxi).map(|i| 0.5 * (lu.value(u, i, jj - 1) + lu.value(u, i, jj))),
            );
            line(s, c, per, limit);
            for i in 0..nx {
                self.yface[grid.yv(i, j)] = s.cells[i];
            }
            for i in 0..=nx {
                self.vert[grid.vx(i, j)] = s.faces[i];
            }
        }
    }

    fn sweep_y(&mut self, grid: &Grid, v: &[f64], dt: f64, limit: bool, s: &mut Csl2Scratch) {
        let (nx, ny) = (grid.nx, grid.ny);
        let c = dt / grid.dx;
        let lv = grid.v_layout();
        // (cell averages, y-face values) along each column of cells
        for i in 0..nx {
            load(&mut s.cells, (0..ny).map(|j| self.cell[grid.c(i, j)]));
            load(&mut s.faces, (0..=ny).map(|j| self.yface[grid.yv(i, j)]));
            load(&mut s.vel, (0..=ny).map(|j| v[grid.yv(i, j)]));
            line(s, c, false, limit);
            for j in 0..ny {
                self.cell[grid.c(i, j)] = s.cells[j];
            }
            for j in 0..=ny {
                self.yface[grid.yv(i, j)] = s.faces[j];
            }
        }
        // (x-face averages, vertex values) along each column of vertices
        let columns = if grid.periodic_x { nx } else { nx + 1 };
        for i in 0..columns {
            let ii = i as isize;
            load(&mut s.cells, (0..ny).map(|j| self.xface[grid.xu(i, j)]));
            load(&mut s.faces, (0..=ny).map(|j| self.vert[grid.vx(i, j)]));
            load(
                &mut s.vel,
                (0..=ny as isize).map(|j| 0.5 * (lv.value(v, ii - 1, j) + lv.value(v, ii, j))),
            );
            line(s, c, false, limit);
            for j in 0..ny {
                self.xface[grid.xu(i, j)] = s.cells[j];
            }
            for j in 0..=ny {
                self.vert[grid.vx(i, j)] = s.faces[j];
            }
        }
        if grid.periodic_x {
            for j in 0..ny {
                self.xface[grid.xu(nx, j)] = self.xface[grid.xu(0, j)];
            }
            for j in 0..=ny {
                self.vert[grid.vx(nx, j)] = self.vert[grid.vx(0, j)];
            }
        }
    }

    /// Σ cell averages × dx² (m², the material area).
    pub fn area(&self, grid: &Grid) -> f64 {
        self.cell.iter().sum::<f64>() * grid.dx * grid.dx
    }
}

fn load(buf: &mut Vec<f64>, it: impl Iterator<Item = f64>) {
    buf.clear();
    buf.extend(it);
}

/// ∫₀^ζ f of the CSL2 parabola of a cell (f_L, f_R, average r), in units of the cell length.
#[inline]
fn integral(fl: f64, fr: f64, r: f64, z: f64) -> f64 {
    let a = 6.0 * r - 4.0 * fl - 2.0 * fr;
    let b = 3.0 * fl + 3.0 * fr - 6.0 * r;
    ((b / 3.0 * z + 0.5 * a) * z + fl) * z
}

/// The CSL2 parabola of a cell at ζ.
#[inline]
fn value(fl: f64, fr: f64, r: f64, z: f64) -> f64 {
    let a = 6.0 * r - 4.0 * fl - 2.0 * fr;
    let b = 3.0 * fl + 3.0 * fr - 6.0 * r;
    (b * z + a) * z + fl
}

/// The bound-preserving limiter (Zhang & Shu, J. Comput. Phys. 229 (2010) 3091, applied to
/// the CSL2 parabola): the profile scaled about its average, r + θ (f − r), with the largest
/// θ ≤ 1 that keeps it within [`lo`, `hi`] over the whole cell; an average on or outside the
/// bounds gives the flat profile. The average is unchanged.
#[inline]
fn bound_limit(fl: f64, fr: f64, r: f64, lo: f64, hi: f64) -> (f64, f64) {
    if r <= lo || r >= hi {
        return (r, r);
    }
    let a = 6.0 * r - 4.0 * fl - 2.0 * fr;
    let b = 3.0 * fl + 3.0 * fr - 6.0 * r;
    let (mut fmin, mut fmax) = (fl.min(fr), fl.max(fr));
    if b != 0.0 {
        let z = -a / (2.0 * b);
        if z > 0.0 && z < 1.0 {
            let fz = fl - a * a / (4.0 * b);
            fmin = fmin.min(fz);
            fmax = fmax.max(fz);
        }
    }
    let mut theta: f64 = 1.0;
    if fmax > hi {
        theta = theta.min((hi - r) / (fmax - r));
    }
    if fmin < lo {
        theta = theta.min((r - lo) / (r - fmin));
    }
    (r + theta * (fl - r), r + theta * (fr - r))
}

/// The limited end values of every cell's profile into `s.prof`.
fn limit_profiles(s: &mut Csl2Scratch) {
    s.prof.clear();
    for m in 0..s.cells.len() {
        s.prof.push(bound_limit(
            s.faces[m],
            s.faces[m + 1],
            s.cells[m],
            0.0,
            1.0,
        ));
    }
}

/// One 1D CSL2 step on the line held in the scratch: n cells, n + 1 boundary values and
/// velocities; `c` = Δt/Δx. Periodic: boundary n is boundary 0. Otherwise boundaries 0 and n
/// are walls (no flux). `limit`: fluxes and new boundary values from the bound-limited profile.
fn line(s: &mut Csl2Scratch, c: f64, periodic: bool, limit: bool) {
    let n = s.cells.len();
    debug_assert_eq!(s.faces.len(), n + 1);
    if limit {
        limit_profiles(s);
    }
    let ends = |s: &Csl2Scratch, m: usize| -> (f64, f64) {
        if limit {
            s.prof[m]
        } else {
            (s.faces[m], s.faces[m + 1])
        }
    };
    s.flux.clear();
    s.flux.resize(n + 1, 0.0);
    s.newf.clear();
    s.newf.extend_from_slice(&s.faces);
    let cell = |m: isize| -> usize { m.rem_euclid(n as isize) as usize };
    let last = if periodic { n } else { n + 1 };
    for k in 0..last {
        let wall = !periodic && (k == 0 || k == n);
        let vel = if wall { 0.0 } else { s.vel[k] };
        // ∂u/∂x at the boundary, central (one-sided at a wall)
        let dudx = if periodic {
            let up = s.vel[k + 1];
            let dn = if k == 0 { s.vel[n - 1] } else { s.vel[k - 1] };
            0.5 * (up - dn)
        } else if k == 0 {
            s.vel[1] - 0.0
        } else if k == n {
            0.0 - s.vel[n - 1]
        } else {
            0.5 * (s.vel[k + 1] - s.vel[k - 1])
        } * c;
        let sigma = vel.abs() * c;
        let (fd, flux) = if vel > 0.0 {
            let m = cell(k as isize - 1);
            let (fl, fr) = ends(s, m);
            let r = s.cells[m];
            let z = 1.0 - sigma;
            (value(fl, fr, r, z), r - integral(fl, fr, r, z))
        } else if vel < 0.0 {
            let m = cell(k as isize);
            let (fl, fr) = ends(s, m);
            let r = s.cells[m];
            (value(fl, fr, r, sigma), -integral(fl, fr, r, sigma))
        } else {
            (s.faces[k], 0.0)
        };
        s.newf[k] = fd * (1.0 - dudx);
        s.flux[k] = flux;
    }
    if periodic {
        s.flux[n] = s.flux[0];
        s.newf[n] = s.newf[0];
    }
    for m in 0..n {
        s.cells[m] += s.flux[m] - s.flux[m + 1];
    }
    std::mem::swap(&mut s.faces, &mut s.newf);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Boundary;

    #[test]
    fn parabola_has_the_average_and_end_values() {
        // Cost: nothing. Reference: the three conditions that define the CSL2 profile.
        let (fl, fr, r) = (0.2, 0.9, 0.7);
        assert!((value(fl, fr, r, 0.0) - fl).abs() < 1e-15);
        assert!((value(fl, fr, r, 1.0) - fr).abs() < 1e-15);
        assert!((integral(fl, fr, r, 1.0) - r).abs() < 1e-15);
    }

    #[test]
    fn uniform_translation_conserves_and_moves_a_block() {
        // Cost: nothing. Reference: exact conservation (telescoping fluxes) and the block's
        // centroid moving by U t (to 0.01 cell: the flux form moves it only approximately).
        let grid = Grid {
            nx: 40,
            ny: 40,
            dx: 1.0,
            periodic_x: false,
            boundary: Boundary::FreeSlip,
        };
        let mut phi = Csl2::from_indicator(
            &grid,
            |x, y| (10.0..20.0).contains(&x) && (10.0..20.0).contains(&y),
            4,
        );
        let (nu, nv) = (grid.nu(), grid.nv());
        let u = vec![0.5; nu];
        let v = vec![0.25; nv];
        let a0 = phi.area(&grid);
        let mut s = Csl2Scratch::default();
        for _ in 0..20 {
            phi.advect(&grid, &u, &v, 0.8, false, &mut s);
        }
        let a1 = phi.area(&grid);
        assert!(((a1 - a0) / a0).abs() < 1e-13, "{a0} {a1}");
        let (mut mx, mut my) = (0.0, 0.0);
        for j in 0..40 {
            for i in 0..40 {
                let w = phi.cell[grid.c(i, j)];
                mx += w * (i as f64 + 0.5);
                my += w * (j as f64 + 0.5);
            }
        }
        let (mx, my) = (mx / a1, my / a1);
        assert!((mx - (15.0 + 8.0)).abs() < 1e-2, "{mx}");
        assert!((my - (15.0 + 4.0)).abs() < 1e-2, "{my}");
    }

    /// Runs `steps` 1D CSL2 steps of a square wave (periodic, uniform velocity, Courant 0.37);
    /// returns (min, max, Σ) of the cell averages.
    fn square_wave(limit: bool, steps: usize) -> (f64, f64, f64) {
        let n = 64;
        let mut s = Csl2Scratch {
            cells: (0..n)
                .map(|m| f64::from(u8::from((20..30).contains(&m))))
                .collect(),
            faces: (0..=n)
                .map(|k| f64::from(u8::from((20..=30).contains(&k))))
                .collect(),
            vel: vec![1.0; n + 1],
            ..Default::default()
        };
        for _ in 0..steps {
            line(&mut s, 0.37, true, limit);
        }
        let lo = s.cells.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = s.cells.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (lo, hi, s.cells.iter().sum())
    }

    #[test]
    fn limiter_keeps_a_square_wave_bounded_and_conserved() {
        // Cost: nothing (300 steps of 64 cells). Reference: a monotone 1D scheme at Courant
        // number ≤ 1 creates no new extrema (Colella & Woodward 1984); the unlimited CSL2 does
        // (the check that this test can fail), both conserve Σ exactly (telescoping fluxes).
        let (lo, hi, sum) = square_wave(false, 300);
        assert!(
            lo < -1e-3 || hi > 1.0 + 1e-3,
            "unlimited CSL2 stayed in [{lo}, {hi}]"
        );
        assert!((sum - 10.0).abs() < 1e-12, "{sum}");
        let (lo, hi, sum) = square_wave(true, 300);
        assert!(
            lo >= -1e-14 && hi <= 1.0 + 1e-14,
            "limited CSL2 in [{lo}, {hi}]"
        );
        assert!((sum - 10.0).abs() < 1e-12, "{sum}");
    }

    #[test]
    fn limited_profile_keeps_the_average_and_the_bounds() {
        // Cost: nothing. Reference: the limiter's two conditions (Zhang & Shu 2010): the
        // scaled parabola keeps the cell's average and lies within [0, 1]; a profile already
        // within the bounds is not touched (θ = 1), an average at a bound gives the flat one.
        for &(fl, fr, r) in &[
            (0.0, 1.0, 0.9),
            (0.0, 1.0, 0.1),
            (0.2, 0.6, 0.4),
            (0.0, 0.0, 0.5),
        ] {
            let (a, b) = bound_limit(fl, fr, r, 0.0, 1.0);
            assert!((integral(a, b, r, 1.0) - r).abs() < 1e-14);
            let vals: Vec<f64> = (0..=1000)
                .map(|k| value(a, b, r, k as f64 / 1000.0))
                .collect();
            assert!(
                vals.iter().all(|&f| (-1e-14..=1.0 + 1e-14).contains(&f)),
                "({fl}, {fr}, {r}) → ({a}, {b}) leaves [0, 1]"
            );
        }
        assert_eq!(bound_limit(0.2, 0.6, 0.4, 0.0, 1.0), (0.2, 0.6));
        assert_eq!(bound_limit(0.9, 1.2, 1.0, 0.0, 1.0), (1.0, 1.0));
    }
}
