//! Hertz normal contact with LAMMPS viscoelastic damping.
//!
//! F_n = √(δ R_eff) · (k_n δ − m_eff γ_n v_n)  along n,
//!
//! with δ the overlap, R_eff = R_i R_j/(R_i + R_j), m_eff = m_i m_j/(m_i + m_j) and v_n = v_r·n
//! (negative on approach). Units: k_n in Pa, γ_n in 1/(m·s) (LAMMPS `units si`).
//! Sources: the paper's eqs. (2)–(3); LAMMPS `pair_gran_hertz_history.cpp` (2021):
//! `ccel = (kn (radsum − r)/r − meff γn vnnr/r²) · polyhertz`, `polyhertz = √((radsum − r) R_i R_j/radsum)`.
//! The damping can make the force attractive near separation, as in LAMMPS, unless
//! `limit_damping` is set (then F_n is clipped at 0).
//!
//! The damping term is the damping slot's ([`super::restitution_damping`]): LAMMPS γ_n as above
//! ([`LammpsGamma`](super::restitution_damping::LammpsGamma), the default), or the LIGGGHTS restitution form.
//!
//! Elastic energy of the Hertz spring: U = (2/5) k_n √R_eff δ^(5/2) (∫ k_n √R_eff δ^(3/2) dδ).
//!
//! [`Hertz`] is the default of the normal-law slot ([`super::normal`]): stiffness factor
//! p = √(R_eff δ), linearised stiffness dF/dδ = 3/2 k_n √(R_eff δ). The linear alternative is
//! [`super::hooke`].

use super::normal::{self, NormalForce, NormalLaw};
use super::restitution_damping::Damping;
use super::{ContactParams, Geometry};

/// √(5/6), the factor of the LIGGGHTS Hertz damping (see [`super::restitution_damping`]).
const SQRT_FIVE_SIXTHS: f64 = 0.912_870_929_175_276_9;

/// The Hertz normal law (the default slot; see the module doc).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Hertz;

impl NormalLaw for Hertz {
    const NAME: &'static str = "hertz";
    const RESTITUTION_SCALE: f64 = SQRT_FIVE_SIXTHS;
    #[inline(always)]
    fn factor(delta: f64, r_eff: f64) -> f64 {
        (delta * r_eff).sqrt()
    }
    #[inline(always)]
    fn stiffness(kn: f64, factor: f64) -> f64 {
        1.5 * kn * factor
    }
    #[inline]
    fn elastic_energy(kn: f64, r_eff: f64, delta: f64) -> f64 {
        elastic_energy(kn, r_eff, delta)
    }
}

/// The Hertz normal force of a contact with the damping of slot `dm` (see the module doc).
#[inline(always)]
pub fn normal_force<const D: usize, Dm: Damping>(
    p: &ContactParams,
    dm: &Dm,
    g: &Geometry<D>,
) -> NormalForce {
    normal::normal_force::<D, Hertz, Dm>(p, dm, g)
}

/// Elastic energy (2/5) k_n √R_eff δ^(5/2) stored in a Hertz contact (J).
#[inline]
pub fn elastic_energy(kn: f64, r_eff: f64, delta: f64) -> f64 {
    0.4 * kn * r_eff.sqrt() * delta * delta * delta.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::restitution_damping::LammpsGamma;
    use approx::assert_relative_eq;

    use crate::contact::tests::head_on as geom;

    #[test]
    fn static_force_is_kn_sqrt_reff_delta_three_halves() {
        // Reference: Hertz in LAMMPS form, F = k_n √R_eff δ^{3/2} (paper eq. 2).
        let p = ContactParams::default();
        let f = normal_force(&p, &LammpsGamma, &geom(1.0e-5, 0.0));
        assert_relative_eq!(
            f.total,
            1.0e7 * (5.0e-4f64).sqrt() * (1.0e-5f64).powf(1.5),
            max_relative = 1e-14
        );
        assert_eq!(f.damping, 0.0);
    }

    #[test]
    fn damping_opposes_approach_and_limit_damping_clips() {
        let mut p = ContactParams {
            gamma_n: 1.0e6,
            ..Default::default()
        };
        let approaching = normal_force(&p, &LammpsGamma, &geom(1.0e-6, -1.0));
        assert!(approaching.damping > 0.0);
        // Separating fast: damping exceeds the elastic part and the force turns attractive ...
        let separating = normal_force(&p, &LammpsGamma, &geom(1.0e-8, 10.0));
        assert!(separating.total < 0.0);
        // ... unless limit_damping clips it at zero (LAMMPS `limit_damping`).
        p.limit_damping = true;
        let clipped = normal_force(&p, &LammpsGamma, &geom(1.0e-8, 10.0));
        assert_eq!(clipped.total, 0.0);
    }

    #[test]
    fn elastic_energy_derivative_is_the_force() {
        // dU/dδ must equal the elastic force (central difference, relative step 1e-4).
        let (kn, reff, d) = (1.0e6, 0.0125, 1.0e-3);
        let h = 1.0e-7;
        let du = (elastic_energy(kn, reff, d + h) - elastic_energy(kn, reff, d - h)) / (2.0 * h);
        assert_relative_eq!(du, kn * reff.sqrt() * d.powf(1.5), max_relative = 1e-8);
    }
}
