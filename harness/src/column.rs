//! `harness column`: the paper's 3D sand-column collapse against the experiment (paper §4,
//! Figures 5–6; SPEC §2 Table 2, §4 "3D column").
//!
//! Reads `data/benchmarks/column.toml` (sizes, parameter sets, seeds, sweep grid, aspect ratios)
//! and derives every run's scene from `data/scenes/column.toml`. A run is:
//! 1. preparation: a loose random fill of the tube up to 2.5 h₀, settled under gravity with a
//!    settling-only Stokes drag, trimmed to h₀ and settled again (SPEC §2 at-rest criterion),
//!    with the *preparation* material (the scene file's, i.e. the paper's, with μ = 0.5) so that
//!    every parameter set and sweep point of one seed starts from the same packing; cached;
//! 2. release: the contact law of the parameter set replaces the preparation's, the tube is
//!    removed at t = 0 (the paper's model) or lifted at `--lift-speed`;
//! 3. the pile is measured every `sample_every` ([`crate::pile`]) until it is at rest (SPEC §2)
//!    or `t_max`.
//!
//! Runs are cached by their scene text and [`dem_core::PHYSICS_REVISION`] (`.cache/runs/`), so a
//! second `harness column` only redoes what changed; `--fresh` ignores the cache.
//!
//! Parameter set 3 ("calibrated") is not typed in anywhere: it is the sweep point whose seed-1
//! final D_h is closest to the experiment, chosen by [`calibrated`] from the sweep's results.

use crate::cache;
use crate::pile::{pile_metrics, PileMetrics};
use crate::plot_column::{column_figure, runout_figure, Curve, PileView, RunoutSeries};
use crate::run::{machine, prepare, version, write_frame};
use crate::scene::set_key as set;
use crate::scene::Scene;
use crate::vtk;
use anyhow::{bail, Context};
use dem_core::energy::EnergyBudget;
use dem_core::packing;
use dem_core::Simulation;
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One size: grain diameter and what is run at it.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SizeSpec {
    /// Mean grain diameter (m).
    pub diameter: f64,
    /// Time step (s).
    pub dt: f64,
    /// Settling-only Stokes drag viscosity (Pa·s).
    pub settle_drag: f64,
    /// Seeds (packings) per parameter set.
    pub seeds: Vec<u64>,
    /// Parameter sets run at this size (keys of `sets`).
    pub sets: Vec<String>,
    /// Run the calibration sweep at this size.
    pub sweep: bool,
    /// Aspect ratios run with the calibrated set (besides the experiment's).
    pub aspects: Vec<f64>,
    /// Seeds per aspect ratio.
    pub aspect_seeds: Vec<u64>,
}

/// A parameter set of the contact law.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SetSpec {
    /// Label in the report.
    pub label: String,
    /// Where the values come from.
    pub source: String,
    /// Coulomb friction μ (grains and walls).
    #[serde(default)]
    pub friction: Option<f64>,
    /// LAMMPS γ_n (1/(m·s)), with `gamma_t`.
    #[serde(default)]
    pub gamma_n: Option<f64>,
    /// LAMMPS γ_t (1/(m·s)).
    #[serde(default)]
    pub gamma_t: Option<f64>,
    /// Coefficient of restitution e (instead of γ's).
    #[serde(default)]
    pub restitution: Option<f64>,
    /// Rolling friction coefficient μ_r (EPSD2).
    #[serde(default)]
    pub mu_r: Option<f64>,
    /// Take (μ, μ_r, e) from the sweep.
    #[serde(default)]
    pub from_sweep: bool,
}

/// The calibration grid.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// μ values.
    pub friction: Vec<f64>,
    /// μ_r values (EPSD2).
    pub mu_r: Vec<f64>,
    /// e values.
    pub restitution: Vec<f64>,
    /// The seed of the sweep runs.
    pub seed: u64,
}

/// `data/benchmarks/column.toml`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Benchmark {
    /// Base scene.
    pub scene: String,
    /// Experiment file.
    pub experiment: String,
    /// Tube inner radius R₀ (m) of the scene.
    pub tube_radius: f64,
    /// Fill height h₀ (m) of the experiment.
    pub fill_height: f64,
    /// Interval between measurements (s).
    pub sample_every: f64,
    /// Interval between VTK frames (s).
    pub vtk_every: f64,
    /// Longest run (s) when the pile does not come to rest.
    pub t_max: f64,
    /// Sizes by name.
    pub sizes: BTreeMap<String, SizeSpec>,
    /// Parameter sets by key, in report order via `set_order`.
    pub sets: BTreeMap<String, SetSpec>,
    /// Report order of the sets.
    pub set_order: Vec<String>,
    /// Calibration sweep.
    pub sweep: SweepSpec,
}

/// `data/experiments/sand_column.toml`.
#[derive(Clone, Debug, Deserialize, Serialize)]
pub struct Experiment {
    /// Name.
    pub name: String,
    /// Source.
    pub source: String,
    /// Final cone base diameter (m).
    pub final_diameter: f64,
    /// Uncertainty as stated.
    pub uncertainty: String,
    /// Relative band used for the comparison.
    pub comparison_band: f64,
    /// Tube inner diameter (m).
    pub tube_inner_diameter: f64,
    /// Fill height (m).
    pub fill_height: f64,
}

/// The contact law of one run, resolved (no `from_sweep`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Law {
    /// μ.
    pub friction: f64,
    /// (γ_n, γ_t), LAMMPS units, when given so.
    pub gammas: Option<(f64, f64)>,
    /// e, when given so.
    pub restitution: Option<f64>,
    /// μ_r (EPSD2), when rolling resistance is on.
    pub mu_r: Option<f64>,
}

impl Law {
    fn describe(&self) -> String {
        let mut s = format!("μ = {}", self.friction);
        if let Some((gn, gt)) = self.gammas {
            let _ = write!(s, ", γ_n = {gn}, γ_t = {gt} (LAMMPS units)");
        }
        if let Some(e) = self.restitution {
            let _ = write!(s, ", e = {e}");
        }
        match self.mu_r {
            Some(m) => {
                let _ = write!(s, ", EPSD2 μ_r = {m}");
            }
            None => s.push_str(", no rolling resistance"),
        }
        s
    }
}

/// What one run is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    /// Size name.
    pub size: String,
    /// Set key (or `sweep`).
    pub set: String,
    /// Seed.
    pub seed: u64,
    /// Aspect ratio h₀/R₀.
    pub aspect: f64,
    /// Contact law.
    pub law: Law,
    /// Tube lift speed (m/s), `None`: removed at once.
    pub lift_speed: Option<f64>,
}

impl RunSpec {
    /// A file-system-safe name.
    pub fn name(&self) -> String {
        let mut s = format!("{}-{}-s{}-a{}", self.size, self.set, self.seed, self.aspect);
        if self.set == "sweep" {
            let l = &self.law;
            let _ = write!(
                s,
                "-mu{}-mur{}-e{}",
                l.friction,
                l.mu_r.unwrap_or(0.0),
                l.restitution.unwrap_or(0.0)
            );
        }
        if let Some(v) = self.lift_speed {
            let _ = write!(s, "-lift{v}");
        }
        s
    }
}

/// One measurement.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ColumnSample {
    /// Time (s).
    pub time: f64,
    /// The pile's shape.
    pub d_h: f64,
    /// D99 (m).
    pub d99: f64,
    /// D_floor (m).
    pub d_floor: f64,
    /// D_max (m).
    pub d_max: f64,
    /// Height at the axis (m).
    pub height_axis: f64,
    /// Cone angle (°).
    pub cone_angle_deg: f64,
    /// E_kin,trans/(N m g d).
    pub kinetic_ratio: f64,
    /// Rotational kinetic energy (J).
    pub rotational: f64,
}

/// The result of one run (what the cache holds).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunResult {
    /// What was run.
    pub spec: RunSpec,
    /// Spheres.
    pub particles: usize,
    /// Steps after release.
    pub steps: u64,
    /// Time step (s).
    pub dt: f64,
    /// Wall seconds of the run (settling excluded).
    pub wall_seconds: f64,
    /// Worker threads.
    pub threads: usize,
    /// Particle-steps per second.
    pub rate: f64,
    /// Settled fill height before release (m).
    pub settled_height: f64,
    /// Settling: from the cache, simulated settling time, reached rest.
    pub settle: (bool, f64, bool),
    /// Measurements.
    pub series: Vec<ColumnSample>,
    /// Final shape.
    pub final_pile: PileMetrics,
    /// The SPEC §2 at-rest criterion was met (at `rest_time`).
    pub at_rest: bool,
    /// Time the criterion was met (s).
    pub rest_time: Option<f64>,
    /// Final energy budget.
    pub energy: EnergyBudget,
    /// |energy residual| / initial potential energy above the floor.
    pub energy_residual_relative: f64,
    /// Spheres outside the scene's domain at the end.
    pub escaped: usize,
    /// Final (x, y, z, R) of the spheres.
    pub spheres: Vec<[f64; 4]>,
    /// Machine and version.
    pub machine: String,
    /// geoflow version (commit).
    pub version: String,
}

impl RunResult {
    /// Relative error of the final D_h against `reference`.
    pub fn error(&self, reference: f64) -> f64 {
        (self.final_pile.d_h - reference) / reference
    }
}

/// Options of `harness column`.
#[derive(Clone, Debug)]
pub struct ColumnOptions {
    /// Size name.
    pub size: String,
    /// Lift the tube at this speed instead of removing it (m/s).
    pub lift_speed: Option<f64>,
    /// Override the size's aspect ratios.
    pub aspects: Option<Vec<f64>>,
    /// Override the size's parameter sets.
    pub sets: Option<Vec<String>>,
    /// Override the size's seeds.
    pub seeds: Option<Vec<u64>>,
    /// Run the sweep even if the size does not.
    pub sweep: Option<bool>,
    /// Ignore cached runs (they are still written).
    pub fresh: bool,
    /// Worker threads (for the report).
    pub threads: usize,
    /// Report folder.
    pub report_dir: PathBuf,
    /// VTK folder.
    pub out_dir: PathBuf,
    /// Progress bars.
    pub progress: bool,
    /// Run the peer comparisons (LAMMPS, LIGGGHTS) that are not in the cache.
    pub peers: bool,
}

/// The repository root (the working directory when it holds `data/`, else the source tree's).
pub fn root() -> PathBuf {
    if Path::new("data/benchmarks/column.toml").exists() {
        PathBuf::from(".")
    } else {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
    }
}

/// Loads the benchmark and the experiment.
pub fn load() -> anyhow::Result<(Benchmark, Experiment)> {
    let root = root();
    let p = root.join("data/benchmarks/column.toml");
    let b: Benchmark = toml::from_str(
        &std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?,
    )
    .map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?;
    for k in &b.set_order {
        if !b.sets.contains_key(k) {
            bail!(
                "{}: set_order names `{k}`, which is not under [sets]",
                p.display()
            );
        }
    }
    let pe = root.join(&b.experiment);
    let e: Experiment = toml::from_str(
        &std::fs::read_to_string(&pe).with_context(|| format!("reading {}", pe.display()))?,
    )
    .map_err(|e| anyhow::anyhow!("{}: {e}", pe.display()))?;
    Ok((b, e))
}

/// The `[[walls]]` table named `tube` of the base scene.
fn tube_of(t: &mut toml::Table) -> anyhow::Result<&mut toml::Table> {
    t.get_mut("walls")
        .and_then(|w| w.as_array_mut())
        .context("column.toml has no [[walls]]")?
        .iter_mut()
        .filter_map(|w| w.as_table_mut())
        .find(|w| w.get("name").and_then(|n| n.as_str()) == Some("tube"))
        .context("column.toml has no wall named `tube`")
}

/// The preparation scene (paper material, settling) and the run scene (the set's law) of a run.
pub fn scenes(b: &Benchmark, spec: &RunSpec) -> anyhow::Result<(String, String)> {
    let size = b
        .sizes
        .get(&spec.size)
        .with_context(|| format!("no size `{}` in column.toml", spec.size))?;
    let text = std::fs::read_to_string(root().join(&b.scene))?;
    let mut t: toml::Table = text.parse()?;
    let h0 = spec.aspect * b.tube_radius;
    let fill_top = 2.5 * h0;
    // The preparation is shared by every run of one size, seed and aspect ratio: its name
    // (the cache file's prefix) and contents do not depend on the set or the release.
    set(
        &mut t,
        &["name"],
        format!("column-{}-s{}-a{}", spec.size, spec.seed, spec.aspect).into(),
    )?;
    {
        let parts = t
            .get_mut("particles")
            .and_then(|p| p.as_array_mut())
            .context("column.toml has no [[particles]]")?;
        let p0 = parts
            .first_mut()
            .and_then(|p| p.as_table_mut())
            .context("column.toml: the first [[particles]] table is missing")?;
        p0.insert("diameter".into(), size.diameter.into());
        p0.insert("seed".into(), (spec.seed as i64).into());
        let cyl = p0
            .get_mut("cylinder")
            .and_then(|c| c.as_table_mut())
            .context("[[particles]] cylinder")?;
        cyl.insert("z_hi".into(), fill_top.into());
        cyl.insert("radius".into(), b.tube_radius.into());
    }
    {
        let tube = tube_of(&mut t)?;
        let cyl = tube
            .get_mut("cylinder")
            .and_then(|c| c.as_table_mut())
            .context("tube cylinder")?;
        cyl.insert("z_hi".into(), (fill_top + 0.01).into());
        cyl.insert("radius".into(), b.tube_radius.into());
    }
    set(&mut t, &["settle", "drag"], size.settle_drag.into())?;
    set(&mut t, &["settle", "trim_above"], h0.into())?;
    set(&mut t, &["run", "dt"], size.dt.into())?;
    set(&mut t, &["run", "duration"], b.t_max.into())?;
    set(&mut t, &["output", "every"], b.sample_every.into())?;
    let prep = toml::to_string(&t)?;
    // The run starts from the prepared packing: its own scene settles nothing.
    t.remove("settle");
    set(&mut t, &["name"], format!("column-{}", spec.name()).into())?;
    if let Some(v) = spec.lift_speed {
        let tube = tube_of(&mut t)?;
        tube.remove("remove_at");
        let mut lift = toml::Table::new();
        lift.insert("speed".into(), v.into());
        tube.insert("lift".into(), lift.into());
    }
    let m = t
        .get_mut("material")
        .and_then(|m| m.as_table_mut())
        .context("column.toml has no [material]")?;
    let law = &spec.law;
    m.insert("friction".into(), law.friction.into());
    m.remove("gamma_n");
    m.remove("gamma_t");
    m.remove("restitution");
    m.remove("rolling");
    if let Some((gn, gt)) = law.gammas {
        m.insert("gamma_n".into(), gn.into());
        m.insert("gamma_t".into(), gt.into());
    }
    if let Some(e) = law.restitution {
        m.insert("restitution".into(), e.into());
    }
    if let Some(mu_r) = law.mu_r {
        let mut r = toml::Table::new();
        r.insert("model".into(), "epsd2".into());
        r.insert("mu_r".into(), mu_r.into());
        m.insert("rolling".into(), r.into());
    }
    Ok((prep, toml::to_string(&t)?))
}

/// Resolves a set to a law; `sweep_best` is required for a `from_sweep` set.
pub fn law_of(set: &SetSpec, sweep_best: Option<Law>) -> anyhow::Result<Law> {
    if set.from_sweep {
        return sweep_best.context("the calibrated set needs the sweep's result");
    }
    let gammas = match (set.gamma_n, set.gamma_t) {
        (Some(a), Some(b)) => Some((a, b)),
        (None, None) => None,
        _ => bail!(
            "set `{}`: give both gamma_n and gamma_t, or neither",
            set.label
        ),
    };
    Ok(Law {
        friction: set
            .friction
            .with_context(|| format!("set `{}` has no friction", set.label))?,
        gammas,
        restitution: set.restitution,
        mu_r: set.mu_r,
    })
}

/// The cache file of a run's result: keyed by the run's scene text and the physics revision.
pub fn run_cache_file(run_text: &str) -> anyhow::Result<PathBuf> {
    cache::path_for(
        &cache::cache_dir().join("runs"),
        "column",
        &(dem_core::PHYSICS_REVISION, run_text),
    )
}

/// The cached result of a run, if any.
pub fn cached(b: &Benchmark, spec: &RunSpec) -> Option<RunResult> {
    let (_, run_text) = scenes(b, spec).ok()?;
    cache::load(&run_cache_file(&run_text).ok()?)
}

fn bar(show: bool, len: u64, msg: String) -> ProgressBar {
    if !show {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(len);
    b.set_style(
        ProgressStyle::with_template("{msg:>40} [{bar:30}] {pos}/{len} ms ({eta} left)")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    b.set_message(msg);
    b
}

/// Measures the current state.
fn sample(sim: &Simulation<3>, axis: [f64; 2], d: f64, g: f64) -> (ColumnSample, PileMetrics) {
    let p = &sim.particles;
    let x: Vec<[f64; 3]> = p.x.iter().map(|v| [v[0], v[1], v[2]]).collect();
    let m = pile_metrics(&x, &p.radius, axis, d);
    let e = sim.energy();
    (
        ColumnSample {
            time: sim.time,
            d_h: m.d_h,
            d99: m.d99,
            d_floor: m.d_floor,
            d_max: m.d_max,
            height_axis: m.height_axis,
            cone_angle_deg: m.cone_angle_deg,
            kinetic_ratio: packing::kinetic_ratio(sim, g),
            rotational: e.kinetic_rotational,
        },
        m,
    )
}

/// The run's start: the settled packing (particles, wall histories, list with its histories)
/// under the run scene's settings and walls (`built`, whose tube is removed at t = 0).
pub fn released(
    settled: Simulation<3>,
    built: &crate::scene::Built<3>,
) -> anyhow::Result<Simulation<3>> {
    let mut sim = Simulation::new(built.config.clone(), settled.particles, built.walls.clone())?;
    sim.wall_hist = settled.wall_hist;
    sim.wall_rhist = settled.wall_rhist;
    sim.neighbors = settled.neighbors;
    Ok(sim)
}

/// Runs one column (or loads it from the cache unless `fresh`), writing its VTK series under
/// `out_dir/<name>/`.
pub fn run_one(
    b: &Benchmark,
    spec: &RunSpec,
    fresh: bool,
    out_dir: Option<&Path>,
    progress: bool,
) -> anyhow::Result<RunResult> {
    let (prep_text, run_text) = scenes(b, spec)?;
    run_texts(b, spec, &prep_text, &run_text, fresh, out_dir, progress)
}

/// [`run_one`] from the scene texts (derived by [`scenes`] and possibly changed further:
/// `harness cost` varies the run's time step and skin this way); cached by the run text.
pub fn run_texts(
    b: &Benchmark,
    spec: &RunSpec,
    prep_text: &str,
    run_text: &str,
    fresh: bool,
    out_dir: Option<&Path>,
    progress: bool,
) -> anyhow::Result<RunResult> {
    let (prep_text, run_text) = (prep_text.to_string(), run_text.to_string());
    let cache_file = run_cache_file(&run_text)?;
    if !fresh {
        if let Some(r) = cache::load::<RunResult>(&cache_file) {
            return Ok(r);
        }
    }
    let scene_path = root().join(&b.scene);
    let prep_scene = Scene::parse(&prep_text, &scene_path)?;
    let (settled, _, settle) = prepare::<3>(&prep_scene, &prep_text, &scene_path, progress)?;
    let run_scene = Scene::parse(&run_text, &scene_path)?;
    let built = run_scene.build::<3>(&run_text, &scene_path)?;
    for w in &built.warnings {
        eprintln!("warning ({}): {w}", spec.name());
    }
    let mut sim = released(settled, &built)?;
    sim.setup();
    let g = built.g;
    let n = sim.particles.len();
    let d = 2.0 * sim.particles.radius.iter().sum::<f64>() / n.max(1) as f64;
    let settled_height = (0..n)
        .map(|a| sim.particles.x[a][2] + sim.particles.radius[a])
        .fold(0.0, f64::max);
    let pe0 = crate::run::potential_above_floor(&sim);
    let axis = [0.0, 0.0];
    let dt = sim.config.dt;
    let per_sample = ((b.sample_every / dt).round() as u64).max(1);
    let per_vtk = ((b.vtk_every / b.sample_every).round() as usize).max(1);
    let total = ((b.t_max / dt).round() as u64).max(1);
    let vtk_dir = out_dir.map(|o| o.join(spec.name()));
    let mut pvd = vtk::Pvd::default();
    if let Some(dir) = &vtk_dir {
        std::fs::create_dir_all(dir.join("frames"))?;
        write_frame(&sim, &dir.join("frames/p_00000.vtp"))?;
        pvd.push(sim.time, "frames/p_00000.vtp");
    }
    let (s0, mut last) = sample(&sim, axis, d, g);
    let mut series = vec![s0];
    let crit = packing::AtRest::default();
    let mut below_since: Option<f64> = None;
    let mut rest_time = None;
    let pb = bar(progress, (b.t_max * 1000.0) as u64, spec.name());
    let start = Instant::now();
    let mut done = 0u64;
    let mut k = 0usize;
    while done < total {
        let steps = per_sample.min(total - done);
        sim.run(steps)
            .with_context(|| format!("column run {}", spec.name()))?;
        done += steps;
        k += 1;
        pb.set_position((sim.time * 1000.0) as u64);
        let (s, m) = sample(&sim, axis, d, g);
        last = m;
        let ratio = s.kinetic_ratio;
        series.push(s);
        if let Some(dir) = &vtk_dir {
            if k.is_multiple_of(per_vtk) {
                let name = format!("frames/p_{:05}.vtp", k / per_vtk);
                write_frame(&sim, &dir.join(&name))?;
                pvd.push(sim.time, name);
            }
        }
        if ratio < crit.threshold {
            let since = *below_since.get_or_insert(sim.time);
            if sim.time - since >= crit.hold - 1e-12 {
                rest_time = Some(sim.time);
                break;
            }
        } else {
            below_since = None;
        }
    }
    let wall = start.elapsed().as_secs_f64();
    pb.finish_and_clear();
    if let Some(dir) = &vtk_dir {
        pvd.write(&dir.join("particles.pvd"))?;
    }
    let energy = sim.energy();
    let domain = &run_scene.domain;
    let dlo: Vec<f64> = domain.lo.get_ref().iter().map(|l| l.0).collect();
    let dhi: Vec<f64> = domain.hi.get_ref().iter().map(|l| l.0).collect();
    let p = &sim.particles;
    let escaped = (0..n)
        .filter(|&a| (0..3).any(|c| p.x[a][c] < dlo[c] || p.x[a][c] > dhi[c]))
        .count();
    let result = RunResult {
        spec: spec.clone(),
        particles: n,
        steps: done,
        dt,
        wall_seconds: wall,
        threads: rayon::current_num_threads(),
        rate: n as f64 * done as f64 / wall.max(1e-12),
        settled_height,
        settle: settle.map_or((false, 0.0, false), |s| {
            (s.cached, s.report.time, s.report.at_rest)
        }),
        series,
        final_pile: last,
        at_rest: rest_time.is_some(),
        rest_time,
        energy_residual_relative: energy.residual.abs() / pe0.max(f64::MIN_POSITIVE),
        energy,
        escaped,
        spheres: (0..n)
            .map(|a| [p.x[a][0], p.x[a][1], p.x[a][2], p.radius[a]])
            .collect(),
        machine: machine(),
        version: version(),
    };
    cache::store(&cache_file, &result)?;
    Ok(result)
}

/// The sweep's law closest to the experiment (seed-1 final D_h), with its relative error.
pub fn calibrated(sweep: &[RunResult], reference: f64) -> Option<(Law, f64)> {
    sweep
        .iter()
        .map(|r| (r.spec.law, r.error(reference)))
        .min_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
}

/// Mean and sample standard deviation.
pub fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let m = v.iter().sum::<f64>() / n;
    let s = if v.len() > 1 {
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    (m, s)
}

/// Everything `harness column` produced.
#[derive(Clone, Debug)]
pub struct ColumnReport {
    /// Runs of the parameter sets, by set key.
    pub sets: Vec<(String, Law, Vec<RunResult>)>,
    /// Sweep runs.
    pub sweep: Vec<RunResult>,
    /// Aspect runs (aspect, runs).
    pub aspects: Vec<(f64, Vec<RunResult>)>,
    /// The peer comparisons (run with `--peers`, else those in the cache).
    pub peers: Option<crate::column_peers::PeersReport>,
}

/// Runs the benchmark at one size and writes `reports/column.md` and `column.png` (and
/// `column_runout.png` when aspect ratios were run).
pub fn run(opts: &ColumnOptions) -> anyhow::Result<ColumnReport> {
    let (b, exp) = load()?;
    let size = b
        .sizes
        .get(&opts.size)
        .with_context(|| {
            format!(
                "no size `{}` in column.toml (sizes: {:?})",
                opts.size,
                b.sizes.keys().collect::<Vec<_>>()
            )
        })?
        .clone();
    let a0 = b.fill_height / b.tube_radius;
    let out = opts.out_dir.join(format!("column-{}", opts.size));
    let spec_for = |set: &str, seed: u64, aspect: f64, law: Law| RunSpec {
        size: opts.size.clone(),
        set: set.to_string(),
        seed,
        aspect,
        law,
        lift_speed: opts.lift_speed,
    };
    // The sweep (seed `sweep.seed`, the experiment's aspect ratio).
    let mut sweep = Vec::new();
    let want_sets = opts.sets.clone().unwrap_or_else(|| size.sets.clone());
    let needs_cal = want_sets
        .iter()
        .any(|k| b.sets.get(k).is_some_and(|s| s.from_sweep))
        || !opts
            .aspects
            .clone()
            .unwrap_or_else(|| size.aspects.clone())
            .is_empty();
    let do_sweep = opts.sweep.unwrap_or(size.sweep);
    if do_sweep || needs_cal {
        let sweep_size = if do_sweep {
            opts.size.clone()
        } else {
            // Use the sweep of the first size that runs one (the calibration is stated with
            // its size); it must have been run already.
            b.sizes
                .iter()
                .find(|(_, s)| s.sweep)
                .map(|(k, _)| k.clone())
                .context("no size in column.toml runs the sweep")?
        };
        for &mu in &b.sweep.friction {
            for &mu_r in &b.sweep.mu_r {
                for &e in &b.sweep.restitution {
                    let spec = RunSpec {
                        size: sweep_size.clone(),
                        set: "sweep".into(),
                        seed: b.sweep.seed,
                        aspect: a0,
                        law: Law {
                            friction: mu,
                            gammas: None,
                            restitution: Some(e),
                            mu_r: Some(mu_r),
                        },
                        lift_speed: opts.lift_speed,
                    };
                    let r = if do_sweep {
                        run_one(&b, &spec, opts.fresh, None, opts.progress)?
                    } else {
                        cached(&b, &spec).with_context(|| {
                            format!(
                                "the calibrated set needs the sweep at size `{sweep_size}`: run \
                                 `harness column --size {sweep_size}` first"
                            )
                        })?
                    };
                    sweep.push(r);
                }
            }
        }
    }
    let best = calibrated(&sweep, exp.final_diameter).map(|(l, _)| l);
    let seeds = opts.seeds.clone().unwrap_or_else(|| size.seeds.clone());
    let mut sets = Vec::new();
    for key in &want_sets {
        let s = b
            .sets
            .get(key)
            .with_context(|| format!("no set `{key}` in column.toml"))?;
        let law = law_of(s, best)?;
        let mut runs = Vec::new();
        for &seed in &seeds {
            runs.push(run_one(
                &b,
                &spec_for(key, seed, a0, law),
                opts.fresh,
                Some(&out),
                opts.progress,
            )?);
        }
        sets.push((key.clone(), law, runs));
    }
    let mut aspects = Vec::new();
    let aspect_list = opts.aspects.clone().unwrap_or_else(|| size.aspects.clone());
    if let Some(law) = best {
        for &a in &aspect_list {
            let mut runs = Vec::new();
            for &seed in &size.aspect_seeds {
                runs.push(run_one(
                    &b,
                    &spec_for("calibrated", seed, a, law),
                    opts.fresh,
                    Some(&out),
                    opts.progress,
                )?);
            }
            aspects.push((a, runs));
        }
    }
    let laws: Vec<(String, Law)> = sets.iter().map(|(k, l, _)| (k.clone(), *l)).collect();
    let peers = crate::column_peers::run(
        &b,
        &opts.size,
        &seeds,
        &laws,
        &opts.out_dir.join("peers"),
        opts.progress,
        opts.fresh && opts.peers,
        opts.peers,
    )?;
    let report = ColumnReport {
        sets,
        sweep,
        aspects,
        peers: Some(peers),
    };
    write_report(&b, &exp, opts, &report)?;
    Ok(report)
}

fn pct(x: f64) -> String {
    format!("{:+.1} %", 100.0 * x)
}

fn cm(x: f64) -> String {
    format!("{:.2}", 100.0 * x)
}

/// Writes the Markdown report and the figures.
fn write_report(
    b: &Benchmark,
    exp: &Experiment,
    opts: &ColumnOptions,
    rep: &ColumnReport,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(&opts.report_dir)?;
    let size = &b.sizes[&opts.size];
    let d_exp = exp.final_diameter;
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Sand-column collapse: DEM against the experiment (paper §4)\n"
    );
    let _ = writeln!(
        md,
        "Generated by `harness column --size {}{}` from {} on {}, {} threads. Do not edit: \
         rerun the command.\n",
        opts.size,
        opts.lift_speed
            .map_or(String::new(), |v| format!(" --lift-speed {v}")),
        version(),
        machine(),
        opts.threads
    );
    let _ = writeln!(md, "## Set-up\n");
    let _ = writeln!(
        md,
        "- Scene `{}` (SPEC §2 Table 2): tube of inner diameter {} cm, filled to {} cm; k_n = 10 MPa, \
         k_t = 2.86 MPa (LAMMPS Hertz units), ρ = 2650 kg/m³, size spread ±7.5 %, flat floor with \
         the grains' friction.",
        b.scene,
        cm(2.0 * b.tube_radius),
        cm(b.fill_height)
    );
    let _ = writeln!(
        md,
        "- Size `{}`: mean grain diameter d = {} mm (the paper's is 2 mm{}), dt = {:.1e} s. \
         R₀/d = {:.1}.",
        opts.size,
        size.diameter * 1000.0,
        if (size.diameter - 0.002).abs() > 1e-9 {
            "; a coarser grain is coarse-graining: it changes R₀/d and with it the physics, \
             so results at this size are not a resolution study of the paper's case"
        } else {
            ""
        },
        size.dt,
        b.tube_radius / size.diameter
    );
    let _ = writeln!(
        md,
        "- Preparation: a loose random fill to 2.5 h₀ settled under gravity in the tube with a \
         settling-only Stokes drag of {} Pa·s and the paper's contact law (μ = 0.5), trimmed to \
         h₀ and settled again; the same packing per seed for every parameter set and sweep point \
         (cached). Release: {}.",
        size.settle_drag,
        opts.lift_speed.map_or(
            "the tube is removed at t = 0 (the paper's model)".to_string(),
            |v| format!("the tube is lifted at {v} m/s (the experiment lifted it by hand)")
        )
    );
    let _ = writeln!(
        md,
        "- Measured every {} s (SPEC §4): D_h (base diameter from ring means of the deposit \
         height, rings of width d, threshold 0.5 d), D99, D_floor, D_max, height at the axis, \
         cone angle (fit over 0.2–0.8 of D_h/2). A run ends at rest (E_kin,trans/(N m g d) < 1e-6 \
         for 0.05 s) or at t = {} s.",
        b.sample_every, b.t_max
    );
    let _ = writeln!(
        md,
        "- Experiment ({}): final cone diameter **{} cm** — {}; uncertainty: {}. Compared with D_h; \
         the band used is ±{:.0} % (the issue's acceptance band, not an experimental error bar).\n",
        b.experiment,
        cm(d_exp),
        exp.source,
        exp.uncertainty,
        100.0 * exp.comparison_band
    );

    let _ = writeln!(md, "## Parameter sets\n");
    let _ = writeln!(md, "| set | contact law | source |");
    let _ = writeln!(md, "|---|---|---|");
    for (key, law, _) in &rep.sets {
        let s = &b.sets[key];
        let _ = writeln!(md, "| {} | {} | {} |", s.label, law.describe(), s.source);
    }
    let _ = writeln!(md);

    let _ = writeln!(
        md,
        "## Results at the experiment's aspect ratio (a = h₀/R₀ = {:.1})\n",
        b.fill_height / b.tube_radius
    );
    let _ = writeln!(
        md,
        "Means ± sample standard deviations over the seeds (packings); DEM trajectories are \
         chaotic beyond ~0.2 s, so only these are compared.\n"
    );
    let _ = writeln!(
        md,
        "| set | seeds | final D_h (cm) | error vs {} cm | D99 (cm) | D_floor (cm) | D_max (cm) | H (cm) | cone angle (°) | at rest | end time (s) |",
        cm(d_exp)
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
    for (key, _, runs) in &rep.sets {
        let f = |g: &dyn Fn(&RunResult) -> f64| mean_sd(&runs.iter().map(g).collect::<Vec<_>>());
        let dh = f(&|r| r.final_pile.d_h);
        let err = f(&|r| r.error(d_exp));
        let d99 = f(&|r| r.final_pile.d99);
        let dfl = f(&|r| r.final_pile.d_floor);
        let dmx = f(&|r| r.final_pile.d_max);
        let hh = f(&|r| r.final_pile.height_axis);
        let ang = f(&|r| r.final_pile.cone_angle_deg);
        let rest = runs.iter().filter(|r| r.at_rest).count();
        let tend = f(&|r| r.series.last().map_or(0.0, |s| s.time));
        let _ = writeln!(
            md,
            "| {} | {} | {} ± {} | {} ± {:.1} % | {} ± {} | {} ± {} | {} ± {} | {} ± {} | {:.1} ± {:.1} | {}/{} | {:.2} |",
            b.sets[key].label,
            runs.len(),
            cm(dh.0),
            cm(dh.1),
            pct(err.0),
            100.0 * err.1,
            cm(d99.0),
            cm(d99.1),
            cm(dfl.0),
            cm(dfl.1),
            cm(dmx.0),
            cm(dmx.1),
            cm(hh.0),
            cm(hh.1),
            ang.0,
            ang.1,
            rest,
            runs.len(),
            tend.0
        );
    }
    let _ = writeln!(md, "\n![D(t) and the final pile](column.png)\n");
    let _ = writeln!(md, "### Every run\n");
    let _ = writeln!(
        md,
        "| run | particles | steps | wall (s) | particle-steps/s | final D_h (cm) | error | cone (°) | energy residual | escaped |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
    for (_, _, runs) in &rep.sets {
        for r in runs {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {:.1} | {:.3e} | {} | {} | {:.1} | {:.1e} | {} |",
                r.spec.name(),
                r.particles,
                r.steps,
                r.wall_seconds,
                r.rate,
                cm(r.final_pile.d_h),
                pct(r.error(d_exp)),
                r.final_pile.cone_angle_deg,
                r.energy_residual_relative,
                r.escaped
            );
        }
    }
    let _ = writeln!(md);

    if !rep.sweep.is_empty() {
        let _ = writeln!(md, "## Calibration sweep (parameter set 3)\n");
        let sw = &rep.sweep[0].spec;
        let _ = writeln!(
            md,
            "Grid over μ × μ_r (EPSD2) × e at size `{}`, seed {}, the experiment's aspect ratio; \
             the set-3 law is the point whose final D_h is closest to {} cm. This is a \
             calibration on one number: it is tested by the other seeds and aspect ratios below, \
             not by this table.\n",
            sw.size,
            sw.seed,
            cm(d_exp)
        );
        let _ = writeln!(
            md,
            "| μ | μ_r | e | final D_h (cm) | error | D99 (cm) | cone (°) | at rest at (s) |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|---|---|");
        let best = calibrated(&rep.sweep, d_exp);
        for r in &rep.sweep {
            let l = r.spec.law;
            let mark = if best.is_some_and(|(bl, _)| bl == l) {
                " **(set 3)**"
            } else {
                ""
            };
            let _ = writeln!(
                md,
                "| {} | {} | {} | {}{} | {} | {} | {:.1} | {} |",
                l.friction,
                l.mu_r.unwrap_or(0.0),
                l.restitution.unwrap_or(0.0),
                cm(r.final_pile.d_h),
                mark,
                pct(r.error(d_exp)),
                cm(r.final_pile.d99),
                r.final_pile.cone_angle_deg,
                r.rest_time
                    .map_or("not at rest".into(), |t| format!("{t:.2}"))
            );
        }
        let _ = writeln!(md);
    }

    if !rep.aspects.is_empty() {
        let _ = writeln!(
            md,
            "## Other aspect ratios with set 3 fixed (predictions)\n"
        );
        let _ = writeln!(
            md,
            "Same grains, same tube radius R₀ = {} cm, fill h₀ = a R₀. Normalised runout \
             (R∞ − R₀)/R₀ with R∞ = D_h/2, against the experimental scaling of Lube, Huppert, \
             Sparks & Hallworth (J. Fluid Mech. 508, 2004) for axisymmetric columns: 1.24 a for \
             a < 1.7, 1.6 a^½ for a > 1.7.\n",
            cm(b.tube_radius)
        );
        let _ = writeln!(md, "| a | seeds | particles | final D_h (cm) | (R∞ − R₀)/R₀ | Lube et al. 2004 | cone (°) |");
        let _ = writeln!(md, "|---|---|---|---|---|---|---|");
        let mut pts = Vec::new();
        let mut all: Vec<(f64, Vec<&RunResult>)> = rep
            .aspects
            .iter()
            .map(|(a, r)| (*a, r.iter().collect()))
            .collect();
        if let Some((_, _, runs)) = rep.sets.iter().find(|(k, _, _)| b.sets[k].from_sweep) {
            all.push((b.fill_height / b.tube_radius, runs.iter().collect()));
        }
        all.sort_by(|x, y| x.0.total_cmp(&y.0));
        for (a, runs) in &all {
            let run_out: Vec<f64> = runs
                .iter()
                .map(|r| (0.5 * r.final_pile.d_h - b.tube_radius) / b.tube_radius)
                .collect();
            let (m, s) = mean_sd(&run_out);
            let dh = mean_sd(&runs.iter().map(|r| r.final_pile.d_h).collect::<Vec<_>>());
            let ang = mean_sd(
                &runs
                    .iter()
                    .map(|r| r.final_pile.cone_angle_deg)
                    .collect::<Vec<_>>(),
            );
            let law = if *a < 1.7 { 1.24 * a } else { 1.6 * a.sqrt() };
            let _ = writeln!(
                md,
                "| {a} | {} | {} | {} ± {} | {:.2} ± {:.2} | {:.2} | {:.1} |",
                runs.len(),
                runs.first().map_or(0, |r| r.particles),
                cm(dh.0),
                cm(dh.1),
                m,
                s,
                law,
                ang.0
            );
            pts.push((*a, m, s));
        }
        let rel: Vec<f64> = pts
            .iter()
            .map(|&(a, m, _)| {
                let law = if a < 1.7 { 1.24 * a } else { 1.6 * a.sqrt() };
                (m - law) / law
            })
            .collect();
        if !rel.is_empty() {
            let (lo, hi) = rel
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(x, y), &v| {
                    (x.min(v), y.max(v))
                });
            let _ = writeln!(
                md,
                "\nAgainst the scaling law the DEM runouts differ by {} to {} over these aspect \
                 ratios. The law is a fit to many materials and tube sizes (their spread about it \
                 is ~10–20 %), not to the paper's sand.",
                pct(lo),
                pct(hi)
            );
        }
        runout_figure(
            &opts.report_dir.join("column_runout"),
            &[RunoutSeries {
                label: "geoflow DEM, set 3".into(),
                points: pts,
            }],
        )?;
        let _ = writeln!(md, "\n![runout against aspect ratio](column_runout.png)\n");
    }

    // Sizes: every size with cached runs of the first seed of the sets named here.
    let _ = writeln!(md, "## Cost by size\n");
    let _ = writeln!(
        md,
        "Every size of column.toml for which a run of these parameter sets exists (cached or \
         run now), first seed.\n"
    );
    let _ = writeln!(md, "| size | d (mm) | set | particles | steps | wall (s) | particle-steps/s | final D_h (cm) | error | cone (°) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
    for (sname, sspec) in &b.sizes {
        for (key, law, _) in &rep.sets {
            let seed = sspec.seeds.first().copied().unwrap_or(1);
            let spec = RunSpec {
                size: sname.clone(),
                set: key.clone(),
                seed,
                aspect: b.fill_height / b.tube_radius,
                law: *law,
                lift_speed: opts.lift_speed,
            };
            if let Some(r) = cached(b, &spec) {
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {} | {} | {:.1} | {:.3e} | {} | {} | {:.1} |",
                    sname,
                    sspec.diameter * 1000.0,
                    b.sets[key].label,
                    r.particles,
                    r.steps,
                    r.wall_seconds,
                    r.rate,
                    cm(r.final_pile.d_h),
                    pct(r.error(d_exp)),
                    r.final_pile.cone_angle_deg
                );
            }
        }
    }
    // The same set at other sizes: does the result carry across grain sizes?
    for (sname, sspec) in &b.sizes {
        if *sname == opts.size {
            continue;
        }
        for (key, law, runs) in &rep.sets {
            let seed = sspec.seeds.first().copied().unwrap_or(1);
            let spec = RunSpec {
                size: sname.clone(),
                set: key.clone(),
                seed,
                aspect: b.fill_height / b.tube_radius,
                law: *law,
                lift_speed: opts.lift_speed,
            };
            let (Some(other), Some(here)) = (cached(b, &spec), runs.first()) else {
                continue;
            };
            let _ = writeln!(
                md,
                "\nSet {} at size `{sname}` (d = {} mm, R₀/d = {:.0}, {} spheres): final D_h {} cm \
                 ({} against the experiment) where this size (d = {} mm, R₀/d = {:.0}) gives {} cm \
                 (first seed). {}",
                b.sets[key].label,
                sspec.diameter * 1000.0,
                b.tube_radius / sspec.diameter,
                other.particles,
                cm(other.final_pile.d_h),
                pct(other.error(d_exp)),
                size.diameter * 1000.0,
                b.tube_radius / size.diameter,
                cm(here.final_pile.d_h),
                if (other.final_pile.d_h - here.final_pile.d_h).abs() > 0.05 * here.final_pile.d_h {
                    "The runout depends on the grain size at fixed μ, μ_r and e (coarse-graining \
                     changes the physics, not only the resolution): values calibrated at one R₀/d \
                     do not carry to another, and a calibration for the paper's grains needs runs \
                     at their size."
                } else {
                    "The result carries across these grain sizes within 5 %."
                }
            );
        }
    }
    // Sizes without a run: the work they need, at the throughput measured here.
    let measured: Vec<&RunResult> = rep.sets.iter().flat_map(|(_, _, r)| r.iter()).collect();
    if let Some(first) = measured.first() {
        let rate = mean_sd(&measured.iter().map(|r| r.rate).collect::<Vec<_>>()).0;
        let t_end = mean_sd(
            &measured
                .iter()
                .map(|r| r.series.last().map_or(0.0, |s| s.time))
                .collect::<Vec<_>>(),
        )
        .0;
        let settle_t = first.settle.1.max(1.0);
        for (sname, sspec) in &b.sizes {
            let have = rep.sets.iter().any(|(key, law, _)| {
                cached(
                    b,
                    &RunSpec {
                        size: sname.clone(),
                        set: key.clone(),
                        seed: sspec.seeds.first().copied().unwrap_or(1),
                        aspect: b.fill_height / b.tube_radius,
                        law: *law,
                        lift_speed: opts.lift_speed,
                    },
                )
                .is_some()
            });
            if have {
                continue;
            }
            let n = first.particles as f64 * (size.diameter / sspec.diameter).powi(3);
            let run_steps = t_end / sspec.dt;
            // Settling: the loose fill holds about as many spheres as the column, over the
            // same simulated settling time as here.
            let settle_steps = settle_t / sspec.dt;
            let work = n * (run_steps + settle_steps);
            let _ = writeln!(
                md,
                "\nSize `{sname}` (d = {} mm) has not been run on this machine: ~{:.0} spheres, \
                 ~{:.2e} steps of release to t = {t_end:.2} s and ~{:.2e} of settling \
                 ({settle_t:.1} s simulated), {:.2e} particle-steps in all; at the \
                 {:.2e} particle-steps/s measured here (`{}` size, {} threads; the 50,000-sphere \
                 rate of `reports/bench.md` is the better guide for large runs) that is about \
                 **{:.0} minutes** (extrapolated, not measured).",
                sspec.diameter * 1000.0,
                n,
                run_steps,
                settle_steps,
                work,
                rate,
                opts.size,
                opts.threads,
                work / rate / 60.0
            );
        }
    }
    let _ = writeln!(md);
    if let Some(peers) = &rep.peers {
        md.push_str(&crate::column_peers::markdown(peers, opts.peers));
        let curves = crate::column_peers::curves(peers);
        if !curves.is_empty() {
            crate::plot_column::peers_figure(&opts.report_dir.join("column_peers"), &curves)?;
            let _ = writeln!(md, "![D99 of geoflow and the peers](column_peers.png)\n");
        }
    }
    let _ = writeln!(md, "## Reading\n");
    let _ = writeln!(md, "{}", reading(b, exp, rep));

    // Figure.
    let mut curves = Vec::new();
    for (g, (key, _, runs)) in rep.sets.iter().enumerate() {
        for (k, r) in runs.iter().enumerate() {
            curves.push(Curve {
                label: (k == 0).then(|| b.sets[key].label.clone()),
                group: g,
                points: r.series.iter().map(|s| (s.time, s.d_h, s.d99)).collect(),
            });
        }
    }
    let pile_run = rep
        .sets
        .iter()
        .rev()
        .find_map(|(k, _, runs)| runs.first().map(|r| (k, r)));
    let pile = pile_run.map_or_else(PileView::default, |(k, r)| PileView {
        title: format!(
            "{}, seed {}, t = {:.2} s",
            b.sets[k].label,
            r.spec.seed,
            r.series.last().map_or(0.0, |s| s.time)
        ),
        spheres: r.spheres.clone(),
        half_width: 0.25,
    });
    column_figure(
        &opts.report_dir.join("column"),
        &curves,
        d_exp,
        b.t_max,
        &pile,
    )?;
    crate::run::write_text(&opts.report_dir.join("column.md"), &md)
}

/// The honest reading of the results, from the numbers.
fn reading(b: &Benchmark, exp: &Experiment, rep: &ColumnReport) -> String {
    let d_exp = exp.final_diameter;
    let mut s = String::new();
    for (key, _, runs) in &rep.sets {
        let set = &b.sets[key];
        let dh = mean_sd(&runs.iter().map(|r| r.final_pile.d_h).collect::<Vec<_>>());
        let rest = runs.iter().filter(|r| r.at_rest).count();
        let err = (dh.0 - d_exp) / d_exp;
        let _ = write!(
            s,
            "- **{}**: final D_h {} ± {} cm ({} against the experiment), {} of {} runs at rest. ",
            set.label,
            cm(dh.0),
            cm(dh.1),
            pct(err),
            rest,
            runs.len()
        );
        if rest < runs.len() {
            let _ = write!(
                s,
                "Runs not at rest were stopped at t = {} s and their D is a lower bound of a \
                 pile still spreading; ",
                b.t_max
            );
        }
        if set.gamma_n.is_some() {
            let _ = write!(
                s,
                "with the paper's γ's read in LAMMPS units the contact damping ratio is ~1e-9, \
                 so the only losses are friction: smooth spheres without rolling resistance keep \
                 rolling outward (as LAMMPS and LIGGGHTS do on this case), and the paper's \
                 agreement with the experiment cannot be reproduced from Table 2 alone."
            );
        } else if set.from_sweep {
            let _ = write!(
                s,
                "This law was fitted to the one experimental number; its agreement at the other \
                 seeds is the test, and the aspect-ratio runs are its predictions."
            );
        } else {
            let _ = write!(
                s,
                "Rolling resistance stands in for the grains' angularity, which spheres lack; \
                 the values are generic published sand values, not measured on the paper's sand."
            );
        }
        if (err.abs()) <= exp.comparison_band {
            let _ = write!(s, " Within the ±{:.0} % band.", 100.0 * exp.comparison_band);
        } else {
            let _ = write!(
                s,
                " Outside the ±{:.0} % band.",
                100.0 * exp.comparison_band
            );
        }
        s.push('\n');
    }
    if !rep.sweep.is_empty() {
        let dh: Vec<f64> = rep.sweep.iter().map(|r| r.final_pile.d_h).collect();
        let (lo, hi) = dh
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        let ang: Vec<f64> = rep
            .sweep
            .iter()
            .map(|r| r.final_pile.cone_angle_deg)
            .collect();
        let (alo, ahi) = ang
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        let _ = writeln!(
            s,
            "- Over the whole sweep the final D_h spans only {}–{} cm ({} to {}) while the cone \
             angle spans {alo:.1}–{ahi:.1}°: the base diameter is a weak test of the contact law, \
             and several laws fit the one experimental number about equally well. The cone angle \
             (not reported by the paper) and the aspect-ratio runs discriminate more.",
            cm(lo),
            cm(hi),
            pct((lo - d_exp) / d_exp),
            pct((hi - d_exp) / d_exp)
        );
    }
    let escaped: usize = rep
        .sets
        .iter()
        .flat_map(|(_, _, r)| r.iter())
        .map(|r| r.escaped)
        .sum();
    if escaped > 0 {
        let _ = writeln!(
            s,
            "- {escaped} spheres in all left the scene's ±50 cm domain (see the run table): \
             free-rolling spheres of the runs that never come to rest. They are strays, not part \
             of the body the diameters are measured on; D_max and D_floor follow them."
        );
    }
    let _ = writeln!(
        s,
        "- The experiment's tube was lifted by hand, and its friction on the sand is the paper's \
         own explanation of the remaining difference; `--lift-speed V` runs that variant. The \
         experiment's single number has no stated uncertainty, and the sand's grain size and \
         shape are not given, so a match within a few per cent says little about the contact \
         law by itself."
    );
    s
}
