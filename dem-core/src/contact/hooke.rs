//! Hooke (linear spring–dashpot) normal contact, LAMMPS `pair_style gran/hooke/history`.
//!
//! F_n = (k_n δ − m_eff γ_n v_n) n,   F_t = −(k_t s + m_eff γ_t v_tr), truncated at μ |F_n|,
//!
//! with δ the overlap, m_eff = m_i m_j/(m_i + m_j) (a wall: m_i), v_n = v_r·n (negative on
//! approach), s the tangential history ([`super::tangential_history`], same update order as
//! Hertz). Units (LAMMPS `units si`): k_n, k_t in N/m (force/distance), γ_n, γ_t in 1/s.
//! Source: LAMMPS docs `pair_gran.html` and `pair_gran_hooke_history.cpp` (2021):
//! `damp = meff γn vnnr/r²`, `ccel = kn (radsum − r)/r − damp` — exactly the Hertz/history
//! expression with the factor `polyhertz` ≡ 1. The same force law per disc in 2D (LAMMPS
//! `dimension 2` changes nothing in it). `fix wall/gran hooke/history` uses the same law with
//! m_eff = m_i; the wall's curvature (R_eff) does not enter a linear spring.
//!
//! As a slot of the normal law ([`super::normal`]): stiffness factor p = 1, linearised
//! stiffness dF/dδ = k_n, elastic energy U = ½ k_n δ² (exact: the spring is linear), and the
//! tangential spring stores ½ k_t |s|² (exact as well, unlike Hertz whose k_t √(R_eff δ) changes
//! with δ). Undamped, a head-on contact lasts t_c = π/ω with ω = √(k_n/m_eff); with LAMMPS
//! damping the rate is a = γ_n (1/s), t_c = π/√(ω² − a²/4), and the restitution coefficient is
//! e = exp(−a t_c/2) independently of the impact speed (the oscillator is linear). With the
//! restitution damping ([`super::restitution_damping::Restitution`]) γ_n is set from e by the
//! linear-spring formula (LIGGGHTS `normal_model_hooke.h`).

use super::normal::NormalLaw;

/// The Hooke (linear) normal law (see the module doc).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Hooke;

impl NormalLaw for Hooke {
    const NAME: &'static str = "hooke";
    const RESTITUTION_SCALE: f64 = 1.0;
    #[inline(always)]
    fn factor(_delta: f64, _r_eff: f64) -> f64 {
        1.0
    }
    #[inline(always)]
    fn stiffness(kn: f64, _factor: f64) -> f64 {
        kn
    }
    #[inline]
    fn elastic_energy(kn: f64, _r_eff: f64, delta: f64) -> f64 {
        elastic_energy(kn, delta)
    }
}

/// Elastic energy ½ k_n δ² of a Hooke contact (J; k_n in N/m).
#[inline]
pub fn elastic_energy(kn: f64, delta: f64) -> f64 {
    0.5 * kn * delta * delta
}

/// Undamped angular frequency ω = √(k_n/m_eff) of a Hooke contact (1/s).
pub fn angular_frequency(kn: f64, m_eff: f64) -> f64 {
    (kn / m_eff).sqrt()
}

/// Duration of a head-on Hooke contact with damping rate `a` (1/s; LAMMPS γ_n):
/// t_c = π/√(ω² − a²/4), ω² = k_n/m_eff. `None` when over-damped (a ≥ 2ω: the spheres never
/// bounce apart). Reference: the damped linear oscillator, δ(t) = (v/ω_d) e^(−a t/2) sin(ω_d t).
pub fn contact_time(kn: f64, m_eff: f64, a: f64) -> Option<f64> {
    let wd2 = kn / m_eff - 0.25 * a * a;
    (wd2 > 0.0).then(|| std::f64::consts::PI / wd2.sqrt())
}

/// Restitution coefficient e = exp(−a t_c/2) of a head-on Hooke contact with damping rate `a`
/// (1/s; LAMMPS γ_n), speed-independent (see [`contact_time`]). 0 when over-damped.
pub fn restitution(kn: f64, m_eff: f64, a: f64) -> f64 {
    contact_time(kn, m_eff, a).map_or(0.0, |tc| (-0.5 * a * tc).exp())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::normal::normal_force;
    use crate::contact::restitution_damping::LammpsGamma;
    use crate::contact::ContactParams;
    use approx::assert_relative_eq;

    use crate::contact::tests::head_on as geom;

    #[test]
    fn force_is_linear_in_the_overlap_and_the_damping_is_lammps_hooke() {
        // Reference: LAMMPS pair_gran_hooke_history.cpp, ccel·r = kn δ − meff γn v_n.
        let p = ContactParams {
            kn: 2.0e4,
            kt: 5.7e3,
            gamma_n: 5.0e3,
            gamma_t: 2.5e3,
            ..Default::default()
        };
        let f = normal_force::<3, Hooke, _>(&p, &LammpsGamma, &geom(1.0e-5, -0.3));
        assert_eq!(f.polyhertz, 1.0);
        assert_eq!(f.elastic, 2.0e4 * 1.0e-5);
        assert_relative_eq!(f.damping, 2.0e-5 * 5.0e3 * 0.3, max_relative = 1e-15);
        assert_relative_eq!(f.total, 0.2 + 0.03, max_relative = 1e-14);
        // Twice the overlap: twice the elastic force (Hertz would give 2^{3/2}).
        let f2 = normal_force::<3, Hooke, _>(&p, &LammpsGamma, &geom(2.0e-5, 0.0));
        assert_relative_eq!(f2.elastic, 2.0 * f.elastic, max_relative = 1e-15);
    }

    #[test]
    fn elastic_energy_derivative_is_the_force() {
        let (kn, d, h) = (1.0e6, 1.0e-3, 1.0e-7);
        let du = (elastic_energy(kn, d + h) - elastic_energy(kn, d - h)) / (2.0 * h);
        assert_relative_eq!(du, kn * d, max_relative = 1e-9);
        assert_eq!(Hooke::stiffness(kn, Hooke::factor(d, 0.1)), kn);
    }

    #[test]
    fn contact_time_and_restitution_of_the_damped_oscillator() {
        // Undamped: t_c = π √(m/k), e = 1; over-damped: no bounce.
        let (kn, m) = (1.0e6, 0.065);
        assert_relative_eq!(
            contact_time(kn, m, 0.0).unwrap(),
            std::f64::consts::PI * (m / kn).sqrt(),
            max_relative = 1e-15
        );
        assert_eq!(restitution(kn, m, 0.0), 1.0);
        let w = angular_frequency(kn, m);
        assert!(contact_time(kn, m, 2.001 * w).is_none());
        assert_eq!(restitution(kn, m, 2.001 * w), 0.0);
        // ζ = a/(2ω) = 0.2: e = exp(−π ζ/√(1 − ζ²)) (the β(e) mapping of restitution_damping).
        let a = 0.4 * w;
        let e = restitution(kn, m, a);
        assert_relative_eq!(
            e,
            (-std::f64::consts::PI * 0.2 / (1.0f64 - 0.04).sqrt()).exp(),
            max_relative = 1e-13
        );
    }
}
