//! The step never panics on physics: non-finite state is caught at the checkpoints and reported
//! with the particle, the step and the likely cause (SPEC §2, STYLE rule 8).
//! Cost: a few thousand steps of 1,000 spheres, well under a second.

mod common;

use dem_core::effects::gravity::Gravity;
use dem_core::packing::Region;
use dem_core::timestep;
use dem_core::walls::Wall;
use dem_core::{DemError, SimConfig, Simulation, Vect};

fn block(dt: f64) -> Simulation<3> {
    let p = common::sand_lattice(
        Region::Box {
            lo: Vect::<3>::zeros(),
            hi: Vect::<3>::new(0.04, 0.04, 0.04),
        },
        4.0e-3,
        0.1,
        5,
        None,
    );
    let b = timestep::bounds(1.0e7, 2650.0, 0.3, 1.8e-3, 1.0);
    let cfg = SimConfig {
        dt,
        skin: 0.8e-3,
        gravity: Some(Gravity {
            g: Vect::<3>::new(0.0, 0.0, -9.81),
        }),
        check_every: 50,
        dt_limit: Some(b.dt_limit),
        ..Default::default()
    };
    let floor = Wall::plane("floor", Vect::<3>::zeros(), Vect::<3>::new(0.0, 0.0, 1.0));
    Simulation::new(cfg, p, vec![floor]).unwrap()
}

#[test]
fn injected_nan_is_reported_with_particle_step_and_field() {
    let mut sim = block(1.0e-5);
    sim.run(10).unwrap();
    let k = sim.particles.index_of()[17] as usize;
    sim.particles.v[k][1] = f64::NAN;
    let err = sim.run(100).unwrap_err();
    match &err {
        DemError::NonFinite { id, step, .. } => {
            // The NaN spreads to the neighbours within a step; the report names the lowest id
            // among the non-finite ones, which can only be 17 or a neighbour of it.
            assert!(*id <= 17 + 110, "id {id}");
            assert!(*step <= 60, "caught at the first checkpoint, step {step}");
        }
        e => panic!("wrong error {e}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains("particle") && msg.contains("likely cause"),
        "{msg}"
    );
}

#[test]
fn a_time_step_far_above_the_verlet_limit_blows_up_into_a_reported_error() {
    // 30 × the hard limit (refused by scenes; forced here through the library).
    let b = timestep::bounds(1.0e7, 2650.0, 0.3, 1.8e-3, 1.0);
    let mut sim = block(30.0 * b.dt_limit);
    let r = sim.run(20_000);
    match r {
        Err(DemError::NonFinite { cause, .. }) => {
            assert!(cause.contains("time step too large"), "{cause}")
        }
        Err(e) => panic!("wrong error {e}"),
        Ok(()) => {
            // Not every unstable run reaches infinity; then it must at least have gained energy.
            let e = sim.energy();
            assert!(e.residual > 1.0e3 * e.initial_mechanical.abs(), "{e:?}");
        }
    }
}
