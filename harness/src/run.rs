//! `harness run`: one scene from file to VTK frames and `summary.json`.
//!
//! Flow: parse the scene → build particles, walls and settings → settle (or load the cached
//! settled packing) → run in output intervals with a progress bar, sampling the energy budget
//! and the probes → write everything into a temporary folder, renamed to the output folder at
//! the end. An existing output folder is never silently overwritten (`--overwrite` replaces it,
//! and only once the new run has finished).

use crate::cache;
use crate::scene::{Built, Probe, Scene};
use crate::vtk::{self, Field, NamedField};
use anyhow::{bail, Context};
use dem_core::energy::EnergyBudget;
use dem_core::packing::{self, SettleReport};
use dem_core::timestep::TimeStepBounds;
use dem_core::{Simulation, Vect};
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of one run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Output folder (default `out/<scene name>`).
    pub out: Option<PathBuf>,
    /// Worker threads (default: all cores).
    pub threads: Option<usize>,
    /// Replace an existing output folder once the run has finished.
    pub overwrite: bool,
    /// Show progress bars.
    pub progress: bool,
    /// Write a checkpoint whenever this much simulated time has passed (s).
    pub checkpoint_every: Option<f64>,
    /// Continue the interrupted run of this scene from its last checkpoint.
    pub resume: bool,
    /// Stop (with an error) after this many steps, as if killed: for tests of the restart.
    pub stop_after: Option<u64>,
}

/// Everything needed to continue a run exactly where it was (plain serde data).
#[derive(Serialize, Deserialize)]
#[serde(bound = "")]
struct Checkpoint<const D: usize> {
    scene_text: String,
    sim: Simulation<D>,
    done: u64,
    frame: usize,
    series: Vec<Sample>,
    pvd: vtk::Pvd,
    below_since: Option<f64>,
    pe0: f64,
    wall_seconds: f64,
    settle: Option<SettleSummary>,
}

/// Name of the checkpoint file inside the partial-run folder.
pub const CHECKPOINT_FILE: &str = "checkpoint.json";

/// One sample of the time series.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Sample {
    /// Time (s).
    pub time: f64,
    /// The energy budget.
    pub energy: EnergyBudget,
    /// Probe values by name.
    pub probes: BTreeMap<String, f64>,
}

/// How settling went.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SettleSummary {
    /// Loaded from the cache (no settling this time).
    pub cached: bool,
    /// The cache file.
    pub cache_file: String,
    /// The settling report (of the run that made the cache entry).
    pub report: SettleReport,
}

/// What `summary.json` holds.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Summary {
    /// Scene name.
    pub scene: String,
    /// Scene file.
    pub scene_file: String,
    /// 2 or 3.
    pub dimension: usize,
    /// Particle count.
    pub particles: usize,
    /// Steps run (after settling).
    pub steps: u64,
    /// Time step (s).
    pub dt: f64,
    /// Simulated time reached (s).
    pub time: f64,
    /// Wall-clock seconds of the run loop (settling excluded).
    pub wall_seconds: f64,
    /// Worker threads.
    pub threads: usize,
    /// particles × steps / wall seconds.
    pub particle_steps_per_second: f64,
    /// The time-step bounds the scene was checked against.
    pub dt_bounds: TimeStepBounds,
    /// Warnings.
    pub warnings: Vec<String>,
    /// Settling, if the scene asked for it.
    pub settle: Option<SettleSummary>,
    /// Neighbour-list builds during the run.
    pub neighbor_builds: u64,
    /// Final energy budget.
    pub energy: EnergyBudget,
    /// |residual| / initial gravitational potential energy above the lowest particle bottom
    /// (or / initial mechanical energy without gravity); NaN (`null`) when the scene turned
    /// the budget off (`[run] energy_budget = false`).
    #[serde(with = "dem_core::energy::nan_as_null")]
    pub energy_residual_relative: f64,
    /// Time series at each output.
    pub series: Vec<Sample>,
    /// Machine (CPU model, cores).
    pub machine: String,
    /// geoflow version and commit.
    pub version: String,
}

/// Resolves a scene argument: a path, or a name under `data/scenes/`.
pub fn resolve_scene(arg: &str) -> anyhow::Result<PathBuf> {
    let p = PathBuf::from(arg);
    if p.exists() {
        return Ok(p);
    }
    let named = PathBuf::from("data/scenes").join(format!("{arg}.toml"));
    if named.exists() {
        return Ok(named);
    }
    bail!(
        "no scene `{arg}`: not a file, and no data/scenes/{arg}.toml (run from the repository root, \
         or give the path)"
    )
}

/// Runs a scene file. Returns the summary that was written.
pub fn run_scene(path: &Path, opts: &RunOptions) -> anyhow::Result<Summary> {
    let (scene, text) = Scene::load(path)?;
    let dim = scene.dim(&text, path)?;
    let out = opts
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(&scene.name));
    refuse_existing_output(&out, opts.overwrite)?;
    let threads = opts
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("building the thread pool")?;
    let tmp = partial_dir(&out);
    if opts.resume {
        if !tmp.join(CHECKPOINT_FILE).exists() {
            bail!(
                "nothing to resume: no checkpoint at {} (runs write checkpoints with --checkpoint-every)",
                tmp.join(CHECKPOINT_FILE).display()
            );
        }
    } else {
        if tmp.exists() {
            bail!(
                "an interrupted run of this scene is in {}: continue it with --resume, or remove \
                 that folder to start over",
                tmp.display()
            );
        }
        std::fs::create_dir_all(tmp.join("frames"))
            .with_context(|| format!("creating {}", tmp.display()))?;
        std::fs::write(tmp.join("scene.toml"), &text)?;
    }
    let result = pool.install(|| match dim {
        2 => run_dim::<2>(&scene, &text, path, &tmp, opts, threads),
        _ => run_dim::<3>(&scene, &text, path, &tmp, opts, threads),
    });
    let summary = match result {
        Ok(s) => s,
        Err(e) => {
            // Keep an interrupted run that can be resumed; drop one that cannot.
            if !tmp.join(CHECKPOINT_FILE).exists() {
                let _ = std::fs::remove_dir_all(&tmp);
            }
            return Err(e);
        }
    };
    write_json(&tmp.join("summary.json"), &summary)?;
    let _ = std::fs::remove_file(tmp.join(CHECKPOINT_FILE));
    // Torn temp files of checkpoints interrupted mid-write are not part of the output.
    cache::remove_stray_temps(&tmp.join(CHECKPOINT_FILE))?;
    promote_partial(&tmp, &out)?;
    Ok(summary)
}

/// Refuses to start when the output folder exists, unless `overwrite` (then the old folder is
/// replaced only when the new run has finished, by [`promote_partial`]).
pub fn refuse_existing_output(out: &Path, overwrite: bool) -> anyhow::Result<()> {
    if out.exists() && !overwrite {
        bail!(
            "output folder {} exists; nothing was run. Choose another with --out, or pass --overwrite \
             to replace it once the new run has finished",
            out.display()
        );
    }
    Ok(())
}

/// Moves a finished run's partial folder to the output folder, replacing an old one.
pub fn promote_partial(tmp: &Path, out: &Path) -> anyhow::Result<()> {
    if out.exists() {
        std::fs::remove_dir_all(out)
            .with_context(|| format!("removing the old {}", out.display()))?;
    }
    std::fs::rename(tmp, out)
        .with_context(|| format!("renaming {} to {}", tmp.display(), out.display()))?;
    Ok(())
}

/// The folder a run writes into until it has finished (then renamed to the output folder).
/// It holds the checkpoints of an interrupted run.
pub fn partial_dir(out: &Path) -> PathBuf {
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    out.with_file_name(format!(".{name}.partial"))
}

/// Writes a text output (a report) atomically: its folder is created, the text goes to a
/// temporary name and is renamed over `path`, so a reader never sees half a report.
pub fn write_text(path: &Path, text: &str) -> anyhow::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("renaming to {}", path.display()))?;
    Ok(())
}

/// Writes JSON atomically (temp file, fsync, rename).
pub fn write_json<T: Serialize>(path: &Path, v: &T) -> anyhow::Result<()> {
    use std::io::Write as _;
    let tmp = path.with_extension("json.tmp");
    let mut f = std::fs::File::create(&tmp)?;
    f.write_all(&serde_json::to_vec_pretty(v)?)?;
    f.sync_all()?;
    drop(f);
    std::fs::rename(&tmp, path)?;
    Ok(())
}

/// The cache file of a scene's settled state (whether or not it exists yet): keyed by what the
/// settling depends on.
fn settled_file<const D: usize>(scene: &Scene, built: &Built<D>) -> anyhow::Result<PathBuf> {
    let key = (
        D,
        &scene.material,
        &scene.particles,
        &scene.walls,
        &scene.effects,
        &scene.settle,
        built.config.dt,
        built.config.skin,
    );
    cache::path_for(&cache::cache_dir(), &format!("{}-{D}d", scene.name), &key)
}

/// Whether [`prepare`] would load the scene's settled state from the cache rather than settle
/// (false for a scene without `[settle]`, which has nothing to cache).
pub fn is_settled_cached<const D: usize>(
    scene: &Scene,
    text: &str,
    path: &Path,
) -> anyhow::Result<bool> {
    let built = scene.build::<D>(text, path)?;
    let use_cache = scene.settle.as_ref().is_some_and(|s| s.get_ref().cache);
    Ok(built.settle.is_some() && use_cache && settled_file::<D>(scene, &built)?.exists())
}

/// Builds the simulation of a scene and settles it (or loads the settled state from the cache).
pub fn prepare<const D: usize>(
    scene: &Scene,
    text: &str,
    path: &Path,
    progress: bool,
) -> anyhow::Result<(Simulation<D>, Built<D>, Option<SettleSummary>)> {
    let mut built = scene.build::<D>(text, path)?;
    for w in &built.warnings {
        eprintln!("warning: {w}");
    }
    let particles = std::mem::take(&mut built.particles);
    let mut sim = Simulation::new(built.config.clone(), particles, built.walls.clone())?;
    let mut settle_summary = None;
    if let Some(spec) = built.settle {
        let (crit, drag, trim) = (spec.at_rest, spec.drag, spec.trim_above);
        let use_cache = scene.settle.as_ref().is_some_and(|s| s.get_ref().cache);
        let file = settled_file::<D>(scene, &built)?;
        let cached: Option<(Simulation<D>, SettleReport)> =
            if use_cache { cache::load(&file) } else { None };
        let (settled, report, was_cached) = match cached {
            Some((s, r)) if trim.is_some() || s.particles.len() == sim.particles.len() => {
                (s, r, true)
            }
            _ => {
                let mut s = sim.clone();
                for w in &mut s.walls {
                    w.remove_at = None;
                    w.lift = None;
                }
                if let Some(eta) = drag {
                    s.config.drag = Some(dem_core::effects::stokes_drag::StokesDrag {
                        viscosity: eta,
                        fluid_velocity: Vect::<D>::zeros(),
                    });
                }
                if let Some(g) = spec.gamma_n {
                    s.config.contact.gamma_n = g;
                }
                if let Some(g) = spec.gamma_t {
                    s.config.contact.gamma_t = g;
                }
                let mut r = settle_with_bar(&mut s, &crit, built.g, progress)?;
                if let Some(level) = trim {
                    if !r.at_rest {
                        eprintln!(
                            "warning: the first settling reached t_max = {} s before rest; \
                             trimming a block that is still moving",
                            crit.t_max
                        );
                    }
                    s = trimmed(&s, level)?;
                    let again = settle_with_bar(&mut s, &crit, built.g, progress)?;
                    r.time += again.time;
                    r.at_rest = again.at_rest;
                    r.kinetic_ratio = again.kinetic_ratio;
                    r.rotational_energy = again.rotational_energy;
                }
                if !r.at_rest {
                    eprintln!(
                        "warning: settling reached t_max = {} s before the at-rest criterion \
                         (E_kin/(N m g d) = {:.2e} > {:.1e})",
                        crit.t_max, r.kinetic_ratio, crit.threshold
                    );
                }
                if use_cache {
                    cache::store(&file, &(&s, &r))?;
                }
                (s, r, false)
            }
        };
        sim.particles = settled.particles;
        sim.wall_hist = settled.wall_hist;
        sim.wall_rhist = settled.wall_rhist;
        sim.neighbors = settled.neighbors;
        for v in &mut sim.particles.v {
            *v = Vect::<D>::zeros();
        }
        for w in &mut sim.particles.omega {
            *w = nalgebra::Vector3::zeros();
        }
        settle_summary = Some(SettleSummary {
            cached: was_cached,
            cache_file: file.display().to_string(),
            report,
        });
    }
    Ok((sim, built, settle_summary))
}

fn settle_with_bar<const D: usize>(
    s: &mut Simulation<D>,
    crit: &packing::AtRest,
    g: f64,
    progress: bool,
) -> anyhow::Result<SettleReport> {
    let check = ((0.005 / s.config.dt).round() as u64).max(1);
    let bar = bar(progress, (crit.t_max * 1000.0) as u64, "settling (ms)");
    let r = packing::settle(s, crit, g, check, |t| bar.set_position((t * 1000.0) as u64))?;
    bar.finish_and_clear();
    Ok(r)
}

/// The settled state without the spheres whose top is above `level` (vertical coordinate + R),
/// renumbered 0.., at rest, ready to settle again. Contact histories start afresh.
fn trimmed<const D: usize>(s: &Simulation<D>, level: f64) -> anyhow::Result<Simulation<D>> {
    let p = &s.particles;
    let mut keep: Vec<usize> = (0..p.len())
        .filter(|&a| p.x[a][D - 1] + p.radius[a] <= level)
        .collect();
    keep.sort_by_key(|&a| p.id[a]);
    if keep.is_empty() {
        bail!("settle.trim_above = {level} m removes every particle");
    }
    let mut q = dem_core::Particles::<D>::default();
    for (new_id, &a) in keep.iter().enumerate() {
        q.id.push(new_id as u32);
        q.x.push(p.x[a]);
        q.v.push(Vect::<D>::zeros());
        q.omega.push(nalgebra::Vector3::zeros());
        q.f.push(Vect::<D>::zeros());
        q.torque.push(nalgebra::Vector3::zeros());
        q.radius.push(p.radius[a]);
        q.mass.push(p.mass[a]);
    }
    Ok(Simulation::new(s.config.clone(), q, s.walls.clone())?)
}

fn bar(show: bool, len: u64, msg: &'static str) -> ProgressBar {
    if !show {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(len);
    b.set_style(
        ProgressStyle::with_template("{msg:>14} [{bar:40}] {pos}/{len} ({eta} left)")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    b.set_message(msg);
    b
}

fn run_dim<const D: usize>(
    scene: &Scene,
    text: &str,
    path: &Path,
    dir: &Path,
    opts: &RunOptions,
    threads: usize,
) -> anyhow::Result<Summary> {
    let probes = &scene.output.probes;
    let domain = (
        dom_vec::<D>(scene.domain.lo.get_ref()),
        dom_vec::<D>(scene.domain.hi.get_ref()),
    );
    let ckpt_path = dir.join(CHECKPOINT_FILE);
    let (mut ck, built) = if opts.resume {
        let built = scene.build::<D>(text, path)?;
        let ck: Checkpoint<D> = cache::load(&ckpt_path)
            .with_context(|| format!("reading the checkpoint {}", ckpt_path.display()))?;
        if ck.scene_text != text {
            bail!(
                "the scene file changed since the checkpoint in {} was written; a resumed run \
                 must continue the same scene",
                dir.display()
            );
        }
        eprintln!(
            "resuming at t = {:.6} s (step {})",
            ck.sim.time, ck.sim.step
        );
        (ck, built)
    } else {
        let (mut sim, built, settle) = prepare::<D>(scene, text, path, opts.progress)?;
        sim.setup();
        let pe0 = potential_above_floor(&sim);
        let mut ck = Checkpoint {
            scene_text: text.to_string(),
            sim,
            done: 0,
            frame: 0,
            series: Vec::new(),
            pvd: vtk::Pvd::default(),
            below_since: None,
            pe0,
            wall_seconds: 0.0,
            settle,
        };
        record(&mut ck, scene, probes, &domain, built.g, dir)?;
        (ck, built)
    };
    let bar = bar(opts.progress, built.total_steps, "steps");
    bar.set_position(ck.done);
    let crit = dem_core::packing::AtRest::default();
    let ckpt_steps = opts
        .checkpoint_every
        .map(|t| ((t / ck.sim.config.dt).round() as u64).max(1));
    let mut next_ckpt = ckpt_steps.map(|k| (ck.done / k + 1) * k);
    let mut start = Instant::now();
    while ck.done < built.total_steps {
        let n = built.steps_per_output.min(built.total_steps - ck.done);
        if let Some(stop) = opts.stop_after {
            if ck.done + n > stop {
                bail!("stopped after {} steps as asked (--stop-after)", ck.done);
            }
        }
        ck.sim.run(n)?;
        ck.done += n;
        bar.set_position(ck.done);
        record(&mut ck, scene, probes, &domain, built.g, dir)?;
        if scene.run.stop_at_rest && built.g > 0.0 {
            if packing::kinetic_ratio(&ck.sim, built.g) < crit.threshold {
                let since = *ck.below_since.get_or_insert(ck.sim.time);
                if ck.sim.time - since >= crit.hold {
                    break;
                }
            } else {
                ck.below_since = None;
            }
        }
        if let (Some(k), Some(next)) = (ckpt_steps, next_ckpt) {
            if ck.done >= next && ck.done < built.total_steps {
                ck.wall_seconds += start.elapsed().as_secs_f64();
                start = Instant::now();
                cache::store(&ckpt_path, &ck)?;
                next_ckpt = Some((ck.done / k + 1) * k);
            }
        }
    }
    ck.wall_seconds += start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    if scene.output.vtk {
        ck.pvd.write(&dir.join("particles.pvd"))?;
    }
    let sim = &ck.sim;
    let energy = sim.energy();
    let scale = if ck.pe0 > 0.0 {
        ck.pe0
    } else {
        energy.initial_mechanical.abs().max(f64::MIN_POSITIVE)
    };
    let wall = ck.wall_seconds;
    Ok(Summary {
        scene: scene.name.clone(),
        scene_file: path.display().to_string(),
        dimension: D,
        particles: sim.particles.len(),
        steps: ck.done,
        dt: sim.config.dt,
        time: sim.time,
        wall_seconds: wall,
        threads,
        particle_steps_per_second: sim.particles.len() as f64 * ck.done as f64 / wall.max(1e-12),
        dt_bounds: built.bounds,
        warnings: built.warnings.clone(),
        settle: ck.settle.clone(),
        neighbor_builds: sim.neighbors.builds,
        energy_residual_relative: energy.residual.abs() / scale,
        energy,
        series: ck.series.clone(),
        machine: machine(),
        version: version(),
    })
}

/// Samples the energy budget and the probes, and writes a VTK frame.
fn record<const D: usize>(
    ck: &mut Checkpoint<D>,
    scene: &Scene,
    probes: &[Probe],
    domain: &(Vect<D>, Vect<D>),
    g: f64,
    dir: &Path,
) -> anyhow::Result<()> {
    ck.series.push(Sample {
        time: ck.sim.time,
        energy: ck.sim.energy(),
        probes: sample_probes(&ck.sim, probes, domain, g),
    });
    if scene.output.vtk {
        let name = format!("frames/particles_{:05}.vtp", ck.frame);
        write_frame(&ck.sim, &dir.join(&name))?;
        ck.pvd.push(ck.sim.time, name);
    }
    ck.frame += 1;
    Ok(())
}

fn dom_vec<const D: usize>(v: &[crate::units::Length]) -> Vect<D> {
    Vect::<D>::from_fn(|k, _| v[k].0)
}

/// Gravitational potential energy of the particles above the lowest sphere bottom (J): the
/// scale against which the energy residual is judged.
pub fn potential_above_floor<const D: usize>(sim: &Simulation<D>) -> f64 {
    let Some(g) = sim.config.gravity else {
        return 0.0;
    };
    let gn = g.g.norm();
    if gn == 0.0 {
        return 0.0;
    }
    let up = -g.g / gn;
    let p = &sim.particles;
    let floor = (0..p.len())
        .map(|a| p.x[a].dot(&up) - p.radius[a])
        .fold(f64::INFINITY, f64::min);
    (0..p.len())
        .map(|a| p.mass[a] * gn * (p.x[a].dot(&up) - floor))
        .sum()
}

fn sample_probes<const D: usize>(
    sim: &Simulation<D>,
    probes: &[Probe],
    domain: &(Vect<D>, Vect<D>),
    g: f64,
) -> BTreeMap<String, f64> {
    let p = &sim.particles;
    let mut m = BTreeMap::new();
    for probe in probes {
        match probe {
            Probe::Front => {
                let v = (0..p.len())
                    .map(|a| p.x[a][0] + p.radius[a])
                    .fold(f64::NEG_INFINITY, f64::max);
                m.insert("front".into(), v);
            }
            Probe::Height => {
                let v = (0..p.len())
                    .map(|a| p.x[a][D - 1] + p.radius[a])
                    .fold(f64::NEG_INFINITY, f64::max);
                m.insert("height".into(), v);
            }
            Probe::D99 => {
                if D == 3 {
                    let c = 0.5 * (domain.0 + domain.1);
                    let mut r: Vec<f64> = (0..p.len())
                        .map(|a| ((p.x[a][0] - c[0]).powi(2) + (p.x[a][1] - c[1]).powi(2)).sqrt())
                        .collect();
                    r.sort_by(f64::total_cmp);
                    let k = ((0.99 * (r.len() as f64 - 1.0)).round() as usize).min(r.len() - 1);
                    m.insert("d99".into(), 2.0 * r[k]);
                }
            }
            Probe::Overlap => {
                let (max, mean) = sim.overlap_stats();
                m.insert("overlap_max".into(), max);
                m.insert("overlap_mean".into(), mean);
            }
            Probe::KineticRatio => {
                if g > 0.0 {
                    m.insert("kinetic_ratio".into(), packing::kinetic_ratio(sim, g));
                }
            }
            Probe::Escaped => {
                let out = (0..p.len())
                    .filter(|&a| (0..D).any(|k| p.x[a][k] < domain.0[k] || p.x[a][k] > domain.1[k]))
                    .count();
                m.insert("escaped".into(), out as f64);
            }
        }
    }
    m
}

/// Writes one particle frame (.vtp): radius, velocity, angular velocity, force, id.
pub fn write_frame<const D: usize>(sim: &Simulation<D>, path: &Path) -> anyhow::Result<()> {
    let p = &sim.particles;
    let to3 = |v: &Vect<D>| {
        let mut o = [0.0; 3];
        for k in 0..D {
            o[k] = v[k];
        }
        o
    };
    let points: Vec<[f64; 3]> = p.x.iter().map(to3).collect();
    let vel: Vec<[f64; 3]> = p.v.iter().map(to3).collect();
    let force: Vec<[f64; 3]> = p.f.iter().map(to3).collect();
    let omega: Vec<[f64; 3]> = p.omega.iter().map(|w| [w[0], w[1], w[2]]).collect();
    vtk::write_vtp(
        path,
        &points,
        &[
            NamedField {
                name: "radius",
                data: Field::Scalar(&p.radius),
            },
            NamedField {
                name: "velocity",
                data: Field::Vector(&vel),
            },
            NamedField {
                name: "omega",
                data: Field::Vector(&omega),
            },
            NamedField {
                name: "force",
                data: Field::Vector(&force),
            },
            NamedField {
                name: "id",
                data: Field::Id(&p.id),
            },
        ],
    )
    .with_context(|| format!("writing {}", path.display()))
}

/// CPU model and core count of this machine, with the x86 family, model and clock where
/// `/proc/cpuinfo` gives them: the model name alone ("AMD EPYC") does not say which
/// microarchitecture ran, and the speed ratios of `harness bench` depend on it.
pub fn machine() -> String {
    let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let field = |key: &str| {
        info.lines()
            .find(|l| l.split(':').next().is_some_and(|k| k.trim() == key))
            .and_then(|l| l.split(':').nth(1))
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
    };
    let model = field("model name").unwrap_or_else(|| "unknown CPU".into());
    let detail = match (field("cpu family"), field("model"), field("cpu MHz")) {
        (Some(f), Some(m), mhz) => {
            let clock = mhz
                .and_then(|s| s.parse::<f64>().ok())
                .map_or(String::new(), |c| format!(", {c:.0} MHz"));
            format!(" (family {f} model {m}{clock})")
        }
        _ => String::new(),
    };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{model}{detail}, {cores} cores")
}

/// Crate version and the git commit, if the run is inside a checkout.
pub fn version() -> String {
    let commit = std::process::Command::new("git")
        .args(["rev-parse", "--short", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into());
    format!("geoflow {} ({commit})", env!("CARGO_PKG_VERSION"))
}

/// The scenes under `data/scenes/` with their descriptions, sorted by name.
pub fn list_scenes() -> anyhow::Result<Vec<(String, String)>> {
    let mut out = Vec::new();
    let dir = Path::new("data/scenes");
    let entries = std::fs::read_dir(dir)
        .with_context(|| format!("reading {} (run from the repository root)", dir.display()))?;
    for e in entries {
        let p = e?.path();
        if p.extension().is_some_and(|x| x == "toml") {
            let name = p
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let text = std::fs::read_to_string(&p).unwrap_or_default();
            let desc = if crate::cip_run::is_cip_scene(&text) {
                match crate::cip_run::CipScene::parse(&text, &p) {
                    Ok(s) => format!("[CIP] {}", s.description),
                    Err(e) => format!("(does not parse: {e})"),
                }
            } else {
                match Scene::parse(&text, &p) {
                    Ok(s) => s.description,
                    Err(e) => format!("(does not parse: {e})"),
                }
            };
            out.push((name, desc));
        }
    }
    out.sort();
    Ok(out)
}
