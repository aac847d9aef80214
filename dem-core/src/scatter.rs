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
//!
//! With the energy budget, the parts of each force it books (normal damping, tangential,
//! cohesion) are summed per particle the same way: damping and tangential in one 64-byte
//! [`PartSum`], cohesion apart in a [`CohSum`] kept only with a cohesion model, both forms
//! ([`scatter`] in the dense one, in the same pass over the lanes). Measured against the scalar sums of 72-byte records
//! it replaced: 994 → 970 instructions per particle-step, the budget's extra cost 186 → 164
//! (15k packing at rest, 1 thread, cachegrind, the probe), the same bits of x, v, ω and of the
//! booked works (1 and 2 threads, at rest and collapsing), 8 bytes per particle fewer.
//!
//! The dense walk (`sim.rs`) writes each particle's records back to +0 once its kick has read
//! them, instead of clearing all of them at the start of the next pass: by then they have left
//! the cache, and the clearing pass fetched and wrote them once more. On the 50k packing at
//! rest (cachegrind with an 8 MiB last-level cache, as on the bench host), last-level misses
//! per particle-step 9.0 → 8.3 without the budget and 12.3 → 10.5 with it, for 10 more
//! instructions.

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

/// A particle's sums of the energy budget's parts of its contact force (`sim.rs` books their
/// powers at its kick): normal damping `d[..D]` and tangential `t[..D]`, the rest +0, in one
/// 64-byte record; the cohesion part, kept only with a cohesion model, in its own [`CohSum`]
/// (without one, the parts are ±0 and their sums would stay +0). Both forms keep them here,
/// the sparse form adding component by component.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub(crate) struct PartSum {
    pub(crate) d: [f64; 4],
    pub(crate) t: [f64; 4],
}

/// A particle's sum of the cohesion parts of its contact force (`c[..D]`, the rest +0).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub(crate) struct CohSum {
    pub(crate) c: [f64; 4],
}

/// Components `..D` of a padded sum as a vector.
#[inline(always)]
pub(crate) fn vect<const D: usize>(v: &[f64; 4]) -> Vect<D> {
    Vect::<D>::from_fn(|c, _| v[c])
}

/// `v` added to (`i_side`: a pair's i, or a wall) or subtracted from (a pair's j) components
/// `..D` of `to`, each one IEEE 754 operation.
#[inline(always)]
pub(crate) fn add_to<const D: usize>(to: &mut [f64; 4], i_side: bool, v: &Vect<D>) {
    for k in 0..D {
        if i_side {
            to[k] += v[k];
        } else {
            to[k] -= v[k];
        }
    }
}

impl PartSum {
    /// No contact yet.
    pub(crate) const ZERO: Self = Self {
        d: [0.0; 4],
        t: [0.0; 4],
    };
}

impl CohSum {
    /// No contact yet.
    pub(crate) const ZERO: Self = Self { c: [0.0; 4] };
}

/// Lanes `..m` of the batch's results added to the sums of their particles, lane after lane:
/// +F and n × F_t to `sums[i − a0]`, −F and n × F_t to `sums[j − a0]`; with the budget
/// (`parts` not empty) its parts + to `parts[i − a0]`, − to `parts[j − a0]`, and with a
/// cohesion model (`coh` not empty) the cohesion parts likewise. Each sum takes the lanes in
/// order, so the bits are those of [`Sum::add_i`], [`Sum::add_j`] and [`add_to`] lane by lane.
#[inline(always)]
pub(crate) fn scatter<const D: usize>(
    simd: Simd,
    bt: &Batch<D>,
    m: usize,
    a0: usize,
    sums: &mut [Sum],
    (parts, coh): (&mut [PartSum], &mut [CohSum]),
) {
    const { assert_dim::<D>() };
    let m = m.min(LANES);
    #[cfg(target_arch = "x86_64")]
    if let Some(v3) = simd.v3() {
        return v3.vectorize(
            #[inline(always)]
            || scatter_v3(v3, bt, m, a0, sums, (parts, coh)),
        );
    }
    let _ = simd;
    scatter_scalar(bt, 0, m, a0, sums, (parts, coh));
}

/// The scalar scatter of lanes `from..m`.
#[inline(always)]
fn scatter_scalar<const D: usize>(
    bt: &Batch<D>,
    from: usize,
    m: usize,
    a0: usize,
    sums: &mut [Sum],
    (parts, coh): (&mut [PartSum], &mut [CohSum]),
) {
    let p = &bt.parts;
    for l in from..m {
        let (i, j) = (bt.i[l] as usize - a0, bt.j[l] as usize - a0);
        let force = Vect::<D>::from_fn(|c, _| bt.force[c][l]);
        let cross = Vector3::from_fn(|c, _| bt.cross[c][l]);
        sums[i].add_i(&force, &cross);
        sums[j].add_j(&force, &cross);
        if !parts.is_empty() {
            let d = Vect::<D>::from_fn(|c, _| p.damping[c][l]);
            let t = Vect::<D>::from_fn(|c, _| p.tangential[c][l]);
            add_to(&mut parts[i].d, true, &d);
            add_to(&mut parts[i].t, true, &t);
            add_to(&mut parts[j].d, false, &d);
            add_to(&mut parts[j].t, false, &t);
        }
        if !coh.is_empty() {
            let c = Vect::<D>::from_fn(|c, _| p.cohesion[c][l]);
            add_to(&mut coh[i].c, true, &c);
            add_to(&mut coh[j].c, false, &c);
        }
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
    (parts, coh): (&mut [PartSum], &mut [CohSum]),
) {
    let avx = v3.avx;
    let add = |to: &mut [f64; 4], v| *to = pulp::cast(avx._mm256_add_pd(pulp::cast(*to), v));
    let sub = |to: &mut [f64; 4], v| *to = pulp::cast(avx._mm256_sub_pd(pulp::cast(*to), v));
    let p = &bt.parts;
    let n4 = m - m % 4;
    for l in (0..n4).step_by(4) {
        let f = lanes4(v3, &bt.force, l);
        let t = lanes4(v3, &bt.cross, l);
        for k in 0..4 {
            let si = &mut sums[bt.i[l + k] as usize - a0];
            add(&mut si.f, f[k]);
            add(&mut si.t, t[k]);
            let sj = &mut sums[bt.j[l + k] as usize - a0];
            sub(&mut sj.f, f[k]);
            add(&mut sj.t, t[k]);
        }
        if !parts.is_empty() {
            let d = lanes4(v3, &p.damping, l);
            let t = lanes4(v3, &p.tangential, l);
            for k in 0..4 {
                let si = &mut parts[bt.i[l + k] as usize - a0];
                add(&mut si.d, d[k]);
                add(&mut si.t, t[k]);
                let sj = &mut parts[bt.j[l + k] as usize - a0];
                sub(&mut sj.d, d[k]);
                sub(&mut sj.t, t[k]);
            }
        }
        if !coh.is_empty() {
            let c = lanes4(v3, &p.cohesion, l);
            for k in 0..4 {
                add(&mut coh[bt.i[l + k] as usize - a0].c, c[k]);
                sub(&mut coh[bt.j[l + k] as usize - a0].c, c[k]);
            }
        }
    }
    scatter_scalar(bt, n4, m, a0, sums, (parts, coh));
}

/// Lanes `l..l + 4` of a batch's K rows (K = 2 or 3) as four padded vectors, vector k lane
/// l + k's (a function, not a closure: a closure holding the intrinsics was not inlined).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn lanes4<const K: usize>(
    v3: pulp::x86::V3,
    r: &[[f64; LANES]; K],
    l: usize,
) -> [std::arch::x86_64::__m256d; 4] {
    let zero = v3.avx._mm256_setzero_pd();
    let r2 = if K == 3 { row4(&r[K - 1], l) } else { zero };
    transpose4(v3, row4(&r[0], l), row4(&r[1], l), r2, zero)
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
                scatter(simd, &bt, m, a0, &mut sums, (&mut [], &mut []));
                assert_eq!(
                    bits(&sums),
                    bits(&reference),
                    "D = {D}, {m} lanes, {simd:?}"
                );
            }
        }
    }

    /// The parts' scatter likewise: both paths against the sums written out here, with and
    /// without the cohesion sums.
    fn both_parts_paths_agree<const D: usize>() {
        let mut rng = Rng::new(17);
        let n = 12usize;
        let a0 = 3usize;
        let mut bt = Batch::<D>::default();
        for l in 0..LANES {
            let i = (rng.uniform() * (n - 1) as f64) as usize;
            let j = i + 1 + ((rng.uniform() * (n - 1 - i) as f64) as usize).min(n - 2 - i);
            (bt.i[l], bt.j[l]) = ((a0 + i) as u32, (a0 + j) as u32);
            for c in 0..D {
                bt.parts.damping[c][l] = rng.uniform() - 0.5;
                bt.parts.tangential[c][l] = 1.0e-2 * (rng.uniform() - 0.5);
                bt.parts.cohesion[c][l] = 1.0e3 * (rng.uniform() - 0.5);
            }
        }
        bt.parts.damping[0][2] = -0.0;
        bt.parts.tangential[D - 1][5] = f64::NAN;
        bt.parts.cohesion[1][6] = f64::INFINITY;
        bt.parts.damping[1][13] = f64::NEG_INFINITY;
        let start: Vec<(PartSum, CohSum)> = (0..n)
            .map(|k| {
                let mut s = (PartSum::ZERO, CohSum::ZERO);
                s.0.d[0] = if k % 4 == 0 { -0.0 } else { k as f64 * 0.5 };
                s.0.t[1] = -(k as f64) * 1.0e-3;
                s.1.c[D - 1] = k as f64;
                s
            })
            .collect();
        let bits = |s: &[PartSum], c: &[CohSum]| -> Vec<u64> {
            let p = s.iter().flat_map(|s| s.d.iter().chain(&s.t));
            p.chain(c.iter().flat_map(|c| &c.c))
                .map(|v| v.to_bits())
                .collect()
        };
        Simd::assert_detected();
        for cohesion in [false, true] {
            let n_c = if cohesion { n } else { 0 };
            for m in 0..=LANES {
                let mut rp: Vec<PartSum> = start.iter().map(|s| s.0).collect();
                let mut rc: Vec<CohSum> = start.iter().map(|s| s.1).take(n_c).collect();
                for l in 0..m {
                    let (i, j) = (bt.i[l] as usize - a0, bt.j[l] as usize - a0);
                    for c in 0..D {
                        rp[i].d[c] += bt.parts.damping[c][l];
                        rp[i].t[c] += bt.parts.tangential[c][l];
                        rp[j].d[c] -= bt.parts.damping[c][l];
                        rp[j].t[c] -= bt.parts.tangential[c][l];
                        if cohesion {
                            rc[i].c[c] += bt.parts.cohesion[c][l];
                            rc[j].c[c] -= bt.parts.cohesion[c][l];
                        }
                    }
                }
                for simd in [Simd::scalar(), Simd::detect()] {
                    let mut parts: Vec<PartSum> = start.iter().map(|s| s.0).collect();
                    let mut coh: Vec<CohSum> = start.iter().map(|s| s.1).take(n_c).collect();
                    let mut sums = vec![Sum::ZERO; n];
                    scatter(simd, &bt, m, a0, &mut sums, (&mut parts, &mut coh));
                    assert_eq!(
                        bits(&parts, &coh),
                        bits(&rp, &rc),
                        "D = {D}, {m} lanes, cohesion {cohesion}, {simd:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_vector_scatter_gives_the_scalar_bits() {
        both_paths_agree::<2>();
        both_paths_agree::<3>();
    }

    #[test]
    fn the_vector_scatter_of_the_budget_parts_gives_the_scalar_bits() {
        both_parts_paths_agree::<2>();
        both_parts_paths_agree::<3>();
    }
}
