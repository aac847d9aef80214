//! `harness fig3 --peers`: the Figure 3 DEM block run by LAMMPS and LIGGGHTS from geoflow's
//! settled packing, measured by the same profile code, beside geoflow and the CIP (issue 10).
//!
//! **LAMMPS** ([`run`]). LAMMPS 2021 has no SJKR cohesion (its `pair granular` JKR takes a
//! surface energy, not an energy density), so the LAMMPS run is the Figure 3 scene **without
//! cohesion**, and the geoflow run it is compared with is the same scene without cohesion too:
//! the code comparison is like for like; both are then also scored against the report's CIP run
//! (with cohesion, τ_y = 800 Pa), which measures what leaving cohesion out does to the DEM/CIP
//! scores. Stokes drag maps to `fix viscous` with the radii binned into types (`peers/lammps.rs`;
//! the note gives the largest coefficient error).
//!
//! **LIGGGHTS** ([`run_liggghts`]). LIGGGHTS has `cohesion sjkr`, so its run keeps the scene's
//! cohesion. Its `model hertz` takes Y, ν and e, so the geoflow run it is compared with takes
//! LIGGGHTS's law on the same packing (`align_for_liggghts`): k_t = 8G* from ν =
//! [`LIGGGHTS_NU`] (1.235 k_n instead of the paper's 0.29 k_n) and restitution damping with the
//! e whose coefficient equals the scene's LAMMPS-form γ_n at the largest overlap of the packing
//! (γ_n = 0.001 is a damping ratio of ~1e-7: e = 1 − O(1e-6)). The 1 MPa material is below
//! LIGGGHTS's Young's-modulus floor (in SI and in cgs alike); the translation uses LIGGGHTS's
//! override, `soft_particles yes` (`peers/liggghts.rs`). 2D: `dimension 2` + `fix enforce2d`.
//!
//! Both peers start from the settled packing with contact histories at zero and the gate removed
//! at t = 0. Each pair of runs is cached in `.cache/packings/peers/` by the geoflow scenes, the
//! peer input, its version and [`dem_core::PHYSICS_REVISION`].
//!
//! The continuum side: [`run_openfoam`] writes the report's CIP scene as an OpenFOAM `interFoam`
//! case (`peers/openfoam.rs`), runs it serially and reads its α fields into the same grid-profile
//! code as the CIP's φ; [`foam_markdown`] scores interFoam against the CIP with the SPEC §4
//! scores, and gives both solvers' cell-steps per second and wall time per simulated second
//! (they take different time steps). Cached by the written case files and the version.

use crate::cache;
use crate::fig3::{
    dem_scenes, particles_profile, root, run_dem_with, sample_at, sample_times, Benchmark, CipRun,
    DemParams, Sample, SAMPLE_EVERY,
};
use crate::metrics::{scores, Profile, Scores};
use crate::peers::{self, lammps, liggghts, DemCase, Peer, Translation};
use crate::run::prepare;
use crate::scene::Scene;
use anyhow::Context;
use dem_core::contact::restitution_damping::DampingModel;
use dem_core::{SimConfig, Simulation};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// Poisson's ratio of the LIGGGHTS translation (as the column's, `column_peers::LIGGGHTS_NU`).
pub const LIGGGHTS_NU: f64 = crate::column_peers::LIGGGHTS_NU;

/// One code's run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CodeRun {
    /// "geoflow", "LAMMPS" or "LIGGGHTS".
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

/// One peer comparison: geoflow and the peer on the same state and law.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Fig3Pair {
    /// geoflow, on the peer's law (the scene without cohesion for LAMMPS; LIGGGHTS's k_t and
    /// restitution damping for LIGGGHTS), histories cleared.
    pub geoflow: CodeRun,
    /// The peer on the same state.
    #[serde(alias = "lammps")]
    pub peer: CodeRun,
    /// Translation and alignment notes.
    pub notes: Vec<String>,
}

/// The start state of a peer comparison: the settled packing under the run scene (with
/// `adjust` applied to its configuration), histories at zero, and the case to translate.
struct Start {
    sim: Simulation<2>,
    lo: [f64; 3],
    hi: [f64; 3],
    d_mean: f64,
    /// Key text of the cache: both scene texts.
    key: String,
    /// Largest overlap of the settled packing relative to the smaller radius.
    max_overlap: f64,
}

fn start(
    b: &Benchmark,
    size: &str,
    until: f64,
    p: &DemParams,
    progress: bool,
    adjust: &dyn Fn(&mut SimConfig<2>),
) -> anyhow::Result<Start> {
    let sc = dem_scenes(b, size, until, p)?;
    let path = root().join(&b.dem_scene);
    let prep_scene = Scene::parse(&sc.prep, &path)?;
    let (settled, _, _) = prepare::<2>(&prep_scene, &sc.prep, &path, progress)?;
    let max_overlap = settled.overlap_stats().0;
    let run_scene = Scene::parse(&sc.run, &path)?;
    let built = run_scene.build::<2>(&sc.run, &path)?;
    let mut config = built.config.clone();
    adjust(&mut config);
    let sim = Simulation::new(config, settled.particles, built.walls.clone())?;
    let n = sim.particles.len();
    let d_mean = 2.0 * sim.particles.radius.iter().sum::<f64>() / n.max(1) as f64;
    let r_max = sim.particles.max_radius();
    let dom = &run_scene.domain;
    let lo = dom.lo.get_ref();
    let hi = dom.hi.get_ref();
    Ok(Start {
        lo: [lo[0].0, lo[1].0, -2.0 * r_max],
        hi: [hi[0].0, hi[1].0, 2.0 * r_max],
        sim,
        d_mean,
        key: format!("{}\n{}", sc.prep, sc.run),
        max_overlap,
    })
}

/// One peer comparison on a prepared [`Start`]: its case under `name`, translated, looked up
/// in the cache (keyed by the scene texts, the input and the peer's version) or — when
/// `compute` — run in the peer and then in geoflow, and stored.
struct PeerCompare<'a> {
    peer: Peer,
    name: String,
    out_dir: &'a Path,
    compute: bool,
    fresh: bool,
}

impl PeerCompare<'_> {
    /// `notes`: the comparison's own, before the translation's.
    #[allow(clippy::too_many_arguments)]
    fn on(
        &self,
        b: &Benchmark,
        size: &str,
        until: f64,
        st: &Start,
        translate: impl FnOnce(&DemCase<2>) -> anyhow::Result<peers::Translation>,
        mut notes: Vec<String>,
        geoflow: impl FnOnce() -> anyhow::Result<CodeRun>,
    ) -> anyhow::Result<Option<Fig3Pair>> {
        let sim = &st.sim;
        let n = sim.particles.len();
        let dt = sim.config.dt;
        let case = DemCase {
            name: self.name.clone(),
            sim,
            lo: st.lo,
            hi: st.hi,
            duration: until,
            dump_every: ((SAMPLE_EVERY / dt).round() as u64).max(1),
        };
        let tr = translate(&case)?;
        notes.extend(tr.notes.iter().cloned());
        let info = peers::find(self.peer);
        let version = info.package_version.clone().unwrap_or_default();
        let file = cache::path_for(
            &cache::cache_dir().join("peers"),
            &case.name,
            &(dem_core::PHYSICS_REVISION, &st.key, &tr.input, &version),
        )?;
        if let Some(p) = cache::load::<Fig3Pair>(&file).filter(|_| !self.fresh) {
            return Ok(Some(p));
        }
        if !self.compute {
            return Ok(None);
        }
        if !info.available() {
            anyhow::bail!(peers::missing(self.peer));
        }
        eprintln!(
            "peers: {} on Figure 3 `{size}` ({n} discs, {} steps), then geoflow",
            self.peer.name(),
            tr.steps
        );
        let dir = self.out_dir.join(&case.name);
        let peer = run_peer(self.peer, &tr, &case.name, &dir, n, dt, st.d_mean, b, until)?;
        let pair = Fig3Pair {
            geoflow: geoflow()?,
            peer,
            notes,
        };
        cache::store(&file, &pair)?;
        Ok(Some(pair))
    }
}

/// Runs `tr` in `peer` and reads its dump into a [`CodeRun`] at the fig3 sample times.
#[allow(clippy::too_many_arguments)]
fn run_peer(
    peer: Peer,
    tr: &Translation,
    name: &str,
    dir: &Path,
    n: usize,
    dt: f64,
    d_mean: f64,
    b: &Benchmark,
    until: f64,
) -> anyhow::Result<CodeRun> {
    let workers = rayon::current_num_threads();
    let pr = peers::run_translation(peer, dir, name, tr, n, workers)?;
    let frames = peers::read_dump(&dir.join(&tr.dump), dt)?;
    let times = sample_times(b, until);
    let mut samples = Vec::new();
    let mut profile0 = None;
    for f in &frames {
        let x: Vec<[f64; 2]> = f.x.iter().map(|v| [v[0], v[1]]).collect();
        let (profile, strays) = particles_profile(&x, &f.radius, d_mean, b.column);
        let t = f.time.unwrap_or(0.0);
        if t.abs() < 1e-12 {
            profile0 = Some(profile.clone());
        }
        if let Some(&st) = times.iter().find(|&&s| (s - t).abs() < 1e-9) {
            samples.push(Sample {
                time: st,
                profile,
                stray: strays as f64,
                kinetic: f64::NAN,
            });
        }
    }
    if samples.len() != times.len() {
        anyhow::bail!(
            "the {} dump {} has {} of the {} sample times (particles lost or the run cut short?)",
            peer.name(),
            dir.join(&tr.dump).display(),
            samples.len(),
            times.len()
        );
    }
    // The dump is large and re-creatable; the input, data and log stay for inspection.
    let _ = std::fs::remove_file(dir.join(&tr.dump));
    Ok(CodeRun {
        code: peer.name().into(),
        version: pr.version.clone(),
        workers: pr.procs,
        particles: n,
        steps: pr.steps,
        wall_seconds: pr.loop_seconds.unwrap_or(pr.wall_seconds),
        profile0: profile0
            .with_context(|| format!("the {} dump has no frame at t = 0", peer.name()))?,
        samples,
    })
}

/// geoflow's run of the comparison: the report's run from the same packing, histories cleared,
/// with `adjust` applied.
fn run_geoflow(
    b: &Benchmark,
    size: &str,
    until: f64,
    p: &DemParams,
    adjust: &dyn Fn(&mut SimConfig<2>),
) -> anyhow::Result<CodeRun> {
    let geo = run_dem_with(
        b,
        size,
        until,
        p,
        false,
        true,
        false,
        &[],
        &mut |_| Ok(()),
        adjust,
    )?;
    Ok(CodeRun {
        code: "geoflow".into(),
        version: crate::run::version()
            .trim_start_matches("geoflow ")
            .to_string(),
        workers: rayon::current_num_threads(),
        particles: geo.particles,
        steps: (until / geo.dt).round() as u64,
        wall_seconds: geo.wall.0,
        profile0: geo.profile0,
        samples: geo.samples,
    })
}

/// Runs (`compute`) or loads the LAMMPS comparison of one size (`fresh`: not from the cache);
/// `Ok(None)` when it is neither cached nor computed.
///
/// # Errors
///
/// geoflow's preparation, LAMMPS missing (when computing) or failing.
#[allow(clippy::too_many_arguments)]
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
    let st = start(b, size, until, &p, progress, &|_| {})?;
    let run = PeerCompare {
        peer: Peer::Lammps,
        name: format!("fig3-{size}"),
        out_dir,
        compute,
        fresh,
    };
    // geoflow from the same state: the same run as the report's, histories cleared.
    run.on(b, size, until, &st, lammps::translate, Vec::new(), || {
        run_geoflow(b, size, until, &p, &|_| {})
    })
}

/// The law change that makes a geoflow run LIGGGHTS's: k_t = 8G* ([`liggghts::kt_of`] with
/// `nu`) and restitution damping e instead of γ_n, γ_t.
fn align_for_liggghts(config: &mut SimConfig<2>, nu: f64, e: f64) {
    config.contact.kt = liggghts::kt_of(config.contact.kn, nu);
    config.contact.gamma_n = 0.0;
    config.contact.gamma_t = 0.0;
    config.damping = DampingModel::Restitution { e };
}

/// Runs (`compute`) or loads the LIGGGHTS comparison of one size (`fresh`: not from the
/// cache): the scene with its cohesion, geoflow on LIGGGHTS's law (see the module doc);
/// `Ok(None)` when it is neither cached nor computed.
///
/// # Errors
///
/// geoflow's preparation, a scene LIGGGHTS cannot take (already restitution-damped scenes are
/// taken as they are), LIGGGHTS missing (when computing) or failing.
#[allow(clippy::too_many_arguments)]
pub fn run_liggghts(
    b: &Benchmark,
    size: &str,
    until: f64,
    dp: &DemParams,
    out_dir: &Path,
    progress: bool,
    compute: bool,
    fresh: bool,
) -> anyhow::Result<Option<Fig3Pair>> {
    // The scene's law first, to find the matching e.
    let st0 = start(b, size, until, dp, progress, &|_| {})?;
    let c0 = st0.sim.config.clone();
    let mut notes = vec![format!(
        "geoflow takes LIGGGHTS's law on the same packing: k_t = 8G* = {:.4e} Pa (ν = \
         {LIGGGHTS_NU}, k_t/k_n = {:.3}) instead of the scene's {:.4e} Pa",
        liggghts::kt_of(c0.contact.kn, LIGGGHTS_NU),
        liggghts::kt_of(1.0, LIGGGHTS_NU),
        c0.contact.kt
    )];
    let e = match c0.damping {
        DampingModel::Restitution { e } => e,
        DampingModel::LammpsGamma => {
            let p = &st0.sim.particles;
            let n = p.len().max(1) as f64;
            let r = p.radius.iter().sum::<f64>() / n;
            let m = p.mass.iter().sum::<f64>() / n;
            let delta = st0.max_overlap * r;
            let e = liggghts::restitution_matching_gamma(
                c0.contact.gamma_n,
                c0.contact.kn,
                0.5 * m,
                0.5 * r,
                delta,
            );
            let e_small = liggghts::restitution_matching_gamma(
                c0.contact.gamma_n,
                c0.contact.kn,
                0.5 * m,
                0.5 * r,
                1e-3 * r,
            );
            notes.push(format!(
                "damping: the scene's LAMMPS-form γ_n = {} (γ_t = {}) and restitution damping \
                 have equal normal coefficients for two mean grains at the packing's largest \
                 overlap ({:.1} % of R) when e = {e:.9} (at 0.1 % of R: e = {e_small:.9}); both \
                 codes run with e = {e:.9} (normal and tangential restitution damping)",
                c0.contact.gamma_n,
                c0.contact.gamma_t,
                100.0 * st0.max_overlap
            ));
            e
        }
    };
    drop(st0);
    let adjust = move |c: &mut SimConfig<2>| align_for_liggghts(c, LIGGGHTS_NU, e);
    let st = start(b, size, until, dp, progress, &adjust)?;
    let run = PeerCompare {
        peer: Peer::Liggghts,
        name: format!("fig3-{size}-liggghts"),
        out_dir,
        compute,
        fresh,
    };
    run.on(
        b,
        size,
        until,
        &st,
        |case| liggghts::translate(case, LIGGGHTS_NU),
        notes,
        || run_geoflow(b, size, until, dp, &adjust),
    )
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

/// The score table and the cost table of one peer comparison.
fn pair_tables(
    m: &mut String,
    p: &Fig3Pair,
    geo_label: &str,
    cip: &CipRun,
    times: &[f64],
    h_f: f64,
) -> anyhow::Result<()> {
    let name = &p.peer.code;
    for n in &p.notes {
        writeln!(m, "- {n}")?;
    }
    writeln!(m)?;
    writeln!(m, "| t (s) | geoflow front (m) | {name} front (m) | geoflow vs {name}: front advance error, IoU | {name} vs CIP: front error, IoU | {geo_label} vs CIP: front error, IoU |")?;
    writeln!(m, "|---|---|---|---|---|---|")?;
    for &t in times {
        let l = sample_at(&p.peer.samples, t)?;
        let gl = p
            .geoflow
            .scores_against(&l.profile, &p.peer.profile0, t, h_f)?;
        let c = sample_at(&cip.samples, t)?;
        let lc = p.peer.scores_against(&c.profile, &cip.profile0, t, h_f)?;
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
    for r in [&p.geoflow, &p.peer] {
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
    Ok(())
}

/// The LAMMPS section (`missing`: why there is no comparison, when there is none).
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
    pair_tables(&mut m, p, "geoflow (c = 0)", cip, times, h_f)?;
    Ok(m)
}

/// The LIGGGHTS section (`missing`: why there is no comparison, when there is none).
pub fn liggghts_markdown(
    pair: Option<&Fig3Pair>,
    missing: Option<&str>,
    cip: &CipRun,
    times: &[f64],
    h_f: f64,
) -> anyhow::Result<String> {
    let mut m = String::from("## Peers: LIGGGHTS on the same packing\n\n");
    let Some(p) = pair else {
        return Ok(absent(m, missing, "No LIGGGHTS comparison"));
    };
    writeln!(m, "LIGGGHTS `model hertz tangential history cohesion sjkr` and geoflow run the Figure 3 scene **with its \
        SJKR cohesion** (2D discs: `dimension 2`, `fix enforce2d`) from the same settled packing, contact histories at \
        zero, gate removed at t = 0, same dt, skin, drag and duration, geoflow on LIGGGHTS's law (below); both profiles \
        are computed by the same code from the particles. Columns: geoflow against LIGGGHTS (a code comparison), then \
        each against the CIP run above.\n")?;
    pair_tables(&mut m, p, "geoflow (LIGGGHTS law)", cip, times, h_f)?;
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
