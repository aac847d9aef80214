//! `harness cost fig3|column`: what accuracy costs in time, for the DEM and the CIP.
//!
//! Each ladder of `data/benchmarks/cost.toml` varies one resolution knob of one method, every
//! other knob at the base size of the benchmark: the DEM time step as a fraction of the scene's
//! hard (damped velocity-Verlet) limit, the grain diameter (coarse-graining: R₀/d and the
//! packing change with it, so the physics does, and the report says so), the CIP cell size and
//! CFL number. The neighbour skin is a cost knob only: its runs must give bit-identical
//! profiles, and the report shows whether they do.
//!
//! Every run records wall time (the run after release; settling is shared and excluded),
//! particle-steps or cell-steps, peak resident memory (`VmHWM` after a reset through
//! `/proc/self/clear_refs`), the load average before and after, and two errors kept apart: the
//! discretisation error against the finest rung of the same ladder (same seed; the seed-mean
//! where that rung has fewer seeds) and the model error against the best reference there is
//! (Figure 3: the other method's finest run — the paper compares the two and no experiment
//! exists; the column: the experiment's final diameter). Figure 3 errors are SPEC §4's (front
//! advance error, profile L1 error of the change, IoU of the changed region) at one time; the
//! column's the relative difference of the final base diameter D_h.
//!
//! From the rungs: the observed order of convergence (least-squares slope of log mean error
//! against log knob, the finest rung excluded since its error is zero by definition), the Pareto
//! front of error against wall time per method, and the recommendation — the cheapest rung of a
//! ladder whose mean + one standard deviation of discretisation error is within
//! `recommend_within` — checked by a DEM run at the recommended time step with a seed no rung
//! uses (a new packing, never taken from the cache) against that seed's finest-rung run.
//!
//! Every run is cached by its scene text (and the physics revisions), so a report is rebuilt
//! without redoing finished runs, and an interrupted sweep resumes where it stopped. Each
//! invocation rewrites the whole `reports/cost.md`: the case it did not run is rebuilt from the
//! cache alone (a missing run is reported as missing, not run).

use crate::cache;
use crate::column;
use crate::fig3::{self, CipParams, CipRun, DemParams, DemRun, DemScenes, SizeSpec};
use crate::metrics::{scores, Profile, Scores};
use crate::run::{machine, version, write_text};
use crate::scene::{set_key as set, Scene};
use anyhow::Context;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Bumped when what a cached cost run holds changes.
const COST_CACHE_REVISION: u32 = 1;

/// The ladders of one Figure 3 size (`[fig3.<size>]` of `cost.toml`).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Fig3Ladders {
    /// The fig3.toml size every non-varied knob is taken from.
    pub base_size: String,
    /// The scored snapshot time (s); the runs end there.
    pub time: f64,
    /// Seeds (packings) of every DEM rung.
    pub seeds: Vec<u64>,
    /// The seed of the recommendation's check run (no rung uses it).
    pub check_seed: u64,
    /// DEM time step as a fraction of the scene's hard limit.
    pub dt_fractions: Vec<f64>,
    /// DEM grain diameters (m).
    pub diameters: Vec<f64>,
    /// CIP cell sizes (m).
    pub cip_dx: Vec<f64>,
    /// CIP CFL numbers (at the base cell size).
    pub cip_cfl: Vec<f64>,
    /// Neighbour skins (× mean diameter), a cost knob only.
    pub skins: Vec<f64>,
    /// The recommendation's bound on the discretisation error.
    pub recommend_within: f64,
    /// Said in the report (what the ladders leave out and why).
    #[serde(default)]
    pub notes: Vec<String>,
}

/// The ladders of one column size (`[column.<size>]`).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ColumnLadders {
    /// The column.toml size every non-varied knob is taken from.
    pub base_size: String,
    /// The parameter set of column.toml (its law).
    pub set: String,
    /// Seeds (packings) of every rung.
    pub seeds: Vec<u64>,
    /// The seed of the recommendation's check run.
    pub check_seed: u64,
    /// DEM time step as a fraction of the scene's hard limit.
    pub dt_fractions: Vec<f64>,
    /// Grain diameters (m).
    pub diameters: Vec<f64>,
    /// Fewer seeds for some diameters (keys: the diameter in m, as text).
    #[serde(default)]
    pub diameter_seeds: BTreeMap<String, Vec<u64>>,
    /// Neighbour skins (× mean diameter).
    pub skins: Vec<f64>,
    /// The recommendation's bound on the discretisation error.
    pub recommend_within: f64,
    /// Said in the report.
    #[serde(default)]
    pub notes: Vec<String>,
}

/// `data/benchmarks/cost.toml`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CostSpec {
    /// Figure 3 ladders by size.
    pub fig3: BTreeMap<String, Fig3Ladders>,
    /// Column ladders by size.
    pub column: BTreeMap<String, ColumnLadders>,
}

/// Loads `data/benchmarks/cost.toml`.
pub fn load() -> anyhow::Result<CostSpec> {
    let p = fig3::root().join("data/benchmarks/cost.toml");
    let text = std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
    let s: CostSpec = toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?;
    for (k, l) in &s.fig3 {
        for (what, v) in [
            ("dt_fractions", &l.dt_fractions),
            ("diameters", &l.diameters),
            ("cip_dx", &l.cip_dx),
            ("cip_cfl", &l.cip_cfl),
        ] {
            check_ladder(&format!("fig3.{k}.{what}"), v)?;
        }
    }
    for (k, l) in &s.column {
        check_ladder(&format!("column.{k}.dt_fractions"), &l.dt_fractions)?;
        check_ladder(&format!("column.{k}.diameters"), &l.diameters)?;
    }
    Ok(s)
}

fn check_ladder(what: &str, v: &[f64]) -> anyhow::Result<()> {
    if v.len() < 2 || v.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
        anyhow::bail!(
            "cost.toml: `{what}` must list at least two positive finite rungs, got {v:?}"
        );
    }
    Ok(())
}

/// Which method a run is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Method {
    /// geoflow's DEM.
    Dem,
    /// The CIP reference.
    Cip,
}

/// The knob a ladder varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Knob {
    /// DEM dt / the hard limit.
    DtFraction,
    /// DEM grain diameter (m): coarse-graining.
    Diameter,
    /// CIP cell size (m).
    CellSize,
    /// CIP CFL number.
    Cfl,
    /// Neighbour skin (× d): cost only.
    Skin,
}

impl Knob {
    /// How the report names the ladder.
    pub fn label(self) -> &'static str {
        match self {
            Knob::DtFraction => "DEM time step (dt / dt_limit)",
            Knob::Diameter => "DEM grain diameter d (m) — coarse-graining",
            Knob::CellSize => "CIP cell size Δx (m)",
            Knob::Cfl => "CIP CFL number",
            Knob::Skin => "DEM neighbour skin (× d) — cost only",
        }
    }

    /// Short name (figure legends, run names).
    pub fn short(self) -> &'static str {
        match self {
            Knob::DtFraction => "DEM dt",
            Knob::Diameter => "DEM d",
            Knob::CellSize => "CIP dx",
            Knob::Cfl => "CIP CFL",
            Knob::Skin => "DEM skin",
        }
    }

    /// The method the knob belongs to.
    pub fn method(self) -> Method {
        match self {
            Knob::CellSize | Knob::Cfl => Method::Cip,
            _ => Method::Dem,
        }
    }
}

/// The errors of one run against one reference.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct Errors {
    /// The error the ladders are ranked by: Figure 3 the profile error, the column |ΔD_h|/D_h.
    pub primary: f64,
    /// Figure 3: the front advance error.
    pub front: Option<f64>,
    /// Figure 3: the IoU of the changed region.
    pub iou: Option<f64>,
    /// Column: the signed relative D_h difference.
    pub signed: Option<f64>,
}

impl Errors {
    fn of_scores(s: &Scores) -> Self {
        Errors {
            primary: s.profile_error,
            front: Some(s.front_advance_error),
            iou: Some(s.iou_changed),
            signed: None,
        }
    }

    fn relative(value: f64, reference: f64) -> Self {
        let e = (value - reference) / reference;
        Errors {
            primary: e.abs(),
            front: None,
            iou: None,
            signed: Some(e),
        }
    }
}

/// One run of a ladder.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Point {
    /// The ladder's knob.
    pub knob: Knob,
    /// The rung's value of the knob.
    pub value: f64,
    /// The seed (DEM), none for the CIP.
    pub seed: Option<u64>,
    /// Time step (s): DEM the run's, CIP the mean.
    pub dt: f64,
    /// Particles or cells.
    pub size: usize,
    /// Steps after release.
    pub steps: u64,
    /// Particle-steps or cell-steps.
    pub work: f64,
    /// Wall seconds of the run.
    pub wall: f64,
    /// Peak resident memory (MiB); NaN where not measured by this harness (taken from
    /// another command's cache).
    pub peak_mib: f64,
    /// Load average before and after the run.
    pub load: [f64; 2],
    /// From the cache.
    pub cached: bool,
    /// Against the finest rung.
    pub disc: Option<Errors>,
    /// Against the reference.
    pub model: Option<Errors>,
    /// Why the run failed (an unstable rung), if it did.
    pub failed: Option<String>,
    /// Not in the cache and not run (a report rebuilt from the cache alone).
    pub missing: bool,
}

/// Mean and sample standard deviation of the finite values (NaN, NaN when none).
fn mean_sd(v: impl Iterator<Item = f64>) -> (f64, f64, usize) {
    let v: Vec<f64> = v.filter(|x| x.is_finite()).collect();
    let (m, s) = column::mean_sd(&v);
    (m, s, v.len())
}

/// One rung: the seeds' mean and spread.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Rung {
    /// Knob value.
    pub value: f64,
    /// Runs that finished.
    pub runs: usize,
    /// Runs that failed (an unstable rung).
    pub failed: usize,
    /// Runs not in the cache (a cache-only rebuild).
    pub missing: usize,
    /// Particles or cells (mean).
    pub size: f64,
    /// Mean time step (s).
    pub dt: f64,
    /// Mean wall s and its sd.
    pub wall: (f64, f64),
    /// Mean particle- or cell-steps.
    pub work: f64,
    /// Largest peak memory (MiB).
    pub peak_mib: f64,
    /// Discretisation error (primary): mean, sd.
    pub disc: (f64, f64),
    /// Model error (primary): mean, sd.
    pub model: (f64, f64),
    /// Figure 3 front and IoU against the reference (model): means.
    pub model_front: f64,
    /// Mean IoU against the reference.
    pub model_iou: f64,
    /// Column: mean signed model error.
    pub model_signed: f64,
    /// Any run on a loaded machine (load average above the core count).
    pub loaded: bool,
}

/// A ladder summarised.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Ladder {
    /// The knob.
    pub knob: Knob,
    /// Rungs, coarsest (cheapest) first.
    pub rungs: Vec<Rung>,
    /// Observed order: slope of log(mean disc. error) against log(knob value).
    pub order: Option<f64>,
    /// Index into `rungs` of the recommendation.
    pub recommended: Option<usize>,
}

fn cores() -> f64 {
    std::thread::available_parallelism().map_or(1, |n| n.get()) as f64
}

/// A run timed while the 1-minute load average (its own threads included) was above the core
/// count by more than half a core: something else was running.
fn is_loaded(load: &[f64; 2]) -> bool {
    load.iter().any(|&l| l > cores() + 0.5)
}

fn summarise(knob: Knob, points: &[Point], within: f64) -> Ladder {
    let mut values: Vec<f64> = points
        .iter()
        .filter(|p| p.knob == knob)
        .map(|p| p.value)
        .collect();
    // Coarsest first: larger value = coarser for every knob.
    values.sort_by(|a, b| b.total_cmp(a));
    values.dedup();
    let rungs: Vec<Rung> = values
        .iter()
        .map(|&v| {
            let ps: Vec<&Point> = points
                .iter()
                .filter(|p| p.knob == knob && p.value == v)
                .collect();
            let ok: Vec<&&Point> = ps
                .iter()
                .filter(|p| p.failed.is_none() && !p.missing)
                .collect();
            let (wall, wall_sd, _) = mean_sd(ok.iter().map(|p| p.wall));
            let (disc, disc_sd, _) = mean_sd(ok.iter().filter_map(|p| p.disc.map(|e| e.primary)));
            let (model, model_sd, _) =
                mean_sd(ok.iter().filter_map(|p| p.model.map(|e| e.primary)));
            Rung {
                value: v,
                runs: ok.len(),
                failed: ps.iter().filter(|p| p.failed.is_some()).count(),
                missing: ps.iter().filter(|p| p.missing).count(),
                size: mean_sd(ok.iter().map(|p| p.size as f64)).0,
                dt: mean_sd(ok.iter().map(|p| p.dt)).0,
                wall: (wall, wall_sd),
                work: mean_sd(ok.iter().map(|p| p.work)).0,
                peak_mib: ok
                    .iter()
                    .map(|p| p.peak_mib)
                    .filter(|m| m.is_finite())
                    .fold(f64::NAN, f64::max),
                disc: (disc, disc_sd),
                model: (model, model_sd),
                model_front: mean_sd(ok.iter().filter_map(|p| p.model.and_then(|e| e.front))).0,
                model_iou: mean_sd(ok.iter().filter_map(|p| p.model.and_then(|e| e.iou))).0,
                model_signed: mean_sd(ok.iter().filter_map(|p| p.model.and_then(|e| e.signed))).0,
                loaded: ok.iter().any(|p| is_loaded(&p.load)),
            }
        })
        .collect();
    // Order: the rungs with a positive error, the finest (the reference) excluded.
    let fit: Vec<(f64, f64)> = rungs
        .iter()
        .take(rungs.len().saturating_sub(1))
        .filter(|r| r.disc.0 > 0.0 && r.disc.0.is_finite())
        .map(|r| (r.value.ln(), r.disc.0.ln()))
        .collect();
    let order = slope(&fit);
    // The finest rung is the reference (error 0 by definition): only a coarser one can be
    // recommended.
    let recommended = if knob == Knob::Skin {
        None
    } else {
        rungs
            .iter()
            .enumerate()
            .take(rungs.len().saturating_sub(1))
            .filter(|(_, r)| r.runs > 0 && r.failed == 0 && r.missing == 0)
            .filter(|(_, r)| {
                let sd = if r.disc.1.is_finite() { r.disc.1 } else { 0.0 };
                r.disc.0.is_finite() && r.disc.0 + sd <= within
            })
            .min_by(|a, b| a.1.wall.0.total_cmp(&b.1.wall.0))
            .map(|(i, _)| i)
    };
    Ladder {
        knob,
        rungs,
        order,
        recommended,
    }
}

/// Least-squares slope of y on x (None with fewer than two points).
pub fn slope(p: &[(f64, f64)]) -> Option<f64> {
    if p.len() < 2 {
        return None;
    }
    let n = p.len() as f64;
    let mx = p.iter().map(|q| q.0).sum::<f64>() / n;
    let my = p.iter().map(|q| q.1).sum::<f64>() / n;
    let sxx: f64 = p.iter().map(|q| (q.0 - mx).powi(2)).sum();
    let sxy: f64 = p.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Indices of the Pareto-optimal points (no other point is both cheaper and more accurate),
/// cheapest first.
pub fn pareto(points: &[(f64, f64)]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..points.len())
        .filter(|&i| points[i].0.is_finite() && points[i].1.is_finite())
        .collect();
    idx.sort_by(|&a, &b| {
        points[a]
            .0
            .total_cmp(&points[b].0)
            .then(points[a].1.total_cmp(&points[b].1))
    });
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    for i in idx {
        if points[i].1 < best {
            best = points[i].1;
            front.push(i);
        }
    }
    front
}

/// The check of the recommendation: a run with a new seed.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Check {
    /// The knob and value checked.
    pub knob: Knob,
    /// Value of the recommended rung.
    pub value: f64,
    /// The new seed.
    pub seed: u64,
    /// Its discretisation error against its own finest-rung run.
    pub disc: f64,
    /// Its model error.
    pub model: f64,
    /// The bound stated.
    pub within: f64,
    /// Wall seconds of the check run.
    pub wall: f64,
    /// Lands within the bound.
    pub passed: bool,
}

/// What one `harness cost` case measured.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CaseReport {
    /// `fig3` or `column`.
    pub case: String,
    /// The cost.toml size.
    pub size: String,
    /// Every run.
    pub points: Vec<Point>,
    /// The ladders.
    pub ladders: Vec<Ladder>,
    /// Skin runs bit-identical to the base run (None: not all there).
    pub skin_identical: Option<bool>,
    /// The check of the DEM time-step recommendation.
    pub check: Option<Check>,
    /// Why there is no check, if there is none.
    pub no_check: Option<String>,
    /// The settings the ladders share (for the report).
    pub setup: Vec<String>,
}

impl CaseReport {
    /// Runs missing from the cache (a cache-only rebuild).
    pub fn missing(&self) -> usize {
        self.points.iter().filter(|p| p.missing).count()
    }
}

/// Options of `harness cost`.
#[derive(Clone, Debug)]
pub struct CostOptions {
    /// cost.toml size (`ci`, `default`).
    pub size: String,
    /// Folder for cost.md and the figures.
    pub report_dir: PathBuf,
    /// Progress bars.
    pub progress: bool,
    /// Ignore cached runs (they are still written).
    pub fresh: bool,
    /// Run again the cached runs that were timed on a loaded machine (load average above the
    /// core count), so that the report's wall times are a quiet machine's.
    pub rerun_loaded: bool,
}

#[derive(Serialize, Deserialize)]
struct Cached<T> {
    run: T,
    elapsed: f64,
    peak_mib: f64,
    load: [f64; 2],
}

impl<T> Cached<T> {
    /// The run and what was measured about it.
    fn split(self) -> (T, Cached<()>) {
        let meta = Cached {
            run: (),
            elapsed: self.elapsed,
            peak_mib: self.peak_mib,
            load: self.load,
        };
        (self.run, meta)
    }
}

/// The check of the recommendation of the time-step ladder `dtl` (or why there is none): a
/// run with the new seed `seed` at the recommended fraction, never from the cache
/// (`run(fraction, fresh)`), and that seed's run at the finest fraction; `errs(rec, fin)` gives
/// the recommended run's (discretisation, model) errors.
fn check_run<V>(
    case: &str,
    dtl: &Ladder,
    seed: u64,
    within: f64,
    fresh: bool,
    cache_only: bool,
    mut run: impl FnMut(f64, bool) -> anyhow::Result<Raw<V>>,
    errs: impl Fn(&V, &V) -> (f64, f64),
) -> anyhow::Result<(Option<Check>, Option<String>)> {
    let Some(i) = dtl.recommended else {
        return Ok((
            None,
            Some(
                "no time step coarser than the finest is within the bound: there is no cheaper \
                 setting to check"
                    .into(),
            ),
        ));
    };
    let (f, finest) = (dtl.rungs[i].value, dtl.rungs[dtl.rungs.len() - 1].value);
    // Never from the cache: the check is a new run (it is still stored). A cache-only
    // rebuild shows the last one.
    let rec = run(f, !cache_only)?;
    let fin = run(finest, fresh)?;
    Ok(match (&rec.v, &fin.v) {
        (Some(a), Some(b)) => {
            let (disc, model) = errs(a, b);
            (
                Some(Check {
                    knob: Knob::DtFraction,
                    value: f,
                    seed,
                    disc,
                    model,
                    within,
                    wall: rec.point.wall,
                    passed: disc <= within,
                }),
                None,
            )
        }
        _ => (
            None,
            Some(match (&rec.point.failed, &fin.point.failed) {
                (Some(m), _) | (_, Some(m)) => format!("the check run failed: {m}"),
                _ => format!("the check runs are not in the cache: run `harness cost {case}`"),
            }),
        ),
    })
}

fn cost_dir() -> PathBuf {
    cache::cache_dir().join("cost-runs")
}

/// Resets the process's peak resident set (Linux `clear_refs` 5); false where unsupported.
fn reset_peak() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// Runs `f` measured (wall, peak memory, load), or loads it from `file`. `cache_only`: a
/// missing run is `Ok(None)`.
fn measured<T: Serialize + serde::de::DeserializeOwned>(
    file: &Path,
    fresh: bool,
    rerun_loaded: bool,
    cache_only: bool,
    label: &str,
    f: impl FnOnce() -> anyhow::Result<T>,
) -> anyhow::Result<Option<(Cached<T>, bool)>> {
    if !fresh {
        if let Some(c) = cache::load::<Cached<T>>(file) {
            if cache_only || !(rerun_loaded && is_loaded(&c.load)) {
                return Ok(Some((c, true)));
            }
            eprintln!(
                "  {label}: timed on a loaded machine (load {:.2} → {:.2}), again",
                c.load[0], c.load[1]
            );
        }
    }
    if cache_only {
        return Ok(None);
    }
    let load0 = crate::bench::load_average();
    let reset = reset_peak();
    let start = Instant::now();
    let run = f()?;
    let elapsed = start.elapsed().as_secs_f64();
    let peak = if reset {
        crate::bench::peak_rss_mib()
    } else {
        f64::NAN
    };
    let c = Cached {
        run,
        elapsed,
        peak_mib: peak,
        load: [load0, crate::bench::load_average()],
    };
    cache::store(file, &c)?;
    eprintln!("  {label}: {elapsed:.1} s");
    Ok(Some((c, false)))
}

/// A failed run is kept in the cache too (an unstable rung stays unstable), as its message.
#[derive(Clone, Debug, Serialize, Deserialize)]
enum Outcome<T> {
    Done(T),
    Failed(String),
}

fn outcome<T>(r: anyhow::Result<T>) -> anyhow::Result<Outcome<T>> {
    match r {
        Ok(v) => Ok(Outcome::Done(v)),
        // Only a failure of the simulation itself is a result (an unstable rung); a bad
        // scene or an I/O error stops the sweep.
        Err(e) if is_simulation_failure(&e) => Ok(Outcome::Failed(format!("{e:#}"))),
        Err(e) => Err(e),
    }
}

fn is_simulation_failure(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<dem_core::DemError>().is_some()
            || c.downcast_ref::<cip_reference::CipError>().is_some()
    })
}

/// The hard time-step limit of the run scene of grain `d` and `seed`, built once (`build`).
fn limit_of(
    limits: &mut BTreeMap<(u64, u64), f64>,
    d: f64,
    seed: u64,
    build: impl FnOnce() -> anyhow::Result<f64>,
) -> anyhow::Result<f64> {
    let key = (d.to_bits(), seed);
    if let Some(&l) = limits.get(&key) {
        return Ok(l);
    }
    let l = build()?;
    limits.insert(key, l);
    Ok(l)
}

fn rel_close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

fn diameter_tag(d: f64) -> String {
    format!("{}", (d * 1e6).round() / 1e6)
}

// ---------------------------------------------------------------------------------------
// Figure 3
// ---------------------------------------------------------------------------------------

struct Fig3Runner<'a> {
    b: fig3::Benchmark,
    l: &'a Fig3Ladders,
    base: SizeSpec,
    dp: DemParams,
    cp: CipParams,
    /// The base CIP scene's (CFL number, dt cap).
    cip_base: (f64, f64),
    /// The hard time-step limit of each (grain diameter bits, seed).
    limits: BTreeMap<(u64, u64), f64>,
    opts: &'a CostOptions,
    cache_only: bool,
}

/// A run of one rung: its outcome, what was measured about it and whether it came from the
/// cache (None: not in the cache, in a cache-only rebuild).
type Out<T> = Option<(Outcome<T>, Cached<()>, bool)>;
type DemOut = Out<DemRun>;
type CipOut = Out<CipRun>;

impl Fig3Runner<'_> {
    /// The fig3.toml size of diameter `d`: the benchmark's own where one has it (its caches
    /// then serve), else one derived from the base size (dt ∝ d, settling damping ∝ d^-1.5,
    /// between the benchmark's sizes' values).
    fn size_for(&mut self, d: f64) -> String {
        if let Some((k, _)) = self
            .b
            .sizes
            .iter()
            .find(|(_, s)| rel_close(s.dem_diameter, d))
        {
            return k.clone();
        }
        let name = format!("cost-d{}", diameter_tag(d));
        let r = d / self.base.dem_diameter;
        self.b.sizes.insert(
            name.clone(),
            SizeSpec {
                dem_diameter: d,
                dem_dt: self.base.dem_dt * r,
                settle_gamma_n: self.base.settle_gamma_n * r.powf(-1.5),
                cip_dx: self.base.cip_dx,
            },
        );
        name
    }

    fn dem_scenes(
        &mut self,
        d: f64,
        seed: u64,
        fraction: Option<f64>,
        skin: Option<f64>,
    ) -> anyhow::Result<(DemScenes, DemParams)> {
        let size = self.size_for(d);
        let mut p = self.dp;
        // Keep the drag rate 18 η/(ρ d²) of the base size (module doc).
        p.drag *= (d / self.base.dem_diameter).powi(2);
        let sc = fig3::dem_scenes(&self.b, &size, self.l.time, &p)?;
        let mut prep: toml::Table = sc.prep.parse()?;
        let mut run: toml::Table = sc.run.parse()?;
        for t in [&mut prep, &mut run] {
            let parts = t
                .get_mut("particles")
                .and_then(|p| p.as_array_mut())
                .and_then(|a| a.first_mut())
                .and_then(|p| p.as_table_mut())
                .context("fig3-dem.toml: no [[particles]]")?;
            if seed != 1 {
                parts.insert("seed".into(), (seed as i64).into());
                let name = t.get("name").and_then(|n| n.as_str()).unwrap_or("fig3-dem");
                let name = format!("{name}-s{seed}");
                set(t, &["name"], name.into())?;
            }
        }
        if let Some(f) = fraction {
            let limit = limit_of(&mut self.limits, d, seed, || {
                let path = fig3::root().join(&self.b.dem_scene);
                let text = toml::to_string(&run)?;
                let built = Scene::parse(&text, &path)?.build::<2>(&text, &path)?;
                Ok(built.bounds.dt_limit)
            })?;
            set(&mut run, &["run", "dt"], (f * limit).into())?;
        }
        if let Some(s) = skin {
            set(&mut run, &["run", "skin"], (s * d).into())?;
        }
        Ok((
            DemScenes {
                prep: toml::to_string(&prep)?,
                run: toml::to_string(&run)?,
            },
            p,
        ))
    }

    fn dem(
        &mut self,
        d: f64,
        seed: u64,
        fraction: Option<f64>,
        skin: Option<f64>,
        fresh: bool,
    ) -> anyhow::Result<DemOut> {
        let (sc, p) = self.dem_scenes(d, seed, fraction, skin)?;
        let times = fig3::sample_times(&self.b, self.l.time);
        let key = (
            dem_core::PHYSICS_REVISION,
            COST_CACHE_REVISION,
            "fig3-dem",
            &sc.prep,
            &sc.run,
            &times,
        );
        let file = cache::path_for(&cost_dir(), "fig3-dem", &key)?;
        let label = format!(
            "fig3 DEM d = {d} m, seed {seed}{}{}",
            fraction.map_or(String::new(), |f| format!(", dt = {f} dt_limit")),
            skin.map_or(String::new(), |s| format!(", skin {s} d"))
        );
        let (b, until, progress) = (&self.b, self.l.time, self.opts.progress);
        let r = measured(
            &file,
            fresh,
            self.opts.rerun_loaded,
            self.cache_only,
            &label,
            || {
                eprintln!("  {label} …");
                outcome(fig3::run_dem_scenes(
                    b,
                    &sc,
                    until,
                    &p,
                    false,
                    false,
                    progress,
                    &[],
                    &mut |_| Ok(()),
                    &|_| {},
                ))
            },
        )?;
        Ok(r.map(|(c, cached)| {
            let (run, meta) = c.split();
            (run, meta, cached)
        }))
    }

    fn cip(&mut self, dx: f64, cfl: f64) -> anyhow::Result<CipOut> {
        let text = fig3::cip_scene(&self.b, &self.l.base_size, self.l.time, &self.cp, false)?;
        let mut t: toml::Table = text.parse()?;
        let (base_cfl, base_dt_max) = self.cip_base;
        set(&mut t, &["domain", "dx"], dx.into())?;
        set(&mut t, &["run", "cfl"], cfl.into())?;
        set(
            &mut t,
            &["run", "dt_max"],
            (base_dt_max * cfl / base_cfl).into(),
        )?;
        let text = toml::to_string(&t)?;
        let times = fig3::sample_times(&self.b, self.l.time);
        let key = (
            cip_reference::PHYSICS_REVISION,
            COST_CACHE_REVISION,
            "fig3-cip",
            &text,
            &times,
        );
        let file = cache::path_for(&cost_dir(), "fig3-cip", &key)?;
        let label = format!("fig3 CIP dx = {dx} m, CFL {cfl}");
        let (b, until, cp, fresh) = (&self.b, self.l.time, self.cp, self.opts.fresh);
        let r = measured(
            &file,
            fresh,
            self.opts.rerun_loaded,
            self.cache_only,
            &label,
            || {
                eprintln!("  {label} …");
                outcome(fig3::run_cip_text(b, &text, until, &cp, &[], &mut |_| {
                    Ok(())
                }))
            },
        )?;
        Ok(r.map(|(c, cached)| {
            let (run, meta) = c.split();
            (run, meta, cached)
        }))
    }
}

/// The profile at `t` and the initial profile of a run.
fn profiles_of(samples: &[fig3::Sample], p0: &Profile, t: f64) -> Option<(Profile, Profile)> {
    Some((
        fig3::sample_at(samples, t).ok()?.profile.clone(),
        p0.clone(),
    ))
}

/// The seed-mean of profiles (column by column).
fn mean_profiles(ps: &[&(Profile, Profile)]) -> Option<(Profile, Profile)> {
    let first = ps.first()?;
    let mut a = first.0.clone();
    let mut a0 = first.1.clone();
    let n = ps.len() as f64;
    for k in 0..a.h.len() {
        a.h[k] = ps.iter().map(|p| p.0.h[k]).sum::<f64>() / n;
        a0.h[k] = ps.iter().map(|p| p.1.h[k]).sum::<f64>() / n;
    }
    Some((a, a0))
}

/// One run with what its errors are computed from (`V`: Figure 3 the profiles at the scored
/// time and at release, the column its final D_h and a hash of the final positions).
#[derive(Clone)]
struct Raw<V> {
    knob: Knob,
    value: f64,
    seed: Option<u64>,
    v: Option<V>,
    point: Point,
}

/// The [`Raw`] of a run's outcome `out`: `fill` takes what was measured from a finished run.
fn raw_of<T, V>(
    knob: Knob,
    value: f64,
    seed: Option<u64>,
    out: Out<T>,
    fill: impl FnOnce(&mut Point, T) -> Option<V>,
) -> Raw<V> {
    let mut point = Point {
        knob,
        value,
        seed,
        dt: f64::NAN,
        size: 0,
        steps: 0,
        work: f64::NAN,
        wall: f64::NAN,
        peak_mib: f64::NAN,
        load: [f64::NAN; 2],
        cached: false,
        disc: None,
        model: None,
        failed: None,
        missing: out.is_none(),
    };
    let mut v = None;
    if let Some((o, meta, cached)) = out {
        point.peak_mib = meta.peak_mib;
        point.load = meta.load;
        point.cached = cached;
        match o {
            Outcome::Done(r) => v = fill(&mut point, r),
            Outcome::Failed(m) => point.failed = Some(m),
        }
    }
    Raw {
        knob,
        value,
        seed,
        v,
        point,
    }
}

fn dem_raw(knob: Knob, value: f64, seed: u64, out: DemOut, t: f64) -> Raw<(Profile, Profile)> {
    raw_of(knob, value, Some(seed), out, |p, r| {
        let steps = (t / r.dt).round() as u64;
        p.dt = r.dt;
        p.size = r.particles;
        p.steps = steps;
        p.work = r.particles as f64 * steps as f64;
        p.wall = r.wall.0;
        profiles_of(&r.samples, &r.profile0, t)
    })
}

fn cip_raw(knob: Knob, value: f64, out: CipOut, t: f64) -> Raw<(Profile, Profile)> {
    raw_of(knob, value, None, out, |p, r| {
        let cells = r.grid[0] * r.grid[1];
        let work = r.wall.0 * r.wall.1;
        let steps = (work / cells as f64).round() as u64;
        p.size = cells;
        p.steps = steps;
        p.work = work;
        p.dt = t / steps.max(1) as f64;
        p.wall = r.wall.0;
        profiles_of(&r.samples, &r.profile0, t)
    })
}

/// What a run of `knob` with `seed` is compared with: the finest rung's run of the same seed,
/// else every run of the finest rung (to be averaged).
fn finest_of<V>(raw: &[Raw<V>], knob: Knob, seed: Option<u64>) -> Vec<&V> {
    let finest = raw
        .iter()
        .filter(|r| r.knob == knob && r.v.is_some())
        .map(|r| r.value)
        .fold(f64::INFINITY, f64::min);
    let rung: Vec<&Raw<V>> = raw
        .iter()
        .filter(|r| r.knob == knob && r.value == finest && r.v.is_some())
        .collect();
    match rung.iter().find(|r| r.seed == seed) {
        Some(r) => r.v.iter().collect(),
        None => rung.iter().filter_map(|r| r.v.as_ref()).collect(),
    }
}

/// Whether every skin run gave the same result `key` (None: not all of them are there).
fn all_same<V, K: PartialEq>(runs: &[Raw<V>], key: impl Fn(&V) -> K) -> Option<bool> {
    let keys: Option<Vec<K>> = runs.iter().map(|r| r.v.as_ref().map(&key)).collect();
    keys.map(|k| k.windows(2).all(|w| w[0] == w[1]))
}

/// The DEM ladders both cases share: the time-step fractions at the base grain `d0` and the
/// grain diameters (seeds of each from `seeds_for`), then the skins at `d0` with the first
/// seed, the base run (skin 0.2 d) first — the diameter rung's run where there is one.
/// `run(knob, value, d, seed, dt fraction, skin)` runs (or loads) one of them.
#[allow(clippy::type_complexity)]
fn dem_ladders<V: Clone>(
    d0: f64,
    fractions: &[f64],
    diameters: &[f64],
    seeds: &[u64],
    seeds_for: impl Fn(f64) -> Vec<u64>,
    skins: &[f64],
    mut run: impl FnMut(Knob, f64, f64, u64, Option<f64>, Option<f64>) -> anyhow::Result<Raw<V>>,
) -> anyhow::Result<(Vec<Raw<V>>, Vec<Raw<V>>)> {
    let mut raw = Vec::new();
    for &f in fractions {
        for &s in seeds {
            raw.push(run(Knob::DtFraction, f, d0, s, Some(f), None)?);
        }
    }
    for &d in diameters {
        for s in seeds_for(d) {
            raw.push(run(Knob::Diameter, d, d, s, None, None)?);
        }
    }
    let s0 = seeds[0];
    let base = raw
        .iter()
        .find(|r| r.knob == Knob::Diameter && rel_close(r.value, d0) && r.seed == Some(s0))
        .cloned();
    let mut base = match base {
        Some(b) => b,
        None => run(Knob::Skin, 0.2, d0, s0, None, None)?,
    };
    base.knob = Knob::Skin;
    base.value = 0.2;
    base.point.knob = Knob::Skin;
    base.point.value = 0.2;
    let mut skin_runs = vec![base];
    for &k in skins {
        skin_runs.push(run(Knob::Skin, k, d0, s0, None, Some(k))?);
    }
    Ok((raw, skin_runs))
}

/// The ladders of `knobs` and the skin's, summarised.
fn ladders_of(knobs: &[Knob], points: &[Point], within: f64) -> Vec<Ladder> {
    knobs
        .iter()
        .chain([Knob::Skin].iter())
        .map(|&k| summarise(k, points, within))
        .collect()
}

/// Runs (or loads) the Figure 3 ladders of `opts.size`; `cache_only` rebuilds from the cache.
pub fn fig3_case(opts: &CostOptions, cache_only: bool) -> anyhow::Result<CaseReport> {
    let spec = load()?;
    let l = spec.fig3.get(&opts.size).with_context(|| {
        format!(
            "no size `{}` under [fig3] in cost.toml (sizes: {:?})",
            opts.size,
            spec.fig3.keys().collect::<Vec<_>>()
        )
    })?;
    let b = fig3::load_benchmark()?;
    let base = fig3::size_spec(&b, &l.base_size)?.clone();
    let (dp, cp) = fig3::default_params(&b)?;
    let h_f = b.h_f;
    let t = l.time;
    let cip_base = {
        let text = fig3::cip_scene(&b, &l.base_size, t, &cp, false)?;
        let path = fig3::root().join(&b.cip_scene);
        let c = crate::cip_run::CipScene::parse(&text, &path)?
            .build(&text, &path)?
            .config;
        (c.cfl, c.dt_max)
    };
    let base_cfl = cip_base.0;
    let mut r = Fig3Runner {
        b,
        l,
        base: base.clone(),
        dp,
        cp,
        cip_base,
        limits: BTreeMap::new(),
        opts,
        cache_only,
    };
    let d0 = base.dem_diameter;
    let (mut raw, skin_runs) = dem_ladders(
        d0,
        &l.dt_fractions,
        &l.diameters,
        &l.seeds,
        |_| l.seeds.clone(),
        &l.skins,
        |knob, value, d, s, f, k| Ok(dem_raw(knob, value, s, r.dem(d, s, f, k, opts.fresh)?, t)),
    )?;
    for &dx in &l.cip_dx {
        let out = r.cip(dx, base_cfl)?;
        raw.push(cip_raw(Knob::CellSize, dx, out, t));
    }
    for &c in &l.cip_cfl {
        let out = r.cip(base.cip_dx, c)?;
        raw.push(cip_raw(Knob::Cfl, c, out, t));
    }
    // References of the model errors: each method's finest run of its resolution ladder (the
    // DEM's as the seed-mean profile).
    let cip_ref = mean_profiles(&finest_of(&raw, Knob::CellSize, None));
    let dem_ref = mean_profiles(&finest_of(&raw, Knob::Diameter, None));
    let score = |a: &(Profile, Profile), b: &(Profile, Profile)| {
        Errors::of_scores(&scores(&a.0, &b.0, &a.1, &b.1, h_f))
    };
    let mut points = Vec::new();
    for x in &raw {
        let mut p = x.point.clone();
        if let Some(prof) = &x.v {
            p.disc = mean_profiles(&finest_of(&raw, x.knob, x.seed)).map(|rf| score(prof, &rf));
            let model_ref = match x.knob.method() {
                Method::Dem => cip_ref.as_ref(),
                Method::Cip => dem_ref.as_ref(),
            };
            p.model = model_ref.map(|rf| score(prof, rf));
        }
        points.push(p);
    }
    let skin_identical = all_same(&skin_runs, |p| p.0.h.clone());
    let s = l.check_seed;
    let setup = vec![
        format!(
            "Base size `{}` of fig3.toml: DEM d = {} m, dt = {:e} s, skin 0.2 d, μ = {}, drag η = {} Pa·s (scaled ∝ d² on the diameter ladder), cohesion {} Pa; CIP Δx = {} m, CFL {base_cfl}, η₀ = {} Pa·s.",
            l.base_size, d0, base.dem_dt, dp.friction, dp.drag, dp.cohesion, base.cip_dx, cp.eta0
        ),
        format!("Errors at t = {t} s, front threshold h_f = {h_f} m; DEM seeds {:?}; recommendation bound {} (mean + 1 sd of the profile error against the finest rung).", l.seeds, l.recommend_within),
    ];
    case_report(
        "fig3",
        opts,
        points,
        (&skin_runs, skin_identical),
        |prof| cip_ref.as_ref().map(|cr| score(prof, cr)),
        &[Knob::DtFraction, Knob::Diameter, Knob::CellSize, Knob::Cfl],
        l.recommend_within,
        // The check: a new packing at the recommended time step and at the finest.
        |dtl| {
            check_run(
                "fig3",
                dtl,
                s,
                l.recommend_within,
                opts.fresh,
                cache_only,
                |f, fresh| {
                    Ok(dem_raw(
                        Knob::DtFraction,
                        f,
                        s,
                        r.dem(d0, s, Some(f), None, fresh)?,
                        t,
                    ))
                },
                |a, b| {
                    let model = cip_ref.as_ref().map_or(f64::NAN, |c| score(a, c).primary);
                    (score(a, b).primary, model)
                },
            )
        },
        setup,
        &l.notes,
    )
}

// ---------------------------------------------------------------------------------------
// Column
// ---------------------------------------------------------------------------------------

struct ColumnRunner<'a> {
    b: column::Benchmark,
    l: &'a ColumnLadders,
    base: column::SizeSpec,
    law: column::Law,
    /// The hard time-step limit of each (grain diameter bits, seed).
    limits: BTreeMap<(u64, u64), f64>,
    opts: &'a CostOptions,
    cache_only: bool,
}

type ColOut = Out<column::RunResult>;

impl ColumnRunner<'_> {
    fn size_for(&mut self, d: f64) -> String {
        if let Some((k, _)) = self.b.sizes.iter().find(|(_, s)| rel_close(s.diameter, d)) {
            return k.clone();
        }
        let name = format!("cost-d{}", diameter_tag(d));
        let r = d / self.base.diameter;
        let mut s = self.base.clone();
        s.diameter = d;
        s.dt = self.base.dt * r;
        s.settle_drag = self.base.settle_drag * r * r;
        self.b.sizes.insert(name.clone(), s);
        name
    }

    fn run(
        &mut self,
        d: f64,
        seed: u64,
        fraction: Option<f64>,
        skin: Option<f64>,
        fresh: bool,
    ) -> anyhow::Result<ColOut> {
        let size = self.size_for(d);
        let spec = column::RunSpec {
            size,
            set: self.l.set.clone(),
            seed,
            aspect: self.b.fill_height / self.b.tube_radius,
            law: self.law,
            lift_speed: None,
        };
        let (prep, run) = column::scenes(&self.b, &spec)?;
        let mut t: toml::Table = run.parse()?;
        let name = t
            .get("name")
            .and_then(|n| n.as_str())
            .unwrap_or("column")
            .to_string();
        if let Some(f) = fraction {
            let limit = limit_of(&mut self.limits, d, seed, || {
                let path = column::root().join(&self.b.scene);
                let built = Scene::parse(&run, &path)?.build::<3>(&run, &path)?;
                Ok(built.bounds.dt_limit)
            })?;
            set(&mut t, &["run", "dt"], (f * limit).into())?;
            set(&mut t, &["name"], format!("{name}-dtf{f}").into())?;
        }
        if let Some(s) = skin {
            set(&mut t, &["run", "skin"], (s * d).into())?;
            set(&mut t, &["name"], format!("{name}-skin{s}").into())?;
        }
        let run = toml::to_string(&t)?;
        let key = (
            dem_core::PHYSICS_REVISION,
            COST_CACHE_REVISION,
            "column",
            &run,
        );
        let file = cache::path_for(&cost_dir(), "column", &key)?;
        let label = format!(
            "column d = {} mm, seed {seed}{}{}",
            d * 1e3,
            fraction.map_or(String::new(), |f| format!(", dt = {f} dt_limit")),
            skin.map_or(String::new(), |s| format!(", skin {s} d"))
        );
        let (b, progress) = (&self.b, self.opts.progress);
        // `harness column` caches the same run under the same text: take it from there
        // (its peak memory was not measured by this command).
        let from_column = (!fresh)
            .then(|| {
                column::run_cache_file(&run)
                    .ok()
                    .and_then(|f| cache::load::<column::RunResult>(&f))
            })
            .flatten();
        let r = measured(
            &file,
            fresh,
            self.opts.rerun_loaded,
            self.cache_only && from_column.is_none(),
            &label,
            || {
                if let Some(c) = from_column {
                    return Ok(Outcome::Done(c));
                }
                eprintln!("  {label} …");
                outcome(column::run_texts(
                    b, &spec, &prep, &run, fresh, None, progress,
                ))
            },
        )?;
        Ok(r.map(|(c, cached)| {
            let taken =
                matches!(&c.run, Outcome::Done(x) if x.wall_seconds > 2.0 * c.elapsed + 1.0);
            (
                c.run,
                Cached {
                    run: (),
                    elapsed: c.elapsed,
                    peak_mib: if taken { f64::NAN } else { c.peak_mib },
                    load: if taken { [f64::NAN; 2] } else { c.load },
                },
                cached,
            )
        }))
    }
}

/// What the column's errors are computed from: the final D_h and a hash of the final positions
/// (the skin runs must agree bit for bit).
type ColVal = (f64, u64);

fn col_raw(knob: Knob, value: f64, seed: u64, out: ColOut) -> Raw<ColVal> {
    raw_of(knob, value, Some(seed), out, |p, r| {
        p.dt = r.dt;
        p.size = r.particles;
        p.steps = r.steps;
        p.work = r.particles as f64 * r.steps as f64;
        p.wall = r.wall_seconds;
        let bytes: Vec<u8> = r
            .spheres
            .iter()
            .flat_map(|s| s.iter().flat_map(|v| v.to_le_bytes()))
            .collect();
        Some((r.final_pile.d_h, cache::fnv1a(&bytes)))
    })
}

/// The mean D_h of the runs `v`.
fn mean_d(v: &[&ColVal]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().map(|x| x.0).sum::<f64>() / v.len() as f64)
}

/// Runs (or loads) the column ladders of `opts.size`; `cache_only` rebuilds from the cache.
pub fn column_case(opts: &CostOptions, cache_only: bool) -> anyhow::Result<CaseReport> {
    let spec = load()?;
    let l = spec.column.get(&opts.size).with_context(|| {
        format!(
            "no size `{}` under [column] in cost.toml (sizes: {:?})",
            opts.size,
            spec.column.keys().collect::<Vec<_>>()
        )
    })?;
    let (b, exp) = column::load()?;
    let base = b
        .sizes
        .get(&l.base_size)
        .with_context(|| format!("cost.toml: no size `{}` in column.toml", l.base_size))?
        .clone();
    let set_spec = b
        .sets
        .get(&l.set)
        .with_context(|| format!("cost.toml: no set `{}` in column.toml", l.set))?;
    let law = column::law_of(set_spec, None).with_context(|| {
        format!(
            "cost.toml: set `{}` must give its law (a calibrated set needs the sweep)",
            l.set
        )
    })?;
    let mut r = ColumnRunner {
        b: b.clone(),
        l,
        base: base.clone(),
        law,
        limits: BTreeMap::new(),
        opts,
        cache_only,
    };
    let d0 = base.diameter;
    let seeds_for = |d: f64| {
        l.diameter_seeds
            .iter()
            .find(|(k, _)| k.parse::<f64>().is_ok_and(|x| rel_close(x, d)))
            .map_or(l.seeds.clone(), |(_, v)| v.clone())
    };
    let (raw, skin_runs) = dem_ladders(
        d0,
        &l.dt_fractions,
        &l.diameters,
        &l.seeds,
        seeds_for,
        &l.skins,
        |knob, value, d, s, f, k| Ok(col_raw(knob, value, s, r.run(d, s, f, k, opts.fresh)?)),
    )?;
    let d_exp = exp.final_diameter;
    let mut points = Vec::new();
    for x in &raw {
        let mut p = x.point.clone();
        if let Some(&(d, _)) = x.v.as_ref() {
            p.disc = mean_d(&finest_of(&raw, x.knob, x.seed)).map(|rf| Errors::relative(d, rf));
            p.model = Some(Errors::relative(d, d_exp));
        }
        points.push(p);
    }
    let skin_identical = all_same(&skin_runs, |v| v.1);
    let s = l.check_seed;
    let setup = vec![
        format!(
            "Base size `{}` of column.toml: d = {} mm, dt = {:e} s, skin 0.2 d; set `{}` ({}); tube R₀ = {} cm, h₀ = {} cm; runs end at rest (SPEC §2) or at {} s.",
            l.base_size, d0 * 1e3, base.dt, l.set, set_spec.label, b.tube_radius * 100.0, b.fill_height * 100.0, b.t_max
        ),
        format!(
            "Errors: final D_h against the finest rung (same seed, else its seed-mean) and against the experiment's {:.2} cm; seeds {:?}; recommendation bound {} (mean + 1 sd against the finest rung).",
            d_exp * 100.0, l.seeds, l.recommend_within
        ),
    ];
    case_report(
        "column",
        opts,
        points,
        (&skin_runs, skin_identical),
        |&(d, _)| Some(Errors::relative(d, d_exp)),
        &[Knob::DtFraction, Knob::Diameter],
        l.recommend_within,
        |dtl| {
            check_run(
                "column",
                dtl,
                s,
                l.recommend_within,
                opts.fresh,
                cache_only,
                |f, fresh| {
                    Ok(col_raw(
                        Knob::DtFraction,
                        f,
                        s,
                        r.run(d0, s, Some(f), None, fresh)?,
                    ))
                },
                |a, b| {
                    (
                        Errors::relative(a.0, b.0).primary,
                        Errors::relative(a.0, d_exp).primary,
                    )
                },
            )
        },
        setup,
        &l.notes,
    )
}

/// The end both cases share: the skin runs join the points with their model errors (`model`
/// of a finished run), the ladders of `knobs` are formed, `check` checks the time-step
/// recommendation on the first of them (the DtFraction ladder), and the report is put together
/// with the setup lines and the case's notes.
#[allow(clippy::too_many_arguments)]
fn case_report<V>(
    case: &str,
    opts: &CostOptions,
    mut points: Vec<Point>,
    (skin_runs, skin_identical): (&[Raw<V>], Option<bool>),
    model: impl Fn(&V) -> Option<Errors>,
    knobs: &[Knob],
    within: f64,
    check: impl FnOnce(&Ladder) -> anyhow::Result<(Option<Check>, Option<String>)>,
    setup: Vec<String>,
    notes: &[String],
) -> anyhow::Result<CaseReport> {
    for x in skin_runs {
        let mut p = x.point.clone();
        if let Some(m) = x.v.as_ref().and_then(&model) {
            p.model = Some(m);
        }
        points.push(p);
    }
    let ladders = ladders_of(knobs, &points, within);
    let (check, no_check) = check(&ladders[0])?;
    Ok(CaseReport {
        case: case.into(),
        size: opts.size.clone(),
        points,
        ladders,
        skin_identical,
        check,
        no_check,
        setup: setup.into_iter().chain(notes.iter().cloned()).collect(),
    })
}

// ---------------------------------------------------------------------------------------
// Report
// ---------------------------------------------------------------------------------------

/// Runs `case` (`fig3` or `column`) at `opts.size`, rebuilds the other from the cache, and
/// writes `cost.md`, `cost_fig3.png` and `cost_column.png` under `opts.report_dir`.
pub fn run(case: &str, opts: &CostOptions) -> anyhow::Result<CaseReport> {
    let (f, c) = match case {
        "fig3" => {
            let f = fig3_case(opts, false)?;
            (f, from_cache("column", column_case(opts, true)))
        }
        "column" => {
            let c = column_case(opts, false)?;
            let f = from_cache("fig3", fig3_case(opts, true));
            let rep = c.clone();
            write_all(opts, f.as_ref(), Some(&c))?;
            return Ok(rep);
        }
        other => anyhow::bail!("harness cost: unknown case `{other}` (fig3 or column)"),
    };
    write_all(opts, Some(&f), c.as_ref())?;
    Ok(f)
}

/// The other case, rebuilt from the cache: an error there is said, and its section left out.
fn from_cache(case: &str, r: anyhow::Result<CaseReport>) -> Option<CaseReport> {
    r.map_err(|e| eprintln!("warning: the {case} section of cost.md is left out: {e:#}"))
        .ok()
}

fn write_all(
    opts: &CostOptions,
    f: Option<&CaseReport>,
    c: Option<&CaseReport>,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(&opts.report_dir)?;
    let mut md = String::new();
    let _ = writeln!(md, "# What accuracy costs in time: DEM and CIP\n");
    let _ = writeln!(
        md,
        "Generated by `harness cost fig3 --size {s}` and `harness cost column --size {s}` (each \
         rewrites this file, the other case from the cache) from {} on {}, {} threads. Do not \
         edit: rerun the commands. Ladders: `data/benchmarks/cost.toml`.\n",
        version(),
        machine(),
        rayon::current_num_threads(),
        s = opts.size
    );
    let _ = writeln!(
        md,
        "Peak memory is the process's resident peak during the run, after a reset to the \
         resident set at its start (memory the allocator kept from an earlier, larger run \
         counts). A rung marked (loaded) was timed while the load average exceeded the core \
         count (`--rerun-loaded` times such runs again).\n"
    );
    let _ = writeln!(
        md,
        "Each ladder varies one knob of one method, every other knob at the base size. Two \
         errors are kept apart: the **discretisation error** against the finest rung of the \
         same ladder (same seed — in the time-step ladder the same packing; the seed-mean where \
         the finest rung has fewer seeds), from which the observed order is fitted, and the \
         **model error** against the best reference there is, which plateaus. Wall time is the \
         run after release (settling a packing is shared by a ladder's rungs and not counted). \
         DEM rungs give mean ± sample standard deviation over the seeds. A coarser grain is \
         coarse-graining: R₀/d and the packing change, so the physics does, not only the \
         resolution. The recommendation is the cheapest rung of a ladder whose discretisation \
         error (mean + 1 sd) is within the bound; the DEM time-step recommendation is checked \
         by a run with a seed no rung uses.\n"
    );
    for (case, title) in [(f, "Figure 3 (2D block collapse)"), (c, "Sand column (3D)")] {
        match case {
            Some(r) => case_section(&mut md, r, title, &opts.report_dir)?,
            None => {
                let _ = writeln!(md, "## {title}\n\nNot run at this size yet.\n");
            }
        }
    }
    write_text(&opts.report_dir.join("cost.md"), &md)
}

fn fmt_pct(x: f64) -> String {
    if x.is_finite() {
        format!("{:.1} %", 100.0 * x)
    } else {
        "–".into()
    }
}

fn fmt_pm(m: (f64, f64), runs: usize) -> String {
    if !m.0.is_finite() {
        return "–".into();
    }
    if runs > 1 && m.1.is_finite() {
        format!("{:.1} ± {:.1} %", 100.0 * m.0, 100.0 * m.1)
    } else {
        format!("{:.1} %", 100.0 * m.0)
    }
}

fn fmt_num(x: f64) -> String {
    if !x.is_finite() {
        "–".into()
    } else if x == 0.0 {
        "0".into()
    } else if x.abs() >= 1e4 || x.abs() < 1e-2 {
        format!("{x:.3e}")
    } else {
        format!("{x:.3}")
    }
}

fn case_section(md: &mut String, r: &CaseReport, title: &str, dir: &Path) -> anyhow::Result<()> {
    let _ = writeln!(md, "## {title} — size `{}`\n", r.size);
    for s in &r.setup {
        let _ = writeln!(md, "- {s}");
    }
    let model_ref = if r.case == "fig3" {
        "model error: DEM against the CIP's finest cell size, the CIP against the DEM's finest \
         grain (seed-mean profile); Figure 3 has no experiment, the paper compares the two"
    } else {
        "model error: against the experiment's final diameter"
    };
    let _ = writeln!(md, "- {model_ref}.");
    if r.missing() > 0 {
        let _ = writeln!(
            md,
            "- **{} runs are not in the cache** (this section was rebuilt from the cache): run \
             `harness cost {} --size {}`.",
            r.missing(),
            r.case,
            r.size
        );
    }
    let fig = format!("cost_{}.png", r.case);
    crate::plot_cost::figure(&dir.join(&fig), r, title)?;
    let _ = writeln!(md, "\n![error against wall time]({fig})\n");

    for lad in &r.ladders {
        let _ = writeln!(md, "### {}\n", lad.knob.label());
        let fig3 = r.case == "fig3";
        let work = if lad.knob.method() == Method::Cip {
            "cell-steps"
        } else {
            "particle-steps"
        };
        let _ = writeln!(
            md,
            "| rung | runs | {} | dt (s) | {work} | wall (s) | peak MiB | disc. error | model error |{} ",
            if lad.knob.method() == Method::Cip { "cells" } else { "particles" },
            if fig3 { " model front | model IoU |" } else { " model D_h (signed) |" }
        );
        let _ = writeln!(
            md,
            "|---|---|---|---|---|---|---|---|---|{}",
            if fig3 { "---|---|" } else { "---|" }
        );
        for (i, rg) in lad.rungs.iter().enumerate() {
            let mark = if Some(i) == lad.recommended {
                " **(recommended)**"
            } else {
                ""
            };
            let fin = if i + 1 == lad.rungs.len() && lad.knob != Knob::Skin {
                " (reference)"
            } else {
                ""
            };
            let mut runs = rg.runs.to_string();
            if rg.failed > 0 {
                let _ = write!(runs, " ({} failed)", rg.failed);
            }
            if rg.missing > 0 {
                let _ = write!(runs, " ({} not in the cache)", rg.missing);
            }
            let wall = if rg.runs > 1 {
                format!("{:.1} ± {:.1}", rg.wall.0, rg.wall.1)
            } else {
                fmt_num(rg.wall.0)
            };
            let _ = write!(
                md,
                "| {}{fin}{mark}{} | {runs} | {} | {} | {} | {wall} | {} | {} | {} |",
                fmt_num(rg.value),
                if rg.loaded { " (loaded)" } else { "" },
                if rg.size.is_finite() {
                    format!("{:.0}", rg.size)
                } else {
                    "–".into()
                },
                fmt_num(rg.dt),
                fmt_num(rg.work),
                fmt_num(rg.peak_mib),
                if lad.knob == Knob::Skin {
                    "–".into()
                } else {
                    fmt_pm(rg.disc, rg.runs)
                },
                fmt_pm(rg.model, rg.runs),
            );
            if fig3 {
                let _ = writeln!(
                    md,
                    " {} | {} |",
                    fmt_pct(rg.model_front),
                    fmt_num(rg.model_iou)
                );
            } else {
                let _ = writeln!(md, " {} |", fmt_pct(rg.model_signed));
            }
        }
        let _ = writeln!(md);
        if lad.knob == Knob::Skin {
            let _ = writeln!(
                md,
                "Skin is not an accuracy knob: {}\n",
                match r.skin_identical {
                    Some(true) => "every skin gives bit-identical results (same profiles / same final particle positions), so only its cost differs.",
                    Some(false) => "**the skin runs differ** — a result depends on the skin, which is a bug to be fixed (the determinism contract of ARCHITECTURE.md).",
                    None => "not all skin runs are there.",
                }
            );
            continue;
        }
        match lad.order {
            Some(p) => {
                let _ = writeln!(
                    md,
                    "Observed order of convergence (discretisation error ∝ knob^p, rungs coarser \
                     than the reference): **p = {p:.2}**.{}",
                    if p.abs() < 0.5 {
                        " The error hardly falls along this ladder: over these rungs it is at a \
                         floor (the trajectories' sensitivity to any perturbation, or the seeds' \
                         scatter), not the truncation error of the scheme, so a finer setting \
                         buys nothing measurable here."
                    } else {
                        ""
                    }
                );
            }
            None => {
                let _ = writeln!(
                    md,
                    "Observed order: too few rungs with a positive error to fit."
                );
            }
        }
        match lad.recommended {
            Some(i) => {
                let rg = &lad.rungs[i];
                let _ = writeln!(
                    md,
                    "Recommendation: **{} = {}** — discretisation error {} (within the bound), \
                     model error {}, {:.1} s wall per run, {} of the reference rung's wall time.\n",
                    lad.knob.short(),
                    fmt_num(rg.value),
                    fmt_pm(rg.disc, rg.runs),
                    fmt_pm(rg.model, rg.runs),
                    rg.wall.0,
                    fmt_pct(rg.wall.0 / lad.rungs.last().map_or(f64::NAN, |x| x.wall.0))
                );
            }
            None => {
                let _ = writeln!(md, "Recommendation: no rung is within the bound.\n");
            }
        }
    }
    let _ = writeln!(md, "### Reading\n");
    for (method, name) in [(Method::Dem, "DEM"), (Method::Cip, "CIP")] {
        let rungs: Vec<&Rung> = r
            .ladders
            .iter()
            .filter(|l| l.knob.method() == method && l.knob != Knob::Skin)
            .flat_map(|l| l.rungs.iter())
            .filter(|g| g.runs > 0)
            .collect();
        if rungs.is_empty() {
            continue;
        }
        let (lo, hi) = rungs
            .iter()
            .map(|g| g.model.0)
            .fold((f64::INFINITY, 0.0f64), |(a, b), e| (a.min(e), b.max(e)));
        let rec: Vec<String> = r
            .ladders
            .iter()
            .filter(|l| l.knob.method() == method && l.knob != Knob::Skin)
            .map(|l| match l.recommended {
                Some(i) => format!(
                    "{} at {} = {} (recommended)",
                    fmt_pm(l.rungs[i].disc, l.rungs[i].runs),
                    l.knob.short(),
                    fmt_num(l.rungs[i].value)
                ),
                None => {
                    let c = l.rungs.len().saturating_sub(2);
                    format!(
                        "{} at {} = {}, the finest rung but one (none within the bound)",
                        fmt_pm(l.rungs[c].disc, l.rungs[c].runs),
                        l.knob.short(),
                        fmt_num(l.rungs[c].value)
                    )
                }
            })
            .collect();
        let _ = writeln!(
            md,
            "- {name}: the model error of every rung lies between {} and {}; the discretisation \
             error is {}.",
            fmt_pct(lo),
            fmt_pct(hi),
            rec.join(", ")
        );
    }
    let _ = writeln!(md);
    let _ = writeln!(md, "### Check of the recommendation\n");
    match (&r.check, &r.no_check) {
        (Some(c), _) => {
            let _ = writeln!(
                md,
                "One new run at dt = {} dt_limit with seed {} (a packing no rung uses, not from the \
                 cache), against the same seed's run at the finest time step: discretisation \
                 error {} — {} the stated bound {}; its model error {}; {:.1} s wall.\n",
                fmt_num(c.value),
                c.seed,
                fmt_pct(c.disc),
                if c.passed { "**within**" } else { "**outside**" },
                fmt_pct(c.within),
                fmt_pct(c.model),
                c.wall
            );
        }
        (None, Some(why)) => {
            let _ = writeln!(md, "No check run: {why}.\n");
        }
        (None, None) => {}
    }
    let _ = writeln!(md, "### Pareto front\n");
    let _ = writeln!(
        md,
        "Rungs that no other rung of the same method beats on both wall time and error (the \
         dashed lines of the figure), cheapest first:\n"
    );
    for (method, name) in [(Method::Dem, "DEM"), (Method::Cip, "CIP")] {
        for (model, what) in [(false, "discretisation error"), (true, "model error")] {
            let rungs: Vec<(Knob, &Rung)> = r
                .ladders
                .iter()
                .filter(|l| l.knob.method() == method && l.knob != Knob::Skin)
                .flat_map(|l| l.rungs.iter().map(move |g| (l.knob, g)))
                .filter(|(_, g)| g.runs > 0)
                .collect();
            if rungs.is_empty() {
                continue;
            }
            let pts: Vec<(f64, f64)> = rungs
                .iter()
                .map(|(_, g)| {
                    let e = if model { g.model.0 } else { g.disc.0 };
                    (g.wall.0, if e > 0.0 { e } else { f64::NAN })
                })
                .collect();
            let front: Vec<String> = pareto(&pts)
                .into_iter()
                .map(|i| {
                    format!(
                        "{} = {} ({:.1} s, {})",
                        rungs[i].0.short(),
                        fmt_num(rungs[i].1.value),
                        pts[i].0,
                        fmt_pct(pts[i].1)
                    )
                })
                .collect();
            let _ = writeln!(md, "- {name}, {what}: {}", front.join(" → "));
        }
    }
    let _ = writeln!(md);
    let _ = writeln!(
        md,
        "<details><summary>Every run ({})</summary>\n\n| knob | value | seed | particles / cells | steps | wall (s) | peak MiB | load before → after | disc. {} | model {} |\n|---|---|---|---|---|---|---|---|---|---|",
        r.points.len(),
        if r.case == "fig3" { "profile / front / IoU" } else { "D_h" },
        if r.case == "fig3" { "profile / front / IoU" } else { "D_h" },
    );
    let errs = |e: &Option<Errors>| match e {
        None => "–".to_string(),
        Some(e) => match (e.front, e.iou, e.signed) {
            (Some(f), Some(i), _) => {
                format!("{} / {} / {}", fmt_pct(e.primary), fmt_pct(f), fmt_num(i))
            }
            (_, _, Some(sg)) => format!("{:+.1} %", 100.0 * sg),
            _ => fmt_pct(e.primary),
        },
    };
    for p in &r.points {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            p.knob.short(),
            fmt_num(p.value),
            p.seed.map_or("–".into(), |s| s.to_string()),
            p.size,
            p.steps,
            if p.failed.is_some() {
                "failed".into()
            } else if p.missing {
                "not run".into()
            } else {
                fmt_num(p.wall)
            },
            fmt_num(p.peak_mib),
            if p.load.iter().all(|l| l.is_finite()) {
                format!("{:.2} → {:.2}", p.load[0], p.load[1])
            } else {
                "– (from `harness column`)".into()
            },
            errs(&p.disc),
            errs(&p.model),
        );
    }
    let _ = writeln!(md, "\n</details>\n");
    let failed: Vec<&Point> = r.points.iter().filter(|p| p.failed.is_some()).collect();
    if !failed.is_empty() {
        let _ = writeln!(md, "Failed runs (kept in the tables as failures):\n");
        for p in failed {
            let msg = p.failed.as_deref().unwrap_or("");
            let first = msg.lines().next().unwrap_or("");
            let _ = writeln!(
                md,
                "- {} = {}, seed {:?}: {}",
                p.knob.short(),
                fmt_num(p.value),
                p.seed,
                first
            );
        }
        let _ = writeln!(md);
    }
    Ok(())
}
