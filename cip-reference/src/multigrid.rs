//! Aggregation multigrid V-cycle for the five-point variable-coefficient Poisson operator of
//! the pressure projection, used as the preconditioner of CG (multigrid-preconditioned CG in
//! the manner of McAdams, Sifakis & Teran, SCA 2010; aggregation coarsening with Galerkin
//! coarse operators as in Braess, Computing 1995, and Vaněk et al.).
//!
//! The operator on every level is (A x)_c = Σ_f k_f (x_c − x_nb(f)) + e_c x_c, with a
//! coefficient k_f on every face between two cells (0 on walls) and an extra diagonal e_c ≥ 0
//! (the gauge pin of the pressure; the mass term ρ/Δt and the wall terms of a velocity
//! component in the viscous solve). Coarse cells
//! aggregate 2 × 2 fine cells (fewer at an odd edge); with prolongation P = piecewise constant
//! and restriction R = Pᵀ, the Galerkin operator RAP is again five-point: a coarse face
//! carries the sum of the fine faces it is made of, the faces inside an aggregate drop out,
//! the extra diagonals add up. So every level is SPD (a pin removes the constant null space) and
//! the coarsening is exact arithmetic on coefficients, robust to the density jumps (1 : 1667
//! for air and soil).
//!
//! The V-cycle smooths with red-black Gauss-Seidel, two sweeps before (red, black) and two
//! after (black, red); each colour pass is A-self-adjoint, so the cycle is a symmetric
//! positive definite preconditioner; the coarsest level (≤ 64 cells or no longer
//! coarsenable) is solved by dense Cholesky. The coarse correction is scaled by 1.5 (piecewise
//! constant interpolation under-corrects smooth errors by about half; any factor in (0, 2)
//! keeps the cycle SPD).
//!
//! **Layout.** The cycle's vectors and a copy of each level's operator are stored split by
//! colour (`Colour`): the red cells of a row side by side, then the black ones, so a colour
//! pass streams through its own coefficients (west, east, south, north, diagonal) and writes
//! its x in place, reading only the other colour's x (but for the two ends of a row of odd
//! nx across the periodic wrap, which share a colour and are updated Jacobi-wise, both from
//! the values before the pass, by one task); the interior of each row is a loop
//! without branches that the compiler vectorises, the ends of each row (walls, the periodic
//! wrap) and the first and last rows take the general form. Rows are done in parallel and no
//! task reads a value another task writes in the same pass, so any thread count gives the same bits, and the same
//! bits as the plain natural-layout cycle (a test keeps them equal). The first pass starts
//! from x = 0 without zeroing red (red = b / d; black is zeroed only for odd nx). Measured on the 500 × 200 two-phase level,
//! one V-cycle: 2.53 ms on 1 thread, 1.23 ms on 2 in the natural layout with a copy per
//! pass; 1.33–1.41 ms and 0.96 ms split by colour (AMD EPYC VM, 2 cores, shared). Storing
//! 1/d to multiply instead of divide was not measurably faster and was not kept.
//!
//! Measured: 13–16 CG iterations to 1e-10 on a 1 : 1667 density jump from 64 × 32 to
//! 256 × 128 cells; ~21 per step on the 500 × 200 collapse (MIC(0)-CG needed ~250). One
//! smoothing sweep instead of two: 24 and 30 instead of 21 and 27 pressure and viscous
//! iterations per step on that collapse, and no faster.

use rayon::prelude::*;

/// The cells of one colour c = (i + j) % 2 of a level, row by row with the stride
/// w = ⌈nx / 2⌉: cell (i, j) of colour c is entry i / 2 + w j (a row holds ⌈(nx − i₀) / 2⌉ of
/// them, i₀ = (c + j) % 2 the row's first i of that colour). A colour pass then streams
/// through its own arrays and writes them in place, reading only the other colour's x.
#[derive(Debug, Clone, Default)]
struct Colour {
    /// Coefficients of each cell's west (x-face i), east (x-face i + 1), south (y-face j)
    /// and north (y-face j + 1) faces.
    k: [Vec<f64>; 4],
    d: Vec<f64>,
    x: Vec<f64>,
    b: Vec<f64>,
    r: Vec<f64>,
}

impl Colour {
    fn new(n: usize) -> Self {
        let z = || vec![0.0; n];
        Self {
            k: [z(), z(), z(), z()],
            // 1 in the unused slot at the end of a short row (odd nx), so that the whole-array
            // first pass writes 0 there, not 0 / 0
            d: vec![1.0; n],
            x: z(),
            b: z(),
            r: z(),
        }
    }
}

/// One level: coefficients, diagonal and vectors.
#[derive(Debug, Clone, Default)]
pub struct Level {
    /// Cells in x.
    pub nx: usize,
    /// Cells in y.
    pub ny: usize,
    /// x wraps.
    pub periodic: bool,
    /// Coefficient of x-face i of row j (between cells i − 1 and i; i = 0 is the periodic
    /// wrap face, zero on walls), (nx + 1) × ny.
    pub kx: Vec<f64>,
    /// Coefficient of y-face j of column i (between cells j − 1 and j; zero on walls),
    /// nx × (ny + 1).
    pub ky: Vec<f64>,
    /// Extra diagonal of each cell (a pin, a mass term), nx × ny.
    pub extra: Vec<f64>,
    diag: Vec<f64>,
    /// Row stride of the colour arrays, ⌈nx / 2⌉.
    w: usize,
    /// The cycle's vectors and a copy of the operator, split by colour (red = 0, black = 1).
    col: [Colour; 2],
}

/// The neighbours of the cells of one row and colour, for the cells that need the general
/// form: the first and last of a row (walls, the periodic wrap) and every cell of the first
/// and last rows (no neighbour below or above).
struct Edge<'a> {
    nx: usize,
    ny: usize,
    w: usize,
    j: usize,
    c: usize,
    i0: usize,
    /// The periodic wrap face's coefficient, 0 without wrap.
    wrap: f64,
    /// kx of row j, ky of row j (south faces) and of row j + 1 (north faces).
    kx: &'a [f64],
    kb: &'a [f64],
    ka: &'a [f64],
    /// The other colour's x, whole.
    other: &'a [f64],
}

impl Edge<'_> {
    /// Σ k x_nb of the row's cell h of this colour; `own` is the row of this colour's x
    /// (read only across a periodic wrap with odd nx, where the two ends share a colour).
    /// The sum in a fixed order (west, east, south, north), as the interior loops do.
    #[inline]
    fn sum(&self, own: &[f64], h: usize) -> f64 {
        let (nx, w, j, c) = (self.nx, self.w, self.j, self.c);
        let i = 2 * h + self.i0;
        let x = |ii: usize| {
            if (ii + j) % 2 == c {
                own[ii / 2]
            } else {
                self.other[ii / 2 + w * j]
            }
        };
        let mut s = if i > 0 {
            self.kx[i] * x(i - 1)
        } else {
            self.wrap * x(nx - 1)
        };
        s += if i + 1 < nx {
            self.kx[i + 1] * x(i + 1)
        } else {
            self.wrap * x(0)
        };
        if j > 0 {
            s += self.kb[i] * self.other[i / 2 + w * (j - 1)];
        }
        if j + 1 < self.ny {
            s += self.ka[i] * self.other[i / 2 + w * (j + 1)];
        }
        s
    }
}

/// The interior cells h = 1 ..= n of row j of one colour (no wall, wrap or edge row
/// among their neighbours): their four face coefficients and the other colour's four
/// neighbour values, as slices of n entries each, so that the loops over them have no
/// branch and no bounds check. West of h is the other colour's entry h − 1 + i₀ of the
/// row, east h + i₀; south and north are entry h of the rows below and above.
struct Interior<'a> {
    k: [&'a [f64]; 4],
    x: [&'a [f64]; 4],
}

impl<'a> Interior<'a> {
    #[inline]
    fn new(k: &'a [Vec<f64>; 4], other: &'a [f64], w: usize, c: usize, j: usize, n: usize) -> Self {
        let (i0, k0) = ((c + j) % 2, w * j + 1);
        Self {
            k: [0, 1, 2, 3].map(|f| &k[f][k0..][..n]),
            x: [
                &other[w * j + i0..][..n],
                &other[w * j + i0 + 1..][..n],
                &other[w * (j - 1) + 1..][..n],
                &other[w * (j + 1) + 1..][..n],
            ],
        }
    }

    /// Σ k x_nb of interior cell 1 + m, in the order west, east, south, north.
    #[inline(always)]
    fn sum(&self, m: usize) -> f64 {
        let ([kw, ke, ks, kn], [xw, xe, xs, xn]) = (self.k, self.x);
        kw[m] * xw[m] + ke[m] * xe[m] + ks[m] * xs[m] + kn[m] * xn[m]
    }
}

/// Number of cells of colour c in row j of an nx-wide level.
#[inline]
fn row_len(nx: usize, c: usize, j: usize) -> usize {
    let i0 = (c + j) % 2;
    (nx + 1 - i0) / 2
}

/// Calls `f(j, row)` with the cells of colour `c` in each row j of `v` (a colour array of an
/// nx-wide level, row stride w; rows without such cells skipped), rows in parallel, each
/// compiled for the widest instruction set ([`crate::wide`]). The row loop of the colour
/// passes (the sweep, the residual, the prolongation).
#[inline(always)]
fn colour_rows(
    v: &mut [f64],
    (nx, w, c): (usize, usize, usize),
    f: impl Fn(usize, &mut [f64]) + Sync + Send,
) {
    v.par_chunks_mut(w)
        .enumerate()
        .with_min_len(crate::grid::min_rows(w))
        .for_each(|(j, row)| {
            let len = row_len(nx, c, j);
            if len > 0 {
                crate::wide(
                    #[inline(always)]
                    || f(j, &mut row[..len]),
                )
            }
        });
}

impl Level {
    fn new(nx: usize, ny: usize, periodic: bool) -> Self {
        let n = nx * ny;
        let w = nx.div_ceil(2);
        Self {
            nx,
            ny,
            periodic,
            kx: vec![0.0; (nx + 1) * ny],
            ky: vec![0.0; nx * (ny + 1)],
            extra: vec![0.0; n],
            diag: vec![0.0; n],
            w,
            col: [Colour::new(w * ny), Colour::new(w * ny)],
        }
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.nx * self.ny
    }

    /// Bytes [`Level::apply`] reads and writes, each array once: kx, ky, the diagonal and x
    /// read, y written. A traffic model for the bench's memory-rate figures.
    pub fn apply_bytes(&self) -> f64 {
        (8 * (self.kx.len() + self.ky.len() + self.diag.len() + 2 * self.cells())) as f64
    }

    /// Bytes of this level's colour arrays (four face coefficients, d, x, b, r per colour).
    fn colour_bytes(&self) -> f64 {
        self.col
            .iter()
            .map(|c| 8 * (c.k.iter().map(Vec::len).sum::<usize>() + 4 * c.d.len()))
            .sum::<usize>() as f64
    }

    /// Copies the operator (coefficients and diagonal) of `other` into `self`, reusing the
    /// storage; enough for [`Level::apply`], not for a cycle.
    pub fn copy_operator_from(&mut self, other: &Level) {
        fn copy(dst: &mut Vec<f64>, src: &[f64]) {
            dst.clear();
            dst.extend_from_slice(src);
        }
        self.nx = other.nx;
        self.ny = other.ny;
        self.periodic = other.periodic;
        copy(&mut self.kx, &other.kx);
        copy(&mut self.ky, &other.ky);
        copy(&mut self.extra, &other.extra);
        copy(&mut self.diag, &other.diag);
    }

    fn update_diag(&mut self) {
        let (nx, ny) = (self.nx, self.ny);
        for j in 0..ny {
            for i in 0..nx {
                let east = if i + 1 < nx {
                    self.kx[i + 1 + (nx + 1) * j]
                } else if self.periodic {
                    self.kx[(nx + 1) * j]
                } else {
                    0.0
                };
                let d = self.kx[i + (nx + 1) * j]
                    + east
                    + self.ky[i + nx * j]
                    + self.ky[i + nx * (j + 1)];
                self.diag[i + nx * j] = d + self.extra[i + nx * j];
            }
        }
        self.pack();
    }

    /// Copies the face coefficients and the diagonal into the colour arrays.
    fn pack(&mut self) {
        let (nx, ny, w) = (self.nx, self.ny, self.w);
        for c in 0..2 {
            let col = &mut self.col[c];
            for j in 0..ny {
                let i0 = (c + j) % 2;
                for h in 0..row_len(nx, c, j) {
                    let i = 2 * h + i0;
                    let k = h + w * j;
                    col.k[0][k] = self.kx[i + (nx + 1) * j];
                    col.k[1][k] = self.kx[i + 1 + (nx + 1) * j];
                    col.k[2][k] = self.ky[i + nx * j];
                    col.k[3][k] = self.ky[i + nx * (j + 1)];
                    col.d[k] = self.diag[i + nx * j];
                }
            }
        }
    }

    /// Calls `f(i, Σ k x_nb)` for the cells i = start, start + step, … of row j (the
    /// off-diagonal part of A x with its sign flipped), x in the natural layout.
    #[inline]
    fn row(&self, x: &[f64], j: usize, start: usize, step: usize, mut f: impl FnMut(usize, f64)) {
        let (nx, ny) = (self.nx, self.ny);
        let kx = &self.kx[(nx + 1) * j..(nx + 1) * (j + 1)];
        let xr = &x[nx * j..nx * (j + 1)];
        let below = (j > 0).then(|| (&x[nx * (j - 1)..nx * j], &self.ky[nx * j..nx * (j + 1)]));
        let above = (j + 1 < ny).then(|| {
            (
                &x[nx * (j + 1)..nx * (j + 2)],
                &self.ky[nx * (j + 1)..nx * (j + 2)],
            )
        });
        let wrap = if self.periodic { kx[0] } else { 0.0 };
        let mut i = start;
        while i < nx {
            let mut s = if i > 0 {
                kx[i] * xr[i - 1]
            } else {
                wrap * xr[nx - 1]
            };
            s += if i + 1 < nx {
                kx[i + 1] * xr[i + 1]
            } else {
                wrap * xr[0]
            };
            if let Some((xb, kb)) = below {
                s += kb[i] * xb[i];
            }
            if let Some((xa, ka)) = above {
                s += ka[i] * xa[i];
            }
            f(i, s);
            i += step;
        }
    }

    /// y = A x in the natural layout (cell (i, j) at i + nx j), rows in parallel: the edge
    /// rows and the ends of each row by the general [`Level::row`], the rest by a loop
    /// without branches, the same sum in the same order.
    pub fn apply(&self, x: &[f64], y: &mut [f64]) {
        let (nx, ny) = (self.nx, self.ny);
        y.par_chunks_mut(nx)
            .enumerate()
            .with_min_len(crate::grid::min_rows(nx))
            .for_each(|(j, out)| {
                crate::wide(
                    #[inline(always)]
                    || {
                        let (d, xr) = (&self.diag[nx * j..nx * (j + 1)], &x[nx * j..nx * (j + 1)]);
                        if j == 0 || j + 1 == ny || nx < 3 {
                            self.row(x, j, 0, 1, |i, s| out[i] = d[i] * xr[i] - s);
                            return;
                        }
                        self.row(x, j, 0, nx - 1, |i, s| out[i] = d[i] * xr[i] - s);
                        let n = nx - 2;
                        let kw = &self.kx[(nx + 1) * j + 1..][..n];
                        let ke = &self.kx[(nx + 1) * j + 2..][..n];
                        let ks = &self.ky[nx * j + 1..][..n];
                        let kn = &self.ky[nx * (j + 1) + 1..][..n];
                        let xw = &xr[..n];
                        let xe = &xr[2..][..n];
                        let xc = &xr[1..][..n];
                        let xs = &x[nx * (j - 1) + 1..][..n];
                        let xn = &x[nx * (j + 1) + 1..][..n];
                        let d = &d[1..][..n];
                        let out = &mut out[1..][..n];
                        for k in 0..n {
                            let s = kw[k] * xw[k] + ke[k] * xe[k] + ks[k] * xs[k] + kn[k] * xn[k];
                            out[k] = d[k] * xc[k] - s;
                        }
                    },
                )
            });
    }

    /// Scatters the natural-layout `r` into the colour arrays' b: row j's cells alternate
    /// between colour j % 2 (even i) and the other (odd i).
    fn scatter_b(&mut self, r: &[f64]) {
        let (nx, w) = (self.nx, self.w);
        let [c0, c1] = &mut self.col;
        c0.b.par_chunks_mut(w)
            .zip(c1.b.par_chunks_mut(w))
            .enumerate()
            .with_min_len(crate::grid::min_rows(w))
            .for_each(|(j, (b0, b1))| {
                crate::wide(
                    #[inline(always)]
                    || {
                        let (even, odd) = if j % 2 == 0 { (b0, b1) } else { (b1, b0) };
                        let rr = &r[nx * j..nx * (j + 1)];
                        for ((e, o), pair) in
                            even.iter_mut().zip(odd.iter_mut()).zip(rr.chunks_exact(2))
                        {
                            *e = pair[0];
                            *o = pair[1];
                        }
                        if nx % 2 == 1 {
                            even[nx / 2] = rr[nx - 1];
                        }
                    },
                )
            });
    }

    /// Gathers the colour arrays' x into the natural-layout `z`.
    fn gather_x(&self, z: &mut [f64]) {
        let (nx, w) = (self.nx, self.w);
        z.par_chunks_mut(nx)
            .enumerate()
            .with_min_len(crate::grid::min_rows(nx))
            .for_each(|(j, row)| {
                crate::wide(
                    #[inline(always)]
                    || {
                        let (x0, x1) = (
                            &self.col[0].x[w * j..w * (j + 1)],
                            &self.col[1].x[w * j..w * (j + 1)],
                        );
                        let (even, odd) = if j % 2 == 0 { (x0, x1) } else { (x1, x0) };
                        for (pair, (e, o)) in row.chunks_exact_mut(2).zip(even.iter().zip(odd)) {
                            pair[0] = *e;
                            pair[1] = *o;
                        }
                        if nx % 2 == 1 {
                            row[nx - 1] = even[nx / 2];
                        }
                    },
                )
            });
    }

    /// The first pass of a cycle, from x = 0: the cells of colour 0 get b / d (their
    /// neighbours are all zero), those of colour 1 are left to the next pass, which reads
    /// only colour 0, except at the two ends of a row of odd nx, which share a colour and
    /// read each other (through the periodic wrap, or times the zero wrap coefficient
    /// without it): colour 1 is zeroed then, as the whole x was before.
    fn sweep_from_zero(&mut self) {
        let Colour { x, b, d, .. } = &mut self.col[0];
        x.par_iter_mut()
            .zip(b.par_iter().zip(d.par_iter()))
            .with_min_len(crate::pcg::BLOCK)
            .for_each(|(x, (b, d))| *x = (b + 0.0) / d);
        if self.nx % 2 == 1 {
            self.col[1].x.iter_mut().for_each(|x| *x = 0.0);
        }
    }

    /// The level's operator ([`LevelView`]) and its colour arrays, borrowed apart, for the
    /// passes that read the one and write the other.
    fn split(&mut self) -> (LevelView<'_>, &mut [Colour; 2]) {
        let lv = LevelView {
            nx: self.nx,
            ny: self.ny,
            w: self.w,
            periodic: self.periodic,
            kx: &self.kx,
            ky: &self.ky,
        };
        (lv, &mut self.col)
    }

    /// One Gauss-Seidel pass over the cells of `colour` ((i + j) % 2), in place: they are
    /// updated from the other colour's values (no two cells of one colour are neighbours,
    /// except the two ends of a row across a periodic wrap with odd nx, which are updated
    /// Jacobi-wise, both from the values before the pass). Each colour pass is
    /// A-self-adjoint, so (red, black) before and (black, red) after make a symmetric cycle.
    /// Rows in parallel; a cell reads another's value of the same pass only at those two
    /// ends, which one task computes before writing either, so any thread count gives the
    /// same bits.
    fn sweep(&mut self, colour: usize) {
        let (lv, [c0, c1]) = self.split();
        let (nx, ny, w) = (lv.nx, lv.ny, lv.w);
        let (me, other) = if colour == 0 { (c0, &*c1) } else { (c1, &*c0) };
        let Colour { k, d, b, x, .. } = me;
        let (k, d, b) = (&*k, &*d, &*b);
        let ox = &other.x;
        colour_rows(
            x,
            (nx, w, colour),
            #[inline(always)]
            |j, row| {
                let len = row.len();
                let e = lv.edge(ox, colour, j);
                let r = w * j..w * j + len;
                let (bj, dj) = (&b[r.clone()], &d[r.clone()]);
                let first = (bj[0] + e.sum(row, 0)) / dj[0];
                let last = (bj[len - 1] + e.sum(row, len - 1)) / dj[len - 1];
                if len > 2 {
                    let n = len - 2;
                    if j == 0 || j + 1 == ny {
                        for h in 1..=n {
                            row[h] = (bj[h] + e.sum(row, h)) / dj[h];
                        }
                    } else {
                        let inner = Interior::new(k, ox, w, colour, j, n);
                        let (bj, dj) = (&bj[1..][..n], &dj[1..][..n]);
                        let out = &mut row[1..][..n];
                        for m in 0..n {
                            out[m] = (bj[m] + inner.sum(m)) / dj[m];
                        }
                    }
                }
                row[0] = first;
                row[len - 1] = last;
            },
        );
    }

    /// r = b − A x, colour by colour.
    fn residual(&mut self) {
        let (lv, [c0, c1]) = self.split();
        let (nx, ny, w) = (lv.nx, lv.ny, lv.w);
        for colour in 0..2 {
            let (me, other) = if colour == 0 {
                (&mut *c0, &*c1)
            } else {
                (&mut *c1, &*c0)
            };
            let Colour { k, d, b, x, r } = me;
            let (k, d, b, x) = (&*k, &*d, &*b, &*x);
            let ox = &other.x;
            colour_rows(
                r,
                (nx, w, colour),
                #[inline(always)]
                |j, out| {
                    let len = out.len();
                    let e = lv.edge(ox, colour, j);
                    let rg = w * j..w * j + len;
                    let (bj, dj, xj) = (&b[rg.clone()], &d[rg.clone()], &x[rg]);
                    let general = |h: usize| bj[h] - (dj[h] * xj[h] - e.sum(xj, h));
                    if j == 0 || j + 1 == ny || len < 3 {
                        for h in 0..len {
                            out[h] = general(h);
                        }
                    } else {
                        (out[0], out[len - 1]) = (general(0), general(len - 1));
                        let n = len - 2;
                        let inner = Interior::new(k, ox, w, colour, j, n);
                        let (bj, dj, xc) = (&bj[1..][..n], &dj[1..][..n], &xj[1..][..n]);
                        let out = &mut out[1..][..n];
                        for m in 0..n {
                            out[m] = bj[m] - (dj[m] * xc[m] - inner.sum(m));
                        }
                    }
                },
            );
        }
    }

    /// This level's r summed over each 2 × 2 aggregate into `coarse`'s b (in the order
    /// (2I, 2J), (2I + 1, 2J), (2I, 2J + 1), (2I + 1, 2J + 1), the missing cells of an odd
    /// edge left out). Fine cell (2I + a, 2J + b) is entry I of its colour's row 2J + b.
    fn restrict_into(&self, coarse: &mut Level) {
        let (fnx, fny, fw) = (self.nx, self.ny, self.w);
        let (cnx, cw) = (coarse.nx, coarse.w);
        let (r0, r1) = (&self.col[0].r, &self.col[1].r);
        let [c0, c1] = &mut coarse.col;
        c0.b.par_chunks_mut(cw)
            .zip(c1.b.par_chunks_mut(cw))
            .enumerate()
            .with_min_len(crate::grid::min_rows(cw))
            .for_each(|(jj, (b0, b1))| {
                crate::wide(
                    #[inline(always)]
                    || {
                        let (j, two_rows) = (2 * jj, 2 * jj + 1 < fny);
                        let (ra0, ra1) = (&r0[fw * j..fw * (j + 1)], &r1[fw * j..fw * (j + 1)]);
                        let (rb0, rb1) = if two_rows {
                            (
                                &r0[fw * (j + 1)..fw * (j + 2)],
                                &r1[fw * (j + 1)..fw * (j + 2)],
                            )
                        } else {
                            (ra0, ra1)
                        };
                        // coarse row jj: even I in colour jj % 2, odd I in the other
                        let (even, odd) = if jj % 2 == 0 { (b0, b1) } else { (b1, b0) };
                        for ii in 0..cnx {
                            let full = 2 * ii + 1 < fnx;
                            let mut s = 0.0;
                            s += ra0[ii];
                            if full {
                                s += ra1[ii];
                            }
                            if two_rows {
                                s += rb1[ii];
                                if full {
                                    s += rb0[ii];
                                }
                            }
                            if ii % 2 == 0 {
                                even[ii / 2] = s;
                            } else {
                                odd[ii / 2] = s;
                            }
                        }
                    },
                )
            });
    }

    /// x += 1.5 × `coarse`'s x, piecewise constant over each aggregate: fine entry h of a
    /// row (i = 2h + i₀) lies in aggregate column h, which alternates between the coarse
    /// row's two colours.
    fn prolong_from(&mut self, coarse: &Level) {
        let (nx, w) = (self.nx, self.w);
        let cw = coarse.w;
        for (c, col) in self.col.iter_mut().enumerate() {
            colour_rows(
                &mut col.x,
                (nx, w, c),
                #[inline(always)]
                |j, row| {
                    let jj = j / 2;
                    let (x0, x1) = (
                        &coarse.col[0].x[cw * jj..cw * (jj + 1)],
                        &coarse.col[1].x[cw * jj..cw * (jj + 1)],
                    );
                    let (even, odd) = if jj % 2 == 0 { (x0, x1) } else { (x1, x0) };
                    let len = row.len();
                    let mut pairs = row.chunks_exact_mut(2);
                    for (pair, (e, o)) in (&mut pairs).zip(even.iter().zip(odd)) {
                        pair[0] += COARSE_CORRECTION * e;
                        pair[1] += COARSE_CORRECTION * o;
                    }
                    if let [x] = pairs.into_remainder() {
                        *x += COARSE_CORRECTION * even[len / 2];
                    }
                },
            );
        }
    }
}

/// The operator of a level, borrowed apart from its vectors.
struct LevelView<'a> {
    nx: usize,
    ny: usize,
    w: usize,
    periodic: bool,
    kx: &'a [f64],
    ky: &'a [f64],
}

impl LevelView<'_> {
    #[inline]
    fn edge<'a>(&'a self, other: &'a [f64], c: usize, j: usize) -> Edge<'a> {
        let (nx, ny) = (self.nx, self.ny);
        let kx = &self.kx[(nx + 1) * j..(nx + 1) * (j + 1)];
        Edge {
            nx,
            ny,
            w: self.w,
            j,
            c,
            i0: (c + j) % 2,
            wrap: if self.periodic { kx[0] } else { 0.0 },
            kx,
            kb: &self.ky[nx * j..nx * (j + 1)],
            ka: &self.ky[nx * (j + 1)..nx * (j + 2)],
            other,
        }
    }
}

/// Dense Cholesky factor of the coarsest level.
#[derive(Debug, Clone, Default)]
struct Dense {
    n: usize,
    l: Vec<f64>,
    e: Vec<f64>,
    col: Vec<f64>,
}

impl Dense {
    /// Factorises the matrix of `level`, reusing the storage.
    fn factor(&mut self, level: &Level) {
        let n = level.cells();
        self.n = n;
        self.l.clear();
        self.l.resize(n * n, 0.0);
        self.e.clear();
        self.e.resize(n, 0.0);
        self.col.clear();
        self.col.resize(n, 0.0);
        let a = &mut self.l;
        for k in 0..n {
            self.e.iter_mut().for_each(|x| *x = 0.0);
            self.e[k] = 1.0;
            level.apply(&self.e, &mut self.col);
            for i in 0..n {
                a[i * n + k] = self.col[i];
            }
        }
        for j in 0..n {
            let mut d = a[j * n + j];
            for k in 0..j {
                d -= a[j * n + k] * a[j * n + k];
            }
            let d = d.max(1e-300).sqrt();
            a[j * n + j] = d;
            for i in j + 1..n {
                let mut s = a[i * n + j];
                for k in 0..j {
                    s -= a[i * n + k] * a[j * n + k];
                }
                a[i * n + j] = s / d;
            }
        }
    }

    fn solve(&self, b: &[f64], x: &mut [f64]) {
        let n = self.n;
        for i in 0..n {
            let mut s = b[i];
            for k in 0..i {
                s -= self.l[i * n + k] * x[k];
            }
            x[i] = s / self.l[i * n + i];
        }
        for i in (0..n).rev() {
            let mut s = x[i];
            for k in i + 1..n {
                s -= self.l[k * n + i] * x[k];
            }
            x[i] = s / self.l[i * n + i];
        }
    }
}

/// The level hierarchy and the coarsest factor.
#[derive(Debug, Clone, Default)]
pub struct Multigrid {
    /// Level 0 is the fine grid.
    pub levels: Vec<Level>,
    coarse: Dense,
    /// The coarsest level's b and x in the natural layout, for the dense solve.
    coarse_b: Vec<f64>,
    coarse_x: Vec<f64>,
}

const COARSE_CORRECTION: f64 = 1.5;
const SWEEPS: usize = 2;

impl Multigrid {
    /// The hierarchy for an nx × ny fine grid (all coefficients zero).
    pub fn new(nx: usize, ny: usize, periodic: bool) -> Self {
        let mut levels = vec![Level::new(nx, ny, periodic)];
        loop {
            let l = levels.last().unwrap();
            let (cx, cy) = (l.nx.div_ceil(2), l.ny.div_ceil(2));
            if l.cells() <= 64 || (cx == l.nx && cy == l.ny) {
                break;
            }
            levels.push(Level::new(cx, cy, periodic));
        }
        Self {
            levels,
            coarse: Dense::default(),
            coarse_b: Vec::new(),
            coarse_x: Vec::new(),
        }
    }

    /// Sets the fine coefficients `kx`, `ky` and the extra diagonal `extra` (layout as in
    /// [`Level`]) and builds the coarse levels and the coarsest factor.
    pub fn set(&mut self, kx: &[f64], ky: &[f64], extra: &[f64]) {
        self.levels[0].kx.copy_from_slice(kx);
        self.levels[0].ky.copy_from_slice(ky);
        self.levels[0].extra.copy_from_slice(extra);
        self.levels[0].update_diag();
        for l in 1..self.levels.len() {
            let (fine, coarse) = self.levels.split_at_mut(l);
            let f = &fine[l - 1];
            let c = &mut coarse[0];
            let (fnx, fny, cnx) = (f.nx, f.ny, c.nx);
            c.kx.iter_mut().for_each(|x| *x = 0.0);
            c.ky.iter_mut().for_each(|x| *x = 0.0);
            for j in 0..fny {
                for i in (0..fnx).step_by(2) {
                    // fine face i is between cells i − 1 and i: a coarse face iff i is even
                    let k = f.kx[i + (fnx + 1) * j];
                    c.kx[i / 2 + (cnx + 1) * (j / 2)] += k;
                }
            }
            if c.periodic && cnx == 1 {
                c.kx.iter_mut().for_each(|x| *x = 0.0);
            }
            for j in (0..=fny).step_by(2) {
                for i in 0..fnx {
                    c.ky[i / 2 + cnx * (j / 2)] += f.ky[i + fnx * j];
                }
            }
            c.extra.iter_mut().for_each(|x| *x = 0.0);
            for j in 0..fny {
                for i in 0..fnx {
                    c.extra[i / 2 + cnx * (j / 2)] += f.extra[i + fnx * j];
                }
            }
            c.update_diag();
        }
        let last = self.levels.len() - 1;
        self.coarse.factor(&self.levels[last]);
    }

    /// Bytes one V-cycle ([`Multigrid::apply`]) reads and writes, each pass over an array
    /// counted in full (as if none of it came from the caches): a traffic model for the
    /// bench's memory-rate figures, from the passes [`Multigrid::cycle`] makes. In f64
    /// entries per cell n of a level above the coarsest:
    /// - the first pass from x = 0, over colour 0 (b, d read, x written): 3 / 2, and 1 / 2
    ///   more for zeroing colour 1 when nx is odd;
    /// - each further colour pass (four face coefficients, d, b and the other colour's x read,
    ///   x written, over half the cells), 2 SWEEPS − 1 before the coarse correction and
    ///   2 SWEEPS after: 4 (4 SWEEPS − 1);
    /// - the residual (k, d, b, x, the other colour's x read, r written, both colours): 9;
    /// - the restriction (r read, the coarse b written): 1 + 1/4; the prolongation (fine x
    ///   read and written, the coarse x read by each of the two colour passes): 2 + 2/4.
    ///
    /// That is 42¼ entries, 338 bytes, per cell at SWEEPS = 2 and even nx. The finest level
    /// adds the scatter of r and the gather of z (r and b, x and z: 4 per cell), the coarsest
    /// its dense solve (the factor read twice, forward and back, and b and x). Not counted:
    /// the natural-layout kx, ky the general form reads at the ends of each row and in the
    /// first and last rows (a few per cent of a fine level's passes, more on coarse ones).
    /// An estimate either way: passes that follow each other over small arrays partly come
    /// from the caches.
    pub fn cycle_bytes(&self) -> f64 {
        let last = self.levels.len() - 1;
        let per_level = 1.5 + 4.0 * (4 * SWEEPS - 1) as f64 + 9.0 + 1.25 + 2.5;
        let mut entries = 4.0 * self.levels[0].cells() as f64;
        for (l, lv) in self.levels.iter().enumerate() {
            let n = lv.cells() as f64;
            let odd = if lv.nx % 2 == 1 { 0.5 } else { 0.0 };
            entries += if l == last {
                n * n + 4.0 * n
            } else {
                (per_level + odd) * n
            };
        }
        8.0 * entries
    }

    /// Bytes of the arrays a V-cycle touches, each once: the colour arrays of every level
    /// and the coarsest factor. The working set the bench sizes its memory-rate reference by.
    pub fn storage_bytes(&self) -> f64 {
        let n = self.levels.last().map_or(0, Level::cells) as f64;
        self.levels.iter().map(Level::colour_bytes).sum::<f64>() + 8.0 * n * n
    }

    /// z = M⁻¹ r: one V-cycle from z = 0.
    pub fn apply(&mut self, r: &[f64], z: &mut [f64]) {
        if self.levels[0].cells() == 0 {
            return; // a lattice without unknowns (a one-cell-wide walled grid's u)
        }
        self.levels[0].scatter_b(r);
        self.cycle(0);
        self.levels[0].gather_x(z);
    }

    fn cycle(&mut self, l: usize) {
        let last = self.levels.len() - 1;
        if l == last {
            let lv = &mut self.levels[l];
            let n = lv.cells();
            self.coarse_b.resize(n, 0.0);
            self.coarse_x.resize(n, 0.0);
            let (nx, w) = (lv.nx, lv.w);
            for k in 0..n {
                let (i, j) = (k % nx, k / nx);
                self.coarse_b[k] = lv.col[(i + j) % 2].b[i / 2 + w * j];
            }
            self.coarse.solve(&self.coarse_b, &mut self.coarse_x);
            for k in 0..n {
                let (i, j) = (k % nx, k / nx);
                lv.col[(i + j) % 2].x[i / 2 + w * j] = self.coarse_x[k];
            }
            return;
        }
        {
            let lv = &mut self.levels[l];
            lv.sweep_from_zero();
            lv.sweep(1);
            for _ in 1..SWEEPS {
                lv.sweep(0);
                lv.sweep(1);
            }
            lv.residual();
        }
        {
            let (fine, coarse) = self.levels.split_at_mut(l + 1);
            fine[l].restrict_into(&mut coarse[0]);
        }
        self.cycle(l + 1);
        {
            let (fine, coarse) = self.levels.split_at_mut(l + 1);
            fine[l].prolong_from(&coarse[0]);
        }
        let lv = &mut self.levels[l];
        for _ in 0..SWEEPS {
            lv.sweep(1);
            lv.sweep(0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pcg::{dot, pcg_with, Operator, Preconditioner};

    struct Op<'a>(&'a Level);
    impl Operator for Op<'_> {
        fn apply(&self, x: &[f64], y: &mut [f64]) {
            self.0.apply(x, y)
        }
    }
    struct Pre<'a>(&'a mut Multigrid);
    impl Preconditioner for Pre<'_> {
        fn precondition(&mut self, r: &[f64], z: &mut [f64]) {
            self.0.apply(r, z)
        }
    }

    fn two_phase(nx: usize, ny: usize, periodic: bool) -> Multigrid {
        // 1/ρ on the faces: soil (1/2000) below row ny/2, air (1/1.2) above
        let mut mg = Multigrid::new(nx, ny, periodic);
        let k = |j: usize| if j < ny / 2 { 1.0 / 2000.0 } else { 1.0 / 1.2 };
        let mut kx = vec![0.0; (nx + 1) * ny];
        for j in 0..ny {
            for i in 0..=nx {
                let wall = !periodic && (i == 0 || i == nx);
                if !wall && i < nx {
                    kx[i + (nx + 1) * j] = k(j);
                }
            }
        }
        let mut ky = vec![0.0; nx * (ny + 1)];
        for j in 1..ny {
            for i in 0..nx {
                ky[i + nx * j] = 2.0 / (1.0 / k(j) + 1.0 / k(j - 1));
            }
        }
        let mut extra = vec![0.0; nx * ny];
        extra[nx * (ny - 1)] = 1.0 / 1.2;
        mg.set(&kx, &ky, &extra);
        mg
    }

    /// The V-cycle written plainly on the natural layout (x and b as nx × ny arrays, each
    /// colour pass into a copy), the form this file had before the colour-split layout.
    fn reference_cycle(mg: &Multigrid, l: usize, b: &[f64]) -> Vec<f64> {
        let lv = &mg.levels[l];
        let (nx, ny) = (lv.nx, lv.ny);
        if l + 1 == mg.levels.len() {
            let mut d = Dense::default();
            d.factor(lv);
            let mut x = vec![0.0; lv.cells()];
            d.solve(b, &mut x);
            return x;
        }
        let sweep = |x: &[f64], colour: usize| {
            let mut y = x.to_vec();
            for j in 0..ny {
                lv.row(x, j, (colour + j) % 2, 2, |i, s| {
                    y[i + nx * j] = (b[i + nx * j] + s) / lv.diag[i + nx * j]
                });
            }
            y
        };
        let mut x = vec![0.0; lv.cells()];
        for _ in 0..SWEEPS {
            x = sweep(&x, 0);
            x = sweep(&x, 1);
        }
        let mut r = vec![0.0; lv.cells()];
        for j in 0..ny {
            lv.row(&x, j, 0, 1, |i, s| {
                let k = i + nx * j;
                r[k] = b[k] - (lv.diag[k] * x[k] - s)
            });
        }
        let c = &mg.levels[l + 1];
        let mut cb = vec![0.0; c.cells()];
        for j in 0..ny {
            for i in 0..nx {
                cb[i / 2 + c.nx * (j / 2)] += r[i + nx * j];
            }
        }
        let cx = reference_cycle(mg, l + 1, &cb);
        for j in 0..ny {
            for i in 0..nx {
                x[i + nx * j] += COARSE_CORRECTION * cx[i / 2 + c.nx * (j / 2)];
            }
        }
        for _ in 0..SWEEPS {
            x = sweep(&x, 1);
            x = sweep(&x, 0);
        }
        x
    }

    /// A hierarchy with a random coefficient on every inner face (walls zero; the periodic
    /// wrap face random), spanning 1 : 10⁴, and a pin in the top-left cell.
    fn random_faces(nx: usize, ny: usize, periodic: bool, seed: u64) -> Multigrid {
        let mut uniform = crate::xorshift(seed | 1);
        let mut rnd = || 10f64.powf(-4.0 * uniform());
        let mut kx = vec![0.0; (nx + 1) * ny];
        for j in 0..ny {
            for i in 0..nx {
                if i > 0 || (periodic && nx > 1) {
                    kx[i + (nx + 1) * j] = rnd();
                }
            }
        }
        let mut ky = vec![0.0; nx * (ny + 1)];
        for j in 1..ny {
            for i in 0..nx {
                ky[i + nx * j] = rnd();
            }
        }
        let mut extra = vec![0.0; nx * ny];
        extra[nx * (ny - 1)] = 1.0;
        let mut mg = Multigrid::new(nx, ny, periodic);
        mg.set(&kx, &ky, &extra);
        mg
    }

    #[test]
    fn colour_split_cycle_equals_the_plain_cycle_bit_for_bit() {
        // Cost: ~50 ms. Reference: `reference_cycle`, the textbook red-black V-cycle on the
        // natural layout (and `Level::row` for the product). The colour-split arrays, the
        // in-place passes, the Jacobi-wise periodic wrap of odd rows, the aggregates of odd
        // edges and the narrow levels (rows with no cell of a colour, one-row levels) must
        // give the same sums in the same order, so the same bits, with random coefficients
        // on every face (a swapped west/east or south/north coefficient shows), whatever the
        // previous cycle left in the vectors (NaN here), on 1 and 3 threads.
        for (c, &(nx, ny, periodic)) in [
            (64usize, 32usize, false),
            (63, 17, true),
            (64, 31, true),
            (37, 22, false),
            (5, 100, true),
            (2, 300, true),
            (200, 1, false),
            (7, 40, true),
            (9, 41, false),
            (130, 9, false),
        ]
        .iter()
        .enumerate()
        {
            for mut mg in [
                two_phase(nx, ny, periodic),
                random_faces(nx, ny, periodic, 77 + c as u64),
            ] {
                assert!(mg.levels.len() > 1, "{nx} x {ny}: no level is smoothed");
                let n = nx * ny;
                let r: Vec<f64> = (0..n).map(|i| ((i * 7919) % 101) as f64 - 50.0).collect();
                let want = reference_cycle(&mg, 0, &r);
                for lv in &mg.levels {
                    let mut y = vec![0.0; lv.cells()];
                    let x: Vec<f64> = (0..lv.cells())
                        .map(|i| ((i * 31) % 17) as f64 - 8.0)
                        .collect();
                    lv.apply(&x, &mut y);
                    for j in 0..lv.ny {
                        lv.row(&x, j, 0, 1, |i, s| {
                            let k = i + lv.nx * j;
                            assert_eq!(
                                y[k].to_bits(),
                                (lv.diag[k] * x[k] - s).to_bits(),
                                "apply, cell {k}"
                            );
                        });
                    }
                }
                for threads in [1, 3] {
                    for lv in &mut mg.levels {
                        for col in &mut lv.col {
                            col.x.iter_mut().for_each(|x| *x = f64::NAN);
                            col.r.iter_mut().for_each(|x| *x = f64::NAN);
                        }
                    }
                    let pool = rayon::ThreadPoolBuilder::new()
                        .num_threads(threads)
                        .build()
                        .unwrap();
                    let mut z = vec![0.0; n];
                    pool.install(|| mg.apply(&r, &mut z));
                    for (k, (a, b)) in z.iter().zip(&want).enumerate() {
                        assert_eq!(
                            a.to_bits(),
                            b.to_bits(),
                            "{nx} x {ny} periodic={periodic}, {threads} threads, cell {k}: {a} != {b}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn mgpcg_solves_a_two_phase_poisson_problem() {
        // Cost: ~50 ms. Reference: A x = A x_exact recovered; few iterations on a 1 : 1667
        // coefficient jump, nearly independent of the grid size (multigrid).
        for &(nx, ny, periodic) in &[(64usize, 32usize, false), (256, 128, false), (63, 17, true)] {
            let mut mg = two_phase(nx, ny, periodic);
            let fine = mg.levels[0].clone();
            let n = fine.cells();
            let xe: Vec<f64> = (0..n).map(|i| ((i * 7919) % 101) as f64).collect();
            let mut b = vec![0.0; n];
            fine.apply(&xe, &mut b);
            let mut x = vec![0.0; n];
            let bn = dot(&b, &b, &mut Vec::new()).sqrt();
            let info = pcg_with(
                &Op(&fine),
                &mut Pre(&mut mg),
                &b,
                &mut x,
                1e-10,
                bn,
                200,
                &mut Default::default(),
            );
            let err = x
                .iter()
                .zip(&xe)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            println!(
                "{nx} x {ny} periodic={periodic}: {} iterations, max error {err:.2e}",
                info.iterations
            );
            assert!(info.converged && err < 1e-4, "{info:?} {err}");
            assert!(info.iterations < 40, "{} iterations", info.iterations);
        }
    }

    #[test]
    fn the_traffic_model_counts_the_cycle_passes() {
        // Cost: < 1 ms. Reference: the pass list of `cycle_bytes`'s doc comment, counted here
        // by hand for SWEEPS = 2 on a 16 × 16 grid (levels 16 × 16 and the 8 × 8 coarsest):
        // the finest 4 + 42¼ f64 per cell, the coarsest's dense solve n² + 4 n; and the
        // colour arrays, 2 colours × (4 faces + d, x, b, r) × n / 2 cells per colour.
        assert_eq!(SWEEPS, 2, "the hand count below is for two sweeps");
        let mg = Multigrid::new(16, 16, false);
        assert_eq!(mg.levels.len(), 2);
        let (n0, n1) = (256.0, 64.0);
        assert_eq!(
            mg.cycle_bytes(),
            8.0 * ((4.0 + 42.25) * n0 + n1 * n1 + 4.0 * n1)
        );
        let colour = |n: f64| 8.0 * 8.0 * n;
        assert_eq!(mg.storage_bytes(), colour(n0) + colour(n1) + 8.0 * n1 * n1);
        // A level's product: kx (17 × 16), ky (16 × 17), the diagonal, x and y.
        assert_eq!(mg.levels[0].apply_bytes(), 8.0 * (272.0 + 272.0 + 3.0 * n0));
    }
}
