//! The pair contact law of [`super::interact`] for a batch of up to [`LANES`] touching pairs at
//! once, in structure-of-arrays form, so that the compiler evaluates several pairs per
//! instruction (2 f64 lanes with SSE2, 4 with AVX2, 8 with AVX-512 when the CPU has them:
//! [`eval`], through `pulp`'s run-time dispatch).
//!
//! It is the same law, operation for operation: Geometry::pair (n = Δx/r, v_n, the slip
//! v_tr = v_t − (R_i ω_i + R_j ω_j) × n, δ, R_eff, m_eff), then the normal force of the
//! [`super::normal::NormalLaw`] and [`super::restitution_damping::Damping`] slots, the
//! tangential history of [`super::tangential_history::force`] (spring + damping, Coulomb
//! truncation with the history rescaled, LAMMPS `pair_gran_hertz_history.cpp`), then cohesion.
//! Each dot product, cross product and sum is written in the order nalgebra evaluates it in
//! the scalar law, and the branches of the Coulomb truncation become selects of values the
//! scalar law computes the same way. IEEE 754 add, multiply, divide and square root are
//! correctly rounded in every lane width, and Rust never fuses a multiply and an add on its
//! own, so each pair gets the scalar law's bits; `batch_matches_the_scalar_law_bit_for_bit`
//! checks this on random contacts, the probes of the step on whole runs.
//!
//! Rolling resistance is not in the batch (its models keep per-contact torque state and
//! branch per contact); the step evaluates rolling scenes through [`super::interact`].

use super::normal::{self, NormalLaw};
use super::restitution_damping::Damping;
use super::{ContactParams, Geometry, Slots};
use crate::effects::sjkr_cohesion::{pair_area, wall_area, Cohesion};
use crate::vector::Vect;

/// Pairs per batch: enough to amortise the vector loop's set-up, small enough that the
/// batch's ~30 arrays (~15 kB) stay in L1.
pub const LANES: usize = 64;

/// A batch of touching pairs: inputs gathered from the particle arrays, then the law's results.
#[derive(Clone, Debug)]
pub struct Batch<const D: usize> {
    /// Number of pairs in the batch.
    pub len: usize,
    /// Caller's index of each pair (where its results go back to).
    pub slot: [u32; LANES],
    /// Caller's indices of each pair's particles i and j (where its inputs come from and its
    /// forces go), so that they are not looked up again through `slot`.
    pub i: [u32; LANES],
    /// Index of j.
    pub j: [u32; LANES],
    /// x_i − x_j.
    pub del: [[f64; LANES]; D],
    /// |x_i − x_j|², as the touching test computed it.
    pub rsq: [f64; LANES],
    /// v_i − v_j.
    pub vr: [[f64; LANES]; D],
    /// ω_i and ω_j.
    pub wi: [[f64; LANES]; 3],
    /// ω_j.
    pub wj: [[f64; LANES]; 3],
    /// Radii and masses.
    pub ri: [f64; LANES],
    /// R_j.
    pub rj: [f64; LANES],
    /// m_i.
    pub mi: [f64; LANES],
    /// m_j.
    pub mj: [f64; LANES],
    /// Tangential history s: read, then replaced by the updated history.
    pub s: [[f64; LANES]; D],
    /// Total force on i.
    pub force: [[f64; LANES]; D],
    /// n × F_t.
    pub cross: [[f64; LANES]; 3],
    /// The normal damping, tangential and cohesion parts of the force (for the energy budget).
    pub parts: Parts<D>,
}

impl<const D: usize> Default for Batch<D> {
    fn default() -> Self {
        Self {
            len: 0,
            slot: [0; LANES],
            i: [0; LANES],
            j: [0; LANES],
            del: [[0.0; LANES]; D],
            rsq: [0.0; LANES],
            vr: [[0.0; LANES]; D],
            wi: [[0.0; LANES]; 3],
            wj: [[0.0; LANES]; 3],
            ri: [0.0; LANES],
            rj: [0.0; LANES],
            mi: [0.0; LANES],
            mj: [0.0; LANES],
            s: [[0.0; LANES]; D],
            force: [[0.0; LANES]; D],
            cross: [[0.0; LANES]; 3],
            parts: Parts::default(),
        }
    }
}

/// a · b in nalgebra's order for D = 2 (a₀b₀ + a₁b₁) and D = 3 ((a₀b₀ + a₁b₁) + a₂b₂).
#[inline(always)]
fn dot<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    let mut s = a[0] * b[0] + a[1] * b[1];
    if D == 3 {
        s += a[2] * b[2];
    }
    s
}

/// The first D components padded to a 3-vector with +0, as `vector::to3`.
#[inline(always)]
fn to3<const D: usize>(a: &[f64; D]) -> [f64; 3] {
    let mut o = [0.0; 3];
    o[..D].copy_from_slice(a);
    o
}

/// a × b in nalgebra's order.
#[inline(always)]
fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The contact geometry of one lane from its normal `n`, relative velocity `vr`, the
/// rotation term `w` (Σ ω R over the contact's bodies, whose cross product with n takes the
/// surface velocities off the slip), centre distance and overlap `(r, δ)`, R_eff and m_eff:
/// the arithmetic of [`Geometry::pair`] and [`Geometry::wall`] after their distance test, in
/// their order (so the same bits).
#[inline(always)]
fn slip_geometry<const D: usize>(
    n: [f64; D],
    vr: [f64; D],
    w: [f64; 3],
    (r, delta): (f64, f64),
    r_eff: f64,
    m_eff: f64,
) -> Geometry<D> {
    let vn = dot(&vr, &n);
    let vt: [f64; D] = std::array::from_fn(|c| vr[c] - n[c] * vn);
    let wxn = cross(&w, &to3(&n));
    let vtr: [f64; D] = std::array::from_fn(|c| vt[c] - wxn[c]);
    Geometry::<D> {
        n: Vect::<D>::from(n),
        r,
        delta,
        r_eff,
        m_eff,
        vn,
        vtr: Vect::<D>::from(vtr),
    }
}

/// Evaluates the law on the batch's `len` pairs: fills `force`, `cross`, the updated history
/// `s`, and with `parts` (the energy budget tracked) the damping, tangential and cohesion
/// parts (left as they were without it: nothing reads them then). `update` as in
/// [`super::interact`] (the history advances only in a real step). Picks the widest vector
/// instructions the CPU has at run time.
pub fn eval<const D: usize, C: Cohesion, R, Dm: Damping, N: NormalLaw>(
    b: &mut Batch<D>,
    p: &ContactParams,
    slots: &Slots<C, R, Dm, N>,
    dt: f64,
    update: bool,
    parts: bool,
) where
    R: Sync,
{
    let op = Eval {
        b,
        p,
        slots,
        dt,
        update,
        parts,
    };
    pulp::Arch::new().dispatch(op);
}

/// A batch the law runs over, lane by lane: [`Batch`] (pairs) or [`WallBatch`] (one wall's
/// contacts).
trait Lanes {
    fn lanes<C: Cohesion, R, Dm: Damping, N: NormalLaw, const UPDATE: bool, const PARTS: bool>(
        &mut self,
        p: &ContactParams,
        slots: &Slots<C, R, Dm, N>,
        dt: f64,
    );
}

impl<const D: usize> Lanes for Batch<D> {
    /// The law, lane by lane: one straight-line loop body with no branch on the data. `PARTS`:
    /// whether the budget's parts of the force are stored.
    #[inline(always)]
    fn lanes<C: Cohesion, R, Dm: Damping, N: NormalLaw, const UPDATE: bool, const PARTS: bool>(
        &mut self,
        p: &ContactParams,
        slots: &Slots<C, R, Dm, N>,
        dt: f64,
    ) {
        let b = self;
        let m = b.len.min(LANES);
        let kt_positive = p.kt > 0.0;
        for l in 0..m {
            // Geometry::pair.
            let (ri, rj) = (b.ri[l], b.rj[l]);
            let del: [f64; D] = std::array::from_fn(|c| b.del[c][l]);
            let radsum = ri + rj;
            let r = b.rsq[l].sqrt();
            let n: [f64; D] = std::array::from_fn(|c| del[c] / r);
            let vr: [f64; D] = std::array::from_fn(|c| b.vr[c][l]);
            let wsum: [f64; 3] = std::array::from_fn(|c| b.wi[c][l] * ri + b.wj[c][l] * rj);
            let g = slip_geometry(
                n,
                vr,
                wsum,
                (r, radsum - r),
                ri * rj / radsum,
                b.mi[l] * b.mj[l] / (b.mi[l] + b.mj[l]),
            );
            let o = law::<D, C, R, Dm, N, UPDATE>(
                p,
                slots,
                &g,
                std::array::from_fn(|c| b.s[c][l]),
                || pair_area(r, ri, rj),
                dt,
                kt_positive,
            );
            store::<D, PARTS>(&o, l, &mut b.s, &mut b.force, &mut b.cross, &mut b.parts);
        }
    }
}

impl<const D: usize> Lanes for WallBatch<D> {
    /// The wall law, lane by lane, as the pairs' ([`Batch`]'s `lanes`).
    #[inline(always)]
    fn lanes<C: Cohesion, R, Dm: Damping, N: NormalLaw, const UPDATE: bool, const PARTS: bool>(
        &mut self,
        p: &ContactParams,
        slots: &Slots<C, R, Dm, N>,
        dt: f64,
    ) {
        let b = self;
        let m = b.len.min(LANES);
        let kt_positive = p.kt > 0.0;
        for l in 0..m {
            // Geometry::wall.
            let (r, radius) = (b.r[l], b.radius[l]);
            let n: [f64; D] = std::array::from_fn(|c| b.n[c][l]);
            let vr: [f64; D] = std::array::from_fn(|c| b.vr[c][l]);
            let wr: [f64; 3] = std::array::from_fn(|c| b.w[c][l] * radius);
            let g = slip_geometry(n, vr, wr, (r, radius - r), b.r_eff[l], b.mass[l]);
            let o = law::<D, C, R, Dm, N, UPDATE>(
                p,
                slots,
                &g,
                std::array::from_fn(|c| b.s[c][l]),
                || wall_area(r, radius),
                dt,
                kt_positive,
            );
            store::<D, PARTS>(&o, l, &mut b.s, &mut b.force, &mut b.cross, &mut b.parts);
        }
    }
}

/// [`eval`]'s and [`eval_walls`]'s arguments, for `pulp`'s run-time dispatch: `with_simd` is
/// inlined into a function compiled for the detected instruction set, and the plain loop of
/// the batch's [`Lanes`] with it.
struct Eval<'a, B, C, R, Dm, N> {
    b: &'a mut B,
    p: &'a ContactParams,
    slots: &'a Slots<C, R, Dm, N>,
    dt: f64,
    update: bool,
    parts: bool,
}

impl<B: Lanes, C: Cohesion, R: Sync, Dm: Damping, N: NormalLaw> pulp::WithSimd
    for Eval<'_, B, C, R, Dm, N>
{
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) {
        let (b, p, s, dt) = (self.b, self.p, self.slots, self.dt);
        match (self.update, self.parts) {
            (true, true) => b.lanes::<C, R, Dm, N, true, true>(p, s, dt),
            (true, false) => b.lanes::<C, R, Dm, N, true, false>(p, s, dt),
            (false, true) => b.lanes::<C, R, Dm, N, false, true>(p, s, dt),
            (false, false) => b.lanes::<C, R, Dm, N, false, false>(p, s, dt),
        }
    }
}

/// A batch of sphere–wall contacts of one wall, as [`Batch`] for pairs: the inputs of
/// [`Geometry::wall`] per lane, then the law's results. The wall's μ and `limit_damping` are
/// the [`ContactParams`] the batch is evaluated with.
#[derive(Clone, Debug)]
pub struct WallBatch<const D: usize> {
    /// Number of contacts in the batch.
    pub len: usize,
    /// Caller's index of each contact's particle.
    pub slot: [u32; LANES],
    /// Unit normal, wall → particle.
    pub n: [[f64; LANES]; D],
    /// Distance from the wall surface to the centre.
    pub r: [f64; LANES],
    /// Effective radius in the Hertz factor.
    pub r_eff: [f64; LANES],
    /// v − v_wall.
    pub vr: [[f64; LANES]; D],
    /// ω of the particle.
    pub w: [[f64; LANES]; 3],
    /// Radius and mass of the particle.
    pub radius: [f64; LANES],
    /// Mass.
    pub mass: [f64; LANES],
    /// Tangential history s: read, then replaced by the updated history.
    pub s: [[f64; LANES]; D],
    /// Total force on the particle.
    pub force: [[f64; LANES]; D],
    /// n × F_t.
    pub cross: [[f64; LANES]; 3],
    /// The normal damping, tangential and cohesion parts of the force (for the energy budget).
    pub parts: Parts<D>,
}

/// The energy budget's parts of a batch's forces.
#[derive(Clone, Debug)]
pub struct Parts<const D: usize> {
    /// Normal damping part.
    pub damping: [[f64; LANES]; D],
    /// Tangential part.
    pub tangential: [[f64; LANES]; D],
    /// Cohesion part.
    pub cohesion: [[f64; LANES]; D],
}

impl<const D: usize> Default for Parts<D> {
    fn default() -> Self {
        Self {
            damping: [[0.0; LANES]; D],
            tangential: [[0.0; LANES]; D],
            cohesion: [[0.0; LANES]; D],
        }
    }
}

impl<const D: usize> Default for WallBatch<D> {
    fn default() -> Self {
        Self {
            len: 0,
            slot: [0; LANES],
            n: [[0.0; LANES]; D],
            r: [0.0; LANES],
            r_eff: [0.0; LANES],
            vr: [[0.0; LANES]; D],
            w: [[0.0; LANES]; 3],
            radius: [0.0; LANES],
            mass: [0.0; LANES],
            s: [[0.0; LANES]; D],
            force: [[0.0; LANES]; D],
            cross: [[0.0; LANES]; 3],
            parts: Parts::default(),
        }
    }
}

/// [`eval`] for a batch of wall contacts: the law of [`super::interact`] on
/// [`Geometry::wall`], with `p` the wall's parameters.
pub fn eval_walls<const D: usize, C: Cohesion, R, Dm: Damping, N: NormalLaw>(
    b: &mut WallBatch<D>,
    p: &ContactParams,
    slots: &Slots<C, R, Dm, N>,
    dt: f64,
    update: bool,
    parts: bool,
) where
    R: Sync,
{
    let op = Eval {
        b,
        p,
        slots,
        dt,
        update,
        parts,
    };
    pulp::Arch::new().dispatch(op);
}

/// What the law gives one contact.
struct LaneOut<const D: usize> {
    s: [f64; D],
    force: [f64; D],
    cross: [f64; 3],
    damping: [f64; D],
    tangential: [f64; D],
    cohesion: [f64; D],
}

/// Stores lane `l`'s results (the parts only with `PARTS`).
#[inline(always)]
fn store<const D: usize, const PARTS: bool>(
    o: &LaneOut<D>,
    l: usize,
    s: &mut [[f64; LANES]; D],
    force: &mut [[f64; LANES]; D],
    cross: &mut [[f64; LANES]; 3],
    parts: &mut Parts<D>,
) {
    for c in 0..D {
        s[c][l] = o.s[c];
        force[c][l] = o.force[c];
        if PARTS {
            parts.damping[c][l] = o.damping[c];
            parts.tangential[c][l] = o.tangential[c];
            parts.cohesion[c][l] = o.cohesion[c];
        }
    }
    for c in 0..3 {
        cross[c][l] = o.cross[c];
    }
}

/// The law of [`super::interact`] after the geometry `g` (no rolling), for the history `s`:
/// the normal force of the [`super::normal::NormalLaw`] and [`super::restitution_damping::Damping`]
/// slots, [`super::tangential_history::force`] with its branches as selects, cohesion on the
/// contact area `area` (pair or wall), the force and its parts as `interact` assembles them.
#[inline(always)]
fn law<const D: usize, C: Cohesion, R, Dm: Damping, N: NormalLaw, const UPDATE: bool>(
    p: &ContactParams,
    slots: &Slots<C, R, Dm, N>,
    g: &Geometry<D>,
    mut s: [f64; D],
    area: impl FnOnce() -> f64,
    dt: f64,
    kt_positive: bool,
) -> LaneOut<D> {
    let n: [f64; D] = g.n.into();
    let vtr: [f64; D] = g.vtr.into();
    // Normal force and the tangential damping coefficient.
    let nf = normal::normal_force::<D, N, Dm>(p, &slots.damping, g);
    let damp = slots.damping.tangential(p, g, nf.polyhertz);
    // tangential_history::force, its branches as selects.
    if UPDATE {
        for c in 0..D {
            s[c] += vtr[c] * dt;
        }
    }
    let shrmag = dot(&s, &s).sqrt();
    if UPDATE {
        let rsht = dot(&s, &n);
        for c in 0..D {
            s[c] -= n[c] * rsht;
        }
    }
    let damp_v: [f64; D] = std::array::from_fn(|c| vtr[c] * damp);
    let ft0: [f64; D] = std::array::from_fn(|c| -(s[c] * p.kt + damp_v[c]) * nf.polyhertz);
    let fs = dot(&ft0, &ft0).sqrt();
    let fn_lim = p.mu * nf.total.abs();
    let truncated = fs > fn_lim;
    let slipping_spring = shrmag != 0.0;
    let ratio = fn_lim / fs;
    let rescale = truncated && slipping_spring && kt_positive;
    let ft: [f64; D] = std::array::from_fn(|c| {
        let scaled = if slipping_spring { ft0[c] * ratio } else { 0.0 };
        if truncated {
            scaled
        } else {
            ft0[c]
        }
    });
    let s_out: [f64; D] = std::array::from_fn(|c| {
        let dv = damp_v[c] / p.kt;
        let rescaled = (s[c] + dv) * ratio - dv;
        if rescale {
            rescaled
        } else {
            s[c]
        }
    });
    // Cohesion, then the force and its parts as `interact` assembles them.
    let f_coh = if C::ACTIVE {
        slots.cohesion.force(area())
    } else {
        0.0
    };
    let fn_total = nf.total - f_coh;
    LaneOut {
        s: s_out,
        force: std::array::from_fn(|c| n[c] * fn_total + ft[c]),
        cross: cross(&to3(&n), &to3(&ft)),
        damping: std::array::from_fn(|c| n[c] * nf.damping),
        tangential: ft,
        cohesion: std::array::from_fn(|c| n[c] * (-f_coh)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::hooke::Hooke;
    use crate::contact::interact;
    use crate::contact::restitution_damping::{LammpsGamma, Restitution};
    use crate::contact::rolling::NoRolling;
    use crate::effects::sjkr_cohesion::{NoCohesion, Sjkr};
    use crate::rng::Rng;
    use nalgebra::Vector3;

    /// Random touching pairs around 2 mm grains: overlaps from 10⁻⁹ to 5 % of R, speeds to
    /// 1 m/s, spins to 10³ rad/s, histories from zero (a new contact) to beyond the Coulomb
    /// limit, so that the untruncated, truncated and zero-history paths all occur.
    fn check<const D: usize, C: Cohesion, Dm: Damping, N: NormalLaw>(
        slots: Slots<C, NoRolling, Dm, N>,
        p: ContactParams,
        seed: u64,
    ) {
        let mut rng = Rng::new(seed);
        let mut u = |a: f64, b: f64| a + (b - a) * rng.uniform();
        let (mut truncated, mut zero_hist) = (0, 0);
        for update in [true, false] {
            let mut b = Batch::<D>::default();
            let mut want = Vec::new();
            for l in 0..LANES {
                let ri = u(0.9e-3, 1.1e-3);
                let rj = u(0.9e-3, 1.1e-3);
                let dir: [f64; D] = std::array::from_fn(|_| u(-1.0, 1.0));
                let len = dot(&dir, &dir).sqrt();
                let delta = (ri + rj) * 0.05 * u(0.0, 1.0).powi(3) + 1.0e-12;
                let xi = Vect::<D>::from(dir) * ((ri + rj - delta) / len);
                let xj = Vect::<D>::zeros();
                let vi = Vect::<D>::from_fn(|_, _| u(-1.0, 1.0));
                let vj = Vect::<D>::from_fn(|_, _| u(-1.0, 1.0));
                let mut spin = || {
                    let mut w = Vector3::new(u(-1e3, 1e3), u(-1e3, 1e3), u(-1e3, 1e3));
                    if D == 2 {
                        w.x = 0.0;
                        w.y = 0.0;
                    }
                    w
                };
                let (wi, wj) = (spin(), spin());
                let (mi, mj) = (u(1e-5, 2e-5), u(1e-5, 2e-5));
                let mut h = if l % 4 == 0 {
                    Vect::<D>::zeros()
                } else {
                    Vect::<D>::from_fn(|_, _| u(-1.0, 1.0) * delta * 10f64.powf(u(-3.0, 1.0)))
                };
                let g = Geometry::pair(&xi, &xj, &vi, &vj, &wi, &wj, ri, rj, mi, mj).unwrap();
                b.slot[l] = l as u32;
                for c in 0..D {
                    b.del[c][l] = (xi - xj)[c];
                    b.vr[c][l] = (vi - vj)[c];
                    b.s[c][l] = h[c];
                }
                b.rsq[l] = (xi - xj).norm_squared();
                for c in 0..3 {
                    b.wi[c][l] = wi[c];
                    b.wj[c][l] = wj[c];
                }
                (b.ri[l], b.rj[l], b.mi[l], b.mj[l]) = (ri, rj, mi, mj);
                if h == Vect::<D>::zeros() {
                    zero_hist += 1;
                }
                let mut rh = Vector3::zeros();
                let it = interact(
                    &p,
                    &slots,
                    &g,
                    || pair_area(g.r, ri, rj),
                    || wi - wj,
                    &mut h,
                    &mut rh,
                    1.0e-5,
                    update,
                );
                let fs = it.tangential.norm();
                let fn_lim = p.mu
                    * normal::normal_force::<D, N, Dm>(&p, &slots.damping, &g)
                        .total
                        .abs();
                if fs > 0.0 && (fs - fn_lim).abs() < 1e-9 * fs {
                    truncated += 1;
                }
                want.push((it, h));
            }
            b.len = LANES;
            // Without the parts, the same force, torque and history bits.
            let mut lean = b.clone();
            let mut avx2 = b.clone();
            eval(&mut lean, &p, &slots, 1.0e-5, update, false);
            eval(&mut b, &p, &slots, 1.0e-5, update, true);
            let bits = |a: &[[f64; LANES]]| -> Vec<u64> {
                a.iter().flatten().map(|v| v.to_bits()).collect()
            };
            // `eval` takes the widest level the CPU has (AVX-512 on some hosts): the AVX2
            // level, the one a CPU without AVX-512 takes, gives the same bits as well.
            #[cfg(target_arch = "x86_64")]
            if let Some(v3) = pulp::x86::V3::try_new() {
                let op = Eval {
                    b: &mut avx2,
                    p: &p,
                    slots: &slots,
                    dt: 1.0e-5,
                    update,
                    parts: true,
                };
                v3.vectorize(|| pulp::WithSimd::with_simd(op, v3));
                assert_eq!(bits(&avx2.force), bits(&b.force), "AVX2 force");
                assert_eq!(bits(&avx2.s), bits(&b.s), "AVX2 history");
                assert_eq!(bits(&avx2.cross), bits(&b.cross), "AVX2 n × F_t");
                assert_eq!(bits(&avx2.parts.damping), bits(&b.parts.damping));
                assert_eq!(bits(&avx2.parts.tangential), bits(&b.parts.tangential));
            }
            assert_eq!(bits(&lean.force), bits(&b.force));
            assert_eq!(bits(&lean.s), bits(&b.s));
            assert_eq!(bits(&lean.cross), bits(&b.cross));
            for (l, (it, h)) in want.iter().enumerate() {
                let bits = |v: f64| v.to_bits();
                for c in 0..D {
                    assert_eq!(bits(b.force[c][l]), bits(it.force[c]), "force lane {l}");
                    assert_eq!(bits(b.s[c][l]), bits(h[c]), "history lane {l}");
                    assert_eq!(bits(b.parts.damping[c][l]), bits(it.damping[c]));
                    assert_eq!(bits(b.parts.tangential[c][l]), bits(it.tangential[c]));
                    assert_eq!(bits(b.parts.cohesion[c][l]), bits(it.cohesion[c]));
                }
                for c in 0..3 {
                    assert_eq!(
                        bits(b.cross[c][l]),
                        bits(it.n_cross_ft[c]),
                        "n × F_t lane {l}"
                    );
                }
            }
        }
        // The sample reaches both sides of the Coulomb limit and new contacts.
        assert!(
            truncated > 4,
            "seed {seed}: only {truncated} truncated contacts"
        );
        assert!(zero_hist > 4);
    }

    /// As `check`, for sphere–wall contacts against `Geometry::wall` and `interact` with the
    /// wall area for cohesion: random unit normals, distances from 5 % of R inside to just
    /// touching, wall speeds to 1 m/s, and curved-wall R_eff 1 % above R half of the time.
    fn check_walls<const D: usize, C: Cohesion, Dm: Damping, N: NormalLaw>(
        slots: Slots<C, NoRolling, Dm, N>,
        p: ContactParams,
        seed: u64,
    ) {
        let mut rng = Rng::new(seed);
        let mut u = |a: f64, b: f64| a + (b - a) * rng.uniform();
        let mut truncated = 0;
        for update in [true, false] {
            for parts in [true, false] {
                let mut b = WallBatch::<D>::default();
                let mut want = Vec::new();
                for l in 0..LANES {
                    let radius = u(0.9e-3, 1.1e-3);
                    let dir: [f64; D] = std::array::from_fn(|_| u(-1.0, 1.0));
                    let n = Vect::<D>::from(dir).normalize();
                    let r = radius * (1.0 - 0.05 * u(0.0, 1.0).powi(3)) - 1.0e-12;
                    let r_eff = if l % 2 == 0 { radius } else { radius * 1.0101 };
                    let v = Vect::<D>::from_fn(|_, _| u(-1.0, 1.0));
                    let mut v_wall = Vect::<D>::zeros();
                    v_wall[D - 1] = u(0.0, 0.5);
                    let mut w = Vector3::new(u(-1e3, 1e3), u(-1e3, 1e3), u(-1e3, 1e3));
                    if D == 2 {
                        w.x = 0.0;
                        w.y = 0.0;
                    }
                    let mass = u(1e-5, 2e-5);
                    let mut h = if l % 4 == 0 {
                        Vect::<D>::zeros()
                    } else {
                        Vect::<D>::from_fn(|_, _| u(-1.0, 1.0) * 1e-5 * 10f64.powf(u(-3.0, 1.0)))
                    };
                    let g = Geometry::wall(n, r, &v, &v_wall, &w, radius, r_eff, mass).unwrap();
                    b.slot[l] = l as u32;
                    let vr = v - v_wall;
                    for c in 0..D {
                        b.n[c][l] = n[c];
                        b.vr[c][l] = vr[c];
                        b.s[c][l] = h[c];
                    }
                    for c in 0..3 {
                        b.w[c][l] = w[c];
                    }
                    (b.r[l], b.r_eff[l], b.radius[l], b.mass[l]) = (r, r_eff, radius, mass);
                    let mut rh = Vector3::zeros();
                    let it = interact(
                        &p,
                        &slots,
                        &g,
                        || wall_area(r, radius),
                        || w,
                        &mut h,
                        &mut rh,
                        1.0e-5,
                        update,
                    );
                    let fn_lim = p.mu
                        * normal::normal_force::<D, N, Dm>(&p, &slots.damping, &g)
                            .total
                            .abs();
                    let fs = it.tangential.norm();
                    if fs > 0.0 && (fs - fn_lim).abs() < 1e-9 * fs {
                        truncated += 1;
                    }
                    want.push((it, h));
                }
                b.len = LANES;
                eval_walls(&mut b, &p, &slots, 1.0e-5, update, parts);
                let bits = |v: f64| v.to_bits();
                for (l, (it, h)) in want.iter().enumerate() {
                    for c in 0..D {
                        assert_eq!(bits(b.force[c][l]), bits(it.force[c]), "force lane {l}");
                        assert_eq!(bits(b.s[c][l]), bits(h[c]), "history lane {l}");
                        if parts {
                            assert_eq!(bits(b.parts.damping[c][l]), bits(it.damping[c]));
                            assert_eq!(bits(b.parts.tangential[c][l]), bits(it.tangential[c]));
                            assert_eq!(bits(b.parts.cohesion[c][l]), bits(it.cohesion[c]));
                        }
                    }
                    for c in 0..3 {
                        assert_eq!(bits(b.cross[c][l]), bits(it.n_cross_ft[c]), "lane {l}");
                    }
                }
            }
        }
        assert!(truncated > 4, "seed {seed}: only {truncated} truncated");
    }

    // Each call evaluates 256 random wall contacts both ways: microseconds.
    #[test]
    fn wall_batch_matches_the_scalar_wall_law_bit_for_bit() {
        let p = ContactParams::default();
        // A wall's own μ and limit_damping (as `walls_block` passes them).
        let wall = ContactParams {
            mu: 0.3,
            limit_damping: true,
            gamma_n: 5.0e4,
            ..p
        };
        check_walls::<3, _, _, _>(
            Slots::<NoCohesion, NoRolling, LammpsGamma>::default(),
            p,
            11,
        );
        check_walls::<2, _, _, _>(
            Slots::<NoCohesion, NoRolling, LammpsGamma>::default(),
            p,
            12,
        );
        check_walls::<3, _, _, _>(
            Slots::<NoCohesion, NoRolling, LammpsGamma>::default(),
            wall,
            13,
        );
        let hooke = Slots::<NoCohesion, NoRolling, LammpsGamma>::default()
            .with_normal(Hooke)
            .damped(Restitution::for_law::<Hooke>(0.3));
        let p_hooke = ContactParams {
            kn: 2.0e3,
            kt: 570.0,
            ..p
        };
        check_walls::<3, _, _, _>(hooke, p_hooke, 14);
        let cohesive = Slots {
            cohesion: Sjkr {
                energy_density: 3.0e5,
            },
            rolling: NoRolling,
            damping: LammpsGamma,
            normal: crate::contact::hertz::Hertz,
        };
        check_walls::<2, _, _, _>(cohesive, p, 15);
        check_walls::<3, _, _, _>(cohesive, p, 16);
    }

    // Each call evaluates 128 random contacts both ways: microseconds.
    #[test]
    fn batch_matches_the_scalar_law_bit_for_bit() {
        let p = ContactParams::default();
        let limited = ContactParams {
            limit_damping: true,
            gamma_n: 5.0e4,
            ..p
        };
        check::<3, _, _, _>(Slots::<NoCohesion, NoRolling, LammpsGamma>::default(), p, 1);
        check::<2, _, _, _>(Slots::<NoCohesion, NoRolling, LammpsGamma>::default(), p, 2);
        check::<3, _, _, _>(
            Slots::<NoCohesion, NoRolling, LammpsGamma>::default(),
            limited,
            3,
        );
        let restitution = Slots::<NoCohesion, NoRolling, LammpsGamma>::default()
            .damped(Restitution::for_law::<crate::contact::hertz::Hertz>(0.5));
        check::<3, _, _, _>(restitution, p, 4);
        let hooke = Slots::<NoCohesion, NoRolling, LammpsGamma>::default()
            .with_normal(Hooke)
            .damped(Restitution::for_law::<Hooke>(0.3));
        let p_hooke = ContactParams {
            kn: 2.0e3,
            kt: 570.0,
            ..p
        };
        check::<3, _, _, _>(hooke, p_hooke, 5);
        let cohesive = Slots {
            cohesion: Sjkr {
                energy_density: 3.0e5,
            },
            rolling: NoRolling,
            damping: LammpsGamma,
            normal: crate::contact::hertz::Hertz,
        };
        check::<2, _, _, _>(cohesive, p, 6);
        check::<3, _, _, _>(
            cohesive,
            ContactParams {
                kt: 0.0,
                gamma_t: 1.0e5,
                ..p
            },
            7,
        );
    }
}
