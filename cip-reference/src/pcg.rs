//! Preconditioned conjugate gradients (Hestenes & Stiefel 1952) with an incomplete Cholesky
//! preconditioner of zero fill, plain IC(0) or modified MIC(0) (Meijerink & van der Vorst,
//! Math. Comp. 31 (1977) 148; Gustafsson, BIT 18 (1978) 142; the relaxed form with τ = 0.97
//! as in Bridson, *Fluid Simulation for Computer Graphics*, 2nd ed., §5.4).
//!
//! The factorisation is the IKJ incomplete LU on the pattern of A; for a symmetric A it is
//! the IC(0) factorisation in LDLᵀ form (U = D Lᵀ), so M = LU is symmetric and CG applies.
//! MIC(τ) adds τ × every dropped fill-in to the diagonal (row sums kept for τ = 1). A pivot
//! that comes out ≤ 10⁻¹² × the original diagonal (possible for matrices that are not
//! M-matrices) is replaced by the original diagonal and counted.
//!
//! Stopping: ‖r‖₂ ≤ tol × scale, `scale` given by the caller (‖b‖₂ or a physical scale).
//!
//! The solver's two systems are preconditioned by multigrid ([`crate::multigrid`]) through
//! [`pcg_with`]; IC(0)/MIC(0) was the first version of both and stays for comparison (at
//! 500 × 200: ~60 viscous and ~250 pressure iterations, with serial triangular solves,
//! against ~25 and ~21 with multigrid).
//!
//! **Determinism.** Dot products are summed over fixed blocks of [`BLOCK`] entries (in
//! parallel when large; within a block in eight interleaved partial sums combined in a fixed
//! order, so that the additions do not wait on each other), then the block sums serially in
//! order; the CG update x += αp, r −= αq and ‖r‖² are one pass over the same blocks; the
//! matrix-vector product is row-parallel; the triangular solves are serial. So 1 and N
//! threads give the same bits.

use rayon::prelude::*;

/// Block length of the reductions.
pub const BLOCK: usize = 4096;

/// A square sparse matrix in compressed sparse row form, columns sorted in every row (the
/// padding of a [`Csr::from_pattern_padded`] matrix, after them, excepted).
#[derive(Debug, Clone, Default)]
pub struct Csr {
    /// Number of rows (= columns).
    pub n: usize,
    /// Start of each row in `col`/`val`, n + 1 entries.
    pub row_ptr: Vec<usize>,
    /// Column of each entry.
    pub col: Vec<u32>,
    /// Value of each entry.
    pub val: Vec<f64>,
    /// Position of the diagonal entry of each row.
    pub diag: Vec<usize>,
    /// Entries per row when every row has the same number (a matrix from
    /// [`Csr::from_pattern_padded`]), else 0.
    pub width: usize,
}

impl Csr {
    /// A matrix with the pattern given by each row's column list (sorted and deduplicated
    /// here; the diagonal is added if missing), all values zero.
    pub fn from_pattern(rows: Vec<Vec<u32>>) -> Self {
        let n = rows.len();
        let mut row_ptr = Vec::with_capacity(n + 1);
        let mut col = Vec::new();
        let mut diag = Vec::with_capacity(n);
        row_ptr.push(0);
        for (i, mut r) in rows.into_iter().enumerate() {
            r.push(i as u32);
            r.sort_unstable();
            r.dedup();
            let d = r
                .iter()
                .position(|&c| c as usize == i)
                .expect("diagonal present");
            diag.push(col.len() + d);
            col.extend_from_slice(&r);
            row_ptr.push(col.len());
        }
        let nnz = col.len();
        Self {
            n,
            row_ptr,
            col,
            val: vec![0.0; nnz],
            diag,
            width: 0,
        }
    }

    /// As [`Csr::from_pattern`], with every row then padded to the longest row's length by
    /// entries in the diagonal's column after the row's own (value zero; [`Csr::pos`] finds
    /// the row's own diagonal first, so an assembly never writes them). The product then
    /// runs a loop of fixed length per row (unrolled for the viscous matrix's nine entries)
    /// and adds 0 × x_i for each padding entry, which changes no sum. Not for
    /// [`IncompleteCholesky`], whose factorisation assumes each column once per row.
    pub fn from_pattern_padded(rows: Vec<Vec<u32>>) -> Self {
        let a = Self::from_pattern(rows);
        let width = (0..a.n)
            .map(|i| a.row_ptr[i + 1] - a.row_ptr[i])
            .max()
            .unwrap_or(0);
        let mut col = Vec::with_capacity(a.n * width);
        let mut diag = Vec::with_capacity(a.n);
        let mut row_ptr = Vec::with_capacity(a.n + 1);
        row_ptr.push(0);
        for i in 0..a.n {
            let r = &a.col[a.row_ptr[i]..a.row_ptr[i + 1]];
            diag.push(col.len() + (a.diag[i] - a.row_ptr[i]));
            col.extend_from_slice(r);
            col.resize(width * (i + 1), i as u32);
            row_ptr.push(col.len());
        }
        Self {
            n: a.n,
            row_ptr,
            val: vec![0.0; col.len()],
            col,
            diag,
            width,
        }
    }

    /// Position of entry (i, j); panics if it is not in the pattern.
    #[inline]
    pub fn pos(&self, i: usize, j: usize) -> usize {
        let r = &self.col[self.row_ptr[i]..self.row_ptr[i + 1]];
        self.row_ptr[i]
            + r.iter()
                .position(|&c| c as usize == j)
                .expect("entry in the pattern")
    }

    /// y = A x, rows in parallel.
    pub fn matvec(&self, x: &[f64], y: &mut [f64]) {
        match self.width {
            0 => {}
            9 => return self.matvec_uniform::<9>(x, y),
            _ => return self.matvec_uniform::<0>(x, y),
        }
        y.par_chunks_mut(BLOCK)
            .enumerate()
            .with_min_len(crate::grid::min_rows(BLOCK))
            .for_each(|(b, ys)| {
                crate::wide(
                    #[inline(always)]
                    || {
                        let r0 = b * BLOCK;
                        for (k, yi) in ys.iter_mut().enumerate() {
                            let i = r0 + k;
                            let mut s = 0.0;
                            for p in self.row_ptr[i]..self.row_ptr[i + 1] {
                                s += self.val[p] * x[self.col[p] as usize];
                            }
                            *yi = s;
                        }
                    },
                )
            });
    }
}

impl Csr {
    /// Bytes one product [`Csr::matvec`] reads and writes: each stored entry's value (8) and
    /// column (4), the row pointers unless the rows have one width, x read once (its
    /// entries' reuse by neighbouring rows served from the caches) and y written. A traffic
    /// model for the bench's memory-rate figures.
    pub fn matvec_bytes(&self) -> f64 {
        let ptr = if self.width > 0 { 0 } else { 8 * (self.n + 1) };
        (12 * self.val.len() + ptr + 16 * self.n) as f64
    }

    /// Bytes of the stored matrix a product reads (values, columns, and the row pointers
    /// unless the rows have one width).
    pub fn storage_bytes(&self) -> f64 {
        let ptr = if self.width > 0 {
            0
        } else {
            8 * self.row_ptr.len()
        };
        (12 * self.val.len() + ptr) as f64
    }

    /// y = A x for a matrix of `self.width` entries in every row; `W` > 0 states that width
    /// at compile time (the loop over a row is then unrolled), `W` = 0 reads it at run time.
    fn matvec_uniform<const W: usize>(&self, x: &[f64], y: &mut [f64]) {
        let w = if W > 0 { W } else { self.width };
        debug_assert_eq!(w, self.width);
        y.par_chunks_mut(BLOCK)
            .enumerate()
            .with_min_len(crate::grid::min_rows(BLOCK))
            .for_each(|(b, ys)| {
                crate::wide(
                    #[inline(always)]
                    || {
                        let r = w * b * BLOCK..w * (b * BLOCK + ys.len());
                        let (cols, vals) = (&self.col[r.clone()], &self.val[r]);
                        for ((yi, c), v) in ys
                            .iter_mut()
                            .zip(cols.chunks_exact(w))
                            .zip(vals.chunks_exact(w))
                        {
                            let mut s = 0.0;
                            for (c, v) in c.iter().zip(v) {
                                s += v * x[*c as usize];
                            }
                            *yi = s;
                        }
                    },
                )
            });
    }
}

/// Incomplete factorisation (IC(0) or MIC(0)) of a [`Csr`] matrix, on its pattern.
#[derive(Debug, Clone, Default)]
pub struct IncompleteCholesky {
    /// L (unit, strictly lower part) and U (upper part with diagonal) in A's pattern.
    lu: Vec<f64>,
    /// Inverse of the pivots.
    inv_diag: Vec<f64>,
    marker: Vec<usize>,
    /// Pivots replaced in the last factorisation.
    pub replaced_pivots: usize,
}

impl IncompleteCholesky {
    /// Factorises `a`; `tau` = 0 for IC(0), ≈ 0.97 for relaxed MIC(0).
    pub fn factor(&mut self, a: &Csr, tau: f64) {
        assert_eq!(a.width, 0, "a padded matrix repeats the diagonal's column");
        let n = a.n;
        self.lu.clear();
        self.lu.extend_from_slice(&a.val);
        self.inv_diag.resize(n, 0.0);
        self.marker.clear();
        self.marker.resize(n, usize::MAX);
        self.replaced_pivots = 0;
        let lu = &mut self.lu;
        for i in 0..n {
            let (r0, r1) = (a.row_ptr[i], a.row_ptr[i + 1]);
            for p in r0..r1 {
                self.marker[a.col[p] as usize] = p;
            }
            let di = a.diag[i];
            for p in r0..di {
                let k = a.col[p] as usize;
                let l = lu[p] * self.inv_diag[k];
                lu[p] = l;
                for q in a.diag[k] + 1..a.row_ptr[k + 1] {
                    let j = a.col[q] as usize;
                    let m = self.marker[j];
                    if m != usize::MAX {
                        lu[m] -= l * lu[q];
                    } else if tau != 0.0 {
                        lu[di] -= tau * l * lu[q];
                    }
                }
            }
            if lu[di].is_nan() || lu[di] <= 1e-12 * a.val[a.diag[i]] {
                lu[di] = a.val[a.diag[i]];
                self.replaced_pivots += 1;
            }
            self.inv_diag[i] = 1.0 / lu[di];
            for p in r0..r1 {
                self.marker[a.col[p] as usize] = usize::MAX;
            }
        }
    }

    /// z = (LU)⁻¹ r: forward then backward substitution (serial).
    pub fn apply(&self, a: &Csr, r: &[f64], z: &mut [f64]) {
        let n = a.n;
        for i in 0..n {
            let mut s = r[i];
            for p in a.row_ptr[i]..a.diag[i] {
                s -= self.lu[p] * z[a.col[p] as usize];
            }
            z[i] = s;
        }
        for i in (0..n).rev() {
            let mut s = z[i];
            for p in a.diag[i] + 1..a.row_ptr[i + 1] {
                s -= self.lu[p] * z[a.col[p] as usize];
            }
            z[i] = s * self.inv_diag[i];
        }
    }
}

/// Result of a PCG solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveInfo {
    /// Iterations done (0 when the initial guess already met the tolerance).
    pub iterations: usize,
    /// Final ‖r‖₂ / scale.
    pub residual: f64,
    /// Whether the tolerance was met.
    pub converged: bool,
}

impl SolveInfo {
    /// `Ok` when converged, else the [`crate::CipError::NotConverged`] of `solver` at `step`
    /// (failure to converge is an error, never a silent continue).
    pub fn ok_or_error(
        self,
        solver: &'static str,
        step: u64,
        tolerance: f64,
    ) -> Result<Self, crate::CipError> {
        if self.converged {
            Ok(self)
        } else {
            Err(crate::CipError::NotConverged {
                solver,
                step,
                iterations: self.iterations,
                residual: self.residual,
                tolerance,
            })
        }
    }
}

/// Work vectors of [`pcg`], allocated once and reused.
#[derive(Debug, Clone, Default)]
pub struct PcgWork {
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
    partial: Vec<f64>,
}

/// Σ a_i b_i over one block: eight interleaved partial sums (independent, so the compiler
/// keeps them in vector registers instead of one chain of dependent additions), combined
/// pairwise in a fixed order, then the tail.
#[inline]
fn block_dot(a: &[f64], b: &[f64]) -> f64 {
    const L: usize = 8;
    let mut acc = [0.0; L];
    let (ca, cb) = (a.chunks_exact(L), b.chunks_exact(L));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for l in 0..L {
            acc[l] += x[l] * y[l];
        }
    }
    (((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]))) + tail
}

/// What one CG iteration of a solve reads and writes, by the traffic models of
/// [`Csr::matvec_bytes`], `Level::apply_bytes`, `Multigrid::cycle_bytes` and
/// [`CG_VECTOR_PASSES`] (each pass over an array counted in full, as if none of it came from
/// the caches), and the bytes of the arrays it touches: for the bench's memory-rate figures.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct IterationBytes {
    /// Bytes read and written per iteration.
    pub moved: f64,
    /// Bytes of the arrays the iteration touches, each counted once (its working set).
    pub working_set: f64,
}

impl IterationBytes {
    /// An iteration of CG on n unknowns with an operator and a preconditioner of the given
    /// traffic (`moved`) and storage: the CG's own vector passes and its five vectors (x, r,
    /// z, p, q) added.
    pub fn cg(n: usize, operator: [f64; 2], preconditioner: [f64; 2]) -> Self {
        let v = (8 * n) as f64;
        Self {
            moved: operator[0] + preconditioner[0] + CG_VECTOR_PASSES as f64 * v,
            working_set: operator[1] + preconditioner[1] + 5.0 * v,
        }
    }
}

/// Passes over an n-entry f64 vector that one iteration of [`pcg_with`] makes besides the
/// operator's product and the preconditioner (which count their own x read and y written):
/// p·q (2 read), the update x += α p, r −= α q with r·r (x, p, r, q read, x, r written: 6),
/// r·z (2 read) and p = z + β p (z, p read, p written: 3). A traffic model for the bench's
/// memory-rate figures.
pub const CG_VECTOR_PASSES: usize = 13;

/// Σ a_i b_i over fixed blocks of [`BLOCK`] entries (in parallel when there are several),
/// block sums added serially in order: the same bits on any thread count.
pub fn dot(a: &[f64], b: &[f64], partial: &mut Vec<f64>) -> f64 {
    let nb = a.len().div_ceil(BLOCK);
    partial.resize(nb, 0.0);
    let block = |k: usize| -> f64 {
        let r = k * BLOCK..((k + 1) * BLOCK).min(a.len());
        block_dot(&a[r.clone()], &b[r])
    };
    if nb > 1 {
        partial.par_iter_mut().enumerate().for_each(|(k, s)| {
            *s = crate::wide(
                #[inline(always)]
                || block(k),
            )
        });
    } else if nb == 1 {
        partial[0] = block(0);
    }
    partial.iter().sum()
}

/// The CG update x += α p, r −= α q in one pass, returning r·r as [`dot`] sums it.
fn update_and_norm(
    alpha: f64,
    x: &mut [f64],
    p: &[f64],
    r: &mut [f64],
    q: &[f64],
    partial: &mut Vec<f64>,
) -> f64 {
    let nb = r.len().div_ceil(BLOCK);
    partial.resize(nb, 0.0);
    partial
        .par_iter_mut()
        .zip(r.par_chunks_mut(BLOCK))
        .zip(x.par_chunks_mut(BLOCK))
        .zip(p.par_chunks(BLOCK).zip(q.par_chunks(BLOCK)))
        .for_each(|(((s, r), x), (p, q))| {
            crate::wide(
                #[inline(always)]
                || {
                    for (x, p) in x.iter_mut().zip(p) {
                        *x += alpha * p;
                    }
                    for (r, q) in r.iter_mut().zip(q) {
                        *r -= alpha * q;
                    }
                    *s = block_dot(r, r);
                },
            )
        });
    partial.iter().sum()
}

/// A linear operator y = A x (symmetric positive definite for CG).
pub trait Operator {
    /// y = A x.
    fn apply(&self, x: &[f64], y: &mut [f64]);
}

/// A preconditioner z = M⁻¹ r (symmetric positive definite for CG).
pub trait Preconditioner {
    /// z = M⁻¹ r.
    fn precondition(&mut self, r: &[f64], z: &mut [f64]);
}

impl Operator for Csr {
    fn apply(&self, x: &[f64], y: &mut [f64]) {
        self.matvec(x, y)
    }
}

/// IC(0)/MIC(0) of a [`Csr`] matrix as a [`Preconditioner`].
pub struct IcPreconditioner<'a> {
    /// The matrix (its pattern).
    pub a: &'a Csr,
    /// Its factorisation.
    pub ic: &'a IncompleteCholesky,
}

impl Preconditioner for IcPreconditioner<'_> {
    fn precondition(&mut self, r: &[f64], z: &mut [f64]) {
        self.ic.apply(self.a, r, z)
    }
}

/// Solves A x = b by CG preconditioned with the incomplete factorisation `m` of `a`; see
/// [`pcg_with`].
pub fn pcg(
    a: &Csr,
    m: &IncompleteCholesky,
    b: &[f64],
    x: &mut [f64],
    tol: f64,
    scale: f64,
    max_iter: usize,
    w: &mut PcgWork,
) -> SolveInfo {
    pcg_with(
        a,
        &mut IcPreconditioner { a, ic: m },
        b,
        x,
        tol,
        scale,
        max_iter,
        w,
    )
}

/// Solves A x = b by CG preconditioned with `m`, from the initial guess in `x`, until
/// ‖r‖₂ ≤ tol × scale or `max_iter` iterations. Breakdown (pᵀAp ≤ 0 or non-finite) stops
/// with `converged = false`.
pub fn pcg_with<A: Operator, M: Preconditioner>(
    a: &A,
    m: &mut M,
    b: &[f64],
    x: &mut [f64],
    tol: f64,
    scale: f64,
    max_iter: usize,
    w: &mut PcgWork,
) -> SolveInfo {
    let n = b.len();
    w.r.resize(n, 0.0);
    w.z.resize(n, 0.0);
    w.p.resize(n, 0.0);
    w.q.resize(n, 0.0);
    a.apply(x, &mut w.q);
    w.r.par_iter_mut()
        .zip(b.par_iter().zip(w.q.par_iter()))
        .with_min_len(BLOCK)
        .for_each(|(r, (b, q))| *r = b - q);
    let target = tol * scale;
    let mut rr = dot(&w.r, &w.r, &mut w.partial);
    if scale.is_nan() || scale <= 0.0 || rr.sqrt() <= target {
        return SolveInfo {
            iterations: 0,
            residual: if scale > 0.0 { rr.sqrt() / scale } else { 0.0 },
            converged: true,
        };
    }
    m.precondition(&w.r, &mut w.z);
    w.p.copy_from_slice(&w.z);
    let mut rz = dot(&w.r, &w.z, &mut w.partial);
    for it in 1..=max_iter {
        a.apply(&w.p, &mut w.q);
        let pq = dot(&w.p, &w.q, &mut w.partial);
        if pq.is_nan() || pq <= 0.0 || pq.is_infinite() {
            return SolveInfo {
                iterations: it,
                residual: rr.sqrt() / scale,
                converged: false,
            };
        }
        let alpha = rz / pq;
        rr = update_and_norm(alpha, x, &w.p, &mut w.r, &w.q, &mut w.partial);
        if !rr.is_finite() {
            return SolveInfo {
                iterations: it,
                residual: f64::INFINITY,
                converged: false,
            };
        }
        if rr.sqrt() <= target {
            return SolveInfo {
                iterations: it,
                residual: rr.sqrt() / scale,
                converged: true,
            };
        }
        m.precondition(&w.r, &mut w.z);
        let rz_new = dot(&w.r, &w.z, &mut w.partial);
        let beta = rz_new / rz;
        rz = rz_new;
        w.p.par_iter_mut()
            .zip(w.z.par_iter())
            .with_min_len(BLOCK)
            .for_each(|(p, z)| *p = z + beta * *p);
    }
    SolveInfo {
        iterations: max_iter,
        residual: rr.sqrt() / scale,
        converged: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn laplacian(n: usize) -> Csr {
        // 2D Dirichlet Laplacian on n × n
        let idx = |i: usize, j: usize| (i + n * j) as u32;
        let mut rows = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let mut r = vec![idx(i, j)];
                if i > 0 {
                    r.push(idx(i - 1, j));
                }
                if i + 1 < n {
                    r.push(idx(i + 1, j));
                }
                if j > 0 {
                    r.push(idx(i, j - 1));
                }
                if j + 1 < n {
                    r.push(idx(i, j + 1));
                }
                rows.push(r);
            }
        }
        let mut a = Csr::from_pattern(rows);
        for i in 0..a.n {
            for p in a.row_ptr[i]..a.row_ptr[i + 1] {
                a.val[p] = if a.col[p] as usize == i { 4.0 } else { -1.0 };
            }
        }
        a
    }

    #[test]
    fn padded_rows_give_the_same_product() {
        // Cost: < 1 ms. Reference: the unpadded matrix's product (and the blocked dot
        // against a plain serial sum to round-off). Rows of 3, 4 and 5 entries padded to 5
        // (the general fixed-width loop), and rows padded to 9 (the unrolled loop), on more
        // than one block of rows.
        for (n, extra) in [(70usize, 0usize), (70, 4)] {
            let plain = laplacian(n);
            let rows: Vec<Vec<u32>> = (0..plain.n)
                .map(|i| {
                    let mut r = plain.col[plain.row_ptr[i]..plain.row_ptr[i + 1]].to_vec();
                    // columns that only widen the rows (value 0 in both matrices)
                    for e in 1..=extra {
                        r.push(((i + e * 97) % plain.n) as u32);
                    }
                    r
                })
                .collect();
            let (mut a, mut b) = (
                Csr::from_pattern(rows.clone()),
                Csr::from_pattern_padded(rows),
            );
            assert_eq!(b.width, if extra == 0 { 5 } else { 9 });
            for m in [&mut a, &mut b] {
                for i in 0..m.n {
                    for p in m.row_ptr[i]..m.row_ptr[i + 1] {
                        let j = m.col[p] as usize;
                        if p == m.diag[i] {
                            m.val[p] = 4.0 + (i % 7) as f64;
                        } else if j != i
                            && plain.col[plain.row_ptr[i]..plain.row_ptr[i + 1]]
                                .contains(&(j as u32))
                        {
                            m.val[p] = -1.0 - (j % 3) as f64 * 0.1;
                        }
                    }
                }
            }
            let x: Vec<f64> = (0..a.n).map(|i| ((i * 7919) % 101) as f64 - 50.5).collect();
            let (mut ya, mut yb) = (vec![0.0; a.n], vec![0.0; a.n]);
            a.matvec(&x, &mut ya);
            b.matvec(&x, &mut yb);
            for (i, (p, q)) in ya.iter().zip(&yb).enumerate() {
                assert_eq!(p.to_bits(), q.to_bits(), "row {i}: {p} != {q}");
            }
            let serial: f64 = ya.iter().zip(&x).map(|(p, q)| p * q).sum();
            let blocked = dot(&ya, &x, &mut Vec::new());
            assert!(
                (blocked - serial).abs() <= 1e-12 * serial.abs(),
                "{blocked} {serial}"
            );
        }
    }

    #[test]
    fn pcg_solves_a_poisson_problem_with_both_preconditioners() {
        // Cost: ~1 ms. Reference: A x = A x_exact recovered to the tolerance; MIC(0) needs
        // fewer iterations than IC(0) on the Laplacian (Gustafsson 1978).
        let a = laplacian(40);
        let xe: Vec<f64> = (0..a.n)
            .map(|i| ((i * 7919) % 101) as f64 / 101.0)
            .collect();
        let mut b = vec![0.0; a.n];
        a.matvec(&xe, &mut b);
        let mut its = Vec::new();
        for tau in [0.0, 0.97] {
            let mut m = IncompleteCholesky::default();
            m.factor(&a, tau);
            assert_eq!(m.replaced_pivots, 0);
            let mut x = vec![0.0; a.n];
            let mut w = PcgWork::default();
            let bn = dot(&b, &b, &mut Vec::new()).sqrt();
            let info = pcg(&a, &m, &b, &mut x, 1e-10, bn, 500, &mut w);
            assert!(info.converged);
            let err = x
                .iter()
                .zip(&xe)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(err < 1e-7, "error {err}");
            its.push(info.iterations);
        }
        assert!(its[1] < its[0], "MIC {} vs IC {}", its[1], its[0]);
    }

    #[test]
    fn iteration_limit_is_reported() {
        // Cost: nothing. Reference: the contract — not converged within max_iter.
        let a = laplacian(30);
        let b = vec![1.0; a.n];
        let mut m = IncompleteCholesky::default();
        m.factor(&a, 0.0);
        let mut x = vec![0.0; a.n];
        let info = pcg(&a, &m, &b, &mut x, 1e-14, 1.0, 2, &mut PcgWork::default());
        assert!(!info.converged);
        assert_eq!(info.iterations, 2);
    }
}
