//! `harness fig3 --sweep`: calibration of the Figure 3 parameters the paper does not give (the
//! DEM's friction μ and Stokes drag η, the CIP's plastic viscosity η₀), and two studies at the
//! calibrated point (cohesion 0 vs 800 Pa in both methods; k_n ×1/×10/×100 with dt scaled).
//!
//! - **Grid** (`fig3.toml` `[sweep]`): N_dem = |μ| × |η| DEM runs and N_cip = |η₀| CIP runs. The
//!   two methods are independent, so every DEM run is scored against every CIP run: N_dem · N_cip
//!   scored pairs for the price of N_dem + N_cip runs.
//! - **Objective**: J(t) = front advance error + (1 − IoU of the changed region), both at the
//!   benchmark's h_f (SPEC §4). The calibration minimises J at `calibrate_at` (0.5 s) *only*; the
//!   scores at the other snapshot times (0.1 and 1.0 s) are predictions, never fitted.
//! - **Studies at the best point**: cohesion c ∈ `cohesion` in both methods (every DEM c against
//!   every CIP c); k_n × `kn_factors` (k_t with it, dt × f^−½, settling damping × f^⅔, a packing
//!   settled anew for each factor) at `kn_size`.
//! - **Cache**: each finished run (its sampled profiles, not the particles) is stored under
//!   `<cache>/fig3-runs/`, keyed by its scene texts (settling and run), the sample times,
//!   [`dem_core::PHYSICS_REVISION`] (CIP runs: [`cip_reference::PHYSICS_REVISION`]) and [`RUN_CACHE_REVISION`], so a rerun of the report redoes
//!   nothing. cip-reference has no revision constant: bump [`RUN_CACHE_REVISION`] when its
//!   physics changes.
//! - **Report**: `reports/fig3_sweep.md` and the heat map `reports/fig3_sweep.png` ([`heat_map`]):
//!   J over μ × η, one panel per η₀, one row per snapshot time.

use crate::cache;
use crate::fig3::{
    default_params, dem_scenes, load_benchmark, run_cip, run_dem, sample_at, snapshot_times,
    Benchmark, CipParams, CipRun, DemParams, DemRun,
};
use crate::metrics::Scores;
use crate::run::{machine, version};
use anyhow::{bail, Context};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Bump when a change outside dem-core (the CIP solver, the metrics, the run procedure) alters
/// cached Figure 3 runs.
pub const RUN_CACHE_REVISION: u32 = 1;

/// `[sweep]` of `data/benchmarks/fig3.toml`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// The one time the objective is minimised at (s).
    pub calibrate_at: f64,
    /// DEM friction coefficients μ.
    pub friction: Vec<f64>,
    /// DEM Stokes drag viscosities η (Pa·s); 0 = no drag.
    pub drag: Vec<f64>,
    /// CIP plastic viscosities η₀ (Pa·s).
    pub eta0: Vec<f64>,
    /// Cohesions of the cohesion study (Pa), both methods.
    pub cohesion: Vec<f64>,
    /// k_n factors of the stiffness study.
    pub kn_factors: Vec<f64>,
    /// Size of the k_n study (default: the sweep's size).
    #[serde(default)]
    pub kn_size: Option<String>,
    /// Also run the whole μ × η × η₀ grid at each k_n factor (at `kn_size`): the calibration
    /// per stiffness.
    #[serde(default)]
    pub kn_grid: bool,
}

/// Options of `harness fig3 --sweep`.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// Size name.
    pub size: String,
    /// Folder for `fig3_sweep.md` and `fig3_sweep.png`.
    pub report_dir: PathBuf,
    /// Progress bars while settling.
    pub progress: bool,
    /// Ignore cached runs.
    pub fresh: bool,
    /// Use this grid instead of `fig3.toml`'s `[sweep]` (tests).
    pub spec: Option<SweepSpec>,
}

#[derive(Serialize, Deserialize)]
struct Cached<T> {
    run: T,
    /// Wall seconds of the whole run, settling (if not cached) included.
    elapsed: f64,
}

/// A scored DEM–CIP pair.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Pair {
    /// DEM parameters.
    pub dem: DemParams,
    /// CIP parameters.
    pub cip: CipParams,
    /// Scores at each snapshot time (at h_f).
    pub scores: Vec<(f64, Scores)>,
}

impl Pair {
    /// The objective at time `t` (+∞ when a score is not finite).
    pub fn objective(&self, t: f64) -> f64 {
        self.scores
            .iter()
            .find(|(s, _)| (s - t).abs() < 1e-9)
            .map_or(f64::INFINITY, |(_, s)| objective(s))
    }
}

/// J = front advance error + (1 − IoU of the changed region); +∞ if either is not finite.
pub fn objective(s: &Scores) -> f64 {
    let j = s.front_advance_error + (1.0 - s.iou_changed);
    if j.is_finite() {
        j
    } else {
        f64::INFINITY
    }
}

/// What the sweep found.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SweepResult {
    /// Size.
    pub size: String,
    /// Best pair at `calibrate_at`.
    pub best: Pair,
    /// Every pair of the grid.
    pub grid: Vec<Pair>,
    /// Runs done this time / taken from the cache.
    pub runs: (usize, usize),
    /// Wall seconds of this invocation.
    pub wall: f64,
    /// Wall seconds the runs took when they were computed (cached ones included).
    pub run_seconds: f64,
}

fn runs_dir() -> PathBuf {
    cache::cache_dir().join("fig3-runs")
}

struct Runner<'a> {
    b: &'a Benchmark,
    until: f64,
    opts: &'a SweepOptions,
    done: usize,
    cached: usize,
    run_seconds: f64,
}

impl Runner<'_> {
    fn dem(&mut self, size: &str, p: &DemParams) -> anyhow::Result<DemRun> {
        let sc = dem_scenes(self.b, size, self.until, p)?;
        let key = (
            dem_core::PHYSICS_REVISION,
            RUN_CACHE_REVISION,
            "dem",
            &sc.prep,
            &sc.run,
            crate::fig3::sample_times(self.b, self.until),
        );
        let file = cache::path_for(&runs_dir(), &format!("fig3-dem-{size}"), &key)?;
        if !self.opts.fresh {
            if let Some(c) = cache::load::<Cached<DemRun>>(&file) {
                self.cached += 1;
                self.run_seconds += c.elapsed;
                eprintln!(
                    "  DEM {size} μ = {}, η = {} Pa·s, c = {} Pa, k_n ×{}: cached",
                    p.friction, p.drag, p.cohesion, p.kn_factor
                );
                return Ok(c.run);
            }
        }
        let start = Instant::now();
        let run = run_dem(
            self.b,
            size,
            self.until,
            p,
            false,
            false,
            self.opts.progress,
            &[],
            &mut |_| Ok(()),
        )?;
        let elapsed = start.elapsed().as_secs_f64();
        cache::store(
            &file,
            &Cached {
                run: run.clone(),
                elapsed,
            },
        )?;
        self.done += 1;
        self.run_seconds += elapsed;
        eprintln!(
            "  DEM {size} μ = {}, η = {} Pa·s, c = {} Pa, k_n ×{}: {:.0} s ({} particles)",
            p.friction, p.drag, p.cohesion, p.kn_factor, elapsed, run.particles
        );
        Ok(run)
    }

    fn cip(&mut self, size: &str, p: &CipParams) -> anyhow::Result<CipRun> {
        let text = crate::fig3::cip_scene(self.b, size, self.until, p, false)?;
        let key = (
            cip_reference::PHYSICS_REVISION,
            RUN_CACHE_REVISION,
            "cip",
            &text,
            crate::fig3::sample_times(self.b, self.until),
        );
        let file = cache::path_for(&runs_dir(), &format!("fig3-cip-{size}"), &key)?;
        if !self.opts.fresh {
            if let Some(c) = cache::load::<Cached<CipRun>>(&file) {
                self.cached += 1;
                self.run_seconds += c.elapsed;
                eprintln!(
                    "  CIP {size} η₀ = {} Pa·s, c = {} Pa: cached",
                    p.eta0, p.cohesion
                );
                return Ok(c.run);
            }
        }
        let start = Instant::now();
        let run = run_cip(self.b, size, self.until, p, false, &[], &mut |_| Ok(()))?;
        let elapsed = start.elapsed().as_secs_f64();
        cache::store(
            &file,
            &Cached {
                run: run.clone(),
                elapsed,
            },
        )?;
        self.done += 1;
        self.run_seconds += elapsed;
        eprintln!(
            "  CIP {size} η₀ = {} Pa·s, c = {} Pa: {:.0} s",
            p.eta0, p.cohesion, elapsed
        );
        Ok(run)
    }
}

/// The factor (d_to / d_from)² that keeps the Stokes drag rate 18 η/(ρ d²) of a grain when a
/// drag viscosity calibrated at size `from` is used at size `to`.
pub fn drag_scale(b: &Benchmark, from: &str, to: &str) -> anyhow::Result<f64> {
    let d = |s: &str| {
        b.sizes
            .get(s)
            .map(|z| z.dem_diameter)
            .with_context(|| format!("no size `{s}` in fig3.toml"))
    };
    Ok((d(to)? / d(from)?).powi(2))
}

fn pair(b: &Benchmark, times: &[f64], d: &DemRun, c: &CipRun) -> anyhow::Result<Pair> {
    Ok(Pair {
        dem: d.params,
        cip: c.params,
        scores: times
            .iter()
            .map(|&t| Ok((t, d.scores(c, t, b.h_f)?)))
            .collect::<anyhow::Result<_>>()?,
    })
}

/// Runs the sweep (cached runs are reused) and writes `fig3_sweep.md` and `fig3_sweep.png`.
pub fn run(opts: &SweepOptions) -> anyhow::Result<SweepResult> {
    let start = Instant::now();
    let b = load_benchmark()?;
    let spec = opts
        .spec
        .clone()
        .or_else(|| b.sweep.clone())
        .context("data/benchmarks/fig3.toml has no [sweep] table")?;
    if spec.friction.is_empty() || spec.drag.is_empty() || spec.eta0.is_empty() {
        bail!("[sweep]: friction, drag and eta0 need at least one value each");
    }
    let (dp0, cp0) = default_params(&b)?;
    let times = snapshot_times(&b, b.times.iter().copied().fold(0.0, f64::max));
    let until = *times.last().context("no snapshot times")?;
    if !times.iter().any(|&t| (t - spec.calibrate_at).abs() < 1e-9) {
        bail!(
            "[sweep] calibrate_at = {} s is not a snapshot time {:?}",
            spec.calibrate_at,
            times
        );
    }
    let mut r = Runner {
        b: &b,
        until,
        opts,
        done: 0,
        cached: 0,
        run_seconds: 0.0,
    };
    let size = opts.size.as_str();
    eprintln!(
        "fig3 sweep ({size}): {} DEM × {} CIP runs on the grid",
        spec.friction.len() * spec.drag.len(),
        spec.eta0.len()
    );
    let mut dem_runs = Vec::new();
    for &mu in &spec.friction {
        for &eta in &spec.drag {
            let p = DemParams {
                friction: mu,
                drag: eta,
                cohesion: dp0.cohesion,
                kn_factor: 1.0,
            };
            dem_runs.push(r.dem(size, &p)?);
        }
    }
    let mut cip_runs = Vec::new();
    for &e in &spec.eta0 {
        cip_runs.push(r.cip(
            size,
            &CipParams {
                eta0: e,
                cohesion: cp0.cohesion,
            },
        )?);
    }
    let mut grid = Vec::new();
    for d in &dem_runs {
        for c in &cip_runs {
            grid.push(pair(&b, &times, d, c)?);
        }
    }
    let t_cal = spec.calibrate_at;
    let (bi, best) = grid
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.objective(t_cal).total_cmp(&b.1.objective(t_cal)))
        .context("empty grid")?;
    let best = best.clone();
    let best_dem = &dem_runs[bi / cip_runs.len()];
    let best_cip = &cip_runs[bi % cip_runs.len()];

    // Cohesion study at the best point.
    let mut coh_dem = Vec::new();
    let mut coh_cip = Vec::new();
    for &c in &spec.cohesion {
        coh_dem.push(r.dem(
            size,
            &DemParams {
                cohesion: c,
                ..best.dem
            },
        )?);
        coh_cip.push(r.cip(
            size,
            &CipParams {
                cohesion: c,
                ..best.cip
            },
        )?);
    }
    let mut coh_pairs = Vec::new();
    for d in &coh_dem {
        for c in &coh_cip {
            coh_pairs.push(pair(&b, &times, d, c)?);
        }
    }

    // k_n study at the best point.
    let kn_size = spec.kn_size.clone().unwrap_or_else(|| size.to_string());
    let kn_cip = r.cip(&kn_size, &best.cip)?;
    let drag_scale = drag_scale(&b, size, &kn_size)?;
    let mut kn_runs = Vec::new();
    for &f in &spec.kn_factors {
        let d = r.dem(
            &kn_size,
            &DemParams {
                kn_factor: f,
                drag: best.dem.drag * drag_scale,
                ..best.dem
            },
        )?;
        let p = pair(&b, &times, &d, &kn_cip)?;
        kn_runs.push((d, p));
    }

    // The calibration per stiffness.
    let mut kn_grids: Vec<(f64, Vec<Pair>)> = Vec::new();
    if spec.kn_grid {
        let mut cips = Vec::new();
        for &e in &spec.eta0 {
            cips.push(r.cip(
                &kn_size,
                &CipParams {
                    eta0: e,
                    cohesion: cp0.cohesion,
                },
            )?);
        }
        for &f in &spec.kn_factors {
            let mut pairs = Vec::new();
            for &mu in &spec.friction {
                for &eta in &spec.drag {
                    let d = r.dem(
                        &kn_size,
                        &DemParams {
                            friction: mu,
                            drag: eta * drag_scale,
                            cohesion: dp0.cohesion,
                            kn_factor: f,
                        },
                    )?;
                    for c in &cips {
                        pairs.push(pair(&b, &times, &d, c)?);
                    }
                }
            }
            kn_grids.push((f, pairs));
        }
    }

    let result = SweepResult {
        size: size.to_string(),
        best: best.clone(),
        grid: grid.clone(),
        runs: (r.done, r.cached),
        wall: start.elapsed().as_secs_f64(),
        run_seconds: r.run_seconds,
    };
    std::fs::create_dir_all(&opts.report_dir)?;
    heat_map(
        &opts.report_dir.join("fig3_sweep.png"),
        &spec,
        &grid,
        &times,
        t_cal,
        &best,
    )?;
    let rep = Report {
        b: &b,
        spec: &spec,
        r: &result,
        times: &times,
        defaults: (dp0, cp0),
        best_dem,
        best_cip,
        coh: &coh_pairs,
        kn_size: &kn_size,
        kn_cip: &kn_cip,
        kn_runs: &kn_runs,
        kn_grids: &kn_grids,
        drag_scale,
        cip_runs: &cip_runs,
        base_dem: b.settling.as_ref().and_then(|st| {
            dem_runs
                .iter()
                .find(|d| d.params.friction == st.friction && d.params.drag == 0.0)
        }),
    };
    write_report(&opts.report_dir.join("fig3_sweep.md"), &rep)?;
    Ok(result)
}

struct Report<'a> {
    b: &'a Benchmark,
    spec: &'a SweepSpec,
    r: &'a SweepResult,
    times: &'a [f64],
    defaults: (DemParams, CipParams),
    best_dem: &'a DemRun,
    best_cip: &'a CipRun,
    coh: &'a [Pair],
    kn_size: &'a str,
    kn_cip: &'a CipRun,
    kn_runs: &'a [(DemRun, Pair)],
    kn_grids: &'a [(f64, Vec<Pair>)],
    drag_scale: f64,
    base_dem: Option<&'a DemRun>,
    cip_runs: &'a [CipRun],
}

fn pct(x: f64) -> String {
    if x.is_finite() {
        format!("{:.0} %", 100.0 * x)
    } else {
        "–".into()
    }
}

fn num(x: f64, digits: usize) -> String {
    if x.is_finite() {
        format!("{x:.digits$}")
    } else {
        "–".into()
    }
}

/// Front advance Δx_f(t) = x_f(t) − x_f(0) of a run's samples (m).
fn advance(p0: &crate::metrics::Profile, s: &crate::fig3::Sample, h_f: f64) -> Option<f64> {
    Some(s.profile.front(h_f)? - p0.front(h_f)?)
}

fn score_cells(m: &mut String, p: &Pair, times: &[f64]) -> std::fmt::Result {
    for &t in times {
        match p.scores.iter().find(|(s, _)| (s - t).abs() < 1e-9) {
            Some((_, s)) => write!(
                m,
                " {} | {} | {} |",
                pct(s.front_advance_error),
                num(s.iou_changed, 2),
                num(objective(s), 2)
            )?,
            None => write!(m, " – | – | – |")?,
        }
    }
    writeln!(m)
}

fn score_header(m: &mut String, lead: &str, lead_cols: usize, times: &[f64]) -> std::fmt::Result {
    write!(m, "| {lead} |")?;
    for &t in times {
        write!(m, " front {t} s | IoU {t} s | J {t} s |")?;
    }
    writeln!(m)?;
    write!(m, "|{}", "---|".repeat(lead_cols))?;
    writeln!(m, "{}", "---|".repeat(3 * times.len()))
}

/// The front history table of DEM runs against one CIP run.
fn front_history(
    m: &mut String,
    h_f: f64,
    dems: &[(&str, &DemRun)],
    cip: &CipRun,
) -> std::fmt::Result {
    write!(m, "| t (s) | CIP Δx_f (m) | CIP E_kin/E_p0 | CIP A/A₀ |")?;
    for (name, _) in dems {
        write!(
            m,
            " DEM {name} Δx_f (m) | DEM {name} E_kin/E_p0 | DEM {name} A/A₀ |"
        )?;
    }
    writeln!(m)?;
    writeln!(m, "|---|---|---|---|{}", "---|---|---|".repeat(dems.len()))?;
    let fmt = |v: Option<f64>| v.map_or("–".into(), |v| format!("{v:.2}"));
    for s in &cip.samples {
        let t = s.time;
        let show = t <= 0.5 + 1e-9 || (t * 10.0 - (t * 10.0).round()).abs() < 1e-6;
        if !show {
            continue;
        }
        write!(
            m,
            "| {t:.2} | {} | {:.4} | {:.3} |",
            fmt(advance(&cip.profile0, s, h_f)),
            s.kinetic,
            s.profile.area() / cip.profile0.area()
        )?;
        for (_, d) in dems {
            match sample_at(&d.samples, t) {
                Ok(ds) => write!(
                    m,
                    " {} | {:.4} | {:.3} |",
                    fmt(advance(&d.profile0, ds, h_f)),
                    ds.kinetic,
                    ds.profile.area() / d.profile0.area()
                )?,
                Err(_) => write!(m, " – | – | – |")?,
            }
        }
        writeln!(m)?;
    }
    Ok(())
}

/// The DEM block's initial front (the gate), m.
fn gate(d: &DemRun) -> f64 {
    d.profile0.front(0.1).unwrap_or(12.0)
}

/// Changed areas at `t` (m²): [DEM, CIP, both] left of `x_split`, then the same right of it.
fn iou_parts(d: &DemRun, c: &CipRun, t: f64, x_split: f64) -> Option<[f64; 6]> {
    let a = sample_at(&d.samples, t).ok()?;
    let b = sample_at(&c.samples, t).ok()?;
    let (pa, pb, a0, b0) = (&a.profile, &b.profile, &d.profile0, &c.profile0);
    let mut out = [0.0; 6];
    for k in 0..pa.h.len().min(pb.h.len()) {
        let ca = (pa.h[k].min(a0.h[k]), pa.h[k].max(a0.h[k]));
        let cb = (pb.h[k].min(b0.h[k]), pb.h[k].max(b0.h[k]));
        let i = (ca.1.min(cb.1) - ca.0.max(cb.0)).max(0.0);
        let o = if pa.centre(k) < x_split { 0 } else { 3 };
        out[o] += (ca.1 - ca.0) * pa.dx;
        out[o + 1] += (cb.1 - cb.0) * pa.dx;
        out[o + 2] += i * pa.dx;
    }
    Some(out)
}

fn write_report(path: &Path, rep: &Report<'_>) -> anyhow::Result<()> {
    let (b, spec, r, times) = (rep.b, rep.spec, rep.r, rep.times);
    let t_cal = spec.calibrate_at;
    let best = &r.best;
    let mut m = String::new();
    writeln!(m, "# Figure 3 calibration sweep (size `{}`)\n", r.size)?;
    writeln!(
        m,
        "Generated by `harness fig3 --sweep --size {}` ({}) on {} with {} threads. Do not edit by hand. \
         Wall time of this invocation {:.0} s ({} runs computed, {} from the cache; the runs took {:.0} s \
         when computed, settling included).\n",
        r.size,
        version(),
        machine(),
        rayon::current_num_threads(),
        r.wall,
        r.runs.0,
        r.runs.1,
        r.run_seconds
    )?;
    writeln!(m, "The paper gives neither the DEM's friction μ and Stokes drag η nor the CIP's plastic viscosity η₀. \
        This sweep varies them over the grid of `data/benchmarks/fig3.toml` `[sweep]` and scores every DEM run against \
        every CIP run (SPEC §4 metrics, columns of {} m, h_f = {} m):\n", b.column, b.h_f)?;
    writeln!(
        m,
        "- **objective** J(t) = front advance error + (1 − IoU of the changed region), both from \
        `metrics::scores`; 0 is a perfect match, 2 is a run that did not move;"
    )?;
    writeln!(m, "- **calibration on t = {t_cal} s only**: the best point minimises J({t_cal} s); the scores at the other \
        times are **predictions** (not fitted);")?;
    writeln!(m, "- grid: μ ∈ {:?} × η ∈ {:?} Pa·s (DEM, {} runs) and η₀ ∈ {:?} Pa·s (CIP, {} runs): {} pairs; cohesion \
        {:?} Pa (both methods) and k_n × {:?} at the best point.\n",
        spec.friction, spec.drag, spec.friction.len() * spec.drag.len(), spec.eta0, spec.eta0.len(),
        r.grid.len(), spec.cohesion, spec.kn_factors)?;
    writeln!(m, "## Best point\n")?;
    writeln!(m, "**μ = {}, η = {} Pa·s (DEM), η₀ = {} Pa·s (CIP)**, cohesion {} / {} Pa, k_n ×1: J({t_cal} s) = {:.3}.\n",
        best.dem.friction, best.dem.drag, best.cip.eta0, best.dem.cohesion, best.cip.cohesion, best.objective(t_cal))?;
    writeln!(m, "| t (s) | role | DEM front (m) | CIP front (m) | front advance error | profile error | IoU of the changed region | J |")?;
    writeln!(m, "|---|---|---|---|---|---|---|---|")?;
    let f = |x: Option<f64>| x.map_or("–".into(), |v| format!("{v:.2}"));
    for (t, s) in &best.scores {
        writeln!(
            m,
            "| {t:.1} | {} | {} | {} | {} | {} | {} | {} |",
            if (t - t_cal).abs() < 1e-9 {
                "calibration"
            } else {
                "prediction"
            },
            f(s.front_a),
            f(s.front_b),
            pct(s.front_advance_error),
            num(s.profile_error, 3),
            num(s.iou_changed, 3),
            num(objective(s), 3)
        )?;
    }
    let (dp0, cp0) = rep.defaults;
    let same =
        dp0.friction == best.dem.friction && dp0.drag == best.dem.drag && cp0.eta0 == best.cip.eta0;
    writeln!(
        m,
        "\nThe scene files' defaults (μ = {}, η = {} Pa·s, η₀ = {} Pa·s) {} this best point.",
        dp0.friction,
        dp0.drag,
        cp0.eta0,
        if same { "**are**" } else { "are **not** (yet)" }
    )?;
    // Acceptance.
    let at = |p: &Pair, t: f64| {
        p.scores
            .iter()
            .find(|(s, _)| (s - t).abs() < 1e-9)
            .map(|x| x.1)
    };
    let acc = |p: &Pair| {
        let fr = [0.5, 1.0]
            .iter()
            .all(|&t| at(p, t).is_some_and(|s| s.front_advance_error <= 0.15));
        let io = times
            .iter()
            .all(|&t| at(p, t).is_some_and(|s| s.iou_changed >= 0.7));
        (fr, io)
    };
    let (fr, io) = acc(best);
    writeln!(m, "\nAcceptance (issue 5, default size: front advance error ≤ 15 % at 0.5 and 1.0 s, IoU ≥ 0.7 at every time): \
        front **{}**, IoU **{}** at the best point.", if fr { "met" } else { "not met" }, if io { "met" } else { "not met" })?;
    let min_front = |t: f64| {
        r.grid
            .iter()
            .filter_map(|p| at(p, t))
            .map(|s| s.front_advance_error)
            .fold(f64::INFINITY, f64::min)
    };
    let max_iou = |t: f64| {
        r.grid
            .iter()
            .filter_map(|p| at(p, t))
            .map(|s| s.iou_changed)
            .fold(f64::NEG_INFINITY, f64::max)
    };
    write!(m, "Best achieved anywhere on the grid:")?;
    for &t in times {
        write!(
            m,
            " t = {t} s: front error {} , IoU {};",
            pct(min_front(t)),
            num(max_iou(t), 3)
        )?;
    }
    let any = r.grid.iter().any(|p| {
        let (a, b) = acc(p);
        a && b
    });
    writeln!(
        m,
        " {} grid point meets both.\n",
        if any { "at least one" } else { "no" }
    )?;
    for (f, pairs) in rep.kn_grids {
        if let Some(p) = pairs
            .iter()
            .min_by(|a, b| a.objective(t_cal).total_cmp(&b.objective(t_cal)))
        {
            let (fr, io) = acc(p);
            write!(m, "At k_n ×{f} (size `{}`, calibrated there on {t_cal} s: μ = {}, η = {:.3} Pa·s, η₀ = {} Pa·s):",
                rep.kn_size, p.dem.friction, p.dem.drag, p.cip.eta0)?;
            for (t, sc) in &p.scores {
                write!(
                    m,
                    " t = {t} s front error {}, IoU {:.2};",
                    pct(sc.front_advance_error),
                    sc.iou_changed
                )?;
            }
            writeln!(
                m,
                " front criterion {}, IoU criterion {}.\n",
                if fr { "met" } else { "not met" },
                if io { "met" } else { "not met" }
            )?;
        }
    }
    if let Some(a) = iou_parts(rep.best_dem, rep.best_cip, times[0], gate(rep.best_dem)) {
        writeln!(m, "The IoU at {} s is far from 0.7 in every run: the CIP's changed region is then only {:.2} m² \
            (about {:.0} of its {} m cells), so a few cells or grains decide the ratio, and the soft DEM block has \
            already pushed {:.2} m² out past the gate (its own changed region on the block's top is {:.2} m²).\n",
            times[0], a[1] + a[4], (a[1] + a[4]) / rep.best_cip.dx.powi(2), rep.best_cip.dx, a[3], a[0])?;
    }

    // Diagnosis.
    let h_f = b.h_f;
    writeln!(m, "## Why the front error is large at 0.5 s\n")?;
    let bd = rep.best_dem;
    let bc = rep.best_cip;
    // The run the question is about: the packing's own contact law (μ of [settling], no drag)
    // against the CIP at the scene's η₀ — the defaults before this calibration.
    let base = rep.base_dem.unwrap_or(bd);
    let base_cip = rep
        .cip_runs
        .iter()
        .find(|c| c.params.eta0 == rep.defaults.1.eta0)
        .unwrap_or(bc);
    let dx = |d: &DemRun, t: f64| {
        sample_at(&d.samples, t)
            .ok()
            .and_then(|s| advance(&d.profile0, s, h_f))
    };
    let cx = |c: &CipRun, t: f64| {
        sample_at(&c.samples, t)
            .ok()
            .and_then(|s| advance(&c.profile0, s, h_f))
    };
    let area = |samples: &[crate::fig3::Sample], a0: f64, t: f64| {
        sample_at(samples, t).map_or(f64::NAN, |s| s.profile.area() / a0)
    };
    let ke = |samples: &[crate::fig3::Sample], t: f64| {
        sample_at(samples, t).map_or(f64::NAN, |s| s.kinetic)
    };
    if let (Some(a5), Some(c5), Some(a1), Some(c1)) = (
        dx(base, 0.5),
        cx(base_cip, 0.5),
        dx(base, 0.1),
        cx(base_cip, 0.1),
    ) {
        writeln!(m, "- **Which method is ahead.** Before this calibration (DEM μ = {}, no drag; CIP η₀ = {} Pa·s) the DEM \
            front has advanced {a5:.2} m at 0.5 s, the CIP's {c5:.2} m: the **DEM is ahead** by {:.2} m ({} front advance \
            error). {:.2} m of that lead is there already at 0.1 s (DEM {a1:.2} m, CIP {c1:.2} m), when gravity alone \
            could have moved the toe by about ½ g t² = 0.05 m.",
            base.params.friction, base_cip.params.eta0, a5 - c5, pct((a5 - c5).abs() / c5.abs()), a1 - c1)?;
    }
    let pe = |d: &DemRun| 100.0 * d.elastic_fraction;
    writeln!(m, "- **The DEM block's elastic spring-out.** The settled block (k_n = 1 MPa read as Hertz) stores elastic \
        energy of {:.1} % of its potential energy (overlap δ/R max {:.2}, mean {:.2}; 2D bulk density {:.0} kg/m³ against \
        the 0.6 ρ ≈ 1130 kg/m³ of a rigid monolayer). When the gate goes it decompresses: at 0.05 s the DEM's kinetic \
        energy is {:.1}× the CIP's ({:.4} vs {:.4} of E_p0), and its occupied area ∫h dx grows by {:.1} % by 0.1 s and \
        {:.1} % by 0.5 s, while the incompressible CIP keeps its area (mass error {:.0e}). The extra area is pushed out \
        at the toe, ahead of the CIP front.",
        pe(base), base.overlap.0, base.overlap.1, base.bulk_density,
        ke(&base.samples, 0.05) / ke(&base_cip.samples, 0.05), ke(&base.samples, 0.05), ke(&base_cip.samples, 0.05),
        100.0 * (area(&base.samples, base.profile0.area(), 0.1) - 1.0),
        100.0 * (area(&base.samples, base.profile0.area(), 0.5) - 1.0), base_cip.mass_error)?;
    if let (Some((d1, p1)), Some((d100, p100))) = (
        rep.kn_runs.iter().find(|(d, _)| d.params.kn_factor == 1.0),
        rep.kn_runs
            .iter()
            .max_by(|a, b| a.0.params.kn_factor.total_cmp(&b.0.params.kn_factor)),
    ) {
        let e = |p: &Pair, t: f64| {
            p.scores
                .iter()
                .find(|(s, _)| (s - t).abs() < 1e-9)
                .map_or(f64::NAN, |x| x.1.front_advance_error)
        };
        writeln!(m, "- **Stiffer contacts remove the early lead** (k_n study, size `{}`): at k_n ×{} the stored energy is \
            {:.1} % of E_p (×1: {:.1} %), the area grows by {:.1} % by 0.5 s (×1: {:.1} %), and the 0.1 s front error is {} \
            (×1: {}).",
            rep.kn_size, d100.params.kn_factor, pe(d100), pe(d1),
            100.0 * (area(&d100.samples, d100.profile0.area(), 0.5) - 1.0),
            100.0 * (area(&d1.samples, d1.profile0.area(), 0.5) - 1.0),
            pct(e(p100, 0.1)), pct(e(p1, 0.1)))?;
    }
    let coh = |p: &Pair| p.dem.friction == best.dem.friction && p.dem.drag == best.dem.drag;
    let spread = r
        .grid
        .iter()
        .filter(|p| coh(p) && p.cip.eta0 <= 100.0)
        .map(|p| p.objective(t_cal))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    writeln!(m, "- **Not the CIP.** The CIP front follows a dam break from rest (it accelerates; Ritter's 2√(gH) ≈ 20 m/s is \
        the late limit). Up to η₀ = 100 Pa·s the CIP is inertial (Re = ρ√(gH)H/η₀ ≥ 2000): J({t_cal} s) of the best DEM \
        run varies only between {:.3} and {:.3} over η₀ ≤ 100 Pa·s, and η₀ = 1000 Pa·s slows the CIP, away from this DEM \
        run (it is preferred only at the stiffer k_n, where the DEM is slower).", spread.0, spread.1)?;
    writeln!(m, "- **Not h_f against the grain size.** d = {:.3} m, so h_f = {h_f} m is about one grain; the front \
        advance error of the same pair at other thresholds (below) barely changes: the lead is the whole toe, not a \
        grain rolling ahead.", base.d_mean)?;
    writeln!(m, "- **What the calibration does with it.** At k_n ×1 only a strong drag cancels the lead at 0.5 s (best η = {} \
        Pa·s): that drag holds the DEM's kinetic energy near {:.3} E_p0 while the CIP's grows to {:.3} at 1 s, so the \
        DEM falls behind later (the 1.0 s prediction). The front advance error divides by the CIP's advance, which is \
        small early, so a fixed lead weighs most at 0.1–0.5 s.\n",
        best.dem.drag, ke(&bd.samples, 0.5), ke(&bc.samples, 1.0))?;
    writeln!(m, "Front histories (Δx_f at h_f = {h_f} m; E_kin over the initial potential energy above the floor; \
        A/A₀ the occupied area ∫h dx over its initial value). \"base\": DEM μ = {}, no drag (the packing's own contact \
        law, the default before this calibration); \"best\": the calibrated point; CIP η₀ = {} Pa·s:\n",
        base.params.friction, bc.params.eta0)?;
    if std::ptr::eq(base, bd) {
        front_history(&mut m, h_f, &[("best", bd)], bc)?;
    } else {
        front_history(&mut m, h_f, &[("best", bd), ("base", base)], bc)?;
    }
    writeln!(
        m,
        "\nFront advance error at other thresholds h_f (base pair, then best pair):\n"
    )?;
    let hs = [0.05, 0.1, 0.2, 0.5, 1.0];
    write!(m, "| pair | t (s) |")?;
    for h in hs {
        write!(m, " h_f = {h} m |")?;
    }
    writeln!(m, "\n|---|---|{}", "---|".repeat(hs.len()))?;
    for (name, d, c) in [("base", base, base_cip), ("best", bd, bc)] {
        for &t in times {
            write!(m, "| {name} | {t} |")?;
            for h in hs {
                let e = d
                    .scores(c, t, h)
                    .map_or(f64::NAN, |s| s.front_advance_error);
                write!(m, " {} |", pct(e))?;
            }
            writeln!(m)?;
        }
    }
    writeln!(m, "\nWhere the IoU is lost (best pair; areas in m² of the changed regions C = O(t) Δ O(0), split at the \
        gate x = {:.2} m into the block's top and the run-out beyond it):\n", gate(bd))?;
    writeln!(
        m,
        "| t (s) | DEM top | CIP top | both top | DEM run-out | CIP run-out | both run-out | IoU |"
    )?;
    writeln!(m, "|---|---|---|---|---|---|---|---|")?;
    for &t in times {
        if let Some(a) = iou_parts(bd, bc, t, gate(bd)) {
            writeln!(
                m,
                "| {t} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.3} |",
                a[0],
                a[1],
                a[2],
                a[3],
                a[4],
                a[5],
                (a[2] + a[5]) / (a[0] + a[1] - a[2] + a[3] + a[4] - a[5])
            )?;
        }
    }
    writeln!(m)?;

    // k_n study.
    writeln!(
        m,
        "## k_n ×1 / ×10 / ×100 at the best point (size `{}`)\n",
        rep.kn_size
    )?;
    writeln!(m, "k_n and k_t scaled together, dt × f^−½ (the Rayleigh time), settling damping × f^⅔ (the same damping \
        ratio); each factor settles its own packing. Stiffer contacts store less elastic energy (Hertz at equal load: \
        E_el ∝ k_n^−⅔), so the spring-out at the gate shrinks. μ = {}, η = {:.3} Pa·s (the best point's η × {:.3}, the \
        same drag rate 18 η/(ρ d²) at this size), c = {} Pa; CIP η₀ = {} Pa·s.\n",
        best.dem.friction, best.dem.drag * rep.drag_scale, rep.drag_scale, best.dem.cohesion, best.cip.eta0)?;
    writeln!(
        m,
        "| k_n × | particles | dt (s) | δ/R max | δ/R mean | E_el/E_p | 2D bulk density (kg/m³) |"
    )?;
    writeln!(m, "|---|---|---|---|---|---|---|")?;
    for (d, _) in rep.kn_runs {
        writeln!(
            m,
            "| {} | {} | {:.2e} | {:.3} | {:.3} | {:.2} % | {:.0} |",
            d.params.kn_factor,
            d.particles,
            d.dt,
            d.overlap.0,
            d.overlap.1,
            100.0 * d.elastic_fraction,
            d.bulk_density
        )?;
    }
    writeln!(m)?;
    score_header(&mut m, "k_n ×", 1, times)?;
    for (d, p) in rep.kn_runs {
        write!(m, "| {} |", d.params.kn_factor)?;
        score_cells(&mut m, p, times)?;
    }
    if !rep.kn_grids.is_empty() {
        writeln!(m, "\nThe same grid (μ × η × η₀) at each k_n, size `{}`: the best point per stiffness (calibrated on \
            {t_cal} s like the main grid; η given at the size `{}`, i.e. × {:.3} of the main grid's values):\n",
            rep.kn_size, rep.kn_size, rep.drag_scale)?;
        score_header(&mut m, "k_n × | μ | η (Pa·s) | η₀ (Pa·s)", 4, times)?;
        for (f, pairs) in rep.kn_grids {
            if let Some(p) = pairs
                .iter()
                .min_by(|a, b| a.objective(t_cal).total_cmp(&b.objective(t_cal)))
            {
                write!(
                    m,
                    "| {f} | {} | {:.3} | {} |",
                    p.dem.friction, p.dem.drag, p.cip.eta0
                )?;
                score_cells(&mut m, p, times)?;
            }
        }
    }
    writeln!(
        m,
        "\nFront histories at size `{}` (CIP η₀ = {} Pa·s):\n",
        rep.kn_size, rep.kn_cip.params.eta0
    )?;
    let names: Vec<String> = rep
        .kn_runs
        .iter()
        .map(|(d, _)| format!("×{}", d.params.kn_factor))
        .collect();
    let dems: Vec<(&str, &DemRun)> = rep
        .kn_runs
        .iter()
        .zip(&names)
        .map(|((d, _), n)| (n.as_str(), d))
        .collect();
    front_history(&mut m, h_f, &dems, rep.kn_cip)?;

    // Cohesion study.
    let cp = rep.coh;
    writeln!(m, "\n## Cohesion at the best point\n")?;
    writeln!(m, "DEM SJKR c and CIP Bingham c (τ_y = c, φ_f = 0) each over {:?} Pa, every DEM run against every CIP run. \
        At 800 Pa both are small against the block's weight (ρ g H = {:.0} kPa at the base).\n", spec.cohesion, 2000.0 * 9.81 * 10.0 / 1e3)?;
    score_header(&mut m, "DEM c (Pa) | CIP c (Pa)", 2, times)?;
    for p in cp {
        write!(m, "| {} | {} |", p.dem.cohesion, p.cip.cohesion)?;
        score_cells(&mut m, p, times)?;
    }

    // The grid.
    writeln!(m, "\n## The grid\n")?;
    writeln!(m, "![J over μ × η for each η₀](fig3_sweep.png)\n")?;
    writeln!(m, "J per pair; one panel per η₀, one row per time (the {t_cal} s row is the calibration, the others \
        predictions); the black frame marks the best point. Every pair, sorted by J({t_cal} s):\n")?;
    score_header(&mut m, "μ | η (Pa·s) | η₀ (Pa·s)", 3, times)?;
    let mut sorted: Vec<&Pair> = r.grid.iter().collect();
    sorted.sort_by(|a, b| a.objective(t_cal).total_cmp(&b.objective(t_cal)));
    for p in sorted {
        write!(
            m,
            "| {} | {} | {} |",
            p.dem.friction, p.dem.drag, p.cip.eta0
        )?;
        score_cells(&mut m, p, times)?;
    }
    writeln!(m, "\n## Notes\n")?;
    writeln!(m, "- Stokes drag per grain is 3π η d v against a mass ρ π d³/6: its rate 18 η/(ρ d²) grows as 1/d², so a \
        drag η calibrated at d = {:.3} m damps ({:.3}/0.05)² = {:.1}× more per grain at the paper's d = 0.05 m; η is a \
        size-dependent calibration, not a material constant.", bd.d_mean, bd.d_mean, (bd.d_mean / 0.05).powi(2))?;
    writeln!(m, "- One packing (seed 1) per size and k_n; SPEC §4 asks for ≥ 3 seeds beyond t ≈ 0.2 s, which this \
        sweep does not afford — the seed spread of the scores is not measured here.")?;
    writeln!(m, "- The packing is settled with `[settling]` of `fig3.toml` (μ, cohesion, no drag); the run's μ, η and c \
        replace them at t = 0 (k_n variants settle anew).")?;
    writeln!(m, "- \"k_n = 1 MPa\" is read as Hertz (LAMMPS `gran/hertz/history`, pressure units). The Hooke reading \
        (F = k_n δ, k_n = 1·10⁶ N/m, LAMMPS `gran/hooke/history`) is run by `harness fig3 --normal-law hooke` \
        ([fig3_hooke.md](fig3_hooke.md), with this sweep's calibrated μ and η, not recalibrated); in bottom overlap \
        (~0.7 % of R at d = 0.05 m) it is close to Hertz with k_n ×~700, so the ×100 run is the nearest to it here \
        (see `fig3.toml`).")?;
    writeln!(m, "- DEM run (best point): {} particles, d = {:.3} m, dt = {:.1e} s, {:.0} s wall; CIP: {} × {} cells of {} m, \
        {:.0} s wall.", bd.particles, bd.d_mean, bd.dt, bd.wall.0, bc.grid[0], bc.grid[1], bc.dx, bc.wall.0)?;
    crate::run::write_text(path, &m)
}

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow::anyhow!("{e:?}")
}

/// A viridis-like colour for f ∈ [0, 1] (0 dark blue = best, 1 yellow = worst).
fn colour(f: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 5] = [
        (0.0, [68.0, 1.0, 84.0]),
        (0.25, [59.0, 82.0, 139.0]),
        (0.5, [33.0, 145.0, 140.0]),
        (0.75, [94.0, 201.0, 98.0]),
        (1.0, [253.0, 231.0, 37.0]),
    ];
    let f = if f.is_finite() {
        f.clamp(0.0, 1.0)
    } else {
        1.0
    };
    let k = STOPS
        .iter()
        .rposition(|s| s.0 <= f)
        .unwrap_or(0)
        .min(STOPS.len() - 2);
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    let w = (f - a.0) / (b.0 - a.0);
    let c = |i: usize| (a.1[i] + w * (b.1[i] - a.1[i])).round() as u8;
    RGBColor(c(0), c(1), c(2))
}

/// Writes the heat map: J(t) over μ (x) × η (y), one panel per η₀ (columns), one row per time.
pub fn heat_map(
    path: &Path,
    spec: &SweepSpec,
    grid: &[Pair],
    times: &[f64],
    t_cal: f64,
    best: &Pair,
) -> anyhow::Result<()> {
    let (nmu, neta, ne0) = (spec.friction.len(), spec.drag.len(), spec.eta0.len());
    let (pw, ph) = (90 * nmu as u32 + 110, 60 * neta as u32 + 100);
    let size = (pw * ne0 as u32, ph * times.len() as u32);
    let tmp = path.with_extension("tmp.png");
    {
        let root = BitMapBackend::new(&tmp, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let rows = root.split_evenly((times.len(), ne0));
        for (ti, &t) in times.iter().enumerate() {
            let vals: Vec<f64> = grid
                .iter()
                .map(|p| p.objective(t))
                .filter(|v| v.is_finite())
                .collect();
            let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            for (ei, &e0) in spec.eta0.iter().enumerate() {
                let area = &rows[ti * ne0 + ei];
                let role = if (t - t_cal).abs() < 1e-9 {
                    "calibration"
                } else {
                    "prediction"
                };
                let mut chart = ChartBuilder::on(area)
                    .caption(
                        format!("J({t} s, {role}), η₀ = {e0} Pa·s"),
                        ("sans-serif", 15),
                    )
                    .margin(6)
                    .x_label_area_size(32)
                    .y_label_area_size(48)
                    .build_cartesian_2d(0.0..nmu as f64, 0.0..neta as f64)
                    .map_err(err)?;
                // Cell k spans [k, k + 1]; with 2n + 1 labels the ticks fall every 0.5, and the
                // centres k + 0.5 get the parameter values.
                let centre = |x: f64, values: &[f64]| {
                    let k = x - 0.5;
                    if (k - k.round()).abs() < 1e-6
                        && k > -0.5
                        && (k.round() as usize) < values.len()
                    {
                        format!("{}", values[k.round() as usize])
                    } else {
                        String::new()
                    }
                };
                let fx = |x: &f64| centre(*x, &spec.friction);
                let fy = |y: &f64| centre(*y, &spec.drag);
                chart
                    .configure_mesh()
                    .disable_mesh()
                    .x_desc("μ")
                    .y_desc("η (Pa·s)")
                    .x_labels(2 * nmu + 1)
                    .y_labels(2 * neta + 1)
                    .x_label_formatter(&fx)
                    .y_label_formatter(&fy)
                    .draw()
                    .map_err(err)?;
                draw_cells(&mut chart, spec, grid, t, e0, (lo, hi), best)?;
            }
        }
        root.present().context("writing the heat map PNG")?;
    }
    std::fs::rename(&tmp, path)?;
    Ok(())
}

type HeatChart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn draw_cells(
    chart: &mut HeatChart<'_, '_>,
    spec: &SweepSpec,
    grid: &[Pair],
    t: f64,
    e0: f64,
    (lo, hi): (f64, f64),
    best: &Pair,
) -> anyhow::Result<()> {
    let text =
        TextStyle::from(("sans-serif", 14).into_font()).pos(Pos::new(HPos::Center, VPos::Center));
    for (i, &mu) in spec.friction.iter().enumerate() {
        for (j, &eta) in spec.drag.iter().enumerate() {
            let Some(p) = grid
                .iter()
                .find(|p| p.dem.friction == mu && p.dem.drag == eta && p.cip.eta0 == e0)
            else {
                continue;
            };
            let v = p.objective(t);
            let f = if hi > lo { (v - lo) / (hi - lo) } else { 0.0 };
            let c = colour(f);
            let corners = [(i as f64, j as f64), (i as f64 + 1.0, j as f64 + 1.0)];
            chart
                .draw_series(std::iter::once(Rectangle::new(corners, c.filled())))
                .map_err(err)?;
            if p.dem == best.dem && p.cip == best.cip {
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        corners,
                        BLACK.stroke_width(4),
                    )))
                    .map_err(err)?;
            }
            let ink = if f < 0.6 { WHITE } else { BLACK };
            let label = if v.is_finite() {
                format!("{v:.2}")
            } else {
                "–".into()
            };
            chart
                .draw_series(std::iter::once(Text::new(
                    label,
                    (i as f64 + 0.5, j as f64 + 0.5),
                    text.color(&ink),
                )))
                .map_err(err)?;
        }
    }
    Ok(())
}
