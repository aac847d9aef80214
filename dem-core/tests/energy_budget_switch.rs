//! The energy budget is a check, not physics (`SimConfig::energy_budget`): turning it off must
//! leave the trajectory bit-identical, and the budget must then say it was not tracked instead
//! of reporting zeros. The reference is the same run with the budget on, whose residual must
//! close (SPEC §2: the residual is the O(dt²) integration error, here below 1 % of the energy
//! released, as in `harness stability`).
//!
//! The case switches on every part the budget books: restitution damping, tangential history
//! with sliding, SJKR cohesion, EPSD2 rolling resistance (pair and wall histories), gravity,
//! Stokes drag, and a side wall removed during the run (its contacts' energy is booked).
//! Cost: 2 runs × 1500 steps × 2000 spheres = 6·10⁶ particle-steps, about 1 s optimised.

mod common;

use dem_core::contact::restitution_damping::DampingModel;
use dem_core::contact::rolling::RollingModel;
use dem_core::effects::gravity::Gravity;
use dem_core::effects::sjkr_cohesion::Sjkr;
use dem_core::effects::stokes_drag::StokesDrag;
use dem_core::packing::Region;
use dem_core::rng::Rng;
use dem_core::walls::Wall;
use dem_core::{SimConfig, Simulation, Vect};

fn pile(budget: bool) -> Simulation<3> {
    let mut p = common::sand_lattice(
        Region::Box {
            lo: Vect::<3>::new(0.0, 0.0, 0.0),
            hi: Vect::<3>::new(0.04, 0.04, 0.08),
        },
        4.0e-3,
        0.1,
        5,
        Some(2000),
    );
    // Random velocities and spins, so that contacts slide and roll from the start.
    let mut rng = Rng::new(9);
    for k in 0..p.len() {
        p.v[k] = Vect::<3>::new(rng.normal(), rng.normal(), rng.normal()) * 0.1;
        p.omega[k] = nalgebra::Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 20.0;
    }
    let cfg = SimConfig {
        dt: 1.0e-5,
        skin: 8.0e-4,
        contact: dem_core::contact::ContactParams {
            gamma_n: 0.0,
            gamma_t: 0.0,
            ..Default::default()
        },
        cohesion: Some(Sjkr {
            energy_density: 2.0e4,
        }),
        rolling: Some(RollingModel::Epsd2 { mu_r: 0.1 }),
        damping: DampingModel::Restitution { e: 0.6 },
        gravity: Some(Gravity {
            g: Vect::<3>::new(0.0, 0.0, -9.81),
        }),
        drag: Some(StokesDrag {
            viscosity: 1.0e-3,
            fluid_velocity: Vect::<3>::zeros(),
        }),
        energy_budget: budget,
        ..Default::default()
    };
    let floor = Wall::plane("floor", Vect::<3>::zeros(), Vect::<3>::new(0.0, 0.0, 1.0));
    let mut side = Wall::plane("side", Vect::<3>::zeros(), Vect::<3>::new(1.0, 0.0, 0.0));
    side.remove_at = Some(0.005);
    Simulation::new(cfg, p, vec![floor, side]).unwrap()
}

#[test]
fn budget_off_changes_no_bit_and_says_it_was_not_tracked() {
    let mut on = pile(true);
    let mut off = pile(false);
    let e0 = {
        on.setup();
        on.energy().mechanical
    };
    on.run(1500).unwrap();
    off.run(1500).unwrap();
    for k in 0..on.particles.len() {
        assert_eq!(on.particles.x[k], off.particles.x[k], "x of particle {k}");
        assert_eq!(on.particles.v[k], off.particles.v[k], "v of particle {k}");
        assert_eq!(
            on.particles.omega[k], off.particles.omega[k],
            "ω of particle {k}"
        );
    }
    assert_eq!(on.neighbors.hist, off.neighbors.hist);
    assert_eq!(on.neighbors.rhist, off.neighbors.rhist);
    assert_eq!(on.wall_rhist, off.wall_rhist);

    let b_on = on.energy();
    let b_off = off.energy();
    assert!(b_on.tracked);
    let w = b_on.work;
    for (name, v) in [
        ("normal damping", w.normal_damping),
        ("tangential", w.tangential),
        ("drag", w.drag),
        ("rolling", w.rolling),
    ] {
        assert!(v > 0.0, "the case must book {name} work (got {v})");
    }
    assert!(w.cohesion != 0.0, "the case must book cohesion work");
    let released = e0 - b_on.mechanical;
    assert!(released > 0.0);
    assert!(
        b_on.residual.abs() < 0.01 * released,
        "budget on: residual {:.3e} J of {released:.3e} J released",
        b_on.residual
    );

    assert!(!b_off.tracked);
    assert!(b_off.residual.is_nan() && b_off.dissipated_tangential.is_nan());
    assert_eq!(b_off.work, dem_core::energy::Work::default());
    // A checkpoint of an untracked budget loads again (JSON has no NaN).
    let text = serde_json::to_string(&b_off).unwrap();
    let back: dem_core::energy::EnergyBudget = serde_json::from_str(&text).unwrap();
    assert!(!back.tracked && back.residual.is_nan());
    let text = serde_json::to_string(&b_on).unwrap();
    let back: dem_core::energy::EnergyBudget = serde_json::from_str(&text).unwrap();
    assert_eq!(back, b_on);
    // The energies of the state do not depend on the bookkeeping.
    assert_eq!(b_off.mechanical, b_on.mechanical);
    assert_eq!(b_off.elastic_tangential, b_on.elastic_tangential);
}

#[test]
fn a_config_saved_before_the_switch_keeps_the_budget() {
    // Caches and checkpoints written before `energy_budget` existed have no such key.
    let mut v = serde_json::to_value(SimConfig::<3>::default()).unwrap();
    v.as_object_mut().unwrap().remove("energy_budget");
    let cfg: SimConfig<3> = serde_json::from_value(v).unwrap();
    assert!(cfg.energy_budget);
}
