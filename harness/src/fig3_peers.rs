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
//!
//! The continuum side: [`run_openfoam`] writes the report's CIP scene as an OpenFOAM `interFoam`
//! case (`peers/openfoam.rs`), runs it serially and reads its α fields into the same grid-profile
//! code as the CIP's φ; [`foam_markdown`] scores interFoam against the CIP with the SPEC §4
//! scores, and gives both solvers' cell-steps per second and wall time per simulated second
//! (they take different time steps). Cached by the written case files and the version.

use crate::cache;
use crate::fig3::{
    dem_scenes, particles_profile, root, run_dem, sample_at, sample_times, Benchmark, CipRun,
    DemParams, Sample, SAMPLE_EVERY,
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

/// Runs (`compute`) or loads the LAMMPS comparison of one size (`fresh`: not from the cache);
/// `Ok(None)` when it is neither cached nor computed.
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
    fresh: bool,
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
    if let Some(p) = cache::load::<Fig3Pair>(&file).filter(|_| !fresh) {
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
    let lr = peers::run_translation(Peer::Lammps, &dir, &case.name, &tr, n, workers)?;
    let frames = peers::read_dump(&dir.join(&tr.dump), dt)?;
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
    // geoflow from the same state: the same run as the report's, histories cleared.
    let geo = run_dem(b, size, until, &p, false, true, false, &[], &mut |_| Ok(()))?;
    let geo = CodeRun {
        code: "geoflow".into(),
        version: crate::run::version()
            .trim_start_matches("geoflow ")
            .to_string(),
        workers,
        particles: geo.particles,
        steps: (until / geo.dt).round() as u64,
        wall_seconds: geo.wall.0,
        profile0: geo.profile0,
        samples: geo.samples,
    };
    let pair = Fig3Pair {
        geoflow: geo,
        lammps: lammps_run,
        notes: tr.notes,
    };
    cache::store(&file, &pair)?;
    Ok(Some(pair))
}

/// A section without results: why (`missing`), or that the cache has none for this size.
fn absent(mut m: String, missing: Option<&str>, what: &str) -> String {
    match missing {
        Some(why) => m.push_str(why),
        None => {
            let _ = write!(
                m,
                "{what} in the cache for this size: `harness fig3 --peers` runs it."
            );
        }
    }
    m.push_str("\n\n");
    m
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
    let mut m = String::from("## Peers: LAMMPS on the same packing\n\n");
    let Some(p) = pair else {
        return Ok(absent(m, missing, "No LAMMPS comparison"));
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

/// The OpenFOAM `interFoam` run of the report's CIP scene.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FoamResult {
    /// The run.
    pub run: crate::peers::openfoam::FoamRun,
    /// Cells in x and y.
    pub grid: [usize; 2],
    /// Cell size (m).
    pub dx: f64,
    /// Initial profile.
    pub profile0: Profile,
    /// Samples at the fig3 sample times.
    pub samples: Vec<Sample>,
    /// Translation notes.
    pub notes: Vec<String>,
}

/// Runs (`compute`) or loads interFoam on the CIP scene of `size` with parameters `cp`
/// (`fresh`: not from the cache); `Ok(None)` when it is neither cached nor computed.
///
/// # Errors
///
/// OpenFOAM missing (when computing), a utility failing, or its output unreadable.
pub fn run_openfoam(
    b: &Benchmark,
    size: &str,
    until: f64,
    cp: &crate::fig3::CipParams,
    out_dir: &Path,
    compute: bool,
    fresh: bool,
) -> anyhow::Result<Option<FoamResult>> {
    use crate::metrics::{grid_body, grid_profile, GridField};
    use crate::peers::openfoam::{self, FoamCase};
    let text = crate::fig3::cip_scene(b, size, until, cp, false)?;
    let path = root().join(&b.cip_scene);
    let cscene = crate::cip_run::CipScene::parse(&text, &path)?;
    let cb = cscene.build(&text, &path)?;
    let dir = out_dir.join(format!("fig3-{size}-openfoam"));
    let _ = std::fs::remove_dir_all(&dir);
    let case = FoamCase {
        config: &cb.config,
        rects: &cb.rects,
        duration: until,
        write_every: SAMPLE_EVERY,
    };
    let notes = openfoam::write_case(&dir, &case)?;
    // The key: every file of the case as written, and the OpenFOAM version.
    let mut key = String::new();
    for f in [
        "system/blockMeshDict",
        "system/setFieldsDict",
        "system/controlDict",
        "system/fvSchemes",
        "system/fvSolution",
        "constant/transportProperties",
        "constant/g",
        "0/U",
        "0/p_rgh",
        "0/alpha.water",
    ] {
        key.push_str(&std::fs::read_to_string(dir.join(f))?);
    }
    let info = peers::find(Peer::OpenFoam);
    let version = info.package_version.clone().unwrap_or_default();
    let file = cache::path_for(
        &cache::cache_dir().join("peers"),
        &format!("fig3-{size}-openfoam"),
        &(&key, &version),
    )?;
    if let Some(r) = cache::load::<FoamResult>(&file).filter(|_| !fresh) {
        return Ok(Some(r));
    }
    if !compute {
        return Ok(None);
    }
    if !info.available() {
        anyhow::bail!(peers::missing(Peer::OpenFoam));
    }
    let (nx, ny) = openfoam::grid(&cb.config);
    let dx = cb.config.dx;
    eprintln!("peers: OpenFOAM interFoam on Figure 3 `{size}` ({nx} × {ny} cells)");
    let run = openfoam::run(&dir, nx * ny)?;
    let times = sample_times(b, until);
    let mut samples = Vec::new();
    let mut profile0 = None;
    for (t, tdir) in openfoam::times(&dir) {
        let phi = openfoam::read_scalar_field(&tdir.join("alpha.water"), nx * ny)?;
        let f = GridField {
            phi: &phi,
            nx,
            nz: ny,
            dx,
            dz: dx,
            x0: 0.0,
            z0: 0.0,
        };
        let (member, stray) = grid_body(&f, 0.01);
        let cols = Profile::empty(0.0, nx as f64 * dx, b.column);
        let profile = grid_profile(&f, &member, &cols);
        if t.abs() < 1e-12 {
            profile0 = Some(profile.clone());
        } else if let Some(&st) = times.iter().find(|&&s| (s - t).abs() < 1e-6) {
            samples.push(Sample {
                time: st,
                profile,
                stray,
                kinetic: f64::NAN,
            });
        }
    }
    let r = FoamResult {
        run,
        grid: [nx, ny],
        dx,
        profile0: profile0.context("interFoam wrote no t = 0 field")?,
        samples,
        notes,
    };
    cache::store(&file, &r)?;
    Ok(Some(r))
}

/// The OpenFOAM section: interFoam against the CIP, the same scores as DEM against CIP.
pub fn foam_markdown(
    foam: Option<&FoamResult>,
    missing: Option<&str>,
    cip: &CipRun,
    times: &[f64],
    h_f: f64,
) -> anyhow::Result<String> {
    let mut m = String::from("## Peers: OpenFOAM interFoam beside the CIP\n\n");
    let Some(f) = foam else {
        return Ok(absent(m, missing, "No OpenFOAM run"));
    };
    writeln!(m, "The CIP scene of this report (same grid, material, air and initial block) as an OpenFOAM {} \
        `interFoam` case (VOF, Herschel–Bulkley; `harness/src/peers/openfoam.rs`), its α field read back into the same \
        profile code. Scores: interFoam (A) against the CIP (B), as DEM against CIP above.\n", f.run.version)?;
    for n in &f.notes {
        writeln!(m, "- {n}")?;
    }
    writeln!(m, "\n| t (s) | interFoam front (m) | CIP front (m) | front advance error | profile error | IoU of the changed region |\n|---|---|---|---|---|---|")?;
    for &t in times {
        let a = sample_at(&f.samples, t)?;
        let c = sample_at(&cip.samples, t)?;
        let s = scores(&a.profile, &c.profile, &f.profile0, &cip.profile0, h_f);
        writeln!(
            m,
            "| {t:.2} | {} | {} | {:.1} % | {:.3} | {:.3} |",
            front(&s, true),
            front(&s, false),
            100.0 * s.front_advance_error,
            s.profile_error,
            s.iou_changed
        )?;
    }
    let cip_steps_per_s = cip.wall.1 / (cip.grid[0] * cip.grid[1]) as f64;
    writeln!(
        m,
        "\n| solver | cells | time steps to t = {:.1} s | wall (s) | cell-steps/s | wall per simulated second (s) |\n|---|---|---|---|---|---|",
        times.last().copied().unwrap_or(0.0)
    )?;
    let t_end = times.last().copied().unwrap_or(1.0).max(1e-12);
    writeln!(
        m,
        "| geoflow CIP | {} × {} | {:.0} | {:.1} | {:.3e} | {:.1} |",
        cip.grid[0],
        cip.grid[1],
        cip.wall.0 * cip_steps_per_s,
        cip.wall.0,
        cip.wall.1,
        cip.wall.0 / t_end
    )?;
    writeln!(
        m,
        "| OpenFOAM interFoam (serial) | {} × {} | {} | {:.1} | {:.3e} | {:.1} |",
        f.grid[0],
        f.grid[1],
        f.run.steps,
        f.run.wall_seconds,
        f.run.rate(),
        f.run.wall_seconds / t_end
    )?;
    writeln!(m)?;
    Ok(m)
}
