//! `harness fig3 --peers`: the Figure 3 DEM block run by LAMMPS from geoflow's settled packing,
//! measured by the same profile code, beside geoflow and the CIP (issue 10).
//!
//! LAMMPS 2021 has no SJKR cohesion (its `pair granular` JKR takes a surface energy, not an
//! energy density), so the LAMMPS run is the Figure 3 scene **without cohesion**, and the geoflow
//! run it is compared with is the same scene without cohesion too: the code comparison is like
//! for like; both are then also scored against the report's CIP run (with cohesion, τ_y = 800
//! Pa), which measures what leaving cohesion out does to the DEM/CIP scores. Stokes drag maps to
//! `fix viscous` with the radii binned into types (`peers/lammps.rs`; the note gives the largest
//! coefficient error). Both start from the settled packing with contact histories at zero and
//! the gate removed at t = 0. The pair of runs is cached in `.cache/packings/peers/` by the
//! geoflow run scene, the LAMMPS input, its version and [`dem_core::PHYSICS_REVISION`].

use crate::cache;
use crate::fig3::{
    dem_scenes, particles_profile, root, sample_at, sample_times, Benchmark, CipRun, DemParams,
    Sample, SAMPLE_EVERY,
};
use crate::metrics::{scores, Profile, Scores};
use crate::peers::{self, lammps, DemCase, Peer};
use crate::run::prepare;
use crate::scene::Scene;
use anyhow::Context;
use dem_core::Simulation;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// One code's run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CodeRun {
    /// "geoflow" or "LAMMPS".
    pub code: String,
    /// Version.
    pub version: String,
    /// Threads or processes.
    pub workers: usize,
    /// Particles.
    pub particles: usize,
    /// Steps.
    pub steps: u64,
    /// Wall seconds of the time-step loop.
    pub wall_seconds: f64,
    /// Initial profile.
    pub profile0: Profile,
    /// Samples at the fig3 sample times.
    pub samples: Vec<Sample>,
}

impl CodeRun {
    /// Particle-steps per second.
    pub fn rate(&self) -> f64 {
        self.particles as f64 * self.steps as f64 / self.wall_seconds.max(1e-12)
    }

    /// Scores of this run (A) against `other` (B) at `t`.
    pub fn scores_against(
        &self,
        b: &Profile,
        b0: &Profile,
        t: f64,
        h_f: f64,
    ) -> anyhow::Result<Scores> {
        let a = sample_at(&self.samples, t)?;
        Ok(scores(&a.profile, b, &self.profile0, b0, h_f))
    }
}

/// The LAMMPS comparison.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Fig3Pair {
    /// geoflow, the scene without cohesion, histories cleared.
    pub geoflow: CodeRun,
    /// LAMMPS on the same state.
    pub lammps: CodeRun,
    /// Translation notes.
    pub notes: Vec<String>,
}

/// Runs (`compute`) or loads the LAMMPS comparison of one size; `Ok(None)` when it is neither
/// cached nor computed.
///
/// # Errors
///
/// geoflow's preparation, LAMMPS missing (when computing) or failing.
pub fn run(
    b: &Benchmark,
    size: &str,
    until: f64,
    dp: &DemParams,
    out_dir: &Path,
    progress: bool,
    compute: bool,
) -> anyhow::Result<Option<Fig3Pair>> {
    let p = DemParams {
        cohesion: 0.0,
        ..*dp
    };
    let sc = dem_scenes(b, size, until, &p)?;
    let path = root().join(&b.dem_scene);
    let prep_scene = Scene::parse(&sc.prep, &path)?;
    let (settled, _, _) = prepare::<2>(&prep_scene, &sc.prep, &path, progress)?;
    let run_scene = Scene::parse(&sc.run, &path)?;
    let built = run_scene.build::<2>(&sc.run, &path)?;
    let sim = Simulation::new(built.config.clone(), settled.particles, built.walls.clone())?;
    let n = sim.particles.len();
    let d_mean = 2.0 * sim.particles.radius.iter().sum::<f64>() / n.max(1) as f64;
    let r_max = sim.particles.max_radius();
    let dt = sim.config.dt;
    let dom = &run_scene.domain;
    let lo = dom.lo.get_ref();
    let hi = dom.hi.get_ref();
    let case = DemCase {
        name: format!("fig3-{size}"),
        sim: &sim,
        lo: [lo[0].0, lo[1].0, -2.0 * r_max],
        hi: [hi[0].0, hi[1].0, 2.0 * r_max],
        duration: until,
        dump_every: ((SAMPLE_EVERY / dt).round() as u64).max(1),
    };
    let tr = lammps::translate(&case)?;
    let info = peers::find(Peer::Lammps);
    let version = info.package_version.clone().unwrap_or_default();
    let file = cache::path_for(
        &cache::cache_dir().join("peers"),
        &case.name,
        &(dem_core::PHYSICS_REVISION, &sc.run, &tr.input, &version),
    )?;
    if let Some(p) = cache::load::<Fig3Pair>(&file) {
        return Ok(Some(p));
    }
    if !compute {
        return Ok(None);
    }
    if !info.available() {
        anyhow::bail!(peers::missing(Peer::Lammps));
    }
    let workers = rayon::current_num_threads();
    let dir = out_dir.join(&case.name);
    eprintln!(
        "peers: LAMMPS on Figure 3 `{size}` ({n} discs, {} steps), then geoflow",
        tr.steps
    );
    let lr = lammps::run(&dir, &case.name, &tr, n, workers)?;
    let frames = lammps::frames(&lr, &tr, dt)?;
    let times = sample_times(b, until);
    let mut lsamples = Vec::new();
    let mut lprofile0 = None;
    for f in &frames {
        let x: Vec<[f64; 2]> = f.x.iter().map(|v| [v[0], v[1]]).collect();
        let (profile, strays) = particles_profile(&x, &f.radius, d_mean, b.column);
        let t = f.time.unwrap_or(0.0);
        if t.abs() < 1e-12 {
            lprofile0 = Some(profile.clone());
        }
        if let Some(&st) = times.iter().find(|&&s| (s - t).abs() < 1e-9) {
            lsamples.push(Sample {
                time: st,
                profile,
                stray: strays as f64,
                kinetic: f64::NAN,
            });
        }
    }
    let _ = std::fs::remove_file(dir.join(&tr.dump));
    let lammps_run = CodeRun {
        code: "LAMMPS".into(),
        version: lr.version.clone(),
        workers: lr.procs,
        particles: n,
        steps: lr.steps,
        wall_seconds: lr.loop_seconds.unwrap_or(lr.wall_seconds),
        profile0: lprofile0.context("the LAMMPS dump has no frame at t = 0")?,
        samples: lsamples,
    };
    // geoflow from the same state.
    let mut g = sim;
    g.setup();
    let x0: Vec<[f64; 2]> = g.particles.x.iter().map(|v| [v[0], v[1]]).collect();
    let (gprofile0, _) = particles_profile(&x0, &g.particles.radius, d_mean, b.column);
    let mut gsamples = Vec::new();
    let start = Instant::now();
    let mut steps = 0;
    for t in times {
        let k = ((t - g.time) / dt).round().max(0.0) as u64;
        g.run(k)
            .context("geoflow run of the fig3 peer comparison")?;
        steps += k;
        let x: Vec<[f64; 2]> = g.particles.x.iter().map(|v| [v[0], v[1]]).collect();
        let (profile, strays) = particles_profile(&x, &g.particles.radius, d_mean, b.column);
        gsamples.push(Sample {
            time: t,
            profile,
            stray: strays as f64,
            kinetic: f64::NAN,
        });
    }
    let geo = CodeRun {
        code: "geoflow".into(),
        version: crate::run::version()
            .trim_start_matches("geoflow ")
            .to_string(),
        workers,
        particles: n,
        steps,
        wall_seconds: start.elapsed().as_secs_f64(),
        profile0: gprofile0,
        samples: gsamples,
    };
    let pair = Fig3Pair {
        geoflow: geo,
        lammps: lammps_run,
        notes: tr.notes,
    };
    cache::store(&file, &pair)?;
    Ok(Some(pair))
}

fn front(s: &Scores, a: bool) -> String {
    let f = if a { s.front_a } else { s.front_b };
    f.map_or("–".into(), |v| format!("{v:.2}"))
}

/// The report section (`missing`: why there is no comparison, when there is none).
pub fn markdown(
    pair: Option<&Fig3Pair>,
    missing: Option<&str>,
    cip: &CipRun,
    times: &[f64],
    h_f: f64,
) -> anyhow::Result<String> {
    let mut m = String::new();
    writeln!(m, "## Peers: LAMMPS on the same packing\n")?;
    let Some(p) = pair else {
        writeln!(
            m,
            "{}\n",
            missing.unwrap_or(
                "No LAMMPS comparison in the cache for this size: `harness fig3 --peers` runs it."
            )
        )?;
        return Ok(m);
    };
    writeln!(m, "LAMMPS `gran/hertz/history` and geoflow run the Figure 3 scene **without cohesion** (LAMMPS 2021 has no \
        SJKR) from the same settled packing, contact histories at zero, gate removed at t = 0, same dt, skin, drag and \
        duration; both profiles are computed by the same code from the particles. Columns: geoflow against LAMMPS \
        (a code comparison), then each against the CIP run above (with cohesion).\n")?;
    for n in &p.notes {
        writeln!(m, "- {n}")?;
    }
    writeln!(m)?;
    writeln!(m, "| t (s) | geoflow front (m) | LAMMPS front (m) | geoflow vs LAMMPS: front advance error, IoU | LAMMPS vs CIP: front error, IoU | geoflow (c = 0) vs CIP: front error, IoU |")?;
    writeln!(m, "|---|---|---|---|---|---|")?;
    for &t in times {
        let l = sample_at(&p.lammps.samples, t)?;
        let gl = p
            .geoflow
            .scores_against(&l.profile, &p.lammps.profile0, t, h_f)?;
        let c = sample_at(&cip.samples, t)?;
        let lc = p.lammps.scores_against(&c.profile, &cip.profile0, t, h_f)?;
        let gc = p
            .geoflow
            .scores_against(&c.profile, &cip.profile0, t, h_f)?;
        writeln!(
            m,
            "| {t:.2} | {} | {} | {:.1} %, {:.3} | {:.1} %, {:.3} | {:.1} %, {:.3} |",
            front(&gl, true),
            front(&gl, false),
            100.0 * gl.front_advance_error,
            gl.iou_changed,
            100.0 * lc.front_advance_error,
            lc.iou_changed,
            100.0 * gc.front_advance_error,
            gc.iou_changed
        )?;
    }
    writeln!(m, "\n| code | workers | particles | steps | loop wall (s) | particle-steps/s |\n|---|---|---|---|---|---|")?;
    for r in [&p.geoflow, &p.lammps] {
        writeln!(
            m,
            "| {} {} | {} | {} | {} | {:.1} | {:.3e} |",
            r.code,
            r.version,
            r.workers,
            r.particles,
            r.steps,
            r.wall_seconds,
            r.rate()
        )?;
    }
    writeln!(m)?;
    Ok(m)
}
