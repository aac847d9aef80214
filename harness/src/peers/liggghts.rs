//! A geoflow DEM state as a LIGGGHTS-PUBLIC 3.8 run: `pair_style gran model hertz tangential
//! history [cohesion sjkr] [rolling_friction epsd2]`, `fix wall/gran model hertz … primitive`,
//! `fix gravity`, `fix viscous`, `fix nve/sphere` (+ `dimension 2`, `fix enforce2d` in 2D),
//! `units si`.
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
//!   m), `primitive type 1 xplane/yplane/zplane p` or `zcylinder R x y`; LIGGGHTS's cylinder
//!   contact takes R* = R (no curvature), geoflow's the LAMMPS −2 R_c: noted when a cylinder stays
//!   in the run;
//! - SJKR cohesion c (Pa): `cohesion sjkr` + `cohesionEnergyDensity` c, the same model
//!   (LIGGGHTS `cohesion_model_sjkr.h`: F = c A, A the intersection-circle area of the two
//!   spheres, π(R² − d²) at a wall — geoflow's `sjkr_cohesion.rs` is a transcription). In 2D the
//!   discs are spheres in a plane in both codes, so the area is the same sphere–sphere circle: 2D
//!   changes nothing. One order differs: LIGGGHTS adds the cohesion to F_n *before* the
//!   tangential model, so its Coulomb limit is μ|F_n − F_coh|; geoflow's is μ|F_n| without
//!   cohesion (noted);
//! - Stokes drag 3πηd (fluid at rest): `fix viscous` with one coefficient per atom type, the
//!   radii binned into [`DRAG_TYPES`] types as in the LAMMPS translation (the note gives the
//!   largest relative error); the material tables are then written for every type (one material);
//! - 2D: `dimension 2`, `boundary f f p`, `fix enforce2d` (LIGGGHTS runs discs this way, checked
//!   here); LIGGGHTS computes a 2D particle's mass as π r² ρ (LAMMPS 2022 as 4π/3 r³ ρ), so the
//!   data file gives the density per area ([`super::DensityBasis::Area`]) and the masses are
//!   geoflow's sphere masses; the inertia is 2/5 m r² in both (`fix nve/sphere`);
//! - soft materials: LIGGGHTS 3.8 refuses Y < 5e6 Pa in SI *and* Y < 5e7 dyn/cm² (the same
//!   5e6 Pa) in cgs (`global_properties.cpp`, measured here: "youngsModulus >= 5e7 required for
//!   CGS units"), so changing the unit system does not admit the Figure 3 material (Y ≈ 1.4 MPa);
//!   LIGGGHTS's own override, `soft_particles yes`, does, and the translation writes it (with a
//!   note) when Y < [`MIN_YOUNGS_SI`]. The run stays in SI, so every number is geoflow's.
//!
//! Refused with an error: LAMMPS-form γ's (LIGGGHTS takes e), rolling models other than EPSD2,
//! drag towards a moving fluid, per-wall friction, planes not normal to an axis.

use super::lammps::DRAG_TYPES;
use super::{data_file_with, drag_types, DemCase, DensityBasis, Translation};
use anyhow::bail;
use dem_core::contact::normal::NormalModel;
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

/// LIGGGHTS refuses Young's moduli below this in SI units (`youngsModulus >= 5e6 required`),
/// and the same modulus in cgs (5e7 dyn/cm²), unless `soft_particles yes` is given.
pub const MIN_YOUNGS_SI: f64 = 5.0e6;

/// The restitution coefficient whose damping (geoflow's `Restitution`, LIGGGHTS's `model
/// hertz`) equals LAMMPS-form γ_n damping for a contact of effective mass `m_eff` (kg), radius
/// `r_eff` (m) and overlap `delta` (m) under k_n = `kn` (Pa, Hertz form): from m_eff γ_n √(R δ)
/// = 2√(5/6) |β| √(1.5 k_n √(R δ) m_eff), |β| = γ_n √m_eff (R δ)^{1/4} / (2√(5/6) √(1.5 k_n)),
/// and e = exp(−π|β|/√(1 − β²)). The two forms scale differently with δ (δ^{1/2} and δ^{1/4}),
/// so this matches at one overlap only; the caller says which.
pub fn restitution_matching_gamma(
    gamma_n: f64,
    kn: f64,
    m_eff: f64,
    r_eff: f64,
    delta: f64,
) -> f64 {
    let beta = gamma_n * m_eff.sqrt() * (r_eff * delta).powf(0.25)
        / (2.0 * (5.0f64 / 6.0).sqrt() * (1.5 * kn).sqrt());
    (-std::f64::consts::PI * beta / (1.0 - beta * beta).max(1e-300).sqrt()).exp()
}

/// A property/global table for `ntypes` types of one material: `peratomtype` (one value per
/// type) or `peratomtypepair` (an ntypes × ntypes matrix, one row per continuation line).
fn table(s: &mut String, id: &str, name: &str, ntypes: usize, pair: bool, v: f64) {
    if pair {
        let _ = write!(
            s,
            "fix             {id} all property/global {name} peratomtypepair {ntypes}"
        );
        for _ in 0..ntypes {
            let _ = write!(s, " &\n   ");
            for _ in 0..ntypes {
                let _ = write!(s, " {v:?}");
            }
        }
        s.push('\n');
    } else {
        let _ = write!(
            s,
            "fix             {id} all property/global {name} peratomtype"
        );
        for _ in 0..ntypes {
            let _ = write!(s, " {v:?}");
        }
        s.push('\n');
    }
}

/// Translates `case` to LIGGGHTS with Poisson's ratio `nu`.
///
/// # Errors
///
/// The Hooke normal law (LIGGGHTS `model hooke` takes Y, ν, e and a characteristic velocity,
/// not k_n), LAMMPS-form damping, drag towards a moving fluid, per-wall friction, rolling models other
/// than EPSD2 and walls LIGGGHTS cannot express; each message says what and why.
pub fn translate<const D: usize>(case: &DemCase<'_, D>, nu: f64) -> anyhow::Result<Translation> {
    let sim = case.sim;
    let c = &sim.config;
    let p = &c.contact;
    let mut notes = Vec::new();
    if D != 2 && D != 3 {
        bail!("dimension {D}: the LIGGGHTS translation is 2D or 3D");
    }
    if c.normal == NormalModel::Hooke {
        bail!(
            "the scene selects the Hooke normal law (k_n = {:e} N/m); LIGGGHTS `model hooke` \
             derives its spring constant from Young's modulus, Poisson's ratio and a \
             characteristic velocity (`characteristicVelocity`), not from k_n, so it does not map \
             exactly: not translated (use the LAMMPS peer, which has gran/hooke/history)",
            p.kn
        );
    }
    let DampingModel::Restitution { e } = c.damping else {
        bail!(
            "the scene gives LAMMPS-form γ_n, γ_t; LIGGGHTS `model hertz` takes a coefficient \
             of restitution: not translated (use the LAMMPS peer, or align the damping first)"
        );
    };
    if !(e > 0.05 && e <= 1.0) {
        bail!("LIGGGHTS requires 0.05 < e ≤ 1 (`coefficientRestitution`); the scene has e = {e}");
    }
    if !(0.0..=0.5).contains(&nu) {
        bail!("Poisson's ratio ν = {nu} is outside [0, 0.5]");
    }
    let y = youngs_of(p.kn, nu);
    let soft = y < MIN_YOUNGS_SI;
    if soft {
        notes.push(format!(
            "Y = 1.5 k_n (1 − ν²) = {y:.4e} Pa is below LIGGGHTS's floor of {MIN_YOUNGS_SI:.0e} \
             Pa (in SI, and 5e7 dyn/cm² = the same in cgs): the input sets LIGGGHTS's override \
             `soft_particles yes`"
        ));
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
    let coh_kw = match &c.cohesion {
        Some(coh) => {
            notes.push(format!(
                "SJKR cohesion c = {} Pa: `cohesion sjkr`, the same model; LIGGGHTS applies its \
                 Coulomb limit to |F_n − F_coh|, geoflow to |F_n| (cohesion not included)",
                coh.energy_density
            ));
            " cohesion sjkr"
        }
        None => "",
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
    let mut types = vec![1usize; n];
    let mut drag_line = String::new();
    if let Some(drag) = &c.drag {
        if drag.fluid_velocity.norm() > 0.0 {
            bail!(
                "Stokes drag towards a moving fluid (u = {:?} m/s): LIGGGHTS `fix viscous` drags \
                 towards rest; not translated",
                drag.fluid_velocity.as_slice()
            );
        }
        let dt = drag_types(&sim.particles.radius, drag.viscosity, DRAG_TYPES);
        types = dt.types;
        let _ = write!(drag_line, "fix             drag all viscous {:?}", dt.gamma);
        for (k, sc) in dt.scales.iter().enumerate() {
            let _ = write!(drag_line, " scale {} {sc:?}", k + 2);
        }
        drag_line.push('\n');
        if !dt.scales.is_empty() {
            notes.push(format!(
                "Stokes drag 3πηd: `fix viscous` takes one coefficient per atom type, so the \
                 radii are binned into {} types (one material); largest relative error of a \
                 particle's drag coefficient {:.2} %",
                dt.scales.len() + 1,
                100.0 * dt.worst
            ));
        }
    }
    let ntypes = types.iter().copied().max().unwrap_or(1);
    let basis = if D == 2 {
        DensityBasis::Area
    } else {
        DensityBasis::Volume
    };
    let data = data_file_with(
        case,
        &types,
        &format!(
            "LIGGGHTS data file: {} (written by geoflow harness)",
            case.name
        ),
        basis,
    );
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# geoflow harness: case `{}` translated to LIGGGHTS (harness/src/peers/liggghts.rs)\n\
         # Y = 1.5 k_n (1 - nu^2) with k_n = {:?} Pa, nu = {nu}; e = {e}",
        case.name, p.kn
    );
    let _ = writeln!(s, "units           si");
    let _ = writeln!(s, "dimension       {D}");
    let _ = writeln!(s, "atom_style      granular");
    let _ = writeln!(s, "atom_modify     map array");
    let _ = writeln!(s, "boundary        f f {}", if D == 2 { "p" } else { "f" });
    let _ = writeln!(s, "newton          off");
    let _ = writeln!(s, "communicate     single vel yes");
    if soft {
        let _ = writeln!(s, "soft_particles  yes");
    }
    let _ = writeln!(s, "read_data       data.{}", case.name);
    let _ = writeln!(s, "neighbor        {:?} bin", c.skin);
    let _ = writeln!(s, "neigh_modify    delay 0");
    table(&mut s, "m1", "youngsModulus", ntypes, false, y);
    table(&mut s, "m2", "poissonsRatio", ntypes, false, nu);
    table(&mut s, "m3", "coefficientRestitution", ntypes, true, e);
    table(&mut s, "m4", "coefficientFriction", ntypes, true, p.mu);
    if let Some(m) = mu_r {
        table(&mut s, "m5", "coefficientRollingFriction", ntypes, true, m);
    }
    if let Some(coh) = &c.cohesion {
        table(
            &mut s,
            "m6",
            "cohesionEnergyDensity",
            ntypes,
            true,
            coh.energy_density,
        );
    }
    let model = format!("model hertz tangential history{coh_kw}{roll_kw}");
    let _ = writeln!(s, "pair_style      gran {model}");
    let _ = writeln!(s, "pair_coeff      * *");
    let _ = writeln!(s, "timestep        {:?}", c.dt);
    s.push_str(&super::gravity_fix(c));
    s.push_str(&drag_line);
    let schedule = case.wall_schedule()?;
    let mut removals: Vec<(u64, String)> = Vec::new();
    for (k, remove) in &schedule {
        let w = &sim.walls[*k];
        if w.friction.is_some_and(|f| f != p.mu) {
            bail!(
                "wall `{}` has its own friction; the LIGGGHTS translation uses one material",
                w.name
            );
        }
        let fid = format!("wall_{k}");
        let geom = match &w.shape {
            WallShape::Plane { point, normal } => {
                let a = (0..D).find(|&a| (normal[a].abs() - 1.0).abs() < 1e-12);
                let Some(a) = a else {
                    bail!("wall `{}`: a plane not normal to an axis", w.name);
                };
                format!("{} {:?}", ["xplane", "yplane", "zplane"][a], point[a])
            }
            WallShape::Cylinder { center, radius, .. } => {
                if D != 3 {
                    bail!("wall `{}`: a cylinder in 2D", w.name);
                }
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
    if D == 2 {
        let _ = writeln!(s, "fix             flat all enforce2d");
    }
    let (dump, steps) = super::dump_and_runs(&mut s, case, "sort id", &mut removals);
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
    use dem_core::effects::gravity::Gravity;
    use dem_core::effects::sjkr_cohesion::Sjkr;
    use dem_core::effects::stokes_drag::StokesDrag;
    use dem_core::walls::Wall;
    use dem_core::{Particles, SimConfig, Simulation, Vect};

    /// Y and k_t from the Hertz–Mindlin relations: ν = 0.3 gives k_t/k_n = 1.235 (the value
    /// issue 10 quotes), Y = 1.365 k_n; ν = 0.5 gives 1.0.
    #[test]
    fn material_mapping() {
        assert!((kt_of(1.0, 0.3) - 1.235_294_117_647_058_8).abs() < 1e-12);
        assert!((kt_of(1.0, 0.5) - 1.0).abs() < 1e-12);
        assert!((youngs_of(1.0e7, 0.3) - 1.365e7).abs() < 1e-3);
    }

    /// e from γ_n: the damping coefficients of the two forms are equal at the overlap given
    /// (checked against geoflow's `Restitution` coefficient 2√(5/6)|β|√(1.5 k_n √(Rδ) m_eff));
    /// γ_n = 0 gives e = 1.
    #[test]
    fn restitution_from_gamma_matches_the_coefficient() {
        let (gn, kn, m, r, d) = (3.0e3, 1.0e6, 16.0, 0.06, 0.004);
        let e = restitution_matching_gamma(gn, kn, m, r, d);
        let le = e.ln();
        let beta = le / (le * le + std::f64::consts::PI.powi(2)).sqrt();
        let c_rest =
            2.0 * (5.0f64 / 6.0).sqrt() * beta.abs() * (1.5 * kn * (r * d).sqrt() * m).sqrt();
        let c_lammps = m * gn * (r * d).sqrt();
        assert!(
            (c_rest - c_lammps).abs() < 1e-9 * c_lammps,
            "{c_rest} vs {c_lammps}"
        );
        assert_eq!(restitution_matching_gamma(0.0, kn, m, r, d), 1.0);
    }

    fn disc_block() -> Simulation<2> {
        let mut p = Particles::<2>::default();
        for k in 0..6 {
            let r = 0.1 + 0.01 * k as f64;
            p.push(Vect::<2>::new(0.5 * k as f64 + 0.2, 0.2), r, 2000.0);
        }
        let mut cfg = SimConfig::<2> {
            dt: 1e-4,
            ..SimConfig::default()
        };
        cfg.contact.kn = 1.0e6;
        cfg.contact.kt = kt_of(1.0e6, 0.3);
        cfg.contact.gamma_n = 0.0;
        cfg.contact.gamma_t = 0.0;
        cfg.damping = DampingModel::Restitution { e: 0.9 };
        cfg.gravity = Some(Gravity {
            g: Vect::<2>::new(0.0, -9.81),
        });
        cfg.cohesion = Some(Sjkr {
            energy_density: 800.0,
        });
        cfg.drag = Some(StokesDrag {
            viscosity: 5.0,
            fluid_velocity: Vect::<2>::zeros(),
        });
        let floor = Wall::new(
            "floor",
            WallShape::Plane {
                point: Vect::<2>::zeros(),
                normal: Vect::<2>::new(0.0, 1.0),
            },
        );
        let mut gate = Wall::new(
            "gate",
            WallShape::Plane {
                point: Vect::<2>::new(3.0, 0.0),
                normal: Vect::<2>::new(-1.0, 0.0),
            },
        );
        gate.remove_at = Some(0.0);
        Simulation::new(cfg, p, vec![floor, gate]).expect("valid")
    }

    /// The case of [`disc_block`]: its box, 0.01 s, a dump every 10 steps.
    fn disc_case(sim: &Simulation<2>) -> DemCase<'_, 2> {
        DemCase {
            name: "b".into(),
            sim,
            lo: [0.0, 0.0, -0.3],
            hi: [5.0, 5.0, 0.3],
            duration: 0.01,
            dump_every: 10,
        }
    }

    /// The Figure 3 physics in 2D: `dimension 2` + `enforce2d`, `soft_particles yes` for the
    /// 1 MPa material, SJKR on pairs and walls, binned `fix viscous`, per-area density so that
    /// LIGGGHTS's 2D mass π r² ρ is geoflow's sphere mass, and the gate (removed at t = 0) left
    /// out.
    #[test]
    fn translates_the_2d_cohesive_block() {
        let sim = disc_block();
        let case = disc_case(&sim);
        let t = translate(&case, 0.3).expect("translates");
        let i = &t.input;
        for want in [
            "dimension       2",
            "boundary        f f p",
            "soft_particles  yes",
            "pair_style      gran model hertz tangential history cohesion sjkr\n",
            "fix             flat all enforce2d",
            "fix             gravity all gravity 9.81 vector 0.0 -1.0 0.0",
            "primitive type 1 yplane 0.0",
            "fix             drag all viscous ",
        ] {
            assert!(i.contains(want), "missing `{want}` in\n{i}");
        }
        assert!(!i.contains("xplane"), "the gate is removed at t = 0: {i}");
        // The radii spread over DRAG_TYPES bins, the largest radius in the last: tables of 32
        // values and 32 × 32 (one material).
        let ny = i
            .lines()
            .find(|l| l.contains("youngsModulus peratomtype"))
            .expect("Y");
        assert_eq!(ny.matches(" 1365000.0").count(), DRAG_TYPES, "{ny}");
        let coh = i
            .lines()
            .skip_while(|l| !l.contains("cohesionEnergyDensity"))
            .take(DRAG_TYPES + 1)
            .collect::<Vec<_>>()
            .join("\n");
        assert_eq!(
            coh.matches(" 800.0").count(),
            DRAG_TYPES * DRAG_TYPES,
            "{coh}"
        );
        // Density per area: m / (π r²).
        let p = &sim.particles;
        let line = t
            .data
            .lines()
            .find(|l| l.starts_with("1 "))
            .expect("atom 1");
        let rho: f64 = line.split_whitespace().nth(3).unwrap().parse().unwrap();
        let want = p.mass[0] / (std::f64::consts::PI * p.radius[0] * p.radius[0]);
        assert!((rho - want).abs() < 1e-9 * want, "{line}");
    }

    /// LAMMPS-form damping and a moving fluid are refused, naming what does not map.
    #[test]
    fn refuses_gammas_and_moving_fluid() {
        let mut sim = disc_block();
        sim.config.damping = DampingModel::LammpsGamma;
        let case = disc_case(&sim);
        let e = translate(&case, 0.3).expect_err("γ refused").to_string();
        assert!(e.contains("restitution"), "{e}");
        let mut sim = disc_block();
        if let Some(d) = sim.config.drag.as_mut() {
            d.fluid_velocity = Vect::<2>::new(1.0, 0.0);
        }
        let case = DemCase { sim: &sim, ..case };
        let e = translate(&case, 0.3).expect_err("moving fluid").to_string();
        assert!(e.contains("moving fluid"), "{e}");
    }

    /// The Hooke law is refused (LIGGGHTS `model hooke` has no k_n to set), even with the
    /// restitution damping LIGGGHTS would otherwise take.
    #[test]
    fn refuses_the_hooke_law() {
        let mut sim = disc_block();
        sim.config.normal = NormalModel::Hooke;
        let case = disc_case(&sim);
        let e = translate(&case, 0.3)
            .expect_err("hooke refused")
            .to_string();
        assert!(e.contains("Hooke") && e.contains("model hooke"), "{e}");
    }
}
