//! CIP scenes (`method = "cip"` in a scene file) and their runs: `harness run` on a CIP scene
//! writes `.vti` frames (φ, pressure, speed, apparent viscosity per cell) with a `.pvd`, and a
//! `summary.json` with the grid, steps, wall seconds, cell-steps per second, solver iterations,
//! the material mass error and the probes (front at h_f = 0.05/0.1/0.2 m, mass, kinetic energy)
//! at every output time. Outputs go to `.<out>.partial` and are renamed at the end, as for DEM;
//! `--checkpoint-every` stores a [`CipCheckpoint`] there and `--resume` continues from it
//! bit-identically.
//!
//! The keys are documented in `docs/scenes.md` (section "CIP scenes").

use crate::cache;
use crate::metrics::{grid_body, grid_profile, GridField, Profile};
use crate::run::{
    machine, partial_dir, promote_partial, refuse_existing_output, version, write_json, RunOptions,
    CHECKPOINT_FILE,
};
use crate::units::{
    Acceleration, Density, Dimensionless, DynViscosity, Length, NonNegative, Positive, Pressure,
    Time,
};
use crate::vtk::{self, Field, NamedField};
use anyhow::{bail, Context};
use cip_reference::{Boundary, Cip, CipConfig, Rect};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;
use toml::Spanned;

/// A CIP scene file.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CipScene {
    /// Short name.
    pub name: String,
    /// What the scene is for.
    #[serde(default)]
    pub description: String,
    /// Must be "cip".
    pub method: String,
    /// Box and grid.
    pub domain: CipDomain,
    /// The geomaterial (φ = 1): Bingham fluid.
    pub material: CipMaterial,
    /// The air (φ = 0).
    #[serde(default)]
    pub air: CipAir,
    /// Rectangles of material at t = 0.
    pub blocks: Spanned<Vec<CipBlock>>,
    /// Gravity (m/s²), default (0, −9.81).
    #[serde(default)]
    pub gravity: Option<Spanned<Vec<Acceleration>>>,
    /// Duration and numerics.
    pub run: CipRunSpec,
    /// Outputs.
    #[serde(default)]
    pub output: CipOutput,
}

/// Box and grid.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CipDomain {
    /// Width (m), a whole number of cells.
    pub lx: Positive<Length>,
    /// Height (m), a whole number of cells.
    pub ly: Positive<Length>,
    /// Cell size (m).
    pub dx: Positive<Length>,
    /// `no_slip` (default) or `free_slip` walls.
    #[serde(default)]
    pub boundary: Option<String>,
}

/// Bingham material.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CipMaterial {
    /// Density (kg/m³).
    pub density: Positive<Density>,
    /// Plastic viscosity η₀ (Pa·s).
    pub eta0: Positive<DynViscosity>,
    /// Cap η_max on the apparent viscosity (Pa·s), ≥ η₀.
    pub eta_max: Positive<DynViscosity>,
    /// Cohesion c of τ_y = c + p tan φ_f (Pa).
    #[serde(default)]
    pub cohesion: NonNegative<Pressure>,
    /// Friction angle φ_f (degrees).
    #[serde(default)]
    pub friction_angle: NonNegative<Dimensionless>,
}

/// Air.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CipAir {
    /// Density (kg/m³), default 1.2.
    pub density: Positive<Density>,
    /// Viscosity (Pa·s), default 1.8e-5.
    pub viscosity: Positive<DynViscosity>,
}

impl Default for CipAir {
    fn default() -> Self {
        Self {
            density: Positive::new(Density(1.2)).expect("positive"),
            viscosity: Positive::new(DynViscosity(1.8e-5)).expect("positive"),
        }
    }
}

/// A rectangle of material.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CipBlock {
    /// Lower-left corner (m).
    pub lo: Spanned<Vec<Length>>,
    /// Upper-right corner (m).
    pub hi: Spanned<Vec<Length>>,
}

/// Duration and numerics.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CipRunSpec {
    /// Simulated duration (s).
    pub duration: Positive<Time>,
    /// Advection Courant number (≤ 0.5), default 0.3.
    #[serde(default)]
    pub cfl: Option<Positive<Dimensionless>>,
    /// Largest time step (s), default 5 ms.
    #[serde(default)]
    pub dt_max: Option<Positive<Time>>,
    /// Exactly conservative CIP-CSL2 for φ (default true).
    #[serde(default = "yes")]
    pub conservative: bool,
    /// Bounded advection (default true): quasi-monotone CIP for u, v (and φ when not
    /// conservative), the bound-limited CSL2 profile for φ (`CipConfig::monotone`).
    #[serde(default = "yes")]
    pub monotone: bool,
}

fn yes() -> bool {
    true
}

/// Outputs.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CipOutput {
    /// Interval between frames and samples (s), default duration / 10.
    #[serde(default)]
    pub every: Option<Positive<Time>>,
    /// Write `.vti` frames.
    #[serde(default = "yes")]
    pub vtk: bool,
    /// Profile column width for the fronts (m), default 0.25 m (SPEC §4).
    #[serde(default)]
    pub column: Option<Positive<Length>>,
}

impl Default for CipOutput {
    fn default() -> Self {
        Self {
            every: None,
            vtk: true,
            column: None,
        }
    }
}

/// Whether a scene text is a CIP scene (`method = "cip"`).
pub fn is_cip_scene(text: &str) -> bool {
    text.parse::<toml::Table>()
        .ok()
        .and_then(|t| t.get("method").and_then(|m| m.as_str().map(|s| s == "cip")))
        .unwrap_or(false)
}

/// A CIP scene turned into solver inputs.
#[derive(Clone, Debug)]
pub struct CipBuilt {
    /// Solver configuration.
    pub config: CipConfig,
    /// Initial material.
    pub rects: Vec<Rect>,
    /// Duration (s).
    pub duration: f64,
    /// Output interval (s).
    pub every: f64,
    /// Profile column width (m).
    pub column: f64,
}

fn line_of(text: &str, span: std::ops::Range<usize>) -> usize {
    text[..span.start.min(text.len())].matches('\n').count() + 1
}

impl CipScene {
    /// Parses a CIP scene (`path` names it in errors).
    pub fn parse(text: &str, path: &Path) -> anyhow::Result<Self> {
        let s: CipScene = toml::from_str(text)
            .map_err(|e| anyhow::anyhow!("scene file {}: {e}", path.display()))?;
        if s.method != "cip" {
            bail!(
                "scene file {}: field `method` must be \"cip\" here",
                path.display()
            );
        }
        Ok(s)
    }

    /// Checks the scene and builds the solver inputs; errors name the file, line and field.
    pub fn build(&self, text: &str, path: &Path) -> anyhow::Result<CipBuilt> {
        let err = |span: std::ops::Range<usize>, field: &str, msg: String| {
            anyhow::anyhow!(
                "scene file {}, line {}: field `{field}`: {msg}",
                path.display(),
                line_of(text, span)
            )
        };
        let d = &self.domain;
        let boundary = match d.boundary.as_deref() {
            None | Some("no_slip") => Boundary::NoSlip,
            Some("free_slip") => Boundary::FreeSlip,
            Some(other) => bail!(
                "scene file {}: field `domain.boundary`: unknown `{other}`; use \"no_slip\" or \"free_slip\"",
                path.display()
            ),
        };
        let gravity = match &self.gravity {
            None => [0.0, -9.81],
            Some(g) => {
                let v = g.get_ref();
                if v.len() != 2 {
                    return Err(err(
                        g.span(),
                        "gravity",
                        format!("needs 2 components, got {}", v.len()),
                    ));
                }
                [v[0].si(), v[1].si()]
            }
        };
        let defaults = CipConfig::default();
        let config = CipConfig {
            lx: d.lx.si(),
            ly: d.ly.si(),
            dx: d.dx.si(),
            rho_material: self.material.density.si(),
            rho_air: self.air.density.si(),
            eta0: self.material.eta0.si(),
            eta_air: self.air.viscosity.si(),
            eta_max: self.material.eta_max.si(),
            cohesion: self.material.cohesion.si(),
            friction_angle_deg: self.material.friction_angle.si(),
            gravity,
            cfl: self.run.cfl.map_or(defaults.cfl, |c| c.si()),
            dt_max: self.run.dt_max.map_or(defaults.dt_max, |t| t.si()),
            boundary,
            conservative: self.run.conservative,
            monotone: self.run.monotone,
            ..defaults
        };
        config
            .validate()
            .map_err(|e| anyhow::anyhow!("scene file {}: {e}", path.display()))?;
        let mut rects = Vec::new();
        if self.blocks.get_ref().is_empty() {
            return Err(err(
                self.blocks.span(),
                "blocks",
                "the scene has no [[blocks]] of material".into(),
            ));
        }
        for (k, b) in self.blocks.get_ref().iter().enumerate() {
            let (lo, hi) = (b.lo.get_ref(), b.hi.get_ref());
            if lo.len() != 2 || hi.len() != 2 {
                return Err(err(
                    b.lo.span(),
                    &format!("blocks[{k}]"),
                    "lo and hi need 2 components".into(),
                ));
            }
            let r = Rect {
                x0: lo[0].si(),
                y0: lo[1].si(),
                x1: hi[0].si(),
                y1: hi[1].si(),
            };
            if !(r.x1 > r.x0 && r.y1 > r.y0) {
                return Err(err(
                    b.hi.span(),
                    &format!("blocks[{k}].hi"),
                    "must be above lo in both components".into(),
                ));
            }
            if r.x0 < 0.0 || r.y0 < 0.0 || r.x1 > config.lx + 1e-9 || r.y1 > config.ly + 1e-9 {
                return Err(err(
                    b.hi.span(),
                    &format!("blocks[{k}]"),
                    format!(
                        "material outside the domain [0, {}] × [0, {}] m",
                        config.lx, config.ly
                    ),
                ));
            }
            rects.push(r);
        }
        let duration = self.run.duration.si();
        let every = self.output.every.map_or(duration / 10.0, |e| e.si());
        // At most a million outputs and a million profile columns: beyond that an interval or
        // a column width is a typo (and the loops and arrays would not end or fit).
        if !(every > 0.0 && duration / every <= 1e6) {
            bail!(
                "scene file {}: field `output.every`: an output interval of {every:e} s gives \
                 more than 10⁶ outputs over run.duration = {duration:e} s: give output.every (s)",
                path.display()
            );
        }
        let column = self.output.column.map_or(0.25, |c| c.si());
        if column.is_nan() || config.lx / column > 1e6 {
            bail!(
                "scene file {}: field `output.column`: a profile column of {column:e} m gives \
                 more than 10⁶ columns over the {} m domain",
                path.display(),
                config.lx
            );
        }
        Ok(CipBuilt {
            config,
            rects,
            duration,
            every,
            column,
        })
    }
}

/// One output sample of a CIP run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CipSample {
    /// Time (s).
    pub time: f64,
    /// Material mass relative error (conservation check).
    pub mass_error: f64,
    /// Kinetic energy (J per m of depth).
    pub kinetic_energy: f64,
    /// Fronts at h_f = 0.05, 0.1, 0.2 m (m).
    pub fronts: BTreeMap<String, Option<f64>>,
    /// Stray material outside the body (fraction of Σφ).
    pub stray_fraction: f64,
}

/// `summary.json` of a CIP run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CipSummary {
    /// Scene name.
    pub scene: String,
    /// Scene file.
    pub scene_file: String,
    /// Cells in x and y.
    pub grid: [usize; 2],
    /// Cell size (m).
    pub dx: f64,
    /// Steps.
    pub steps: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Wall seconds.
    pub wall_seconds: f64,
    /// Threads.
    pub threads: usize,
    /// cells × steps / wall seconds.
    pub cell_steps_per_second: f64,
    /// Pressure PCG iterations: total and largest in one step.
    pub pressure_iterations: [usize; 2],
    /// Viscous PCG iterations: total and largest in one step.
    pub viscous_iterations: [usize; 2],
    /// Largest |mass error| over the run.
    pub max_mass_error: f64,
    /// Samples at each output.
    pub series: Vec<CipSample>,
    /// Machine.
    pub machine: String,
    /// Version.
    pub version: String,
}

/// The height profile of the CIP body on SPEC §4 columns (the same code as for the peers).
pub fn cip_profile(cip: &Cip, column: f64) -> (Profile, f64) {
    let g = cip.grid();
    let f = GridField {
        phi: cip.phi(),
        nx: g.nx,
        nz: g.ny,
        dx: g.dx,
        dz: g.dx,
        x0: 0.0,
        z0: 0.0,
    };
    let (member, stray) = grid_body(&f, 0.01);
    let cols = Profile::empty(0.0, g.nx as f64 * g.dx, column);
    (grid_profile(&f, &member, &cols), stray)
}

/// Everything needed to continue a CIP run exactly where it was (plain serde data): what
/// `--checkpoint-every` writes to `checkpoint.json` in the partial-run folder, atomically
/// ([`cache::store`]). A run resumed from it writes the same frames, series and summary as an
/// uninterrupted one (bit for bit, apart from the wall-clock fields).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CipCheckpoint {
    /// The scene file's text: a resume refuses a scene that has changed since.
    pub scene_text: String,
    /// The solver: grid, fields and their CIP derivatives, pressure, viscosity, time, steps.
    pub cip: Cip,
    /// Samples (and frames, with `output.vtk`) recorded so far; the output interval being run
    /// is number `frame` (frame 0 is t = 0).
    pub frame: usize,
    /// The samples recorded so far.
    pub series: Vec<CipSample>,
    /// The frames written so far, for `cip.pvd`.
    pub pvd: vtk::Pvd,
    /// Pressure PCG iterations so far: total and largest in one step.
    pub pressure_iterations: [usize; 2],
    /// Viscous PCG iterations so far: total and largest in one step.
    pub viscous_iterations: [usize; 2],
    /// Largest |mass error| so far.
    pub max_mass_error: f64,
    /// Wall-clock seconds of the stepping loop so far.
    pub wall_seconds: f64,
}

/// Reads a CIP checkpoint and checks that it was written for `scene_text`; errors name the
/// file and say why (a changed scene, a DEM checkpoint, a damaged file).
pub fn load_cip_checkpoint(path: &Path, scene_text: &str) -> anyhow::Result<CipCheckpoint> {
    #[derive(Deserialize)]
    struct Head {
        scene_text: String,
    }
    let bytes = std::fs::read(path)
        .with_context(|| format!("reading the checkpoint {}", path.display()))?;
    // The scene first, so that a checkpoint of another scene (DEM or CIP) is named as such.
    if let Ok(head) = serde_json::from_slice::<Head>(&bytes) {
        if head.scene_text != scene_text {
            let dir = path.parent().unwrap_or(Path::new("."));
            if !is_cip_scene(&head.scene_text) {
                bail!(
                    "the checkpoint {} was written by a DEM run, not by this CIP scene (the scene \
                     file changed since?); remove {} to start over",
                    path.display(),
                    dir.display()
                );
            }
            bail!(
                "the scene file changed since the checkpoint {} was written; a resumed run must \
                 continue the same scene (restore the scene file, or remove {} to start over)",
                path.display(),
                dir.display()
            );
        }
    }
    serde_json::from_slice(&bytes).with_context(|| {
        format!(
            "reading the checkpoint {}: not a CIP checkpoint of this scene, or damaged",
            path.display()
        )
    })
}

/// A finished CIP run: what `summary.json` holds, and the final solver state.
#[derive(Clone, Debug)]
pub struct CipRun {
    /// The summary that was written.
    pub summary: CipSummary,
    /// The solver at the end of the run.
    pub cip: Cip,
}

/// Runs a CIP scene file (same options and folder rules as [`crate::run::run_scene`]: `out`,
/// `threads`, `overwrite`, `progress`, `checkpoint_every`, `resume` and the `stop_after`
/// test hook). Returns the summary that was written.
pub fn run_cip_scene(path: &Path, opts: &RunOptions) -> anyhow::Result<CipSummary> {
    run_cip(path, opts).map(|r| r.summary)
}

/// As [`run_cip_scene`], also returning the final solver state.
///
/// The run writes into `.<out>.partial` ([`partial_dir`]), renamed to `out` when it has
/// finished. With `checkpoint_every` it stores a [`CipCheckpoint`] there whenever that much
/// simulated time has passed; a failed (or stopped) run keeps the folder if it holds a
/// checkpoint, for `resume`, and removes it otherwise. Starting afresh while a checkpoint is
/// there is refused, so an interrupted run is never lost by accident.
pub fn run_cip(path: &Path, opts: &RunOptions) -> anyhow::Result<CipRun> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let scene = CipScene::parse(&text, path)?;
    let built = scene.build(&text, path)?;
    if let Some(t) = opts.checkpoint_every {
        if !(t.is_finite() && t > 0.0) {
            bail!("--checkpoint-every must be a positive number of seconds, got {t}");
        }
    }
    let out = opts
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(&scene.name));
    refuse_existing_output(&out, opts.overwrite)?;
    let threads = opts
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let tmp = partial_dir(&out);
    let ckpt = tmp.join(CHECKPOINT_FILE);
    if opts.resume {
        if !ckpt.exists() {
            bail!(
                "nothing to resume: no checkpoint at {} (runs write checkpoints with --checkpoint-every)",
                ckpt.display()
            );
        }
    } else {
        if ckpt.exists() {
            bail!(
                "an interrupted run of this scene is in {}: continue it with --resume, or remove \
                 that folder to start over",
                tmp.display()
            );
        }
        if tmp.exists() {
            // Left by a run that failed or was killed before its first checkpoint: nothing to
            // keep.
            std::fs::remove_dir_all(&tmp)?;
        }
        std::fs::create_dir_all(tmp.join("frames"))
            .with_context(|| format!("creating {}", tmp.display()))?;
        std::fs::write(tmp.join("scene.toml"), &text)?;
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("building the thread pool")?;
    let result = pool.install(|| run_built(&scene, &built, &text, path, &tmp, opts, threads));
    let run = match result {
        Ok(r) => r,
        Err(e) => {
            // Keep an interrupted run that can be resumed; drop one that cannot.
            if !ckpt.exists() {
                let _ = std::fs::remove_dir_all(&tmp);
            }
            return Err(e);
        }
    };
    write_json(&tmp.join("summary.json"), &run.summary)?;
    let _ = std::fs::remove_file(&ckpt);
    // Temporary files of checkpoint writes that a kill cut short (best effort: the run is done).
    let _ = cache::remove_stray_temps(&ckpt);
    promote_partial(&tmp, &out)?;
    Ok(run)
}

/// Samples the probes at the current time and writes a frame.
fn record(
    ck: &mut CipCheckpoint,
    scene: &CipScene,
    built: &CipBuilt,
    dir: &Path,
) -> anyhow::Result<()> {
    let cip = &ck.cip;
    let (profile, stray) = cip_profile(cip, built.column);
    let mut fronts = BTreeMap::new();
    for h_f in [0.05, 0.1, 0.2] {
        fronts.insert(format!("{h_f}"), profile.front(h_f));
    }
    ck.series.push(CipSample {
        time: cip.time(),
        mass_error: cip.mass_error(),
        kinetic_energy: cip.kinetic_energy(),
        fronts,
        stray_fraction: stray,
    });
    if scene.output.vtk {
        let name = format!("frames/cip_{:05}.vti", ck.frame);
        write_cip_frame(cip, &dir.join(&name))?;
        ck.pvd.push(cip.time(), name);
    }
    ck.frame += 1;
    Ok(())
}

/// The first multiple of `every` after `t`.
fn next_multiple(t: f64, every: f64) -> f64 {
    ((t / every).floor() + 1.0) * every
}

fn run_built(
    scene: &CipScene,
    built: &CipBuilt,
    text: &str,
    path: &Path,
    dir: &Path,
    opts: &RunOptions,
    threads: usize,
) -> anyhow::Result<CipRun> {
    let ckpt_path = dir.join(CHECKPOINT_FILE);
    let mut ck = if opts.resume {
        let ck = load_cip_checkpoint(&ckpt_path, text)?;
        eprintln!(
            "resuming at t = {:.6} s (step {})",
            ck.cip.time(),
            ck.cip.steps()
        );
        ck
    } else {
        let mut ck = CipCheckpoint {
            scene_text: text.to_string(),
            cip: Cip::with_rectangles(built.config.clone(), &built.rects)?,
            frame: 0,
            series: Vec::new(),
            pvd: vtk::Pvd::default(),
            pressure_iterations: [0; 2],
            viscous_iterations: [0; 2],
            max_mass_error: 0.0,
            wall_seconds: 0.0,
        };
        record(&mut ck, scene, built, dir)?;
        ck
    };
    let bar = if opts.progress {
        let b = indicatif::ProgressBar::new((built.duration * 1000.0).round() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{msg:>14} [{bar:40}] {pos}/{len} ms ({eta} left)",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b.set_message("CIP");
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_position((ck.cip.time() * 1000.0).round() as u64);
    let mut next_ckpt = opts
        .checkpoint_every
        .map(|every| next_multiple(ck.cip.time(), every));
    let mut start = Instant::now();
    // Output intervals: the last one may be shorter, so that the run always reaches `duration`.
    let n_out = ((built.duration / built.every) - 1e-9).ceil().max(1.0) as usize;
    for k in ck.frame..=n_out {
        let t_end = (k as f64 * built.every).min(built.duration);
        // Step by step, exactly as `Cip::advance_to(t_end)` does (same landing tolerance; the
        // step that would pass t_end is shortened to land on it), so that a checkpoint can be
        // taken after any step.
        let tiny = 1e-12 * t_end.abs().max(1.0);
        while ck.cip.time() < t_end - tiny {
            if let Some(stop) = opts.stop_after {
                if ck.cip.steps() >= stop {
                    bail!(
                        "stopped after {} steps as asked (--stop-after)",
                        ck.cip.steps()
                    );
                }
            }
            let infos = if ck.cip.stable_dt() < t_end - ck.cip.time() {
                vec![ck.cip.step()?]
            } else {
                ck.cip.advance_to(t_end)?
            };
            for info in infos {
                let (p, v) = (&mut ck.pressure_iterations, &mut ck.viscous_iterations);
                p[0] += info.pressure_iterations;
                p[1] = p[1].max(info.pressure_iterations);
                v[0] += info.viscous_iterations;
                v[1] = v[1].max(info.viscous_iterations);
                ck.max_mass_error = ck.max_mass_error.max(info.mass_error.abs());
            }
            if let (Some(every), Some(next)) = (opts.checkpoint_every, next_ckpt) {
                let t = ck.cip.time();
                if t >= next && t < built.duration - tiny {
                    ck.wall_seconds += start.elapsed().as_secs_f64();
                    start = Instant::now();
                    cache::store(&ckpt_path, &ck)
                        .with_context(|| format!("writing {}", ckpt_path.display()))?;
                    next_ckpt = Some(next_multiple(t, every));
                }
            }
        }
        bar.set_position((ck.cip.time() * 1000.0).round() as u64);
        record(&mut ck, scene, built, dir)?;
    }
    ck.wall_seconds += start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    if scene.output.vtk {
        ck.pvd.write(&dir.join("cip.pvd"))?;
    }
    let cip = ck.cip;
    let g = *cip.grid();
    let wall = ck.wall_seconds;
    let summary = CipSummary {
        scene: scene.name.clone(),
        scene_file: path.display().to_string(),
        grid: [g.nx, g.ny],
        dx: g.dx,
        steps: cip.steps(),
        time: cip.time(),
        wall_seconds: wall,
        threads,
        cell_steps_per_second: (g.nx * g.ny) as f64 * cip.steps() as f64 / wall.max(1e-12),
        pressure_iterations: ck.pressure_iterations,
        viscous_iterations: ck.viscous_iterations,
        max_mass_error: ck.max_mass_error,
        series: ck.series,
        machine: machine(),
        version: version(),
    };
    Ok(CipRun { summary, cip })
}

/// Writes one CIP frame (.vti): φ, pressure, speed and apparent viscosity per cell.
pub fn write_cip_frame(cip: &Cip, path: &Path) -> anyhow::Result<()> {
    let g = cip.grid();
    let f = cip.cell_fields();
    vtk::write_vti(
        path,
        [0.0, 0.0, 0.0],
        [g.dx, g.dx, g.dx],
        [g.nx, g.ny, 1],
        &[
            NamedField {
                name: "phi",
                data: Field::Scalar(&f.phi),
            },
            NamedField {
                name: "pressure",
                data: Field::Scalar(&f.pressure),
            },
            NamedField {
                name: "speed",
                data: Field::Scalar(&f.speed),
            },
            NamedField {
                name: "viscosity",
                data: Field::Scalar(&f.viscosity),
            },
        ],
    )
    .with_context(|| format!("writing {}", path.display()))
}
