//! Parity with real LAMMPS: `pair_style gran/hertz/history` + `fix wall/gran hertz/history`
//! (or both `gran/hooke/history`, dem-core's Hooke law) + `fix gravity` + `fix nve/sphere`
//! (+ `fix enforce2d` in 2D).
//!
//! Reference: the golden fixtures in `data/fixtures/lammps/` (see its README.md), produced by
//! `LAMMPS (29 Sep 2021 - Update 2)` (Debian 12 package `lammps 20220106.git7586adbb6a+ds1-2+b2`,
//! serial, `units si`). For each case [`run_case`] reads `in.<case>` (parameters, dt, skin,
//! walls) and the LAMMPS data file with its own small parsers, builds the same system in
//! dem-core, and compares at steps 0 (setup forces), 1, 10 and 100 ([`STEPS`]) with
//! `dump.<case>` (x, v, ω, F, τ per atom id) and `history.<case>` (shear history of every
//! touching pair and every wall contact, and the contact sets themselves).
//!
//! | case | system | walls |
//! |---|---|---|
//! | `parity3d` | 195 spheres, 3D | floor `zplane 0` |
//! | `parity3d_cyl` | 181 spheres, 3D | floor + `zcylinder` R_c = 0.0158 m (r_wall = −2 R_c) |
//! | `parity3d_limit` | `data.parity3d`, 50× damping, pair `limit_damping` | floor, without `limit_damping` |
//! | `parity2d` | 200 discs, 2D (`enforce2d`) | floor `yplane 0` |
//! | `parity3d_hooke` | `data.parity3d`, `gran/hooke/history` (k_n = 2e4 N/m, γ_n = 5e3 1/s) | floor `zplane 0`, hooke |
//! | `parity2d_hooke` | `data.parity2d`, `gran/hooke/history` (k_n = 1e6 N/m, γ_n = 1e3 1/s) | floor `yplane 0`, hooke |
//!
//! Tolerance: norm-wise relative error per atom (or contact), |a − b| ≤ 1e-10 · max(|b|, floor)
//! ([`TOL`]). dem-core is not bit-identical to LAMMPS by design: it sums a particle's contacts
//! in partner-index order and adds the walls before gravity (LAMMPS: gravity, then walls),
//! normalises the contact normal once (LAMMPS multiplies by rinv/rsqinv), etc. — all at
//! round-off level (1e-16). The `floor` is there only for entries that are ~0 where round-off of
//! the larger terms that cancel in them dominates: `floor = FLOOR_FRAC × (largest |b| of that
//! quantity over the whole frame)`, see [`FLOOR_FRAC`].
//!
//! [`run_perturbed`] perturbs the physics ([`Perturbation`]: γ_t → −γ_t; μ = 0.49 instead of
//! 0.5) so that callers can require a mismatch above 1e-6, to show that the comparison can fail.
//!
//! Nothing here panics on bad input: unreadable or malformed fixtures and unknown LAMMPS
//! commands come back as errors; mismatches come back as measurements in a [`ParityReport`].
//!
//! Cost: each case is ~200 particles × 100 steps plus parsing ~0.5 MB of text, ~10 ms
//! single-threaded optimised. `harness/tests/lammps_parity.rs` runs every case as a cargo test.

use anyhow::{anyhow, bail, ensure, Context};
use dem_core::contact::normal::NormalModel;
use dem_core::effects::gravity::Gravity;
use dem_core::walls::{Curvature, Wall, WallShape};
use dem_core::{Particles, SimConfig, Simulation, Vect};
use nalgebra::Vector3;
use std::collections::BTreeMap;
use std::fmt;
use std::path::PathBuf;

/// The fixture cases, in report order.
pub const CASES: &[&str] = &[
    "parity3d",
    "parity3d_cyl",
    "parity3d_limit",
    "parity2d",
    "parity3d_hooke",
    "parity2d_hooke",
];

/// Relative tolerance of the parity checks: a case passes when [`ParityReport::worst`] ≤ `TOL`
/// and the contact sets match (see [`ParityReport::passed`]).
pub const TOL: f64 = 1e-10;

/// Absolute floor of the relative error, as a fraction of the largest magnitude of the same
/// quantity in the same frame (step), so an entry is judged by
/// |a − b| ≤ 1e-10 · max(|b|, 1e-5 · max_frame |b|).
///
/// Why: an entry far smaller than the frame's largest is a near-cancellation of terms of the
/// frame's scale (a torque from several contacts that nearly balance; the history of a sliding
/// contact, s = (μ|F_n|/|F_t|)(s + m_eff γ_t v_tr/k_t) − m_eff γ_t v_tr/k_t), so its absolute
/// round-off is that of the large terms, not of itself. The floor turns the check for such
/// entries into an absolute one of 1e-15 × max_frame |b|, i.e. a few ulps of the frame's largest
/// value, which is still round-off level. Worst case measured: parity2d, floor history of id 2 at
/// step 100, a sliding contact (|F_t| = 0.5 |F_n|) with s = −6.8e-10 m made from two terms of
/// 3.5e-4 m; dem-core and LAMMPS differ by 5.4e-20 m (8e-11 of |s|, 1e-16 of the frame's largest
/// history 5.3e-4 m). With this floor it counts as 1e-11; every other entry of every case is
/// below 5e-13 relative to its own magnitude even without the floor.
pub const FLOOR_FRAC: f64 = 1e-5;

/// Steps that the fixtures hold (and that are compared).
pub const STEPS: [u64; 4] = [0, 1, 10, 100];

/// Quantities compared, in report order (the keys of [`ParityReport::max_rel`]).
pub const QUANTITIES: [&str; 7] = [
    "x",
    "v",
    "omega",
    "f",
    "torque",
    "pair_history",
    "wall_history",
];

/// The directory of the LAMMPS fixtures: `data/fixtures/lammps` next to the harness crate
/// (`env!("CARGO_MANIFEST_DIR")/..`), so it is found from tests and from the binary wherever it
/// is run; if that path does not exist (a binary moved off its source tree), `data/fixtures/lammps`
/// relative to the working directory.
pub fn fixture_dir() -> PathBuf {
    let built = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data/fixtures/lammps");
    if built.is_dir() {
        built
    } else {
        PathBuf::from("data/fixtures/lammps")
    }
}

/// Sensitivity perturbations of the physics, applied after `Simulation::new` (which would refuse
/// some of them, e.g. a negative γ_t).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Perturbation {
    /// γ_t → −γ_t: the tangential damping's sign flipped.
    FlipTangentialDamping,
    /// The friction coefficient μ replaced by this value (the fixtures use μ = 0.5); exercises
    /// the history/Coulomb branch.
    Friction(f64),
    /// The Hertz normal law in place of the fixture's (on a Hooke fixture: the law is exercised).
    HertzLaw,
}

impl fmt::Display for Perturbation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Perturbation::FlipTangentialDamping => write!(f, "-gamma_t"),
            Perturbation::Friction(mu) => write!(f, "mu = {mu}"),
            Perturbation::HertzLaw => write!(f, "normal = hertz"),
        }
    }
}

/// Outcome of one case: the worst relative errors against LAMMPS and the contact-set check.
#[derive(Clone, Debug, PartialEq)]
pub struct ParityReport {
    /// Case name (one of [`CASES`]), with the perturbation appended in parentheses if any.
    pub case: String,
    /// Number of particles.
    pub particles: usize,
    /// Steps compared ([`STEPS`]).
    pub steps: Vec<u64>,
    /// Quantity ([`QUANTITIES`]: x, v, omega, f, torque, pair_history, wall_history) → worst
    /// norm-wise relative error |a − b| / max(|b|, [`FLOOR_FRAC`] · max_frame |b|) over all
    /// atoms (contacts) and all steps (a: dem-core, b: LAMMPS).
    pub max_rel: BTreeMap<String, f64>,
    /// Step → quantity → worst relative error at that step (the detail behind `max_rel`).
    pub per_step: BTreeMap<u64, BTreeMap<String, f64>>,
    /// Whether the touching pairs and every wall's contacts equal LAMMPS's at every step.
    pub contact_sets_match: bool,
    /// Contact-set mismatches, one line each (empty iff `contact_sets_match`).
    pub mismatches: Vec<String>,
    /// Largest value of `max_rel`.
    pub worst: f64,
}

impl ParityReport {
    /// Whether the case passes: `worst` ≤ [`TOL`] and the contact sets match.
    pub fn passed(&self) -> bool {
        self.contact_sets_match && self.worst <= TOL
    }
}

impl fmt::Display for ParityReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{} ({} particles): largest |a − b| / max(|b|, {FLOOR_FRAC:e}·max_frame|b|) per atom/contact",
            self.case, self.particles
        )?;
        let head: String = QUANTITIES.iter().map(|q| format!("{q:>13}")).collect();
        writeln!(f, "  step {head}")?;
        for (step, e) in &self.per_step {
            let row: String = QUANTITIES
                .iter()
                .map(|q| format!("{:>13.1e}", e.get(*q).copied().unwrap_or(f64::NAN)))
                .collect();
            writeln!(f, "  {step:>4} {row}")?;
        }
        for m in &self.mismatches {
            writeln!(f, "  MISMATCH: {m}")?;
        }
        write!(
            f,
            "  worst {:.2e} (tolerance {TOL:e}), contact sets {}",
            self.worst,
            if self.contact_sets_match {
                "match"
            } else {
                "DIFFER"
            }
        )
    }
}

/// Runs `case` (one of [`CASES`]) against its fixture.
pub fn run_case(case: &str) -> anyhow::Result<ParityReport> {
    run(case, None)
}

/// Runs `case` with the physics perturbed by `perturb` (applied after construction) against the
/// unperturbed fixture; the result should be far outside [`TOL`].
pub fn run_perturbed(case: &str, perturb: Perturbation) -> anyhow::Result<ParityReport> {
    run(case, Some(perturb))
}

fn run(case: &str, perturb: Option<Perturbation>) -> anyhow::Result<ParityReport> {
    let go = || -> anyhow::Result<ParityReport> {
        let inp = parse_input(case)?;
        let mut rep = match inp.dim {
            2 => parity_case::<2>(case, &inp, perturb)?,
            3 => parity_case::<3>(case, &inp, perturb)?,
            d => bail!("dimension {d}"),
        };
        if let Some(p) = perturb {
            rep.case = format!("{case} ({p})");
        }
        Ok(rep)
    };
    go().with_context(|| format!("LAMMPS parity case `{case}`"))
}

// ------------------------------------------------------------------ reading

fn read(name: &str) -> anyhow::Result<String> {
    let p = fixture_dir().join(name);
    std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))
}

fn num(s: &str) -> anyhow::Result<f64> {
    s.parse().with_context(|| format!("not a number `{s}`"))
}

fn int<T: std::str::FromStr>(s: &str) -> anyhow::Result<T>
where
    T::Err: std::error::Error + Send + Sync + 'static,
{
    s.trim()
        .parse()
        .with_context(|| format!("not an integer `{s}`"))
}

fn num3(a: &str, b: &str, c: &str) -> anyhow::Result<[f64; 3]> {
    Ok([num(a)?, num(b)?, num(c)?])
}

// ------------------------------------------------------------------ LAMMPS input (in.<case>)

/// A wall of the LAMMPS input.
#[derive(Clone, Debug)]
enum WallSpec {
    /// `xplane|yplane|zplane lo NULL`: axis index and lo.
    Plane { axis: usize, lo: f64 },
    /// `zcylinder R_c` (axis x = y = 0).
    ZCylinder { rc: f64 },
}

/// What `in.<case>` sets up.
#[derive(Clone, Debug)]
struct Input {
    dim: usize,
    dt: f64,
    skin: f64,
    /// kn kt γn γt μ (γt already 0 if dampflag = 0).
    pair: [f64; 5],
    limit_damping: bool,
    /// The pair style's law (`gran/hertz/history` or `gran/hooke/history`); walls must match.
    law: Option<NormalModel>,
    /// Gravity acceleration vector (fix gravity magnitude × normalised vector).
    gravity: [f64; 3],
    walls: Vec<(String, WallSpec)>,
    data_file: String,
    enforce2d: bool,
}

/// `kn kt γn γt μ dampflag` of a pair style or wall fix (γt set to 0 if dampflag = 0).
fn coeffs(t: &[&str]) -> anyhow::Result<[f64; 5]> {
    ensure!(t.len() >= 6, "expected `kn kt gamma_n gamma_t mu dampflag`");
    let gt = match t[5] {
        "1" => num(t[3])?,
        "0" => 0.0,
        d => bail!("dampflag {d}"),
    };
    Ok([num(t[0])?, num(t[1])?, num(t[2])?, gt, num(t[4])?])
}

/// The dem-core law of a LAMMPS granular pair style (only the two names the caller matched).
fn law_of(style: &str) -> NormalModel {
    if style == "gran/hooke/history" {
        NormalModel::Hooke
    } else {
        NormalModel::Hertz
    }
}

/// Parses the few commands of `in.<case>` that matter; refuses anything it does not know.
fn parse_input(case: &str) -> anyhow::Result<Input> {
    let name = format!("in.{case}");
    let txt = read(&name)?;
    let mut vars: BTreeMap<String, String> = BTreeMap::new();
    let mut inp = Input {
        dim: 0,
        dt: 0.0,
        skin: 0.0,
        pair: [0.0; 5],
        limit_damping: false,
        law: None,
        gravity: [0.0; 3],
        walls: Vec::new(),
        data_file: String::new(),
        enforce2d: false,
    };
    for (ln, line) in txt.lines().enumerate() {
        parse_input_line(line, &mut vars, &mut inp)
            .with_context(|| format!("{name}:{}", ln + 1))?;
    }
    ensure!(
        inp.dim == 2 || inp.dim == 3,
        "{name}: dimension {}",
        inp.dim
    );
    ensure!(
        inp.enforce2d == (inp.dim == 2),
        "{name}: enforce2d iff 2D expected"
    );
    ensure!(!inp.data_file.is_empty(), "{name}: no read_data");
    ensure!(
        inp.law.is_some(),
        "{name}: no pair_style gran/hertz|hooke/history"
    );
    Ok(inp)
}

fn parse_input_line(
    line: &str,
    vars: &mut BTreeMap<String, String>,
    inp: &mut Input,
) -> anyhow::Result<()> {
    let line = line.split('#').next().unwrap_or("").trim();
    let t: Vec<&str> = line.split_whitespace().collect();
    match t.as_slice() {
        [] => {}
        ["variable", name, "string", v] => {
            vars.insert(name.to_string(), v.to_string());
        }
        ["dimension", d] => inp.dim = int(d)?,
        ["timestep", dt] => inp.dt = num(dt)?,
        ["neighbor", skin, "bin"] => inp.skin = num(skin)?,
        ["read_data", f] => {
            let mut f = f.to_string();
            for (k, v) in vars.iter() {
                f = f.replace(&format!("${{{k}}}"), v);
            }
            inp.data_file = f;
        }
        ["pair_style", style @ ("gran/hertz/history" | "gran/hooke/history"), rest @ ..] => {
            inp.law = Some(law_of(style));
            inp.pair = coeffs(rest)?;
            inp.limit_damping = match &rest[6..] {
                [] => false,
                ["limit_damping"] => true,
                o => bail!("pair_style keywords {o:?}"),
            };
        }
        ["fix", _, "all", "nve/sphere"] => {}
        ["fix", _, "all", "enforce2d"] => inp.enforce2d = true,
        ["fix", _, "all", "gravity", mag, "vector", a, b, c] => {
            let v = num3(a, b, c)?;
            let mag = num(mag)?;
            // LAMMPS FixGravity: the vector is normalised (in 2D without its z component).
            let len = if inp.dim == 3 {
                (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
            } else {
                (v[0] * v[0] + v[1] * v[1]).sqrt()
            };
            let gz = if inp.dim == 3 { v[2] / len } else { 0.0 };
            inp.gravity = [mag * (v[0] / len), mag * (v[1] / len), mag * gz];
        }
        ["fix", name, "all", "wall/gran", style @ ("hertz/history" | "hooke/history"), rest @ ..] =>
        {
            // dem-core gives every wall the material's contact law.
            ensure!(
                Some(law_of(&format!("gran/{style}"))) == inp.law,
                "wall {name}: `{style}` differs from the pair style's law {:?}",
                inp.law
            );
            let c = coeffs(rest)?;
            let spec = match &rest[6..] {
                [axis @ ("xplane" | "yplane" | "zplane"), lo, "NULL", "contacts"] => {
                    WallSpec::Plane {
                        axis: match *axis {
                            "xplane" => 0,
                            "yplane" => 1,
                            _ => 2,
                        },
                        lo: num(lo)?,
                    }
                }
                ["zcylinder", rc, "contacts"] => WallSpec::ZCylinder { rc: num(rc)? },
                o => bail!("wall/gran arguments {o:?}"),
            };
            // dem-core gives every wall the material's contact law (only μ may differ).
            ensure!(
                c == inp.pair,
                "wall {name}: coefficients {c:?} differ from the pair's {:?}",
                inp.pair
            );
            inp.walls.push((name.to_string(), spec));
        }
        [cmd, ..]
            if [
                "units",
                "atom_style",
                "atom_modify",
                "boundary",
                "newton",
                "comm_modify",
                "neigh_modify",
                "pair_coeff",
                "variable",
                "dump",
                "dump_modify",
                "thermo",
                "run",
                "if",
            ]
            .contains(cmd) => {}
        o => bail!("unhandled command {o:?}"),
    }
    Ok(())
}

// ------------------------------------------------------------------ data file

/// One atom of a LAMMPS `atom_style sphere` data file.
struct DataAtom {
    id: u32,
    diameter: f64,
    density: f64,
    x: [f64; 3],
    v: [f64; 3],
    omega: [f64; 3],
}

/// Reads the `Atoms # sphere` (id type diameter density x y z) and `Velocities`
/// (id vx vy vz wx wy wz) sections. Returns the atoms sorted by id.
fn parse_data(name: &str) -> anyhow::Result<Vec<DataAtom>> {
    let txt = read(name)?;
    let mut n_atoms = None;
    let mut section = "";
    let mut atoms: BTreeMap<u32, DataAtom> = BTreeMap::new();
    let mut vels = 0;
    for (ln, line) in txt.lines().enumerate() {
        if ln == 0 {
            continue; // title
        }
        let at = || format!("{name}:{}", ln + 1);
        let t: Vec<&str> = line.split_whitespace().collect();
        match t.as_slice() {
            [] => {}
            [n, "atoms"] => n_atoms = Some(int::<usize>(n).with_context(at)?),
            ["Atoms", "#", "sphere"] => section = "atoms",
            ["Velocities"] => section = "vel",
            [_, "atom", "types"] | [_, _, _, _] if section.is_empty() => {}
            [id, _ty, d, rho, x, y, z] if section == "atoms" => {
                let parse = || -> anyhow::Result<DataAtom> {
                    Ok(DataAtom {
                        id: int(id)?,
                        diameter: num(d)?,
                        density: num(rho)?,
                        x: num3(x, y, z)?,
                        v: [0.0; 3],
                        omega: [0.0; 3],
                    })
                };
                let a = parse().with_context(at)?;
                let id = a.id;
                ensure!(
                    atoms.insert(id, a).is_none(),
                    "{}: duplicate atom {id}",
                    at()
                );
            }
            [id, vx, vy, vz, wx, wy, wz] if section == "vel" => {
                let id: u32 = int(id).with_context(at)?;
                let a = atoms
                    .get_mut(&id)
                    .ok_or_else(|| anyhow!("{}: velocity of unknown atom {id}", at()))?;
                a.v = num3(vx, vy, vz).with_context(at)?;
                a.omega = num3(wx, wy, wz).with_context(at)?;
                vels += 1;
            }
            o => bail!("{}: cannot parse {o:?}", at()),
        }
    }
    let n = n_atoms.ok_or_else(|| anyhow!("{name}: no atom count"))?;
    ensure!(
        atoms.len() == n,
        "{name}: {} atoms, header says {n}",
        atoms.len()
    );
    ensure!(vels == n, "{name}: {vels} velocities for {n} atoms");
    let atoms: Vec<DataAtom> = atoms.into_values().collect();
    for (k, a) in atoms.iter().enumerate() {
        ensure!(a.id as usize == k + 1, "{name}: ids must be 1..N");
    }
    Ok(atoms)
}

// ------------------------------------------------------------------ dump and history

/// One atom of a dump snapshot.
#[derive(Clone, Debug)]
struct DumpAtom {
    radius: f64,
    mass: f64,
    x: [f64; 3],
    v: [f64; 3],
    omega: [f64; 3],
    f: [f64; 3],
    torque: [f64; 3],
    /// `f_<wall>[1]` of each wall in input order.
    touches: Vec<bool>,
}

/// A dump snapshot: id → atom.
type DumpFrame = BTreeMap<u32, DumpAtom>;

/// `dump.<case>`: step → id → atom.
fn parse_dump(
    case: &str,
    walls: &[(String, WallSpec)],
) -> anyhow::Result<BTreeMap<u64, DumpFrame>> {
    let name = format!("dump.{case}");
    let txt = read(&name)?;
    let lines: Vec<&str> = txt.lines().collect();
    let mut frames = BTreeMap::new();
    let mut i = 0;
    while i < lines.len() {
        let (step, frame, used) = parse_dump_frame(&lines[i..], walls)
            .with_context(|| format!("{name}: snapshot at line {}", i + 1))?;
        frames.insert(step, frame);
        i += used;
    }
    Ok(frames)
}

/// One snapshot at the start of `lines`: (step, atoms, lines used).
fn parse_dump_frame(
    lines: &[&str],
    walls: &[(String, WallSpec)],
) -> anyhow::Result<(u64, DumpFrame, usize)> {
    let line = |k: usize| {
        lines
            .get(k)
            .copied()
            .ok_or_else(|| anyhow!("truncated snapshot"))
    };
    ensure!(line(0)? == "ITEM: TIMESTEP", "expected `ITEM: TIMESTEP`");
    let step: u64 = int(line(1)?)?;
    ensure!(
        line(2)? == "ITEM: NUMBER OF ATOMS",
        "expected `ITEM: NUMBER OF ATOMS`"
    );
    let n: usize = int(line(3)?)?;
    let cols: Vec<&str> = line(8)?
        .strip_prefix("ITEM: ATOMS ")
        .ok_or_else(|| anyhow!("expected `ITEM: ATOMS` at the 9th line"))?
        .split_whitespace()
        .collect();
    let col = |name: &str| {
        cols.iter()
            .position(|c| *c == name)
            .ok_or_else(|| anyhow!("no column {name}"))
    };
    let c3 = |a: &str, b: &str, c: &str| -> anyhow::Result<[usize; 3]> {
        Ok([col(a)?, col(b)?, col(c)?])
    };
    let (cx, cv, cw) = (
        c3("x", "y", "z")?,
        c3("vx", "vy", "vz")?,
        c3("omegax", "omegay", "omegaz")?,
    );
    let (cf, ct) = (c3("fx", "fy", "fz")?, c3("tqx", "tqy", "tqz")?);
    let cwall = walls
        .iter()
        .map(|(w, _)| col(&format!("f_{w}[1]")))
        .collect::<anyhow::Result<Vec<usize>>>()?;
    let (cid, cr, cm) = (col("id")?, col("radius")?, col("mass")?);
    let mut atoms = BTreeMap::new();
    for k in 9..9 + n {
        let v = line(k)?
            .split_whitespace()
            .map(num)
            .collect::<anyhow::Result<Vec<f64>>>()?;
        ensure!(
            v.len() == cols.len(),
            "step {step}: {} values for {} columns",
            v.len(),
            cols.len()
        );
        let g = |c: [usize; 3]| [v[c[0]], v[c[1]], v[c[2]]];
        atoms.insert(
            v[cid] as u32,
            DumpAtom {
                radius: v[cr],
                mass: v[cm],
                x: g(cx),
                v: g(cv),
                omega: g(cw),
                f: g(cf),
                torque: g(ct),
                touches: cwall.iter().map(|&c| v[c] == 1.0).collect(),
            },
        );
    }
    ensure!(atoms.len() == n, "step {step}: duplicate atom ids");
    Ok((step, atoms, 9 + n))
}

/// Shear history of one snapshot: pairs (i < j, LAMMPS ids) and, per wall, atom id → s.
#[derive(Default, Debug)]
struct HistFrame {
    pairs: BTreeMap<(u32, u32), [f64; 3]>,
    walls: BTreeMap<String, BTreeMap<u32, [f64; 3]>>,
}

/// `history.<case>`: step → history.
fn parse_history(case: &str) -> anyhow::Result<BTreeMap<u64, HistFrame>> {
    let name = format!("history.{case}");
    let txt = read(&name)?;
    let mut out: BTreeMap<u64, HistFrame> = BTreeMap::new();
    let mut step = None;
    let mut expect_step = false;
    let mut wall: Option<String> = None;
    for (ln, line) in txt.lines().enumerate() {
        let at = || format!("{name}:{}", ln + 1);
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if line == "ITEM: TIMESTEP" {
            expect_step = true;
            continue;
        }
        if expect_step {
            let s: u64 = int(line).with_context(at)?;
            out.insert(s, HistFrame::default());
            step = Some(s);
            expect_step = false;
            continue;
        }
        let h = step
            .and_then(|s| out.get_mut(&s))
            .ok_or_else(|| anyhow!("{}: data before the first ITEM: TIMESTEP", at()))?;
        if line.starts_with("ITEM: PAIR HISTORY") {
            wall = None;
            continue;
        }
        if let Some(rest) = line.strip_prefix("ITEM: WALL HISTORY ") {
            let w = rest
                .split_whitespace()
                .next()
                .ok_or_else(|| anyhow!("{}: wall history without a wall id", at()))?
                .to_string();
            h.walls.insert(w.clone(), BTreeMap::new());
            wall = Some(w);
            continue;
        }
        let t: Vec<&str> = line.split_whitespace().collect();
        match (&wall, t.as_slice()) {
            (None, [i, j, s0, s1, s2]) => {
                let (i, j): (u32, u32) = (int(i).with_context(at)?, int(j).with_context(at)?);
                ensure!(i < j, "{}: pair {i} {j} not ordered i < j", at());
                h.pairs.insert((i, j), num3(s0, s1, s2).with_context(at)?);
            }
            (Some(w), [id, s0, s1, s2]) => {
                let s = num3(s0, s1, s2).with_context(at)?;
                let id: u32 = int(id).with_context(at)?;
                h.walls.entry(w.clone()).or_default().insert(id, s);
            }
            (_, o) => bail!("{}: cannot parse {o:?}", at()),
        }
    }
    Ok(out)
}

// ------------------------------------------------------------------ building the dem-core run

/// The dem-core system of a fixture case.
fn build<const D: usize>(inp: &Input, data: &[DataAtom]) -> anyhow::Result<Simulation<D>> {
    ensure!(inp.dim == D, "dimension {} built as {D}D", inp.dim);
    let mut p = Particles::<D>::default();
    for a in data {
        if D == 2 {
            // LAMMPS dimension 2: z = vz = ωx = ωy = 0 (enforce2d keeps them so).
            ensure!(
                a.x[2] == 0.0 && a.v[2] == 0.0 && a.omega[0] == 0.0 && a.omega[1] == 0.0,
                "2D atom {} has z, vz, ωx or ωy ≠ 0",
                a.id
            );
        }
        // LAMMPS atom_style sphere: radius = 0.5·diameter, mass = density·(4π/3·r·r·r) in this
        // order (also in 2D). dem-core's `sphere_mass` groups the product differently (an ulp
        // apart at most), so the exact LAMMPS mass is set: the check compares dynamics, not the
        // mass formula; `compare` checks it bitwise against the dump.
        let r = 0.5 * a.diameter;
        p.push(Vect::<D>::from_fn(|k, _| a.x[k]), r, a.density);
        let k = p.len() - 1;
        ensure!(
            p.id[k] + 1 == a.id,
            "atom {}: dem-core id {}",
            a.id,
            p.id[k]
        );
        p.mass[k] = a.density * (4.0 * std::f64::consts::PI / 3.0 * r * r * r);
        p.v[k] = Vect::<D>::from_fn(|c, _| a.v[c]);
        p.omega[k] = Vector3::from(a.omega);
    }
    let [kn, kt, gamma_n, gamma_t, mu] = inp.pair;
    let mut config = SimConfig::<D> {
        dt: inp.dt,
        skin: inp.skin,
        gravity: Some(Gravity {
            g: Vect::<D>::from_fn(|k, _| inp.gravity[k]),
        }),
        ..Default::default()
    };
    config.contact.kn = kn;
    config.contact.kt = kt;
    config.contact.gamma_n = gamma_n;
    config.contact.gamma_t = gamma_t;
    config.contact.mu = mu;
    config.contact.limit_damping = inp.limit_damping;
    config.normal = inp.law.unwrap_or_default();
    config.check_every = 0;
    let walls = inp
        .walls
        .iter()
        .map(|(name, spec)| {
            let shape = match *spec {
                WallSpec::Plane { axis, lo } => {
                    ensure!(axis < D, "wall {name}: axis {axis} in {D}D");
                    WallShape::Plane {
                        point: Vect::<D>::from_fn(|k, _| if k == axis { lo } else { 0.0 }),
                        // Inward: particles live above `lo` (hi = NULL).
                        normal: Vect::<D>::from_fn(|k, _| if k == axis { 1.0 } else { 0.0 }),
                    }
                }
                WallSpec::ZCylinder { rc } => WallShape::Cylinder {
                    center: [0.0, 0.0],
                    radius: rc,
                    // LAMMPS zcylinder is infinite along z (its BIG = 1e20).
                    z_lo: -1.0e20,
                    z_hi: 1.0e20,
                    curvature: Curvature::Lammps,
                },
            };
            Ok(Wall {
                name: name.clone(),
                shape,
                friction: None,
                // `fix wall/gran` has no `limit_damping` in LAMMPS 2021 (it rejects the
                // keyword): the pair style's setting must not reach the walls (matters in
                // parity3d_limit).
                limit_damping: Some(false),
                remove_at: None,
                lift: None,
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    Simulation::new(config, p, walls).context("building the dem-core simulation")
}

// ------------------------------------------------------------------ comparison

/// Largest norm-wise relative error per quantity and step, plus any contact-set mismatch.
#[derive(Debug, Default)]
struct Errors {
    /// step → quantity → largest error.
    err: BTreeMap<u64, [f64; 7]>,
    /// Contact-set mismatches.
    mismatches: Vec<String>,
}

fn norm(a: &[f64]) -> f64 {
    a.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// Largest of |a − b| / max(|b|, FLOOR_FRAC · max|b|) over entries (a: dem-core, b: LAMMPS).
/// A non-finite dem-core value counts as an infinite error.
fn worst(entries: &[(Vec<f64>, Vec<f64>)]) -> f64 {
    let scale = entries.iter().map(|(_, b)| norm(b)).fold(0.0, f64::max);
    let floor = (FLOOR_FRAC * scale).max(f64::MIN_POSITIVE);
    entries
        .iter()
        .map(|(a, b)| {
            let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
            let e = norm(&d) / norm(b).max(floor);
            if e.is_nan() {
                f64::INFINITY
            } else {
                e
            }
        })
        .fold(0.0, f64::max)
}

/// Compares the current state of `sim` with LAMMPS's snapshot and history at `step`.
fn compare<const D: usize>(
    sim: &Simulation<D>,
    lmp: &DumpFrame,
    hist: &HistFrame,
    wall_names: &[String],
    rep: &mut Errors,
    step: u64,
) -> anyhow::Result<()> {
    let p = &sim.particles;
    ensure!(
        lmp.len() == p.len(),
        "step {step}: {} atoms in the dump, {} in dem-core",
        lmp.len(),
        p.len()
    );
    let idx = p.index_of();
    let at = |id: u32| -> anyhow::Result<usize> {
        id.checked_sub(1)
            .and_then(|i| idx.get(i as usize))
            .map(|&k| k as usize)
            .ok_or_else(|| anyhow!("step {step}: dump atom id {id} not in dem-core"))
    };
    // LAMMPS keeps the 3 components; dem-core D of x, v, F (z ≡ 0 in 2D, as LAMMPS's enforce2d).
    let pad =
        |v: &[f64]| -> Vec<f64> { (0..3).map(|k| v.get(k).copied().unwrap_or(0.0)).collect() };
    let mut q: [Vec<(Vec<f64>, Vec<f64>)>; 7] = Default::default();
    for (&id, b) in lmp {
        let k = at(id)?;
        // The build sets radius and mass exactly as LAMMPS does: a difference is a setup error,
        // not a measurement.
        ensure!(
            p.radius[k] == b.radius && p.mass[k] == b.mass,
            "step {step} id {id}: radius/mass ({}, {}) differ from the dump's ({}, {})",
            p.radius[k],
            p.mass[k],
            b.radius,
            b.mass
        );
        q[0].push((pad(p.x[k].as_slice()), b.x.to_vec()));
        q[1].push((pad(p.v[k].as_slice()), b.v.to_vec()));
        q[2].push((p.omega[k].as_slice().to_vec(), b.omega.to_vec()));
        q[3].push((pad(p.f[k].as_slice()), b.f.to_vec()));
        q[4].push((p.torque[k].as_slice().to_vec(), b.torque.to_vec()));
    }
    // Pair history of touching pairs (dem-core orients pairs lower id first, like LAMMPS).
    let nl = &sim.neighbors;
    let mut ours: BTreeMap<(u32, u32), Vec<f64>> = BTreeMap::new();
    for k in 0..nl.pi.len() {
        let (i, j) = (nl.pi[k] as usize, nl.pj[k] as usize);
        let rs = p.radius[i] + p.radius[j];
        if (p.x[i] - p.x[j]).norm_squared() < rs * rs {
            ours.insert((p.id[i] + 1, p.id[j] + 1), pad(nl.hist[k].as_slice()));
        }
    }
    if !ours.keys().eq(hist.pairs.keys()) {
        let only_ours = ours.keys().filter(|k| !hist.pairs.contains_key(k)).count();
        let only_theirs = hist.pairs.keys().filter(|k| !ours.contains_key(k)).count();
        rep.mismatches.push(format!(
            "step {step}: touching pairs differ ({} dem-core, {} LAMMPS; {only_ours} only in \
             dem-core, {only_theirs} only in LAMMPS)",
            ours.len(),
            hist.pairs.len()
        ));
    }
    for (key, s) in &hist.pairs {
        if let Some(a) = ours.get(key) {
            q[5].push((a.clone(), s.to_vec()));
        }
    }
    // Wall contacts: the set from geometry vs the dump's f_<wall>[1] and the history file.
    let stride = sim.wall_stride();
    let empty = BTreeMap::new();
    for (w, name) in wall_names.iter().enumerate() {
        let wall = &sim.walls[w];
        let lh = match hist.walls.get(name) {
            Some(lh) => lh,
            None => {
                rep.mismatches.push(format!(
                    "step {step} wall {name}: no history in the fixture"
                ));
                &empty
            }
        };
        for (&id, b) in lmp {
            let k = at(id)?;
            let touch = wall
                .contact(&p.x[k], p.radius[k], sim.time)
                .is_some_and(|c| c.r < p.radius[k]);
            if touch != b.touches[w] || touch != lh.contains_key(&id) {
                rep.mismatches.push(format!(
                    "step {step} id {id} wall {name}: contact dem-core {touch}, LAMMPS dump {}, \
                     history {}",
                    b.touches[w],
                    lh.contains_key(&id)
                ));
            }
            if let Some(s) = lh.get(&id) {
                q[6].push((pad(sim.wall_hist[k * stride + w].as_slice()), s.to_vec()));
            }
        }
    }
    let e = rep.err.entry(step).or_default();
    for (k, entries) in q.iter().enumerate() {
        e[k] = worst(entries);
    }
    Ok(())
}

/// Runs one case (optionally perturbed after construction) against its fixture.
fn parity_case<const D: usize>(
    case: &str,
    inp: &Input,
    perturb: Option<Perturbation>,
) -> anyhow::Result<ParityReport> {
    let data = parse_data(&inp.data_file)?;
    let dump = parse_dump(case, &inp.walls)?;
    let hist = parse_history(case)?;
    let names: Vec<String> = inp.walls.iter().map(|(n, _)| n.clone()).collect();
    let mut sim = build::<D>(inp, &data)?;
    match perturb {
        None => {}
        Some(Perturbation::FlipTangentialDamping) => {
            sim.config.contact.gamma_t = -sim.config.contact.gamma_t;
        }
        Some(Perturbation::Friction(mu)) => sim.config.contact.mu = mu,
        Some(Perturbation::HertzLaw) => sim.config.normal = NormalModel::Hertz,
    }
    let mut errs = Errors::default();
    let mut done = 0;
    for step in STEPS {
        if step == 0 {
            sim.setup();
        } else {
            sim.run(step - done)
                .with_context(|| format!("dem-core run to step {step}"))?;
        }
        done = step;
        ensure!(
            sim.step == step,
            "dem-core at step {}, not {step}",
            sim.step
        );
        let lmp = dump
            .get(&step)
            .ok_or_else(|| anyhow!("dump.{case}: no step {step}"))?;
        let h = hist
            .get(&step)
            .ok_or_else(|| anyhow!("history.{case}: no step {step}"))?;
        compare(&sim, lmp, h, &names, &mut errs, step)?;
    }
    let mut max_rel: BTreeMap<String, f64> =
        QUANTITIES.iter().map(|q| (q.to_string(), 0.0)).collect();
    let mut per_step = BTreeMap::new();
    for (&step, e) in &errs.err {
        let mut row = BTreeMap::new();
        for (k, q) in QUANTITIES.iter().enumerate() {
            row.insert(q.to_string(), e[k]);
            let m = max_rel.entry(q.to_string()).or_insert(0.0);
            *m = m.max(e[k]);
        }
        per_step.insert(step, row);
    }
    let worst = max_rel.values().copied().fold(0.0, f64::max);
    Ok(ParityReport {
        case: case.to_string(),
        particles: data.len(),
        steps: STEPS.to_vec(),
        max_rel,
        per_step,
        contact_sets_match: errs.mismatches.is_empty(),
        mismatches: errs.mismatches,
        worst,
    })
}
