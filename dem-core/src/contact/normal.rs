//! The normal-law slot of the contact law: Hertz ([`super::hertz::Hertz`], the default, LAMMPS
//! `gran/hertz/history`) or Hooke ([`super::hooke::Hooke`], LAMMPS `gran/hooke/history`).
//!
//! LAMMPS writes both laws as one expression with a stiffness factor p(δ) (`polyhertz`):
//!
//! F_n = p · (k_n δ − m_eff γ_n v_n),   F_t = −p · (k_t s + m_eff γ_t v_tr)  (truncated at μ|F_n|),
//!
//! with p = √(R_eff δ) for Hertz (m; k_n, k_t in Pa, γ in 1/(m·s)) and p = 1 for Hooke
//! (k_n, k_t in N/m, γ in 1/s). The law is a type parameter of the step ([`crate::sim`]): a
//! [`NormalLaw`] supplies p, the linearised normal stiffness dF_el/dδ (which the restitution
//! damping and the time-step bounds need) and the elastic energy, and the rest of the contact
//! law ([`super::interact`]) is written once in terms of p. With [`super::hertz::Hertz`] the
//! compiled arithmetic is the Hertz expression as before: p is `(δ R_eff).sqrt()`, computed once
//! per contact.

use super::hertz::Hertz;
use super::hooke::Hooke;
use super::restitution_damping::Damping;
use super::{ContactParams, Geometry};
use serde::{Deserialize, Serialize};

/// Normal-law slot of the contact law.
pub trait NormalLaw: Copy + Default + Send + Sync {
    /// Name as the scene files and reports write it (`"hertz"`, `"hooke"`).
    const NAME: &'static str;
    /// The LIGGGHTS factor κ of the restitution damping: the damping coefficient is
    /// 2 κ |β(e)| √(S_n m_eff) with S_n = dF_el/dδ ([`super::restitution_damping`]):
    /// √(5/6) for Hertz (Tsuji et al. 1992), 1 for the linear spring.
    const RESTITUTION_SCALE: f64;
    /// The stiffness factor p(δ): √(R_eff δ) (m) for Hertz, 1 for Hooke.
    fn factor(delta: f64, r_eff: f64) -> f64;
    /// The linearised normal stiffness S_n = dF_el/dδ (N/m) from k_n and the factor p:
    /// 3/2 k_n p for Hertz, k_n for Hooke.
    fn stiffness(kn: f64, factor: f64) -> f64;
    /// Elastic energy stored in the normal spring at overlap δ (J).
    fn elastic_energy(kn: f64, r_eff: f64, delta: f64) -> f64;
}

/// The normal law a configuration selects (plain data; the step is compiled for it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NormalModel {
    /// Hertz, F_el = k_n √(R_eff δ) δ, k_n in Pa ([`super::hertz`]).
    #[default]
    Hertz,
    /// Hooke (linear spring), F_el = k_n δ, k_n in N/m ([`super::hooke`]).
    Hooke,
}

impl NormalModel {
    /// The name as written in scene files (`"hertz"`, `"hooke"`).
    pub fn name(self) -> &'static str {
        match self {
            NormalModel::Hertz => Hertz::NAME,
            NormalModel::Hooke => Hooke::NAME,
        }
    }

    /// The SI unit of k_n and k_t under this law: `"Pa"` (Hertz) or `"N/m"` (Hooke).
    pub fn stiffness_unit(self) -> &'static str {
        match self {
            NormalModel::Hertz => "Pa",
            NormalModel::Hooke => "N/m",
        }
    }

    /// The SI unit of the LAMMPS damping constants γ_n, γ_t under this law: `"1/(m s)"` (Hertz)
    /// or `"1/s"` (Hooke).
    pub fn gamma_unit(self) -> &'static str {
        match self {
            NormalModel::Hertz => "1/(m s)",
            NormalModel::Hooke => "1/s",
        }
    }

    /// The stiffness factor p(δ) of the law ([`NormalLaw::factor`]).
    pub fn factor(self, delta: f64, r_eff: f64) -> f64 {
        match self {
            NormalModel::Hertz => Hertz::factor(delta, r_eff),
            NormalModel::Hooke => Hooke::factor(delta, r_eff),
        }
    }

    /// Elastic energy of the normal spring at overlap δ (J; [`NormalLaw::elastic_energy`]).
    pub fn elastic_energy(self, kn: f64, r_eff: f64, delta: f64) -> f64 {
        match self {
            NormalModel::Hertz => Hertz::elastic_energy(kn, r_eff, delta),
            NormalModel::Hooke => Hooke::elastic_energy(kn, r_eff, delta),
        }
    }
}

/// Normal force of one contact, split into its parts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalForce {
    /// The law's stiffness factor p (√(δ R_eff) for Hertz, 1 for Hooke), which also scales the
    /// tangential force.
    pub polyhertz: f64,
    /// Elastic part p k_n δ (N, ≥ 0).
    pub elastic: f64,
    /// Damping part (N): −p m_eff γ_n v_n with LAMMPS γ damping, the damping slot's force in
    /// general.
    pub damping: f64,
    /// elastic + damping, clipped at 0 under `limit_damping` (N, positive = repulsive).
    pub total: f64,
}

/// The normal force of a contact under law `N` with the damping of slot `dm`: p k_n δ plus the
/// damping, clipped at 0 under `limit_damping` (LAMMPS `pair_gran_hertz_history.cpp` /
/// `pair_gran_hooke_history.cpp`, 2021).
#[inline(always)]
pub fn normal_force<const D: usize, N: NormalLaw, Dm: Damping>(
    p: &ContactParams,
    dm: &Dm,
    g: &Geometry<D>,
) -> NormalForce {
    let polyhertz = N::factor(g.delta, g.r_eff);
    let elastic = polyhertz * p.kn * g.delta;
    let mut damping = dm.normal::<D, N>(p, g, polyhertz);
    let mut total = elastic + damping;
    if p.limit_damping && total < 0.0 {
        total = 0.0;
        damping = -elastic;
    }
    NormalForce {
        polyhertz,
        elastic,
        damping,
        total,
    }
}
