//! The peer codes geoflow is scored against: LAMMPS, LIGGGHTS, YADE (DEM) and OpenFOAM
//! (`interFoam`, the continuum side), all from Debian's packages.
//!
//! - [`check`] says which are installed, where, and which version (`harness peers check`);
//! - [`install`] runs `apt-get install` for the missing ones (`harness peers install`, root);
//! - [`lammps`] translates a geoflow DEM state into a LAMMPS input + data file ([`Translation`]),
//!   [`run_translation`] runs `lmp` (or `liggghts`) and [`read_dump`]
//!   reads its dump back into the harness's [`ParticleSnapshot`],
//!   so that every metric is computed by the same code for every code;
//! - [`liggghts`] does the same for LIGGGHTS (Young's modulus, Poisson's ratio and restitution
//!   in place of k_n, k_t, γ: the mapping and its mismatches are in that file), in 2D and 3D;
//! - [`yade`] says why YADE's Hertz–Mindlin does not map (incremental tangential spring,
//!   R_eff = R/2 at walls) and measures both on the installed YADE;
//! - [`openfoam`] writes a CIP scene as an `interFoam` case and reads its α fields.
//!
//! Nothing here is needed to build or test geoflow: a missing peer is reported as missing
//! ([`missing`]) and the caller goes on without it.

pub mod lammps;
pub mod liggghts;
pub mod openfoam;
pub mod yade;

use anyhow::{bail, Context};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::readers::ParticleSnapshot;
use dem_core::{Simulation, Vect};

/// A peer code.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Peer {
    /// LAMMPS (`lmp`), `pair_style gran/hertz/history`.
    Lammps,
    /// LIGGGHTS-PUBLIC 3.8 (`liggghts`), `pair_style gran model hertz`.
    Liggghts,
    /// YADE (`yade`), Hertz–Mindlin.
    Yade,
    /// OpenFOAM v1912 (`interFoam`), VOF with Herschel–Bulkley viscosity.
    OpenFoam,
}

impl Peer {
    /// Every peer, in report order.
    pub const ALL: [Peer; 4] = [Peer::Lammps, Peer::Liggghts, Peer::Yade, Peer::OpenFoam];

    /// Display name.
    pub fn name(self) -> &'static str {
        match self {
            Peer::Lammps => "LAMMPS",
            Peer::Liggghts => "LIGGGHTS",
            Peer::Yade => "YADE",
            Peer::OpenFoam => "OpenFOAM",
        }
    }

    /// The Debian package that provides it.
    pub fn package(self) -> &'static str {
        match self {
            Peer::Lammps => "lammps",
            Peer::Liggghts => "liggghts",
            Peer::Yade => "yade",
            Peer::OpenFoam => "openfoam",
        }
    }

    /// The program the harness runs.
    pub fn program(self) -> &'static str {
        match self {
            Peer::Lammps => "lmp",
            Peer::Liggghts => "liggghts",
            Peer::Yade => "yade",
            Peer::OpenFoam => "interFoam",
        }
    }
}

/// What [`check`] found for one peer.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PeerInfo {
    /// The peer.
    pub peer: Peer,
    /// Its program, when found.
    pub program: Option<PathBuf>,
    /// The Debian package version, when installed through dpkg.
    pub package_version: Option<String>,
}

impl PeerInfo {
    /// Whether the harness can run it.
    pub fn available(&self) -> bool {
        self.program.is_some()
    }
}

/// The first executable named `name` on `PATH`.
pub fn find_on_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(name))
        .find(|p| is_executable(p))
}

fn is_executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(p).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

/// OpenFOAM's solvers are not on `PATH` in Debian's package: they live under
/// `/usr/lib/openfoam/openfoam<version>/platforms/<arch>/bin/`.
fn find_openfoam() -> Option<PathBuf> {
    if let Some(p) = find_on_path("interFoam") {
        return Some(p);
    }
    let root = Path::new("/usr/lib/openfoam");
    let mut found = Vec::new();
    for v in std::fs::read_dir(root).ok()?.flatten() {
        let platforms = v.path().join("platforms");
        for arch in std::fs::read_dir(&platforms)
            .into_iter()
            .flatten()
            .flatten()
        {
            let exe = arch.path().join("bin/interFoam");
            if is_executable(&exe) {
                found.push(exe);
            }
        }
    }
    found.sort();
    found.pop()
}

/// The dpkg version of an installed package.
fn dpkg_version(package: &str) -> Option<String> {
    let out = Command::new("dpkg-query")
        .args(["-W", "-f", "${Status}\t${Version}", package])
        .output()
        .ok()?;
    let s = String::from_utf8_lossy(&out.stdout);
    let (status, version) = s.split_once('\t')?;
    (status.ends_with(" installed") && !version.is_empty()).then(|| version.to_string())
}

/// Where one peer's program is and which version is installed.
pub fn find(peer: Peer) -> PeerInfo {
    let program = match peer {
        Peer::OpenFoam => find_openfoam(),
        _ => find_on_path(peer.program()),
    };
    PeerInfo {
        peer,
        program,
        package_version: dpkg_version(peer.package()),
    }
}

/// Every peer, found or not.
pub fn check() -> Vec<PeerInfo> {
    Peer::ALL.iter().map(|&p| find(p)).collect()
}

/// The message a report and the console show for a peer that is not installed.
pub fn missing(peer: Peer) -> String {
    format!(
        "{} is not installed (`{}` not found): its runs are skipped. Install it with \
         `harness peers install` or `apt-get install {}`.",
        peer.name(),
        peer.program(),
        peer.package()
    )
}

/// The install command for `peers`.
pub fn install_command(peers: &[Peer]) -> Vec<String> {
    let mut c: Vec<String> = ["apt-get", "install", "-y", "--no-install-recommends"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    c.extend(peers.iter().map(|p| p.package().to_string()));
    c
}

/// Installs the peers that are missing with apt-get (needs root); `dry_run` only prints the
/// command.
///
/// # Errors
///
/// When apt-get is absent, the user is not root, or apt-get fails.
pub fn install(peers: &[Peer], dry_run: bool) -> anyhow::Result<()> {
    let todo: Vec<Peer> = peers
        .iter()
        .copied()
        .filter(|&p| !find(p).available())
        .collect();
    if todo.is_empty() {
        println!("every requested peer is installed");
        return Ok(());
    }
    let cmd = install_command(&todo);
    println!("{}", cmd.join(" "));
    if dry_run {
        return Ok(());
    }
    if find_on_path("apt-get").is_none() {
        bail!(
            "apt-get not found: install the Debian packages {} by hand",
            todo.iter()
                .map(|p| p.package())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    // SAFETY-free check of root: `id -u` prints 0 for root.
    let uid = Command::new("id").arg("-u").output().ok();
    let root = uid.is_some_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0");
    if !root {
        bail!(
            "installing packages needs root: run `sudo {}` (or this command as root)",
            cmd.join(" ")
        );
    }
    let status = Command::new(&cmd[0])
        .args(&cmd[1..])
        .env("DEBIAN_FRONTEND", "noninteractive")
        .status()
        .context("running apt-get")?;
    if !status.success() {
        bail!(
            "`{}` failed ({status}); try `apt-get update` first",
            cmd.join(" ")
        );
    }
    Ok(())
}

/// The outcome of one peer run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PeerRun {
    /// The peer.
    pub peer: Peer,
    /// Package version.
    pub version: String,
    /// Processes.
    pub procs: usize,
    /// Particles at the start.
    pub particles: usize,
    /// Steps run.
    pub steps: u64,
    /// Wall seconds of the whole process (start-up, setup and output included).
    pub wall_seconds: f64,
    /// The peer's own timing of the time-step loop ("Loop time"), when its log gives it.
    pub loop_seconds: Option<f64>,
    /// Folder holding the input, data, log and dump.
    pub dir: PathBuf,
}

impl PeerRun {
    /// Particle-steps per second over the peer's loop time (or the wall time).
    pub fn rate(&self) -> f64 {
        self.particles as f64 * self.steps as f64
            / self.loop_seconds.unwrap_or(self.wall_seconds).max(1e-12)
    }
}

/// The last lines of a text, for error messages.
pub(crate) fn tail(text: &str, lines: usize) -> String {
    let v: Vec<&str> = text.lines().collect();
    v[v.len().saturating_sub(lines)..].join("\n")
}

/// Runs `program args` in `dir` with `procs` MPI processes (`mpirun` when `procs` > 1), waits,
/// and returns the wall seconds.
///
/// # Errors
///
/// When the program cannot start or exits non-zero; the message holds the tail of `log` (the
/// peer's log file in `dir`) or of its standard error.
pub(crate) fn run_program(
    program: &Path,
    args: &[&str],
    dir: &Path,
    procs: usize,
    log: &str,
) -> anyhow::Result<f64> {
    let mut cmd = if procs > 1 {
        let mpirun = find_on_path("mpirun").context(
            "running a peer on more than one process needs `mpirun` (Debian openmpi-bin)",
        )?;
        let mut c = Command::new(mpirun);
        c.args(["--oversubscribe", "-np", &procs.to_string()]);
        c.arg(program);
        c
    } else {
        Command::new(program)
    };
    cmd.args(args)
        .current_dir(dir)
        // Open MPI refuses root without these (CI and containers run as root).
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .env("OMP_NUM_THREADS", "1");
    let start = std::time::Instant::now();
    let out = cmd
        .output()
        .with_context(|| format!("starting {}", program.display()))?;
    let wall = start.elapsed().as_secs_f64();
    if !out.status.success() {
        let log_text = std::fs::read_to_string(dir.join(log)).unwrap_or_default();
        let err = String::from_utf8_lossy(&out.stderr);
        let what = if log_text.contains("ERROR") {
            tail(&log_text, 8)
        } else {
            format!(
                "{}\n{}",
                tail(&String::from_utf8_lossy(&out.stdout), 8),
                tail(&err, 8)
            )
        };
        bail!(
            "{} failed ({}) in {}:\n{what}",
            program.display(),
            out.status,
            dir.display()
        );
    }
    Ok(wall)
}

/// Writes `text` to `dir/name` (through a temporary name).
pub(crate) fn write_in(dir: &Path, name: &str, text: &str) -> anyhow::Result<()> {
    crate::run::write_text(&dir.join(name), text)
}

/// A geoflow DEM state to run in a peer: the particles, contact law, effects and walls of `sim`
/// as they are now (its time is the peer's t = 0), in the box `lo`..`hi`, for `duration`
/// seconds, with a snapshot every `dump_every` steps.
pub struct DemCase<'a, const D: usize> {
    /// Case name (file names).
    pub name: String,
    /// The state and settings to translate.
    pub sim: &'a Simulation<D>,
    /// Box corners (m; 2D: x, y and a nominal z).
    pub lo: [f64; 3],
    /// Upper box corner (m).
    pub hi: [f64; 3],
    /// Simulated seconds to run.
    pub duration: f64,
    /// Steps between snapshots.
    pub dump_every: u64,
}

impl<const D: usize> DemCase<'_, D> {
    /// Steps of the run (the duration rounded to whole time steps).
    pub fn steps(&self) -> u64 {
        (self.duration / self.sim.config.dt).round().max(0.0) as u64
    }

    /// The removal step of each wall still present (relative to the case's start), `None` for
    /// a wall that stays; walls removed at or before the start are left out.
    ///
    /// # Errors
    ///
    /// A lifted wall: neither LAMMPS's nor LIGGGHTS's translation moves a wall along its axis.
    pub fn wall_schedule(&self) -> anyhow::Result<Vec<(usize, Option<u64>)>> {
        let t0 = self.sim.time;
        let dt = self.sim.config.dt;
        let mut out = Vec::new();
        for (k, w) in self.sim.walls.iter().enumerate() {
            if w.lift.is_some() {
                bail!(
                    "wall `{}` is lifted: the peer translations support fixed walls and walls \
                     removed at a time (`remove_at`), not a lift",
                    w.name
                );
            }
            match w.remove_at {
                Some(t) if t <= t0 => {}
                Some(t) => out.push((k, Some(((t - t0) / dt).round() as u64))),
                None => out.push((k, None)),
            }
        }
        Ok(out)
    }
}

/// A DEM case translated for a peer: its input script, its data file, and what differs from
/// the geoflow run.
#[derive(Clone, Debug)]
pub struct Translation {
    /// `in.<name>`.
    pub input: String,
    /// `data.<name>`.
    pub data: String,
    /// Differences from the geoflow run, for the report.
    pub notes: Vec<String>,
    /// Name of the dump file the input writes.
    pub dump: String,
    /// Steps.
    pub steps: u64,
}

/// The `fix gravity` line of a LAMMPS/LIGGGHTS input (the same command in both), empty
/// without gravity.
pub(crate) fn gravity_fix<const D: usize>(c: &dem_core::SimConfig<D>) -> String {
    let Some(g) = &c.gravity else {
        return String::new();
    };
    let mag = g.g.norm();
    if mag <= 0.0 {
        return String::new();
    }
    let comp = |k: usize| if k < D { g.g[k] / mag } else { 0.0 };
    format!(
        "fix             gravity all gravity {mag:?} vector {:?} {:?} {:?}\n",
        comp(0),
        comp(1),
        comp(2)
    )
}

/// The closing lines of a LAMMPS/LIGGGHTS input: the dump of `case` (with the `dump_modify`
/// options each peer takes), the thermo output, and the runs with the fix `removals`; returns
/// (dump file name, steps).
pub(crate) fn dump_and_runs<const D: usize>(
    s: &mut String,
    case: &DemCase<'_, D>,
    dump_modify: &str,
    removals: &mut [(u64, String)],
) -> (String, u64) {
    use std::fmt::Write as _;
    let dump = format!("dump.{}", case.name);
    let _ = writeln!(
        s,
        "dump            d all custom {} {dump} id radius x y z vx vy vz",
        case.dump_every.clamp(1, i32::MAX as u64)
    );
    let _ = writeln!(s, "dump_modify     d {dump_modify}");
    let _ = writeln!(s, "thermo_style    custom step atoms ke");
    let _ = writeln!(s, "thermo_modify   lost ignore norm no");
    let steps = case.steps();
    let _ = writeln!(s, "thermo          {}", (steps / 20).max(1));
    removal_runs(s, removals, steps);
    (dump, steps)
}

/// Appends the `run`/`unfix` commands of a run of `steps` steps during which the fixes of
/// `removals` (step, fix id) go away, in step order.
pub(crate) fn removal_runs(s: &mut String, removals: &mut [(u64, String)], steps: u64) {
    use std::fmt::Write as _;
    removals.sort();
    let mut at = 0u64;
    for (step, fid) in removals.iter() {
        let step = (*step).min(steps);
        if step > at {
            let _ = writeln!(s, "run             {}", step - at);
            at = step;
        }
        let _ = writeln!(s, "unfix           {fid}");
    }
    if steps > at || at == 0 {
        let _ = writeln!(s, "run             {}", steps - at);
    }
}

/// The "Loop time of T on P procs for S steps with N atoms" lines of a LAMMPS/LIGGGHTS log,
/// summed: (seconds, steps).
pub fn loop_time(log: &str) -> Option<(f64, u64)> {
    let mut total = (0.0, 0u64);
    let mut any = false;
    for line in log.lines() {
        let Some(rest) = line.trim().strip_prefix("Loop time of ") else {
            continue;
        };
        let w: Vec<&str> = rest.split_whitespace().collect();
        let t = w.first()?.parse::<f64>().ok()?;
        let steps = w
            .iter()
            .position(|&x| x == "for")
            .and_then(|i| w.get(i + 1))
            .and_then(|x| x.parse::<u64>().ok())?;
        total.0 += t;
        total.1 += steps;
        any = true;
    }
    any.then_some(total)
}

/// Writes `t` into `dir` as `in.<name>` and `data.<name>` and runs it with `peer` (LAMMPS or
/// LIGGGHTS, same command line) on `procs` processes.
///
/// # Errors
///
/// The peer not installed, the run failing (the message has the tail of its log).
pub fn run_translation(
    peer: Peer,
    dir: &Path,
    name: &str,
    t: &Translation,
    particles: usize,
    procs: usize,
) -> anyhow::Result<PeerRun> {
    let info = find(peer);
    let program = info.program.clone().with_context(|| missing(peer))?;
    std::fs::create_dir_all(dir)?;
    write_in(dir, &format!("in.{name}"), &t.input)?;
    write_in(dir, &format!("data.{name}"), &t.data)?;
    let log = format!("log.{name}");
    let input = format!("in.{name}");
    let wall = run_program(
        &program,
        &["-in", &input, "-log", &log, "-screen", "none"],
        dir,
        procs,
        &log,
    )?;
    let log_text = std::fs::read_to_string(dir.join(&log)).unwrap_or_default();
    let loop_t = loop_time(&log_text);
    Ok(PeerRun {
        peer,
        version: info.package_version.unwrap_or_else(|| "unknown".into()),
        procs,
        particles,
        steps: loop_t.map_or(t.steps, |l| l.1),
        wall_seconds: wall,
        loop_seconds: loop_t.map(|l| l.0),
        dir: dir.to_path_buf(),
    })
}

/// The particles as a LAMMPS/LIGGGHTS `atom_style sphere` data file: ids from 1 (geoflow's id
/// plus one), `types[k]` per particle, diameter, density (mass / (4π/3 r³), from which the code
/// computes the mass), position; velocities and angular velocities.
pub(crate) fn data_file<const D: usize>(
    case: &DemCase<'_, D>,
    types: &[usize],
    title: &str,
) -> String {
    data_file_with(case, types, title, DensityBasis::Volume)
}

/// What the density column of a data file is per: LAMMPS 2022 computes the mass as 4π/3 r³ ρ in
/// 2D too; LIGGGHTS 3.8 in `dimension 2` as π r² ρ (measured here: a 5 cm disc of density 2 read
/// back with mass 157.08 = π · 25 · 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum DensityBasis {
    /// ρ = m / (4π/3 r³).
    Volume,
    /// ρ = m / (π r²).
    Area,
}

/// [`data_file`] with the density written per `basis`, so that the peer's mass is geoflow's.
pub(crate) fn data_file_with<const D: usize>(
    case: &DemCase<'_, D>,
    types: &[usize],
    title: &str,
    basis: DensityBasis,
) -> String {
    use std::fmt::Write as _;
    let p = &case.sim.particles;
    let ntypes = types.iter().copied().max().unwrap_or(1);
    let mut s = format!(
        "{title}\n\n{} atoms\n{ntypes} atom types\n\n{:?} {:?} xlo xhi\n{:?} {:?} ylo yhi\n{:?} {:?} zlo zhi\n\nAtoms # sphere\n\n",
        p.len(),
        case.lo[0],
        case.hi[0],
        case.lo[1],
        case.hi[1],
        case.lo[2],
        case.hi[2]
    );
    let comp = |v: &Vect<D>, c: usize| if c < D { v[c] } else { 0.0 };
    for k in 0..p.len() {
        let r = p.radius[k];
        let density = match basis {
            DensityBasis::Volume => p.mass[k] / (4.0 * std::f64::consts::PI / 3.0 * r * r * r),
            DensityBasis::Area => p.mass[k] / (std::f64::consts::PI * r * r),
        };
        let _ = writeln!(
            s,
            "{} {} {:?} {:?} {:?} {:?} {:?}",
            p.id[k] as u64 + 1,
            types[k],
            2.0 * r,
            density,
            comp(&p.x[k], 0),
            comp(&p.x[k], 1),
            comp(&p.x[k], 2)
        );
    }
    s.push_str("\nVelocities\n\n");
    for k in 0..p.len() {
        let w = p.omega[k];
        let _ = writeln!(
            s,
            "{} {:?} {:?} {:?} {:?} {:?} {:?}",
            p.id[k] as u64 + 1,
            comp(&p.v[k], 0),
            comp(&p.v[k], 1),
            comp(&p.v[k], 2),
            w[0],
            w[1],
            w[2]
        );
    }
    s
}

/// The atom types of a Stokes drag 3πηd given through `fix viscous` (one coefficient per type):
/// the radii binned into at most `max_bins` equal-width bins, type t + 1 for bin t.
#[derive(Clone, Debug)]
pub(crate) struct DragTypes {
    /// Type of each particle (from 1).
    pub types: Vec<usize>,
    /// `fix viscous` coefficient of type 1: 3πη times the diameter of its bin centre (kg/s).
    pub gamma: f64,
    /// `scale` factor of each further type (bin centre / bin-0 centre), type 2 first.
    pub scales: Vec<f64>,
    /// Largest relative error of a particle's drag coefficient (its radius against its bin's).
    pub worst: f64,
}

/// Bins `radius` for a drag of viscosity `viscosity` (Pa·s) into at most `max_bins` types.
pub(crate) fn drag_types(radius: &[f64], viscosity: f64, max_bins: usize) -> DragTypes {
    let (rmin, rmax) = radius
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    let bins = if rmax > rmin { max_bins.max(1) } else { 1 };
    let width = (rmax - rmin) / bins as f64;
    let centre = |t: usize| {
        if bins == 1 {
            rmin
        } else {
            rmin + (t as f64 + 0.5) * width
        }
    };
    let mut worst = 0.0f64;
    let types = radius
        .iter()
        .map(|&rk| {
            let t = if bins == 1 {
                0
            } else {
                (((rk - rmin) / width) as usize).min(bins - 1)
            };
            worst = worst.max((centre(t) - rk).abs() / rk);
            t + 1
        })
        .collect();
    DragTypes {
        types,
        gamma: 3.0 * std::f64::consts::PI * viscosity * 2.0 * centre(0),
        scales: (1..bins).map(|t| centre(t) / centre(0)).collect(),
        worst,
    }
}

/// Reads a peer's dump back: the frames with ids shifted to geoflow's (id − 1) and the time of
/// each frame set from its step when the dump gives none.
pub fn read_dump(path: &Path, dt: f64) -> anyhow::Result<Vec<ParticleSnapshot>> {
    let mut frames = crate::readers::read_lammps_dump_file(path)?;
    for f in &mut frames {
        for id in &mut f.ids {
            *id = id.saturating_sub(1);
        }
        if f.time.is_none() {
            f.time = f.step.map(|s| s as f64 * dt);
        }
    }
    Ok(frames)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loop_time_sums_every_run() {
        let log = "Loop time of 1.5 on 2 procs for 100 steps with 40 atoms\n\nLoop time of 2.5 on 2 procs for 300 steps with 40 atoms\n";
        assert_eq!(loop_time(log), Some((4.0, 400)));
        assert_eq!(loop_time("nothing"), None);
    }

    #[test]
    fn removals_split_the_run() {
        let mut s = String::new();
        removal_runs(&mut s, &mut [(100, "b".into()), (0, "a".into())], 200);
        assert_eq!(
            s,
            "unfix           a\nrun             100\nunfix           b\nrun             100\n"
        );
    }

    /// Binned drag: every particle within half a bin width of its type's radius, and the bin
    /// coefficients 3πη d of the bin centres.
    #[test]
    fn drag_types_bin_the_radii() {
        let r: Vec<f64> = (0..=100).map(|k| 0.1 + 0.001 * k as f64).collect();
        let d = drag_types(&r, 2.0, 10);
        assert_eq!(d.types.iter().copied().max(), Some(10));
        assert_eq!(d.types[0], 1);
        assert_eq!(d.scales.len(), 9);
        let width = 0.1 / 10.0;
        assert!(d.worst <= 0.5 * width / 0.1 + 1e-12, "{}", d.worst);
        let c0 = 0.1 + 0.5 * width;
        assert!((d.gamma - 3.0 * std::f64::consts::PI * 2.0 * 2.0 * c0).abs() < 1e-12);
        assert!((d.scales[8] - (0.1 + 9.5 * width) / c0).abs() < 1e-12);
        // One radius: one type, exact.
        let d = drag_types(&[0.2, 0.2], 1.0, 32);
        assert_eq!(d.types, vec![1, 1]);
        assert!(d.scales.is_empty() && d.worst == 0.0);
    }

    #[test]
    fn install_command_names_the_packages() {
        let c = install_command(&[Peer::Lammps, Peer::Liggghts]);
        assert_eq!(c.last().map(String::as_str), Some("liggghts"));
        assert!(c.contains(&"lammps".to_string()));
    }

    #[test]
    fn missing_message_says_how_to_install() {
        let m = missing(Peer::Yade);
        assert!(m.contains("apt-get install yade"), "{m}");
    }

    #[test]
    fn path_search_finds_sh_and_not_nonsense() {
        assert!(find_on_path("sh").is_some());
        assert!(find_on_path("no-such-program-geoflow").is_none());
    }
}
