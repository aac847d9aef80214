//! `harness stability`: hard scenes, each with a pass criterion that can fail (issue 8).
//!
//! Every case is one or more scene files under `data/stability/` (compiled into the binary, so
//! the suite runs from any folder), run through the ordinary scene reader ([`crate::scene`],
//! [`crate::cip_run`]) with the overrides a case needs (a k_n sweep, a speed, a time step), and
//! judged by a criterion fixed before the run. [`run_all`] returns one [`Check`] row per
//! criterion; [`write_report`] writes `reports/stability.md`; `harness/tests/stability.rs` runs
//! each case as a cargo test (the `quick` variant).
//!
//! | # | case | scenes | criterion |
//! |---|---|---|---|
//! | 1 | [`dt_limit`] | `dt-limit-{2d,3d}` | 0.9 × the hard limit: no error, kinetic energy never above the energy available; 1.1 ×: refused by the scene check, and when forced an error naming a particle and the cause within a bounded number of steps |
//! | 2 | [`contact_stiffness`] | `column-stiffness-{2d,3d}` | k_n = 10⁴ … 10¹⁰ Pa, dt = `auto`: the 10 overlaps of a frictionless column within 1e-6 of Hertz, no energy gain |
//! | 3 | [`high_speed_impact`] | `impact-stiff-{2d,3d}`, `impact-soft-{2d,3d}` | a cloud on a wall at 10–100 m/s: stiff (E = 70 GPa) no tunnelling and δ_max/R ≤ 0.05; soft (the paper's grains) a warning exactly when the predicted δ_max/R > 0.5 |
//! | 4 | [`cohesion_damping`] | `cohesion-damping-{2d,3d}` | LAMMPS #4180 set-up (a sphere hitting a resting one, cohesion + restitution damping, δ/R ≈ 0.3): with `limit_damping` no normal attraction beyond the cohesion and no NaN; without it the attraction shows, and the LAMMPS fixtures match |
//! | 5 | [`pile_at_rest`] | `pile-rest-{2d,3d}` | a settled pile held 10⁶ steps (quick: 10⁵) with restitution damping: creep < 10⁻³ d, E_kin,trans/(N m g d) < 10⁻⁶ throughout |
//! | 6 | [`cip_hard`] | `cip-hard` | CIP, η_max/η₀ = 10⁶, ρ 2000 : 1.2, a thin sheet and a jet on the floor: every pressure solve converges, mass error ≤ 1e-6 in magnitude, no kinetic energy beyond the potential energy released |
//! | 7 | (in every case) | — | 2D and 3D; 1 and 2 threads give bit-identical states (rows "threads") |
//!
//! Costs are given per case (optimised build, 2-core development machine); the whole suite
//! takes ~2.5 min, `--quick` ~30 s.
//!
//! What the criteria found when they were written (the report has the current values):
//! - a state that turned infinite between two non-finite checks hung the next neighbour
//!   rebuild (the cell grid of an infinite bounding box is never sized): `Simulation` now
//!   checks before binning (case 1, forced 1.1 ×);
//! - with restitution damping e = 0.5 the hard limit is 18 % below the undamped 2/ω: 1.1 × the
//!   damped limit (0.905 × 2/ω, which the undamped check accepted) blows up within ~50 steps
//!   of the impact (case 1);
//! - δ_max/R ≤ 0.05 for E = 70 GPa cannot hold at 30–100 m/s: Hertz itself gives 0.093 for one
//!   bead on the wall at 100 m/s, and grains rebounding into incoming ones meet at up to twice
//!   the speed (measured 0.135, against 0.139 for a pair at 200 m/s) (case 3). The suite holds
//!   the 0.05 where Hertz predicts ≤ 0.05, and every speed to Hertz's prediction + 5 %;
//! - CIP-CSL2 conserves Σφ to 1e-13 while φ itself leaves [0, 1] and, with real air, grows to
//!   ±10³ after ~0.8 s, with the kinetic energy then above the potential energy released; the
//!   pressure solves converge throughout (case 6).

use crate::cip_run::CipScene;
use crate::scene::{Built, Scene};
use crate::verify::{cell, timed};
use anyhow::{bail, Context};
use dem_core::effects::stokes_drag::StokesDrag;
use dem_core::packing;
use dem_core::walls::WallShape;
use dem_core::{DemError, Simulation, Vect};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The scene files of the suite, `(name, text)`: `data/stability/<name>.toml`.
pub const SCENES: &[(&str, &str)] = &[
    (
        "dt-limit-2d",
        include_str!("../../data/stability/dt-limit-2d.toml"),
    ),
    (
        "dt-limit-3d",
        include_str!("../../data/stability/dt-limit-3d.toml"),
    ),
    (
        "column-stiffness-2d",
        include_str!("../../data/stability/column-stiffness-2d.toml"),
    ),
    (
        "column-stiffness-3d",
        include_str!("../../data/stability/column-stiffness-3d.toml"),
    ),
    (
        "impact-stiff-2d",
        include_str!("../../data/stability/impact-stiff-2d.toml"),
    ),
    (
        "impact-stiff-3d",
        include_str!("../../data/stability/impact-stiff-3d.toml"),
    ),
    (
        "impact-soft-2d",
        include_str!("../../data/stability/impact-soft-2d.toml"),
    ),
    (
        "impact-soft-3d",
        include_str!("../../data/stability/impact-soft-3d.toml"),
    ),
    (
        "cohesion-damping-2d",
        include_str!("../../data/stability/cohesion-damping-2d.toml"),
    ),
    (
        "cohesion-damping-3d",
        include_str!("../../data/stability/cohesion-damping-3d.toml"),
    ),
    (
        "pile-rest-2d",
        include_str!("../../data/stability/pile-rest-2d.toml"),
    ),
    (
        "pile-rest-3d",
        include_str!("../../data/stability/pile-rest-3d.toml"),
    ),
    (
        "cip-hard",
        include_str!("../../data/stability/cip-hard.toml"),
    ),
];

/// One check of the suite.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// Case number (1–7) and what is checked.
    pub case: String,
    /// The scene file(s).
    pub scene: String,
    /// The criterion, in words, with its reference.
    pub criterion: String,
    /// What was measured.
    pub measured: f64,
    /// The bound the measurement is held to (see `criterion` for the direction).
    pub limit: f64,
    /// Whether the criterion holds.
    pub passed: bool,
    /// Wall-clock seconds of the simulations behind this row.
    pub seconds: f64,
    /// Set-up details and side observations.
    pub note: String,
}

impl Check {
    fn new(
        case: impl Into<String>,
        scene: impl Into<String>,
        criterion: impl Into<String>,
        measured: f64,
        limit: f64,
        passed: bool,
        seconds: f64,
        note: impl Into<String>,
    ) -> Self {
        Self {
            case: case.into(),
            scene: scene.into(),
            criterion: criterion.into(),
            measured,
            limit,
            passed,
            seconds,
            note: note.into(),
        }
    }

    /// A check that passes when `measured ≤ limit` (and is finite).
    fn at_most(
        case: impl Into<String>,
        scene: impl Into<String>,
        criterion: impl Into<String>,
        measured: f64,
        limit: f64,
        seconds: f64,
        note: impl Into<String>,
    ) -> Self {
        let passed = measured.is_finite() && measured <= limit;
        Self::new(
            case, scene, criterion, measured, limit, passed, seconds, note,
        )
    }

    /// A yes/no check (measured 1 = yes).
    fn holds(
        case: impl Into<String>,
        scene: impl Into<String>,
        criterion: impl Into<String>,
        ok: bool,
        seconds: f64,
        note: impl Into<String>,
    ) -> Self {
        Self::new(
            case,
            scene,
            criterion,
            if ok { 1.0 } else { 0.0 },
            1.0,
            ok,
            seconds,
            note,
        )
    }

    /// Whether this row is a thread-determinism row (case 7).
    pub fn is_threads(&self) -> bool {
        self.case.starts_with("7 ")
    }
}

/// Turns an error of a case's set-up or run into one failed row.
fn guarded(case: &str, f: impl FnOnce() -> anyhow::Result<Vec<Check>>) -> Vec<Check> {
    match f() {
        Ok(rows) => rows,
        Err(e) => vec![Check::new(
            case,
            "",
            "the case runs",
            f64::NAN,
            f64::NAN,
            false,
            0.0,
            format!("error: {e:#}"),
        )],
    }
}

/// Runs every case. `quick` is the size the tests run (shorter holds, fewer speeds).
pub fn run_all(quick: bool) -> Vec<Check> {
    let mut out = Vec::new();
    out.extend(dt_limit(quick));
    out.extend(contact_stiffness(quick));
    out.extend(high_speed_impact(quick));
    out.extend(cohesion_damping(quick));
    out.extend(pile_at_rest(quick));
    out.extend(cip_hard(quick));
    out
}

// ---------------------------------------------------------------------------------------------
// Scenes, overrides, runs

/// The text of a suite scene.
pub fn scene_text(name: &str) -> anyhow::Result<&'static str> {
    SCENES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| *t)
        .with_context(|| format!("no stability scene `{name}`"))
}

/// The path a suite scene is named by in messages and reports.
pub fn scene_path(name: &str) -> PathBuf {
    PathBuf::from(format!("data/stability/{name}.toml"))
}

/// Sets `path` (dotted; array elements by index, `particles.0.velocity`) in a TOML table.
fn set(table: &mut toml::Table, path: &str, value: toml::Value) -> anyhow::Result<()> {
    let keys: Vec<&str> = path.split('.').collect();
    let mut cur: &mut toml::Value = table
        .entry(keys[0].to_string())
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    for key in &keys[1..] {
        cur = match cur {
            toml::Value::Array(a) => {
                let k: usize = key
                    .parse()
                    .with_context(|| format!("`{path}`: `{key}` is not an index"))?;
                a.get_mut(k)
                    .with_context(|| format!("`{path}`: no element {k}"))?
            }
            toml::Value::Table(t) => t
                .entry(key.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new())),
            _ => bail!("`{path}`: `{key}` is inside a value that is not a table"),
        };
    }
    *cur = value;
    Ok(())
}

/// The text of suite scene `name` with `overrides` applied (no override: the file itself).
pub fn scene_with(name: &str, overrides: &[(&str, toml::Value)]) -> anyhow::Result<String> {
    let text = scene_text(name)?;
    if overrides.is_empty() {
        return Ok(text.to_string());
    }
    let mut t: toml::Table = text.parse()?;
    for (path, value) in overrides {
        set(&mut t, path, value.clone())?;
    }
    Ok(toml::to_string(&t)?)
}

/// A TOML vector of `D` numbers.
fn tvec(v: &[f64]) -> toml::Value {
    toml::Value::Array(v.iter().map(|&x| toml::Value::Float(x)).collect())
}

/// Builds a DEM scene text (named `name` in messages).
pub fn build<const D: usize>(name: &str, text: &str) -> anyhow::Result<Built<D>> {
    let path = scene_path(name);
    let scene = Scene::parse(text, &path)?;
    Ok(scene.build::<D>(text, &path)?)
}

/// The simulation of a built scene, settled first when the scene has `[settle]` (as
/// `harness run` does, without the cache: behind all walls, with the settling-only drag and
/// damping, then at rest).
pub fn simulation<const D: usize>(built: &Built<D>) -> anyhow::Result<Simulation<D>> {
    // The criteria judge the budget's residual: an untracked budget would read as a pass.
    anyhow::ensure!(
        built.config.energy_budget,
        "[run] energy_budget = false: the stability cases judge the energy budget; remove the key"
    );
    let mut sim = Simulation::new(
        built.config.clone(),
        built.particles.clone(),
        built.walls.clone(),
    )?;
    if let Some(spec) = built.settle {
        let mut s = sim.clone();
        for w in &mut s.walls {
            w.remove_at = None;
            w.lift = None;
        }
        if let Some(eta) = spec.drag {
            s.config.drag = Some(StokesDrag {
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
        let check = ((0.005 / s.config.dt).round() as u64).max(1);
        let r = packing::settle(&mut s, &spec.at_rest, built.g, check, |_| {})?;
        if !r.at_rest {
            bail!(
                "settling reached t_max = {} s before rest (E_kin/(N m g d) = {:.2e})",
                spec.at_rest.t_max,
                r.kinetic_ratio
            );
        }
        sim.particles = s.particles;
        sim.wall_hist = s.wall_hist;
        sim.wall_rhist = s.wall_rhist;
        sim.neighbors = s.neighbors;
        for v in &mut sim.particles.v {
            *v = Vect::<D>::zeros();
        }
        for w in &mut sim.particles.omega {
            *w = nalgebra::Vector3::zeros();
        }
    }
    Ok(sim)
}

/// Runs `f` on a fresh rayon pool of `threads` threads.
pub fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> anyhow::Result<T> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("building the thread pool")?;
    Ok(pool.install(f))
}

/// FNV-1a over the bits of the particle state (x, v, ω, in id order), the time and the step:
/// two runs with equal fingerprints are bit-identical.
pub fn fingerprint<const D: usize>(sim: &Simulation<D>) -> u64 {
    let p = &sim.particles;
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by_key(|&a| p.id[a]);
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: f64| {
        for b in x.to_bits().to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    eat(sim.time);
    eat(sim.step as f64);
    for a in order {
        eat(p.id[a] as f64);
        for k in 0..D {
            eat(p.x[a][k]);
            eat(p.v[a][k]);
        }
        for k in 0..3 {
            eat(p.omega[a][k]);
        }
    }
    h
}

/// The row of case 7 for one DEM scene: the fingerprints of the 1- and 2-thread runs.
fn threads_row(scene: &str, what: &str, fp: [u64; 2], seconds: f64) -> Check {
    Check::holds(
        format!("7 threads: {what}"),
        format!("{}", scene_path(scene).display()),
        "1 and 2 threads give bit-identical final states (FNV-1a of x, v, ω, t in id order)",
        fp[0] == fp[1],
        seconds,
        format!("fingerprints {:016x} / {:016x}", fp[0], fp[1]),
    )
}

/// Translational + rotational kinetic energy (J).
fn kinetic<const D: usize>(sim: &Simulation<D>) -> f64 {
    let e = sim.energy();
    e.kinetic_translational + e.kinetic_rotational
}

/// The level the grains can fall to: the highest plane wall facing up (a floor) below the
/// lowest sphere bottom, or that bottom when there is no floor.
fn floor_level<const D: usize>(sim: &Simulation<D>) -> f64 {
    let p = &sim.particles;
    let bottom = (0..p.len())
        .map(|a| p.x[a][D - 1] - p.radius[a])
        .fold(f64::INFINITY, f64::min);
    let floor = sim
        .walls
        .iter()
        .filter_map(|w| match &w.shape {
            WallShape::Plane { point, normal } if normal[D - 1] > 0.999 => Some(point[D - 1]),
            _ => None,
        })
        .filter(|&z| z <= bottom)
        .fold(f64::NEG_INFINITY, f64::max);
    if floor.is_finite() {
        floor
    } else {
        bottom
    }
}

/// The energy a state can still turn into kinetic energy: kinetic + elastic + the potential
/// energy of each sphere above resting (bottom at `level`), for gravity `g` along −vertical (J).
fn available_energy<const D: usize>(sim: &Simulation<D>, g: f64, level: f64) -> f64 {
    let p = &sim.particles;
    let e = sim.energy();
    let pe: f64 = (0..p.len())
        .map(|a| p.mass[a] * g * (p.x[a][D - 1] - p.radius[a] - level))
        .sum();
    e.kinetic_translational + e.kinetic_rotational + e.elastic_normal + e.elastic_tangential + pe
}

fn dim_label(d: usize) -> &'static str {
    if d == 2 {
        "2D"
    } else {
        "3D"
    }
}

// ---------------------------------------------------------------------------------------------
// Case 1: dt at 0.9 × and 1.1 × the hard limit

/// What one run at a fraction of the hard limit did.
#[derive(Clone, Debug)]
pub struct LimitRun {
    /// dt / dt_limit.
    pub fraction: f64,
    /// dt (s).
    pub dt: f64,
    /// Steps run (up to the error, if any).
    pub steps: u64,
    /// Steps of the scene's duration at this dt.
    pub total_steps: u64,
    /// The run's error, if it stopped.
    pub error: Option<DemError>,
    /// Largest kinetic energy seen at the samples (J).
    pub max_kinetic: f64,
    /// The energy available at t = 0: kinetic + elastic + potential above resting on the floor (J).
    pub available: f64,
    /// Largest |energy budget residual| / available at the samples.
    pub max_residual: f64,
    /// Final kinetic energy / available.
    pub final_kinetic: f64,
    /// Largest δ/R at the checkpoints.
    pub max_overlap: f64,
    /// Fingerprint of the final state.
    pub fingerprint: u64,
}

/// Runs a dt-limit scene at `fraction` × its hard limit (forced above it), sampling the energy
/// at every non-finite check (`run.check_every` steps).
pub fn limit_run<const D: usize>(name: &str, fraction: f64) -> anyhow::Result<LimitRun> {
    let auto = build::<D>(name, scene_text(name)?)?;
    let dt = fraction * auto.bounds.dt_limit;
    let text = scene_with(
        name,
        &[
            ("run.dt", toml::Value::Float(dt)),
            ("run.force_dt", toml::Value::Boolean(fraction > 1.0)),
        ],
    )?;
    let built = build::<D>(name, &text)?;
    let mut sim = simulation(&built)?;
    sim.setup();
    let level = floor_level(&sim);
    let available = available_energy(&sim, built.g, level);
    let sample = sim.config.check_every.max(1);
    let (mut max_kinetic, mut max_residual) = (0.0f64, 0.0f64);
    let mut error = None;
    let total = built.total_steps;
    while sim.step < total {
        let n = sample.min(total - sim.step);
        if let Err(e) = sim.run(n) {
            error = Some(e);
            break;
        }
        let e = sim.energy();
        max_kinetic = max_kinetic.max(e.kinetic_translational + e.kinetic_rotational);
        max_residual = max_residual.max(e.residual.abs() / available);
    }
    let ek = kinetic(&sim);
    Ok(LimitRun {
        fraction,
        dt,
        steps: sim.step,
        total_steps: total,
        error,
        max_kinetic,
        available,
        max_residual,
        final_kinetic: ek / available,
        max_overlap: sim.max_overlap_ratio,
        fingerprint: fingerprint(&sim),
    })
}

fn dt_limit_dim<const D: usize>() -> anyhow::Result<Vec<Check>> {
    let name = if D == 2 { "dt-limit-2d" } else { "dt-limit-3d" };
    let scene = format!("{}", scene_path(name).display());
    let dl = dim_label(D);
    let mut rows = Vec::new();
    let auto = build::<D>(name, scene_text(name)?)?;
    let b = auto.bounds;
    // 0.9 ×, on 1 and 2 threads.
    let (r1, s1) = timed(|| on_threads(1, || limit_run::<D>(name, 0.9)));
    let r1 = r1??;
    let (r2, s2) = timed(|| on_threads(2, || limit_run::<D>(name, 0.9)));
    let r2 = r2??;
    rows.push(Check::holds(
        format!("1 dt = 0.9 × limit ({dl}): runs to the end"),
        &scene,
        "no error at any non-finite check",
        r1.error.is_none(),
        s1,
        format!(
            "{} particles, dt = {:.4e} s = 0.9 × {:.4e} s (ζ = {:.3}, undamped 2/ω = {:.4e} s), {} steps; error: {}",
            auto.particles.len(),
            r1.dt,
            b.dt_limit,
            b.damping_ratio,
            b.dt_limit_undamped,
            r1.steps,
            r1.error.as_ref().map_or("none".into(), |e| e.to_string())
        ),
    ));
    rows.push(Check::at_most(
        format!("1 dt = 0.9 × limit ({dl}): bounded energy"),
        &scene,
        "largest kinetic energy / energy available (kinetic + elastic + potential above resting on the floor, at t = 0) ≤ 1",
        r1.max_kinetic / r1.available,
        1.0,
        s1,
        format!(
            "available {:.4e} J; largest |budget residual| {:.2e} of it; final kinetic energy {:.2e} of it; largest δ/R {:.3}",
            r1.available, r1.max_residual, r1.final_kinetic, r1.max_overlap
        ),
    ));
    rows.push(threads_row(
        name,
        &format!("dt-limit {dl} at 0.9 × limit"),
        [r1.fingerprint, r2.fingerprint],
        s1 + s2,
    ));
    // 1.1 ×: refused by the scene check.
    let over = scene_with(name, &[("run.dt", toml::Value::Float(1.1 * b.dt_limit))])?;
    let refused = build::<D>(name, &over);
    let msg = refused.as_ref().err().map(|e| format!("{e:#}"));
    rows.push(Check::holds(
        format!("1 dt = 1.1 × limit ({dl}): refused"),
        &scene,
        "the scene build fails naming run.dt and the Verlet limit",
        msg.as_ref()
            .is_some_and(|m| m.contains("run.dt") && m.contains("Verlet stability limit")),
        0.0,
        msg.unwrap_or_else(|| "accepted".into()),
    ));
    // 1.1 × forced.
    let (f1, s1) = timed(|| on_threads(1, || limit_run::<D>(name, 1.1)));
    let f1 = f1??;
    let (f2, s2) = timed(|| on_threads(2, || limit_run::<D>(name, 1.1)));
    let f2 = f2??;
    let bound = f1.total_steps;
    let (ok, what) = match &f1.error {
        Some(DemError::NonFinite {
            id, field, cause, step, ..
        }) => (
            *step <= bound && cause.contains("time step too large"),
            format!("stopped at step {step}: non-finite {field} of particle {id}; cause: {cause}"),
        ),
        Some(e) => (false, format!("stopped with another error: {e}")),
        None => (
            false,
            format!(
                "ran all {} steps without an error; largest kinetic energy {:.3} × the available, largest δ/R {:.3}",
                f1.steps,
                f1.max_kinetic / f1.available,
                f1.max_overlap
            ),
        ),
    };
    rows.push(Check::holds(
        format!("1 dt = 1.1 × limit forced ({dl}): detected"),
        &scene,
        format!(
            "run.force_dt = true: a NonFinite error naming the particle and \"time step too large\" within the scene's {bound} steps"
        ),
        ok,
        s1,
        what,
    ));
    rows.push(threads_row(
        name,
        &format!("dt-limit {dl} at 1.1 × limit, forced"),
        [f1.fingerprint, f2.fingerprint],
        s1 + s2,
    ));
    Ok(rows)
}

/// Case 1: `dt-limit-{2d,3d}` at 0.9 × and 1.1 × the hard limit, 1 and 2 threads. Cost: ~1.3 s
/// (the same in `--quick`).
pub fn dt_limit(_quick: bool) -> Vec<Check> {
    let mut out = guarded("1 dt-limit 2D", dt_limit_dim::<2>);
    out.extend(guarded("1 dt-limit 3D", dt_limit_dim::<3>));
    out
}

// ---------------------------------------------------------------------------------------------
// Case 2: very stiff vs very soft contacts

/// What one column run gave.
#[derive(Clone, Debug)]
pub struct ColumnRun {
    /// k_n (Pa).
    pub kn: f64,
    /// dt = auto (s).
    pub dt: f64,
    /// Steps run.
    pub steps: u64,
    /// Worst |δ − δ_Hertz|/δ_Hertz over the 10 contacts, and which (0 = the floor).
    pub worst: (f64, usize),
    /// Largest E_mech(t) − E_mech(0) at the samples (J).
    pub gain: f64,
    /// E_mech(0) − E_mech(end) (J): what the damping took out.
    pub released: f64,
    /// Largest |budget residual| / released.
    pub residual: f64,
    /// Bottom overlap δ/R.
    pub bottom_ratio: f64,
    /// Final E_kin,trans/(N m g d).
    pub kinetic_ratio: f64,
    /// Warnings of the scene build.
    pub warnings: Vec<String>,
    /// Fingerprint of the final state.
    pub fingerprint: u64,
}

/// The overlaps of a vertical column from the bottom: the floor contact, then each pair.
fn column_overlaps<const D: usize>(sim: &Simulation<D>) -> Vec<f64> {
    let p = &sim.particles;
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by(|&a, &b| p.x[a][D - 1].total_cmp(&p.x[b][D - 1]));
    let mut out = vec![p.radius[order[0]] - p.x[order[0]][D - 1]];
    for w in order.windows(2) {
        out.push(p.radius[w[0]] + p.radius[w[1]] - (p.x[w[1]] - p.x[w[0]]).norm());
    }
    out
}

/// The Hertz overlaps of the column at rest: contact k carries the spheres above it,
/// δ = (load/(k_n √R_eff))^{2/3}, R_eff = R for the floor and R_i R_j/(R_i + R_j) for a pair.
fn column_reference<const D: usize>(sim: &Simulation<D>, kn: f64, g: f64) -> Vec<f64> {
    let p = &sim.particles;
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by(|&a, &b| p.x[a][D - 1].total_cmp(&p.x[b][D - 1]));
    let mut out = Vec::new();
    for (k, &a) in order.iter().enumerate() {
        let load: f64 = order[k..].iter().map(|&b| p.mass[b] * g).sum();
        let r_eff = if k == 0 {
            p.radius[a]
        } else {
            let b = order[k - 1];
            p.radius[a] * p.radius[b] / (p.radius[a] + p.radius[b])
        };
        out.push((load / (kn * r_eff.sqrt())).powf(2.0 / 3.0));
    }
    out
}

/// Runs a column scene until its overlaps have converged (relative change < 1e-10 over two
/// successive chunks of `check_every` steps) or its duration is reached.
pub fn column_run<const D: usize>(name: &str, kn: f64) -> anyhow::Result<ColumnRun> {
    let text = scene_with(
        name,
        &[
            ("material.kn", toml::Value::Float(kn)),
            ("material.kt", toml::Value::Float(kn * 2.0 / 7.0)),
        ],
    )?;
    let built = build::<D>(name, &text)?;
    let mut sim = simulation(&built)?;
    sim.setup();
    let e0 = sim.energy().mechanical;
    let reference = column_reference(&sim, kn, built.g);
    let chunk = sim.config.check_every.max(1);
    let (mut gain, mut res_max) = (0.0f64, 0.0f64);
    let mut prev = column_overlaps(&sim);
    let mut calm = 0;
    while sim.step < built.total_steps && calm < 2 {
        sim.run(chunk.min(built.total_steps - sim.step))?;
        let e = sim.energy();
        gain = gain.max(e.mechanical - e0);
        res_max = res_max.max(e.residual.abs());
        let now = column_overlaps(&sim);
        let change = now
            .iter()
            .zip(&prev)
            .zip(&reference)
            .map(|((a, b), r)| (a - b).abs() / r)
            .fold(0.0, f64::max);
        calm = if change < 1e-10 { calm + 1 } else { 0 };
        prev = now;
    }
    let released = e0 - sim.energy().mechanical;
    let worst = prev
        .iter()
        .zip(&reference)
        .enumerate()
        .map(|(k, (d, r))| ((d - r).abs() / r, k))
        .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a });
    Ok(ColumnRun {
        kn,
        dt: sim.config.dt,
        steps: sim.step,
        worst,
        gain,
        released,
        residual: res_max / released,
        bottom_ratio: prev[0] / sim.particles.radius[0],
        kinetic_ratio: packing::kinetic_ratio(&sim, built.g),
        warnings: built.warnings.clone(),
        fingerprint: fingerprint(&sim),
    })
}

fn column_dim<const D: usize>() -> anyhow::Result<Vec<Check>> {
    let name = if D == 2 {
        "column-stiffness-2d"
    } else {
        "column-stiffness-3d"
    };
    let scene = format!("{}", scene_path(name).display());
    let dl = dim_label(D);
    let kns = [1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10];
    let mut rows = Vec::new();
    for kn in kns {
        let (r1, s1) = timed(|| on_threads(1, || column_run::<D>(name, kn)));
        let r1 = r1??;
        let (r2, s2) = timed(|| on_threads(2, || column_run::<D>(name, kn)));
        let r2 = r2??;
        let note = format!(
            "dt = auto = {:.3e} s, {} steps; bottom δ/R = {:.3e}; worst contact {} ({}); final E_kin/(N m g d) = {:.1e}; largest |budget residual| {:.1e} of the released energy {:.3e} J{}",
            r1.dt,
            r1.steps,
            r1.bottom_ratio,
            r1.worst.1,
            if r1.worst.1 == 0 { "the floor".to_string() } else { format!("spheres {} and {} from the bottom", r1.worst.1 - 1, r1.worst.1) },
            r1.kinetic_ratio,
            r1.residual,
            r1.released,
            if r1.warnings.is_empty() { String::new() } else { format!("; build warnings: {}", r1.warnings.join(" / ")) }
        );
        rows.push(Check::at_most(
            format!("2 column k_n = {kn:.0e} Pa ({dl}): overlaps"),
            &scene,
            "worst |δ − δ_Hertz|/δ_Hertz of the 10 contacts ≤ 1e-6 (Hertz balance k_n √R_eff δ^{3/2} = weight above)",
            r1.worst.0,
            1e-6,
            s1,
            note,
        ));
        rows.push(Check::at_most(
            format!("2 column k_n = {kn:.0e} Pa ({dl}): no energy gain"),
            &scene,
            "largest E_mech(t) − E_mech(0), relative to the energy released, ≤ 1e-3",
            r1.gain / r1.released,
            1e-3,
            0.0,
            format!(
                "E_mech = kinetic + gravitational + Hertz elastic; largest gain {:.3e} J",
                r1.gain
            ),
        ));
        rows.push(threads_row(
            name,
            &format!("column {dl} k_n = {kn:.0e} Pa"),
            [r1.fingerprint, r2.fingerprint],
            s2,
        ));
    }
    Ok(rows)
}

/// Case 2: the frictionless 10-sphere column (`column-stiffness-{2d,3d}`) over k_n = 1e4–1e10 Pa
/// in decades with dt = auto, 1 and 2 threads. Cost: ~1.1 s (the same in `--quick`).
pub fn contact_stiffness(_quick: bool) -> Vec<Check> {
    let mut out = guarded("2 column 2D", column_dim::<2>);
    out.extend(guarded("2 column 3D", column_dim::<3>));
    out
}

// ---------------------------------------------------------------------------------------------
// Case 3: high-speed impact

/// What one impact run gave.
#[derive(Clone, Debug)]
pub struct ImpactRun {
    /// Impact speed (m/s).
    pub speed: f64,
    /// Particles.
    pub particles: usize,
    /// dt = auto (s).
    pub dt: f64,
    /// Steps run.
    pub steps: u64,
    /// Largest δ/R over all pair and wall contacts, checked every step.
    pub max_overlap: f64,
    /// Lowest centre height above the floor over the run, in units of the radius.
    pub min_height: f64,
    /// Particles whose centre ever went behind the floor.
    pub behind: usize,
    /// Predicted δ_max/R of the time-step bounds (the larger of pair and wall, at v_ref =
    /// 2 × the speed).
    pub predicted: f64,
    /// Hertz δ_max/R of one of the smallest grains hitting the wall at the speed.
    pub single: f64,
    /// The run's error, if it stopped.
    pub error: Option<String>,
    /// Warnings of the scene build.
    pub warnings: Vec<String>,
    /// Fingerprint of the final state.
    pub fingerprint: u64,
}

/// The text of an impact scene at `speed` (toward the floor) with the duration 3 × the cloud's
/// top height / speed.
fn impact_text<const D: usize>(name: &str, speed: f64) -> anyhow::Result<String> {
    let mut v = vec![0.0; D];
    v[D - 1] = -speed;
    let first = scene_with(name, &[("particles.0.velocity", tvec(&v))])?;
    let b = build::<D>(name, &first)?;
    let p = &b.particles;
    let top = (0..p.len())
        .map(|a| p.x[a][D - 1] + p.radius[a])
        .fold(0.0, f64::max);
    scene_with(
        name,
        &[
            ("particles.0.velocity", tvec(&v)),
            ("run.duration", toml::Value::Float(3.0 * top / speed)),
        ],
    )
}

/// Runs an impact scene at `speed`, step by step.
pub fn impact_run<const D: usize>(name: &str, speed: f64) -> anyhow::Result<ImpactRun> {
    let text = impact_text::<D>(name, speed)?;
    let built = build::<D>(name, &text)?;
    let mut sim = simulation(&built)?;
    let mut below = vec![false; sim.particles.len()];
    let mut min_height = f64::INFINITY;
    let mut error = None;
    while sim.step < built.total_steps {
        if let Err(e) = sim.run(1) {
            error = Some(e.to_string());
            break;
        }
        let p = &sim.particles;
        for a in 0..p.len() {
            let h = p.x[a][D - 1] / p.radius[a];
            min_height = min_height.min(h);
            if h < 0.0 {
                below[p.id[a] as usize] = true;
            }
        }
    }
    Ok(ImpactRun {
        speed,
        particles: sim.particles.len(),
        dt: sim.config.dt,
        steps: sim.step,
        max_overlap: sim.max_overlap_ratio,
        min_height,
        behind: below.iter().filter(|&&b| b).count(),
        predicted: built.bounds.predicted_overlap_ratio(),
        single: {
            let b = &built.bounds;
            let c = &built.config.contact;
            let rho = 3.0 * built.particles.mass[0]
                / (4.0 * std::f64::consts::PI * built.particles.radius[0].powi(3));
            dem_core::timestep::bounds(c.kn, rho, 0.3, b.r_min, speed).delta_wall / b.r_min
        },
        error,
        warnings: built.warnings.clone(),
        fingerprint: fingerprint(&sim),
    })
}

fn impact_dim<const D: usize>() -> anyhow::Result<Vec<Check>> {
    let (stiff, soft) = if D == 2 {
        ("impact-stiff-2d", "impact-soft-2d")
    } else {
        ("impact-stiff-3d", "impact-soft-3d")
    };
    let dl = dim_label(D);
    let speeds: &[f64] = &[10.0, 30.0, 100.0];
    let mut rows = Vec::new();
    let scene = format!("{}", scene_path(stiff).display());
    for &v in speeds {
        let (r1, s1) = timed(|| on_threads(1, || impact_run::<D>(stiff, v)));
        let r1 = r1??;
        let (r2, s2) = timed(|| on_threads(2, || impact_run::<D>(stiff, v)));
        let r2 = r2??;
        let note = format!(
            "{} grains, dt = auto = {:.3e} s, {} steps; lowest centre {:.3} R above the floor; error: {}; Hertz: δ_max/R = {:.4} for one grain on the wall at {v} m/s, {:.4} predicted by the bounds (v_ref = 2 × {v} m/s: a rebounding grain meets an incoming one)",
            r1.particles,
            r1.dt,
            r1.steps,
            r1.min_height,
            r1.error.as_deref().unwrap_or("none"),
            r1.single,
            r1.predicted
        );
        rows.push(Check::holds(
            format!("3 stiff impact {v} m/s ({dl}): no tunnelling"),
            &scene,
            "no centre ever behind the floor, every contact's δ/R < 1 at every step, no error",
            r1.behind == 0 && r1.max_overlap < 1.0 && r1.error.is_none(),
            s1,
            format!(
                "{} centres behind the floor; largest δ/R {:.4}; {note}",
                r1.behind, r1.max_overlap
            ),
        ));
        // Issue 8 asks δ_max/R ≤ 0.05. Hertz itself exceeds that above ~25 m/s for E = 70 GPa
        // (0.093 for one grain on the wall at 100 m/s), so the fixed bound is held where Hertz
        // allows it, and at every speed the overlap is held to Hertz's own prediction at the
        // largest relative speed (2 v: a rebounding grain meets an incoming one) + 5 %: no
        // numerical overshoot of the contact law.
        if r1.predicted <= 0.05 {
            rows.push(Check::at_most(
                format!("3 stiff impact {v} m/s ({dl}): δ_max/R ≤ 0.05"),
                &scene,
                "largest δ/R over all contacts and steps ≤ 0.05 (issue 8; Hertz predicts ≤ 0.05 at 2 v)",
                r1.max_overlap,
                0.05,
                0.0,
                note.clone(),
            ));
        }
        rows.push(Check::at_most(
            format!("3 stiff impact {v} m/s ({dl}): δ_max/R against Hertz"),
            &scene,
            "largest δ/R over all contacts and steps ≤ 1.05 × Hertz's δ_max/R for a pair at 2 v \
             (Johnson 1985 §11.4; issue 8's fixed 0.05 is above what Hertz gives beyond ~25 m/s)",
            r1.max_overlap,
            1.05 * r1.predicted,
            0.0,
            note,
        ));
        rows.push(threads_row(
            stiff,
            &format!("stiff impact {dl} {v} m/s"),
            [r1.fingerprint, r2.fingerprint],
            s2,
        ));
    }
    // Soft grains: a warning exactly when the predicted δ_max/R exceeds 0.5.
    let scene = format!("{}", scene_path(soft).display());
    for &v in speeds {
        let text = impact_text::<D>(soft, v)?;
        let built = build::<D>(soft, &text)?;
        let predicted = built.bounds.predicted_overlap_ratio();
        let warned = built
            .warnings
            .iter()
            .any(|w| w.contains("predicted largest overlap"));
        let expect = predicted > crate::scene::OVERLAP_WARNING;
        let mut note = format!(
            "predicted δ_max/R = {predicted:.3}; warning: {}",
            built
                .warnings
                .iter()
                .find(|w| w.contains("predicted largest overlap"))
                .map_or("none".to_string(), |w| w.clone())
        );
        let mut seconds = 0.0;
        if v == speeds[0] {
            let (r, s) = timed(|| impact_run::<D>(soft, v));
            let r = r?;
            seconds = s;
            write!(
                note,
                "; run at {v} m/s: {} grains, dt = {:.3e} s, {} steps, measured δ_max/R = {:.3}, {} centres behind the floor, error: {}",
                r.particles,
                r.dt,
                r.steps,
                r.max_overlap,
                r.behind,
                r.error.as_deref().unwrap_or("none")
            )?;
        }
        rows.push(Check::holds(
            format!("3 soft impact {v} m/s ({dl}): overlap warning"),
            &scene,
            format!(
                "the scene build warns iff the predicted δ_max/R > 0.5 (here {})",
                if expect { "expected" } else { "not expected" }
            ),
            warned == expect,
            seconds,
            note,
        ));
    }
    Ok(rows)
}

/// Case 3: a cloud on a floor: stiff glass beads (`impact-stiff-{2d,3d}`) and the paper's soft
/// grains (`impact-soft-{2d,3d}`), at 10, 30 and 100 m/s. Cost: ~2 s; `--quick` runs the same
/// (the flag is taken for a uniform case signature).
pub fn high_speed_impact(_quick: bool) -> Vec<Check> {
    let mut out = guarded("3 impact 2D", impact_dim::<2>);
    out.extend(guarded("3 impact 3D", impact_dim::<3>));
    out
}

// ---------------------------------------------------------------------------------------------
// Case 4: cohesion + damping at large overlap

/// What one run of the #4180 set-up gave.
#[derive(Clone, Debug)]
pub struct CohesionRun {
    /// `limit_damping` on.
    pub limit_damping: bool,
    /// Steps run.
    pub steps: u64,
    /// Largest δ/R of the pair.
    pub max_overlap: f64,
    /// Smallest (F_n + F_coh) over the contact steps, relative to the largest |F_n|: the
    /// normal force without the cohesion (elastic + damping, after the limit); < 0 is an
    /// attraction beyond the cohesion.
    pub min_excess: f64,
    /// Largest cohesion force (N).
    pub max_cohesion: f64,
    /// Largest |F_n| (N).
    pub max_force: f64,
    /// Separation speed / approach speed at the end (0 when stuck).
    pub restitution: f64,
    /// Whether every state was finite (no error).
    pub finite: bool,
    /// The run's error, if it stopped.
    pub error: Option<String>,
    /// Fingerprint of the final state.
    pub fingerprint: u64,
}

/// Runs a cohesion-damping scene (two spheres) step by step, reading the pair's normal force
/// from the force on the first sphere (no gravity, no walls, head-on: it is the pair force).
pub fn cohesion_run<const D: usize>(
    name: &str,
    limit_damping: bool,
) -> anyhow::Result<CohesionRun> {
    let text = scene_with(
        name,
        &[(
            "material.limit_damping",
            toml::Value::Boolean(limit_damping),
        )],
    )?;
    let built = build::<D>(name, &text)?;
    let c = built
        .config
        .cohesion
        .map(|c| c.energy_density)
        .context("the scene has no cohesion")?;
    if built.particles.len() != 2 || built.config.gravity.is_some() || !built.walls.is_empty() {
        bail!("the #4180 set-up needs exactly two spheres, no gravity and no walls");
    }
    let mut sim = simulation(&built)?;
    let v0 = (built.particles.v[0] - built.particles.v[1]).norm();
    let (mut min_excess, mut max_f, mut max_c, mut max_ov) =
        (f64::INFINITY, 0.0f64, 0.0f64, 0.0f64);
    let mut error = None;
    while sim.step < built.total_steps {
        if let Err(e) = sim.run(1) {
            error = Some(e.to_string());
            break;
        }
        let p = &sim.particles;
        let idx = p.index_of();
        let (a, b) = (idx[0] as usize, idx[1] as usize);
        let del = p.x[a] - p.x[b];
        let r = del.norm();
        let (ra, rb) = (p.radius[a], p.radius[b]);
        if r < ra + rb {
            let n = del / r;
            let f_n = p.f[a].dot(&n);
            let f_coh = c * dem_core::effects::sjkr_cohesion::pair_area(r, ra, rb);
            max_f = max_f.max(f_n.abs());
            max_c = max_c.max(f_coh);
            max_ov = max_ov.max((ra + rb - r) / ra.min(rb));
            min_excess = min_excess.min(f_n + f_coh);
        }
    }
    let p = &sim.particles;
    let idx = p.index_of();
    let (a, b) = (idx[0] as usize, idx[1] as usize);
    let n = (p.x[b] - p.x[a]).normalize();
    let v_sep = (p.v[b] - p.v[a]).dot(&n);
    let finite = error.is_none();
    Ok(CohesionRun {
        limit_damping,
        steps: sim.step,
        max_overlap: max_ov,
        min_excess: min_excess / max_f,
        max_cohesion: max_c,
        max_force: max_f,
        restitution: v_sep.max(0.0) / v0,
        finite,
        error,
        fingerprint: fingerprint(&sim),
    })
}

fn cohesion_dim<const D: usize>() -> anyhow::Result<Vec<Check>> {
    let name = if D == 2 {
        "cohesion-damping-2d"
    } else {
        "cohesion-damping-3d"
    };
    let scene = format!("{}", scene_path(name).display());
    let dl = dim_label(D);
    let mut rows = Vec::new();
    let (r1, s1) = timed(|| on_threads(1, || cohesion_run::<D>(name, true)));
    let r1 = r1??;
    let (r2, s2) = timed(|| on_threads(2, || cohesion_run::<D>(name, true)));
    let r2 = r2??;
    let (u, su) = timed(|| cohesion_run::<D>(name, false));
    let u = u?;
    let describe = |r: &CohesionRun| {
        format!(
            "limit_damping = {}: {} steps, largest δ/R {:.3}, largest |F_n| {:.3e} N, largest cohesion {:.3e} N, min (F_n + F_coh)/max|F_n| = {:.3e}, restitution {:.3}, error: {}",
            r.limit_damping,
            r.steps,
            r.max_overlap,
            r.max_force,
            r.max_cohesion,
            r.min_excess,
            r.restitution,
            r.error.as_deref().unwrap_or("none")
        )
    };
    rows.push(Check::holds(
        format!("4 cohesion + damping, limit_damping ({dl}): no NaN"),
        &scene,
        "every state finite (no non-finite check fails) over the whole collision",
        r1.finite,
        s1,
        describe(&r1),
    ));
    rows.push(Check::new(
        format!("4 cohesion + damping, limit_damping ({dl}): no attraction beyond the cohesion"),
        &scene,
        "min over the contact of (F_n + F_coh) / max|F_n| ≥ −1e-12 (F_n from the force on the sphere, F_coh = c A(r) from SJKR)",
        r1.min_excess,
        -1e-12,
        r1.min_excess.is_finite() && r1.min_excess >= -1e-12,
        0.0,
        "the normal force before cohesion is elastic + damping clipped at 0 (LAMMPS limit_damping); the round-off bound is 1e-12 of the peak force",
    ));
    rows.push(Check::new(
        format!("4 cohesion + damping, no limit_damping ({dl}): the attraction shows"),
        &scene,
        "without limit_damping (LAMMPS default) the damping pulls: min (F_n + F_coh)/max|F_n| < −1e-6 — the check above can fail",
        u.min_excess,
        -1e-6,
        u.min_excess < -1e-6 && u.finite,
        su,
        describe(&u),
    ));
    rows.push(threads_row(
        name,
        &format!("cohesion + damping {dl}"),
        [r1.fingerprint, r2.fingerprint],
        s2,
    ));
    Ok(rows)
}

/// Case 4: the LAMMPS #4180 set-up (`cohesion-damping-{2d,3d}`) with and without
/// `limit_damping`, and the LAMMPS golden fixtures without it (`parity3d`) and with it
/// (`parity3d_limit`). Cost: ~0.05 s.
pub fn cohesion_damping(_quick: bool) -> Vec<Check> {
    let mut out = guarded("4 cohesion 2D", cohesion_dim::<2>);
    out.extend(guarded("4 cohesion 3D", cohesion_dim::<3>));
    for case in ["parity3d", "parity3d_limit"] {
        out.extend(guarded(&format!("4 LAMMPS parity {case}"), || {
            let (r, s) = timed(|| crate::parity::run_case(case));
            let r = r?;
            Ok(vec![Check::at_most(
                format!("4 LAMMPS parity {case}"),
                format!("data/fixtures/lammps/in.{case}"),
                "worst relative error against LAMMPS (x, v, ω, F, τ, histories at steps 0/1/10/100) ≤ 1e-10",
                r.worst,
                crate::parity::TOL,
                s,
                format!(
                    "{} particles; contact sets {}; {}",
                    r.particles,
                    if r.contact_sets_match { "identical" } else { "differ" },
                    if case == "parity3d" {
                        "LAMMPS gran/hertz/history without limit_damping"
                    } else {
                        "pair_style ... limit_damping, γ_n 50 × larger"
                    }
                ),
            )])
        }));
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Case 5: a pile at rest

/// Creep bound of case 5: largest displacement of any grain over the hold, in mean diameters.
pub const CREEP_BOUND: f64 = 1e-3;

/// The hold of case 5 in `--quick` (steps); the full suite holds 10⁶.
pub const QUICK_HOLD: u64 = 100_000;

/// What one hold of a settled pile gave.
#[derive(Clone, Debug)]
pub struct PileRun {
    /// Particles.
    pub particles: usize,
    /// dt (s).
    pub dt: f64,
    /// Steps held after settling.
    pub steps: u64,
    /// Largest displacement of a grain over the hold / mean diameter.
    pub creep: f64,
    /// Largest E_kin,trans/(N m g d) at the checks of the hold.
    pub max_kinetic_ratio: f64,
    /// Rotational kinetic energy at the end (J), not part of the at-rest measure (SPEC §2).
    pub rotational: f64,
    /// Largest δ/R at the end.
    pub max_overlap: f64,
    /// Fingerprint of the final state.
    pub fingerprint: u64,
}

/// Settles a pile scene, then holds it `hold` steps.
pub fn pile_run<const D: usize>(name: &str, hold: u64) -> anyhow::Result<PileRun> {
    let built = build::<D>(name, scene_text(name)?)?;
    let mut sim = simulation(&built)?;
    let n = sim.particles.len();
    let d_mean = 2.0 * sim.particles.radius.iter().sum::<f64>() / n as f64;
    let start: Vec<Vect<D>> = {
        let p = &sim.particles;
        let mut x = vec![Vect::<D>::zeros(); n];
        for a in 0..n {
            x[p.id[a] as usize] = p.x[a];
        }
        x
    };
    let chunk = sim.config.check_every.max(1);
    let (mut creep, mut max_kr) = (0.0f64, 0.0f64);
    let mut done = 0;
    while done < hold {
        let k = chunk.min(hold - done);
        sim.run(k)?;
        done += k;
        max_kr = max_kr.max(packing::kinetic_ratio(&sim, built.g));
        let p = &sim.particles;
        for a in 0..n {
            creep = creep.max((p.x[a] - start[p.id[a] as usize]).norm() / d_mean);
        }
    }
    Ok(PileRun {
        particles: n,
        dt: sim.config.dt,
        steps: done,
        creep,
        max_kinetic_ratio: max_kr,
        rotational: sim.energy().kinetic_rotational,
        max_overlap: sim.overlap_stats().0,
        fingerprint: fingerprint(&sim),
    })
}

fn pile_dim<const D: usize>(quick: bool) -> anyhow::Result<Vec<Check>> {
    let name = if D == 2 {
        "pile-rest-2d"
    } else {
        "pile-rest-3d"
    };
    let scene = format!("{}", scene_path(name).display());
    let dl = dim_label(D);
    let hold: u64 = if quick { QUICK_HOLD } else { 1_000_000 };
    let (r1, s1) = timed(|| on_threads(1, || pile_run::<D>(name, hold)));
    let r1 = r1??;
    let (r2, s2) = timed(|| on_threads(2, || pile_run::<D>(name, hold)));
    let r2 = r2??;
    let note = format!(
        "{} grains settled (settling-only drag, then at rest by SPEC §2), held {} steps of dt = auto = {:.3e} s ({:.2} s) with restitution damping e = 0.5 only; rotational energy left {:.2e} J; largest δ/R {:.4}",
        r1.particles,
        r1.steps,
        r1.dt,
        r1.steps as f64 * r1.dt,
        r1.rotational,
        r1.max_overlap
    );
    Ok(vec![
        Check::at_most(
            format!("5 pile at rest, {hold} steps ({dl}): creep"),
            &scene,
            format!("largest displacement of any grain over the hold ≤ {CREEP_BOUND:e} d (mean diameter)"),
            r1.creep,
            CREEP_BOUND,
            s1,
            note.clone(),
        ),
        Check::at_most(
            format!("5 pile at rest, {hold} steps ({dl}): kinetic energy"),
            &scene,
            "largest E_kin,trans/(N m g d) at the checks (every 1000 steps) ≤ 1e-6 (SPEC §2 at-rest threshold)",
            r1.max_kinetic_ratio,
            1e-6,
            0.0,
            note,
        ),
        threads_row(
            name,
            &format!("pile {dl} held {hold} steps"),
            [r1.fingerprint, r2.fingerprint],
            s2,
        ),
    ])
}

/// Case 5: `pile-rest-{2d,3d}` settled and held 10⁶ steps (quick: [`QUICK_HOLD`] = 10⁵), 1 and 2
/// threads. Cost: ~140 s (quick: ~14 s), most of it the hold.
pub fn pile_at_rest(quick: bool) -> Vec<Check> {
    let mut out = guarded("5 pile 2D", || pile_dim::<2>(quick));
    out.extend(guarded("5 pile 3D", || pile_dim::<3>(quick)));
    out
}

// ---------------------------------------------------------------------------------------------
// Case 6: CIP at its hardest contrasts

/// What one run of the hard CIP scene gave.
#[derive(Clone, Debug)]
pub struct CipHardRun {
    /// Grid cells.
    pub grid: [usize; 2],
    /// Steps.
    pub steps: u64,
    /// Simulated time (s).
    pub time: f64,
    /// The run's error (a solve that did not converge, a non-finite field), if it stopped.
    pub error: Option<String>,
    /// Largest pressure PCG iteration count of a step, and the cap.
    pub pressure_iterations: (usize, usize),
    /// Largest final relative pressure residual of a step, and the tolerance.
    pub pressure_residual: (f64, f64),
    /// Largest viscous PCG iteration count of a step.
    pub viscous_iterations: usize,
    /// Largest |mass error|.
    pub mass_error: f64,
    /// Largest (KE(t) − ΔPE(t)) / largest ΔPE: > 0 is kinetic energy beyond the potential
    /// energy released.
    pub energy_excess: f64,
    /// Largest ΔPE (J/m).
    pub released: f64,
    /// Largest kinetic energy (J/m).
    pub max_kinetic: f64,
    /// Largest face speed (m/s).
    pub max_speed: f64,
    /// Smallest and largest cell φ over the run (CIP-CSL2 conserves Σφ, not 0 ≤ φ ≤ 1).
    pub phi_range: (f64, f64),
    /// Time of the largest KE(t) − ΔPE(t) (s).
    pub excess_at: f64,
    /// Fingerprint of φ, u, v, p.
    pub fingerprint: u64,
}

/// Potential energy Σ ρ(φ) g y dx² of both phases (J per m of depth), y the cell centre.
fn cip_potential(cip: &cip_reference::Cip) -> f64 {
    let g = cip.grid();
    let c = cip.config();
    let gy = -c.gravity[1];
    let phi = cip.phi();
    let mut e = 0.0;
    for j in 0..g.ny {
        let y = (j as f64 + 0.5) * g.dx;
        for i in 0..g.nx {
            let f = phi[g.c(i, j)].clamp(0.0, 1.0);
            e += (f * c.rho_material + (1.0 - f) * c.rho_air) * gy * y;
        }
    }
    e * g.dx * g.dx
}

fn cip_fingerprint(cip: &cip_reference::Cip) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for a in [cip.phi(), cip.u(), cip.v(), cip.pressure()] {
        for &x in a {
            for b in x.to_bits().to_le_bytes() {
                h ^= b as u64;
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        }
    }
    h
}

/// Runs `cip-hard` (or another CIP scene text) to `duration`, step by step.
pub fn cip_hard_run(text: &str, duration: f64) -> anyhow::Result<CipHardRun> {
    let path = scene_path("cip-hard");
    let scene = CipScene::parse(text, &path)?;
    let built = scene.build(text, &path)?;
    let mut cip = cip_reference::Cip::with_rectangles(built.config.clone(), &built.rects)?;
    let pe0 = cip_potential(&cip);
    let mut r = CipHardRun {
        grid: [cip.grid().nx, cip.grid().ny],
        steps: 0,
        time: 0.0,
        error: None,
        pressure_iterations: (0, built.config.max_iter),
        pressure_residual: (0.0, built.config.pressure_tol),
        viscous_iterations: 0,
        mass_error: 0.0,
        energy_excess: f64::NEG_INFINITY,
        released: 0.0,
        max_kinetic: 0.0,
        max_speed: 0.0,
        phi_range: (f64::INFINITY, f64::NEG_INFINITY),
        excess_at: 0.0,
        fingerprint: 0,
    };
    let mut excess = f64::NEG_INFINITY;
    while cip.time() < duration {
        let info = match cip.step() {
            Ok(i) => i,
            Err(e) => {
                r.error = Some(e.to_string());
                break;
            }
        };
        r.pressure_iterations.0 = r.pressure_iterations.0.max(info.pressure_iterations);
        r.pressure_residual.0 = r.pressure_residual.0.max(info.pressure_residual);
        r.viscous_iterations = r.viscous_iterations.max(info.viscous_iterations);
        r.mass_error = r.mass_error.max(info.mass_error.abs());
        r.max_speed = r.max_speed.max(info.max_speed);
        let ke = cip.kinetic_energy();
        let released = pe0 - cip_potential(&cip);
        r.released = r.released.max(released);
        r.max_kinetic = r.max_kinetic.max(ke);
        if ke - released > excess {
            excess = ke - released;
            r.excess_at = cip.time();
        }
        for &f in cip.phi() {
            r.phi_range.0 = r.phi_range.0.min(f);
            r.phi_range.1 = r.phi_range.1.max(f);
        }
    }
    r.steps = cip.steps();
    r.time = cip.time();
    r.energy_excess = excess / r.released;
    r.fingerprint = cip_fingerprint(&cip);
    Ok(r)
}

/// Case 6: `cip-hard` to its 1 s, on 1 and 2 threads. Cost: ~12 s (the same in `--quick`).
pub fn cip_hard(_quick: bool) -> Vec<Check> {
    guarded("6 CIP", || {
        let name = "cip-hard";
        let scene = format!("{}", scene_path(name).display());
        let text = scene_text(name)?;
        let duration = CipScene::parse(text, &scene_path(name))?.run.duration.si();
        let (r1, s1) = timed(|| on_threads(1, || cip_hard_run(text, duration)));
        let r1 = r1??;
        let (r2, s2) = timed(|| on_threads(2, || cip_hard_run(text, duration)));
        let r2 = r2??;
        let note = format!(
            "{}×{} cells of 5 cm, {} steps to t = {:.3} s; error: {}; largest pressure iterations {} (cap {}), viscous {}; largest speed {:.2} m/s; largest KE {:.3e} J/m, largest ΔPE {:.3e} J/m, largest KE − ΔPE at t = {:.3} s; φ over the run in [{:.3e}, {:.3e}] (Σφ is conserved; the bound-limited CSL2 profile keeps φ near [0, 1] up to the split compression)",
            r1.grid[0],
            r1.grid[1],
            r1.steps,
            r1.time,
            r1.error.as_deref().unwrap_or("none"),
            r1.pressure_iterations.0,
            r1.pressure_iterations.1,
            r1.viscous_iterations,
            r1.max_speed,
            r1.max_kinetic,
            r1.released,
            r1.excess_at,
            r1.phi_range.0,
            r1.phi_range.1
        );
        Ok(vec![
            Check::new(
                "6 CIP hard: pressure solve converges every step",
                &scene,
                "no NotConverged/NonFinite error to the end; every step's relative pressure residual ≤ pressure_tol (value: the largest residual, bound: the tolerance)",
                r1.pressure_residual.0,
                r1.pressure_residual.1,
                r1.error.is_none() && r1.pressure_residual.0 <= r1.pressure_residual.1 && r1.pressure_iterations.0 < r1.pressure_iterations.1,
                s1,
                note.clone(),
            ),
            Check::at_most(
                "6 CIP hard: mass error",
                &scene,
                "largest |mass error| (Σφ − Σφ₀)/Σφ₀ over all steps ≤ 1e-6 (CIP-CSL2 is conservative)",
                r1.mass_error,
                1e-6,
                0.0,
                note.clone(),
            ),
            Check::at_most(
                "6 CIP hard: kinetic energy bounded",
                &scene,
                "largest (KE(t) − ΔPE(t)) / largest ΔPE ≤ 0.01: no kinetic energy beyond the potential energy released (both phases, every step)",
                r1.energy_excess,
                0.01,
                0.0,
                note,
            ),
            Check::holds(
                "7 threads: CIP hard",
                &scene,
                "1 and 2 threads give bit-identical φ, u, v, p (FNV-1a)",
                r1.fingerprint == r2.fingerprint,
                s2,
                format!("fingerprints {:016x} / {:016x}", r1.fingerprint, r2.fingerprint),
            ),
        ])
    })
}

// ---------------------------------------------------------------------------------------------
// Report

/// Writes the Markdown report: header (version, machine, size), summary, the table, notes.
pub fn write_report(checks: &[Check], quick: bool, path: &Path) -> anyhow::Result<()> {
    let passed = checks.iter().filter(|r| r.passed).count();
    let total_s: f64 = checks.iter().map(|r| r.seconds).sum();
    let mut s = String::new();
    writeln!(s, "# geoflow stability suite (`harness stability`)\n")?;
    writeln!(s, "- version: {}", crate::run::version())?;
    writeln!(s, "- machine: {}", crate::run::machine())?;
    writeln!(
        s,
        "- size: {}",
        if quick {
            "quick (`--quick`, what `cargo test --test stability` runs)"
        } else {
            "full"
        }
    )?;
    writeln!(
        s,
        "- result: {passed} of {} checks passed; simulation wall time {total_s:.1} s\n",
        checks.len()
    )?;
    writeln!(
        s,
        "Each row is one criterion of issue 8 on one scene of `data/stability/`; the cases and \
         their costs are documented in `harness/src/stability.rs`. Generated: never edit by hand.\n"
    )?;
    writeln!(
        s,
        "| # | case | scene | criterion | measured | bound | pass | time (s) |"
    )?;
    writeln!(s, "|---|---|---|---|---|---|---|---|")?;
    for (k, r) in checks.iter().enumerate() {
        writeln!(
            s,
            "| {} | {} | {} | {} | {:.4e} | {:.4e} | {} | {:.2} |",
            k + 1,
            cell(&r.case),
            cell(&r.scene),
            cell(&r.criterion),
            r.measured,
            r.limit,
            if r.passed { "pass" } else { "**FAIL**" },
            r.seconds
        )?;
    }
    writeln!(s, "\n## Notes\n")?;
    for (k, r) in checks.iter().enumerate() {
        if !r.note.is_empty() {
            writeln!(s, "{}. **{}**: {}", k + 1, r.case, r.note)?;
        }
    }
    crate::run::write_text(path, &s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_scene_parses() {
        for (name, text) in SCENES {
            let path = scene_path(name);
            if crate::cip_run::is_cip_scene(text) {
                CipScene::parse(text, &path).unwrap();
            } else {
                Scene::parse(text, &path).unwrap();
            }
        }
    }

    #[test]
    fn overrides_reach_nested_keys() {
        let t = scene_with(
            "dt-limit-3d",
            &[
                ("run.dt", toml::Value::Float(1e-5)),
                ("particles.0.velocity", tvec(&[0.0, 0.0, -1.0])),
            ],
        )
        .unwrap();
        let s = Scene::parse(&t, Path::new("x")).unwrap();
        assert!(matches!(
            s.run.dt.get_ref(),
            crate::scene::DtSpec::Value(v) if *v == 1e-5
        ));
        assert!(s.particles.get_ref()[0].get_ref().velocity.is_some());
    }
}
