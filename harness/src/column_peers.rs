//! `harness column --peers`: the sand column run by LAMMPS and LIGGGHTS from the very packings
//! geoflow runs, measured by the same pile code (`pile.rs`), side by side (issue 10). YADE is
//! not run: its Hertz–Mindlin springs do not map (`peers/yade.rs`); the report says why, with
//! the numbers of a probe run on the installed YADE.
//!
//! Which parameter set each peer runs, and why:
//! - **LAMMPS** (`gran/hertz/history`, see `peers/lammps.rs`) runs set 1, the paper literally
//!   (LAMMPS-form γ's, no rolling resistance): the one set whose law LAMMPS has; the mapping is
//!   exact (the golden parity fixtures show round-off agreement of this command set);
//! - **LIGGGHTS** (`model hertz tangential history rolling_friction epsd2`, see
//!   `peers/liggghts.rs`) runs set 2 (restitution damping, EPSD2): its k_t follows from ν, so
//!   the geoflow run it is compared with takes LIGGGHTS's k_t (ν = [`LIGGGHTS_NU`]) instead of
//!   the paper's 2/7 k_n — the comparison is of codes, not of two tangential springs.
//!
//! Both codes start from the same state: the settled packing of the seed, at rest, the tube
//! removed at t = 0, contact histories at zero (a data file carries none, so the geoflow run
//! here clears them too; this is the only difference from `harness column`'s own runs), and run
//! the same simulated time with the same dt and skin. The result of each pair of runs is cached
//! in `.cache/packings/peers/` by the geoflow run scene, the peer's input text, its version and
//! [`dem_core::PHYSICS_REVISION`].
//!
//! Pass criteria (issue 10), evaluated in the report: D99 within [`EARLY_BAND`] up to
//! [`EARLY_UNTIL`] (before chaos separates the trajectories); after it, at the later sample
//! times, the seed means of the two codes within two standard deviations (the larger seed
//! spread of the two); the final D_h compared only for sets that come to rest.

use crate::cache;
use crate::column::{self, Benchmark, Law, RunSpec};
use crate::peers::{self, lammps, liggghts, DemCase, Peer, PeerRun};
use crate::pile::pile_metrics;
use crate::run::prepare;
use crate::scene::Scene;
use anyhow::Context;
use dem_core::Simulation;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// Poisson's ratio of the LIGGGHTS translation (a common value for quartz sand).
pub const LIGGGHTS_NU: f64 = 0.3;
/// D99 agreement required up to [`EARLY_UNTIL`] (relative).
pub const EARLY_BAND: f64 = 0.02;
/// End of the deterministic comparison (s).
pub const EARLY_UNTIL: f64 = 0.2;

/// One measurement of a pile.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct Point {
    /// Time (s).
    pub t: f64,
    /// D_h (m).
    pub d_h: f64,
    /// D99 (m).
    pub d99: f64,
    /// Height at the axis (m).
    pub h: f64,
}

/// One code's run of one seed.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CodeRun {
    /// "geoflow", "LAMMPS", "LIGGGHTS".
    pub code: String,
    /// Version (commit, package version).
    pub version: String,
    /// Threads or processes.
    pub workers: usize,
    /// Particles.
    pub particles: usize,
    /// Steps.
    pub steps: u64,
    /// Wall seconds (the time-step loop: geoflow's run loop, the peer's "Loop time").
    pub wall_seconds: f64,
    /// Measurements.
    pub series: Vec<Point>,
    /// Reached the at-rest criterion (geoflow only; `None` for peers).
    pub at_rest: Option<bool>,
}

impl CodeRun {
    /// Particle-steps per second.
    pub fn rate(&self) -> f64 {
        self.particles as f64 * self.steps as f64 / self.wall_seconds.max(1e-12)
    }
}

/// A geoflow/peer pair on one seed.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Pair {
    /// Seed.
    pub seed: u64,
    /// geoflow's run.
    pub geoflow: CodeRun,
    /// The peer's run.
    pub peer: CodeRun,
    /// Where the peer's files are.
    pub dir: String,
}

/// One comparison: a peer on a parameter set over seeds.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Comparison {
    /// Peer.
    pub peer: Peer,
    /// Set key.
    pub set: String,
    /// Set label.
    pub label: String,
    /// Law as run by geoflow (after any alignment).
    pub law: String,
    /// Differences between the two runs (translation notes, alignment).
    pub notes: Vec<String>,
    /// Runs by seed.
    pub pairs: Vec<Pair>,
}

/// The peers part of the column report.
#[derive(Clone, Debug, Default)]
pub struct PeersReport {
    /// Comparisons run or loaded.
    pub comparisons: Vec<Comparison>,
    /// Peers that were missing or could not run, with the reason.
    pub skipped: Vec<String>,
    /// Peers not run because their model does not map, with the reason
    /// ([`peers::yade::not_run_reason`]).
    pub not_run: Vec<String>,
}

/// The peer of each set.
pub fn plan() -> [(Peer, &'static str); 2] {
    [(Peer::Lammps, "literal"), (Peer::Liggghts, "published")]
}

fn measure(x: &[[f64; 3]], r: &[f64], t: f64, d: f64) -> Point {
    let m = pile_metrics(x, r, [0.0, 0.0], d);
    Point {
        t,
        d_h: m.d_h,
        d99: m.d99,
        h: m.height_axis,
    }
}

fn measure_sim(sim: &Simulation<3>, d: f64) -> Point {
    let x: Vec<[f64; 3]> = sim.particles.x.iter().map(|v| [v[0], v[1], v[2]]).collect();
    measure(&x, &sim.particles.radius, sim.time, d)
}

/// The state both codes start from, the box of the run scene, the cache key and the notes.
struct Start {
    sim: Simulation<3>,
    lo: [f64; 3],
    hi: [f64; 3],
    key_text: String,
    notes: Vec<String>,
}

/// The state both codes start from, and the box of the run scene.
fn start_state(b: &Benchmark, spec: &RunSpec, peer: Peer, progress: bool) -> anyhow::Result<Start> {
    let (prep_text, run_text) = column::scenes(b, spec)?;
    let scene_path = column::root().join(&b.scene);
    let prep_scene = Scene::parse(&prep_text, &scene_path)?;
    let (settled, _, _) = prepare::<3>(&prep_scene, &prep_text, &scene_path, progress)?;
    let run_scene = Scene::parse(&run_text, &scene_path)?;
    let built = run_scene.build::<3>(&run_text, &scene_path)?;
    let mut config = built.config.clone();
    let mut notes = vec![
        "both codes start from the settled packing at rest with contact histories at zero \
         (geoflow's own column runs keep the settled histories)"
            .to_string(),
    ];
    if peer == Peer::Liggghts {
        let kt = liggghts::kt_of(config.contact.kn, LIGGGHTS_NU);
        notes.push(format!(
            "geoflow takes LIGGGHTS's tangential constant k_t = 8G* = {kt:.4e} Pa (ν = \
             {LIGGGHTS_NU}, k_t/k_n = {:.3}) instead of the set's {:.4e} Pa, so both codes run \
             one law",
            kt / config.contact.kn,
            config.contact.kt
        ));
        config.contact.kt = kt;
    }
    // Histories cleared: a new simulation from the settled particles.
    let sim = Simulation::new(config, settled.particles, built.walls.clone())?;
    let d = &run_scene.domain;
    let lo: Vec<f64> = d.lo.get_ref().iter().map(|l| l.0).collect();
    let hi: Vec<f64> = d.hi.get_ref().iter().map(|l| l.0).collect();
    // Key of the cached pair: what geoflow runs.
    let key_text = format!(
        "{run_text}\n# peers: {peer:?}, kt = {:?}\n",
        sim.config.contact.kt
    );
    Ok(Start {
        sim,
        lo: [lo[0], lo[1], lo[2]],
        hi: [hi[0], hi[1], hi[2]],
        key_text,
        notes,
    })
}

/// Runs geoflow from `sim` for `steps`, measuring every `every` steps.
fn run_geoflow(mut sim: Simulation<3>, steps: u64, every: u64, d: f64) -> anyhow::Result<CodeRun> {
    sim.setup();
    let n = sim.particles.len();
    let mut series = vec![measure_sim(&sim, d)];
    let g = sim.config.gravity.map_or(9.81, |g| g.g.norm());
    let crit = dem_core::packing::AtRest::default();
    let mut below_since: Option<f64> = None;
    let mut at_rest = false;
    let start = Instant::now();
    let mut done = 0;
    while done < steps {
        let k = every.min(steps - done);
        sim.run(k).context("geoflow run of the peer comparison")?;
        done += k;
        series.push(measure_sim(&sim, d));
        if dem_core::packing::kinetic_ratio(&sim, g) < crit.threshold {
            let since = *below_since.get_or_insert(sim.time);
            at_rest |= sim.time - since >= crit.hold - 1e-12;
        } else {
            below_since = None;
        }
    }
    Ok(CodeRun {
        code: "geoflow".into(),
        version: crate::run::version()
            .trim_start_matches("geoflow ")
            .to_string(),
        workers: rayon::current_num_threads(),
        particles: n,
        steps: done,
        wall_seconds: start.elapsed().as_secs_f64(),
        series,
        at_rest: Some(at_rest),
    })
}

/// Runs (or loads) one geoflow/peer pair.
fn pair(
    b: &Benchmark,
    spec: &RunSpec,
    peer: Peer,
    out_dir: &Path,
    progress: bool,
    fresh: bool,
    compute: bool,
) -> anyhow::Result<Option<(Pair, Vec<String>)>> {
    let Start {
        sim,
        lo,
        hi,
        key_text,
        mut notes,
    } = start_state(b, spec, peer, progress)?;
    let dt = sim.config.dt;
    let every = ((b.sample_every / dt).round() as u64).max(1);
    let n = sim.particles.len();
    let d = 2.0 * sim.particles.radius.iter().sum::<f64>() / n.max(1) as f64;
    let name = format!("{}-{}", spec.name(), peer.package());
    let case = DemCase {
        name: name.clone(),
        sim: &sim,
        lo,
        hi,
        duration: b.t_max,
        dump_every: every,
    };
    let tr = match peer {
        Peer::Lammps => lammps::translate(&case)?,
        Peer::Liggghts => liggghts::translate(&case, LIGGGHTS_NU)?,
        other => anyhow::bail!("{} does not run the column", other.name()),
    };
    notes.extend(tr.notes.iter().cloned());
    let info = peers::find(peer);
    let version = info.package_version.clone().unwrap_or_default();
    let file = cache::path_for(
        &cache::cache_dir().join("peers"),
        &name,
        &(dem_core::PHYSICS_REVISION, &key_text, &tr.input, &version),
    )?;
    if !fresh {
        if let Some(p) = cache::load::<Pair>(&file) {
            return Ok(Some((p, notes)));
        }
    }
    if !compute {
        return Ok(None);
    }
    if !info.available() {
        anyhow::bail!(peers::missing(peer));
    }
    let workers = rayon::current_num_threads();
    let dir = out_dir.join(&name);
    eprintln!(
        "peers: {} on `{}` seed {} ({} spheres, {} steps), then geoflow",
        peer.name(),
        spec.set,
        spec.seed,
        n,
        tr.steps
    );
    let run: PeerRun = peers::run_translation(peer, &dir, &name, &tr, n, workers)?;
    let frames = peers::read_dump(&dir.join(&tr.dump), dt)?;
    let mut series = Vec::new();
    for f in &frames {
        series.push(measure(&f.x, &f.radius, f.time.unwrap_or(0.0), d));
    }
    let peer_run = CodeRun {
        code: peer.name().into(),
        version: run.version.clone(),
        workers: run.procs,
        particles: n,
        steps: run.steps,
        wall_seconds: run.loop_seconds.unwrap_or(run.wall_seconds),
        series,
        at_rest: None,
    };
    // The dump is large and re-creatable; the input, data and log stay for inspection.
    let _ = std::fs::remove_file(dir.join(&tr.dump));
    let geo = run_geoflow(sim, tr.steps, every, d)?;
    let p = Pair {
        seed: spec.seed,
        geoflow: geo,
        peer: peer_run,
        dir: dir.display().to_string(),
    };
    cache::store(&file, &p)?;
    Ok(Some((p, notes)))
}

/// Runs (`compute`) or loads from the cache the comparisons of [`plan`] for the size's seeds.
/// A missing peer or a failed peer run is reported in [`PeersReport::skipped`], not an error.
///
/// # Errors
///
/// geoflow's own preparation failing.
#[allow(clippy::too_many_arguments)]
pub fn run(
    b: &Benchmark,
    size: &str,
    seeds: &[u64],
    laws: &[(String, Law)],
    out_dir: &Path,
    progress: bool,
    fresh: bool,
    compute: bool,
) -> anyhow::Result<PeersReport> {
    let mut rep = PeersReport::default();
    let a0 = b.fill_height / b.tube_radius;
    for (peer, set) in plan() {
        let Some((_, law)) = laws.iter().find(|(k, _)| k == set) else {
            continue;
        };
        if compute && !peers::find(peer).available() {
            rep.skipped.push(peers::missing(peer));
            continue;
        }
        let mut cmp = Comparison {
            peer,
            set: set.to_string(),
            label: b.sets.get(set).map_or(set.to_string(), |s| s.label.clone()),
            law: String::new(),
            notes: vec![],
            pairs: vec![],
        };
        for &seed in seeds {
            let spec = RunSpec {
                size: size.to_string(),
                set: set.to_string(),
                seed,
                aspect: a0,
                law: *law,
                lift_speed: None,
            };
            match pair(b, &spec, peer, out_dir, progress, fresh, compute) {
                Ok(Some((p, notes))) => {
                    cmp.notes = notes;
                    cmp.pairs.push(p);
                }
                Ok(None) => {}
                Err(e) => {
                    rep.skipped
                        .push(format!("{} on `{set}` seed {seed}: {e:#}", peer.name()));
                }
            }
        }
        cmp.law = law_text(law);
        if !cmp.pairs.is_empty() {
            rep.comparisons.push(cmp);
        }
    }
    // YADE: its Hertz–Mindlin springs do not map (peers/yade.rs); with --peers the probe
    // measures why on the installed YADE (a few seconds).
    let mut reason = peers::yade::not_run_reason(None);
    if compute && peers::find(Peer::Yade).available() {
        match peers::yade::run_probe(&out_dir.join("yade-probe")) {
            Ok(p) => reason = peers::yade::not_run_reason(Some(&p)),
            Err(e) => reason.push_str(&format!(" (The probe did not run: {e:#}.)")),
        }
    }
    rep.not_run.push(reason);
    Ok(rep)
}

fn law_text(l: &Law) -> String {
    let mut s = format!("μ = {}", l.friction);
    if let Some((gn, gt)) = l.gammas {
        let _ = write!(s, ", γ_n = {gn}, γ_t = {gt}");
    }
    if let Some(e) = l.restitution {
        let _ = write!(s, ", e = {e}");
    }
    if let Some(m) = l.mu_r {
        let _ = write!(s, ", EPSD2 μ_r = {m}");
    }
    s
}

/// The value of a series at time `t` (the nearest sample within half a sampling interval).
fn at(series: &[Point], t: f64) -> Option<Point> {
    series
        .iter()
        .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
        .copied()
        .filter(|p| (p.t - t).abs() < 1e-3)
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    column::mean_sd(v)
}

/// The worst relative D99 difference up to [`EARLY_UNTIL`] of a pair.
pub fn early_worst(p: &Pair) -> f64 {
    p.geoflow
        .series
        .iter()
        .filter(|g| g.t <= EARLY_UNTIL + 1e-9)
        .filter_map(|g| at(&p.peer.series, g.t).map(|q| (g.d99 - q.d99).abs() / q.d99))
        .fold(0.0, f64::max)
}

/// The Markdown section.
pub fn markdown(rep: &PeersReport, compute: bool) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "## Peers: LAMMPS and LIGGGHTS on the same packings\n");
    if rep.comparisons.is_empty() && rep.skipped.is_empty() {
        let _ = writeln!(
            md,
            "No peer comparison at this size{}: `harness column --peers` runs them \
             (`harness peers check` says which peers are installed).\n",
            if compute { "" } else { " in the cache" }
        );
        for s in &rep.not_run {
            let _ = writeln!(md, "- {s}\n");
        }
        return md;
    }
    let _ = writeln!(
        md,
        "Each peer runs the set whose law it has, from the same settled packing per seed (contact \
         histories at zero in both codes), the tube removed at t = 0, with the same dt, skin and \
         duration; every pile metric is computed by geoflow's pile code from the peer's dump. \
         Criteria (issue 10): D99 within {:.0} % up to t = {EARLY_UNTIL} s; later, seed means within \
         two standard deviations (the larger spread of the two codes); final D_h compared only \
         for sets that come to rest.\n",
        100.0 * EARLY_BAND
    );
    for s in &rep.skipped {
        let _ = writeln!(md, "- skipped: {s}");
    }
    for s in &rep.not_run {
        let _ = writeln!(md, "- {s}");
    }
    if !rep.skipped.is_empty() || !rep.not_run.is_empty() {
        md.push('\n');
    }
    for c in &rep.comparisons {
        let _ = writeln!(md, "### {} — set {} ({})\n", c.peer.name(), c.label, c.law);
        for n in &c.notes {
            let _ = writeln!(md, "- {n}");
        }
        md.push('\n');
        // Early, per seed.
        let _ = writeln!(
            md,
            "D99 (cm) up to t = {EARLY_UNTIL} s, per seed (geoflow / {}):\n",
            c.peer.name()
        );
        let times: Vec<f64> = c.pairs[0]
            .geoflow
            .series
            .iter()
            .map(|p| p.t)
            .filter(|&t| t > 0.0 && t <= EARLY_UNTIL + 1e-9)
            .collect();
        let _ = write!(md, "| seed |");
        for t in &times {
            let _ = write!(md, " {t:.2} s |");
        }
        let _ = writeln!(
            md,
            " worst difference | within {:.0} % |",
            100.0 * EARLY_BAND
        );
        let _ = writeln!(md, "|---|{}---|---|", "---|".repeat(times.len()));
        for p in &c.pairs {
            let _ = write!(md, "| {} |", p.seed);
            for &t in &times {
                match (at(&p.geoflow.series, t), at(&p.peer.series, t)) {
                    (Some(g), Some(q)) => {
                        let _ = write!(md, " {:.2} / {:.2} |", 100.0 * g.d99, 100.0 * q.d99);
                    }
                    _ => md.push_str(" – |"),
                }
            }
            let w = early_worst(p);
            let _ = writeln!(
                md,
                " {:.2} % | {} |",
                100.0 * w,
                if w <= EARLY_BAND { "yes" } else { "**no**" }
            );
        }
        md.push('\n');
        // Later: seed means.
        let t_end = c.pairs[0].geoflow.series.last().map_or(0.0, |p| p.t);
        let later: Vec<f64> = [0.3, 0.5, 1.0, t_end]
            .into_iter()
            .filter(|&t| t <= t_end + 1e-9 && t > EARLY_UNTIL)
            .collect();
        let _ = writeln!(
            md,
            "Later times, mean ± sd over {} seed(s):\n",
            c.pairs.len()
        );
        let _ = writeln!(
            md,
            "| t (s) | quantity | geoflow | {} | difference | within 2 sd |",
            c.peer.name()
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|");
        for &t in &later {
            for (q, f) in [("D99 (cm)", 0usize), ("D_h (cm)", 1)] {
                let get = |s: &[Point]| at(s, t).map(|p| if f == 0 { p.d99 } else { p.d_h });
                let g: Vec<f64> = c
                    .pairs
                    .iter()
                    .filter_map(|p| get(&p.geoflow.series))
                    .collect();
                let r: Vec<f64> = c.pairs.iter().filter_map(|p| get(&p.peer.series)).collect();
                if g.is_empty() || r.is_empty() {
                    continue;
                }
                if g.iter().chain(&r).any(|&v| v <= 0.0 || v.is_nan()) {
                    // D_h is 0 when no ring holds a body (a pile spread to a monolayer).
                    let _ = writeln!(md, "| {t:.2} | {q} | – | – | – | – (no pile body) |");
                    continue;
                }
                let (gm, gs) = mean_sd(&g);
                let (rm, rs) = mean_sd(&r);
                let sd = gs.max(rs);
                let within = if g.len() < 2 {
                    "– (one seed)".to_string()
                } else if (gm - rm).abs() <= 2.0 * sd {
                    "yes".into()
                } else {
                    "**no**".into()
                };
                let _ = writeln!(
                    md,
                    "| {t:.2} | {q} | {:.2} ± {:.2} | {:.2} ± {:.2} | {:+.1} % | {within} |",
                    100.0 * gm,
                    100.0 * gs,
                    100.0 * rm,
                    100.0 * rs,
                    100.0 * (gm - rm) / rm
                );
            }
        }
        let rest = c.pairs.iter().all(|p| p.geoflow.at_rest == Some(true));
        let _ = writeln!(
            md,
            "\nFinal D_h: {}.\n",
            if rest {
                "geoflow's piles came to rest, so the last row compares final diameters"
            } else {
                "geoflow's piles did not all come to rest by the end, so no final diameter is compared"
            }
        );
        let _ = writeln!(
            md,
            "| seed | code | workers | particles | steps | loop wall (s) | particle-steps/s |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|---|");
        for p in &c.pairs {
            for r in [&p.geoflow, &p.peer] {
                let _ = writeln!(
                    md,
                    "| {} | {} {} | {} | {} | {} | {:.1} | {:.3e} |",
                    p.seed,
                    r.code,
                    r.version,
                    r.workers,
                    r.particles,
                    r.steps,
                    r.wall_seconds,
                    r.rate()
                );
            }
        }
        md.push('\n');
    }
    md
}

/// Curves for the figure: (label, group, (t, D99)) per code and seed.
pub fn curves(rep: &PeersReport) -> Vec<crate::plot_column::PeerCurve> {
    let mut out = Vec::new();
    for (k, c) in rep.comparisons.iter().enumerate() {
        for (j, p) in c.pairs.iter().enumerate() {
            for (code, r) in [(0, &p.geoflow), (1, &p.peer)] {
                let label = if j == 0 {
                    format!("{} ({})", r.code, c.set)
                } else {
                    String::new()
                };
                out.push((
                    label,
                    2 * k + code,
                    r.series.iter().map(|q| (q.t, q.d99)).collect(),
                ));
            }
        }
    }
    out
}
