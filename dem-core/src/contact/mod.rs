//! Contact laws between two spheres, and between a sphere and a wall.
//!
//! The contact geometry ([`Geometry`]) is computed once per pair; each sub-model family reads it:
//!
//! | slot | model | file |
//! |---|---|---|
//! | normal elastic | Hertz (LAMMPS `gran/hertz/history`) or Hooke (`gran/hooke/history`) | [`normal`], [`hertz`], [`hooke`] |
//! | damping (normal + tangential) | LAMMPS γ_n, γ_t, or a restitution coefficient (LIGGGHTS `hertz`) | [`restitution_damping`] |
//! | tangential | history spring + damping, Coulomb truncation | [`tangential_history`] |
//! | cohesion | none, or simplified JKR (LIGGGHTS `cohesion sjkr`) | [`crate::effects::sjkr_cohesion`] |
//! | rolling | none, EPSD2 or CDT (LIGGGHTS `rolling_friction`) | [`rolling`], [`rolling_epsd2`], [`rolling_cdt`] |
//!
//! The combination ([`Slots`]) is a type parameter of the step ([`crate::sim`]), so a law the
//! scene did not select is not in the compiled loop. [`interact`] strings the slots together in
//! the order of LAMMPS `pair_gran_hertz_history.cpp` (2021): normal force (elastic + damping),
//! then history update, then friction limit with |F_n| including damping but not cohesion, then
//! cohesion, then the rolling torque (LIGGGHTS evaluates rolling after the tangential model).

pub mod batch;
pub mod hertz;
pub mod hooke;
pub mod normal;
pub mod restitution_damping;
pub mod rolling;
pub mod rolling_cdt;
pub mod rolling_epsd2;
pub mod tangential_history;

use crate::effects::sjkr_cohesion::{Cohesion, NoCohesion};
use crate::vector::{ang_cross, cross3, to3, Vect};
use hertz::Hertz;
use nalgebra::Vector3;
use normal::NormalLaw;
use restitution_damping::{Damping, LammpsGamma};
use rolling::{NoRolling, Rolling, RollingInput};
use serde::{Deserialize, Serialize};

/// Contact parameters in LAMMPS `units si` conventions (`pair_style gran/hertz/history`, or
/// `gran/hooke/history` when the configuration selects the Hooke law: then the units in
/// parentheses).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactParams {
    /// Normal elastic constant k_n (Pa; LAMMPS Hertz form F = √(δ R_eff) k_n δ) (Hooke: N/m,
    /// F = k_n δ).
    pub kn: f64,
    /// Tangential elastic constant k_t (Pa) (Hooke: N/m).
    pub kt: f64,
    /// Normal viscoelastic damping γ_n (1/(m·s)) (Hooke: 1/s).
    pub gamma_n: f64,
    /// Tangential viscoelastic damping γ_t (1/(m·s)) (Hooke: 1/s).
    pub gamma_t: f64,
    /// Coulomb friction coefficient μ.
    pub mu: f64,
    /// Clip the normal force at zero when damping would make it attractive (LAMMPS `limit_damping`).
    pub limit_damping: bool,
}

impl Default for ContactParams {
    /// The paper's 3D sand (Table 2) with μ = 0.5.
    fn default() -> Self {
        Self {
            kn: 1.0e7,
            kt: 2.86e6,
            gamma_n: 0.1,
            gamma_t: 0.05,
            mu: 0.5,
            limit_damping: false,
        }
    }
}

/// Geometry and kinematics of one contact, computed once and read by every sub-model.
#[derive(Clone, Copy, Debug)]
pub struct Geometry<const D: usize> {
    /// Unit normal, from the partner (or wall) towards particle i.
    pub n: Vect<D>,
    /// Centre distance r (for a wall: distance from the wall surface to the centre).
    pub r: f64,
    /// Overlap δ = R_i + R_j − r (> 0 in contact).
    pub delta: f64,
    /// Effective radius in the Hertz factor √(δ R_eff) (not read by the Hooke law).
    pub r_eff: f64,
    /// Effective mass m_i m_j/(m_i + m_j) (a wall: m_i).
    pub m_eff: f64,
    /// Normal relative velocity v_r·n (negative when approaching).
    pub vn: f64,
    /// Relative velocity of the contact points (slip), v_t − (R_i ω_i + R_j ω_j) × n.
    pub vtr: Vect<D>,
}

impl<const D: usize> Geometry<D> {
    /// Geometry of the pair (i, j). Returns `None` when the spheres do not touch.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn pair(
        xi: &Vect<D>,
        xj: &Vect<D>,
        vi: &Vect<D>,
        vj: &Vect<D>,
        wi: &Vector3<f64>,
        wj: &Vector3<f64>,
        ri: f64,
        rj: f64,
        mi: f64,
        mj: f64,
    ) -> Option<Self> {
        let del = xi - xj;
        let rsq = del.norm_squared();
        let radsum = ri + rj;
        if rsq >= radsum * radsum {
            return None;
        }
        let r = rsq.sqrt();
        let n = del / r;
        let vr = vi - vj;
        let vn = vr.dot(&n);
        let vt = vr - n * vn;
        let wsum = wi * ri + wj * rj;
        let vtr = vt - ang_cross(&wsum, &n);
        Some(Self {
            n,
            r,
            delta: radsum - r,
            r_eff: ri * rj / radsum,
            m_eff: mi * mj / (mi + mj),
            vn,
            vtr,
        })
    }

    /// Geometry of a sphere against a wall whose surface point nearest the centre is at
    /// distance `r` along the unit normal `n` (wall → particle). `r_eff` is R for a flat wall and
    /// the curved-wall value for a cylinder ([`crate::walls`]). `None` when not touching.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn wall(
        n: Vect<D>,
        r: f64,
        v: &Vect<D>,
        v_wall: &Vect<D>,
        w: &Vector3<f64>,
        radius: f64,
        r_eff: f64,
        mass: f64,
    ) -> Option<Self> {
        if r >= radius {
            return None;
        }
        let vr = v - v_wall;
        let vn = vr.dot(&n);
        let vt = vr - n * vn;
        let vtr = vt - ang_cross(&(w * radius), &n);
        Some(Self {
            n,
            r,
            delta: radius - r,
            r_eff,
            m_eff: mass,
            vn,
            vtr,
        })
    }
}

/// What one contact does to particle i in one evaluation, split by physical part so that the
/// energy budget can book each part's work ([`crate::energy`]).
#[derive(Clone, Copy, Debug)]
pub struct Interaction<const D: usize> {
    /// Total force on i (the partner receives the opposite).
    pub force: Vect<D>,
    /// n × F_t; the torque on i is −R_i (n × F_t) and on j −R_j (n × F_t) (LAMMPS sign).
    pub n_cross_ft: Vector3<f64>,
    /// The normal damping part of `force`.
    pub damping: Vect<D>,
    /// The tangential part of `force` (spring + damping, after the Coulomb limit).
    pub tangential: Vect<D>,
    /// The cohesion part of `force`.
    pub cohesion: Vect<D>,
    /// Rolling torque M: the torque on i is −M, on j +M (zero without a rolling model).
    pub rolling: Vector3<f64>,
}

/// The sub-model selection of a contact law: cohesion, rolling resistance, damping and normal-law
/// slots. `Slots::default()` is LAMMPS `gran/hertz/history`: no cohesion, no rolling, γ damping,
/// Hertz.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Slots<C, R, Dm, N = Hertz> {
    /// Cohesion slot ([`crate::effects::sjkr_cohesion`]).
    pub cohesion: C,
    /// Rolling-resistance slot ([`rolling`]).
    pub rolling: R,
    /// Damping slot ([`restitution_damping`]).
    pub damping: Dm,
    /// Normal-law slot ([`normal`]: [`Hertz`] or [`hooke::Hooke`]).
    pub normal: N,
}

impl<C, R, Dm, N> Slots<C, R, Dm, N> {
    /// The same selection with the damping slot `damping`.
    pub fn damped<E>(self, damping: E) -> Slots<C, R, E, N> {
        Slots {
            cohesion: self.cohesion,
            rolling: self.rolling,
            damping,
            normal: self.normal,
        }
    }

    /// The same selection with the normal law `normal`.
    pub fn with_normal<M>(self, normal: M) -> Slots<C, R, Dm, M> {
        Slots {
            cohesion: self.cohesion,
            rolling: self.rolling,
            damping: self.damping,
            normal,
        }
    }
}

/// The LAMMPS `gran/hertz/history` selection.
pub type LammpsSlots = Slots<NoCohesion, NoRolling, LammpsGamma>;

/// The LAMMPS `gran/hooke/history` selection.
pub type LammpsHookeSlots = Slots<NoCohesion, NoRolling, LammpsGamma, hooke::Hooke>;

/// Evaluates one contact with the selected sub-models. `hist` is the contact's tangential
/// history and `rolling_hist` its rolling history (touched only by a rolling model with
/// history); both are updated only when `update_history` is set (LAMMPS does not update them
/// during `setup`, i.e. the force evaluation before the first step). `coh_area` is the contact
/// area the cohesion model needs and `w_rel` the relative rotation rate ω_i − ω_j (a wall: ω_i)
/// the rolling model needs; both are computed by the caller, which knows whether it is a pair or
/// a wall, and only when the slot is active.
#[inline(always)]
pub fn interact<const D: usize, C: Cohesion, R: Rolling, Dm: Damping, N: NormalLaw>(
    p: &ContactParams,
    slots: &Slots<C, R, Dm, N>,
    g: &Geometry<D>,
    coh_area: impl FnOnce() -> f64,
    w_rel: impl FnOnce() -> Vector3<f64>,
    hist: &mut Vect<D>,
    rolling_hist: &mut Vector3<f64>,
    dt: f64,
    update_history: bool,
) -> Interaction<D> {
    let nf = normal::normal_force::<D, N, Dm>(p, &slots.damping, g);
    let damp_t = slots.damping.tangential(p, g, nf.polyhertz);
    let ft = tangential_history::force(
        p,
        g,
        nf.polyhertz,
        nf.total,
        damp_t,
        hist,
        dt,
        update_history,
    );
    let f_coh = if C::ACTIVE {
        slots.cohesion.force(coh_area())
    } else {
        0.0
    };
    let rolling = if R::ACTIVE {
        let input = RollingInput {
            n: to3(&g.n),
            r_eff: g.r_eff,
            w_rel: w_rel(),
            f_elastic: nf.elastic,
            f_normal: nf.total,
            kt_lin: p.kt * nf.polyhertz,
        };
        slots
            .rolling
            .torque(&input, rolling_hist, dt, update_history)
    } else {
        Vector3::zeros()
    };
    let fn_total = nf.total - f_coh;
    Interaction {
        force: g.n * fn_total + ft,
        n_cross_ft: cross3(&g.n, &ft),
        damping: g.n * nf.damping,
        tangential: ft,
        cohesion: g.n * (-f_coh),
        rolling,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// A head-on contact along z of two 1 mm spheres (R_eff 0.5 mm, m_eff 2e-5 kg) at overlap
    /// `delta`, approaching at `vn`, no slip: the law tests' common geometry.
    pub(crate) fn head_on(delta: f64, vn: f64) -> Geometry<3> {
        Geometry {
            n: Vect::<3>::new(0.0, 0.0, 1.0),
            r: 1.0e-3 - delta,
            delta,
            r_eff: 5.0e-4,
            m_eff: 2.0e-5,
            vn,
            vtr: Vect::<3>::zeros(),
        }
    }

    #[test]
    fn slip_velocity_is_the_relative_velocity_of_the_contact_points() {
        // Rigid-body kinematics: the contact point of i is at x_i − R_i n and moves at
        // v_i + ω_i × (−R_i n); that of j is at x_j + R_j n and moves at v_j + ω_j × (R_j n).
        // The slip is the tangential part of their difference (SPEC §2, LAMMPS vtr).
        let xi = Vect::<3>::new(0.0, 0.0, 1.9e-3);
        let xj = Vect::<3>::new(1.0e-4, -2.0e-4, 0.0);
        let vi = Vect::<3>::new(0.3, -0.1, 0.2);
        let vj = Vect::<3>::new(-0.2, 0.4, 0.1);
        let wi = Vector3::new(50.0, -20.0, 10.0);
        let wj = Vector3::new(-30.0, 40.0, 70.0);
        let (ri, rj) = (1.0e-3, 0.95e-3);
        let g = Geometry::pair(&xi, &xj, &vi, &vj, &wi, &wj, ri, rj, 1.0e-5, 2.0e-5).unwrap();
        let n = (xi - xj).normalize();
        let ci = vi + wi.cross(&(-n * ri));
        let cj = vj + wj.cross(&(n * rj));
        let rel = ci - cj;
        let expect = rel - n * rel.dot(&n);
        assert_relative_eq!(g.vtr, expect, max_relative = 1e-12);
        assert_relative_eq!(g.vn, (vi - vj).dot(&n), max_relative = 1e-12);
        // The same in 2D, where ω has only a z component.
        let g2 = Geometry::<2>::pair(
            &Vect::<2>::new(0.0, 1.9e-3),
            &Vect::<2>::new(1.0e-4, 0.0),
            &Vect::<2>::new(0.3, -0.1),
            &Vect::<2>::new(-0.2, 0.4),
            &Vector3::new(0.0, 0.0, 10.0),
            &Vector3::new(0.0, 0.0, 70.0),
            ri,
            rj,
            1.0e-5,
            2.0e-5,
        )
        .unwrap();
        let n3 = Vector3::new(-1.0e-4, 1.9e-3, 0.0).normalize();
        let ci = Vector3::new(0.3, -0.1, 0.0) + Vector3::new(0.0, 0.0, 10.0).cross(&(-n3 * ri));
        let cj = Vector3::new(-0.2, 0.4, 0.0) + Vector3::new(0.0, 0.0, 70.0).cross(&(n3 * rj));
        let rel = ci - cj;
        let expect = rel - n3 * rel.dot(&n3);
        assert_relative_eq!(g2.vtr[0], expect[0], max_relative = 1e-12);
        assert_relative_eq!(g2.vtr[1], expect[1], max_relative = 1e-12);
    }
}
