//! The dense walk's contact tests: which listed pairs touch, 64 at a time, as the bits of a mask
//! (`sim.rs`, the dense form of the force pass).
//!
//! A pair (i, j) touches when `!(|x_i − x_j|² >= (R_i + R_j)²)`: the test of
//! [`crate::contact::Geometry::pair`] on the same values, written so that a NaN counts as
//! touching and goes on to the contact law, which reports it. Each particle's position and
//! radius are one 32-byte record ([`Xr`]), written by the last pass's kicks when it took this
//! step's first half (`sim.rs`, `KickIn::drift`), otherwise copied from the state's arrays at
//! the start of the pass.
//!
//! Where the CPU has AVX2 ([`hits`] takes `pulp`'s run-time token) the test takes four pairs at
//! a time: the four pairs' records are subtracted (and, for the radii, added) as whole
//! records, then transposed so that each coordinate of the four Δx fills one vector. Every lane
//! does the scalar test's operations in the scalar test's order — Δx = x_i − x_j,
//! (Δx₀² + Δx₁²) + Δx₂², R_i + R_j, its square, then "not greater or equal, unordered true" —
//! and IEEE 754 rounds each the same in any lane width, so both paths give the same bits
//! (`the_vector_test_gives_the_scalar_tests_bits` below, on random, tangent and non-finite
//! pairs). The Δx, |Δx|² and radii of each pair are kept for the batch ([`Group`]), so that the
//! walk does not read the records and subtract again for the pairs that touch.
//!
//! In a group without cross pairs (almost all of them) [`pack`] goes further: each four
//! pairs' results are left-packed (the touching lanes moved to the front, in order, by one
//! permutation per vector) and stored whole at the end of the batch, with the four pairs'
//! histories, which lie in one run of memory, transposed the same way; the batch then grows by
//! the number touching. The walk neither tests the mask's bits one by one nor copies each
//! pair's values out of a [`Group`]: the same values in the same lanes (data movement only;
//! `packing_keeps_the_touching_pairs_in_order_with_the_tests_values`), and 846 → 808
//! instructions per particle-step at rest, 817 → 782 collapsing (823 and 796 with the
//! histories copied one by one instead of transposed) (cachegrind, as below).
//!
//! Measured against the scalar loop it replaced (which tested one pair at a time and read the
//! records again for the batch): the same bits, and 996 → 910 instructions per particle-step
//! on the 15k packing at rest, 963 → 879 collapsing (its tube removed), 1 thread, no budget
//! (cachegrind, a throwaway probe; at rest the vector test alone 996 → 941, keeping Δx and
//! |Δx|² → 921, the radii too → 910). Wall time
//! did not resolve the difference on the shared 2-core host it was measured on (interleaved
//! rounds, the spread between rounds larger than the change).

use crate::contact::batch::{Batch, LANES};
use crate::sim::MIN_LEN;
use crate::vector::{assert_dim, Vect};
use rayon::prelude::*;

/// A particle's position and radius in one 32-byte record: `v[..D]` = x, `v[D]` = R, the rest
/// +0 (in 2D, 24 bytes of data padded to 32). The dense walk's contact tests read both for
/// each listed pair (and its wall tests the position, still in the cache from them), and a
/// partner then costs one cache line and one bounds check instead of two of each (`x` and
/// `radius` are separate arrays, [`crate::Particles`]); the vector test loads a record as
/// one 256-bit value. Against the two arrays, the same bits and 1,099 → 996
/// instructions per particle-step on the 15k packing at rest, 1,066 → 963 collapsing (its tube
/// removed), 1 thread, no budget (cachegrind, a throwaway probe).
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(32))]
pub(crate) struct Xr<const D: usize> {
    v: [f64; 4],
}

impl<const D: usize> Xr<D> {
    /// The record of position `x` and radius `r`.
    #[inline(always)]
    pub(crate) fn new(x: &Vect<D>, r: f64) -> Self {
        const { assert_dim::<D>() };
        let mut v = [0.0; 4];
        v[..D].copy_from_slice(x.as_slice());
        v[D] = r;
        Self { v }
    }

    /// Whether two records hold the same bits.
    pub(crate) fn same_bits(&self, o: &Self) -> bool {
        (self.v.iter().zip(&o.v)).all(|(a, b)| a.to_bits() == b.to_bits())
    }

    /// The position.
    #[inline(always)]
    pub(crate) fn x(&self) -> Vect<D> {
        Vect::<D>::from_fn(|c, _| self.v[c])
    }

    /// The radius.
    #[inline(always)]
    pub(crate) fn r(&self) -> f64 {
        self.v[D]
    }

    /// `xr[k]` = (x[k], radius[k]) for every particle, resized to their number.
    pub(crate) fn fill(xr: &mut Vec<Self>, x: &[Vect<D>], radius: &[f64]) {
        debug_assert_eq!(x.len(), radius.len());
        xr.resize(x.len(), Self::default());
        xr.par_chunks_mut(MIN_LEN)
            .zip(x.par_chunks(MIN_LEN).zip(radius.par_chunks(MIN_LEN)))
            .for_each(|(out, (x, r))| {
                for (o, (x, &r)) in out.iter_mut().zip(x.iter().zip(r)) {
                    *o = Self::new(x, r);
                }
            });
    }
}

/// The run-time token of the dense walk's vector paths (the tests, [`pack`] and
/// [`crate::scatter`]): `Some` where the CPU has AVX2 (and the rest of x86-64-v3), found once
/// per force pass.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Simd(#[cfg(target_arch = "x86_64")] Option<pulp::x86::V3>);

impl Simd {
    /// The best the CPU has.
    pub(crate) fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        return Self(pulp::x86::V3::try_new());
        #[cfg(not(target_arch = "x86_64"))]
        Self()
    }

    /// The AVX2 token, where the CPU has it.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub(crate) fn v3(self) -> Option<pulp::x86::V3> {
        self.0
    }

    /// For the tests of the vector paths: on a CPU with x86-64-v3 (AVX2, FMA, BMI1/2, LZCNT:
    /// this project's CI and bench hosts) [`Simd::detect`] must find the vector path, so that
    /// it is the one compared; without it only the scalar path is checked (pulp's V3 also
    /// needs SSE4.2, POPCNT and FXSR, which every CPU with AVX2 has).
    #[cfg(test)]
    pub(crate) fn assert_detected() {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::is_x86_feature_detected as has;
            let v3 = has!("avx2") && has!("fma") && has!("bmi1") && has!("bmi2") && has!("lzcnt");
            assert!(!v3 || Self::detect().0.is_some(), "x86-64-v3 not detected");
        }
    }

    /// Asks the CPU to bring the cache line holding `x` into its caches (`prefetcht0`): a hint,
    /// which reads no value, writes none and cannot fault, so it changes no bit; nothing where
    /// the CPU lacks the token.
    #[inline(always)]
    pub(crate) fn prefetch<T>(self, x: &T) {
        #[cfg(target_arch = "x86_64")]
        if let Some(v3) = self.0 {
            const T0: i32 = core::arch::x86_64::_MM_HINT_T0;
            v3.sse
                ._mm_prefetch::<T0>(std::ptr::from_ref(x).cast::<i8>());
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = x;
    }

    /// The scalar paths only (for the tests of the vector paths).
    #[cfg(test)]
    pub(crate) fn scalar() -> Self {
        #[cfg(target_arch = "x86_64")]
        return Self(None);
        #[cfg(not(target_arch = "x86_64"))]
        Self()
    }
}

/// Pairs per group of [`hits`]: one bit each of a `u64` mask.
pub(crate) const GROUP: usize = u64::BITS as usize;

/// Δx = x_i − x_j, |Δx|² and the radii of each pair of a group, as the test computed and read
/// them: for the pairs that touch, the contact law's inputs, which the walk copies into its
/// batch (in a group with cross pairs; [`pack`] in the others) instead of reading the records
/// and subtracting again.
#[derive(Clone, Debug)]
pub(crate) struct Group<const D: usize> {
    /// Component c of pair b's Δx at `del[c][b]`.
    pub(crate) del: [[f64; GROUP]; D],
    /// |Δx|², (Δx₀² + Δx₁²) + Δx₂² (nalgebra's `norm_squared` order).
    pub(crate) rsq: [f64; GROUP],
    /// R_i.
    pub(crate) ri: [f64; GROUP],
    /// R_j.
    pub(crate) rj: [f64; GROUP],
}

impl<const D: usize> Default for Group<D> {
    fn default() -> Self {
        Self {
            del: [[0.0; GROUP]; D],
            rsq: [0.0; GROUP],
            ri: [0.0; GROUP],
            rj: [0.0; GROUP],
        }
    }
}

/// Bit b set when pair (gi[b], gj[b]) touches (at most [`GROUP`] pairs; `gi` and `gj` of one
/// length), and each pair's Δx, |Δx|² and radii in `g`.
#[inline(always)]
pub(crate) fn hits<const D: usize>(
    simd: Simd,
    xr: &[Xr<D>],
    gi: &[u32],
    gj: &[u32],
    g: &mut Group<D>,
) -> u64 {
    // The vector path's lane masks are written for D = 2 and D = 3.
    const { assert_dim::<D>() };
    debug_assert!(gi.len() == gj.len() && gi.len() <= GROUP);
    #[cfg(target_arch = "x86_64")]
    if let Some(v3) = simd.0 {
        return v3.vectorize(
            #[inline(always)]
            || hits_v3(v3, xr, gi, gj, g),
        );
    }
    let _ = simd;
    hits_scalar(xr, gi, gj, 0, g)
}

/// The scalar test of pairs `from..` of the group.
#[inline(always)]
fn hits_scalar<const D: usize>(
    xr: &[Xr<D>],
    gi: &[u32],
    gj: &[u32],
    from: usize,
    g: &mut Group<D>,
) -> u64 {
    let mut hits = 0u64;
    for (b, (&i, &j)) in gi.iter().zip(gj).enumerate().take(GROUP).skip(from) {
        let (pa, pb) = (&xr[i as usize], &xr[j as usize]);
        let del = pa.x() - pb.x();
        let radsum = pa.r() + pb.r();
        let rsq = del.norm_squared();
        for c in 0..D {
            g.del[c][b] = del[c];
        }
        g.rsq[b] = rsq;
        (g.ri[b], g.rj[b]) = (pa.r(), pb.r());
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        let hit = !(rsq >= radsum * radsum);
        hits |= u64::from(hit) << b;
    }
    hits
}

/// Four pairs' contact tests at once: their Δx (one vector per component), |Δx|², R_i and R_j,
/// and which touch (bit k for pair k).
#[cfg(target_arch = "x86_64")]
struct Quad {
    del: [std::arch::x86_64::__m256d; 3],
    rsq: std::arch::x86_64::__m256d,
    ri: std::arch::x86_64::__m256d,
    rj: std::arch::x86_64::__m256d,
    hits: u64,
}

/// The vector test of pairs (i[k], j[k]), k < 4.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn quad<const D: usize>(v3: pulp::x86::V3, xr: &[Xr<D>], i: &[u32], j: &[u32]) -> Quad {
    use std::arch::x86_64::{__m256d, _CMP_NGE_UQ};
    let avx = v3.avx;
    // Record i − record j, except lane D: R_i + R_j; and the two records.
    let pair = |i: u32, j: u32| -> [__m256d; 3] {
        let a: __m256d = pulp::cast(xr[i as usize].v);
        let b: __m256d = pulp::cast(xr[j as usize].v);
        let (del, sum) = (avx._mm256_sub_pd(a, b), avx._mm256_add_pd(a, b));
        let t = if D == 3 {
            avx._mm256_blend_pd::<0b1000>(del, sum)
        } else {
            avx._mm256_blend_pd::<0b0100>(del, sum)
        };
        [t, a, b]
    };
    // Lane D (the radius) of four records, in order.
    let radii = |r: [__m256d; 4]| -> __m256d {
        let (lo, hi) = if D == 3 {
            (
                avx._mm256_unpackhi_pd(r[0], r[1]),
                avx._mm256_unpackhi_pd(r[2], r[3]),
            )
        } else {
            (
                avx._mm256_unpacklo_pd(r[0], r[1]),
                avx._mm256_unpacklo_pd(r[2], r[3]),
            )
        };
        avx._mm256_permute2f128_pd::<0x31>(lo, hi)
    };
    let [t0, a0, b0] = pair(i[0], j[0]);
    let [t1, a1, b1] = pair(i[1], j[1]);
    let [t2, a2, b2] = pair(i[2], j[2]);
    let [t3, a3, b3] = pair(i[3], j[3]);
    // The 4 × 4 transpose: row c of the result is lane c of t0..t3.
    let u0 = avx._mm256_unpacklo_pd(t0, t1);
    let u1 = avx._mm256_unpackhi_pd(t0, t1);
    let u2 = avx._mm256_unpacklo_pd(t2, t3);
    let u3 = avx._mm256_unpackhi_pd(t2, t3);
    let c0 = avx._mm256_permute2f128_pd::<0x20>(u0, u2);
    let c1 = avx._mm256_permute2f128_pd::<0x20>(u1, u3);
    let c2 = avx._mm256_permute2f128_pd::<0x31>(u0, u2);
    let c3 = avx._mm256_permute2f128_pd::<0x31>(u1, u3);
    let mut rsq = avx._mm256_add_pd(avx._mm256_mul_pd(c0, c0), avx._mm256_mul_pd(c1, c1));
    let radsum = if D == 3 {
        rsq = avx._mm256_add_pd(rsq, avx._mm256_mul_pd(c2, c2));
        c3
    } else {
        c2
    };
    let hit = avx._mm256_cmp_pd::<_CMP_NGE_UQ>(rsq, avx._mm256_mul_pd(radsum, radsum));
    Quad {
        del: [c0, c1, c2],
        rsq,
        ri: radii([a0, a1, a2, a3]),
        rj: radii([b0, b1, b2, b3]),
        hits: avx._mm256_movemask_pd(hit) as u64 & 0xf,
    }
}

/// The vector test, four pairs at a time, the last `len % 4` by [`hits_scalar`].
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn hits_v3<const D: usize>(
    v3: pulp::x86::V3,
    xr: &[Xr<D>],
    gi: &[u32],
    gj: &[u32],
    g: &mut Group<D>,
) -> u64 {
    let n = gi.len().min(gj.len());
    let (gi, gj) = (&gi[..n], &gj[..n]);
    let mut hits = 0u64;
    let quads = gi.chunks_exact(4).zip(gj.chunks_exact(4));
    for (q, (i, j)) in quads.enumerate() {
        let t = quad(v3, xr, i, j);
        let store = |to: &mut [f64; GROUP], v: std::arch::x86_64::__m256d| {
            to[4 * q..4 * q + 4].copy_from_slice(&pulp::cast::<_, [f64; 4]>(v));
        };
        for c in 0..D {
            store(&mut g.del[c], t.del[c]);
        }
        store(&mut g.rsq, t.rsq);
        store(&mut g.ri, t.ri);
        store(&mut g.rj, t.rj);
        hits |= t.hits << (4 * q);
    }
    hits | hits_scalar(xr, gi, gj, n - n % 4, g)
}

/// The touching pairs of a group appended to the batch, in list order: each one's slot
/// (`q0 + b` for pair b), particles, Δx, |Δx|², radii (as the test computed and read them)
/// and history (`hist[slot]`), `bt` handed to `flush` (which empties it) whenever fewer than
/// four lanes are left; the touching pairs as the bits of the result, as [`hits`] gives them.
/// The batch has four lanes free on return (and is flushed first if it has fewer on entry).
///
/// Where the CPU has AVX2 each four pairs' results are left-packed (the touching lanes moved
/// to the front, in order, by one permutation from [`PACK`]) and stored whole at the batch's
/// end, which then grows by the number touching: the walk does not test the bits one by one
/// nor copy each pair's values from a [`Group`]. Data movement only: the same values as
/// [`hits`] then the copy.
#[inline(always)]
pub(crate) fn pack<const D: usize>(
    simd: Simd,
    xr: &[Xr<D>],
    gi: &[u32],
    gj: &[u32],
    q0: usize,
    hist: &mut [Vect<D>],
    bt: &mut Batch<D>,
    flush: &mut impl FnMut(&mut Batch<D>, &mut [Vect<D>]),
) -> u64 {
    const { assert_dim::<D>() };
    debug_assert!(gi.len() == gj.len() && gi.len() <= GROUP);
    // Four lanes free on entry (the walk keeps them free; this makes sure), and after each
    // pair or four pairs below.
    keep_four_free(hist, bt, flush);
    #[cfg(target_arch = "x86_64")]
    if let Some(v3) = simd.0 {
        return v3.vectorize(
            #[inline(always)]
            || pack_v3(v3, xr, gi, gj, q0, hist, bt, flush),
        );
    }
    let _ = simd;
    pack_scalar(xr, gi, gj, 0, q0, hist, bt, flush)
}

/// The batch handed to `flush` when fewer than four lanes are left.
#[inline(always)]
fn keep_four_free<const D: usize>(
    hist: &mut [Vect<D>],
    bt: &mut Batch<D>,
    flush: &mut impl FnMut(&mut Batch<D>, &mut [Vect<D>]),
) {
    if bt.len > LANES - 4 {
        flush(bt, hist);
        debug_assert_eq!(bt.len, 0, "flush must empty the batch");
    }
}

/// One touching pair appended to the batch: its slot q, particles i and j, Δx (component c
/// `del(c)`), |Δx|², radii and history `h`.
#[inline(always)]
pub(crate) fn push<const D: usize>(
    bt: &mut Batch<D>,
    q: usize,
    (i, j): (u32, u32),
    del: impl Fn(usize) -> f64,
    rsq: f64,
    (ri, rj): (f64, f64),
    h: &Vect<D>,
) {
    // bt.len < LANES (the callers flush a batch with fewer than four lanes free); the
    // remainder only tells the compiler so, sparing the bounds checks.
    let l = bt.len % LANES;
    bt.slot[l] = q as u32;
    (bt.i[l], bt.j[l]) = (i, j);
    for c in 0..D {
        bt.del[c][l] = del(c);
        bt.s[c][l] = h[c];
    }
    bt.rsq[l] = rsq;
    (bt.ri[l], bt.rj[l]) = (ri, rj);
    bt.len += 1;
}

/// The scalar [`pack`] of pairs `from..` of the group.
#[inline(always)]
fn pack_scalar<const D: usize>(
    xr: &[Xr<D>],
    gi: &[u32],
    gj: &[u32],
    from: usize,
    q0: usize,
    hist: &mut [Vect<D>],
    bt: &mut Batch<D>,
    flush: &mut impl FnMut(&mut Batch<D>, &mut [Vect<D>]),
) -> u64 {
    let mut hits = 0u64;
    for (b, (&i, &j)) in gi.iter().zip(gj).enumerate().take(GROUP).skip(from) {
        let (pa, pb) = (&xr[i as usize], &xr[j as usize]);
        let del = pa.x() - pb.x();
        let radsum = pa.r() + pb.r();
        let rsq = del.norm_squared();
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        if !(rsq >= radsum * radsum) {
            hits |= 1 << b;
            let q = q0 + b;
            let h = hist[q];
            push(bt, q, (i, j), |c| del[c], rsq, (pa.r(), pb.r()), &h);
            keep_four_free(hist, bt, flush);
        }
    }
    hits
}

/// `PACK[m]`: for the 4-bit mask m of the lanes that touch, the two permutations (indices of
/// 32-bit lanes, `_mm256_permutevar8x32`) that left-pack them: `PACK[m][..8]` for four 64-bit
/// lanes (result lane p ← the p-th set lane, as its two 32-bit halves), `PACK[m][8..]` for
/// two groups of four 32-bit lanes (lane p ← the p-th set lane, lane 4 + p ← lane 4 + the p-th
/// set lane). The lanes past the number set take lane 0 or 4: stored, never read.
#[cfg(any(target_arch = "x86_64", test))]
static PACK: [[u32; 16]; 16] = {
    let mut t = [[0u32; 16]; 16];
    let mut m = 0;
    while m < 16 {
        let (mut p, mut s) = (0, 0);
        while s < 4 {
            if (m >> s) & 1 == 1 {
                t[m][2 * p] = 2 * s as u32;
                t[m][2 * p + 1] = 2 * s as u32 + 1;
                t[m][8 + p] = s as u32;
                t[m][12 + p] = 4 + s as u32;
                p += 1;
            }
            s += 1;
        }
        while p < 4 {
            t[m][12 + p] = 4;
            p += 1;
        }
        m += 1;
    }
    t
};

/// The histories of four consecutive pairs (records of D values) as D vectors, component c
/// of pair k in lane k of vector c: the 4 × D transpose of `h`, which is one run of memory.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn histories<const D: usize>(v3: pulp::x86::V3, h: &[Vect<D>]) -> [std::arch::x86_64::__m256d; D] {
    use std::arch::x86_64::__m256d;
    let avx = v3.avx;
    let at = |k: usize| h[k / D][k % D];
    let run = |k: usize| -> __m256d { pulp::cast([at(k), at(k + 1), at(k + 2), at(k + 3)]) };
    let mut out = [avx._mm256_setzero_pd(); D];
    if D == 3 {
        // a = x0 y0 z0 x1, b = y1 z1 x2 y2, c = z2 x3 y3 z3.
        let (a, b, c) = (run(0), run(4), run(8));
        let ab = avx._mm256_permute2f128_pd::<0x30>(a, b); // x0 y0 x2 y2
        let ac = avx._mm256_permute2f128_pd::<0x21>(a, c); // z0 x1 z2 x3
        let bc = avx._mm256_permute2f128_pd::<0x30>(b, c); // y1 z1 y3 z3
        out[0] = avx._mm256_shuffle_pd::<0b1010>(ab, ac);
        out[1] = avx._mm256_shuffle_pd::<0b0101>(ab, bc);
        out[D - 1] = avx._mm256_shuffle_pd::<0b1010>(ac, bc);
    } else {
        // a = x0 y0 x1 y1, b = x2 y2 x3 y3.
        let (a, b) = (run(0), run(4));
        let x = avx._mm256_unpacklo_pd(a, b); // x0 x2 x1 x3
        let y = avx._mm256_unpackhi_pd(a, b); // y0 y2 y1 y3
        out[0] = v3.avx2._mm256_permute4x64_pd::<0b11_01_10_00>(x);
        out[1] = v3.avx2._mm256_permute4x64_pd::<0b11_01_10_00>(y);
    }
    out
}

/// The vector [`pack`], four pairs at a time, the last `len % 4` by [`pack_scalar`].
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn pack_v3<const D: usize>(
    v3: pulp::x86::V3,
    xr: &[Xr<D>],
    gi: &[u32],
    gj: &[u32],
    q0: usize,
    hist: &mut [Vect<D>],
    bt: &mut Batch<D>,
    flush: &mut impl FnMut(&mut Batch<D>, &mut [Vect<D>]),
) -> u64 {
    use std::arch::x86_64::{__m128i, __m256i};
    let avx2 = v3.avx2;
    let n = gi.len().min(gj.len());
    let (gi, gj) = (&gi[..n], &gj[..n]);
    let mut hits = 0u64;
    let quads = gi.chunks_exact(4).zip(gj.chunks_exact(4));
    for (q, (i, j)) in quads.enumerate() {
        let t = quad(v3, xr, i, j);
        hits |= t.hits << (4 * q);
        // Four lanes from l, free (the batch keeps four free).
        let l = bt.len.min(LANES - 4);
        let perm: [__m256i; 2] = pulp::cast(PACK[t.hits as usize]);
        let put = |to: &mut [f64; LANES], v: std::arch::x86_64::__m256d| {
            let v = avx2._mm256_permutevar8x32_ps(pulp::cast(v), perm[0]);
            to[l..l + 4].copy_from_slice(&pulp::cast::<_, [f64; 4]>(v));
        };
        for c in 0..D {
            put(&mut bt.del[c], t.del[c]);
        }
        put(&mut bt.rsq, t.rsq);
        put(&mut bt.ri, t.ri);
        put(&mut bt.rj, t.rj);
        // i in the low half, j in the high half; the slots q0 + 4q + (set lane).
        let ij: [u32; 8] = [i[0], i[1], i[2], i[3], j[0], j[1], j[2], j[3]];
        let ij: [u32; 8] = pulp::cast(avx2._mm256_permutevar8x32_epi32(pulp::cast(ij), perm[1]));
        bt.i[l..l + 4].copy_from_slice(&ij[..4]);
        bt.j[l..l + 4].copy_from_slice(&ij[4..]);
        let lanes: [__m128i; 2] = pulp::cast(perm[1]);
        let base = v3.sse2._mm_set1_epi32((q0 + 4 * q) as i32);
        let slots: [u32; 4] = pulp::cast(v3.sse2._mm_add_epi32(lanes[0], base));
        bt.slot[l..l + 4].copy_from_slice(&slots);
        for (c, h) in histories(v3, &hist[q0 + 4 * q..][..4])
            .into_iter()
            .enumerate()
        {
            put(&mut bt.s[c % D], h);
        }
        bt.len = l + t.hits.count_ones() as usize;
        keep_four_free(hist, bt, flush);
    }
    hits | pack_scalar(xr, gi, gj, n - n % 4, q0, hist, bt, flush)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// Particles and pairs for both paths: random ones (about half touching), ones exactly
    /// tangent (|Δx| = R_i + R_j on representable values), coincident ones and non-finite
    /// ones (NaN and ∞ coordinates and radii: a NaN must count as touching, as in
    /// `Geometry::pair`); the first 8 pairs are the special ones.
    fn fixture<const D: usize>() -> (Vec<Xr<D>>, Vec<u32>, Vec<u32>) {
        let mut rng = Rng::new(7);
        let n = 200;
        let mut xr: Vec<Xr<D>> = (0..n)
            .map(|_| {
                let x = Vect::<D>::from_fn(|_, _| rng.uniform() * 0.01);
                Xr::new(&x, 0.002 + 0.001 * rng.uniform())
            })
            .collect();
        // Tangent: particle 1 at distance 0.25 + 0.25 from particle 0, along axis 0.
        xr[0] = Xr::new(&Vect::<D>::zeros(), 0.25);
        let mut t = Vect::<D>::zeros();
        t[0] = 0.5;
        xr[1] = Xr::new(&t, 0.25);
        xr[2] = Xr::new(&Vect::<D>::zeros(), 0.0);
        let mut nan = Vect::<D>::zeros();
        nan[D - 1] = f64::NAN;
        xr[3] = Xr::new(&nan, 0.001);
        xr[4] = Xr::new(&Vect::<D>::from_element(0.005), f64::NAN);
        xr[5] = Xr::new(&Vect::<D>::from_element(f64::INFINITY), 0.001);
        let special = [
            (0, 1),
            (1, 0),
            (0, 2),
            (2, 2),
            (3, 7),
            (8, 4),
            (5, 9),
            (5, 5),
        ];
        let mut pi: Vec<u32> = special.iter().map(|p| p.0).collect();
        let mut pj: Vec<u32> = special.iter().map(|p| p.1).collect();
        for _ in 0..500 {
            pi.push((rng.uniform() * n as f64) as u32 % n as u32);
            pj.push((rng.uniform() * n as f64) as u32 % n as u32);
        }
        (xr, pi, pj)
    }

    /// The scalar test written out again here, not either path: bit b for pair b touching.
    fn reference<const D: usize>(xr: &[Xr<D>], gi: &[u32], gj: &[u32]) -> u64 {
        let mut m = 0u64;
        for (b, (&i, &j)) in gi.iter().zip(gj).enumerate() {
            let (a, c) = (&xr[i as usize], &xr[j as usize]);
            let mut rsq = 0.0;
            for k in 0..D {
                let d = a.v[k] - c.v[k];
                rsq += d * d;
            }
            let rs = a.v[D] + c.v[D];
            // Touching: closer than R_i + R_j, or not comparable (a NaN).
            if matches!(
                rsq.partial_cmp(&(rs * rs)),
                None | Some(std::cmp::Ordering::Less)
            ) {
                m |= 1 << b;
            }
        }
        m
    }

    /// Both paths of [`hits`] on the [`fixture`], against [`reference`]: every group length
    /// from 0 to 64, so that the scalar tail runs at each remainder.
    fn both_paths_agree<const D: usize>() {
        let (xr, pi, pj) = fixture::<D>();
        let reference = |gi: &[u32], gj: &[u32]| reference(&xr, gi, gj);
        let (fast, slow) = (Simd::detect(), Simd::scalar());
        Simd::assert_detected();
        let mut touching = 0;
        for len in 0..=GROUP {
            for start in [0, 3, 64, 200, 436] {
                let (gi, gj) = (&pi[start..start + len], &pj[start..start + len]);
                let want = reference(gi, gj);
                let (mut gs, mut gf) = (Group::<D>::default(), Group::<D>::default());
                assert_eq!(
                    hits(slow, &xr, gi, gj, &mut gs),
                    want,
                    "scalar, {len} pairs from {start}"
                );
                assert_eq!(
                    hits(fast, &xr, gi, gj, &mut gf),
                    want,
                    "vector, {len} pairs from {start}"
                );
                // Δx and |Δx|² as Geometry::pair computes them, bit for bit.
                for b in 0..len {
                    let (a, c) = (&xr[gi[b] as usize], &xr[gj[b] as usize]);
                    let del = a.x() - c.x();
                    let bits = |g: &Group<D>| -> Vec<u64> {
                        (0..D)
                            .map(|k| g.del[k][b].to_bits())
                            .chain([g.rsq[b].to_bits(), g.ri[b].to_bits(), g.rj[b].to_bits()])
                            .collect()
                    };
                    let want: Vec<u64> = del
                        .iter()
                        .map(|d| d.to_bits())
                        .chain([
                            del.norm_squared().to_bits(),
                            a.r().to_bits(),
                            c.r().to_bits(),
                        ])
                        .collect();
                    assert_eq!(bits(&gs), want, "scalar Δx, pair {b} of {len} from {start}");
                    assert_eq!(bits(&gf), want, "vector Δx, pair {b} of {len} from {start}");
                }
                touching += want.count_ones();
            }
        }
        // The tangent pairs and the two points of radius 0 at one place do not touch, a point
        // inside a sphere does; a NaN coordinate or radius, or ∞ − ∞, touches; an ∞ distance
        // does not.
        let g = reference(&pi[..8], &pj[..8]);
        assert_eq!(g, 0b1011_0100, "{g:08b}");
        assert!(
            touching > 1000,
            "the random pairs must mix both outcomes: {touching}"
        );
    }

    #[test]
    fn the_vector_test_gives_the_scalar_tests_bits() {
        both_paths_agree::<3>();
        both_paths_agree::<2>();
    }

    /// One lane of a batch as bits: slot, i, j, then Δx, |Δx|², R_i, R_j and the history.
    fn lane<const D: usize>(bt: &Batch<D>, l: usize) -> Vec<u64> {
        let mut v = vec![
            u64::from(bt.slot[l]),
            u64::from(bt.i[l]),
            u64::from(bt.j[l]),
        ];
        v.extend((0..D).map(|c| bt.del[c][l].to_bits()));
        v.extend([bt.rsq[l], bt.ri[l], bt.rj[l]].map(f64::to_bits));
        v.extend((0..D).map(|c| bt.s[c][l].to_bits()));
        v
    }

    /// Both paths of [`pack`] on the [`fixture`]: the lanes they hand to `flush` and leave in
    /// the batch must be, in order, the lanes already there, then each touching pair (by
    /// [`reference`]) with its slot, particles, Δx and |Δx|² as `Geometry::pair` computes
    /// them, its radii and its history; every group length from 0 to 64, from several
    /// starting fills (so that the batch fills up mid-group, in the vector part and in the
    /// scalar tail), and four lanes left free on return.
    fn pack_agrees<const D: usize>() {
        let (xr, pi, pj) = fixture::<D>();
        let mut rng = Rng::new(3);
        let mut hist: Vec<Vect<D>> = (0..600)
            .map(|_| Vect::<D>::from_fn(|_, _| rng.uniform() - 0.5))
            .collect();
        hist[9] = Vect::<D>::from_element(-0.0);
        Simd::assert_detected();
        for simd in [Simd::scalar(), Simd::detect()] {
            for len in 0..=GROUP {
                for (start, fill) in [(0, 0), (3, 17), (64, 59), (200, 60), (436, 33)] {
                    let (gi, gj) = (&pi[start..start + len], &pj[start..start + len]);
                    let q0 = start + 7;
                    let mut bt = Batch::<D>::default();
                    let mut want = Vec::new();
                    // Lanes already there, every field distinct.
                    for l in 0..fill {
                        let u = l as u32;
                        (bt.slot[l], bt.i[l], bt.j[l]) = (1000 + u, 2000 + u, 3000 + u);
                        let f = l as f64;
                        for c in 0..D {
                            bt.del[c][l] = f + 0.125 * c as f64;
                            bt.s[c][l] = -f - 0.25 * c as f64;
                        }
                        (bt.rsq[l], bt.ri[l], bt.rj[l]) = (f * 3.0, f * 5.0, f * 7.0);
                        want.push(lane(&bt, l));
                    }
                    bt.len = fill;
                    let m = reference(&xr, gi, gj);
                    for b in (0..len).filter(|b| (m >> b) & 1 == 1) {
                        let (a, c) = (&xr[gi[b] as usize], &xr[gj[b] as usize]);
                        let del = a.x() - c.x();
                        let mut v = vec![(q0 + b) as u64, u64::from(gi[b]), u64::from(gj[b])];
                        v.extend(del.iter().map(|d| d.to_bits()));
                        v.extend([del.norm_squared(), a.r(), c.r()].map(f64::to_bits));
                        v.extend(hist[q0 + b].iter().map(|h| h.to_bits()));
                        want.push(v);
                    }
                    let mut got = Vec::new();
                    let n_hist = hist.len();
                    let mut flush = |bt: &mut Batch<D>, h: &mut [Vect<D>]| {
                        assert_eq!(h.len(), n_hist, "flush must get the caller's histories");
                        got.extend((0..bt.len).map(|l| lane(bt, l)));
                        bt.len = 0;
                    };
                    let hits = pack(simd, &xr, gi, gj, q0, &mut hist, &mut bt, &mut flush);
                    assert_eq!(hits, m, "{simd:?}: {len} pairs from {start}, {fill} filled");
                    assert!(bt.len + 4 <= LANES, "{simd:?}: {} lanes left", bt.len);
                    got.extend((0..bt.len).map(|l| lane(&bt, l)));
                    assert_eq!(
                        got, want,
                        "{simd:?}: {len} pairs from {start}, {fill} filled"
                    );
                }
            }
        }
    }

    #[test]
    fn packing_keeps_the_touching_pairs_in_order_with_the_tests_values() {
        pack_agrees::<3>();
        pack_agrees::<2>();
    }

    /// Each row of [`PACK`] moves the set lanes to the front, in order.
    #[test]
    fn the_pack_table_left_packs_each_mask() {
        for m in 0..16usize {
            let set: Vec<u32> = (0..4).filter(|s| (m >> s) & 1 == 1).collect();
            for (p, &s) in set.iter().enumerate() {
                assert_eq!(
                    PACK[m][2 * p..2 * p + 2],
                    [2 * s, 2 * s + 1],
                    "mask {m:04b}"
                );
                assert_eq!(
                    [PACK[m][8 + p], PACK[m][12 + p]],
                    [s, 4 + s],
                    "mask {m:04b}"
                );
            }
        }
    }
}
