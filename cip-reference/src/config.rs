//! The settings of a CIP run: one struct with public, documented fields, SI units, a `Default`
//! and serde (a scene's `[cip]` table maps onto it field by field).
//!
//! The defaults are the paper's 2D benchmark where it gives a value (domain 50 m × 20 m,
//! ρ = 2000 kg/m³, cohesion 800 Pa, φ_f = 0) and stated placeholders where it does not (η₀,
//! η_max, the grid spacing): a scene should set those.

use serde::{Deserialize, Serialize};

use crate::error::CipError;

/// Velocity condition on the walls of the box (all four, or the bottom and top ones when
/// [`CipConfig::periodic_x`] is set). The normal velocity is zero on every wall.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Boundary {
    /// Tangential velocity zero on the wall (ghost value = −interior value).
    #[default]
    NoSlip,
    /// Tangential stress zero on the wall (ghost value = +interior value).
    FreeSlip,
}

impl Boundary {
    /// Parity of the tangential velocity across the wall: −1 for no-slip, +1 for free-slip.
    pub fn parity(self) -> f64 {
        match self {
            Boundary::NoSlip => -1.0,
            Boundary::FreeSlip => 1.0,
        }
    }
}

/// Settings of a CIP run (SI units throughout).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CipConfig {
    /// Domain width (m); must be a whole number of cells `dx`.
    pub lx: f64,
    /// Domain height (m); must be a whole number of cells `dx`.
    pub ly: f64,
    /// Cell size (m), the same in x and y. Default 0.1 m (placeholder).
    pub dx: f64,
    /// Density of the material, φ = 1 (kg/m³).
    pub rho_material: f64,
    /// Density of the air, φ = 0 (kg/m³).
    pub rho_air: f64,
    /// Plastic (Bingham) viscosity η₀ of the material (Pa·s). Default 1 Pa·s (placeholder).
    pub eta0: f64,
    /// Viscosity of the air phase (Pa·s). Default 0.1 Pa·s, about 5000 × real air: the air
    /// is a numerical device of the one-fluid model, and this viscosity, still tiny against
    /// the soil's (η' ≥ η₀ + c/γ̇), damps the potential-flow jets of the nearly massless air
    /// round the block's corners, which otherwise set the time step. Measured on the
    /// 500 × 200 collapse to t = 1 s (defaults otherwise): real air, 1.8e-5 Pa·s, gives air
    /// speeds up to 40 m/s and 657 steps; 0.1 Pa·s gives 14 m/s (the material's front) and
    /// 323 steps; the front at 1 s differs by 0.03 m (20.79 vs 20.76 m, 0.3 % of its
    /// advance). Real air is allowed.
    pub eta_air: f64,
    /// Cap η_max on the apparent viscosity η' = η₀ + τ_y/γ̇ (Pa·s); the unyielded material is
    /// a fluid of this viscosity. Must be ≥ η₀. Default 1e5 Pa·s (placeholder).
    pub eta_max: f64,
    /// Cohesion c of the yield stress τ_y = c + p tan φ_f (Pa).
    pub cohesion: f64,
    /// Friction angle φ_f of the yield stress, in degrees (0 for the viscous benchmark).
    pub friction_angle_deg: f64,
    /// Body acceleration (m/s²), `[x, y]`; y is up.
    pub gravity: [f64; 2],
    /// Courant number of the advection, max(|u|, |v|) Δt / dx; in (0, 0.5].
    pub cfl: f64,
    /// Largest time step (s); also the step taken while the fluid is at rest.
    pub dt_max: f64,
    /// Wall condition for the tangential velocity.
    pub boundary: Boundary,
    /// Periodic in x instead of walls on the left and right (channel flows).
    pub periodic_x: bool,
    /// Advect φ with the exactly conservative CIP-CSL2 instead of the (non-conservative) CIP.
    pub conservative: bool,
    /// Quasi-monotone CIP: every advected value of u, v and (non-conservative) φ is clipped
    /// to the range of its four stencil nodes (Bermejo & Staniforth, Mon. Weather Rev. 120
    /// (1992) 2622). Without it the nearly inviscid air around a collapsing block develops
    /// grid-scale jets that grow until the run fails (measured: 500 × 200 collapse with real
    /// air and η₀ = 1 Pa·s, failed at t ≈ 0.52 s); the derivatives are left as CIP computes
    /// them. The clipping is not conservative: for φ use `conservative` when mass matters.
    /// With `conservative`, φ is instead advected with the bound-limited CIP-CSL2 profile (φ ∈ [0, 1])
    /// ([`crate::csl2`]), which stays exactly conservative (without the limiter a jet hitting
    /// a wall drove φ to −3·10³ … 10⁴: stability case 6).
    pub monotone: bool,
    /// Relative residual ‖r‖₂/‖b‖₂ at which the pressure PCG stops.
    pub pressure_tol: f64,
    /// Relative residual at which the viscous PCG stops (scale: ‖ρu/Δt‖ + ‖ρg‖).
    pub viscous_tol: f64,
    /// Iteration limit of each PCG solve; reaching it is an error.
    pub max_iter: usize,
}

impl Default for CipConfig {
    fn default() -> Self {
        Self {
            lx: 50.0,
            ly: 20.0,
            dx: 0.1,
            rho_material: 2000.0,
            rho_air: 1.2,
            eta0: 1.0,
            eta_air: 0.1,
            eta_max: 1e5,
            cohesion: 800.0,
            friction_angle_deg: 0.0,
            gravity: [0.0, -9.81],
            cfl: 0.3,
            dt_max: 5e-3,
            boundary: Boundary::NoSlip,
            periodic_x: false,
            conservative: false,
            monotone: true,
            pressure_tol: 1e-9,
            viscous_tol: 1e-9,
            max_iter: 5000,
        }
    }
}

fn bad(field: &'static str, value: f64, reason: &str) -> CipError {
    CipError::InvalidConfig {
        field,
        value,
        reason: reason.to_string(),
    }
}

fn positive(field: &'static str, value: f64) -> Result<(), CipError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(bad(field, value, "must be finite and > 0"))
    }
}

fn non_negative(field: &'static str, value: f64) -> Result<(), CipError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(bad(field, value, "must be finite and ≥ 0"))
    }
}

fn cells(field: &'static str, length: f64, dx: f64) -> Result<usize, CipError> {
    positive(field, length)?;
    let n = (length / dx).round();
    if n < 2.0 || (n * dx - length).abs() > 1e-9 * length {
        return Err(bad(
            field,
            length,
            &format!("must be a whole number (≥ 2) of cells of dx = {dx}"),
        ));
    }
    Ok(n as usize)
}

impl CipConfig {
    /// Checks every field and returns the number of cells `(nx, ny)`.
    ///
    /// # Errors
    ///
    /// [`CipError::InvalidConfig`] naming the first field out of range: a zero or negative
    /// spacing, length or density, a domain that is not a whole number of cells, η_max < η₀,
    /// a CFL outside (0, 0.5], a friction angle outside [0°, 90°), non-finite values.
    pub fn validate(&self) -> Result<(usize, usize), CipError> {
        positive("dx", self.dx)?;
        let nx = cells("lx", self.lx, self.dx)?;
        let ny = cells("ly", self.ly, self.dx)?;
        positive("rho_material", self.rho_material)?;
        positive("rho_air", self.rho_air)?;
        non_negative("eta0", self.eta0)?;
        positive("eta_air", self.eta_air)?;
        positive("eta_max", self.eta_max)?;
        if self.eta_max < self.eta0 {
            return Err(bad(
                "eta_max",
                self.eta_max,
                &format!("must be ≥ eta0 = {}", self.eta0),
            ));
        }
        non_negative("cohesion", self.cohesion)?;
        if !(self.friction_angle_deg.is_finite() && (0.0..90.0).contains(&self.friction_angle_deg))
        {
            return Err(bad(
                "friction_angle_deg",
                self.friction_angle_deg,
                "must be in [0, 90) degrees",
            ));
        }
        for (k, &g) in self.gravity.iter().enumerate() {
            if !g.is_finite() {
                return Err(bad(
                    if k == 0 { "gravity[0]" } else { "gravity[1]" },
                    g,
                    "must be finite",
                ));
            }
        }
        if !(self.cfl.is_finite() && self.cfl > 0.0 && self.cfl <= 0.5) {
            return Err(bad("cfl", self.cfl, "must be in (0, 0.5]"));
        }
        positive("dt_max", self.dt_max)?;
        if !(self.pressure_tol.is_finite() && self.pressure_tol > 0.0 && self.pressure_tol < 1.0) {
            return Err(bad("pressure_tol", self.pressure_tol, "must be in (0, 1)"));
        }
        if !(self.viscous_tol.is_finite() && self.viscous_tol > 0.0 && self.viscous_tol < 1.0) {
            return Err(bad("viscous_tol", self.viscous_tol, "must be in (0, 1)"));
        }
        if self.max_iter == 0 {
            return Err(bad("max_iter", 0.0, "must be ≥ 1"));
        }
        Ok((nx, ny))
    }

    /// tan φ_f.
    pub fn tan_friction(&self) -> f64 {
        self.friction_angle_deg.to_radians().tan()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid_and_gives_the_benchmark_grid() {
        // Cost: nothing. Reference: SPEC §2 domain 50 m × 20 m at the default 0.1 m.
        assert_eq!(CipConfig::default().validate().unwrap(), (500, 200));
    }

    #[test]
    fn bad_settings_name_their_field() {
        // Cost: nothing. Reference: the error contract of `validate`.
        type Edit = Box<dyn Fn(&mut CipConfig)>;
        let cases: Vec<(&str, Edit)> = vec![
            ("dx", Box::new(|c| c.dx = 0.0)),
            ("dx", Box::new(|c| c.dx = -0.1)),
            ("lx", Box::new(|c| c.lx = 50.05)),
            ("ly", Box::new(|c| c.ly = f64::NAN)),
            ("eta_max", Box::new(|c| c.eta_max = 0.5 * c.eta0)),
            ("rho_air", Box::new(|c| c.rho_air = 0.0)),
            ("cfl", Box::new(|c| c.cfl = 0.8)),
            (
                "friction_angle_deg",
                Box::new(|c| c.friction_angle_deg = 90.0),
            ),
            ("gravity[1]", Box::new(|c| c.gravity[1] = f64::INFINITY)),
            ("max_iter", Box::new(|c| c.max_iter = 0)),
        ];
        for (field, edit) in cases {
            let mut c = CipConfig::default();
            edit(&mut c);
            match c.validate() {
                Err(CipError::InvalidConfig { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{field}: expected InvalidConfig, got {other:?}"),
            }
        }
    }
}
