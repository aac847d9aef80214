//! A geoflow DEM state as a LIGGGHTS-PUBLIC 3.8 run: `pair_style gran model hertz tangential
//! history [rolling_friction epsd2]`, `fix wall/gran model hertz … primitive`, `fix gravity`,
//! `fix nve/sphere`, `units si`.
//!
//! LIGGGHTS takes material properties, not spring constants. With E* = Y/(2(1 − ν²)) for two
//! grains of one material (LIGGGHTS `Yeff`), its Hertz normal force 4/3 E* √R* δ^{3/2} equals
//! ours, k_n √(R_eff δ) δ, when
//!
//! - **Y = 1.5 k_n (1 − ν²)** (exact for any ν);
//!
//! its tangential stiffness is 8 G* √(R* δ) with G* = Y/(4 (2 − ν)(1 + ν)), i.e. in our units
//!
//! - **k_t = 8 G* = 1.5 k_n · 2(1 − ν)/(2 − ν)** ([`kt_of`]): ν = 0.3 gives k_t/k_n = 1.235, and
//!   no ν in [0, 0.5] gives the paper's 2/7 (ν would be 0.89). So a geoflow run compared with
//!   LIGGGHTS must take LIGGGHTS's k_t, or the comparison mixes two tangential springs; the
//!   caller decides and the report says which;
//! - damping from the coefficient of restitution e: `coefficientRestitution`; geoflow's
//!   [`Restitution`](dem_core::contact::restitution_damping::Restitution) damping is this very
//!   model (LIGGGHTS `normal_model_hertz.h`, the √(5/6) factor), so it maps exactly; LAMMPS-form
//!   γ_n, γ_t do not exist in LIGGGHTS's `model hertz`: refused;
//! - Coulomb friction μ: `coefficientFriction`. LIGGGHTS 3.8's `tangential history` caps the
//!   *spring* force at μ|F_n| and drops the tangential damping while sliding; geoflow (as LAMMPS)
//!   caps spring + damping. A small difference during sliding only; noted;
//! - EPSD2 rolling resistance μ_r: `rolling_friction epsd2` + `coefficientRollingFriction`; the
//!   rolling stiffness k_t,lin R_eff² is the same once k_t is;
//! - walls: a wall is a grain of infinite radius and mass with the same material (R* = R, m* =
//!   m), `primitive type 1 zplane z` or `zcylinder R x y`; LIGGGHTS's cylinder contact takes R* = R
//!   (no curvature), geoflow's the LAMMPS −2 R_c: noted when a cylinder stays in the run;
//! - no SJKR here (LIGGGHTS has `cohesion sjkr`, but its Figure 3 material is below LIGGGHTS's
//!   Y ≥ 5e6 Pa floor in SI and is not translated yet): refused, as are drag and LAMMPS γ's.

use super::{data_file, DemCase, Translation};
use anyhow::bail;
use dem_core::contact::restitution_damping::DampingModel;
use dem_core::contact::rolling::RollingModel;
use dem_core::walls::WallShape;
use std::fmt::Write as _;

/// The tangential constant (Pa, our Hertz form) LIGGGHTS's Hertz–Mindlin gives for `kn` and
/// Poisson's ratio `nu`: 8 G* = 1.5 k_n · 2(1 − ν)/(2 − ν).
pub fn kt_of(kn: f64, nu: f64) -> f64 {
    1.5 * kn * 2.0 * (1.0 - nu) / (2.0 - nu)
}

/// Young's modulus (Pa) with the same Hertz normal force as `kn`: 1.5 k_n (1 − ν²).
pub fn youngs_of(kn: f64, nu: f64) -> f64 {
    1.5 * kn * (1.0 - nu * nu)
}

/// LIGGGHTS refuses Young's moduli below this in SI units (`Young's modulus is too small`).
pub const MIN_YOUNGS_SI: f64 = 5.0e6;

/// Translates `case` to LIGGGHTS with Poisson's ratio `nu`.
///
/// # Errors
///
/// LAMMPS-form damping, cohesion, drag, per-wall friction, walls LIGGGHTS cannot express, and a
/// Young's modulus below [`MIN_YOUNGS_SI`]; each message says what and why.
pub fn translate<const D: usize>(case: &DemCase<'_, D>, nu: f64) -> anyhow::Result<Translation> {
    let sim = case.sim;
    let c = &sim.config;
    let p = &c.contact;
    let mut notes = Vec::new();
    if D != 3 {
        bail!("the LIGGGHTS translation is 3D only");
    }
    let DampingModel::Restitution { e } = c.damping else {
        bail!(
            "the scene gives LAMMPS-form γ_n, γ_t; LIGGGHTS `model hertz` takes a coefficient \
             of restitution: not translated (use the LAMMPS peer)"
        );
    };
    if c.cohesion.is_some() {
        bail!("SJKR cohesion is not translated to LIGGGHTS yet");
    }
    if c.drag.is_some() {
        bail!("Stokes drag is not translated to LIGGGHTS");
    }
    if !(0.0..=0.5).contains(&nu) {
        bail!("Poisson's ratio ν = {nu} is outside [0, 0.5]");
    }
    let y = youngs_of(p.kn, nu);
    if y < MIN_YOUNGS_SI {
        bail!(
            "Y = 1.5 k_n (1 − ν²) = {y:.3e} Pa is below LIGGGHTS's floor of {MIN_YOUNGS_SI:.0e} \
             Pa in SI units; this case needs LIGGGHTS's cgs or micro unit system"
        );
    }
    let kt_l = kt_of(p.kn, nu);
    if (kt_l - p.kt).abs() > 1e-9 * p.kt.abs().max(1.0) {
        notes.push(format!(
            "tangential stiffness: LIGGGHTS's 8G* with ν = {nu} is k_t = {kt_l:.4e} Pa \
             (k_t/k_n = {:.3}); the geoflow run has k_t = {:.4e} Pa (k_t/k_n = {:.3})",
            kt_l / p.kn,
            p.kt,
            p.kt / p.kn
        ));
    }
    notes.push(
        "sliding: LIGGGHTS 3.8 caps the tangential spring force at μ|F_n| and drops the \
         tangential damping while sliding; geoflow (as LAMMPS) caps spring + damping"
            .into(),
    );
    let (roll_kw, mu_r) = match c.rolling {
        None => (String::new(), None),
        Some(RollingModel::Epsd2 { mu_r }) => (" rolling_friction epsd2".to_string(), Some(mu_r)),
        Some(other) => bail!("rolling model {other:?} is not translated to LIGGGHTS (only EPSD2)"),
    };
    if p.limit_damping {
        notes.push(
            "limit_damping: LIGGGHTS's `limitForce` is off by default and not set here".into(),
        );
    }
    let n = sim.particles.len();
    if n == 0 {
        bail!("case `{}` has no particles", case.name);
    }
    let types = vec![1usize; n];
    let data = data_file(
        case,
        &types,
        &format!(
            "LIGGGHTS data file: {} (written by geoflow harness)",
            case.name
        ),
    );
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# geoflow harness: case `{}` translated to LIGGGHTS (harness/src/peers/liggghts.rs)\n\
         # Y = 1.5 k_n (1 - nu^2) with k_n = {:?} Pa, nu = {nu}; e = {e}",
        case.name, p.kn
    );
    for line in [
        "units           si",
        "atom_style      granular",
        "atom_modify     map array",
        "boundary        f f f",
        "newton          off",
        "communicate     single vel yes",
    ] {
        let _ = writeln!(s, "{line}");
    }
    let _ = writeln!(s, "read_data       data.{}", case.name);
    let _ = writeln!(s, "neighbor        {:?} bin", c.skin);
    let _ = writeln!(s, "neigh_modify    delay 0");
    let _ = writeln!(
        s,
        "fix             m1 all property/global youngsModulus peratomtype {y:?}"
    );
    let _ = writeln!(
        s,
        "fix             m2 all property/global poissonsRatio peratomtype {nu:?}"
    );
    let _ = writeln!(
        s,
        "fix             m3 all property/global coefficientRestitution peratomtypepair 1 {e:?}"
    );
    let _ = writeln!(
        s,
        "fix             m4 all property/global coefficientFriction peratomtypepair 1 {:?}",
        p.mu
    );
    if let Some(m) = &mu_r {
        let _ = writeln!(
            s,
            "fix             m5 all property/global coefficientRollingFriction peratomtypepair 1 {m:?}"
        );
    }
    let model = format!("model hertz tangential history{roll_kw}");
    let _ = writeln!(s, "pair_style      gran {model}");
    let _ = writeln!(s, "pair_coeff      * *");
    let _ = writeln!(s, "timestep        {:?}", c.dt);
    if let Some(g) = &c.gravity {
        let mag = g.g.norm();
        if mag > 0.0 {
            let _ = writeln!(
                s,
                "fix             gravity all gravity {mag:?} vector {:?} {:?} {:?}",
                g.g[0] / mag,
                g.g[1] / mag,
                g.g[2] / mag
            );
        }
    }
    let schedule = case.wall_schedule()?;
    let mut removals: Vec<(u64, String)> = Vec::new();
    for (k, remove) in &schedule {
        let w = &sim.walls[*k];
        if w.friction.is_some_and(|f| f != p.mu) {
            bail!(
                "wall `{}` has its own friction; the LIGGGHTS translation uses one material type",
                w.name
            );
        }
        let fid = format!("wall_{k}");
        let geom = match &w.shape {
            WallShape::Plane { point, normal } => {
                let a = (0..3).find(|&a| (normal[a].abs() - 1.0).abs() < 1e-12);
                let Some(a) = a else {
                    bail!("wall `{}`: a plane not normal to an axis", w.name);
                };
                format!("{} {:?}", ["xplane", "yplane", "zplane"][a], point[a])
            }
            WallShape::Cylinder { center, radius, .. } => {
                notes.push(format!(
                    "wall `{}`: LIGGGHTS's cylinder contact takes R* = R (no curvature), \
                     geoflow's the LAMMPS −2 R_c; LIGGGHTS's zcylinder is infinite in z",
                    w.name
                ));
                format!("zcylinder {radius:?} {:?} {:?}", center[0], center[1])
            }
        };
        let _ = writeln!(
            s,
            "fix             {fid} all wall/gran {model} primitive type 1 {geom}"
        );
        if let Some(step) = remove {
            removals.push((*step, fid));
        }
    }
    let _ = writeln!(s, "fix             integrate all nve/sphere");
    let dump = format!("dump.{}", case.name);
    let _ = writeln!(
        s,
        "dump            d all custom {} {dump} id radius x y z vx vy vz",
        case.dump_every.clamp(1, i32::MAX as u64)
    );
    let _ = writeln!(s, "dump_modify     d sort id");
    let steps = case.steps();
    let _ = writeln!(s, "thermo_style    custom step atoms ke");
    let _ = writeln!(s, "thermo_modify   lost ignore norm no");
    let _ = writeln!(s, "thermo          {}", (steps / 20).max(1));
    super::removal_runs(&mut s, &mut removals, steps);
    Ok(Translation {
        input: s,
        data,
        notes,
        dump,
        steps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Y and k_t from the Hertz–Mindlin relations: ν = 0.3 gives k_t/k_n = 1.235 (the value
    /// issue 10 quotes), Y = 1.365 k_n; ν = 0.5 gives 1.0.
    #[test]
    fn material_mapping() {
        assert!((kt_of(1.0, 0.3) - 1.235_294_117_647_058_8).abs() < 1e-12);
        assert!((kt_of(1.0, 0.5) - 1.0).abs() < 1e-12);
        assert!((youngs_of(1.0e7, 0.3) - 1.365e7).abs() < 1e-3);
    }
}
