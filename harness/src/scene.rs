//! Scene files: one TOML file per scene under `data/scenes/` (documented key by key in
//! `docs/scenes.md`).
//!
//! Parsing is strict: unknown keys, missing fields, wrong units, non-finite numbers and values
//! of the wrong sign are refused by serde while parsing, so the message carries the file, line
//! and field (see [`crate::units`]). Checks that need several fields (a vector of the wrong
//! length, a cylinder in 2D, a time step above the stability limit) are done when the scene is
//! built, and report the line of the offending field too.

use crate::units::{
    article, Acceleration, DampingCoeff, Density, Dimensionless, DynViscosity, EitherUnit, Length,
    NonNegative, Positive, Pressure, Quantity, Rate, Stiffness, Time, Velocity,
};
use dem_core::contact::normal::NormalModel;
use dem_core::contact::restitution_damping::DampingModel;
use dem_core::contact::rolling::RollingModel;
use dem_core::contact::ContactParams;
use dem_core::effects::gravity::Gravity;
use dem_core::effects::sjkr_cohesion::Sjkr;
use dem_core::effects::stokes_drag::StokesDrag;
use dem_core::packing::{self, Arrangement, AtRest, Fill, Region};
use dem_core::timestep::{self, TimeStepBounds};
use dem_core::walls::{Curvature, Lift, Wall, WallShape};
use dem_core::{Particles, SimConfig, Vect};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use toml::Spanned;

/// A scene error that names the file, the line and the field.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("cannot read scene file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// TOML syntax, unknown key, missing field, wrong unit, bad value.
    #[error("scene file {path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// toml's message: line, column, the offending line, the reason.
        message: String,
    },
    /// A value that parsed but does not fit the rest of the scene.
    #[error("scene file {path}, line {line}: field `{field}`: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// Dotted field name.
        field: String,
        /// What is wrong and how to fix it.
        message: String,
    },
}

/// The predicted δ_max/R above which a scene gets a warning (soft grains: large overlaps).
pub const OVERLAP_WARNING: f64 = 0.5;

/// A time step: a value, or `"auto"` (0.2 · min(t_Rayleigh, t_Hertz), SPEC §2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum DtSpec {
    /// Chosen from the material and the reference speed.
    Auto,
    /// Given (s).
    Value(f64),
}

impl<'de> Deserialize<'de> for DtSpec {
    fn deserialize<De: serde::Deserializer<'de>>(d: De) -> Result<Self, De::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            S(String),
            F(f64),
            I(i64),
        }
        let bad = |e: String| serde::de::Error::custom(e);
        match Raw::deserialize(d)? {
            Raw::S(s) if s.trim() == "auto" => Ok(DtSpec::Auto),
            Raw::S(s) => s
                .parse::<Positive<Time>>()
                .map(|t| DtSpec::Value(t.si()))
                .map_err(|e| bad(format!("{e}; or write dt = \"auto\""))),
            Raw::F(v) => Positive::new(Time(v))
                .map(|t| DtSpec::Value(t.si()))
                .map_err(|e| bad(e.to_string())),
            Raw::I(v) => Positive::new(Time(v as f64))
                .map(|t| DtSpec::Value(t.si()))
                .map_err(|e| bad(e.to_string())),
        }
    }
}

/// A whole scene.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Short name (used for the default output folder).
    pub name: String,
    /// What the scene is for.
    #[serde(default)]
    pub description: String,
    /// 2 or 3.
    pub dimension: Spanned<u8>,
    /// The region of interest: outputs and the count of particles that left it.
    pub domain: Domain,
    /// The grain material and its contact law.
    pub material: Material,
    /// Particle regions, generated in order.
    pub particles: Spanned<Vec<Spanned<ParticleSpec>>>,
    /// Walls.
    #[serde(default)]
    pub walls: Vec<WallSpec>,
    /// Optional effects; what is not named is not computed.
    #[serde(default)]
    pub effects: Effects,
    /// Settling before t = 0, behind the walls that are removed at t ≤ 0.
    #[serde(default)]
    pub settle: Option<Spanned<Settle>>,
    /// Duration and numerics.
    pub run: Run,
    /// Outputs.
    #[serde(default)]
    pub output: Output,
}

/// Axis-aligned bounds of the region of interest.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// Lower corner (m).
    pub lo: Spanned<Vec<Length>>,
    /// Upper corner (m).
    pub hi: Spanned<Vec<Length>>,
}

fn default_poisson() -> Spanned<Dimensionless> {
    Spanned::new(0..0, Dimensionless(0.3))
}

/// A contact stiffness k_n, k_t: a pressure (Pa) under the Hertz law, a stiffness (N/m) under
/// the Hooke law (`material.normal`); a plain number is SI of whichever applies.
pub type ContactStiffness = EitherUnit<Pressure, Stiffness, true>;

/// A LAMMPS damping constant γ_n, γ_t: 1/(m·s) under the Hertz law, 1/s under the Hooke law.
pub type ContactGamma = EitherUnit<DampingCoeff, Rate, false>;

/// `[material] normal`: the normal contact law.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum NormalKind {
    /// Hertz, F = k_n √(R_eff δ) δ, k_n in Pa (LAMMPS `gran/hertz/history`; the default).
    Hertz,
    /// Hooke (linear spring), F = k_n δ, k_n in N/m (LAMMPS `gran/hooke/history`).
    Hooke,
}

impl NormalKind {
    /// The dem-core model.
    pub fn model(self) -> NormalModel {
        match self {
            NormalKind::Hertz => NormalModel::Hertz,
            NormalKind::Hooke => NormalModel::Hooke,
        }
    }
}

/// Grain material and contact law (LAMMPS `gran/hertz/history` or `gran/hooke/history`
/// parameters).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Grain density (kg/m³).
    pub density: Positive<Density>,
    /// Normal contact law: `"hertz"` (default) or `"hooke"`; sets the units of k_n, k_t, γ_n, γ_t.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal: Option<Spanned<NormalKind>>,
    /// Normal elastic constant k_n (Pa, LAMMPS Hertz units; N/m under `normal = "hooke"`).
    pub kn: Spanned<ContactStiffness>,
    /// Tangential elastic constant k_t (Pa; N/m under `normal = "hooke"`).
    pub kt: Spanned<ContactStiffness>,
    /// Normal damping γ_n (1/(m·s); 1/s under `normal = "hooke"`); required unless
    /// `restitution` is given (then default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma_n: Option<Spanned<ContactGamma>>,
    /// Tangential damping γ_t (1/(m·s); 1/s under `normal = "hooke"`); required unless
    /// `restitution` is given (then default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma_t: Option<Spanned<ContactGamma>>,
    /// Damping as a coefficient of restitution e in (0, 1] (LIGGGHTS Hertz damping), instead of
    /// non-zero γ_n, γ_t.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restitution: Option<Spanned<Positive<Dimensionless>>>,
    /// Rolling resistance: `{ model = "epsd2" | "cdt", mu_r = 0.1 }`; none if left out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rolling: Option<RollingSpec>,
    /// Coulomb friction μ between grains.
    pub friction: NonNegative<Dimensionless>,
    /// Poisson ratio, used only for the Rayleigh time-step bound.
    #[serde(default = "default_poisson")]
    pub poisson: Spanned<Dimensionless>,
    /// Clip attractive damping forces (LAMMPS `limit_damping`).
    #[serde(default)]
    pub limit_damping: bool,
}

/// Which rolling-resistance model (LIGGGHTS `rolling_friction`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RollingKind {
    /// Elastic–plastic spring (EPSD2): rests without chatter.
    Epsd2,
    /// Constant directional torque (CDT): no history, chatters at rest.
    Cdt,
}

/// `[material] rolling = { model, mu_r }`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RollingSpec {
    /// `epsd2` or `cdt`.
    pub model: RollingKind,
    /// Rolling friction coefficient μ_r (dimensionless, ≥ 0).
    pub mu_r: NonNegative<Dimensionless>,
}

/// Box region.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// Lower corner (m).
    pub lo: Spanned<Vec<Length>>,
    /// Upper corner (m).
    pub hi: Spanned<Vec<Length>>,
}

/// Vertical cylinder (3D).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderSpec {
    /// Axis (x, y) (m).
    pub center: Spanned<Vec<Length>>,
    /// Inner radius (m).
    pub radius: Positive<Length>,
    /// Bottom (m).
    pub z_lo: Length,
    /// Top (m).
    pub z_hi: Length,
    /// Curved-wall radius convention: `lammps` (default, r_wall = −2 R_c) or `exact`.
    #[serde(default)]
    pub curvature: Curvature,
}

/// Vertical cylinder region (3D).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RegionCylinderSpec {
    /// Axis (x, y) (m).
    pub center: Spanned<Vec<Length>>,
    /// Radius (m).
    pub radius: Positive<Length>,
    /// Bottom (m).
    pub z_lo: Length,
    /// Top (m).
    pub z_hi: Length,
}

fn default_arrangement() -> Arrangement {
    Arrangement::Random
}

/// A region filled with spheres.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleSpec {
    /// Fill a box ...
    #[serde(default, rename = "box")]
    pub boxed: Option<BoxSpec>,
    /// ... or a cylinder.
    #[serde(default)]
    pub cylinder: Option<Spanned<RegionCylinderSpec>>,
    /// Mean diameter (m).
    pub diameter: Positive<Length>,
    /// Relative size spread (diameters uniform in d(1 ± spread/2)).
    #[serde(default)]
    pub spread: NonNegative<Dimensionless>,
    /// `random` (loose, default) or `lattice`.
    #[serde(default = "default_arrangement")]
    pub arrangement: Arrangement,
    /// Random seed.
    #[serde(default)]
    pub seed: u64,
    /// At most this many particles.
    #[serde(default)]
    pub count: Option<usize>,
    /// Initial velocity of the region's particles (m/s), default at rest. Twice the largest
    /// initial speed counts in the time-step bounds' reference speed (a rebounding grain meets
    /// an incoming one at up to 2|v|). Not with `[settle]` (settling starts at rest).
    #[serde(default)]
    pub velocity: Option<Spanned<Vec<Velocity>>>,
}

/// A wall: exactly one of `plane`, `box`, `cylinder`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    /// Name (reports, errors).
    pub name: Spanned<String>,
    /// A plane.
    #[serde(default)]
    pub plane: Option<PlaneSpec>,
    /// A box: one plane per side, normals inward.
    #[serde(default, rename = "box")]
    pub boxed: Option<WallBoxSpec>,
    /// A vertical tube (3D).
    #[serde(default)]
    pub cylinder: Option<Spanned<CylinderSpec>>,
    /// Wall friction (default: the material's).
    #[serde(default)]
    pub friction: Option<NonNegative<Dimensionless>>,
    /// Removal time (a gate; `0` removes it at the start, after settling).
    #[serde(default)]
    pub remove_at: Option<Time>,
    /// Lift: `{ speed = "0.1 m/s", start = 0 }`.
    #[serde(default)]
    pub lift: Option<LiftSpec>,
}

/// Plane wall.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneSpec {
    /// A point on the plane (m).
    pub point: Spanned<Vec<Length>>,
    /// Inward normal (normalised on reading).
    pub normal: Spanned<Vec<f64>>,
}

/// Box of walls.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WallBoxSpec {
    /// Lower corner (m).
    pub lo: Spanned<Vec<Length>>,
    /// Upper corner (m).
    pub hi: Spanned<Vec<Length>>,
    /// Leave out the top side (default true).
    #[serde(default = "yes")]
    pub open_top: bool,
}

fn yes() -> bool {
    true
}

/// Lift schedule.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LiftSpec {
    /// Speed (m/s, upwards).
    pub speed: Velocity,
    /// Start time (s).
    #[serde(default)]
    pub start: Time,
}

/// Optional effects.
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Effects {
    /// Gravity vector (m/s²).
    #[serde(default)]
    pub gravity: Option<Spanned<Vec<Acceleration>>>,
    /// Stokes drag.
    #[serde(default)]
    pub drag: Option<DragSpec>,
    /// SJKR cohesion energy density (Pa).
    #[serde(default)]
    pub cohesion: Option<NonNegative<Pressure>>,
}

/// Stokes drag parameters.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DragSpec {
    /// Fluid viscosity (Pa·s).
    pub viscosity: NonNegative<DynViscosity>,
    /// Fluid velocity (m/s), default zero.
    #[serde(default)]
    pub fluid_velocity: Option<Spanned<Vec<Velocity>>>,
}

fn default_threshold() -> Positive<Dimensionless> {
    Positive::new(Dimensionless(1.0e-6)).expect("positive")
}
fn default_hold() -> NonNegative<Time> {
    NonNegative::new(Time(0.05)).expect("non-negative")
}

/// Settling before the run.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Settle {
    /// Give up after this time (s).
    pub t_max: Positive<Time>,
    /// Extra Stokes drag while settling only (Pa·s): the paper's damping is too weak for a pile
    /// to come to rest (SPEC §2).
    #[serde(default)]
    pub drag: Option<NonNegative<DynViscosity>>,
    /// At-rest threshold on E_kin/(N m g d).
    #[serde(default = "default_threshold")]
    pub threshold: Positive<Dimensionless>,
    /// How long it must hold (s).
    #[serde(default = "default_hold")]
    pub hold: NonNegative<Time>,
    /// Reuse a cached settled packing with the same parameters.
    #[serde(default = "yes")]
    pub cache: bool,
    /// Normal contact damping γ_n while settling only (1/(m·s); 1/s under the Hooke law),
    /// instead of the material's.
    #[serde(default)]
    pub gamma_n: Option<Spanned<ContactGamma>>,
    /// Tangential contact damping γ_t while settling only (1/(m·s); 1/s under the Hooke law).
    #[serde(default)]
    pub gamma_t: Option<Spanned<ContactGamma>>,
    /// After settling, remove the spheres whose top (vertical + R) is above this level and
    /// settle again: a block of an exact height (e.g. the paper's 10 m) whatever the packing.
    #[serde(default)]
    pub trim_above: Option<Length>,
}

/// Duration and numerics.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Run {
    /// Simulated duration after t = 0 (s).
    pub duration: Positive<Time>,
    /// Time step: a value or "auto".
    pub dt: Spanned<DtSpec>,
    /// Neighbour skin (m), default 0.2 × mean diameter.
    #[serde(default)]
    pub skin: Option<Positive<Length>>,
    /// Largest expected speed (m/s) for the dt bound, beside √(2 g H).
    #[serde(default)]
    pub v_max: Option<NonNegative<Velocity>>,
    /// Stop early when at rest (SPEC §2 criterion).
    #[serde(default)]
    pub stop_at_rest: bool,
    /// Steps between non-finite checks.
    #[serde(default)]
    pub check_every: Option<u64>,
    /// Run a `dt` above the hard (Verlet) limit on purpose (a warning instead of the error):
    /// for stability tests; the run is expected to fail at a non-finite check.
    #[serde(default)]
    pub force_dt: bool,
    /// Book the energy budget's works every step (default true). `false` for throughput runs
    /// that do not need the check: the trajectory is bit-identical, the step 10–20 %
    /// cheaper, and the summary says the budget was not tracked.
    #[serde(default = "yes")]
    pub energy_budget: bool,
}

/// What to write.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Interval between frames and samples (s), default duration / 20.
    #[serde(default)]
    pub every: Option<Positive<Time>>,
    /// Write VTK frames.
    #[serde(default = "yes")]
    pub vtk: bool,
    /// Probes sampled at each output.
    #[serde(default)]
    pub probes: Vec<Probe>,
}

impl Default for Output {
    fn default() -> Self {
        Self {
            every: None,
            vtk: true,
            probes: Vec::new(),
        }
    }
}

/// Quantities sampled at each output time (besides the energy budget, always recorded).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Probe {
    /// Largest x + R (m).
    Front,
    /// Largest height (last coordinate) + R (m).
    Height,
    /// 3D: 2 × the 99th percentile of the horizontal distance from the domain's vertical axis (m).
    D99,
    /// Largest and mean overlap δ/R.
    Overlap,
    /// E_kin,trans/(N m g d), the at-rest measure.
    KineticRatio,
    /// Particles outside the domain.
    Escaped,
}

/// How to settle before t = 0.
#[derive(Clone, Copy, Debug)]
pub struct SettleSpec {
    /// The at-rest criterion.
    pub at_rest: AtRest,
    /// Extra Stokes drag while settling (Pa·s).
    pub drag: Option<f64>,
    /// Contact damping (γ_n, γ_t) while settling, where given.
    pub gamma_n: Option<f64>,
    /// See `gamma_n`.
    pub gamma_t: Option<f64>,
    /// Trim level (m).
    pub trim_above: Option<f64>,
}

/// A scene turned into dem-core inputs.
#[derive(Debug)]
pub struct Built<const D: usize> {
    /// Settings.
    pub config: SimConfig<D>,
    /// Particles at t = 0 (before settling).
    pub particles: Particles<D>,
    /// Walls.
    pub walls: Vec<Wall<D>>,
    /// The time-step bounds that were checked.
    pub bounds: TimeStepBounds,
    /// Warnings for the user (dt between auto and the hard limit, ...).
    pub warnings: Vec<String>,
    /// Number of output intervals and steps per interval.
    pub steps_per_output: u64,
    /// Total steps.
    pub total_steps: u64,
    /// Settling, if any.
    pub settle: Option<SettleSpec>,
    /// Gravity magnitude (m/s², 0 without gravity).
    pub g: f64,
}

impl Scene {
    /// Reads and parses a scene file.
    pub fn load(path: &Path) -> Result<(Scene, String), SceneError> {
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let scene = Self::parse(&text, path)?;
        Ok((scene, text))
    }

    /// Parses scene text (`path` only names it in errors).
    pub fn parse(text: &str, path: &Path) -> Result<Scene, SceneError> {
        toml::from_str(text).map_err(|e| SceneError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    }

    /// The dimension, checked.
    pub fn dim(&self, text: &str, path: &Path) -> Result<usize, SceneError> {
        match *self.dimension.get_ref() {
            2 => Ok(2),
            3 => Ok(3),
            d => Err(invalid(
                path,
                text,
                self.dimension.span(),
                "dimension",
                format!("must be 2 or 3, got {d}"),
            )),
        }
    }
}

/// The damping form of `[material]` and (γ_n, γ_t): LAMMPS γ's (both required), or a restitution
/// coefficient (γ's optional, default 0; a non-zero γ beside it is an error naming both fields).
fn material_damping(
    cx: &Ctx<'_>,
    m: &Material,
    law: NormalModel,
) -> Result<(DampingModel, f64, f64), SceneError> {
    let gammas = [("gamma_n", &m.gamma_n), ("gamma_t", &m.gamma_t)];
    match &m.restitution {
        Some(e) => {
            let ev = e.get_ref().si();
            if ev > 1.0 {
                return Err(cx.err(
                    e.span(),
                    "material.restitution",
                    format!("the coefficient of restitution must be in (0, 1] (1: no damping), got {ev}"),
                ));
            }
            for (name, g) in gammas {
                if let Some(g) = g {
                    if g.get_ref().si() != 0.0 {
                        return Err(cx.err(
                            g.span(),
                            &format!("material.{name}"),
                            format!(
                                "`material.{name}` = {} and `material.restitution` = {ev} are both set: \
                                 give the damping either as gamma_n, gamma_t or as a restitution \
                                 coefficient, not both (remove `{name}` or set it to 0)",
                                g.get_ref().si()
                            ),
                        ));
                    }
                }
            }
            Ok((DampingModel::Restitution { e: ev }, 0.0, 0.0))
        }
        None => {
            let mut v = [0.0; 2];
            for (k, (name, g)) in gammas.into_iter().enumerate() {
                match g {
                    Some(g) => v[k] = cx.law_value(g, &format!("material.{name}"), law)?,
                    None => {
                        let at = cx.text.find("[material]").unwrap_or(0);
                        return Err(cx.err(
                            at..at,
                            &format!("material.{name}"),
                            format!(
                                "missing field `{name}`: give the damping as gamma_n and gamma_t \
                                 ({}, LAMMPS units of the {} law), or as `restitution = e` with \
                                 0 < e ≤ 1",
                                law.gamma_unit(),
                                law.name()
                            ),
                        ));
                    }
                }
            }
            Ok((DampingModel::LammpsGamma, v[0], v[1]))
        }
    }
}

fn line_of(text: &str, span: std::ops::Range<usize>) -> usize {
    text[..span.start.min(text.len())].matches('\n').count() + 1
}

fn invalid(
    path: &Path,
    text: &str,
    span: std::ops::Range<usize>,
    field: &str,
    message: String,
) -> SceneError {
    SceneError::Invalid {
        path: path.to_path_buf(),
        line: line_of(text, span),
        field: field.to_string(),
        message,
    }
}

/// Builder context: the file and text for error lines.
struct Ctx<'a> {
    path: &'a Path,
    text: &'a str,
}

impl Ctx<'_> {
    fn err(&self, span: std::ops::Range<usize>, field: &str, msg: impl Into<String>) -> SceneError {
        invalid(self.path, self.text, span, field, msg.into())
    }

    /// The SI value of a contact constant whose unit depends on the normal law (k_n, k_t: Pa
    /// for Hertz, N/m for Hooke; γ: 1/(m·s) for Hertz, 1/s for Hooke): a unit of the other law's
    /// dimension is an error naming the field and both fixes.
    fn law_value<A: Quantity, B: Quantity, const P: bool>(
        &self,
        v: &Spanned<EitherUnit<A, B, P>>,
        field: &str,
        law: NormalModel,
    ) -> Result<f64, SceneError> {
        let q = v.get_ref();
        let (want, other) = match law {
            NormalModel::Hertz => ((A::NAME, A::SI_UNIT), (B::NAME, B::SI_UNIT)),
            NormalModel::Hooke => ((B::NAME, B::SI_UNIT), (A::NAME, A::SI_UNIT)),
        };
        match q.dimension() {
            Some(d) if d == other.0 => {
                let other_law = match law {
                    NormalModel::Hertz => NormalModel::Hooke,
                    NormalModel::Hooke => NormalModel::Hertz,
                };
                let default = if law == NormalModel::Hertz {
                    " (the default)"
                } else {
                    ""
                };
                Err(self.err(
                    v.span(),
                    field,
                    format!(
                        "`{field}` = {} is {} {} ({}), the unit of the {} law, but the normal law \
                         is `material.normal = \"{}\"`{default}, under which `{field}` is {} {} \
                         in {}: write it in {}, or set `material.normal = \"{}\"`",
                        q.text(),
                        article(other.0),
                        other.0,
                        other.1,
                        other_law.name(),
                        law.name(),
                        article(want.0),
                        want.0,
                        want.1,
                        want.1,
                        other_law.name()
                    ),
                ))
            }
            _ => Ok(q.si()),
        }
    }

    fn vect<const D: usize, Q: Quantity>(
        &self,
        v: &Spanned<Vec<Q>>,
        field: &str,
    ) -> Result<Vect<D>, SceneError> {
        let vals = v.get_ref();
        if vals.len() != D {
            return Err(self.err(
                v.span(),
                field,
                format!(
                    "needs {D} components for dimension = {D}, got {}",
                    vals.len()
                ),
            ));
        }
        Ok(Vect::<D>::from_fn(|k, _| vals[k].si()))
    }

    fn xy(&self, v: &Spanned<Vec<Length>>, field: &str) -> Result<[f64; 2], SceneError> {
        let vals = v.get_ref();
        if vals.len() != 2 {
            return Err(self.err(
                v.span(),
                field,
                format!(
                    "the cylinder axis needs 2 components (x, y), got {}",
                    vals.len()
                ),
            ));
        }
        Ok([vals[0].si(), vals[1].si()])
    }
}

impl Scene {
    /// Builds the dem-core inputs for dimension `D` (checked against `dimension`).
    pub fn build<const D: usize>(&self, text: &str, path: &Path) -> Result<Built<D>, SceneError> {
        let cx = Ctx { path, text };
        if self.dim(text, path)? != D {
            return Err(cx.err(
                self.dimension.span(),
                "dimension",
                "internal: wrong dimension",
            ));
        }
        let m = &self.material;
        let density = m.density.si();
        let law = m
            .normal
            .as_ref()
            .map_or(NormalModel::Hertz, |n| n.get_ref().model());
        let (damping, gamma_n, gamma_t) = material_damping(&cx, m, law)?;
        let contact = ContactParams {
            kn: cx.law_value(&m.kn, "material.kn", law)?,
            kt: cx.law_value(&m.kt, "material.kt", law)?,
            gamma_n,
            gamma_t,
            mu: m.friction.si(),
            limit_damping: m.limit_damping,
        };
        let rolling = m.rolling.as_ref().map(|r| match r.model {
            RollingKind::Epsd2 => RollingModel::Epsd2 { mu_r: r.mu_r.si() },
            RollingKind::Cdt => RollingModel::Cdt { mu_r: r.mu_r.si() },
        });
        let dom_lo = cx.vect::<D, _>(&self.domain.lo, "domain.lo")?;
        let dom_hi = cx.vect::<D, _>(&self.domain.hi, "domain.hi")?;
        // Particles.
        let mut particles = Particles::<D>::default();
        if self.particles.get_ref().is_empty() {
            return Err(cx.err(
                self.particles.span(),
                "particles",
                "the scene has no [[particles]] region",
            ));
        }
        let mut top = f64::NEG_INFINITY;
        // Initial velocities of the regions that set one (the others are at rest).
        let mut v_regions: Vec<Vect<D>> = Vec::new();
        for (k, spanned) in self.particles.get_ref().iter().enumerate() {
            let field = format!("particles[{k}]");
            let span = spanned.span();
            let ps = spanned.get_ref();
            let region = match (&ps.boxed, &ps.cylinder) {
                (Some(b), None) => {
                    let lo = cx.vect::<D, _>(&b.lo, &format!("{field}.box.lo"))?;
                    let hi = cx.vect::<D, _>(&b.hi, &format!("{field}.box.hi"))?;
                    if (0..D).any(|i| hi[i] <= lo[i]) {
                        return Err(cx.err(b.hi.span(), &format!("{field}.box.hi"), "must be above lo in every component"));
                    }
                    top = top.max(hi[D - 1]);
                    Region::Box { lo, hi }
                }
                (None, Some(c)) => {
                    if D != 3 {
                        return Err(cx.err(c.span(), &format!("{field}.cylinder"), "a cylinder region needs dimension = 3; in 2D use a box"));
                    }
                    let cy = c.get_ref();
                    top = top.max(cy.z_hi.si());
                    Region::Cylinder {
                        center: cx.xy(&cy.center, &format!("{field}.cylinder.center"))?,
                        radius: cy.radius.si(),
                        z_lo: cy.z_lo.si(),
                        z_hi: cy.z_hi.si(),
                    }
                }
                _ => {
                    return Err(cx.err(
                        span.clone(),
                        &field,
                        "give exactly one of `box = { lo, hi }` or `cylinder = { center, radius, z_lo, z_hi }`",
                    ))
                }
            };
            if ps.count == Some(0) {
                return Err(cx.err(
                    span,
                    &field,
                    "`count` must be at least 1 (or left out to fill the region)",
                ));
            }
            let before = particles.len();
            packing::generate(
                &Fill {
                    region,
                    diameter: ps.diameter.si(),
                    spread: ps.spread.si(),
                    arrangement: ps.arrangement,
                    density,
                    seed: ps.seed,
                    max_count: ps.count.map(|c| before + c),
                },
                &mut particles,
            )
            .map_err(|e| cx.err(span.clone(), &field, e.to_string()))?;
            if let Some(v) = &ps.velocity {
                let v = cx.vect::<D, _>(v, &format!("{field}.velocity"))?;
                v_regions.push(v);
                for a in before..particles.len() {
                    particles.v[a] = v;
                }
            }
            if particles.len() == before {
                return Err(cx.err(
                    span,
                    &field,
                    "the region holds no sphere of this diameter; enlarge it or use smaller grains",
                ));
            }
        }
        // Walls.
        let mut walls = Vec::new();
        for w in &self.walls {
            let name = w.name.get_ref().clone();
            let field = format!("walls.{name}");
            let friction = w.friction.map(|f| f.si());
            let remove_at = w.remove_at.map(|t| t.si());
            let lift = w.lift.as_ref().map(|l| Lift {
                start: l.start.si(),
                speed: l.speed.si(),
            });
            let mut shapes = Vec::new();
            match (&w.plane, &w.boxed, &w.cylinder) {
                (Some(p), None, None) => {
                    let point = cx.vect::<D, _>(&p.point, &format!("{field}.plane.point"))?;
                    let nv = p.normal.get_ref();
                    if nv.len() != D {
                        return Err(cx.err(
                            p.normal.span(),
                            &format!("{field}.plane.normal"),
                            format!("needs {D} components, got {}", nv.len()),
                        ));
                    }
                    let normal = Vect::<D>::from_fn(|k, _| nv[k]);
                    let len = normal.norm();
                    if !(len.is_finite() && len > 0.0) {
                        return Err(cx.err(
                            p.normal.span(),
                            &format!("{field}.plane.normal"),
                            "must be a non-zero finite vector",
                        ));
                    }
                    shapes.push((
                        name.clone(),
                        WallShape::Plane {
                            point,
                            normal: normal / len,
                        },
                    ));
                }
                (None, Some(b), None) => {
                    let lo = cx.vect::<D, _>(&b.lo, &format!("{field}.box.lo"))?;
                    let hi = cx.vect::<D, _>(&b.hi, &format!("{field}.box.hi"))?;
                    for k in 0..D {
                        if k == D - 1 && b.open_top {
                            let mut n = Vect::<D>::zeros();
                            n[k] = 1.0;
                            shapes.push((
                                format!("{name}.bottom"),
                                WallShape::Plane {
                                    point: lo,
                                    normal: n,
                                },
                            ));
                            continue;
                        }
                        let mut n = Vect::<D>::zeros();
                        n[k] = 1.0;
                        shapes.push((
                            format!("{name}.lo{k}"),
                            WallShape::Plane {
                                point: lo,
                                normal: n,
                            },
                        ));
                        shapes.push((
                            format!("{name}.hi{k}"),
                            WallShape::Plane {
                                point: hi,
                                normal: -n,
                            },
                        ));
                    }
                }
                (None, None, Some(c)) => {
                    if D != 3 {
                        return Err(cx.err(
                            c.span(),
                            &format!("{field}.cylinder"),
                            "a cylinder wall needs dimension = 3; in 2D use two planes",
                        ));
                    }
                    let cy = c.get_ref();
                    shapes.push((
                        name.clone(),
                        WallShape::Cylinder {
                            center: cx.xy(&cy.center, &format!("{field}.cylinder.center"))?,
                            radius: cy.radius.si(),
                            z_lo: cy.z_lo.si(),
                            z_hi: cy.z_hi.si(),
                            curvature: cy.curvature,
                        },
                    ));
                }
                _ => {
                    return Err(cx.err(
                        w.name.span(),
                        &field,
                        "give exactly one of `plane`, `box` or `cylinder`",
                    ));
                }
            }
            for (n, shape) in shapes {
                walls.push(Wall {
                    name: n,
                    shape,
                    friction,
                    limit_damping: None,
                    remove_at,
                    lift,
                });
            }
        }
        // Effects.
        let gravity = match &self.effects.gravity {
            Some(g) => Some(Gravity {
                g: cx.vect::<D, _>(g, "effects.gravity")?,
            }),
            None => None,
        };
        let g = gravity.map_or(0.0, |g| g.g.norm());
        let drag = match &self.effects.drag {
            Some(d) => Some(StokesDrag {
                viscosity: d.viscosity.si(),
                fluid_velocity: match &d.fluid_velocity {
                    Some(u) => cx.vect::<D, _>(u, "effects.drag.fluid_velocity")?,
                    None => Vect::<D>::zeros(),
                },
            }),
            None => None,
        };
        let cohesion = self.effects.cohesion.map(|c| Sjkr {
            energy_density: c.si(),
        });
        // Time step.
        let r_min = particles
            .radius
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let height = (top - dom_lo[D - 1]).max(0.0);
        // Initial velocities: a grain that rebounds off a wall or another grain meets one still
        // coming at up to twice the largest initial speed.
        let v_start = 2.0 * v_regions.iter().map(|v| v.norm()).fold(0.0, f64::max);
        let v_ref = (2.0 * g * height)
            .sqrt()
            .max(self.run.v_max.map_or(0.0, |v| v.si()))
            .max(v_start);
        let nu = m.poisson.get_ref().si();
        if !(0.0..0.5).contains(&nu) {
            return Err(cx.err(
                m.poisson.span(),
                "material.poisson",
                format!("Poisson's ratio must be in [0, 0.5), got {nu}"),
            ));
        }
        let bounds = timestep::bounds_for(&contact, damping, law, density, nu, r_min, v_ref);
        let mut warnings = Vec::new();
        warnings.extend(bounds.overlap_warning(OVERLAP_WARNING));
        let dt = match *self.run.dt.get_ref() {
            DtSpec::Auto => {
                if !(bounds.dt_auto.is_finite() && bounds.dt_auto > 0.0) {
                    return Err(cx.err(
                        self.run.dt.span(),
                        "run.dt",
                        format!(
                            "dt = \"auto\" gives {:e} s for these grains (smallest radius {:e} m, \
                             density {:e} kg/m³, k_n {:e} {}): check those values, or give dt",
                            bounds.dt_auto,
                            r_min,
                            density,
                            contact.kn,
                            law.stiffness_unit()
                        ),
                    ));
                }
                bounds.dt_auto
            }
            DtSpec::Value(dt) => {
                match bounds.check(dt) {
                    Ok(Some(w)) => warnings.push(w),
                    Ok(None) => {}
                    Err(e) if self.run.force_dt && dt.is_finite() => warnings.push(format!(
                        "run.force_dt: running anyway, expect a non-finite state: {e}"
                    )),
                    Err(e) => return Err(cx.err(self.run.dt.span(), "run.dt", e.to_string())),
                }
                dt
            }
        };
        let d_mean = 2.0 * particles.radius.iter().sum::<f64>() / particles.len() as f64;
        let skin = self.run.skin.map_or(0.2 * d_mean, |s| s.si());
        let duration = self.run.duration.si();
        let total_steps = (duration / dt).round().max(1.0) as u64;
        let every = self.output.every.map_or(duration / 20.0, |e| e.si());
        let steps_per_output = ((every / dt).round() as u64).clamp(1, total_steps);
        if (0..D).any(|k| dom_hi[k] <= dom_lo[k]) {
            return Err(cx.err(
                self.domain.hi.span(),
                "domain.hi",
                "must be above domain.lo in every component",
            ));
        }
        if let (Some(st), Some(_)) = (&self.settle, &m.restitution) {
            let st_ref = st.get_ref();
            if st_ref.gamma_n.is_some() || st_ref.gamma_t.is_some() {
                return Err(cx.err(
                    st.span(),
                    "settle.gamma_n",
                    "settling damping γ_n/γ_t has no effect when `material.restitution` sets the \
                     damping; leave them out (or settle with `settle.drag`)",
                ));
            }
        }
        let settle_gammas = match &self.settle {
            Some(st) => {
                let st = st.get_ref();
                let mut g = [None, None];
                for (k, (name, v)) in [("gamma_n", &st.gamma_n), ("gamma_t", &st.gamma_t)]
                    .into_iter()
                    .enumerate()
                {
                    if let Some(v) = v {
                        g[k] = Some(cx.law_value(v, &format!("settle.{name}"), law)?);
                    }
                }
                g
            }
            None => [None, None],
        };
        let settle = self.settle.as_ref().map(|s| {
            let s = s.get_ref();
            SettleSpec {
                at_rest: AtRest {
                    threshold: s.threshold.si(),
                    hold: s.hold.si(),
                    t_max: s.t_max.si(),
                },
                drag: s.drag.map(|d| d.si()),
                gamma_n: settle_gammas[0],
                gamma_t: settle_gammas[1],
                trim_above: s.trim_above.map(|t| t.si()),
            }
        });
        if let (Some(st), false) = (&self.settle, v_regions.is_empty()) {
            return Err(cx.err(
                st.span(),
                "settle",
                "settling starts from rest and would discard `particles[..].velocity`; \
                 give the velocity to a scene without [settle]",
            ));
        }
        if let (Some(s), true) = (&self.settle, g == 0.0) {
            return Err(cx.err(
                s.span(),
                "settle",
                "settling needs gravity: add effects.gravity",
            ));
        }
        Ok(Built {
            config: SimConfig {
                dt,
                skin,
                contact,
                cohesion,
                rolling,
                damping,
                normal: law,
                gravity,
                drag,
                check_every: self.run.check_every.unwrap_or(100),
                dt_limit: Some(bounds.dt_limit),
                energy_budget: self.run.energy_budget,
            },
            particles,
            walls,
            bounds,
            warnings,
            steps_per_output,
            total_steps,
            settle,
            g,
        })
    }
}

/// Sets `path` (table keys, created as needed) to `value` in a scene's TOML table: how the
/// benchmarks (`harness fig3`, `harness column`) derive their runs' scenes from a base scene.
pub fn set_key(table: &mut toml::Table, path: &[&str], value: toml::Value) -> anyhow::Result<()> {
    use anyhow::Context as _;
    let (last, tables) = path.split_last().context("an empty key path")?;
    let mut t = table;
    for key in tables {
        t = t
            .entry(key.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .with_context(|| format!("`{key}` is not a table"))?;
    }
    t.insert(last.to_string(), value);
    Ok(())
}
