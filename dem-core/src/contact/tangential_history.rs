//! Tangential force with shear history and Coulomb truncation (LAMMPS `gran/hertz/history`).
//!
//! Per contact, each force evaluation, in this order (SPEC §2; LAMMPS 2021
//! `pair_gran_hertz_history.cpp`, same in `fix_wall_gran.cpp`):
//! 1. s ← s + v_tr Δt                              (only when the history is updated)
//! 2. s ← s − (s·n) n                              (only when updated; |s| is not preserved)
//! 3. F_t = −p (k_t s + m_eff γ_t v_tr), p the normal law's stiffness factor ([`super::normal`]):
//!    √(δ R_eff) for Hertz, 1 for Hooke (LAMMPS `gran/hooke/history`)
//! 4. if |F_t| > μ |F_n| (F_n with damping, without cohesion):
//!    s ← (μ|F_n|/|F_t|)(s + m_eff γ_t v_tr/k_t) − m_eff γ_t v_tr/k_t,  F_t ← F_t μ|F_n|/|F_t|;
//!    if |s| was 0 after step 1, F_t = 0 instead (LAMMPS `shrmag == 0` branch).
//!
//! The damping coefficient is the damping slot's ([`super::restitution_damping`]): the caller
//! passes `damp` = the tangential damping coefficient divided by √(δ R_eff), which is m_eff γ_t
//! for LAMMPS damping (the formulas above, with unchanged arithmetic) and c_t/√(δ R_eff) for the
//! restitution form; steps 3 and 4 read m_eff γ_t as `damp`.
//!
//! Units: k_t in Pa, γ_t in 1/(m·s), `damp` in kg/(m·s) for Hertz (Hooke: k_t in N/m, γ_t in
//! 1/s, `damp` in kg/s), s in m. The history is reset to zero whenever the pair is
//! not touching. The history is not updated in the setup evaluation before the first step
//! (LAMMPS `update->setupflag`), so the forces at step 0 use the stored history as it is.

use super::{ContactParams, Geometry};
use crate::vector::Vect;

/// Tangential force on particle i; updates the history `s` in place (see the module doc).
/// `polyhertz` is the normal law's stiffness factor p (√(δ R_eff) for Hertz, 1 for Hooke) and
/// `damp` the tangential damping coefficient over p (m_eff γ_t for LAMMPS damping).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn force<const D: usize>(
    p: &ContactParams,
    g: &Geometry<D>,
    polyhertz: f64,
    fn_total: f64,
    damp: f64,
    s: &mut Vect<D>,
    dt: f64,
    update: bool,
) -> Vect<D> {
    if update {
        *s += g.vtr * dt;
    }
    let shrmag = s.norm();
    if update {
        let rsht = s.dot(&g.n);
        *s -= g.n * rsht;
    }
    let damp_v = g.vtr * damp;
    let mut ft = -(*s * p.kt + damp_v) * polyhertz;
    let fs = ft.norm();
    let fn_lim = p.mu * fn_total.abs();
    if fs > fn_lim {
        if shrmag != 0.0 {
            let ratio = fn_lim / fs;
            if p.kt > 0.0 {
                let dv = damp_v / p.kt;
                *s = (*s + dv) * ratio - dv;
            }
            ft *= ratio;
        } else {
            ft = Vect::<D>::zeros();
        }
    }
    ft
}

/// Energy stored in the tangential spring, ½ k_t p |s|² (J), p the normal law's stiffness factor
/// (`factor`: √(δ R_eff) for Hertz, 1 for Hooke). For Hertz an approximation: the spring's
/// stiffness changes with δ, so this is the energy at the current overlap; for Hooke exact.
#[inline]
pub fn spring_energy<const D: usize>(kt: f64, factor: f64, s: &Vect<D>) -> f64 {
    0.5 * kt * factor * s.norm_squared()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn g(vtr: Vect<3>) -> Geometry<3> {
        Geometry {
            n: Vect::<3>::new(0.0, 0.0, 1.0),
            r: 9.9e-4,
            delta: 1.0e-5,
            r_eff: 5.0e-4,
            m_eff: 1.0e-5,
            vn: 0.0,
            vtr,
        }
    }

    #[test]
    fn history_accumulates_slip_and_stays_tangential() {
        // After one update the history is v_tr Δt projected on the tangent plane, and the
        // force is the elastic spring plus damping (module doc, steps 1–3).
        let p = ContactParams {
            mu: 1.0e9,
            ..Default::default()
        };
        let mut s = Vect::<3>::new(0.0, 0.0, 1.0e-7); // a normal component to be projected out
        let v = Vect::<3>::new(0.1, -0.2, 0.0);
        let ph = (1.0e-5f64 * 5.0e-4).sqrt();
        let ft = force(&p, &g(v), ph, 1.0, 1.0e-5 * p.gamma_t, &mut s, 1.0e-5, true);
        assert_relative_eq!(s, v * 1.0e-5, epsilon = 1e-20);
        let expect = -(s * p.kt + v * (1.0e-5 * p.gamma_t)) * ph;
        assert_relative_eq!(ft, expect, max_relative = 1e-14);
    }

    #[test]
    fn coulomb_truncation_caps_force_and_rescales_history() {
        let p = ContactParams {
            mu: 0.5,
            gamma_t: 0.0,
            ..Default::default()
        };
        let mut s = Vect::<3>::new(1.0e-4, 0.0, 0.0);
        let fn_total = 1.0e-3;
        let ft = force(
            &p,
            &g(Vect::<3>::zeros()),
            (1.0e-5f64 * 5.0e-4).sqrt(),
            fn_total,
            0.0,
            &mut s,
            1.0e-5,
            true,
        );
        assert_relative_eq!(ft.norm(), 0.5 * fn_total, max_relative = 1e-14);
        // With γ_t = 0 the rescaled spring alone must carry exactly μ|F_n|.
        let ph = (1.0e-5f64 * 5.0e-4).sqrt();
        assert_relative_eq!(s.norm() * p.kt * ph, 0.5 * fn_total, max_relative = 1e-12);
    }

    #[test]
    fn rescaled_history_reproduces_the_capped_force_for_any_damping_coefficient() {
        // Step 4 with damping: s' = r (s + damp v_tr/k_t) − damp v_tr/k_t gives
        // −√(δR)(k_t s' + damp v_tr) = r F_t, the capped force — for the LAMMPS coefficient and
        // for the restitution one alike (the slot only changes `damp`).
        let p = ContactParams {
            mu: 0.3,
            ..Default::default()
        };
        let v = Vect::<3>::new(0.05, 0.02, 0.0);
        for damp in [1.0e-5 * p.gamma_t, 3.7e-2] {
            let mut s = Vect::<3>::new(2.0e-5, -1.0e-5, 0.0);
            let fn_total = 1.0e-3;
            let ph = (1.0e-5f64 * 5.0e-4).sqrt();
            let ft = force(&p, &g(v), ph, fn_total, damp, &mut s, 1.0e-5, true);
            assert_relative_eq!(ft.norm(), 0.3 * fn_total, max_relative = 1e-12);
            let again = -(s * p.kt + v * damp) * ph;
            assert_relative_eq!(again, ft, max_relative = 1e-10);
        }
    }

    #[test]
    fn no_update_in_setup_keeps_history() {
        let p = ContactParams::default();
        let s0 = Vect::<3>::new(1.0e-9, 2.0e-9, 3.0e-9);
        let mut s = s0;
        let _ = force(
            &p,
            &g(Vect::<3>::new(1.0, 0.0, 0.0)),
            (1.0e-5f64 * 5.0e-4).sqrt(),
            1.0,
            1.0e-5 * p.gamma_t,
            &mut s,
            1.0e-5,
            false,
        );
        assert_eq!(s, s0);
    }
}
