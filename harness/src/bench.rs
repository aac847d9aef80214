//! `harness bench`: particle-steps per second of the DEM step loop on a settled packing, for
//! each thread count, from the same settled state (loaded from the packing cache after the
//! first run). Reported with the machine and the neighbour-list builds, never asserted in tests.
//!
//! With `--peers` the same settled packing, contact law, walls, dt and skin run in LAMMPS
//! (`peers/lammps.rs`: `gran/hertz/history`, `neigh_modify delay 0 every 1 check yes`) with as
//! many MPI processes as geoflow has threads, alternating geoflow, LAMMPS, geoflow, LAMMPS so
//! that drift of the machine hits both; each code's better run of the two is reported (LAMMPS:
//! its own "Loop time", setup excluded, as geoflow's timing excludes its set-up and warm-up), with
//! the ratio and the 1-minute load average before and after each run (a run that starts with a
//! load above 0.5 per core not its own is marked as taken on a loaded machine).

use crate::run::{machine, prepare, resolve_scene, version};
use crate::scene::Scene;
use anyhow::Context;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// Runs the benchmark and prints (and optionally writes) the table.
pub fn bench(
    scene: &str,
    steps: u64,
    threads: &[usize],
    report: Option<&Path>,
    peers: bool,
) -> anyhow::Result<()> {
    let path = resolve_scene(scene)?;
    let (sc, text) = Scene::load(&path)?;
    if sc.dim(&text, &path)? != 3 {
        anyhow::bail!("the bench scene must be 3D");
    }
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    let counts: Vec<usize> = if threads.is_empty() {
        if all > 1 {
            vec![1, all]
        } else {
            vec![1]
        }
    } else {
        threads.to_vec()
    };
    eprintln!(
        "preparing the packing of {} (settled once, then cached)",
        path.display()
    );
    let (base, _built, _) = prepare::<3>(&sc, &text, &path, true)?;
    let n = base.particles.len();
    let mut table = String::new();
    writeln!(table, "| code | threads / procs | particles | steps | wall s | particle-steps/s | parallel efficiency | list builds | load before → after |")?;
    writeln!(table, "|---|---|---|---|---|---|---|---|---|")?;
    let lammps = peers && crate::peers::find(crate::peers::Peer::Lammps).available();
    let mut notes = Vec::new();
    if peers && !lammps {
        notes.push(crate::peers::missing(crate::peers::Peer::Lammps));
    }
    let tmp = std::env::temp_dir().join(format!("geoflow-bench-{}", std::process::id()));
    let mut single = None;
    let mut single_peer = None;
    let mut ratios = Vec::new();
    for &t in &counts {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .context("thread pool")?;
        let rounds = if lammps { 2 } else { 1 };
        let mut best: Option<(f64, f64, u64, (f64, f64))> = None;
        let mut best_peer: Option<(f64, f64, (f64, f64))> = None;
        for _ in 0..rounds {
            let mut sim = base.clone();
            let l0 = load_average();
            let (wall, builds) = pool.install(|| -> anyhow::Result<(f64, u64)> {
                sim.setup();
                sim.run(10)?; // warm-up: first list build and allocations
                let b0 = sim.neighbors.builds;
                let start = Instant::now();
                sim.run(steps)?;
                Ok((start.elapsed().as_secs_f64(), sim.neighbors.builds - b0))
            })?;
            let rate = n as f64 * steps as f64 / wall;
            if best.is_none_or(|b| rate > b.1) {
                best = Some((wall, rate, builds, (l0, load_average())));
            }
            eprintln!("geoflow, {t} threads: {rate:.3e} particle-steps/s");
            if lammps {
                let case = crate::peers::DemCase {
                    name: "bench".into(),
                    sim: &base,
                    lo: bounds(&sc, 0),
                    hi: bounds(&sc, 1),
                    duration: steps as f64 * base.config.dt,
                    // Only the set-up frame: output is not part of the timed loop.
                    dump_every: steps + 1,
                };
                let tr = crate::peers::lammps::translate(&case)?;
                notes.extend(tr.notes.iter().cloned());
                let l0 = load_average();
                let r = crate::peers::lammps::run(
                    &tmp.join(format!("lammps-{t}")),
                    "bench",
                    &tr,
                    n,
                    t,
                )?;
                let rate = r.rate();
                let wall = r.loop_seconds.unwrap_or(r.wall_seconds);
                if best_peer.is_none_or(|b| rate > b.1) {
                    best_peer = Some((wall, rate, (l0, load_average())));
                }
                eprintln!(
                    "LAMMPS {}, {t} procs: {rate:.3e} particle-steps/s",
                    r.version
                );
            }
        }
        let (wall, rate, builds, (la, lb)) = best.context("no run")?;
        let eff = match single {
            None => {
                single = Some(rate);
                1.0
            }
            Some(r1) => rate / (r1 * t as f64),
        };
        let loaded = |l: f64| {
            if l > 0.5 * all as f64 {
                " (loaded)"
            } else {
                ""
            }
        };
        writeln!(
            table,
            "| geoflow | {t} | {n} | {steps} | {wall:.2} | {rate:.3e} | {eff:.2} | {builds} | {la:.2} → {lb:.2}{} |",
            loaded(la)
        )?;
        if let Some((pw, pr, (pa, pb))) = best_peer {
            let eff = match single_peer {
                None => {
                    single_peer = Some(pr);
                    1.0
                }
                Some(r1) => pr / (r1 * t as f64),
            };
            writeln!(
                table,
                "| LAMMPS | {t} | {n} | {steps} | {pw:.2} | {pr:.3e} | {eff:.2} | – | {pa:.2} → {pb:.2}{} |",
                loaded(pa)
            )?;
            ratios.push((t, rate / pr));
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
    if !ratios.is_empty() {
        writeln!(table)?;
        for (t, r) in &ratios {
            writeln!(
                table,
                "geoflow / LAMMPS at {t} thread(s) / process(es): **{r:.2}×**"
            )?;
        }
    }
    notes.sort();
    notes.dedup();
    for n in &notes {
        writeln!(table, "\n- {n}")?;
    }
    let header = format!(
        "# harness bench\n\nScene `{}` ({}), dt = {:.1e} s, skin = {:.2e} m. Machine: {}. {}.\n\n",
        sc.name,
        sc.description,
        base.config.dt,
        base.config.skin,
        machine(),
        version()
    );
    println!("{header}{table}");
    if let Some(r) = report {
        crate::run::write_text(r, &format!("{header}{table}"))?;
    }
    Ok(())
}

/// The 1-minute load average (`/proc/loadavg`), NaN where unreadable.
pub fn load_average() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|x| x.parse().ok()))
        .unwrap_or(f64::NAN)
}

/// Corner `k` (0: lo, 1: hi) of the scene's domain, in metres.
fn bounds(sc: &Scene, k: usize) -> [f64; 3] {
    let d = &sc.domain;
    let v = if k == 0 {
        d.lo.get_ref()
    } else {
        d.hi.get_ref()
    };
    [v[0].0, v[1].0, v.get(2).map_or(0.0, |l| l.0)]
}
