//! The dense walk's per-particle contact sums (`sim.rs`, the dense form of the force pass): each
//! particle's Σ F and Σ n × F_t in one 64-byte record ([`Sum`]), and the scatter of a batch's
//! results into them ([`scatter`]).
//!
//! Pair (i, j) adds +F to i's force and −F to j's, and n × F_t to both torques (the step later
//! makes the torque −R (Σ n × F_t)). The sums are read and written once per touching pair and
//! side, so the particle arrays' layout (`Vect<D>` and `Vector3`, 8 bytes per component) costs
//! a load, an addition and a store per component. In a [`Sum`] each vector is padded to a
//! 256-bit value (the padding stays +0), so where the CPU has AVX2 (`pulp`'s run-time token,
//! as in [`crate::touching`]) a vector's update is one load, one addition and one store; the
//! batch's results, in structure-of-arrays form, are transposed four lanes at a time into such
//! vectors.
//!
//! The same bits as the scalar sums: each component is one IEEE 754 addition (or subtraction)
//! in any lane width, and the lanes are added in order, one pair after the other, so a
//! particle's sums take its pairs in the order the scalar walk adds them (a particle can appear
//! in several lanes of one batch). `the_vector_scatter_gives_the_scalar_bits` below checks it.
//!
//! Measured against adding into the particle arrays (`add_res`, which the sparse form keeps):
//! 910 → 846 instructions per particle-step on the 15k packing at rest, 879 → 817 collapsing
//! (its tube removed), 1 thread, no budget, the same bits (cachegrind, a throwaway probe; the
//! probe's hashes of x, v and ω unchanged, 1 and 2 threads, with and without the budget). The
//! records cost 64 bytes per particle beside the particle arrays.

use crate::contact::batch::{Batch, LANES};
use crate::touching::Simd;
use crate::vector::{assert_dim, Vect};
use nalgebra::Vector3;

/// A particle's contact force sum (`f[..D]`) and its sum of n × F_t (`t[..3]`), the rest +0.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub(crate) struct Sum {
    pub(crate) f: [f64; 4],
    pub(crate) t: [f64; 4],
}

impl Sum {
    /// No contact yet.
    pub(crate) const ZERO: Self = Self {
        f: [0.0; 4],
        t: [0.0; 4],
    };

    /// Σ F.
    #[inline(always)]
    pub(crate) fn force<const D: usize>(&self) -> Vect<D> {
        Vect::<D>::from_fn(|c, _| self.f[c])
    }

    /// Σ n × F_t.
    #[inline(always)]
    pub(crate) fn torque(&self) -> Vector3<f64> {
        Vector3::from_fn(|c, _| self.t[c])
    }

    /// The i side of a pair: F and n × F_t added.
    #[inline(always)]
    pub(crate) fn add_i<const D: usize>(&mut self, f: &Vect<D>, cross: &Vector3<f64>) {
        for c in 0..D {
            self.f[c] += f[c];
        }
        for c in 0..3 {
            self.t[c] += cross[c];
        }
    }

    /// The j side of a pair: F subtracted, n × F_t added.
    #[inline(always)]
    pub(crate) fn add_j<const D: usize>(&mut self, f: &Vect<D>, cross: &Vector3<f64>) {
        for c in 0..D {
            self.f[c] -= f[c];
        }
        for c in 0..3 {
            self.t[c] += cross[c];
        }
    }
}

/// Lanes `..m` of the batch's results (`force`, `cross`) added to the sums of their particles,
/// lane after lane: +F and n × F_t to `sums[i − a0]`, −F and n × F_t to `sums[j − a0]`.
#[inline(always)]
pub(crate) fn scatter<const D: usize>(
    simd: Simd,
    bt: &Batch<D>,
    m: usize,
    a0: usize,
    sums: &mut [Sum],
) {
    const { assert_dim::<D>() };
    let m = m.min(LANES);
    #[cfg(target_arch = "x86_64")]
    if let Some(v3) = simd.v3() {
        return v3.vectorize(
            #[inline(always)]
            || scatter_v3(v3, bt, m, a0, sums),
        );
    }
    let _ = simd;
    scatter_scalar(bt, 0, m, a0, sums);
}

/// The scalar scatter of lanes `from..m`.
#[inline(always)]
fn scatter_scalar<const D: usize>(
    bt: &Batch<D>,
    from: usize,
    m: usize,
    a0: usize,
    sums: &mut [Sum],
) {
    for l in from..m {
        let force = Vect::<D>::from_fn(|c, _| bt.force[c][l]);
        let cross = Vector3::from_fn(|c, _| bt.cross[c][l]);
        sums[bt.i[l] as usize - a0].add_i(&force, &cross);
        sums[bt.j[l] as usize - a0].add_j(&force, &cross);
    }
}

/// The vector scatter, four lanes at a time (their results transposed into four padded
/// vectors each), the last `m % 4` by [`scatter_scalar`].
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn scatter_v3<const D: usize>(
    v3: pulp::x86::V3,
    bt: &Batch<D>,
    m: usize,
    a0: usize,
    sums: &mut [Sum],
) {
    let avx = v3.avx;
    let zero = avx._mm256_setzero_pd();
    let row = row4;
    let add = |to: &mut [f64; 4], v| *to = pulp::cast(avx._mm256_add_pd(pulp::cast(*to), v));
    let sub = |to: &mut [f64; 4], v| *to = pulp::cast(avx._mm256_sub_pd(pulp::cast(*to), v));
    let n4 = m - m % 4;
    for l in (0..n4).step_by(4) {
        let f2 = if D == 3 {
            row(&bt.force[D - 1], l)
        } else {
            zero
        };
        let f = transpose4(v3, row(&bt.force[0], l), row(&bt.force[1], l), f2, zero);
        let t = transpose4(
            v3,
            row(&bt.cross[0], l),
            row(&bt.cross[1], l),
            row(&bt.cross[2], l),
            zero,
        );
        for k in 0..4 {
            let si = &mut sums[bt.i[l + k] as usize - a0];
            add(&mut si.f, f[k]);
            add(&mut si.t, t[k]);
            let sj = &mut sums[bt.j[l + k] as usize - a0];
            sub(&mut sj.f, f[k]);
            add(&mut sj.t, t[k]);
        }
    }
    scatter_scalar(bt, n4, m, a0, sums);
}

/// Lanes `l..l + 4` of a batch row as one vector.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn row4(r: &[f64; LANES], l: usize) -> std::arch::x86_64::__m256d {
    let q: [f64; 4] = r[l..l + 4].try_into().expect("four lanes");
    pulp::cast(q)
}

/// The 4 × 4 transpose: vector k of the result holds lane k of rows r0..r3.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn transpose4(
    v3: pulp::x86::V3,
    r0: std::arch::x86_64::__m256d,
    r1: std::arch::x86_64::__m256d,
    r2: std::arch::x86_64::__m256d,
    r3: std::arch::x86_64::__m256d,
) -> [std::arch::x86_64::__m256d; 4] {
    let avx = v3.avx;
    let u0 = avx._mm256_unpacklo_pd(r0, r1);
    let u1 = avx._mm256_unpackhi_pd(r0, r1);
    let u2 = avx._mm256_unpacklo_pd(r2, r3);
    let u3 = avx._mm256_unpackhi_pd(r2, r3);
    [
        avx._mm256_permute2f128_pd::<0x20>(u0, u2),
        avx._mm256_permute2f128_pd::<0x20>(u1, u3),
        avx._mm256_permute2f128_pd::<0x31>(u0, u2),
        avx._mm256_permute2f128_pd::<0x31>(u1, u3),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// Both paths on the same random batch, against the sums written out again here (each
    /// component added in lane order): every batch length from 0 to LANES, particles repeated
    /// across lanes (12 particles for up to 64 lanes), ±0, NaN and ∞ results. The bits of
    /// every sum, padding included, must agree.
    fn both_paths_agree<const D: usize>() {
        let mut rng = Rng::new(11);
        let n = 12usize;
        let a0 = 5usize;
        let mut bt = Batch::<D>::default();
        for l in 0..LANES {
            let i = (rng.uniform() * (n - 1) as f64) as usize;
            let j = i + 1 + ((rng.uniform() * (n - 1 - i) as f64) as usize).min(n - 2 - i);
            (bt.i[l], bt.j[l]) = ((a0 + i) as u32, (a0 + j) as u32);
            for c in 0..D {
                bt.force[c][l] = rng.uniform() - 0.5;
            }
            for c in 0..3 {
                bt.cross[c][l] = 1.0e-3 * (rng.uniform() - 0.5);
            }
        }
        bt.force[0][3] = -0.0;
        bt.cross[2][7] = f64::NAN;
        bt.force[D - 1][9] = f64::INFINITY;
        bt.cross[0][10] = f64::NEG_INFINITY;
        let start: Vec<Sum> = (0..n)
            .map(|k| {
                let mut s = Sum::ZERO;
                s.f[0] = if k % 3 == 0 { -0.0 } else { k as f64 * 0.25 };
                s.t[1] = -(k as f64);
                s
            })
            .collect();
        let bits = |s: &[Sum]| -> Vec<u64> {
            s.iter()
                .flat_map(|s| s.f.iter().chain(&s.t).map(|v| v.to_bits()))
                .collect()
        };
        Simd::assert_detected();
        for m in 0..=LANES {
            let mut reference = start.clone();
            for l in 0..m {
                let (i, j) = (bt.i[l] as usize - a0, bt.j[l] as usize - a0);
                for c in 0..D {
                    reference[i].f[c] += bt.force[c][l];
                    reference[j].f[c] -= bt.force[c][l];
                }
                for c in 0..3 {
                    reference[i].t[c] += bt.cross[c][l];
                    reference[j].t[c] += bt.cross[c][l];
                }
            }
            for simd in [Simd::scalar(), Simd::detect()] {
                let mut sums = start.clone();
                scatter(simd, &bt, m, a0, &mut sums);
                assert_eq!(
                    bits(&sums),
                    bits(&reference),
                    "D = {D}, {m} lanes, {simd:?}"
                );
            }
        }
    }

    #[test]
    fn the_vector_scatter_gives_the_scalar_bits() {
        both_paths_agree::<2>();
        both_paths_agree::<3>();
    }
}
