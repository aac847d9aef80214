//! Time-step bounds (SPEC §2).
//!
//! - Rayleigh time t_R = π R √(ρ/G)/(0.1631 ν + 0.8766) (Li et al., Powder Technol. 2005; the
//!   usual DEM bound), with the shear modulus read from the LAMMPS Hertz constant: k_n = 4/3 E*
//!   (F = k_n √R_eff δ^{3/2} against Hertz's 4/3 E* √R_eff δ^{3/2}), E* = E/(2(1 − ν²)) for equal
//!   materials, so G = E/(2(1 + ν)) = (1 − ν) E*.
//! - Hertz contact time t_c = 2.868 (m_eff²/(R_eff E*² v))^{1/5} (Johnson, Contact Mechanics
//!   1985, §11.4), for the pair of smallest spheres at the reference speed v_ref.
//! - The hard limit: velocity Verlet is stable for a contact linearised about its largest
//!   overlap δ_max = (15 m_eff v²/(16 E* √R_eff))^{2/5} (reached at v_ref), with stiffness
//!   s = dF/dδ = 3/2 k_n √(R_eff δ_max), ω² = s/m_eff, and damping coefficient c (N·s/m), i.e. the
//!   damping rate a = c/m_eff and the damping ratio ζ = a/(2ω), as long as
//!
//!   **ω dt ≤ 2 (√(1 + ζ²) − ζ)**, i.e. dt ≤ dt_limit = 4/(√(a² + 4ω²) + a)   (= 2/ω for ζ = 0).
//!
//!   Source: the critical step of the central-difference (leapfrog/velocity-Verlet) method with
//!   viscous damping, Belytschko, Liu & Moran, *Nonlinear Finite Elements for Continua and
//!   Structures* (Wiley 2000), §6.2, Δt_crit = (2/ω_max)(√(1 + ξ²) − ξ). Derivation for our
//!   step (LAMMPS `fix nve/sphere`: the force of step n is evaluated with the half-step velocity
//!   v_{n−1/2}, so the damping lags half a step): with h = dt, the map of (x_n, v_{n−1/2}) is
//!   v_{n+1/2} = (1 − a h) v_{n−1/2} − ω² h x_n, x_{n+1} = x_n + h v_{n+1/2}, whose matrix has
//!   trace T = 2 − ω²h² − a h and determinant D = 1 − a h. Both eigenvalues lie in the unit
//!   disc iff |D| ≤ 1 and |T| ≤ 1 + D (Jury), i.e. a h ≤ 2 and ω²h² + 2 a h ≤ 4; the second
//!   is the bound above and implies the first. Damping therefore *lowers* the limit: a
//!   critically damped contact (ζ = 1) is stable only up to ω dt = 2(√2 − 1) = 0.83, and an
//!   over-damped one (ζ ≫ 1) up to dt ≈ 1/(ζ ω) = 2/a — the "dt γ_n √(R δ) small" condition.
//!   The damping coefficient of each damping form:
//!   - LAMMPS γ_n (1/(m·s)): c = m_eff γ_n √(R_eff δ), so a = γ_n √(R_eff δ) and
//!     ζ = γ_n √(R_eff δ)/(2ω) ∝ δ^{1/4};
//!   - restitution e ([`crate::contact::restitution_damping`]): c = 2√(5/6)|β| √(s m_eff), so
//!     ζ = √(5/6)|β(e)|, independent of δ (e = 0.5: ζ = 0.197, the limit drops by 18 %).
//!
//!   The limit is evaluated for the pair of smallest spheres (m_eff = m/2, R_eff = R/2) and for
//!   one of them against a wall (m_eff = m, R_eff = R), both at v_ref, and the smaller is taken:
//!   undamped, the pair is always the stiffer (ω_pair/ω_wall = 2^{1/5}), but a wall contact has
//!   the larger damping rate a under γ_n damping and can bind when ζ is large. Both a and ω grow
//!   with δ and dt_limit decreases in both, so the bound at δ_max is the tightest one along a
//!   collision at v_ref. Not included: the tangential spring (ω_t² = 7/2 k_t √(R_eff δ)/m_eff,
//!   below the normal ω² for k_t < 3/7 k_n, true of the paper's k_t = 2/7 k_n), and the higher
//!   modes of a many-contact packing (a chain's highest mode is √2 above one contact's).
//! - `auto` = min(0.2 min(t_R, t_c(v_ref)), ½ dt_limit), v_ref = max(√(2 g H), the scene's
//!   v_max). Undamped, 0.2 t_c is ≈ 0.40 of 2/ω (t_c ω = 4.03 for Hertz), so the second term
//!   binds only when the damping lowers the limit by more than ~20 % (ζ > 0.22, e.g. a
//!   restitution e < 0.46; less often when t_R < t_c), and `auto` is then half the damped limit.
//! - Above the limit: an error; between `auto` and the limit: a warning.
//!
//! **Hooke law** ([`crate::contact::hooke`], F = k_n δ, k_n in N/m; [`bounds_hooke`]): the
//! contact is a linear oscillator, ω = √(k_n/m_eff) whatever the overlap, damping rate a = γ_n
//! (LAMMPS γ_n in 1/s: c = m_eff γ_n) or a = 2|β(e)| ω (restitution, ζ = |β(e)|), contact time
//! t_c = π/√(ω² − a²/4) (π/ω when over-damped, a bound the step still has to resolve), largest
//! overlap at v_ref δ_max = v_ref/ω (undamped, an upper bound). The Verlet limit is the same
//! damped bound 4/(√(a² + 4ω²) + a), for the pair (m_eff = m/2) and the wall contact (m_eff =
//! m, ω lower by √2; the same a under γ_n, a ∝ ω under restitution), the smaller taken — which
//! for a linear spring is always the pair, the bound decreasing in ω at fixed a. A linear spring has no
//! elastic modulus, so the Rayleigh time does not apply (`t_rayleigh` = ∞) and
//! `auto` = min(0.2 t_c, ½ dt_limit); undamped t_c ω = π, so 0.2 t_c = 0.31 × 2/ω. The paper's
//! Figure 3 dt = 1e-4 s at d = 0.05 m, k_n = 1·10⁶ N/m is t_c/8 (accepted, no warning).

use crate::contact::hooke;
use crate::contact::normal::NormalModel;
use crate::contact::restitution_damping::{beta, DampingModel};
use crate::contact::ContactParams;
use crate::particles::sphere_mass;
use crate::DemError;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// √(5/6), the factor of the LIGGGHTS Hertz damping (see the restitution damping module).
const SQRT_FIVE_SIXTHS: f64 = 0.912_870_929_175_276_9;

/// The normal damping of a contact, as far as the time-step bounds need it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum NormalDamping {
    /// No damping (ζ = 0).
    #[default]
    None,
    /// LAMMPS viscoelastic damping, c = m_eff γ_n √(R_eff δ) (γ_n in 1/(m·s)).
    Gamma {
        /// γ_n (1/(m·s)).
        gamma_n: f64,
    },
    /// Damping given by a coefficient of restitution e in (0, 1]: ζ = √(5/6) |β(e)|.
    Restitution {
        /// e (dimensionless).
        e: f64,
    },
}

impl NormalDamping {
    /// The damping of a configuration: its damping form with the contact's γ_n.
    pub fn of(contact: &ContactParams, model: DampingModel) -> Self {
        match model {
            DampingModel::LammpsGamma if contact.gamma_n > 0.0 => NormalDamping::Gamma {
                gamma_n: contact.gamma_n,
            },
            DampingModel::LammpsGamma => NormalDamping::None,
            DampingModel::Restitution { e } => NormalDamping::Restitution { e },
        }
    }

    /// Damping rate a = c/m_eff (1/s) of a Hooke contact of angular frequency `omega`:
    /// γ_n (LAMMPS γ_n in 1/s) or 2|β(e)| ω (restitution, linear-spring formula).
    pub fn rate_hooke(&self, omega: f64) -> f64 {
        match *self {
            NormalDamping::None => 0.0,
            NormalDamping::Gamma { gamma_n } => gamma_n,
            NormalDamping::Restitution { e } => 2.0 * beta(e).abs() * omega,
        }
    }

    /// Damping rate a = c/m_eff (1/s) of a contact with Hertz factor √(R_eff δ) `polyhertz`
    /// and angular frequency `omega`.
    pub fn rate(&self, polyhertz: f64, omega: f64) -> f64 {
        match *self {
            NormalDamping::None => 0.0,
            NormalDamping::Gamma { gamma_n } => gamma_n * polyhertz,
            NormalDamping::Restitution { e } => 2.0 * SQRT_FIVE_SIXTHS * beta(e).abs() * omega,
        }
    }
}

/// The velocity-Verlet stability limit of a damped linear oscillator of angular frequency
/// `omega` (1/s) and damping rate `a` = c/m (1/s): dt ≤ 4/(√(a² + 4ω²) + a), i.e.
/// ω dt ≤ 2(√(1 + ζ²) − ζ) with ζ = a/(2ω) (module doc; Belytschko, Liu & Moran 2000, §6.2).
pub fn verlet_limit(omega: f64, a: f64) -> f64 {
    if a == 0.0 {
        2.0 / omega
    } else {
        4.0 / ((a * a + 4.0 * omega * omega).sqrt() + a)
    }
}

/// Which contact sets the hard limit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LimitContact {
    /// Two of the smallest spheres (m_eff = m/2, R_eff = R/2).
    #[default]
    Pair,
    /// One of them against a wall (m_eff = m, R_eff = R).
    Wall,
}

/// Reads `null` (how JSON writes ∞) as ∞: the Hooke law has no Rayleigh time.
fn inf_if_null<'de, De: serde::Deserializer<'de>>(d: De) -> Result<f64, De::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
}

/// The bounds for a material and speed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TimeStepBounds {
    /// The normal law the bounds are for.
    #[serde(default)]
    pub law: NormalModel,
    /// Rayleigh time (s); ∞ for the Hooke law (no elastic modulus).
    #[serde(deserialize_with = "inf_if_null")]
    pub t_rayleigh: f64,
    /// Contact duration at v_ref (s): Hertz (Johnson), or the damped Hooke π/√(ω² − a²/4).
    pub t_contact: f64,
    /// min(0.2 × min(t_R, t_c), ½ dt_limit) (s).
    pub dt_auto: f64,
    /// Hard limit: the damped velocity-Verlet bound 4/(√(a² + 4ω²) + a) at δ_max (s).
    pub dt_limit: f64,
    /// The same without damping, 2/ω_max (s).
    #[serde(default)]
    pub dt_limit_undamped: f64,
    /// Damping ratio ζ = a/(2ω) of the contact that sets `dt_limit`.
    #[serde(default)]
    pub damping_ratio: f64,
    /// The contact that sets `dt_limit`.
    #[serde(default)]
    pub limit_contact: LimitContact,
    /// Largest overlap of a pair of the smallest spheres at v_ref (m).
    pub delta_ref: f64,
    /// Largest overlap of one of them against a wall at v_ref (m).
    #[serde(default)]
    pub delta_wall: f64,
    /// Smallest radius used (m).
    pub r_min: f64,
    /// Reference speed (m/s).
    pub v_ref: f64,
}

/// One contact at v_ref: (largest overlap, ω, damping rate a).
fn contact_at(kn: f64, m_eff: f64, r_eff: f64, v: f64, damping: NormalDamping) -> (f64, f64, f64) {
    let e_star = 0.75 * kn;
    let delta = (15.0 * m_eff * v * v / (16.0 * e_star * r_eff.sqrt())).powf(0.4);
    let polyhertz = (r_eff * delta).sqrt();
    let omega = (1.5 * kn * polyhertz / m_eff).sqrt();
    (delta, omega, damping.rate(polyhertz, omega))
}

/// Bounds for spheres of smallest radius `r_min` and density `density`, Hertz constant `kn`
/// (Pa), Poisson ratio `poisson`, relative approach speed `v_ref` (m/s), without contact
/// damping (see [`bounds_damped`]).
pub fn bounds(kn: f64, density: f64, poisson: f64, r_min: f64, v_ref: f64) -> TimeStepBounds {
    bounds_damped(kn, NormalDamping::None, density, poisson, r_min, v_ref)
}

/// The bounds of a configuration: [`bounds_damped`] (Hertz) or [`bounds_hooke`] (Hooke; the
/// Poisson ratio is not used) with the damping of `contact` and `model`.
pub fn bounds_for(
    contact: &ContactParams,
    model: DampingModel,
    law: NormalModel,
    density: f64,
    poisson: f64,
    r_min: f64,
    v_ref: f64,
) -> TimeStepBounds {
    let damping = NormalDamping::of(contact, model);
    match law {
        NormalModel::Hertz => bounds_damped(contact.kn, damping, density, poisson, r_min, v_ref),
        NormalModel::Hooke => bounds_hooke(contact.kn, damping, density, r_min, v_ref),
    }
}

/// Bounds for the Hooke law (module doc): spheres of smallest radius `r_min` and density
/// `density`, spring constant `kn` (N/m), normal damping `damping`, approach speed `v_ref`.
pub fn bounds_hooke(
    kn: f64,
    damping: NormalDamping,
    density: f64,
    r_min: f64,
    v_ref: f64,
) -> TimeStepBounds {
    let m = sphere_mass(r_min, density);
    let m_eff = 0.5 * m;
    let v = v_ref.max(1e-6);
    let omega = hooke::angular_frequency(kn, m_eff);
    let omega_w = hooke::angular_frequency(kn, m);
    let (a, a_w) = (damping.rate_hooke(omega), damping.rate_hooke(omega_w));
    let t_contact = hooke::contact_time(kn, m_eff, a).unwrap_or(PI / omega);
    let pair_limit = verlet_limit(omega, a);
    let wall_limit = verlet_limit(omega_w, a_w);
    let (dt_limit, limit_contact, zeta) = if wall_limit < pair_limit {
        (wall_limit, LimitContact::Wall, 0.5 * a_w / omega_w)
    } else {
        (pair_limit, LimitContact::Pair, 0.5 * a / omega)
    };
    TimeStepBounds {
        law: NormalModel::Hooke,
        t_rayleigh: f64::INFINITY,
        t_contact,
        dt_auto: (0.2 * t_contact).min(0.5 * dt_limit),
        dt_limit,
        dt_limit_undamped: 2.0 / omega,
        damping_ratio: zeta,
        limit_contact,
        delta_ref: v / omega,
        delta_wall: v / omega_w,
        r_min,
        v_ref: v,
    }
}

/// Bounds as [`bounds`], with the normal contact damping `damping` in the hard limit (module
/// doc).
pub fn bounds_damped(
    kn: f64,
    damping: NormalDamping,
    density: f64,
    poisson: f64,
    r_min: f64,
    v_ref: f64,
) -> TimeStepBounds {
    let e_star = 0.75 * kn;
    let g = (1.0 - poisson) * e_star;
    let t_rayleigh = PI * r_min * (density / g).sqrt() / (0.1631 * poisson + 0.8766);
    let m = sphere_mass(r_min, density);
    let m_eff = 0.5 * m;
    let r_eff = 0.5 * r_min;
    let v = v_ref.max(1e-6);
    let t_contact = 2.868 * (m_eff * m_eff / (r_eff * e_star * e_star * v)).powf(0.2);
    let (delta_ref, omega, a) = contact_at(kn, m_eff, r_eff, v, damping);
    let (delta_wall, omega_w, a_w) = contact_at(kn, m, r_min, v, damping);
    let pair_limit = verlet_limit(omega, a);
    let wall_limit = verlet_limit(omega_w, a_w);
    let (dt_limit, limit_contact, zeta) = if wall_limit < pair_limit {
        (wall_limit, LimitContact::Wall, 0.5 * a_w / omega_w)
    } else {
        (pair_limit, LimitContact::Pair, 0.5 * a / omega)
    };
    TimeStepBounds {
        law: NormalModel::Hertz,
        t_rayleigh,
        t_contact,
        dt_auto: (0.2 * t_rayleigh.min(t_contact)).min(0.5 * dt_limit),
        dt_limit,
        dt_limit_undamped: 2.0 / omega,
        damping_ratio: zeta,
        limit_contact,
        delta_ref,
        delta_wall,
        r_min,
        v_ref: v,
    }
}

impl TimeStepBounds {
    /// Checks a requested dt: `Ok(None)` fine, `Ok(Some(warning))` between auto and the hard
    /// limit, `Err` above the hard limit.
    pub fn check(&self, dt: f64) -> Result<Option<String>, DemError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(DemError::InvalidParameter {
                field: "dt".into(),
                value: dt,
                reason: "the time step must be a positive finite number or \"auto\"".into(),
            });
        }
        if dt > self.dt_limit {
            return Err(DemError::TimeStepTooLarge {
                dt,
                limit: self.dt_limit,
                suggest: floor_3_digits(self.dt_auto),
                detail: self.limit_detail(),
            });
        }
        if dt > self.dt_auto {
            let rule = if self.dt_auto < 0.2 * self.t_rayleigh.min(self.t_contact) {
                "½ × the damped hard limit"
            } else if self.law == NormalModel::Hooke {
                "0.2·t_c"
            } else {
                "0.2·min(t_R, t_c)"
            };
            if self.law == NormalModel::Hooke {
                return Ok(Some(format!(
                    "dt = {dt:.3e} s is above the recommended {rule} = {:.3e} s (Hooke contact \
                     time t_c = {:.3e} s) but below the hard limit {:.3e} s",
                    self.dt_auto, self.t_contact, self.dt_limit
                )));
            }
            return Ok(Some(format!(
                "dt = {dt:.3e} s is above the recommended {rule} = {:.3e} s \
                 (t_R = {:.3e} s, t_c = {:.3e} s) but below the hard limit {:.3e} s",
                self.dt_auto, self.t_rayleigh, self.t_contact, self.dt_limit
            )));
        }
        Ok(None)
    }

    /// How the hard limit was obtained, for messages.
    pub fn limit_detail(&self) -> String {
        let what = match self.limit_contact {
            LimitContact::Pair => format!("overlap {:.3e} m", self.delta_ref),
            LimitContact::Wall => format!("wall overlap {:.3e} m", self.delta_wall),
        };
        let mut s = match self.law {
            NormalModel::Hertz => format!(
                "Hertz stiffness at the {what} reached at v_ref = {:.3} m/s, R_min = {:.3e} m",
                self.v_ref, self.r_min
            ),
            NormalModel::Hooke => format!(
                "Hooke stiffness k_n of the {} of smallest spheres, R_min = {:.3e} m",
                match self.limit_contact {
                    LimitContact::Pair => "pair",
                    LimitContact::Wall => "wall contact",
                },
                self.r_min
            ),
        };
        if self.damping_ratio > 0.0 {
            s.push_str(&format!(
                "; contact damping ratio ζ = {:.3} lowers it from {:.3e} s (ω dt ≤ 2(√(1+ζ²) − ζ))",
                self.damping_ratio, self.dt_limit_undamped
            ));
        }
        s
    }

    /// The predicted largest overlap ratio δ_max/R at v_ref: the larger of a pair of the
    /// smallest spheres (δ/R_min) and one of them against a wall.
    pub fn predicted_overlap_ratio(&self) -> f64 {
        self.delta_ref.max(self.delta_wall) / self.r_min
    }

    /// A warning when the predicted δ_max/R exceeds `threshold` (e.g. 0.5: soft grains, where
    /// large overlaps are the physics of the contact law but Hertz is far outside its range).
    pub fn overlap_warning(&self, threshold: f64) -> Option<String> {
        let ratio = self.predicted_overlap_ratio();
        let law = match self.law {
            NormalModel::Hertz => "Hertz is a small-strain law",
            NormalModel::Hooke => "the linear spring stands for small overlaps",
        };
        (ratio > threshold).then(|| {
            format!(
                "the predicted largest overlap δ_max/R = {ratio:.2} at v_ref = {:.3} m/s exceeds \
                 {threshold}: contacts this soft overlap by a large part of a radius ({law}; \
                 grains may pass through each other); use a stiffer k_n if that is not the intent",
                self.v_ref
            )
        })
    }
}

/// `x` rounded down to 3 significant digits, so that a suggested dt copied from a message is
/// never above the bound it came from.
fn floor_3_digits(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return x;
    }
    let scale = 10f64.powi(x.log10().floor() as i32 - 2);
    (x / scale).floor() * scale
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_time_steps_are_accepted() {
        // Paper Table 1 (2D): d = 0.05 m, ρ = 2000, k_n = 1 MPa, dt = 1e-4 s, H = 10 m.
        let b = bounds(
            1.0e6,
            2000.0,
            0.3,
            0.025 * 0.9,
            (2.0f64 * 9.81 * 10.0).sqrt(),
        );
        assert!(b.check(1.0e-4).unwrap().is_none(), "{b:?}");
        // Paper Table 2 (3D): d = 2 mm, ρ = 2650, k_n = 10 MPa, dt = 1e-5 s, H = 0.1 m.
        let b = bounds(
            1.0e7,
            2650.0,
            0.3,
            1.0e-3 * 0.9,
            (2.0f64 * 9.81 * 0.1).sqrt(),
        );
        assert!(b.check(1.0e-5).unwrap().is_none(), "{b:?}");
        assert!(b.check(10.0 * b.dt_limit).is_err());
        let between = 0.5 * (b.dt_auto + b.dt_limit);
        assert!(b.check(between).unwrap().is_some());
    }
    /// Spectral radius of the step map of the damped oscillator (module doc): (x_n, v_{n−1/2})
    /// → (x_{n+1}, v_{n+1/2}) with trace T = 2 − ω²h² − a h and determinant D = 1 − a h.
    fn spectral_radius(omega: f64, a: f64, h: f64) -> f64 {
        let t = 2.0 - omega * omega * h * h - a * h;
        let d = 1.0 - a * h;
        let disc = t * t - 4.0 * d;
        if disc >= 0.0 {
            let r = disc.sqrt();
            (0.5 * (t + r)).abs().max((0.5 * (t - r)).abs())
        } else {
            d.abs().sqrt()
        }
    }

    #[test]
    fn damped_limit_is_the_stability_boundary_of_the_step_map() {
        // Reference: the eigenvalues of the half-step-damped velocity-Verlet map (module doc;
        // Belytschko, Liu & Moran 2000 §6.2: ω dt_crit = 2(√(1 + ζ²) − ζ)). Cost: nothing.
        let omega = 1.0;
        for zeta in [0.0, 0.05, 0.2, 1.0, 3.0, 30.0] {
            let a = 2.0 * zeta * omega;
            let h = verlet_limit(omega, a);
            let closed = 2.0 / omega * ((1.0 + zeta * zeta).sqrt() - zeta);
            assert!(
                (h - closed).abs() <= 1e-12 * closed,
                "ζ = {zeta}: {h} vs {closed}"
            );
            assert!(
                spectral_radius(omega, a, 0.999 * h) <= 1.0 + 1e-12,
                "ζ = {zeta}"
            );
            assert!(spectral_radius(omega, a, 1.001 * h) > 1.0, "ζ = {zeta}");
        }
        // ζ = 1 (critical): 2(√2 − 1) = 0.828/ω, 2.4 × below the undamped 2/ω.
        assert!((verlet_limit(1.0, 2.0) - 2.0 * (2f64.sqrt() - 1.0)).abs() < 1e-15);
    }

    #[test]
    fn undamped_bounds_are_unchanged_and_auto_has_room_below_half_the_limit() {
        // Without damping the hard limit is 2/ω of the pair (bit for bit the earlier formula)
        // and `auto` is 0.2 min(t_R, t_c): the ½ dt_limit cap cannot bind, since Hertz gives
        // t_c ω = 4.03 (< 5). The pair is 2^{1/5} stiffer than the wall contact at v_ref.
        // Cost: nothing.
        for (kn, rho, r, v) in [
            (1.0e6, 2000.0, 0.0225, 14.0),
            (1.0e7, 2650.0, 9e-4, 1.4),
            (5e10, 2500.0, 1e-3, 100.0),
        ] {
            let b = bounds(kn, rho, 0.3, r, v);
            let m_eff = 0.5 * sphere_mass(r, rho);
            let e_star = 0.75 * kn;
            let d = (15.0 * m_eff * v * v / (16.0 * e_star * (0.5 * r).sqrt())).powf(0.4);
            let omega = (1.5 * kn * (0.5 * r * d).sqrt() / m_eff).sqrt();
            assert_eq!(b.dt_limit, 2.0 / omega);
            assert_eq!(b.dt_limit, b.dt_limit_undamped);
            assert_eq!(b.damping_ratio, 0.0);
            assert_eq!(b.limit_contact, LimitContact::Pair);
            assert_eq!(b.dt_auto, 0.2 * b.t_rayleigh.min(b.t_contact));
            let tc_omega = b.t_contact * omega;
            assert!((4.0..4.1).contains(&tc_omega), "t_c ω = {tc_omega}");
            let (_, omega_w, _) = contact_at(kn, 2.0 * m_eff, r, v, NormalDamping::None);
            assert!((omega / omega_w - 0.2f64.exp2()).abs() < 1e-12);
        }
    }

    #[test]
    fn damping_lowers_the_hard_limit_and_auto() {
        // Restitution e: ζ = √(5/6)|β(e)| whatever δ (restitution_damping module); the limit is
        // (2/ω)(√(1 + ζ²) − ζ). e = 0.5: ζ = 0.1967, −18 %, `auto` unchanged (cap not reached);
        // e = 0.1: ζ = 0.53, −42 %, `auto` = ½ limit. LAMMPS γ_n: the wall contact binds when
        // strongly over-damped (its a = γ_n √(R δ) is larger). Cost: nothing.
        let (kn, rho, r, v) = (1.0e7, 2650.0, 1e-3, 1.0);
        let und = bounds(kn, rho, 0.3, r, v);
        let b = bounds_damped(kn, NormalDamping::Restitution { e: 0.5 }, rho, 0.3, r, v);
        let zeta = SQRT_FIVE_SIXTHS * beta(0.5).abs();
        assert!((b.damping_ratio - zeta).abs() < 1e-12 && (zeta - 0.1967).abs() < 1e-4);
        let factor = (1.0 + zeta * zeta).sqrt() - zeta;
        assert!((b.dt_limit / und.dt_limit - factor).abs() < 1e-12);
        assert_eq!(b.dt_auto, und.dt_auto);
        // At 300 m/s t_c < t_R, so `auto` is 0.2 t_c undamped, and the cap binds for e = 0.1.
        let fast = bounds(kn, rho, 0.3, r, 300.0);
        assert_eq!(fast.dt_auto, 0.2 * fast.t_contact);
        let b = bounds_damped(
            kn,
            NormalDamping::Restitution { e: 0.1 },
            rho,
            0.3,
            r,
            300.0,
        );
        assert!(b.dt_limit < 0.6 * fast.dt_limit);
        assert_eq!(b.dt_auto, 0.5 * b.dt_limit);
        assert!(b.dt_auto < fast.dt_auto);
        let b = bounds_damped(kn, NormalDamping::Restitution { e: 0.1 }, rho, 0.3, r, v);
        assert!(b.dt_limit < 0.6 * und.dt_limit);
        assert!(b.check(1.01 * b.dt_limit).is_err() && und.check(1.01 * b.dt_limit).is_ok());
        let msg = b.check(1.01 * b.dt_limit).unwrap_err().to_string();
        assert!(msg.contains("damping ratio ζ = 0.5"), "{msg}");
        // γ_n: ζ = 5 at the pair's δ_max.
        let (d, omega, _) = contact_at(
            kn,
            0.5 * sphere_mass(r, rho),
            0.5 * r,
            v,
            NormalDamping::None,
        );
        let gamma_n = 10.0 * omega / (0.5 * r * d).sqrt();
        let b = bounds_damped(kn, NormalDamping::Gamma { gamma_n }, rho, 0.3, r, v);
        assert_eq!(b.limit_contact, LimitContact::Wall);
        assert!(b.dt_limit < 0.2 * und.dt_limit, "{b:?}");
        let c = ContactParams {
            kn,
            gamma_n,
            ..Default::default()
        };
        assert_eq!(
            bounds_for(
                &c,
                DampingModel::LammpsGamma,
                NormalModel::Hertz,
                rho,
                0.3,
                r,
                v
            ),
            b
        );
    }

    #[test]
    fn hooke_bounds_are_the_linear_oscillator_and_accept_the_papers_dt() {
        // Reference: the linear oscillator (module doc): ω = √(k_n/m_eff), t_c = π/√(ω² − a²/4),
        // a = γ_n; limit 4/(√(a² + 4ω²) + a); the paper's Fig. 3 dt = 1e-4 s at d = 0.05 m with
        // k_n = 1e6 N/m is t_c/8 and must be accepted without a warning. Cost: nothing.
        let (kn, rho, r) = (1.0e6, 2000.0, 0.025 * 0.85);
        let v = (2.0f64 * 9.81 * 10.0).sqrt();
        let b = bounds_hooke(kn, NormalDamping::Gamma { gamma_n: 0.001 }, rho, r, v);
        let m_eff = 0.5 * sphere_mass(r, rho);
        let omega = (kn / m_eff).sqrt();
        assert_eq!(b.law, NormalModel::Hooke);
        assert!(b.t_rayleigh.is_infinite());
        assert!((b.t_contact * omega - PI).abs() < 1e-9, "{b:?}");
        assert!((b.dt_limit - verlet_limit(omega, 0.001)).abs() < 1e-18);
        assert_eq!(b.limit_contact, LimitContact::Pair);
        assert!((b.delta_ref - v / omega).abs() < 1e-15);
        assert_eq!(b.dt_auto, 0.2 * b.t_contact);
        assert!(b.check(1.0e-4).unwrap().is_none(), "{b:?}");
        let t_c_paper = PI * (0.5 * sphere_mass(0.025, rho) / kn).sqrt();
        assert!((t_c_paper / 1.0e-4 - 8.0).abs() < 0.1, "t_c = {t_c_paper}");
        // Strong γ_n damping (ζ = 5 at the pair): unlike Hertz, where the wall's larger a can
        // bind, the pair binds (same a, larger ω), and the limit is ≈ 2/a.
        let gamma_n = 10.0 * omega;
        let d = bounds_hooke(kn, NormalDamping::Gamma { gamma_n }, rho, r, v);
        assert_eq!(d.limit_contact, LimitContact::Pair);
        assert!(d.dt_limit < 0.2 * b.dt_limit && d.dt_limit > 1.9 / gamma_n);
        // Restitution: ζ = |β(e)|, independent of everything else.
        let e = bounds_hooke(kn, NormalDamping::Restitution { e: 0.5 }, rho, r, v);
        assert!((e.damping_ratio - beta(0.5).abs()).abs() < 1e-12);
        let msg = b.check(1.01 * b.dt_limit).unwrap_err().to_string();
        assert!(msg.contains("Hooke stiffness"), "{msg}");
        let c = ContactParams {
            kn,
            gamma_n: 0.001,
            ..Default::default()
        };
        let f = bounds_for(
            &c,
            DampingModel::LammpsGamma,
            NormalModel::Hooke,
            rho,
            0.3,
            r,
            v,
        );
        assert_eq!(f.law, NormalModel::Hooke);
        assert!((f.dt_limit / b.dt_limit - 1.0).abs() < 1e-14);
        assert!((f.t_contact / b.t_contact - 1.0).abs() < 1e-14);
    }
}
