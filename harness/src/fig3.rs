//! `harness fig3`: the paper's Figure 3 — DEM vs CIP profiles of the 12 m × 10 m collapse.
//!
//! Reads `data/benchmarks/fig3.toml` (sizes, times, metric settings, the settling contact
//! values, the sweep grid), derives the DEM and CIP scenes from `data/scenes/fig3-dem.toml` and
//! `data/scenes/fig3-cip.toml` with the size's resolution, runs both to the snapshot times,
//! computes the SPEC §4 metrics with the same code for both ([`crate::metrics`]), and writes
//! `reports/fig3.md`, `reports/fig3.png` and `reports/fig3.svg`, plus VTK time series of both
//! runs under `out/fig3-<size>/`.
//!
//! The DEM and the CIP runs are independent ([`run_dem`], [`run_cip`]), each with its own
//! parameters ([`DemParams`], [`CipParams`]; by default the scene files' values, which are the
//! calibrated ones of `harness fig3 --sweep`, [`crate::fig3_sweep`]). A DEM run is:
//! 1. preparation: the loose fill behind the gate is settled, trimmed to 10 m and settled again
//!    with the *settling* contact values of `fig3.toml` `[settling]` (μ, cohesion; no drag),
//!    whatever the run's, so that every run of one size and k_n starts from the same packing
//!    (cached by [`crate::run::prepare`]);
//! 2. release: the run's contact law (μ, drag, cohesion) replaces the settling one and the gate
//!    goes at t = 0.
//!
//! Both methods are sampled every [`SAMPLE_EVERY`] (and at the snapshot times): the height
//! profile, the stray count and the kinetic energy, so that fronts and scores can be followed
//! in time.
//!
//! The paper's "k_n = 1 MPa" is read in LAMMPS Hertz units by default. `--normal-law hooke`
//! ([`Fig3Options::normal_law`], [`dem_scenes_law`]) runs the other reading: the linear spring
//! F_n = k_n δ with k_n = 1·10⁶ N/m and k_t, γ_n, γ_t the scene's numbers in N/m and 1/s (same
//! ratios), the settling damping set for the same damping ratio ζ = [`HOOKE_SETTLE_ZETA`]; its
//! packing is settled and cached on its own (the scene text names the law), and its outputs are
//! `fig3_hooke.{md,png,svg}` and `out/fig3-<size>-hooke/`, beside the Hertz run's.

use crate::cip_run::{cip_profile, write_cip_frame, CipScene};
use crate::metrics::{body, particle_profile, scores, Profile, Scores};
use crate::plot::{profile_panels, ProfilePanel};
use crate::run::{machine, potential_above_floor, prepare, version, write_frame};
use crate::scene::set_key as set;
use crate::scene::Scene;
use crate::units::Pressure;
use crate::vtk;
use anyhow::{bail, Context};
use cip_reference::Cip;
use dem_core::contact::hooke;
use dem_core::contact::normal::NormalModel;
use dem_core::particles::sphere_mass;
use dem_core::Simulation;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Both methods are sampled at every multiple of this time (s), besides the snapshot times.
pub const SAMPLE_EVERY: f64 = 0.05;

/// Damping ratio of the settling-only contact damping under the Hooke law: γ_n = 2ζω for the
/// pair of mean grains, ω = √(k_n/m_eff) (the Hertz sizes' `settle_gamma_n` give ζ ≈ 0.15).
pub const HOOKE_SETTLE_ZETA: f64 = 0.15;

/// One size of the benchmark.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SizeSpec {
    /// DEM grain diameter (m).
    pub dem_diameter: f64,
    /// DEM time step (s).
    pub dem_dt: f64,
    /// Settling-only normal contact damping (1/(m·s)); γ_t is half of it.
    pub settle_gamma_n: f64,
    /// CIP cell size (m).
    pub cip_dx: f64,
}

/// The contact values the DEM packing is settled with (`[settling]` of `fig3.toml`), whatever
/// the run's: the run's μ, drag and cohesion replace them at t = 0.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Settling {
    /// Friction coefficient while settling.
    pub friction: f64,
    /// SJKR cohesion while settling (Pa); 0 = none.
    pub cohesion: f64,
}

/// `data/benchmarks/fig3.toml`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Benchmark {
    /// DEM scene file.
    pub dem_scene: String,
    /// CIP scene file.
    pub cip_scene: String,
    /// Snapshot times (s).
    pub times: Vec<f64>,
    /// Profile column width (m).
    pub column: f64,
    /// Front threshold (m).
    pub h_f: f64,
    /// Settling contact values (absent: the run's own).
    #[serde(default)]
    pub settling: Option<Settling>,
    /// The calibration sweep of `harness fig3 --sweep`.
    #[serde(default)]
    pub sweep: Option<crate::fig3_sweep::SweepSpec>,
    /// Sizes by name.
    pub sizes: BTreeMap<String, SizeSpec>,
}

/// The DEM parameters that the paper does not fix (or that a study varies).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DemParams {
    /// Friction coefficient μ (grain–grain and grain–wall).
    pub friction: f64,
    /// Stokes drag viscosity η of the paper's eq. (4) (Pa·s); 0 = no drag.
    pub drag: f64,
    /// SJKR cohesion energy density (Pa); 0 = none.
    pub cohesion: f64,
    /// k_n and k_t are the scene's times this; dt is scaled by its −½ power and the
    /// settling damping by its ⅔ power (same damping ratio), and the packing is settled anew.
    pub kn_factor: f64,
}

/// The CIP parameters that the paper does not fix (or that a study varies).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CipParams {
    /// Plastic viscosity η₀ (Pa·s).
    pub eta0: f64,
    /// Bingham cohesion c of τ_y (Pa).
    pub cohesion: f64,
}

/// Options of `harness fig3`.
#[derive(Clone, Debug)]
pub struct Fig3Options {
    /// Size name (`ci`, `default`, `paper`).
    pub size: String,
    /// Run to this time (s); snapshots at the benchmark times up to it, and at it.
    pub until: f64,
    /// Folder for the report and figure.
    pub report_dir: PathBuf,
    /// Folder for the VTK series.
    pub out_dir: PathBuf,
    /// Show progress bars.
    pub progress: bool,
    /// Switch gravity off in both methods (a test: every score must then fail).
    pub no_gravity: bool,
    /// Run the LAMMPS comparison when it is not in the cache (`--peers`).
    pub peers: bool,
    /// The reading of "k_n = 1 MPa": Hertz (LAMMPS Hertz units, the default) or Hooke
    /// (1·10⁶ N/m, `--normal-law hooke`; outputs `fig3_hooke.*`, no peers).
    pub normal_law: NormalModel,
}

/// The scores of one snapshot time.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Snapshot {
    /// Time (s).
    pub time: f64,
    /// Scores of DEM against CIP at h_f.
    pub scores: Scores,
    /// Front advance errors at h_f = 0.05 and 0.2 m.
    pub front_errors_other: [f64; 2],
    /// DEM particles outside the body.
    pub dem_strays: usize,
    /// CIP material outside the body (fraction).
    pub cip_stray: f64,
}

/// Everything the report says.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Fig3Result {
    /// Size name.
    pub size: String,
    /// The DEM normal law (the reading of "k_n = 1 MPa").
    #[serde(default)]
    pub normal_law: NormalModel,
    /// DEM parameters of the run.
    pub dem_params: DemParams,
    /// CIP parameters of the run.
    pub cip_params: CipParams,
    /// Particles.
    pub particles: usize,
    /// DEM settled height (m).
    pub settled_height: f64,
    /// Max and mean overlap δ/R of the settled block.
    pub overlap: (f64, f64),
    /// DEM 2D bulk density per slab of thickness d (kg/m³).
    pub dem_bulk_density: f64,
    /// DEM wall seconds (run, settling excluded) and particle-steps/s.
    pub dem_wall: (f64, f64),
    /// Whether the settled packing came from the cache, and the settling time (s).
    pub dem_settle: (bool, f64),
    /// CIP grid and wall seconds and cell-steps/s.
    pub cip_grid: [usize; 2],
    /// CIP wall seconds and cell-steps/s.
    pub cip_wall: (f64, f64),
    /// Largest CIP mass error.
    pub cip_mass_error: f64,
    /// DEM energy-budget residual at the end, relative to the initial potential energy.
    pub dem_energy_residual: f64,
    /// DEM elastic energy stored in the settled block, relative to its potential energy.
    pub dem_elastic_fraction: f64,
    /// Snapshots.
    pub snapshots: Vec<Snapshot>,
}

/// One sample of a run (either method).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Sample {
    /// Time (s).
    pub time: f64,
    /// Height profile of the body on the benchmark's columns.
    pub profile: Profile,
    /// Outside the body: DEM particles (a count), CIP material (a fraction).
    pub stray: f64,
    /// Kinetic energy over the initial potential energy above the floor; NaN where not
    /// measured (a peer's dump), which JSON stores as `null`.
    #[serde(deserialize_with = "nan_if_null")]
    pub kinetic: f64,
}

/// JSON has no NaN: serde_json writes it as `null`; read `null` back as NaN.
fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// One DEM run: what the scores and the reports need (cached by the sweep).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DemRun {
    /// Parameters.
    pub params: DemParams,
    /// Particles.
    pub particles: usize,
    /// Mean grain diameter (m).
    pub d_mean: f64,
    /// Time step (s).
    pub dt: f64,
    /// Height of the settled block (m).
    pub settled_height: f64,
    /// Max and mean overlap δ/R of the settled block.
    pub overlap: (f64, f64),
    /// 2D bulk density per slab of thickness d (kg/m³).
    pub bulk_density: f64,
    /// Elastic energy of the settled block over its potential energy.
    pub elastic_fraction: f64,
    /// Settled packing from the cache; simulated settling time (s).
    pub settle: (bool, f64),
    /// Wall seconds of the run (settling excluded) and particle-steps/s.
    pub wall: (f64, f64),
    /// Energy-budget residual at the end over the initial potential energy.
    pub energy_residual: f64,
    /// Initial profile.
    pub profile0: Profile,
    /// Samples.
    pub samples: Vec<Sample>,
}

/// One CIP run (cached by the sweep).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CipRun {
    /// Parameters.
    pub params: CipParams,
    /// Cells in x and y.
    pub grid: [usize; 2],
    /// Cell size (m).
    pub dx: f64,
    /// Wall seconds and cell-steps/s.
    pub wall: (f64, f64),
    /// Largest |mass error|.
    pub mass_error: f64,
    /// Initial profile.
    pub profile0: Profile,
    /// Samples.
    pub samples: Vec<Sample>,
}

/// The sample at time `t` (within 1e-9 s).
pub fn sample_at(samples: &[Sample], t: f64) -> anyhow::Result<&Sample> {
    samples
        .iter()
        .find(|s| (s.time - t).abs() < 1e-9)
        .with_context(|| format!("no sample at t = {t} s"))
}

impl DemRun {
    /// Scores of this DEM run against a CIP run at time `t` and threshold `h_f`.
    pub fn scores(&self, cip: &CipRun, t: f64, h_f: f64) -> anyhow::Result<Scores> {
        let a = sample_at(&self.samples, t)?;
        let b = sample_at(&cip.samples, t)?;
        Ok(scores(
            &a.profile,
            &b.profile,
            &self.profile0,
            &cip.profile0,
            h_f,
        ))
    }
}

fn remove(table: &mut toml::Table, path: &[&str]) {
    let mut t = table;
    for key in &path[..path.len() - 1] {
        match t.get_mut(*key).and_then(|v| v.as_table_mut()) {
            Some(next) => t = next,
            None => return,
        }
    }
    t.remove(path[path.len() - 1]);
}

fn pressure_at(table: &toml::Table, path: &[&str]) -> anyhow::Result<f64> {
    let mut v = table
        .get(path[0])
        .with_context(|| format!("no `{}`", path.join(".")))?;
    for key in &path[1..] {
        v = v
            .get(key)
            .with_context(|| format!("no `{}`", path.join(".")))?;
    }
    let p: Pressure = v
        .clone()
        .try_into()
        .with_context(|| format!("`{}` is not a pressure", path.join(".")))?;
    Ok(p.0)
}

/// `material.density` of a scene table (kg/m³).
fn density_at(table: &toml::Table) -> anyhow::Result<f64> {
    let v = table
        .get("material")
        .and_then(|m| m.get("density"))
        .context("no `material.density`")?;
    let d: crate::units::Density = v
        .clone()
        .try_into()
        .context("`material.density` is not a density")?;
    Ok(d.0)
}

/// The repository root (where `data/` is).
pub fn root() -> PathBuf {
    let here = PathBuf::from("data/benchmarks/fig3.toml");
    if here.exists() {
        PathBuf::from(".")
    } else {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
    }
}

/// Reads `data/benchmarks/fig3.toml`.
pub fn load_benchmark() -> anyhow::Result<Benchmark> {
    let path = root().join("data/benchmarks/fig3.toml");
    let b: Benchmark = toml::from_str(&std::fs::read_to_string(&path)?)
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    // The profiles cover the 50 m box: at most 10⁶ columns, a positive finite threshold.
    if b.column.is_nan() || b.column <= 0.0 || 50.0 / b.column > 1e6 {
        bail!(
            "{}: field `column`: the profile column width must be a positive length in m giving \
             at most 10⁶ columns over the 50 m box, got {}",
            path.display(),
            b.column
        );
    }
    if !(b.h_f.is_finite() && b.h_f > 0.0) {
        bail!(
            "{}: field `h_f`: the front threshold must be a positive height in m, got {}",
            path.display(),
            b.h_f
        );
    }
    Ok(b)
}

/// The size `size` of the benchmark (an error naming the sizes there are).
pub fn size_spec<'a>(b: &'a Benchmark, size: &str) -> anyhow::Result<&'a SizeSpec> {
    b.sizes.get(size).with_context(|| {
        format!(
            "no size `{size}` in fig3.toml (sizes: {:?})",
            b.sizes.keys().collect::<Vec<_>>()
        )
    })
}

/// The scene files' values of the parameters: the defaults of `harness fig3`.
pub fn default_params(b: &Benchmark) -> anyhow::Result<(DemParams, CipParams)> {
    let root = root();
    let dem_path = root.join(&b.dem_scene);
    let text = std::fs::read_to_string(&dem_path)?;
    let s = Scene::parse(&text, &dem_path)?;
    let dem = DemParams {
        friction: s.material.friction.si(),
        drag: s.effects.drag.as_ref().map_or(0.0, |d| d.viscosity.si()),
        cohesion: s.effects.cohesion.map_or(0.0, |c| c.si()),
        kn_factor: 1.0,
    };
    let cip_path = root.join(&b.cip_scene);
    let text = std::fs::read_to_string(&cip_path)?;
    let c = CipScene::parse(&text, &cip_path)?;
    let cip = CipParams {
        eta0: c.material.eta0.si(),
        cohesion: c.material.cohesion.si(),
    };
    Ok((dem, cip))
}

/// The scene texts of one DEM run: the preparation (settling) and the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DemScenes {
    /// The scene the packing is settled with (settling contact values, no drag).
    pub prep: String,
    /// The scene of the run (the run's parameters).
    pub run: String,
}

fn put_contact(t: &mut toml::Table, friction: f64, drag: f64, cohesion: f64) -> anyhow::Result<()> {
    set(t, &["material", "friction"], friction.into())?;
    if drag > 0.0 {
        let mut d = toml::Table::new();
        d.insert("viscosity".into(), drag.into());
        set(t, &["effects", "drag"], toml::Value::Table(d))?;
    } else {
        remove(t, &["effects", "drag"]);
    }
    if cohesion > 0.0 {
        set(t, &["effects", "cohesion"], cohesion.into())?;
    } else {
        remove(t, &["effects", "cohesion"]);
    }
    Ok(())
}

/// The DEM scene texts of one size and parameter set (the Hertz reading of k_n).
pub fn dem_scenes(
    b: &Benchmark,
    size: &str,
    until: f64,
    p: &DemParams,
) -> anyhow::Result<DemScenes> {
    dem_scenes_law(b, size, until, p, NormalModel::Hertz)
}

/// A plain number of the scene's `[material]` table (γ_n, γ_t are written without unit).
fn number_at(table: &toml::Table, path: &[&str]) -> anyhow::Result<f64> {
    let mut v = table
        .get(path[0])
        .with_context(|| format!("no `{}`", path.join(".")))?;
    for key in &path[1..] {
        v = v
            .get(key)
            .with_context(|| format!("no `{}`", path.join(".")))?;
    }
    v.as_float()
        .or_else(|| v.as_integer().map(|i| i as f64))
        .with_context(|| format!("`{}` is not a plain number", path.join(".")))
}

/// The DEM scene texts of one size and parameter set under the normal law `law`. Hooke: the
/// scene's k_n, k_t (Pa) become the same numbers in N/m and its γ_n, γ_t the same numbers in
/// 1/s (`material.normal = "hooke"`); the settling damping is γ_n = 2 ζ ω with ζ =
/// [`HOOKE_SETTLE_ZETA`], ω = √(k_n/m_eff) of two mean grains, γ_t = γ_n/2; dt is the size's.
pub fn dem_scenes_law(
    b: &Benchmark,
    size: &str,
    until: f64,
    p: &DemParams,
    law: NormalModel,
) -> anyhow::Result<DemScenes> {
    let s = size_spec(b, size)?;
    let text = std::fs::read_to_string(root().join(&b.dem_scene))?;
    let mut dem: toml::Table = text.parse()?;
    let f = p.kn_factor;
    if !(f > 0.0 && f.is_finite()) {
        bail!("kn_factor must be positive, not {f}");
    }
    let name = if f == 1.0 {
        format!("fig3-dem-{size}")
    } else {
        format!("fig3-dem-{size}-kn{f}")
    };
    let name = match law {
        NormalModel::Hertz => name,
        NormalModel::Hooke => format!("{name}-hooke"),
    };
    set(&mut dem, &["name"], name.into())?;
    let parts = dem
        .get_mut("particles")
        .and_then(|p| p.as_array_mut())
        .context("fig3-dem.toml has no [[particles]]")?;
    parts
        .first_mut()
        .and_then(|p| p.as_table_mut())
        .context("fig3-dem.toml: the first [[particles]] table is missing")?
        .insert("diameter".into(), s.dem_diameter.into());
    set(&mut dem, &["run", "duration"], until.into())?;
    if law == NormalModel::Hooke {
        let kn = pressure_at(&dem, &["material", "kn"])? * f;
        let kt = pressure_at(&dem, &["material", "kt"])? * f;
        let gn = number_at(&dem, &["material", "gamma_n"])?;
        let gt = number_at(&dem, &["material", "gamma_t"])?;
        set(&mut dem, &["material", "normal"], "hooke".into())?;
        set(&mut dem, &["material", "kn"], format!("{kn:e} N/m").into())?;
        set(&mut dem, &["material", "kt"], format!("{kt:e} N/m").into())?;
        set(
            &mut dem,
            &["material", "gamma_n"],
            format!("{gn:e} 1/s").into(),
        )?;
        set(
            &mut dem,
            &["material", "gamma_t"],
            format!("{gt:e} 1/s").into(),
        )?;
        let density = density_at(&dem)?;
        let m_eff = 0.5 * sphere_mass(0.5 * s.dem_diameter, density);
        let g = 2.0 * HOOKE_SETTLE_ZETA * hooke::angular_frequency(kn, m_eff);
        set(&mut dem, &["run", "dt"], (s.dem_dt / f.sqrt()).into())?;
        set(
            &mut dem,
            &["settle", "gamma_n"],
            format!("{g:e} 1/s").into(),
        )?;
        set(
            &mut dem,
            &["settle", "gamma_t"],
            format!("{:e} 1/s", 0.5 * g).into(),
        )?;
    } else if f == 1.0 {
        set(&mut dem, &["run", "dt"], s.dem_dt.into())?;
        set(&mut dem, &["settle", "gamma_n"], s.settle_gamma_n.into())?;
        set(
            &mut dem,
            &["settle", "gamma_t"],
            (0.5 * s.settle_gamma_n).into(),
        )?;
    } else {
        let kn = pressure_at(&dem, &["material", "kn"])?;
        let kt = pressure_at(&dem, &["material", "kt"])?;
        set(&mut dem, &["material", "kn"], (kn * f).into())?;
        set(&mut dem, &["material", "kt"], (kt * f).into())?;
        set(&mut dem, &["run", "dt"], (s.dem_dt / f.sqrt()).into())?;
        let g = s.settle_gamma_n * f.powf(2.0 / 3.0);
        set(&mut dem, &["settle", "gamma_n"], g.into())?;
        set(&mut dem, &["settle", "gamma_t"], (0.5 * g).into())?;
    }
    let mut prep = dem.clone();
    match &b.settling {
        Some(st) => put_contact(&mut prep, st.friction, 0.0, st.cohesion)?,
        None => put_contact(&mut prep, p.friction, 0.0, p.cohesion)?,
    }
    put_contact(&mut dem, p.friction, p.drag, p.cohesion)?;
    Ok(DemScenes {
        prep: toml::to_string(&prep)?,
        run: toml::to_string(&dem)?,
    })
}

/// The CIP scene text of one size and parameter set.
pub fn cip_scene(
    b: &Benchmark,
    size: &str,
    until: f64,
    p: &CipParams,
    no_gravity: bool,
) -> anyhow::Result<String> {
    let s = size_spec(b, size)?;
    let cip_text = std::fs::read_to_string(root().join(&b.cip_scene))?;
    let mut cip: toml::Table = cip_text.parse()?;
    set(&mut cip, &["name"], format!("fig3-cip-{size}").into())?;
    set(&mut cip, &["domain", "dx"], s.cip_dx.into())?;
    set(&mut cip, &["run", "duration"], until.into())?;
    set(&mut cip, &["material", "eta0"], p.eta0.into())?;
    set(&mut cip, &["material", "cohesion"], p.cohesion.into())?;
    if no_gravity {
        set(
            &mut cip,
            &["gravity"],
            toml::Value::Array(vec![0.0.into(), 0.0.into()]),
        )?;
    }
    Ok(toml::to_string(&cip)?)
}

/// The snapshot times up to `until` (the benchmark's, and `until` itself).
pub fn snapshot_times(b: &Benchmark, until: f64) -> Vec<f64> {
    let mut times: Vec<f64> = b
        .times
        .iter()
        .copied()
        .filter(|&t| t <= until + 1e-12)
        .collect();
    if times.last().is_none_or(|&t| t < until - 1e-12) {
        times.push(until);
    }
    times
}

/// The sample times up to `until`: every [`SAMPLE_EVERY`] and the snapshot times.
pub fn sample_times(b: &Benchmark, until: f64) -> Vec<f64> {
    let n = (until / SAMPLE_EVERY + 1e-9).floor() as usize;
    let mut t: Vec<f64> = (1..=n).map(|k| k as f64 * SAMPLE_EVERY).collect();
    t.extend(snapshot_times(b, until));
    t.sort_by(f64::total_cmp);
    t.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    t
}

fn dem_profile(sim: &Simulation<2>, d_mean: f64, column: f64) -> (Profile, usize) {
    let p = &sim.particles;
    let x: Vec<[f64; 2]> = p.x.iter().map(|v| [v[0], v[1]]).collect();
    particles_profile(&x, &p.radius, d_mean, column)
}

/// The height profile of the body of discs at `x` (m) with radii `r` on the benchmark's
/// columns of width `column` over the 50 m box, and the count of discs outside the body (link
/// gap 2 `d_mean`): the one code every DEM (geoflow or a peer's dump) is measured with.
pub fn particles_profile(x: &[[f64; 2]], r: &[f64], d_mean: f64, column: f64) -> (Profile, usize) {
    let cols = Profile::empty(0.0, 50.0, column);
    let bd = body(x, r, 2.0 * d_mean);
    (particle_profile(x, r, &bd.member, &cols), bd.strays)
}

/// Runs the DEM to `until` with parameters `p`, sampling at [`sample_times`]; `frame` is
/// called at t = 0 and at each time of `frames_at`. `fresh_histories` starts the run with the
/// contact histories at zero instead of the settled ones (the state a peer code starts from).
#[allow(clippy::too_many_arguments)]
pub fn run_dem(
    b: &Benchmark,
    size: &str,
    until: f64,
    p: &DemParams,
    no_gravity: bool,
    fresh_histories: bool,
    progress: bool,
    frames_at: &[f64],
    frame: &mut dyn FnMut(&Simulation<2>) -> anyhow::Result<()>,
) -> anyhow::Result<DemRun> {
    run_dem_with(
        b,
        size,
        until,
        p,
        no_gravity,
        fresh_histories,
        progress,
        frames_at,
        frame,
        &|_| {},
    )
}

/// [`run_dem`] with the run's configuration changed by `adjust` after the scene is built (a
/// peer comparison aligns the contact law with the peer's this way, on the same packing).
#[allow(clippy::too_many_arguments)]
pub fn run_dem_with(
    b: &Benchmark,
    size: &str,
    until: f64,
    p: &DemParams,
    no_gravity: bool,
    fresh_histories: bool,
    progress: bool,
    frames_at: &[f64],
    frame: &mut dyn FnMut(&Simulation<2>) -> anyhow::Result<()>,
    adjust: &dyn Fn(&mut dem_core::SimConfig<2>),
) -> anyhow::Result<DemRun> {
    run_dem_scenes(
        b,
        &dem_scenes(b, size, until, p)?,
        until,
        p,
        no_gravity,
        fresh_histories,
        progress,
        frames_at,
        frame,
        adjust,
    )
}

/// [`run_dem_with`] from the scene texts `sc` (derived by [`dem_scenes_law`] and possibly
/// changed further: `harness cost` varies the seed, the time step and the skin this way).
#[allow(clippy::too_many_arguments)]
pub fn run_dem_scenes(
    b: &Benchmark,
    sc: &DemScenes,
    until: f64,
    p: &DemParams,
    no_gravity: bool,
    fresh_histories: bool,
    progress: bool,
    frames_at: &[f64],
    frame: &mut dyn FnMut(&Simulation<2>) -> anyhow::Result<()>,
    adjust: &dyn Fn(&mut dem_core::SimConfig<2>),
) -> anyhow::Result<DemRun> {
    let path = root().join(&b.dem_scene);
    let prep_scene = Scene::parse(&sc.prep, &path)?;
    let (settled, prep_built, settle) = prepare::<2>(&prep_scene, &sc.prep, &path, progress)?;
    let run_scene = Scene::parse(&sc.run, &path)?;
    let built = run_scene.build::<2>(&sc.run, &path)?;
    for w in built
        .warnings
        .iter()
        .filter(|w| !prep_built.warnings.contains(w))
    {
        eprintln!("warning (run): {w}");
    }
    let mut config = built.config.clone();
    adjust(&mut config);
    let mut sim = Simulation::new(config, settled.particles, built.walls.clone())?;
    if !fresh_histories {
        sim.wall_hist = settled.wall_hist;
        sim.wall_rhist = settled.wall_rhist;
        sim.neighbors = settled.neighbors;
    }
    let pe0 = potential_above_floor(&sim).max(f64::MIN_POSITIVE);
    if no_gravity {
        sim.config.gravity = None;
    }
    sim.setup();
    let n = sim.particles.len();
    let d_mean = 2.0 * sim.particles.radius.iter().sum::<f64>() / n.max(1) as f64;
    let (profile0, _) = dem_profile(&sim, d_mean, b.column);
    let settled_height = (0..n)
        .map(|a| sim.particles.x[a][1] + sim.particles.radius[a])
        .fold(0.0, f64::max);
    let overlap = sim.overlap_stats();
    let elastic_fraction = sim.energy().elastic_normal / pe0;
    let mass: f64 = sim.particles.mass.iter().sum();
    let bulk_density = mass / (profile0.area() * d_mean);
    frame(&sim)?;
    let mut samples = Vec::new();
    let start = Instant::now();
    let mut steps = 0u64;
    let dt = sim.config.dt;
    for t in sample_times(b, until) {
        let k = ((t - sim.time) / dt).round().max(0.0) as u64;
        sim.run(k)
            .with_context(|| format!("fig3 DEM run {p:?} at t = {t} s"))?;
        steps += k;
        let (profile, strays) = dem_profile(&sim, d_mean, b.column);
        let e = sim.energy();
        samples.push(Sample {
            time: t,
            profile,
            stray: strays as f64,
            kinetic: (e.kinetic_translational + e.kinetic_rotational) / pe0,
        });
        if frames_at.iter().any(|&f| (f - t).abs() < 1e-9) {
            frame(&sim)?;
        }
    }
    let secs = start.elapsed().as_secs_f64();
    Ok(DemRun {
        params: *p,
        particles: n,
        d_mean,
        dt,
        settled_height,
        overlap,
        bulk_density,
        elastic_fraction,
        settle: settle
            .as_ref()
            .map_or((false, 0.0), |s| (s.cached, s.report.time)),
        wall: (secs, n as f64 * steps as f64 / secs.max(1e-12)),
        energy_residual: sim.energy().residual.abs() / pe0,
        profile0,
        samples,
    })
}

fn cip_potential(cip: &Cip) -> f64 {
    let g = cip.grid();
    let cfg = cip.config();
    let gn = (cfg.gravity[0].powi(2) + cfg.gravity[1].powi(2)).sqrt();
    let gn = if gn > 0.0 { gn } else { 9.81 };
    let phi = cip.phi();
    let mut e = 0.0;
    for j in 0..g.ny {
        let y = (j as f64 + 0.5) * g.dx;
        for i in 0..g.nx {
            e += phi[j * g.nx + i] * y;
        }
    }
    e * cfg.rho_material * gn * g.dx * g.dx
}

/// Runs the CIP to `until` with parameters `p`, sampling at [`sample_times`]; `frame` is
/// called at t = 0 and at each time of `frames_at`.
pub fn run_cip(
    b: &Benchmark,
    size: &str,
    until: f64,
    p: &CipParams,
    no_gravity: bool,
    frames_at: &[f64],
    frame: &mut dyn FnMut(&Cip) -> anyhow::Result<()>,
) -> anyhow::Result<CipRun> {
    let text = cip_scene(b, size, until, p, no_gravity)?;
    run_cip_text(b, &text, until, p, frames_at, frame)
}

/// [`run_cip`] from the scene text (derived by [`cip_scene`] and possibly changed further:
/// `harness cost` varies the cell size and the CFL number this way).
pub fn run_cip_text(
    b: &Benchmark,
    text: &str,
    until: f64,
    p: &CipParams,
    frames_at: &[f64],
    frame: &mut dyn FnMut(&Cip) -> anyhow::Result<()>,
) -> anyhow::Result<CipRun> {
    let text = text.to_string();
    let path = root().join(&b.cip_scene);
    let cscene = CipScene::parse(&text, &path)?;
    let cb = cscene.build(&text, &path)?;
    let mut cip = Cip::with_rectangles(cb.config.clone(), &cb.rects)?;
    let pe0 = cip_potential(&cip).max(f64::MIN_POSITIVE);
    let (profile0, _) = cip_profile(&cip, b.column);
    frame(&cip)?;
    let mut samples = Vec::new();
    let mut mass_error = 0.0f64;
    let start = Instant::now();
    for t in sample_times(b, until) {
        for info in cip
            .advance_to(t)
            .with_context(|| format!("fig3 CIP run {p:?} to t = {t} s"))?
        {
            mass_error = mass_error.max(info.mass_error.abs());
        }
        let (profile, stray) = cip_profile(&cip, b.column);
        samples.push(Sample {
            time: t,
            profile,
            stray,
            kinetic: cip.kinetic_energy() / pe0,
        });
        if frames_at.iter().any(|&f| (f - t).abs() < 1e-9) {
            frame(&cip)?;
        }
    }
    let secs = start.elapsed().as_secs_f64();
    let g = cip.grid();
    Ok(CipRun {
        params: *p,
        grid: [g.nx, g.ny],
        dx: g.dx,
        wall: (
            secs,
            (g.nx * g.ny) as f64 * cip.steps() as f64 / secs.max(1e-12),
        ),
        mass_error,
        profile0,
        samples,
    })
}

/// Runs the benchmark with the scene files' (calibrated) parameters and writes the report.
pub fn run(opts: &Fig3Options) -> anyhow::Result<Fig3Result> {
    let b = load_benchmark()?;
    let (dp, cp) = default_params(&b)?;
    let times = snapshot_times(&b, opts.until);
    let law = opts.normal_law;
    let stem = report_stem(law);
    let vtk_dir = opts.out_dir.join(vtk_dir_name(&opts.size, law));
    if law == NormalModel::Hooke && opts.peers {
        bail!(
            "--peers with --normal-law hooke: the peer comparisons of fig3 are set up for the Hertz \
             reading (LAMMPS gran/hertz/history, LIGGGHTS model hertz); run the Hooke reading \
             without --peers"
        );
    }
    std::fs::create_dir_all(vtk_dir.join("frames"))?;

    // DEM.
    let mut pvd = vtk::Pvd::default();
    let mut dem_parts: Vec<Vec<[f64; 3]>> = Vec::new();
    let mut k = 0usize;
    let dem = run_dem_scenes(
        &b,
        &dem_scenes_law(&b, &opts.size, opts.until, &dp, law)?,
        opts.until,
        &dp,
        opts.no_gravity,
        false,
        opts.progress,
        &times,
        &mut |sim| {
            let name = format!("frames/dem_{k:05}.vtp");
            write_frame(sim, &vtk_dir.join(&name))?;
            pvd.push(sim.time, name);
            if k > 0 {
                let p = &sim.particles;
                dem_parts.push(
                    (0..p.len())
                        .map(|a| [p.x[a][0], p.x[a][1], p.radius[a]])
                        .collect(),
                );
            }
            k += 1;
            Ok(())
        },
        &|_| {},
    )?;
    pvd.write(&vtk_dir.join("dem.pvd"))?;

    // CIP.
    let mut cpvd = vtk::Pvd::default();
    let mut fines: Vec<Profile> = Vec::new();
    let mut k = 0usize;
    let cip = run_cip(
        &b,
        &opts.size,
        opts.until,
        &cp,
        opts.no_gravity,
        &times,
        &mut |cip| {
            let name = format!("frames/cip_{k:05}.vti");
            write_cip_frame(cip, &vtk_dir.join(&name))?;
            cpvd.push(cip.time(), name);
            if k > 0 {
                fines.push(cip_profile(cip, cip.grid().dx).0);
            }
            k += 1;
            Ok(())
        },
    )?;
    cpvd.write(&vtk_dir.join("cip.pvd"))?;

    // Peers (LAMMPS and LIGGGHTS for the DEM block, interFoam for the CIP scene): run with --peers, else
    // from the cache; their profiles are drawn in the panels and scored in the report.
    let (pair, missing, foam, foam_missing, lig, lig_missing) = if opts.no_gravity {
        (None, None, None, None, None, None)
    } else if law == NormalModel::Hooke {
        let m = "Not run for the Hooke reading: the peer runs of fig3 are the Hertz reading's \
                 (`harness fig3 --peers`, reports/fig3.md)."
            .to_string();
        (None, Some(m.clone()), None, Some(m.clone()), None, Some(m))
    } else {
        let peers_dir = opts.out_dir.join("peers");
        let (size, until) = (&opts.size, opts.until);
        let (pair, missing) = peer_outcome(
            "The LAMMPS comparison",
            crate::fig3_peers::run(
                &b,
                size,
                until,
                &dp,
                &peers_dir,
                opts.progress,
                opts.peers,
                false,
            ),
        );
        let (foam, foam_missing) = peer_outcome(
            "The OpenFOAM run",
            crate::fig3_peers::run_openfoam(&b, size, until, &cp, &peers_dir, opts.peers, false),
        );
        let (lig, lig_missing) = peer_outcome(
            "The LIGGGHTS comparison",
            crate::fig3_peers::run_liggghts(
                &b,
                size,
                until,
                &dp,
                &peers_dir,
                opts.progress,
                opts.peers,
                false,
            ),
        );
        (pair, missing, foam, foam_missing, lig, lig_missing)
    };
    // Scores and figure.
    let mut snapshots = Vec::new();
    let mut panels = Vec::new();
    for (k, &t) in times.iter().enumerate() {
        let s = dem.scores(&cip, t, b.h_f)?;
        let other = [0.05, 0.2].map(|h| {
            dem.scores(&cip, t, h)
                .map_or(f64::NAN, |s| s.front_advance_error)
        });
        if b.times.iter().any(|&bt| (bt - t).abs() < 1e-12) {
            let fine = &fines[k];
            panels.push(ProfilePanel {
                title: format!(
                    "t = {t:.1} s: front error {:.1} %, profile error {:.2}, IoU {:.2}",
                    100.0 * s.front_advance_error,
                    s.profile_error,
                    s.iou_changed
                ),
                particles: dem_parts[k].clone(),
                lines: {
                    let mut l = vec![(
                        "CIP free surface (∫φ dy)".to_string(),
                        (0..fine.h.len())
                            .map(|c| (fine.centre(c), fine.h[c]))
                            .collect::<Vec<_>>(),
                    )];
                    let line = |p: &Profile| -> Vec<(f64, f64)> {
                        (0..p.h.len()).map(|c| (p.centre(c), p.h[c])).collect()
                    };
                    if let Some(f) = foam.as_ref().and_then(|f| sample_at(&f.samples, t).ok()) {
                        l.push(("OpenFOAM interFoam (∫α dy)".into(), line(&f.profile)));
                    }
                    if let Some(q) = pair
                        .as_ref()
                        .and_then(|q| sample_at(&q.peer.samples, t).ok())
                    {
                        l.push(("LAMMPS, no cohesion (body height)".into(), line(&q.profile)));
                    }
                    if let Some(q) = lig
                        .as_ref()
                        .and_then(|q| sample_at(&q.peer.samples, t).ok())
                    {
                        l.push(("LIGGGHTS (body height)".into(), line(&q.profile)));
                    }
                    l
                },
                x: (0.0, 35.0),
                y: (0.0, 12.0),
            });
        }
        snapshots.push(Snapshot {
            time: t,
            scores: s,
            front_errors_other: other,
            dem_strays: sample_at(&dem.samples, t)?.stray as usize,
            cip_stray: sample_at(&cip.samples, t)?.stray,
        });
    }
    let result = Fig3Result {
        size: opts.size.clone(),
        normal_law: law,
        dem_params: dp,
        cip_params: cp,
        particles: dem.particles,
        settled_height: dem.settled_height,
        overlap: dem.overlap,
        dem_bulk_density: dem.bulk_density,
        dem_wall: dem.wall,
        dem_settle: dem.settle,
        cip_grid: cip.grid,
        cip_wall: cip.wall,
        cip_mass_error: cip.mass_error,
        dem_energy_residual: dem.energy_residual,
        dem_elastic_fraction: dem.elastic_fraction,
        snapshots,
    };
    std::fs::create_dir_all(&opts.report_dir)?;
    if !opts.no_gravity {
        let mut peers_md =
            crate::fig3_peers::markdown(pair.as_ref(), missing.as_deref(), &cip, &times, b.h_f)?;
        peers_md.push_str(&crate::fig3_peers::liggghts_markdown(
            lig.as_ref(),
            lig_missing.as_deref(),
            &cip,
            &times,
            b.h_f,
        )?);
        peers_md.push_str(&crate::fig3_peers::foam_markdown(
            foam.as_ref(),
            foam_missing.as_deref(),
            &cip,
            &times,
            b.h_f,
        )?);
        profile_panels(&opts.report_dir.join(stem), &panels, 900)?;
        let sc = dem_scenes_law(&b, &opts.size, opts.until, &dp, law)?;
        let cip_text = cip_scene(&b, &opts.size, opts.until, &cp, false)?;
        write_report(
            &opts.report_dir.join(format!("{stem}.md")),
            &result,
            &b,
            &sc,
            &cip_text,
            dem.dt,
            &peers_md,
        )?;
    }
    Ok(result)
}

/// The file stem of the report and figure: `fig3` (Hertz) or `fig3_hooke` (Hooke).
pub fn report_stem(law: NormalModel) -> &'static str {
    match law {
        NormalModel::Hertz => "fig3",
        NormalModel::Hooke => "fig3_hooke",
    }
}

/// The VTK folder under `out/`: `fig3-<size>` (Hertz) or `fig3-<size>-hooke`.
pub fn vtk_dir_name(size: &str, law: NormalModel) -> String {
    match law {
        NormalModel::Hertz => format!("fig3-{size}"),
        NormalModel::Hooke => format!("fig3-{size}-hooke"),
    }
}

fn write_report(
    path: &Path,
    r: &Fig3Result,
    b: &Benchmark,
    dem: &DemScenes,
    cip_text: &str,
    dt: f64,
    peers_md: &str,
) -> anyhow::Result<()> {
    let s = &b.sizes[&r.size];
    let (dp, cp) = (&r.dem_params, &r.cip_params);
    let mut m = String::new();
    let law_flag = match r.normal_law {
        NormalModel::Hertz => "",
        NormalModel::Hooke => " --normal-law hooke",
    };
    writeln!(
        m,
        "# Figure 3: DEM vs CIP, 12 m × 10 m collapse (size `{}`; normal law: {})\n",
        r.size,
        match r.normal_law {
            NormalModel::Hertz => "Hertz, k_n in Pa",
            NormalModel::Hooke => "Hooke, k_n in N/m",
        }
    )?;
    writeln!(
        m,
        "Generated by `harness fig3 --size {}{law_flag}` ({}) on {} with {} threads. Do not edit by hand.\n",
        r.size,
        version(),
        machine(),
        rayon::current_num_threads()
    )?;
    writeln!(m, "![Figure 3]({}.png)\n\nRed: DEM particles (all, to scale). Black: the CIP free surface as ∫φ dy per grid column.\n", report_stem(r.normal_law))?;
    writeln!(
        m,
        "## Scores (DEM against CIP, SPEC §4, columns of {} m, h_f = {} m)\n",
        b.column, b.h_f
    )?;
    writeln!(m, "| t (s) | DEM front (m) | CIP front (m) | front advance error | (h_f 0.05 / 0.2 m) | profile error | IoU of the changed region | DEM strays | CIP stray fraction |")?;
    writeln!(m, "|---|---|---|---|---|---|---|---|---|")?;
    let f = |x: Option<f64>| x.map_or("–".into(), |v| format!("{v:.2}"));
    for sn in &r.snapshots {
        let sc = &sn.scores;
        writeln!(
            m,
            "| {:.2} | {} | {} | {:.1} % | {:.1} % / {:.1} % | {:.3} | {:.3} | {} | {:.1e} |",
            sn.time,
            f(sc.front_a),
            f(sc.front_b),
            100.0 * sc.front_advance_error,
            100.0 * sn.front_errors_other[0],
            100.0 * sn.front_errors_other[1],
            sc.profile_error,
            sc.iou_changed,
            sn.dem_strays,
            sn.cip_stray
        )?;
    }
    let at = |t: f64| r.snapshots.iter().find(|s| (s.time - t).abs() < 1e-9);
    let front_ok = [0.5, 1.0]
        .iter()
        .all(|&t| at(t).is_some_and(|s| s.scores.front_advance_error <= 0.15));
    let iou_ok = r.snapshots.iter().all(|s| s.scores.iou_changed >= 0.7);
    let word = |ok: bool| if ok { "met" } else { "**not met**" };
    writeln!(m, "\nAcceptance (issue 5, default size): front advance error ≤ 15 % at 0.5 and 1.0 s — {}; IoU of the \
        changed region ≥ 0.7 at every time — {}. The best achieved over the calibration grid, and why the physics \
        does not allow more at the paper's k_n, are in [fig3_sweep.md](fig3_sweep.md).", word(front_ok), word(iou_ok))?;
    writeln!(m, "\n## Parameters\n")?;
    writeln!(m, "| | DEM | CIP |\n|---|---|---|")?;
    writeln!(
        m,
        "| not in the paper (**calibrated**) | friction μ = {}, Stokes drag η = {} Pa·s | plastic viscosity η₀ = {} Pa·s |",
        dp.friction, dp.drag, cp.eta0
    )?;
    writeln!(
        m,
        "| cohesion (paper: 800 Pa) | SJKR c = {} Pa | Bingham c = {} Pa (τ_y = c, φ_f = 0) |",
        dp.cohesion, cp.cohesion
    )?;
    writeln!(m, "\nμ, η and η₀ are not given by the paper. The values above are the **calibrated** ones: the best point of \
        `harness fig3 --sweep` (report: [fig3_sweep.md](fig3_sweep.md)), which varies them over the grid of `fig3.toml` \
        `[sweep]`, calibrating on t = 0.5 s only (objective: front advance error + (1 − IoU of the changed region)); its \
        scores at 0.1 and 1.0 s are predictions. The same report shows cohesion 0 vs 800 Pa for both methods and k_n ×1/×10/×100.")?;
    if let Some(st) = &b.settling {
        writeln!(m, "\nThe DEM packing is settled with μ = {}, cohesion {} Pa and no drag (`fig3.toml` `[settling]`), whatever \
            the run's values, so that every parameter set starts from the same packing; the run's μ, drag and cohesion \
            replace them when the gate goes at t = 0.", st.friction, st.cohesion)?;
    }
    let raw = |key: &str| -> String {
        dem.run
            .parse::<toml::Table>()
            .ok()
            .and_then(|t| t.get("material").and_then(|m| m.get(key)).cloned())
            .map_or("?".into(), |v| match v {
                toml::Value::String(s) => s,
                v => v.to_string(),
            })
    };
    match r.normal_law {
        NormalModel::Hertz => writeln!(m, "\n**Normal contact law: Hertz** (LAMMPS `pair gran/hertz/history`), \
            F_n = k_n √(R_eff δ) δ with k_n = {} and k_t = {} read as pressures (Pa), γ_n = {}, γ_t = {} in 1/(m·s) \
            (SPEC §2). The other reading of \"k_n = 1 MPa\", a Hooke (linear) spring F = k_n δ with k_n = 1·10⁶ N/m \
            (LAMMPS `gran/hooke/history` in SI units), would make the block much stiffer (bottom overlap ~0.7 % of R \
            at d = 0.05 m, like Hertz with k_n ×~700, instead of up to {:.0} % here); it is run by \
            `harness fig3 --normal-law hooke` (report: [fig3_hooke.md](fig3_hooke.md); `fig3.toml` states the numbers).",
            raw("kn"), raw("kt"), raw("gamma_n"), raw("gamma_t"), 100.0 * r.overlap.0)?,
        NormalModel::Hooke => writeln!(m, "\n**Normal contact law: Hooke** (linear spring, LAMMPS \
            `pair gran/hooke/history`): the paper's \"k_n = 1 MPa\" read as a force per length, F_n = k_n δ − m_eff γ_n v_n \
            with k_n = {}, k_t = {} and γ_n = {}, γ_t = {} — the paper's numbers in SI units, the same \
            ratios as the Hertz run ([fig3.md](fig3.md)), which reads them in LAMMPS Hertz units (Pa, 1/(m·s)). The \
            settling damping is set for the damping ratio ζ = {HOOKE_SETTLE_ZETA} of two mean grains; μ, drag and \
            cohesion are the Hertz calibration's, not recalibrated for this law. The settled block's overlap is up to \
            {:.1} % of R (Hertz at 1 MPa: tens of %).",
            raw("kn"), raw("kt"), raw("gamma_n"), raw("gamma_t"), 100.0 * r.overlap.0)?,
    }
    writeln!(m, "\n## Runs\n")?;
    writeln!(m, "| | DEM | CIP |\n|---|---|---|")?;
    writeln!(m, "| resolution | d = {} m (15 % spread), {} particles, dt = {:.1e} s | {} × {} cells of {} m |",
        s.dem_diameter, r.particles, dt, r.cip_grid[0], r.cip_grid[1], s.cip_dx)?;
    writeln!(
        m,
        "| wall time (run) | {:.1} s, {:.3e} particle-steps/s | {:.1} s, {:.3e} cell-steps/s |",
        r.dem_wall.0, r.dem_wall.1, r.cip_wall.0, r.cip_wall.1
    )?;
    writeln!(
        m,
        "| density | 2D bulk {:.0} kg/m³ per slab of thickness d (grain 2000) | 2000 kg/m³ |",
        r.dem_bulk_density
    )?;
    writeln!(
        m,
        "| conservation | energy budget residual {:.1e} of the initial potential energy | max mass error {:.1e} |",
        r.dem_energy_residual, r.cip_mass_error
    )?;
    writeln!(m, "\nDEM block at rest: height {:.2} m (trimmed at 10 m, then settled again; {} settling, {:.1} s simulated); \
        overlap δ/R max {:.2}, mean {:.2}.", r.settled_height,
        if r.dem_settle.0 { "cached" } else { "fresh" }, r.dem_settle.1, r.overlap.0, r.overlap.1)?;
    if r.overlap.0 > 0.1 {
        writeln!(m, "\n**Warning:** δ_max/R = {:.2} > 0.1. k_n = 1 MPa read in LAMMPS Hertz units is very soft for a 10 m column: \
            the block compacts under its own weight (mean overlap {:.0} % of R), so its 2D bulk density \
            ({:.0} kg/m³) is not the 0.6 ρ of a rigid monolayer.", r.overlap.0, 100.0 * r.overlap.1, r.dem_bulk_density)?;
    }
    writeln!(m)?;
    m.push_str(peers_md);
    writeln!(m, "## Reading\n")?;
    for sn in &r.snapshots {
        if let (Some(a), Some(b)) = (sn.scores.front_a, sn.scores.front_b) {
            writeln!(
                m,
                "- t = {:.1} s: the DEM front is {:.2} m {} the CIP front.",
                sn.time,
                (a - b).abs(),
                if a >= b { "ahead of" } else { "behind" }
            )?;
        }
    }
    writeln!(m, "- The settled DEM block stores elastic energy equal to {:.1} % of its potential energy \
        (soft Hertz contacts, mean overlap {:.0} % of R). When the gate goes, that energy pushes the DEM \
        block out at once, while the CIP block starts from rest with a hydrostatic pressure: the DEM \
        front leads from the first instants and the block's occupied area grows (it dilates) while the CIP's is \
        conserved. The front histories and the k_n study of [fig3_sweep.md](fig3_sweep.md) measure it: with k_n ×100 \
        (size `ci`) the early lead disappears, and calibrated at that stiffness the DEM matches the CIP's front and \
        changed region far better than at the paper's k_n.", 100.0 * r.dem_elastic_fraction, 100.0 * r.overlap.1)?;
    writeln!(m, "- Early scores are ill-conditioned: at 0.1 s the reference has moved by about one profile column \
        ({} m), so the front advance error is a ratio of column counts and the profile error divides by a \
        small change. The scores at 0.5 and 1.0 s are the meaningful ones.", b.column)?;
    writeln!(m, "- The CIP collapse is inertial up to 1 s (η₀ ≤ 100 Pa·s hardly changes it; its rheology shows later, \
        `--until 3`). The DEM's Stokes drag acts from the start: its rate 18 η/(ρ d²) is {:.1} /s at η = {} Pa·s and \
        d = {} m (ρ = 2000 kg/m³). Calibrated on 0.5 s, it cancels the DEM's early lead there; the 1.0 s score is a \
        prediction.", 18.0 * dp.drag / (2000.0 * s.dem_diameter.powi(2)), dp.drag, s.dem_diameter)?;
    writeln!(m, "- The DEM's SJKR cohesion ({} Pa) is a contact adhesion, not a yield stress: it maps to the CIP's \
        τ_y = {} Pa only nominally (SPEC §2).", dp.cohesion, cp.cohesion)?;
    writeln!(m, "- The DEM is a monolayer of spheres (2D bulk density {:.0} kg/m³ per slab of thickness d); the CIP \
        a continuum of 2000 kg/m³.", r.dem_bulk_density)?;
    writeln!(m, "\n## Scenes\n\nDEM run (derived from `{}`; the settling scene is the same with `material.friction` \
        and `effects.cohesion` from `[settling]` and no `effects.drag`):\n\n```toml\n{}```\n\nCIP (derived from `{}`):\n\n```toml\n{}```",
        b.dem_scene, dem.run, b.cip_scene, cip_text)?;
    crate::run::write_text(path, &m)?;
    if r.snapshots
        .iter()
        .any(|s| !s.scores.profile_error.is_finite())
    {
        bail!("a score is not finite: see {}", path.display());
    }
    Ok(())
}

/// A peer run's outcome for the report: its result, or nothing and why (`what` did not run),
/// the error also printed.
fn peer_outcome<T>(what: &str, r: anyhow::Result<Option<T>>) -> (Option<T>, Option<String>) {
    match r {
        Ok(p) => (p, None),
        Err(e) => {
            eprintln!("peers: {e:#}");
            (None, Some(format!("{what} did not run: {e:#}")))
        }
    }
}
