//! The energy budget of a run (SPEC §2).
//!
//! mechanical = kinetic (translational + rotational) + gravitational + Hertz elastic
//! ((2/5) k_n √R_eff δ^{5/2} per contact, walls included). What leaves it is integrated every
//! step from the powers of the forces, evaluated with the half-step velocities of velocity Verlet:
//! - normal damping: m_eff γ_n √(δR_eff) v_n²
//! - tangential: −F_t·v_tr, which fills the tangential spring (½ k_t √(δR_eff) |s|², reported)
//!   and is otherwise dissipated by tangential damping and sliding friction
//! - Stokes drag: −F_drag·v
//! - cohesion (SJKR, conservative in r): c A v_n
//! - rolling resistance (EPSD2, CDT): M·ω_r per contact (torque −M on i, +M on j), booked from
//!   the particles as −T_roll·ω at the full-step ω; for EPSD2 it includes the energy held in the
//!   rolling spring, which is not tracked as a potential
//! - moving walls put energy in: F·v_wall; a removed wall takes its contacts' elastic energy.
//!
//! residual = mechanical(t) − mechanical(0) + Σ work out − work in: it closes to the time
//! discretisation error (O(dt²)), which is what the budget is for.
//!
//! Booking the works costs 10–20 % of a step (the pair kernel keeps three more vectors
//! per contact, the particle kernel sums them and takes five dot products). A run that does
//! not need the check turns it off (`SimConfig::energy_budget = false`, scene key
//! `[run] energy_budget`): the trajectory is bit-identical, and the budget then says it was
//! not tracked (`EnergyBudget::tracked`, NaN residual) rather than report a false zero.

use serde::{Deserialize, Serialize};

/// Time-integrated work of the non-conservative (or not-tracked-as-potential) forces (J).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Work {
    /// Dissipated by normal viscoelastic damping.
    pub normal_damping: f64,
    /// Taken by tangential forces (spring + damping + friction).
    pub tangential: f64,
    /// Dissipated by Stokes drag.
    pub drag: f64,
    /// Taken by cohesion.
    pub cohesion: f64,
    /// Put in by moving walls.
    pub wall_input: f64,
    /// Elastic energy of the contacts of walls that were removed.
    pub wall_removal: f64,
    /// Taken by rolling-resistance torques (0 without a rolling model).
    #[serde(default)]
    pub rolling: f64,
}

/// A snapshot of the energy budget (J).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnergyBudget {
    /// Whether the works were booked (`SimConfig::energy_budget`). When not, `work` is all
    /// zero and `dissipated_tangential` and `residual` are NaN; the energies of the state
    /// (kinetic, gravitational, elastic, mechanical) are still exact.
    #[serde(default = "tracked_default")]
    pub tracked: bool,
    /// Translational kinetic energy Σ ½ m v².
    pub kinetic_translational: f64,
    /// Rotational kinetic energy Σ ½ (2/5 m R²) ω².
    pub kinetic_rotational: f64,
    /// Gravitational potential energy Σ −m g·x (zero at the origin).
    pub gravitational: f64,
    /// Hertz elastic energy of all contacts (pairs and walls).
    pub elastic_normal: f64,
    /// Energy in the tangential springs, ½ k_t √(δR_eff) |s|² (part of `work.tangential`).
    pub elastic_tangential: f64,
    /// Dissipated by tangential damping and friction: work.tangential − Δ elastic_tangential.
    #[serde(with = "nan_as_null")]
    pub dissipated_tangential: f64,
    /// The integrated works.
    pub work: Work,
    /// Mechanical energy at t = 0.
    pub initial_mechanical: f64,
    /// kinetic + gravitational + elastic_normal.
    pub mechanical: f64,
    /// mechanical − initial + work out − work in (0 for a perfect integrator).
    #[serde(with = "nan_as_null")]
    pub residual: f64,
}

/// A value that is NaN when not tracked, written as JSON `null` (JSON has no NaN) and read
/// back as NaN, so that checkpoints and caches of an untracked budget load again.
pub mod nan_as_null {
    use serde::{Deserialize, Deserializer, Serializer};

    /// `null` for NaN, else the number.
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_nan() {
            s.serialize_none()
        } else {
            s.serialize_f64(*v)
        }
    }

    /// NaN for `null`, else the number.
    pub fn deserialize<'de, De: Deserializer<'de>>(d: De) -> Result<f64, De::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

fn tracked_default() -> bool {
    true
}

impl Default for EnergyBudget {
    fn default() -> Self {
        Self {
            tracked: true,
            kinetic_translational: 0.0,
            kinetic_rotational: 0.0,
            gravitational: 0.0,
            elastic_normal: 0.0,
            elastic_tangential: 0.0,
            dissipated_tangential: 0.0,
            work: Work::default(),
            initial_mechanical: 0.0,
            mechanical: 0.0,
            residual: 0.0,
        }
    }
}
