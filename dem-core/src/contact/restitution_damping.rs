//! The damping slot of the contact law: LAMMPS viscoelastic damping from γ_n, γ_t
//! ([`LammpsGamma`], the default) or damping given by a coefficient of restitution e
//! ([`Restitution`], LIGGGHTS `model hertz` with `coefficientRestitution`).
//!
//! **LAMMPS** (`pair_gran_hertz_history.cpp`, 2021): normal damping −√(R_eff δ) m_eff γ_n v_n,
//! tangential −√(R_eff δ) m_eff γ_t v_tr (γ in 1/(m·s)); see [`super::hertz`].
//!
//! **Restitution** (LIGGGHTS-PUBLIC `src/normal_model_hertz.h`, `createBetaEff` in
//! `src/contact_model_constants.h` / `global_properties.cpp`; Tsuji, Tanaka & Ishida, Powder
//! Technol. 71 (1992) 239 for the δ^(1/4) form), translated to our LAMMPS-form Hertz where the
//! elastic force is F_el = k_n √(R_eff δ) δ, i.e. E* = 3 k_n/4:
//!
//! - β = ln e / √(ln² e + π²)                     (β ≤ 0; e = 1 gives β = 0: no damping)
//! - S_n = 2 E* √(R_eff δ) = 1.5 k_n √(R_eff δ),  S_t = k_t √(R_eff δ)   (N/m)
//! - normal damping coefficient γ_n = −2√(5/6) β √(S_n m_eff) ≥ 0 (N·s/m) and force −γ_n v_n
//!   along n (N; opposes v_n: LIGGGHTS `Fn_damping = −gamman·vn`)
//! - tangential damping coefficient  c_t = 2√(5/6) |β| √(S_t m_eff)    (N·s/m), in place of
//!   m_eff γ_t √(R_eff δ) in F_t = −(k_t √(R_eff δ) s + c_t v_tr) and in the Coulomb rescaling
//!
//! with m_eff the effective mass (a wall: m_i). β(e) is the linear spring–dashpot mapping
//! (e = exp(π β/√(1 − β²))); the Hertz damping ∝ δ^(1/4) makes the restitution independent of
//! the impact speed, and the factor 2√(5/6) maps it onto the Hertz law (measured in
//! `dem-core/tests/restitution.rs`).
//!
//! **Restitution under the Hooke law** ([`super::hooke`], LIGGGHTS-PUBLIC
//! `src/normal_model_hooke.h`: `gamman = sqrt(4 meff kn/(1 + (π/ln e)²))`): with S_n = k_n the
//! linear spring–dashpot is exact, γ_n = −2 β √(k_n m_eff) (= √(4 m_eff k_n/(1 + π²/ln² e))),
//! c_t = −2 β √(k_t m_eff) (LIGGGHTS `gammat = gamman`, which is the same number for its
//! k_t = k_n). So in general the coefficients are 2 κ |β| √(S m_eff) with κ the law's
//! [`NormalLaw::RESTITUTION_SCALE`] (√(5/6) Hertz, 1 Hooke) and S its linearised stiffness;
//! [`Restitution::for_law`] builds the slot for a law.
//!
//! The tangential model ([`super::tangential_history`]) takes the tangential coefficient divided
//! by the Hertz factor √(R_eff δ) (kg/(m·s)), so that the LAMMPS path keeps its exact arithmetic:
//! [`Damping::tangential`] returns m_eff γ_t (LAMMPS) or c_t/√(R_eff δ) (restitution).

use super::hertz::Hertz;
use super::normal::NormalLaw;
use super::{ContactParams, Geometry};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Damping slot of the contact law.
pub trait Damping: Copy + Send + Sync {
    /// Normal damping force along n (N, positive = repulsive) of a contact under the normal law
    /// `N` whose stiffness factor (√(R_eff δ) for Hertz, 1 for Hooke) is `polyhertz`.
    fn normal<const D: usize, N: NormalLaw>(
        &self,
        p: &ContactParams,
        g: &Geometry<D>,
        polyhertz: f64,
    ) -> f64;
    /// Tangential damping coefficient divided by the stiffness factor (kg/(m·s) for Hertz,
    /// kg/s for Hooke): the tangential damping force is −polyhertz · this · v_tr.
    fn tangential<const D: usize>(&self, p: &ContactParams, g: &Geometry<D>, polyhertz: f64)
        -> f64;
}

/// LAMMPS viscoelastic damping with γ_n, γ_t from [`ContactParams`] (today's default).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LammpsGamma;

impl Damping for LammpsGamma {
    #[inline(always)]
    fn normal<const D: usize, N: NormalLaw>(
        &self,
        p: &ContactParams,
        g: &Geometry<D>,
        polyhertz: f64,
    ) -> f64 {
        -polyhertz * g.m_eff * p.gamma_n * g.vn
    }
    #[inline(always)]
    fn tangential<const D: usize>(&self, p: &ContactParams, g: &Geometry<D>, _: f64) -> f64 {
        g.m_eff * p.gamma_t
    }
}

/// β(e) = ln e / √(ln² e + π²) (≤ 0) for a restitution coefficient e in (0, 1].
#[inline]
pub fn beta(e: f64) -> f64 {
    let l = e.ln();
    l / (l * l + PI * PI).sqrt()
}

/// Damping given by a coefficient of restitution e in (0, 1] (see the module doc), built for one
/// normal law (its factor κ is folded into the coefficient).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Restitution {
    e: f64,
    /// −2κ β ≥ 0 (κ = √(5/6) for Hertz, 1 for Hooke), computed once.
    coef: f64,
}

impl Restitution {
    /// The damping of restitution coefficient `e` (0 < e ≤ 1, checked by
    /// [`crate::Simulation::new`]) for the Hertz law.
    pub fn new(e: f64) -> Self {
        Self::for_law::<Hertz>(e)
    }

    /// The damping of restitution coefficient `e` for the normal law `N`: coefficient −2κ β with
    /// κ = [`NormalLaw::RESTITUTION_SCALE`].
    pub fn for_law<N: NormalLaw>(e: f64) -> Self {
        Self {
            e,
            coef: -2.0 * N::RESTITUTION_SCALE * beta(e),
        }
    }

    /// The restitution coefficient e.
    pub fn e(&self) -> f64 {
        self.e
    }

    /// Normal damping coefficient 2κ |β| √(S_n m_eff) (N·s/m) under the law `N`, S_n its
    /// linearised stiffness (1.5 k_n √(R_eff δ) for Hertz, k_n for Hooke).
    #[inline(always)]
    pub fn normal_coefficient<N: NormalLaw>(&self, kn: f64, polyhertz: f64, m_eff: f64) -> f64 {
        self.coef * (N::stiffness(kn, polyhertz) * m_eff).sqrt()
    }

    /// Tangential damping coefficient 2κ |β| √(S_t m_eff), S_t = k_t · polyhertz (N·s/m).
    #[inline(always)]
    pub fn tangential_coefficient(&self, kt: f64, polyhertz: f64, m_eff: f64) -> f64 {
        self.coef * (kt * polyhertz * m_eff).sqrt()
    }
}

impl Damping for Restitution {
    #[inline(always)]
    fn normal<const D: usize, N: NormalLaw>(
        &self,
        p: &ContactParams,
        g: &Geometry<D>,
        polyhertz: f64,
    ) -> f64 {
        -self.normal_coefficient::<N>(p.kn, polyhertz, g.m_eff) * g.vn
    }
    #[inline(always)]
    fn tangential<const D: usize>(
        &self,
        p: &ContactParams,
        g: &Geometry<D>,
        polyhertz: f64,
    ) -> f64 {
        if polyhertz > 0.0 {
            self.tangential_coefficient(p.kt, polyhertz, g.m_eff) / polyhertz
        } else {
            0.0
        }
    }
}

/// The damping form a configuration selects (plain data; the step is compiled for it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum DampingModel {
    /// LAMMPS γ_n, γ_t ([`LammpsGamma`]).
    #[default]
    LammpsGamma,
    /// A coefficient of restitution e in (0, 1] ([`Restitution`]); γ_n, γ_t must then be 0.
    Restitution {
        /// Coefficient of restitution e (dimensionless).
        e: f64,
    },
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vector::Vect;
    use approx::assert_relative_eq;

    fn geom(vn: f64, vtr: Vect<3>) -> Geometry<3> {
        Geometry {
            n: Vect::<3>::new(0.0, 0.0, 1.0),
            r: 1.0e-3 - 1.0e-5,
            delta: 1.0e-5,
            r_eff: 5.0e-4,
            m_eff: 2.0e-5,
            vn,
            vtr,
        }
    }

    #[test]
    fn beta_inverts_the_spring_dashpot_restitution() {
        // Linear spring–dashpot with damping ratio ζ = −β: e = exp(−π ζ/√(1 − ζ²)) (module doc).
        for e in [0.05, 0.3, 0.5, 0.9, 0.999] {
            let b = beta(e);
            assert!(b < 0.0 && b > -1.0);
            assert_relative_eq!(
                (PI * b / (1.0 - b * b).sqrt()).exp(),
                e,
                max_relative = 1e-13
            );
        }
        // Reference value: e = 0.5 gives β = ln 0.5/√(ln² 0.5 + π²) = −0.693 147/3.217 150
        // = −0.215 453 76.
        assert_relative_eq!(beta(0.5), -0.215_453_762, max_relative = 1e-8);
        // e = 1: no damping at all.
        assert_eq!(beta(1.0), 0.0);
        let r = Restitution::new(1.0);
        let g = geom(-1.0, Vect::<3>::new(1.0, 0.0, 0.0));
        let p = ContactParams::default();
        assert_eq!(r.normal::<3, Hertz>(&p, &g, 1.0e-4), 0.0);
        assert_eq!(r.tangential(&p, &g, 1.0e-4), 0.0);
    }

    #[test]
    fn restitution_damping_forces_follow_the_liggghts_formulas() {
        // Module doc / LIGGGHTS normal_model_hertz.h: γ_n = −2√(5/6) β √(S_n m_eff) ≥ 0 with
        // S_n = 2 E* √(Rδ), E* = 3 k_n/4, and the damping force −γ_n v_n (repulsive while
        // approaching); tangential coefficient 2√(5/6)|β| √(k_t √(R δ) m_eff), returned divided
        // by √(R δ).
        let p = ContactParams::default();
        let e = 0.5;
        let r = Restitution::new(e);
        let g = geom(-0.7, Vect::<3>::new(0.2, 0.0, 0.0));
        let ph = (g.delta * g.r_eff).sqrt();
        let b = beta(e);
        let sn = 2.0 * (0.75 * p.kn) * ph; // 2 E* √(Rδ), E* = 3 k_n/4
        let gamma_n = -2.0 * (5.0f64 / 6.0).sqrt() * b * (sn * g.m_eff).sqrt();
        let expect_n = -gamma_n * g.vn;
        let fd = r.normal::<3, Hertz>(&p, &g, ph);
        assert_relative_eq!(fd, expect_n, max_relative = 1e-14);
        assert!(fd > 0.0, "approaching (v_n < 0): repulsive damping");
        let st = p.kt * ph;
        let ct = 2.0 * (5.0f64 / 6.0).sqrt() * b.abs() * (st * g.m_eff).sqrt();
        assert_relative_eq!(r.tangential(&p, &g, ph) * ph, ct, max_relative = 1e-14);
    }

    #[test]
    fn lammps_gamma_is_todays_expression() {
        // Bit-for-bit the LAMMPS expressions (the default path must not change).
        let p = ContactParams::default();
        let g = geom(-0.7, Vect::<3>::new(0.2, 0.0, 0.0));
        let ph = (g.delta * g.r_eff).sqrt();
        assert_eq!(
            LammpsGamma.normal::<3, Hertz>(&p, &g, ph),
            -ph * g.m_eff * p.gamma_n * g.vn
        );
        assert_eq!(LammpsGamma.tangential(&p, &g, ph), g.m_eff * p.gamma_t);
    }

    #[test]
    fn hooke_restitution_is_the_liggghts_linear_formula() {
        // LIGGGHTS normal_model_hooke.h: γ_n = √(4 m_eff k_n/(1 + (π/ln e)²)) (N·s/m), the force
        // −γ_n v_n; tangential coefficient from k_t alike (module doc). Stiffness factor p = 1.
        use crate::contact::hooke::Hooke;
        let p = ContactParams {
            kn: 2.0e4,
            kt: 5.7e3,
            gamma_n: 0.0,
            gamma_t: 0.0,
            ..Default::default()
        };
        let e = 0.4;
        let r = Restitution::for_law::<Hooke>(e);
        let g = geom(-0.7, Vect::<3>::new(0.2, 0.0, 0.0));
        let l = e.ln();
        let gamma_n = (4.0 * g.m_eff * p.kn / (1.0 + (PI / l).powi(2))).sqrt();
        assert_relative_eq!(
            r.normal::<3, Hooke>(&p, &g, 1.0),
            0.7 * gamma_n,
            max_relative = 1e-14
        );
        let ct = (4.0 * g.m_eff * p.kt / (1.0 + (PI / l).powi(2))).sqrt();
        assert_relative_eq!(r.tangential(&p, &g, 1.0), ct, max_relative = 1e-14);
        // The Hertz slot of the same e differs by √(5/6) and the Hertz stiffness.
        assert!(Restitution::new(e) != r);
    }
}
