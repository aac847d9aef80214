//! YADE (Debian `yade`, 2023.02a) with Hertz–Mindlin (`Ip2_FrictMat_FrictMat_MindlinPhys` +
//! `Law2_ScGeom_MindlinPhys_Mindlin`): what maps onto geoflow's contact law, what does not, and
//! why `harness column --peers` does not run YADE ([`not_run_reason`]).
//!
//! Sources: the class reference, <https://yade-dem.org/doc/yade.wrapper.html#yade.wrapper.Ip2_FrictMat_FrictMat_MindlinPhys>
//! and <https://yade-dem.org/doc/yade.wrapper.html#yade.wrapper.Law2_ScGeom_MindlinPhys_Mindlin>,
//! and their code, `pkg/dem/HertzMindlin.cpp` and `pkg/common/Ig2_Wall_Sphere_ScGeom` (in
//! `pkg/dem/Ig2_Facet_Sphere_ScGeom.cpp`). With E* = E/(2(1 − ν²)) for one material, G =
//! E/(2(1 + ν)) and R = R_i R_j/(R_i + R_j):
//!
//! | term | YADE | geoflow (LAMMPS/LIGGGHTS form) | maps? |
//! |---|---|---|---|
//! | normal spring | F_n = k_no δ^{3/2}, k_no = 4/3 E* √R | k_n √(R δ) δ | yes, E* = 3 k_n/4 (Y = 1.5 k_n (1 − ν²), as LIGGGHTS) |
//! | tangential spring | **incremental**: F_s ← rot(F_s) − k_s(δ) v_s Δt, k_s = k_so √δ = 4G √(Rδ)/(2 − ν) | **total spring**: F_t = −k_t √(R δ) s, s the accumulated slip | **no**: the stiffness equals LIGGGHTS's 8G* √(Rδ), but YADE applies the stiffness of each step to that step's slip only, geoflow the current stiffness to the whole slip; they agree only while δ stays constant |
//! | damping (`betan`, `betas`) | c_n = 2 β_n √(m̄ · 3/2 k_no √δ), c_s = 2 β_s √(m̄ k_s) | restitution: c_n = 2√(5/6)\|β(e)\| √(m̄ S_n), c_t = 2√(5/6)\|β(e)\| √(m̄ S_t) | yes, β_n = β_s = √(5/6)\|β(e)\| (S_n = 2E*√(Rδ) = 3/2 k_no √δ, S_t = k_s); the `en`/`es` route sets c_s = c_n instead (10 % above geoflow's c_t at ν = 0.3) |
//! | Coulomb | spring capped at μ\|F_n\| (damping included), no shear damping while sliding | spring + damping capped | as far as LIGGGHTS 3.8 (noted there) |
//! | torque lever | R_i − δ/2 (force at the contact point) | R_i | no (a δ/2R difference) |
//! | sphere–wall (`utils.wall`) | R_eff = R/2 (`radius1 = radius2 = R`) | R_eff = R | **no**: the floor's normal and tangential springs are √2 softer in YADE |
//! | rolling resistance | `krot`/`ktwist`/`eta`: an incremental bending spring capped at η R̄ \|F_n\| | EPSD2 (k_r from k_t, μ_r) | no (set 2's μ_r has no YADE equivalent) |
//! | integration | `NewtonIntegrator` leapfrog; `damping` must be 0 (default 0.2 is non-physical local damping) | velocity Verlet | yes (the same positions) |
//!
//! Issue 10 runs a peer where its law maps exactly for the normal and tangential springs (a
//! remaining difference in damping form being stated). YADE's does not, twice: its tangential
//! spring is incremental, and its wall contact halves R_eff. [`probe_script`] measures both on
//! the installed YADE (`harness peers check` lists it; `harness column --peers` runs the probe
//! and reports the numbers beside the reason): the shear force after a 4× overlap increase at
//! fixed tangential slip (geoflow's total spring: × 2 = √4; YADE: × 1), and the overlap of a
//! sphere resting on a wall (R_eff/R = 0.5 in YADE, 1 in geoflow). A YADE run of the column
//! would compare two tangential laws and two floors, so the comparison's D99 criterion would
//! test the law difference, not the translation; it is not run.

use super::{find, missing, run_program, write_in, Peer};
use anyhow::{bail, Context};
use std::path::Path;

/// What the probe measured on the installed YADE.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Probe {
    /// Shear force at fixed tangential slip after the overlap grew 4×, over the force before
    /// (geoflow's total spring: 2; YADE's incremental spring: 1).
    pub shear_ratio: f64,
    /// Overlap growth of the probe (close to 4).
    pub overlap_ratio: f64,
    /// R_eff / R of a sphere–wall contact implied by the resting overlap (geoflow: 1).
    pub wall_reff_ratio: f64,
    /// R_eff / (R/2) of two equal spheres (1 in both codes: a check of the probe itself).
    pub pair_reff_ratio: f64,
}

/// The probe: a YADE script of two experiments on Hertz–Mindlin (E = 10 MPa, ν = 0.3, R = 4 mm,
/// ρ = 2650 kg/m³, the column's grain):
/// 1. two spheres, one fixed, the other driven at prescribed velocities: pressed to δ₁ = 10 µm,
///    sheared by 2 µm, pressed on to 4 δ₁ without shear; the shear force before and after;
/// 2. a sphere on a wall and a sphere on a fixed sphere under gravity with damping `betan` =
///    `betas` = 0.5 until at rest; the overlaps give R_eff from m g = 4/3 E* √R_eff δ^{3/2}.
///
/// It prints one line `PROBE key value …`, and writes it to `probe.out`, for [`parse_probe`].
pub fn probe_script() -> String {
    r#"# geoflow harness (harness/src/peers/yade.rs): what YADE's Hertz-Mindlin computes
import math
E, nu, R, rho, g = 1.0e7, 0.3, 0.004, 2650.0, 9.81
mat = O.materials.append(FrictMat(young=E, poisson=nu, density=rho, frictionAngle=math.atan(10.0)))
law = [Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()]
# 1. tangential spring: shear at d1, then press to 4 d1 at fixed slip
a = O.bodies.append(utils.sphere((0, 0, 0), R, material=mat, fixed=True))
b = O.bodies.append(utils.sphere((0, 0, 2*R), R, material=mat))
O.bodies[b].state.blockedDOFs = 'xyzXYZ'
O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()]),
  InteractionLoop(law, [Ip2_FrictMat_FrictMat_MindlinPhys()], [Law2_ScGeom_MindlinPhys_Mindlin()]),
  NewtonIntegrator(damping=0.0, gravity=(0, 0, 0))]
O.dt = 1e-6
d1, us, n = 1e-5, 2e-6, 1000
st = O.bodies[b].state
def drive(vx, vz):
    st.vel = Vector3(vx, 0, vz)
    O.run(n, True)
drive(0, -d1/(n*O.dt))
drive(us/(n*O.dt), 0)
i = O.interactions[a, b]
f1, p1 = i.phys.shearForce.norm(), i.geom.penetrationDepth
drive(0, -3*d1/(n*O.dt))
i = O.interactions[a, b]
f2, p2 = i.phys.shearForce.norm(), i.geom.penetrationDepth
# 2. resting overlaps: sphere on a wall, sphere on a fixed sphere
O.reset()
mat = O.materials.append(FrictMat(young=E, poisson=nu, density=rho, frictionAngle=math.atan(0.5)))
O.bodies.append(utils.wall(0.0, axis=2, sense=1, material=mat))
s = O.bodies.append(utils.sphere((0, 0, R), R, material=mat))
c = O.bodies.append(utils.sphere((1, 0, R), R, material=mat, fixed=True))
t = O.bodies.append(utils.sphere((1, 0, 3*R), R, material=mat))
O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()]),
  InteractionLoop(law, [Ip2_FrictMat_FrictMat_MindlinPhys(betan=0.5, betas=0.5)], [Law2_ScGeom_MindlinPhys_Mindlin()]),
  NewtonIntegrator(damping=0.0, gravity=(0, 0, -g))]
O.dt = 2e-6
O.run(20000, True)
m = O.bodies[s].state.mass
Es = E/(2*(1 - nu*nu))
def reff(delta):
    return (m*g/(4.0/3.0*Es*delta**1.5))**2
dw = R - O.bodies[s].state.pos[2]
dp = 2*R - (O.bodies[t].state.pos[2] - O.bodies[c].state.pos[2])
line = ("PROBE shear_ratio %.12e overlap_ratio %.12e wall_reff_ratio %.12e pair_reff_ratio %.12e" %
        (f2/f1, p2/p1, reff(dw)/R, reff(dp)/(R/2)))
print(line)
open("probe.out", "w").write(line + "\n")
"#
    .to_string()
}

/// Reads the `PROBE …` line of the probe's output.
///
/// # Errors
///
/// No such line, or a key missing or not a number (the message quotes the line).
pub fn parse_probe(out: &str) -> anyhow::Result<Probe> {
    let line = out
        .lines()
        .find(|l| l.starts_with("PROBE "))
        .context("the YADE probe printed no `PROBE` line")?;
    let w: Vec<&str> = line.split_whitespace().collect();
    let get = |key: &str| -> anyhow::Result<f64> {
        let k = w
            .iter()
            .position(|&x| x == key)
            .with_context(|| format!("`{key}` missing in `{line}`"))?;
        w.get(k + 1)
            .and_then(|v| v.parse::<f64>().ok())
            .filter(|v| v.is_finite())
            .with_context(|| format!("`{key}` has no finite value in `{line}`"))
    };
    Ok(Probe {
        shear_ratio: get("shear_ratio")?,
        overlap_ratio: get("overlap_ratio")?,
        wall_reff_ratio: get("wall_reff_ratio")?,
        pair_reff_ratio: get("pair_reff_ratio")?,
    })
}

/// Runs [`probe_script`] with the installed YADE (`yade -n -x`, no GUI, exit at the end) in
/// `dir`, which it creates; a few seconds.
///
/// # Errors
///
/// YADE missing, failing, or printing no probe line.
pub fn run_probe(dir: &Path) -> anyhow::Result<Probe> {
    let info = find(Peer::Yade);
    let program = info.program.with_context(|| missing(Peer::Yade))?;
    std::fs::create_dir_all(dir)?;
    write_in(dir, "probe.py", &probe_script())?;
    run_program(&program, &["-n", "-x", "probe.py"], dir, 1, "probe.log")
        .context("running the YADE Hertz–Mindlin probe")?;
    // The script writes its line to probe.out too (`run_program` keeps only a failure's output).
    let out = std::fs::read_to_string(dir.join("probe.out")).unwrap_or_default();
    if out.is_empty() {
        bail!("the YADE probe wrote no probe.out in {}", dir.display());
    }
    parse_probe(&out)
}

/// Why the column is not run in YADE, with the probe's numbers when it ran.
pub fn not_run_reason(probe: Option<&Probe>) -> String {
    let mut s = String::from(
        "YADE: not run, because its Hertz–Mindlin law (`Ip2_FrictMat_FrictMat_MindlinPhys` + \
         `Law2_ScGeom_MindlinPhys_Mindlin`) does not map onto geoflow's for the springs: (1) its \
         tangential spring is incremental, F_s ← F_s − k_s(δ) v_s Δt with k_s = 4G√(Rδ)/(2 − ν), \
         where geoflow (LAMMPS, LIGGGHTS) applies the current stiffness to the whole slip, \
         F_t = −k_t √(Rδ) s; (2) its sphere–wall contact takes R_eff = R/2 (geoflow: R), so the \
         floor is √2 softer; also its torque lever is R − δ/2 and it has no EPSD2 rolling \
         resistance. Its normal spring (k_no = 4/3 E*√R) and damping (`betan` = `betas` = \
         √(5/6)|β(e)|) would map. See harness/src/peers/yade.rs and docs/peers.md.",
    );
    if let Some(p) = probe {
        s.push_str(&format!(
            " Measured on the installed YADE: at fixed slip, a {:.2}× overlap increase changes \
             the shear force by ×{:.3} (geoflow's total spring: ×{:.3}); a sphere resting on a \
             wall implies R_eff/R = {:.4} (two spheres: R_eff/(R/2) = {:.4}).",
            p.overlap_ratio,
            p.shear_ratio,
            p.overlap_ratio.sqrt(),
            p.wall_reff_ratio,
            p.pair_reff_ratio
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_probe_line() {
        let out = "noise\nPROBE shear_ratio 1.0058 overlap_ratio 3.997 wall_reff_ratio 0.5 pair_reff_ratio 1.0\n";
        let p = parse_probe(out).expect("parses");
        assert_eq!(p.shear_ratio, 1.0058);
        assert_eq!(p.wall_reff_ratio, 0.5);
        let e = parse_probe("PROBE shear_ratio nan")
            .expect_err("bad")
            .to_string();
        assert!(e.contains("shear_ratio"), "{e}");
        assert!(parse_probe("nothing").is_err());
    }

    #[test]
    fn reason_names_both_terms_and_the_numbers() {
        let r = not_run_reason(None);
        assert!(r.starts_with("YADE: not run, because"));
        assert!(
            r.contains("incremental") && r.contains("R_eff = R/2"),
            "{r}"
        );
        let p = Probe {
            shear_ratio: 1.006,
            overlap_ratio: 4.0,
            wall_reff_ratio: 0.5,
            pair_reff_ratio: 1.0,
        };
        assert!(not_run_reason(Some(&p)).contains("×2.000"));
    }
}
