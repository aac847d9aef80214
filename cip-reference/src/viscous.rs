//! Implicit viscous step (backward Euler) with the full variable-viscosity stress, on the MAC
//! grid:
//!
//! ```text
//! ρ (u* − uⁿ) / Δt = ∇·(2 η ε̇(u*)) + ρ g − ∇pⁿ⁻¹
//! ```
//!
//! Units: η in Pa·s, ρ in kg/m³, u in m/s. The old pressure gradient is put in (and taken out
//! again before the projection, which then solves for the whole pressure) so that a fluid at
//! rest in hydrostatic balance gives u* = 0 exactly: gravity never passes through the viscous
//! operator unbalanced (otherwise the no-slip side walls would brake the free fall of the
//! predictor and the projection would leave spurious currents of order gΔt).
//!
//! The operator is the Hessian of the discrete dissipation
//!
//! ```text
//! E = Σ_cells η_c (ε̇xx² + ε̇yy²) dx² + Σ_vertices w ½ η_v (∂u/∂y + ∂v/∂x)² dx²
//! ```
//!
//! with ε̇xx, ε̇yy at the cell centres (cell viscosity η_c) and the shear at the vertices
//! (η_v the harmonic mean of the touching cells, see [`crate::bingham::vertex_viscosity`]),
//! w = 1 inside, ½ on a wall, ¼ in a corner; wall ghosts by the no-slip/free-slip parity
//! (no-slip: ∂u/∂y = 2u/dx at the wall, free-slip: no shear). So the matrix
//! ρ/Δt I + ∂²E/∂u² is symmetric positive definite, u and v coupled through the shear term
//! (for constant η it reduces to the Laplacian form). It is solved by CG, warm-started from
//! uⁿ, to ‖r‖₂ ≤ tol (‖ρuⁿ/Δt‖₂ + ‖ρg‖₂), preconditioned block-diagonally: one aggregation
//! multigrid V-cycle ([`crate::multigrid`]) on the five-point u–u part and one on the v–v
//! part (the first version used IC(0) on the whole matrix: ~60 iterations at 500 × 200 with
//! η_max = 1e5 Pa·s, growing with √(η_max Δt / (ρ dx²)), and serial triangular solves).

use crate::grid::Grid;
use crate::multigrid::Multigrid;
use crate::pcg::{dot, pcg_with, Csr, IterationBytes, PcgWork, Preconditioner, SolveInfo};

const NONE: u32 = u32::MAX;

/// The coupled (u, v) viscous system, its preconditioner and work space.
#[derive(Debug, Clone, Default)]
pub struct ViscousSolver {
    a: Csr,
    mg_u: Multigrid,
    mg_v: Multigrid,
    lattice_u: Lattice,
    lattice_v: Lattice,
    w: PcgWork,
    b: Vec<f64>,
    x: Vec<f64>,
    tmp: Vec<f64>,
    partial: Vec<f64>,
    /// Unknown number of each u node (NONE on walls and periodic duplicates).
    map_u: Vec<u32>,
    /// Unknown number of each v node (NONE on walls).
    map_v: Vec<u32>,
    /// MAC index of each unknown; u unknowns first, then v.
    mac: Vec<u32>,
    /// Number of u unknowns.
    n_u: usize,
    /// Every term of the dissipation in [`ViscousSolver::for_each_term`]'s order, with the
    /// matrix entries it adds to: the assembly is then one pass over these, no search.
    terms: Vec<TermEntries>,
    /// (position in the matrix values, c_p c_q) of each term's entries, term after term;
    /// c_p c_q ∈ {0, ±1, ±2, ±4} is exact in f32, which halves the map (8 bytes an entry,
    /// about 19 MB at 500 × 200).
    entries: Vec<(u32, f32)>,
}

/// A term's viscosity source and the range of its entries in `ViscousSolver::entries`.
#[derive(Debug, Clone, Copy)]
struct TermEntries {
    /// Vertex (true, κ = ½ w η_v) or cell (false, κ = η_c) term.
    vertex: bool,
    /// Vertex or cell index.
    k: u32,
    /// The vertex weight w (1 inside, ½ on a wall, ¼ in a corner).
    w: f64,
    /// Number of entries (t.n², at most 16).
    n: u8,
}

/// A term κ (Σ c_k x_k)² of the dissipation: up to four (unknown, coefficient) pairs.
#[derive(Debug, Clone, Copy, Default)]
struct Term {
    n: usize,
    id: [u32; 4],
    c: [f64; 4],
}

impl Term {
    fn push(&mut self, e: Option<(u32, f64)>, sign: f64) {
        if let Some((id, c)) = e {
            let c = sign * c;
            for k in 0..self.n {
                if self.id[k] == id {
                    self.c[k] += c;
                    return;
                }
            }
            self.id[self.n] = id;
            self.c[self.n] = c;
            self.n += 1;
        }
    }
}

impl ViscousSolver {
    /// The traffic of one CG iteration: the product with the matrix, one V-cycle on each
    /// velocity component's lattice, the CG's vector passes.
    pub fn iteration_bytes(&self) -> IterationBytes {
        let (u, v) = (&self.mg_u, &self.mg_v);
        IterationBytes::cg(
            self.a.n,
            [self.a.matvec_bytes(), self.a.storage_bytes()],
            [
                u.cycle_bytes() + v.cycle_bytes(),
                u.storage_bytes() + v.storage_bytes(),
            ],
        )
    }

    /// The unknown numbering and matrix pattern of `grid`.
    pub fn new(grid: &Grid) -> Self {
        let (nx, ny) = (grid.nx, grid.ny);
        let mut map_u = vec![NONE; grid.nu()];
        let mut map_v = vec![NONE; grid.nv()];
        let mut mac = Vec::new();
        for j in 0..ny {
            for i in 0..=nx {
                if !grid.u_fixed(i) {
                    map_u[grid.xu(i, j)] = mac.len() as u32;
                    mac.push(grid.xu(i, j) as u32);
                }
            }
        }
        let n_u = mac.len();
        for j in 0..=ny {
            for i in 0..nx {
                if !grid.v_fixed(j) {
                    map_v[grid.yv(i, j)] = mac.len() as u32;
                    mac.push(grid.yv(i, j) as u32);
                }
            }
        }
        let n = mac.len();
        let mut s = Self {
            map_u,
            map_v,
            mac,
            n_u,
            b: vec![0.0; n],
            x: vec![0.0; n],
            tmp: vec![0.0; n],
            ..Default::default()
        };
        let mut rows: Vec<Vec<u32>> = vec![Vec::new(); n];
        s.for_each_term(grid, |_, t| {
            for a in 0..t.n {
                for b in 0..t.n {
                    rows[t.id[a] as usize].push(t.id[b]);
                }
            }
        });
        s.a = Csr::from_pattern_padded(rows);
        let (mut terms, mut entries) = (Vec::new(), Vec::new());
        s.for_each_term(grid, |(vertex, k, w), t| {
            for p in 0..t.n {
                for q in 0..t.n {
                    let pos = s.a.pos(t.id[p] as usize, t.id[q] as usize);
                    // c ∈ {0, ±1, ±2}: (h c_p) c_q = h (c_p c_q) exactly
                    let cc = t.c[p] * t.c[q];
                    debug_assert_eq!(f64::from(cc as f32), cc);
                    entries.push((pos as u32, cc as f32));
                }
            }
            terms.push(TermEntries {
                vertex,
                k: k as u32,
                w,
                n: (t.n * t.n) as u8,
            });
        });
        s.terms = terms;
        s.entries = entries;
        s.lattice_u = Lattice::new(
            if grid.periodic_x { nx } else { nx - 1 },
            ny,
            grid.periodic_x,
            0,
        );
        s.lattice_v = Lattice::new(nx, ny - 1, grid.periodic_x, n_u);
        s.mg_u = Multigrid::new(s.lattice_u.w, s.lattice_u.h, grid.periodic_x);
        s.mg_v = Multigrid::new(s.lattice_v.w, s.lattice_v.h, grid.periodic_x);
        s
    }

    /// u(i, j) as an (unknown, coefficient) pair, ghosts included; None on a wall face.
    #[inline]
    fn u_lin(&self, grid: &Grid, i: isize, j: isize) -> Option<(u32, f64)> {
        let (nx, ny) = (grid.nx as isize, grid.ny as isize);
        let i = if grid.periodic_x {
            i.rem_euclid(nx)
        } else if i <= 0 || i >= nx {
            return None;
        } else {
            i
        };
        let s = grid.boundary.parity();
        let (j, c) = if j < 0 {
            (0, s)
        } else if j >= ny {
            (ny - 1, s)
        } else {
            (j, 1.0)
        };
        let id = self.map_u[grid.xu(i as usize, j as usize)];
        debug_assert_ne!(id, NONE);
        Some((id, c))
    }

    /// v(i, j) as an (unknown, coefficient) pair, ghosts included; None on a wall face.
    #[inline]
    fn v_lin(&self, grid: &Grid, i: isize, j: isize) -> Option<(u32, f64)> {
        let (nx, ny) = (grid.nx as isize, grid.ny as isize);
        if j <= 0 || j >= ny {
            return None;
        }
        let s = grid.boundary.parity();
        let (i, c) = if grid.periodic_x {
            (i.rem_euclid(nx), 1.0)
        } else if i < 0 {
            (0, s)
        } else if i >= nx {
            (nx - 1, s)
        } else {
            (i, 1.0)
        };
        let id = self.map_v[grid.yv(i as usize, j as usize)];
        debug_assert_ne!(id, NONE);
        Some((id, c))
    }

    /// Calls `f(viscosity source, term)` for every term of the dissipation; the source is
    /// `(false, cell index, 1)` for cell terms (κ = η_c) and `(true, vertex index, w)` for
    /// vertex terms (κ = ½ w η_v).
    fn for_each_term(&self, grid: &Grid, mut f: impl FnMut((bool, usize, f64), &Term)) {
        let (nx, ny) = (grid.nx, grid.ny);
        for j in 0..ny {
            for i in 0..nx {
                let (ii, jj) = (i as isize, j as isize);
                let mut t = Term::default();
                t.push(self.u_lin(grid, ii + 1, jj), 1.0);
                t.push(self.u_lin(grid, ii, jj), -1.0);
                if t.n > 0 {
                    f((false, grid.c(i, j), 1.0), &t);
                }
                let mut t = Term::default();
                t.push(self.v_lin(grid, ii, jj + 1), 1.0);
                t.push(self.v_lin(grid, ii, jj), -1.0);
                if t.n > 0 {
                    f((false, grid.c(i, j), 1.0), &t);
                }
            }
        }
        let ni = if grid.periodic_x { nx } else { nx + 1 };
        for j in 0..=ny {
            for i in 0..ni {
                let (ii, jj) = (i as isize, j as isize);
                let mut t = Term::default();
                t.push(self.u_lin(grid, ii, jj), 1.0);
                t.push(self.u_lin(grid, ii, jj - 1), -1.0);
                t.push(self.v_lin(grid, ii, jj), 1.0);
                t.push(self.v_lin(grid, ii - 1, jj), -1.0);
                // drop zero coefficients (free-slip ghosts cancel)
                let mut k = 0;
                while k < t.n {
                    if t.c[k] == 0.0 {
                        t.n -= 1;
                        t.id[k] = t.id[t.n];
                        t.c[k] = t.c[t.n];
                    } else {
                        k += 1;
                    }
                }
                if t.n == 0 {
                    continue;
                }
                let on_x = !grid.periodic_x && (i == 0 || i == nx);
                let on_y = j == 0 || j == ny;
                let w = match (on_x, on_y) {
                    (false, false) => 1.0,
                    (true, true) => 0.25,
                    _ => 0.5,
                };
                f((true, grid.vx(i, j), w), &t);
            }
        }
    }

    /// Fills and factorises ρ/Δt + ∂²E/∂u² for the face densities, cell and vertex
    /// viscosities.
    pub fn assemble(
        &mut self,
        grid: &Grid,
        rho_u: &[f64],
        rho_v: &[f64],
        eta_c: &[f64],
        eta_n: &[f64],
        dt: f64,
    ) {
        let mut a = std::mem::take(&mut self.a);
        a.val.iter_mut().for_each(|x| *x = 0.0);
        let inv_dx2 = 1.0 / (grid.dx * grid.dx);
        let mut e = 0;
        for t in &self.terms {
            let k = t.k as usize;
            let kappa = if t.vertex {
                0.5 * t.w * eta_n[k]
            } else {
                eta_c[k]
            };
            let h = 2.0 * kappa * inv_dx2;
            let n = t.n as usize;
            for &(pos, cc) in &self.entries[e..e + n] {
                a.val[pos as usize] += h * f64::from(cc);
            }
            e += n;
        }
        for (k, &m) in self.mac.iter().enumerate() {
            let rho = if k < self.n_u {
                rho_u[m as usize]
            } else {
                rho_v[m as usize]
            };
            a.val[a.diag[k]] += rho / dt;
        }
        self.a = a;
        // the two components' hierarchies are independent: built side by side
        let (a, lu, lv) = (&self.a, &mut self.lattice_u, &mut self.lattice_v);
        let (mu, mv) = (&mut self.mg_u, &mut self.mg_v);
        rayon::join(|| lu.extract(a, mu), || lv.extract(a, mv));
    }

    /// Solves for (u*, v*) in place: the right-hand side ρuⁿ/Δt + ρg − ∇p from the current
    /// (u, v), the densities and the old pressure `p`; the initial guess is uⁿ.
    pub fn solve(
        &mut self,
        grid: &Grid,
        rho_u: &[f64],
        rho_v: &[f64],
        p: &[f64],
        gravity: [f64; 2],
        dt: f64,
        u: &mut [f64],
        v: &mut [f64],
        tol: f64,
        max_iter: usize,
    ) -> SolveInfo {
        let nx = grid.nx;
        let dx = grid.dx;
        for (k, &m) in self.mac.iter().enumerate() {
            let m = m as usize;
            let (rho, vel, g) = if k < self.n_u {
                (rho_u[m], u[m], gravity[0])
            } else {
                (rho_v[m], v[m], gravity[1])
            };
            self.x[k] = vel;
            self.b[k] = rho * vel / dt;
            self.tmp[k] = rho * g;
        }
        let s1 = dot(&self.b, &self.b, &mut self.partial).sqrt();
        let s2 = dot(&self.tmp, &self.tmp, &mut self.partial).sqrt();
        for (k, &m) in self.mac.iter().enumerate() {
            let m = m as usize;
            let dp = if k < self.n_u {
                let (i, j) = (m % (nx + 1), m / (nx + 1));
                let left = if i == 0 { nx - 1 } else { i - 1 };
                p[grid.c(i % nx, j)] - p[grid.c(left, j)]
            } else {
                let (i, j) = (m % nx, m / nx);
                p[grid.c(i, j)] - p[grid.c(i, j - 1)]
            };
            self.b[k] += self.tmp[k] - dp / dx;
        }
        let scale = s1 + s2;
        let info = if scale > 0.0 {
            pcg_with(
                &self.a,
                &mut BlockMg {
                    n_u: self.n_u,
                    mu: &mut self.mg_u,
                    mv: &mut self.mg_v,
                },
                &self.b,
                &mut self.x,
                tol,
                scale,
                max_iter,
                &mut self.w,
            )
        } else {
            self.x.iter_mut().for_each(|x| *x = 0.0);
            SolveInfo {
                iterations: 0,
                residual: 0.0,
                converged: true,
            }
        };
        for (k, &m) in self.mac.iter().enumerate() {
            if k < self.n_u {
                u[m as usize] = self.x[k];
            } else {
                v[m as usize] = self.x[k];
            }
        }
        if grid.periodic_x {
            for j in 0..grid.ny {
                u[grid.xu(nx, j)] = u[grid.xu(0, j)];
            }
        }
        info
    }

    /// Number of unknowns (u and v).
    pub fn unknowns(&self) -> usize {
        self.mac.len()
    }

    /// Applies the assembled matrix, (ρ/Δt + ∂²E/∂u²), to the MAC field (u, v), written to
    /// (out_u, out_v) on the unknown faces (wall faces and duplicates untouched). Allocates:
    /// for tests and diagnostics, not for the step.
    pub fn apply(&self, u: &[f64], v: &[f64], out_u: &mut [f64], out_v: &mut [f64]) {
        let x: Vec<f64> = self
            .mac
            .iter()
            .enumerate()
            .map(|(k, &m)| {
                if k < self.n_u {
                    u[m as usize]
                } else {
                    v[m as usize]
                }
            })
            .collect();
        let mut y = vec![0.0; x.len()];
        self.a.matvec(&x, &mut y);
        for (k, &m) in self.mac.iter().enumerate() {
            if k < self.n_u {
                out_u[m as usize] = y[k];
            } else {
                out_v[m as usize] = y[k];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Boundary;

    #[test]
    fn assembly_from_the_term_map_equals_assembly_by_search() {
        // Cost: ~5 ms. Reference: the matrix built term by term, each entry found by its
        // (row, column) in the pattern (the assembly before the term map); the same
        // contributions in the same order, so the same bits, on walls of both kinds and with
        // the periodic wrap, for random viscosities and densities.
        let mut rnd = crate::xorshift(0x2545_f491_4f6c_dd1d);
        for (nx, periodic_x, boundary) in [
            (9, false, Boundary::NoSlip),
            (9, false, Boundary::FreeSlip),
            (9, true, Boundary::NoSlip),
            (9, true, Boundary::FreeSlip),
            (2, true, Boundary::NoSlip),
        ] {
            let grid = Grid {
                nx,
                ny: 6,
                dx: 0.1,
                periodic_x,
                boundary,
            };
            let mut s = ViscousSolver::new(&grid);
            let rho_u: Vec<f64> = (0..grid.nu()).map(|_| 1.0 + 2000.0 * rnd()).collect();
            let rho_v: Vec<f64> = (0..grid.nv()).map(|_| 1.0 + 2000.0 * rnd()).collect();
            let eta_c: Vec<f64> = (0..grid.cells()).map(|_| 1e5 * rnd()).collect();
            let eta_n: Vec<f64> = (0..grid.nvert()).map(|_| 1e5 * rnd()).collect();
            let dt = 1e-3;
            s.assemble(&grid, &rho_u, &rho_v, &eta_c, &eta_n, dt);
            let mut want = vec![0.0; s.a.val.len()];
            let inv_dx2 = 1.0 / (grid.dx * grid.dx);
            s.for_each_term(&grid, |(vertex, k, w), t| {
                let kappa = if vertex { 0.5 * w * eta_n[k] } else { eta_c[k] };
                let h = 2.0 * kappa * inv_dx2;
                for p in 0..t.n {
                    for q in 0..t.n {
                        want[s.a.pos(t.id[p] as usize, t.id[q] as usize)] += h * t.c[p] * t.c[q];
                    }
                }
            });
            for (k, &m) in s.mac.iter().enumerate() {
                let rho = if k < s.n_u {
                    rho_u[m as usize]
                } else {
                    rho_v[m as usize]
                };
                want[s.a.diag[k]] += rho / dt;
            }
            for (p, (a, b)) in s.a.val.iter().zip(&want).enumerate() {
                assert_eq!(
                    a.to_bits(),
                    b.to_bits(),
                    "{periodic_x} {boundary:?} entry {p}"
                );
            }
            if nx > 2 {
                assert_eq!(s.a.width, 9, "rows padded to the interior's nine entries");
            }
            // the lattices' face coefficients, each found by a search of its row as before
            for l in [&s.lattice_u, &s.lattice_v] {
                let (w, h, o) = (l.w, l.h, l.offset);
                let entry = |k: usize, nb: usize| -s.a.val[s.a.pos(k, nb)];
                for b in 0..h {
                    for i in 0..=w {
                        let wall = !l.periodic && (i == 0 || i == w);
                        let want = if wall || i == w || (l.periodic && w < 2) {
                            0.0
                        } else {
                            let k = o + i + w * b;
                            let west = if i == 0 { o + w - 1 + w * b } else { k - 1 };
                            let c = entry(k, west);
                            if l.periodic && w == 2 {
                                0.5 * c
                            } else {
                                c
                            }
                        };
                        assert_eq!(
                            l.kx[i + (w + 1) * b].to_bits(),
                            want.to_bits(),
                            "kx {i} {b}"
                        );
                    }
                }
                for b in 1..h {
                    for i in 0..w {
                        let k = o + i + w * b;
                        assert_eq!(l.ky[i + w * b].to_bits(), entry(k, k - w).to_bits(), "ky");
                    }
                }
            }
        }
    }

    /// Max error of K u against 2η(π/L)² u for the Taylor–Green field on an n × n grid.
    fn taylor_green_error(n: usize) -> (f64, f64) {
        let l = 1.0;
        let grid = Grid {
            nx: n,
            ny: n,
            dx: l / n as f64,
            periodic_x: false,
            boundary: Boundary::FreeSlip,
        };
        let k = std::f64::consts::PI / l;
        let (eta, dt) = (2.0, 1e30);
        let mut s = ViscousSolver::new(&grid);
        let rho_u = vec![1.0; grid.nu()];
        let rho_v = vec![1.0; grid.nv()];
        let eta_c = vec![eta; grid.cells()];
        let eta_n = vec![eta; grid.nvert()];
        s.assemble(&grid, &rho_u, &rho_v, &eta_c, &eta_n, dt);
        // the matrix is symmetric (the rows' padding, zeros in the diagonal's column after
        // the row's own entries, left out)
        for i in 0..s.a.n {
            for p in s.a.row_ptr[i]..s.a.row_ptr[i + 1] {
                let j = s.a.col[p] as usize;
                if j == i && p != s.a.diag[i] {
                    assert_eq!(s.a.val[p], 0.0, "padding stays zero");
                    continue;
                }
                assert!(
                    (s.a.val[p] - s.a.val[s.a.pos(j, i)]).abs() < 1e-9 * s.a.val[p].abs().max(1.0)
                );
            }
        }
        let lu = grid.u_layout();
        let lv = grid.v_layout();
        let mut u = vec![0.0; grid.nu()];
        let mut v = vec![0.0; grid.nv()];
        for j in 0..grid.ny {
            for i in 0..=grid.nx {
                let [x, y] = lu.position(i, j);
                u[grid.xu(i, j)] = (k * x).sin() * (k * y).cos();
            }
        }
        for j in 0..=grid.ny {
            for i in 0..grid.nx {
                let [x, y] = lv.position(i, j);
                v[grid.yv(i, j)] = -(k * x).cos() * (k * y).sin();
            }
        }
        let (mut ou, mut ov) = (vec![0.0; grid.nu()], vec![0.0; grid.nv()]);
        s.apply(&u, &v, &mut ou, &mut ov);
        let c = 2.0 * eta * k * k;
        let mut e: f64 = 0.0;
        for j in 0..grid.ny {
            for i in 1..grid.nx {
                e = e.max((ou[grid.xu(i, j)] - c * u[grid.xu(i, j)]).abs());
            }
        }
        for j in 1..grid.ny {
            for i in 0..grid.nx {
                e = e.max((ov[grid.yv(i, j)] - c * v[grid.yv(i, j)]).abs());
            }
        }
        (e / c, grid.dx)
    }

    #[test]
    fn operator_is_minus_eta_laplacian_on_a_divergence_free_field() {
        // Cost: ~10 ms. Reference: for constant η and ∇·u = 0, −∇·(2ηε̇) = −η∇²u, and the
        // Taylor–Green field (sin kx cos ky, −cos kx sin ky), k = π/L, satisfies free-slip
        // walls on [0, L]² with −η∇²u = 2ηk² u; the discrete operator must converge to it at
        // second order (it exercises the normal-stress, shear and u–v coupling terms).
        let (e1, _) = taylor_green_error(16);
        let (e2, _) = taylor_green_error(32);
        let order = (e1 / e2).log2();
        println!("Taylor–Green operator: relative error {e1:.2e} (16²), {e2:.2e} (32²), order {order:.2}");
        assert!(e2 < 5e-3, "relative error {e2}");
        assert!(order > 1.8, "order {order} ({e1} → {e2})");
    }
}

/// The u or v unknowns as a lattice of `w` × `h` cells (row-major, starting at unknown
/// `offset`), with the buffers of its five-point part.
#[derive(Debug, Clone, Default)]
struct Lattice {
    w: usize,
    h: usize,
    periodic: bool,
    offset: usize,
    kx: Vec<f64>,
    ky: Vec<f64>,
    extra: Vec<f64>,
    /// Position in the matrix values of each x-face's and y-face's off-diagonal (NONE where
    /// the face coefficient is zero), found on the first extraction: the pattern is fixed.
    pos_x: Vec<u32>,
    pos_y: Vec<u32>,
    /// Whether `pos_x` and `pos_y` have been found.
    indexed: bool,
}

impl Lattice {
    fn new(w: usize, h: usize, periodic: bool, offset: usize) -> Self {
        Self {
            w,
            h,
            periodic,
            offset,
            kx: vec![0.0; (w + 1) * h],
            ky: vec![0.0; w * (h + 1)],
            extra: vec![0.0; w * h],
            pos_x: Vec::new(),
            pos_y: Vec::new(),
            indexed: false,
        }
    }

    /// Copies the five-point (same-component) part of `a` onto the lattice (face
    /// coefficients = −off-diagonals, extra diagonal = the rest of the diagonal) and sets
    /// up `mg` with it. The u–v coupling is left out: the block-diagonal preconditioner is
    /// spectrally equivalent to the full operator, with a bound independent of η and dx.
    fn extract(&mut self, a: &Csr, mg: &mut Multigrid) {
        let (w, h, o) = (self.w, self.h, self.offset);
        if !self.indexed {
            self.indexed = true;
            for b in 0..h {
                for i in 0..=w {
                    let wall = !self.periodic && (i == 0 || i == w);
                    self.pos_x
                        .push(if wall || i == w || (self.periodic && w < 2) {
                            NONE
                        } else {
                            let k = o + i + w * b;
                            let west = if i == 0 { o + w - 1 + w * b } else { k - 1 };
                            a.pos(k, west) as u32
                        });
                }
            }
            for b in 0..=h {
                for i in 0..w {
                    self.pos_y.push(if b == 0 || b == h {
                        NONE
                    } else {
                        let k = o + i + w * b;
                        a.pos(k, k - w) as u32
                    });
                }
            }
        }
        // periodic with two columns: west and east are one entry
        let half = if self.periodic && w == 2 { 0.5 } else { 1.0 };
        for (k, &p) in self.kx.iter_mut().zip(&self.pos_x) {
            *k = if p == NONE {
                0.0
            } else {
                let c = -a.val[p as usize];
                if half != 1.0 {
                    half * c
                } else {
                    c
                }
            };
        }
        for (k, &p) in self.ky.iter_mut().zip(&self.pos_y) {
            *k = if p == NONE { 0.0 } else { -a.val[p as usize] };
        }
        for b in 0..h {
            for i in 0..w {
                let k = o + i + w * b;
                let east = if i + 1 < w {
                    self.kx[i + 1 + (w + 1) * b]
                } else if self.periodic {
                    self.kx[(w + 1) * b]
                } else {
                    0.0
                };
                let off =
                    self.kx[i + (w + 1) * b] + east + self.ky[i + w * b] + self.ky[i + w * (b + 1)];
                self.extra[i + w * b] = (a.val[a.diag[k]] - off).max(0.0);
            }
        }
        mg.set(&self.kx, &self.ky, &self.extra);
    }
}

/// Block-diagonal preconditioner: one multigrid V-cycle on the u block, one on the v block.
struct BlockMg<'a> {
    n_u: usize,
    mu: &'a mut Multigrid,
    mv: &'a mut Multigrid,
}

impl Preconditioner for BlockMg<'_> {
    fn precondition(&mut self, r: &[f64], z: &mut [f64]) {
        let (ru, rv) = r.split_at(self.n_u);
        let (zu, zv) = z.split_at_mut(self.n_u);
        let (mu, mv) = (&mut *self.mu, &mut *self.mv);
        rayon::join(|| mu.apply(ru, zu), || mv.apply(rv, zv));
    }
}
