//! A geoflow DEM state as a LAMMPS run: `pair_style gran/hertz/history` + `fix wall/gran
//! hertz/history` + `fix gravity` + `fix nve/sphere` (+ `fix enforce2d` in 2D, `fix viscous`
//! for Stokes drag), `units si`.
//!
//! The mapping is exact where the models are the same — which the golden parity fixtures of
//! `data/fixtures/lammps/` show to round-off for this very command set (`harness verify`):
//!
//! | geoflow | LAMMPS 2021 |
//! |---|---|
//! | k_n, k_t (Pa, LAMMPS Hertz form), γ_n, γ_t (1/(m·s)), μ | `gran/hertz/history Kn Kt gamma_n gamma_t xmu 1` |
//! | the Hooke law (`normal = "hooke"`): k_n, k_t (N/m), γ_n, γ_t (1/s) | `gran/hooke/history …` and `fix wall/gran hooke/history …` (fixtures `parity*_hooke`) |
//! | `limit_damping` (pair) | `limit_damping` keyword of the pair style |
//! | floor/plane wall with normal ±x, ±y, ±z | `fix wall/gran hertz/history … xplane/yplane/zplane lo hi` |
//! | vertical cylinder on the z axis, [`Curvature::Lammps`] | `… zcylinder R` (infinite in z) |
//! | wall removed at t (`remove_at`) | `run` to that step, `unfix`, `run` on |
//! | gravity g | `fix gravity |g| vector gx gy gz` |
//! | Stokes drag 3πηd (u = 0) | `fix viscous 3πη d_ref scale t d_t/d_ref` per type: the radii are binned into types ([`DRAG_TYPES`]), the note gives the largest relative error |
//! | neighbour skin, rebuild on half-skin travel | `neighbor skin bin`, `neigh_modify delay 0 every 1 check yes` |
//!
//! What does not map, and what the translation does ([`Translation::notes`] for the report):
//! - SJKR cohesion: LAMMPS 2021 has none (its `pair granular` JKR takes a surface energy) — the
//!   LAMMPS run is without cohesion and the note says so;
//! - rolling resistance (EPSD2/CDT) and restitution damping: not in `gran/hertz/history`
//!   (LAMMPS 2021 `pair granular` has `rolling sds` and other damping forms, different models) —
//!   refused with an error, so that nobody compares two different laws unknowingly;
//! - walls with `limit_damping`: `fix wall/gran` in LAMMPS 2021 rejects the keyword — noted;
//! - a lifted wall, a plane not normal to an axis, a cylinder off the z axis or with the exact
//!   concave-contact radius: refused with an error naming the wall.
//!
//! Contact histories start at zero in LAMMPS (a data file carries none): a comparison must start
//! geoflow from the same state, histories cleared (see `column_peers`).

use super::{data_file, DemCase, Translation};
use anyhow::bail;
use dem_core::contact::normal::NormalModel;
use dem_core::contact::restitution_damping::DampingModel;
use dem_core::walls::{Curvature, WallShape};
use std::fmt::Write as _;

/// Types the radii are binned into when Stokes drag needs a per-type coefficient.
pub const DRAG_TYPES: usize = 32;

/// Translates `case` to LAMMPS.
///
/// # Errors
///
/// Physics `gran/hertz/history` (or, for a Hooke scene, `gran/hooke/history`) does not have
/// (rolling resistance, restitution damping, a moving fluid for the drag) and walls it cannot
/// express; each message names what and why.
pub fn translate<const D: usize>(case: &DemCase<'_, D>) -> anyhow::Result<Translation> {
    let sim = case.sim;
    let c = &sim.config;
    let p = &c.contact;
    let mut notes = Vec::new();
    // The pair style and wall style of the scene's normal law; the same command set otherwise.
    let (pair_style, wall_style) = match c.normal {
        NormalModel::Hertz => ("gran/hertz/history", "hertz/history"),
        NormalModel::Hooke => ("gran/hooke/history", "hooke/history"),
    };
    if let Some(r) = &c.rolling {
        bail!(
            "LAMMPS {pair_style} has no rolling resistance (the scene selects {r:?}); \
             LAMMPS 2021 `pair granular` offers `rolling sds`, a different model: not translated"
        );
    }
    if let DampingModel::Restitution { e } = c.damping {
        bail!(
            "the scene gives damping as a restitution coefficient (e = {e}); LAMMPS \
             {pair_style} takes γ_n, γ_t ({}): not translated",
            c.normal.gamma_unit()
        );
    }
    if let Some(coh) = &c.cohesion {
        notes.push(format!(
            "SJKR cohesion (c = {} Pa) is not in LAMMPS 2021 (its JKR takes a surface energy): \
             the LAMMPS run has no cohesion",
            coh.energy_density
        ));
    }
    let n = sim.particles.len();
    if n == 0 {
        bail!("case `{}` has no particles", case.name);
    }
    // Types: one, or radius bins for the drag.
    let mut types = vec![1usize; n];
    let mut drag_lines = String::new();
    if let Some(drag) = &c.drag {
        if drag.fluid_velocity.norm() > 0.0 {
            bail!(
                "Stokes drag towards a moving fluid (u = {:?} m/s): LAMMPS `fix viscous` drags \
                 towards rest; not translated",
                drag.fluid_velocity.as_slice()
            );
        }
        let r = &sim.particles.radius;
        let (rmin, rmax) = r
            .iter()
            .fold((f64::MAX, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        let bins = if rmax > rmin { DRAG_TYPES } else { 1 };
        let width = (rmax - rmin) / bins as f64;
        let mut worst = 0.0f64;
        let centre = |t: usize| rmin + (t as f64 + 0.5) * width;
        for (k, &rk) in r.iter().enumerate() {
            let t = if bins == 1 {
                0
            } else {
                (((rk - rmin) / width) as usize).min(bins - 1)
            };
            types[k] = t + 1;
            let rc = if bins == 1 { rk } else { centre(t) };
            worst = worst.max((rc - rk).abs() / rk);
        }
        let d_ref = if bins == 1 {
            2.0 * rmin
        } else {
            2.0 * centre(0)
        };
        let gamma = 3.0 * std::f64::consts::PI * drag.viscosity * d_ref;
        let _ = write!(drag_lines, "fix             drag all viscous {gamma:?}");
        for t in 1..bins {
            let _ = write!(drag_lines, " scale {} {:?}", t + 1, centre(t) / centre(0));
        }
        drag_lines.push('\n');
        if bins > 1 {
            notes.push(format!(
                "Stokes drag 3πηd: `fix viscous` takes one coefficient per atom type, so the \
                 radii are binned into {bins} types; largest relative error of a particle's \
                 drag coefficient {:.2} %",
                100.0 * worst
            ));
        }
    }
    let ntypes = types.iter().copied().max().unwrap_or(1);
    let data = data_file(
        case,
        &types,
        &format!(
            "LAMMPS data file: {} (written by geoflow harness)",
            case.name
        ),
    );

    let mut s = String::new();
    let _ = writeln!(
        s,
        "# geoflow harness: case `{}` translated to LAMMPS (harness/src/peers/lammps.rs)\n\
         # Run: lmp -in in.{} (or mpirun -np N lmp -in in.{})",
        case.name, case.name, case.name
    );
    let (gn, gt) = (p.gamma_n, p.gamma_t);
    let _ = writeln!(s, "units           si");
    let _ = writeln!(s, "dimension       {D}");
    let _ = writeln!(s, "atom_style      sphere");
    let _ = writeln!(s, "atom_modify     map array");
    let _ = writeln!(s, "boundary        f f {}", if D == 2 { "p" } else { "f" });
    let _ = writeln!(s, "newton          off");
    let _ = writeln!(s, "comm_modify     vel yes");
    let _ = writeln!(s, "read_data       data.{}", case.name);
    let _ = writeln!(s, "neighbor        {:?} bin", c.skin);
    let _ = writeln!(s, "neigh_modify    delay 0 every 1 check yes");
    let limit = if p.limit_damping {
        " limit_damping"
    } else {
        ""
    };
    let _ = writeln!(
        s,
        "pair_style      {pair_style} {:?} {:?} {gn:?} {gt:?} {:?} 1{limit}",
        p.kn, p.kt, p.mu
    );
    let _ = writeln!(s, "pair_coeff      * *");
    let _ = writeln!(s, "fix             integrate all nve/sphere");
    if D == 2 {
        let _ = writeln!(s, "fix             flat all enforce2d");
    }
    s.push_str(&super::gravity_fix(c));
    s.push_str(&drag_lines);
    let schedule = case.wall_schedule()?;
    let mut removals: Vec<(u64, String)> = Vec::new();
    for (k, remove) in &schedule {
        let w = &sim.walls[*k];
        let fid = format!("wall_{k}");
        let mu = w.friction.unwrap_or(p.mu);
        if w.limit_damping.unwrap_or(p.limit_damping) {
            notes.push(format!(
                "wall `{}` has limit_damping; LAMMPS 2021 `fix wall/gran` rejects the keyword: \
                 the LAMMPS wall does not clip its damping",
                w.name
            ));
        }
        let geom = match &w.shape {
            WallShape::Plane { point, normal } => {
                let axis = (0..D).find(|&a| (normal[a].abs() - 1.0).abs() < 1e-12);
                let Some(a) = axis else {
                    bail!(
                        "wall `{}`: a plane with normal {:?} is not normal to an axis; LAMMPS \
                         `fix wall/gran` planes are xplane/yplane/zplane",
                        w.name,
                        normal.as_slice()
                    );
                };
                let name = ["xplane", "yplane", "zplane"][a];
                if normal[a] > 0.0 {
                    format!("{name} {:?} NULL", point[a])
                } else {
                    format!("{name} NULL {:?}", point[a])
                }
            }
            WallShape::Cylinder {
                center,
                radius,
                curvature,
                ..
            } => {
                if D != 3 {
                    bail!("wall `{}`: a cylinder in 2D", w.name);
                }
                if center[0] != 0.0 || center[1] != 0.0 {
                    bail!(
                        "wall `{}`: LAMMPS 2021 `zcylinder` is on the z axis; this one is at \
                         ({}, {}) m",
                        w.name,
                        center[0],
                        center[1]
                    );
                }
                if *curvature != Curvature::Lammps {
                    bail!(
                        "wall `{}` uses the exact concave-contact radius; LAMMPS 2021 uses \
                         r_wall = −2 R_c (`curvature = \"lammps\"` in the scene)",
                        w.name
                    );
                }
                notes.push(format!(
                    "wall `{}`: LAMMPS's zcylinder is infinite in z, geoflow's has ends",
                    w.name
                ));
                format!("zcylinder {radius:?}")
            }
        };
        let _ = writeln!(
            s,
            "fix             {fid} all wall/gran {wall_style} {:?} {:?} {gn:?} {gt:?} {mu:?} 1 {geom}",
            p.kn, p.kt
        );
        if let Some(step) = remove {
            removals.push((*step, fid));
        }
    }
    let _ = writeln!(s, "timestep        {:?}", c.dt);
    let (dump, steps) = super::dump_and_runs(
        &mut s,
        case,
        "sort id time yes format float %.10g",
        &mut removals,
    );
    if ntypes > 1 {
        let _ = writeln!(s, "# {ntypes} atom types: radius bins for fix viscous");
    }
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
    use dem_core::walls::Wall;
    use dem_core::{Particles, SimConfig, Simulation, Vect};

    fn small() -> Simulation<3> {
        let mut p = Particles::<3>::default();
        for k in 0..4 {
            p.push(
                Vect::<3>::new(0.0, 0.0, 0.003 + 0.0061 * k as f64),
                0.003,
                2650.0,
            );
        }
        let mut cfg = SimConfig::<3> {
            dt: 1e-5,
            ..SimConfig::default()
        };
        cfg.gravity = Some(Gravity {
            g: Vect::<3>::new(0.0, 0.0, -9.81),
        });
        let floor = Wall::new(
            "floor",
            WallShape::Plane {
                point: Vect::<3>::zeros(),
                normal: Vect::<3>::new(0.0, 0.0, 1.0),
            },
        );
        let mut tube = Wall::new(
            "tube",
            WallShape::Cylinder {
                center: [0.0, 0.0],
                radius: 0.01,
                z_lo: 0.0,
                z_hi: 0.1,
                curvature: Curvature::Lammps,
            },
        );
        tube.remove_at = Some(0.001);
        Simulation::new(cfg, p, vec![floor, tube]).expect("valid")
    }

    /// The translation writes the commands the parity fixtures validate, with the scene's
    /// numbers, and schedules the tube's removal as run/unfix/run.
    #[test]
    fn translates_walls_gravity_and_removal() {
        let sim = small();
        let case = DemCase {
            name: "t".into(),
            sim: &sim,
            lo: [-0.1, -0.1, 0.0],
            hi: [0.1, 0.1, 0.1],
            duration: 0.002,
            dump_every: 10,
        };
        let t = translate(&case).expect("translates");
        let i = &t.input;
        assert!(
            i.contains("pair_style      gran/hertz/history 10000000.0 2860000.0 0.1 0.05 0.5 1"),
            "{i}"
        );
        assert!(i.contains("zplane 0.0 NULL"), "{i}");
        assert!(i.contains("zcylinder 0.01"), "{i}");
        assert!(
            i.contains("fix             gravity all gravity 9.81 vector 0.0 0.0 -1.0"),
            "{i}"
        );
        // remove_at 1 ms = step 100 of 200.
        let runs: Vec<&str> = i
            .lines()
            .filter(|l| l.starts_with("run") || l.starts_with("unfix"))
            .collect();
        assert_eq!(
            runs,
            [
                "run             100",
                "unfix           wall_1",
                "run             100"
            ]
        );
        assert_eq!(t.data.matches(" 2650").count(), 4, "{}", t.data);
        assert!(t.data.starts_with("LAMMPS data file"));
    }

    /// A Hooke scene is written as `gran/hooke/history` (pair and walls), the same numbers in
    /// N/m and 1/s — the command set of the `parity*_hooke` fixtures.
    #[test]
    fn translates_the_hooke_law() {
        let mut sim = small();
        sim.config.normal = NormalModel::Hooke;
        let case = DemCase {
            name: "t".into(),
            sim: &sim,
            lo: [-0.1, -0.1, 0.0],
            hi: [0.1, 0.1, 0.1],
            duration: 0.002,
            dump_every: 10,
        };
        let i = translate(&case).expect("translates").input;
        assert!(
            i.contains("pair_style      gran/hooke/history 10000000.0 2860000.0 0.1 0.05 0.5 1"),
            "{i}"
        );
        assert!(i.contains("wall/gran hooke/history"), "{i}");
        assert!(!i.contains("hertz"), "{i}");
    }

    /// Physics gran/hertz/history does not have is refused, not silently dropped.
    #[test]
    fn refuses_rolling_and_restitution() {
        let mut sim = small();
        sim.config.rolling = Some(dem_core::contact::rolling::RollingModel::Epsd2 { mu_r: 0.1 });
        let case = DemCase {
            name: "t".into(),
            sim: &sim,
            lo: [-0.1, -0.1, 0.0],
            hi: [0.1, 0.1, 0.1],
            duration: 0.001,
            dump_every: 10,
        };
        let e = translate(&case).expect_err("rolling refused").to_string();
        assert!(e.contains("rolling"), "{e}");
        let mut sim = small();
        sim.config.damping = DampingModel::Restitution { e: 0.5 };
        let case = DemCase { sim: &sim, ..case };
        let e = translate(&case)
            .expect_err("restitution refused")
            .to_string();
        assert!(e.contains("restitution"), "{e}");
    }
}
