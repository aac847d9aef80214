//! `harness bench`: throughput of whole time steps — particle-steps per second of the DEM step
//! loop, cell-steps per second of the CIP step — for each thread count, from the same state.
//! Never asserted in tests (speed is a measurement, not a test).
//!
//! Without `--scene`, the documented workloads of `data/benchmarks/bench.toml` (issue 9):
//! (a) settled 3D packings of 15k and 50k spheres at rest, (b) the 50k packing collapsing (its
//! side walls removed at t = 0), (c) the 2D Figure 3 block at paper resolution, (d) the CIP
//! 50 × 20 m grid at 0.1 and 0.05 m. With `--scene NAME` one DEM scene (a packing settled once,
//! then cached).
//!
//! Each row gives the particles or cells, steps, wall seconds, the rate, the parallel efficiency
//! against the 1-thread row, the neighbour-search share of the DEM time (the rebuilds,
//! `NeighborList::search_seconds`; the rebuild check runs inside the first integration pass and
//! is not in it), the CIP's mean pressure and viscous iterations per step, where a CIP step's
//! time goes phase by phase (`cip_reference::PhaseSeconds`, in the notes) and the solves' memory
//! traffic per iteration (`Cip::iteration_bytes`) against the machine's STREAM-triad rate for a
//! working set of the same size, the process's peak resident memory after the workload (`VmHWM`: monotone over the
//! invocation, so a workload's own peak is at most that) and the 1-minute load average before and
//! after (marked "loaded" when it starts above 0.5 per core; the 1-minute average includes the
//! benchmark's own previous rows, so the mark is conservative).
//!
//! With `--peers` the DEM workloads marked `peers` run in LAMMPS too (`peers/lammps.rs`:
//! `gran/hertz/history`, same packing, law, walls, dt, skin, `neigh_modify delay 0 every 1 check
//! yes`) with as many MPI processes as geoflow has threads, alternating geoflow, LAMMPS, geoflow,
//! LAMMPS so that drift of the machine hits both; each code's better run of the two is reported
//! (LAMMPS: its own "Loop time", setup excluded, as geoflow's timing excludes its set-up and a
//! 10-step warm-up), with the ratio, and beside it the slower run's rate: on a shared host the
//! two rounds can differ by tens of per cent with no sign in the load average.

use crate::run::{machine, prepare, resolve_scene, version};
use crate::scene::Scene;
use anyhow::Context;
use dem_core::walls::WallShape;
use dem_core::Simulation;
use serde::Deserialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One workload of `data/benchmarks/bench.toml`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Workload {
    /// Short name (the report's row label).
    pub name: String,
    /// What it measures.
    pub description: String,
    /// Scene (a name under data/scenes/ or a path).
    pub scene: String,
    /// Steps timed per thread count.
    pub steps: u64,
    /// DEM: remove every wall but the floor at t = 0 (the packing collapses).
    #[serde(default)]
    pub collapse: bool,
    /// DEM: skip the scene's settling (time the state as generated).
    #[serde(default)]
    pub unsettled: bool,
    /// CIP: cell size override (m).
    #[serde(default)]
    pub dx: Option<f64>,
    /// Run in LAMMPS too with `--peers`.
    #[serde(default)]
    pub peers: bool,
    /// DEM: instead of `scene`, the sand column of `data/benchmarks/column.toml` at this size
    /// (its cached settled packing, first seed, `column_set`'s law), collapsing: the tube is
    /// removed at t = 0 as in `harness column`.
    #[serde(default)]
    pub column: Option<String>,
    /// The column's parameter set (a key of `[sets]`, not `from_sweep`).
    #[serde(default)]
    pub column_set: Option<String>,
}

/// `data/benchmarks/bench.toml`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Suite {
    /// Workloads in report order.
    pub workload: Vec<Workload>,
}

/// The 1-minute load average (`/proc/loadavg`), NaN where unreadable.
pub fn load_average() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|x| x.parse().ok()))
        .unwrap_or(f64::NAN)
}

/// The process's peak resident set (`VmHWM`, MiB), NaN where unreadable.
pub fn peak_rss_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

fn counts(threads: &[usize]) -> Vec<usize> {
    let all = cores();
    if !threads.is_empty() {
        threads.to_vec()
    } else if all > 1 {
        vec![1, all]
    } else {
        vec![1]
    }
}

/// Which energy-budget settings a DEM workload is timed with (`--budget`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Budgets {
    /// The scene's setting and, when the scene books the budget, without it as well.
    #[default]
    Both,
    /// The scene's setting only.
    Scene,
    /// Without the budget only (what LAMMPS computes).
    Off,
}

/// How the rows are timed: the command line's `--threads`, `--rounds`, `--budget` and `--steps`.
#[derive(Clone, Debug, Default)]
pub struct Timing {
    /// Thread counts (empty: 1 and all cores).
    pub threads: Vec<usize>,
    /// Rounds of each code per thread count (None: 2 when LAMMPS runs beside, else 1).
    pub rounds: Option<usize>,
    /// The budget settings of the DEM rows.
    pub budget: Budgets,
    /// Steps timed, instead of the workload's own (the suite) or 1000 (`--scene`).
    pub steps: Option<u64>,
}

impl Timing {
    fn counts(&self) -> Vec<usize> {
        counts(&self.threads)
    }

    /// The budget settings timed for a scene whose setting is `scene`.
    fn budgets(&self, scene: bool) -> &'static [bool] {
        match (self.budget, scene) {
            (Budgets::Off, _) | (_, false) => &[false],
            (Budgets::Scene, true) => &[true],
            (Budgets::Both, true) => &[true, false],
        }
    }
}

fn loaded(l: f64) -> &'static str {
    if l > 0.5 * cores() as f64 {
        " (loaded)"
    } else {
        ""
    }
}

const HEADER: &str = "| workload | code | threads / procs | particles or cells | steps | wall s | rate (per s) | parallel efficiency | neighbour share | pressure / viscous iterations per step | peak RSS (MiB) | load before → after |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";

/// geoflow's better timing of one thread count.
struct Timed {
    wall: f64,
    rate: f64,
    share: f64,
    builds: u64,
    load: (f64, f64),
}

/// The slowest of the rounds beside the best one, when there were several:
/// " (slowest round 3.10e6, -12 %)".
fn slowest(rounds: usize, worst: f64, best: f64) -> String {
    if rounds < 2 || !worst.is_finite() {
        return String::new();
    }
    format!(
        " (slowest round {worst:.2e}, {:+.0} %)",
        100.0 * (worst / best - 1.0)
    )
}

/// Rows, notes and geoflow/LAMMPS ratios of one DEM workload.
#[allow(clippy::too_many_arguments)]
fn dem_rows<const D: usize>(
    label: &str,
    sc: &Scene,
    text: &str,
    path: &Path,
    steps: u64,
    how: &Timing,
    collapse: bool,
    unsettled: bool,
    peers: bool,
    table: &mut String,
    notes: &mut Vec<String>,
    ratios: &mut Vec<String>,
) -> anyhow::Result<()> {
    let (mut base, _built, settle) = if unsettled {
        let mut built = sc.build::<D>(text, path)?;
        let parts = std::mem::take(&mut built.particles);
        let sim = Simulation::new(built.config.clone(), parts, built.walls.clone())?;
        (sim, built, None)
    } else {
        eprintln!(
            "{label}: preparing {} (settled once, then cached)",
            path.display()
        );
        prepare::<D>(sc, text, path, true)?
    };
    if let Some(st) = &settle {
        let r = &st.report;
        notes.push(format!(
            "{label}: the packing ({} spheres) {} after {:.2} s of settling (E_kin,trans/(N m g d) = {:.1e}; SPEC §2 asks < 1e-6 held for 50 ms); cached in {}.",
            base.particles.len(),
            if r.at_rest { "came to rest" } else { "was NOT at rest" },
            r.time,
            r.kinetic_ratio,
            st.cache_file
        ));
    }
    if collapse {
        let up = |s: &WallShape<D>| match s {
            WallShape::Plane { normal, .. } => normal[D - 1] > 0.999,
            WallShape::Cylinder { .. } => false,
        };
        for w in &mut base.walls {
            if !up(&w.shape) {
                w.remove_at = Some(base.time);
            }
        }
    }
    let dom = &sc.domain;
    let corner = |v: &[crate::units::Length], z: f64| -> [f64; 3] {
        [v[0].0, v[1].0, v.get(2).map_or(z, |l| l.0)]
    };
    let rmax = base.particles.max_radius();
    let (lo, hi) = (
        corner(dom.lo.get_ref(), -2.0 * rmax),
        corner(dom.hi.get_ref(), 2.0 * rmax),
    );
    time_rows(
        label,
        &base,
        (lo, hi),
        steps,
        how,
        peers,
        table,
        notes,
        ratios,
    )?;
    Ok(())
}

/// Times `base` for `steps` on each thread count: geoflow with the energy budget as the scene
/// has it and, when it is on, again without it (the trajectory is the same; LAMMPS keeps no
/// budget); with `peers`, LAMMPS in the box `lo`–`hi`, alternating.
#[allow(clippy::too_many_arguments)]
fn time_rows<const D: usize>(
    label: &str,
    base: &Simulation<D>,
    (lo, hi): ([f64; 3], [f64; 3]),
    steps: u64,
    how: &Timing,
    peers: bool,
    table: &mut String,
    notes: &mut Vec<String>,
    ratios: &mut Vec<String>,
) -> anyhow::Result<Vec<(usize, &'static str, f64)>> {
    let n = base.particles.len();
    let mut all = Vec::new();
    let lammps = peers && crate::peers::find(crate::peers::Peer::Lammps).available();
    if peers && !lammps {
        notes.push(crate::peers::missing(crate::peers::Peer::Lammps));
    }
    let tmp = std::env::temp_dir().join(format!("geoflow-bench-{}", std::process::id()));
    // The budget settings timed: by default the scene's, and without the budget when the
    // scene has it.
    let budgets = how.budgets(base.config.energy_budget);
    let mut single: Vec<Option<f64>> = vec![None; budgets.len()];
    let mut single_peer: Option<f64> = None;
    // Contacts at the first and the last timed step of the first geoflow run.
    let mut contacts: Option<(Contacts, Contacts)> = None;
    for t in how.counts() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .context("thread pool")?;
        let rounds = how.rounds.unwrap_or(if lammps { 2 } else { 1 }).max(1);
        let mut best: Vec<Option<Timed>> = (0..budgets.len()).map(|_| None).collect();
        let mut best_peer: Option<(f64, f64, (f64, f64))> = None;
        // The slowest round of each code: the spread shows noise the load average misses
        // (another tenant of the host, frequency changes).
        let mut worst: Vec<f64> = vec![f64::INFINITY; budgets.len()];
        let mut worst_peer = f64::INFINITY;
        for _ in 0..rounds {
            for (bi, &budget) in budgets.iter().enumerate() {
                let mut sim = base.clone();
                sim.config.energy_budget = budget;
                let l0 = load_average();
                let (wall, search, builds) =
                    pool.install(|| -> anyhow::Result<(f64, f64, u64)> {
                        sim.setup();
                        sim.run(10)?; // warm-up: first list build and allocations
                        let c0 = contacts.is_none().then(|| Contacts::of(&sim));
                        let b0 = sim.neighbors.builds;
                        let s0 = sim.neighbors.search_seconds;
                        let start = Instant::now();
                        run_shown(&mut sim, steps, label, t)?;
                        let elapsed = start.elapsed().as_secs_f64();
                        if let Some(c0) = c0 {
                            contacts = Some((c0, Contacts::of(&sim)));
                        }
                        Ok((
                            elapsed,
                            sim.neighbors.search_seconds - s0,
                            sim.neighbors.builds - b0,
                        ))
                    })?;
                let rate = n as f64 * steps as f64 / wall;
                worst[bi] = worst[bi].min(rate);
                if best[bi].as_ref().is_none_or(|b| rate > b.rate) {
                    best[bi] = Some(Timed {
                        wall,
                        rate,
                        share: search / wall,
                        builds,
                        load: (l0, load_average()),
                    });
                }
                eprintln!(
                    "{label}: geoflow{}, {t} threads: {rate:.3e} particle-steps/s",
                    if budget { "" } else { " (no energy budget)" }
                );
            }
            if lammps {
                // LAMMPS starts from the state after geoflow's warm-up-free setup: the same
                // particles, walls (removed ones left out) and law.
                let case = crate::peers::DemCase {
                    name: "bench".into(),
                    sim: base,
                    lo,
                    hi,
                    duration: (steps + 10) as f64 * base.config.dt,
                    // Only the set-up frame: output is not part of the timed loop.
                    dump_every: steps + 11,
                };
                let tr = crate::peers::lammps::translate(&case)?;
                notes.extend(tr.notes.iter().cloned());
                let l0 = load_average();
                let r = crate::peers::run_translation(
                    crate::peers::Peer::Lammps,
                    &tmp.join(format!("lammps-{t}")),
                    "bench",
                    &tr,
                    n,
                    t,
                )?;
                let rate = r.rate();
                let wall = r.loop_seconds.unwrap_or(r.wall_seconds);
                worst_peer = worst_peer.min(rate);
                if best_peer.is_none_or(|b| rate > b.1) {
                    best_peer = Some((wall, rate, (l0, load_average())));
                }
                eprintln!(
                    "{label}: LAMMPS {}, {t} procs: {rate:.3e} particle-steps/s",
                    r.version
                );
            }
        }
        let mut rates = Vec::new();
        for (bi, &budget) in budgets.iter().enumerate() {
            let Timed {
                wall,
                rate,
                share,
                builds,
                load: (la, lb),
            } = best[bi].take().context("no run")?;
            let eff = single[bi].map_or(1.0, |r1| rate / (r1 * t as f64));
            single[bi].get_or_insert(rate);
            let code = if budget {
                "geoflow"
            } else {
                "geoflow, no energy budget"
            };
            writeln!(
                table,
                "| {label} | {code} | {t} | {n} | {steps} | {wall:.2} | {rate:.3e} p-steps{} | {eff:.2} | {:.1} % ({builds} builds) | – | {:.0} | {la:.2} → {lb:.2}{} |",
                slowest(rounds, worst[bi], rate),
                100.0 * share,
                peak_rss_mib(),
                loaded(la)
            )?;
            rates.push((code, rate));
            all.push((t, code, rate));
        }
        if let Some((pw, pr, (pa, pb))) = best_peer {
            let eff = single_peer.map_or(1.0, |r1| pr / (r1 * t as f64));
            single_peer.get_or_insert(pr);
            writeln!(
                table,
                "| {label} | LAMMPS | {t} | {n} | {steps} | {pw:.2} | {pr:.3e} p-steps{} | {eff:.2} | – | – | – | {pa:.2} → {pb:.2}{} |",
                slowest(rounds, worst_peer, pr),
                loaded(pa)
            )?;
            all.push((t, "LAMMPS", pr));
            for (code, rate) in &rates {
                ratios.push(format!(
                    "{label}: {code} / LAMMPS at {t} thread(s) / process(es): **{:.2}×**",
                    rate / pr
                ));
            }
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
    if let Some((c0, c1)) = contacts {
        notes.push(format!(
            "{label}: contacts per particle (coordination number) {:.2} at the first timed step, {:.2} at the last; {:.0} % and {:.0} % of the {:.2} and {:.2} listed pairs per particle. The rates depend on it: a listed pair in contact costs the whole contact law, one out of contact a distance test.",
            c0.coordination, c1.coordination, 100.0 * c0.fraction, 100.0 * c1.fraction, c0.listed, c1.listed
        ));
    }
    Ok(all)
}

/// `sim.run(steps)`, with a progress bar on a terminal when the run is long (more than
/// [`SHOWN_FROM`] steps: the paper column's full 60,000 take minutes). The run goes in chunks
/// of [`CHUNK`] steps then, the same trajectory bit for bit: between chunks
/// [`Simulation::run`] only checks the state for non-finite values (a pass over the particles
/// and the pairs every 1000 steps, well under 1 % of the time).
fn run_shown<const D: usize>(
    sim: &mut Simulation<D>,
    steps: u64,
    label: &str,
    threads: usize,
) -> anyhow::Result<()> {
    if steps <= SHOWN_FROM {
        sim.run(steps)?;
        return Ok(());
    }
    let bar = if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        indicatif::ProgressBar::new(steps)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg} [{elapsed_precise}] {bar:30} {pos}/{len} steps (eta {eta})",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_message(format!("{label}, {threads} thread(s)"));
    let mut done = 0;
    while done < steps {
        let k = CHUNK.min(steps - done);
        sim.run(k)?;
        done += k;
        bar.set_position(done);
    }
    bar.finish_and_clear();
    Ok(())
}

/// Timed runs longer than this many steps show progress.
const SHOWN_FROM: u64 = 5000;
/// Steps per chunk of a run that shows progress.
const CHUNK: u64 = 1000;

/// How much contact a DEM state has: the work per particle-step depends on it.
#[derive(Clone, Copy, Debug)]
struct Contacts {
    /// Contacts per particle, each pair counted for both (the coordination number).
    coordination: f64,
    /// Pairs of the neighbour list per particle (each pair once).
    listed: f64,
    /// Fraction of the listed pairs in contact.
    fraction: f64,
}

impl Contacts {
    /// Counts the listed pairs in contact ([`Simulation::pairs_in_contact`]).
    fn of<const D: usize>(sim: &Simulation<D>) -> Self {
        let pairs = sim.neighbors.pi.len();
        let touching = sim.pairs_in_contact();
        let n = sim.particles.len().max(1) as f64;
        Self {
            coordination: 2.0 * touching as f64 / n,
            listed: pairs as f64 / n,
            fraction: touching as f64 / pairs.max(1) as f64,
        }
    }
}

/// Rows of a column workload: the settled packing of `harness column` at `size` (first seed,
/// prepared and cached by `harness column` or here), the run scene of `set`, the tube removed at
/// t = 0 (the collapse `harness column` times, its first `steps` steps). Skipped with a note
/// when the packing is not cached, unless the workload was `named` on the command line.
#[allow(clippy::too_many_arguments)]
fn column_rows(
    label: &str,
    named: bool,
    size: &str,
    set: &str,
    steps: u64,
    how: &Timing,
    peers: bool,
    table: &mut String,
    notes: &mut Vec<String>,
    ratios: &mut Vec<String>,
) -> anyhow::Result<()> {
    use crate::column::{self, RunSpec};
    let (b, _) = column::load()?;
    let sz = b.sizes.get(size).with_context(|| {
        format!("bench.toml: workload {label}: no size `{size}` in column.toml")
    })?;
    let set_spec = b
        .sets
        .get(set)
        .with_context(|| format!("bench.toml: workload {label}: no set `{set}` in column.toml"))?;
    let law = column::law_of(set_spec, None)
        .with_context(|| format!("bench.toml: workload {label}: column_set `{set}`"))?;
    let spec = RunSpec {
        size: size.into(),
        set: set.into(),
        seed: *sz
            .seeds
            .first()
            .context("column.toml: a size without seeds")?,
        aspect: b.fill_height / b.tube_radius,
        law,
        lift_speed: None,
    };
    let (prep_text, run_text) = column::scenes(&b, &spec)?;
    let path = column::root().join(&b.scene);
    let prep = Scene::parse(&prep_text, &path)?;
    if !named && !crate::run::is_settled_cached::<3>(&prep, &prep_text, &path)? {
        // Preparing the paper's packing takes about an hour: only when asked for by name.
        notes.push(format!(
            "{label}: skipped: its settled packing is not cached yet. `harness column --size {size}` prepares it (and runs the column), or `harness bench --workload {label}` prepares it here (about an hour at the paper's size)."
        ));
        eprintln!("{label}: skipped (packing not cached; see the report's notes)");
        return Ok(());
    }
    eprintln!(
        "{label}: preparing the {size} column (settled once by `harness column`, then cached)"
    );
    let (settled, _, _) = prepare::<3>(&prep, &prep_text, &path, true)?;
    let run_scene = Scene::parse(&run_text, &path)?;
    let built = run_scene.build::<3>(&run_text, &path)?;
    let base = column::released(settled, &built)?;
    let dom = &run_scene.domain;
    let c = |v: &[crate::units::Length]| [v[0].0, v[1].0, v[2].0];
    let n = base.particles.len();
    let dt = base.config.dt;
    let rates = time_rows(
        label,
        &base,
        (c(dom.lo.get_ref()), c(dom.hi.get_ref())),
        steps,
        how,
        peers,
        table,
        notes,
        ratios,
    )?;
    // The figure: 0.6 s of the paper's column (SPEC §2): timed, when the run was that
    // long (`--steps`), else projected from the measured rates.
    let total = (PAPER_COLUMN_SECONDS / dt).round();
    let minutes = |steps: f64| -> Vec<String> {
        rates
            .iter()
            .map(|(t, code, r)| {
                format!(
                    "{code} {t} thread(s) / process(es) {:.1} min",
                    n as f64 * steps / r / 60.0
                )
            })
            .collect()
    };
    if steps as f64 >= total {
        notes.push(format!(
            "{label}: {n} spheres of d = {} mm, set `{set}` ({}), dt = {dt:e} s: the full collapse timed, {steps} steps ({:.2} s simulated) from the settled packing, the tube removed at t = 0. Wall time of the steps (set-up and the 10-step warm-up excluded; LAMMPS: its loop time): {}.",
            sz.diameter * 1e3,
            set_spec.label,
            steps as f64 * dt,
            minutes(steps as f64).join("; ")
        ));
        return Ok(());
    }
    let projected = minutes(total);
    notes.push(format!(
        "{label}: {n} spheres of d = {} mm, set `{set}` ({}), dt = {dt:e} s, timed over the first {steps} steps of the collapse from the settled packing. At these rates {PAPER_COLUMN_SECONDS} s of collapse ({total:.0} steps) would take: {}. A projection from the start of the collapse, not a timed full run (the dense start has the most contacts; later the pile spreads and the list is rebuilt more often).",
        sz.diameter * 1e3,
        set_spec.label,
        projected.join("; ")
    ));
    Ok(())
}

/// Why `--peers` times LAMMPS only.
const LIGGGHTS_NOTE: &str = "LIGGGHTS is not timed: its `model hertz` takes a coefficient of restitution, not LAMMPS-form γ_n, γ_t, and its tangential stiffness 8G* cannot be 2/7 k_n for any Poisson's ratio in [0, 0.5] (`peers/liggghts.rs`), so it cannot run these workloads' law; timing it would time another law. `harness column --peers` compares it on parameter set 2 (restitution), where it can.";

/// Simulated time of the paper-scale column run the issue times (s).
const PAPER_COLUMN_SECONDS: f64 = 0.6;

/// [`dem_rows`] in the scene's dimension; `flags` = (collapse, unsettled, peers).
#[allow(clippy::too_many_arguments)]
fn dem_any(
    label: &str,
    sc: &Scene,
    text: &str,
    path: &Path,
    steps: u64,
    how: &Timing,
    flags: (bool, bool, bool),
    table: &mut String,
    notes: &mut Vec<String>,
    ratios: &mut Vec<String>,
) -> anyhow::Result<()> {
    let rows = if sc.dim(text, path)? == 2 {
        dem_rows::<2>
    } else {
        dem_rows::<3>
    };
    let (collapse, unsettled, peers) = flags;
    rows(
        label, sc, text, path, steps, how, collapse, unsettled, peers, table, notes, ratios,
    )
}

/// Rows of one CIP workload.
fn cip_rows(
    label: &str,
    path: &Path,
    dx: Option<f64>,
    steps: u64,
    counts: &[usize],
    table: &mut String,
    notes: &mut Vec<String>,
) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(path)?;
    let text = match dx {
        Some(dx) => {
            let mut t: toml::Table = text.parse()?;
            crate::scene::set_key(&mut t, &["domain", "dx"], dx.into())?;
            toml::to_string(&t)?
        }
        None => text,
    };
    let cs = crate::cip_run::CipScene::parse(&text, path)?;
    let cb = cs.build(&text, path)?;
    let base = cip_reference::Cip::with_rectangles(cb.config.clone(), &cb.rects)?;
    let g = base.grid();
    let cells = g.nx * g.ny;
    let mut single: Option<f64> = None;
    for &t in counts {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .context("thread pool")?;
        let mut cip = base.clone();
        let l0 = load_average();
        type Timed = (
            f64,
            usize,
            usize,
            cip_reference::PhaseSeconds,
            Option<Traffic>,
        );
        let (wall, pit, vit, phases, traffic) = pool.install(|| -> anyhow::Result<Timed> {
            for _ in 0..2 {
                cip.step()?; // warm-up
            }
            let start = Instant::now();
            let (mut p, mut v) = (0, 0);
            let mut ph = cip_reference::PhaseSeconds::default();
            for _ in 0..steps {
                let s = cip.step()?;
                p += s.pressure_iterations;
                v += s.viscous_iterations;
                ph.add(&s.seconds);
            }
            let wall = start.elapsed().as_secs_f64();
            // The solves' traffic model, and the machine's streaming rate for a working set
            // of each solve's size, on this pool (after the timing, so that it cannot slow it).
            let traffic = cip.iteration_bytes().map(|bytes| Traffic {
                bytes,
                rate: bytes.map(|b| triad_rate(b.working_set)),
            });
            Ok((wall, p, v, ph, traffic))
        })?;
        notes.push(cip_split(
            label,
            t,
            steps,
            cells,
            &phases,
            pit,
            vit,
            base.config(),
            traffic.as_ref(),
        ));
        let rate = cells as f64 * steps as f64 / wall;
        let eff = single.map_or(1.0, |r1| rate / (r1 * t as f64));
        single.get_or_insert(rate);
        let lb = load_average();
        writeln!(
            table,
            "| {label} | geoflow CIP | {t} | {} × {} = {cells} | {steps} | {wall:.2} | {rate:.3e} cell-steps | {eff:.2} | – | {:.1} / {:.1} | {:.0} | {l0:.2} → {lb:.2}{} |",
            g.nx,
            g.ny,
            pit as f64 / steps as f64,
            vit as f64 / steps as f64,
            peak_rss_mib(),
            loaded(l0)
        )?;
        eprintln!("{label}: CIP, {t} threads: {rate:.3e} cell-steps/s");
    }
    Ok(())
}

/// One CIP workload's solve traffic: the model's bytes per pressure and viscous iteration
/// (`Cip::iteration_bytes`) and the triad rate for each one's working set (bytes/s).
struct Traffic {
    bytes: [cip_reference::pcg::IterationBytes; 2],
    rate: [f64; 2],
}

/// The machine's streaming rate for a working set of `bytes` (bytes per second), on the
/// current thread pool: the STREAM triad a = b + s c (McCalpin, IEEE TCCA Newsletter 1995)
/// over three arrays of bytes / 3, each pass counted as three arrays moved (two read, one
/// written; the write-allocate read not counted, as STREAM and the CIP's traffic model count
/// it), the best of 5 rounds of at least 0.1 s. Below the last-level cache's size it is the
/// cache's rate, not memory's, as for a solve whose arrays fit there.
fn triad_rate(bytes: f64) -> f64 {
    use rayon::prelude::*;
    const CHUNK: usize = 1 << 13;
    let n = ((bytes / 24.0) as usize).max(CHUNK);
    let (b, c) = (vec![1.0f64; n], vec![2.0f64; n]);
    let mut a = vec![0.0f64; n];
    let mut best = 0.0f64;
    for round in 0..5 {
        let s = 1.0 + round as f64 * 1e-3;
        let start = Instant::now();
        let mut passes = 0usize;
        while passes == 0 || start.elapsed().as_secs_f64() < 0.1 {
            a.par_chunks_mut(CHUNK)
                .zip(b.par_chunks(CHUNK).zip(c.par_chunks(CHUNK)))
                .for_each(|(a, (b, c))| {
                    // compiled for the instruction set the solves' passes use
                    cip_reference::wide(
                        #[inline(always)]
                        || {
                            for ((a, b), c) in a.iter_mut().zip(b).zip(c) {
                                *a = b + s * c;
                            }
                        },
                    )
                });
            passes += 1;
        }
        let t = start.elapsed().as_secs_f64();
        best = best.max((24 * n * passes) as f64 / t);
    }
    std::hint::black_box(&a);
    best
}

/// Where the time of a CIP workload's steps goes, phase by phase, and what the 2 × 10⁶
/// cell-steps/s target of issue 9 would leave per step; with the traffic model, the rate at
/// which each solve's iterations move their bytes against the machine's triad rate for the
/// same working set, and the least time the two solves could take at that rate.
fn cip_split(
    label: &str,
    threads: usize,
    steps: u64,
    cells: usize,
    ph: &cip_reference::PhaseSeconds,
    pressure_iterations: usize,
    viscous_iterations: usize,
    config: &cip_reference::CipConfig,
    traffic: Option<&Traffic>,
) -> String {
    let total = ph.total().max(f64::MIN_POSITIVE);
    let per_step = total / steps as f64;
    let share = |s: f64| 100.0 * s / total;
    let per_iter = |s: f64, it: usize| 1e3 * s / it.max(1) as f64;
    let target = 1e3 * cells as f64 / 2.0e6;
    let head = format!(
        "{label}, {threads} thread(s): a step takes {:.0} ms — properties {:.0} %, viscous solve {:.0} % ({:.1} CG iterations per step, {:.2} ms each), pressure solve {:.0} % ({:.1} iterations, {:.2} ms each), advection {:.0} %, checks {:.0} %. 2 × 10⁶ cell-steps/s would allow {target:.0} ms per step; the two solves alone take {:.0} ms, so at these iteration counts (relative tolerances: pressure {:.0e}, viscous {:.0e}) each solve iteration would have to be {:.1}× faster with everything else free. An iteration is one multigrid V-cycle per velocity component (viscous) or one (pressure), one product with the matrix and three dot products: memory-bound passes over the grid's arrays.",
        1e3 * per_step,
        share(ph.properties),
        share(ph.viscous),
        viscous_iterations as f64 / steps as f64,
        per_iter(ph.viscous, viscous_iterations),
        share(ph.pressure),
        pressure_iterations as f64 / steps as f64,
        per_iter(ph.pressure, pressure_iterations),
        share(ph.advection),
        share(ph.checks),
        1e3 * (ph.viscous + ph.pressure) / steps as f64,
        config.pressure_tol,
        config.viscous_tol,
        1e3 * (ph.viscous + ph.pressure) / steps as f64 / target,
    );
    let Some(tr) = traffic else {
        return head;
    };
    let [bp, bv] = tr.bytes;
    let [rp, rv] = tr.rate;
    let its = [pressure_iterations, viscous_iterations].map(|i| i as f64 / steps as f64);
    // Seconds per iteration as the phase timers give them: the step's assembly and the
    // hierarchy's set-up are in them, so the rates below are lower estimates.
    let secs = [
        ph.pressure / pressure_iterations.max(1) as f64,
        ph.viscous / viscous_iterations.max(1) as f64,
    ];
    let bound = 1e3 * (its[0] * bp.moved / rp + its[1] * bv.moved / rv);
    let other = 1e3 * (total - ph.viscous - ph.pressure) / steps as f64;
    format!(
        "{head} Memory traffic (the model of `cip_reference::pcg::IterationBytes`: every pass over an array counted in full, an estimate): a viscous iteration moves {:.0} MB over a working set of {:.0} MB, {:.1} GB/s at the time per iteration above, against a triad over that working set on {threads} thread(s) of {:.1} GB/s ({:.0} %); a pressure iteration moves {:.0} MB over {:.0} MB, {:.1} GB/s against {:.1} GB/s ({:.0} %). (The times per iteration include the step's assembly and multigrid set-up, so these rates are low.) At the triad rates the two solves would take, by the model, about {bound:.0} ms per step at these iteration counts; with the other phases as measured ({other:.0} ms) a step would take about {:.0} ms, {:.1}× the {target:.0} ms the target allows. Past the streaming rate the solves need fewer iterations (a looser tolerance, a stronger preconditioner) or fewer bytes per iteration (a matrix-free viscous operator, f32 in the preconditioner), not faster arithmetic.",
        bv.moved / 1e6,
        bv.working_set / 1e6,
        bv.moved / secs[1] / 1e9,
        rv / 1e9,
        100.0 * bv.moved / secs[1] / rv,
        bp.moved / 1e6,
        bp.working_set / 1e6,
        bp.moved / secs[0] / 1e9,
        rp / 1e9,
        100.0 * bp.moved / secs[0] / rp,
        bound + other,
        (bound + other) / target,
    )
}

fn finish(
    title: &str,
    table: &str,
    notes: &[String],
    ratios: &[String],
    report: Option<&Path>,
) -> anyhow::Result<()> {
    let mut out = format!(
        "# harness bench\n\n{title} Machine: {}. {}. Generated by `harness bench`; do not edit by hand.\n\n{HEADER}{table}",
        machine(),
        version()
    );
    if !ratios.is_empty() {
        out.push('\n');
        for r in ratios {
            let _ = writeln!(out, "- {r}");
        }
    }
    let mut notes = notes.to_vec();
    notes.sort();
    notes.dedup();
    if !notes.is_empty() {
        out.push_str("\nNotes:\n\n");
        for n in &notes {
            let _ = writeln!(out, "- {n}");
        }
    }
    println!("{out}");
    if let Some(r) = report {
        crate::run::write_text(r, &out)?;
    }
    Ok(())
}

/// One DEM scene (3D or 2D), settled once then cached: prints and optionally writes the table.
///
/// # Errors
///
/// The scene failing to load, settle or run; a peer run failing.
pub fn bench(scene: &str, how: &Timing, report: Option<&Path>, peers: bool) -> anyhow::Result<()> {
    let path = resolve_scene(scene)?;
    let (sc, text) = Scene::load(&path)?;
    let steps = how.steps.unwrap_or(1000);
    let (mut table, mut notes, mut ratios) = (String::new(), Vec::new(), Vec::new());
    if peers {
        notes.push(LIGGGHTS_NOTE.into());
    }
    let label = sc.name.clone();
    dem_any(
        &label,
        &sc,
        &text,
        &path,
        steps,
        how,
        (false, false, peers),
        &mut table,
        &mut notes,
        &mut ratios,
    )?;
    let title = format!("Scene `{}` ({}).", sc.name, sc.description);
    finish(&title, &table, &notes, &ratios, report)
}

/// The workloads of `data/benchmarks/bench.toml` (or `only` of them, by name).
///
/// # Errors
///
/// The suite file unreadable, a workload failing.
pub fn suite(
    how: &Timing,
    only: &[String],
    report: Option<&Path>,
    peers: bool,
) -> anyhow::Result<()> {
    let root = if Path::new("data/benchmarks/bench.toml").exists() {
        PathBuf::from(".")
    } else {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
    };
    let file = root.join("data/benchmarks/bench.toml");
    let text =
        std::fs::read_to_string(&file).with_context(|| format!("reading {}", file.display()))?;
    let s: Suite = toml::from_str(&text).with_context(|| format!("in {}", file.display()))?;
    let counts = how.counts();
    let (mut table, mut notes, mut ratios) = (String::new(), Vec::new(), Vec::new());
    if peers {
        notes.push(LIGGGHTS_NOTE.into());
    }
    if let Some(bad) = only
        .iter()
        .find(|o| !s.workload.iter().any(|w| &w.name == *o))
    {
        let names: Vec<&str> = s.workload.iter().map(|w| w.name.as_str()).collect();
        anyhow::bail!(
            "--workload {bad}: no such workload in {}; the workloads are {}",
            file.display(),
            names.join(", ")
        );
    }
    let mut list = String::new();
    for w in &s.workload {
        if !only.is_empty() && !only.contains(&w.name) {
            continue;
        }
        let steps = how.steps.unwrap_or(w.steps);
        let _ = writeln!(
            list,
            "- `{}`: {} (scene `{}`, {steps} steps{})",
            w.name,
            w.description,
            w.scene,
            if steps == w.steps { "" } else { ", `--steps`" }
        );
        if let Some(size) = &w.column {
            let set = w.column_set.as_deref().with_context(|| {
                format!(
                    "bench.toml: workload {}: `column` needs `column_set`",
                    w.name
                )
            })?;
            column_rows(
                &w.name,
                only.contains(&w.name),
                size,
                set,
                steps,
                how,
                peers && w.peers,
                &mut table,
                &mut notes,
                &mut ratios,
            )?;
            continue;
        }
        let path = resolve_scene(&w.scene)?;
        if let Some(dx) = w.dx {
            cip_rows(
                &w.name,
                &path,
                Some(dx),
                steps,
                &counts,
                &mut table,
                &mut notes,
            )?;
            continue;
        }
        let (sc, stext) = Scene::load(&path)?;
        dem_any(
            &w.name,
            &sc,
            &stext,
            &path,
            steps,
            how,
            (w.collapse, w.unsettled, peers && w.peers),
            &mut table,
            &mut notes,
            &mut ratios,
        )?;
    }
    let title = format!("Workloads of `data/benchmarks/bench.toml`:\n\n{list}\n");
    finish(&title, &table, &notes, &ratios, report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use dem_core::{Particles, SimConfig, Vect};

    /// Three 1 mm spheres on a line: the first two overlap by 0.1 mm, the third is 0.6 mm
    /// from the second (listed: the cutoff is 2R + skin = 3 mm), and 4.5 mm from the first
    /// (not listed). So 1 contact, 2 listed pairs: coordination 2/3, half the pairs touching.
    /// No time step is taken.
    #[test]
    fn contacts_count_the_listed_pairs_in_contact() {
        let mut p = Particles::<3>::default();
        for x in [0.0, 1.9e-3, 4.5e-3] {
            p.push(Vect::<3>::new(x, 0.0, 0.0), 1.0e-3, 2650.0);
        }
        let cfg = SimConfig {
            skin: 1.0e-3,
            ..Default::default()
        };
        let mut sim = Simulation::new(cfg, p, vec![]).unwrap();
        sim.setup();
        let c = Contacts::of(&sim);
        assert_eq!(sim.neighbors.pi.len(), 2);
        assert!((c.coordination - 2.0 / 3.0).abs() < 1e-12);
        assert!((c.listed - 2.0 / 3.0).abs() < 1e-12);
        assert!((c.fraction - 0.5).abs() < 1e-12);
    }

    /// `--budget`: `both` times the budget and without it only for a scene that books it;
    /// `scene` the scene's setting alone; `off` never the budget.
    #[test]
    fn the_budget_option_picks_the_settings_timed() {
        let with = |b| Timing {
            budget: b,
            ..Timing::default()
        };
        assert_eq!(with(Budgets::Both).budgets(true), &[true, false]);
        assert_eq!(with(Budgets::Both).budgets(false), &[false]);
        assert_eq!(with(Budgets::Scene).budgets(true), &[true]);
        assert_eq!(with(Budgets::Scene).budgets(false), &[false]);
        assert_eq!(with(Budgets::Off).budgets(true), &[false]);
    }

    /// The slower round beside the better: shown only when there were two rounds and both ran;
    /// the change is the slower rate over the better one, less 1 (3.3e6 against 4.4e6: −25 %).
    #[test]
    fn the_slower_round_is_shown_beside_the_better() {
        assert_eq!(super::slowest(1, 3.3e6, 4.4e6), "");
        assert_eq!(super::slowest(2, f64::INFINITY, 4.4e6), "");
        assert_eq!(
            super::slowest(2, 3.3e6, 4.4e6),
            " (slowest round 3.30e6, -25 %)"
        );
    }
}
