//! The walls' Verlet list (`neighbor::WallNear`): the dense force pass tests a particle against
//! a wall only when the particle was within a skin of the wall at the pair list's last build,
//! and makes the list again when a wall has been lifted more than half the skin. That must give
//! the bits of the sparse form, which tests every particle against every wall at every step.
//! The scene makes the list's bounds matter: a floor rising fast towards a still pile (half the
//! skin in 20 steps, so the list is made again for it many times between pair-list builds,
//! into spheres that were more than a skin away at the build) and then into it, and a tube
//! lifted off the pile (its lower end passes the spheres, ending their contacts); and, in a
//! second scene, a floor that drops away from spheres resting on it by more than a skin in one
//! step (the culled spheres' histories are reset when the list is made again).
//! Reference: the sparse form on 1 thread (no culling; `ForceForm::Sparse`), compared bit for
//! bit with the dense form on 1, 2 and 3 threads: x, v, ω, F, torque, every wall history and
//! every booked work. With debug assertions on (`cargo test`), the dense pass also checks at
//! every step that no particle it skips touches the wall or holds a wall history: with the
//! lift's re-making switched off, it fails at the first sphere the floor reaches.
//! Cost: 4 runs × 400 steps of ~2,000 spheres and 2 × 200 steps of 100, about a second
//! optimised (debug assertions on).

mod common;

use dem_core::effects::gravity::Gravity;
use dem_core::packing::Region;
use dem_core::rng::Rng;
use dem_core::walls::{Lift, Wall, WallShape};
use dem_core::{ForceForm, SimConfig, Simulation, Vect};

const D_GRAIN: f64 = 4.0e-3;
const R_TUBE: f64 = 0.03;

fn scene() -> Simulation<3> {
    let mut p = common::sand_lattice(
        Region::Cylinder {
            center: [0.0, 0.0],
            radius: R_TUBE,
            z_lo: 0.0,
            z_hi: 0.06,
        },
        D_GRAIN,
        0.1,
        5,
        None,
    );
    // Nearly still, so that the pair list is seldom rebuilt while the walls move.
    let mut rng = Rng::new(17);
    for k in 0..p.len() {
        p.v[k] = Vect::<3>::new(rng.normal(), rng.normal(), rng.normal()) * 0.005;
        p.omega[k] = nalgebra::Vector3::new(rng.normal(), rng.normal(), rng.normal());
    }
    let cfg = SimConfig {
        dt: 1.0e-5,
        skin: 0.1 * D_GRAIN,
        gravity: Some(Gravity {
            g: Vect::<3>::new(0.0, 0.0, -9.81),
        }),
        energy_budget: true,
        ..Default::default()
    };
    // The floor starts 3 mm below the spheres' lowest point and rises at 1 m/s: half the skin
    // (0.2 mm) in 20 steps, into spheres that were beyond a skin of it at the list's build; it
    // reaches them after ~300 steps and pushes them for the last ~100.
    let mut floor = Wall::plane(
        "floor",
        Vect::<3>::new(0.0, 0.0, -3.0e-3),
        Vect::<3>::new(0.0, 0.0, 1.0),
    );
    floor.lift = Some(Lift {
        start: 0.0,
        speed: 1.0,
    });
    // The tube presses 2 µm into the outer spheres and is pulled up at 1 m/s: its lower end
    // passes the bottom layers, ending their contacts.
    let mut tube = Wall::new(
        "tube",
        WallShape::Cylinder {
            center: [0.0, 0.0],
            radius: R_TUBE - 2.0e-6,
            z_lo: 0.0,
            z_hi: 0.2,
            curvature: Default::default(),
        },
    );
    tube.lift = Some(Lift {
        start: 0.0,
        speed: 1.0,
    });
    Simulation::new(cfg, p, vec![floor, tube]).unwrap()
}

/// The state's bits after 400 steps of [`scene`], ordered by particle id (x, v, ω, F, torque,
/// wall histories), the booked works and the pair-list builds.
fn run(threads: usize, form: ForceForm) -> (Vec<u64>, dem_core::energy::Work, u64) {
    run_scene(scene(), threads, form, 400)
}

/// The bits of `sim` after `steps` steps in the given form, as [`run`].
fn run_scene(
    mut sim: Simulation<3>,
    threads: usize,
    form: ForceForm,
    steps: u64,
) -> (Vec<u64>, dem_core::energy::Work, u64) {
    common::on_threads(threads, || {
        sim.set_force_form(form);
        sim.run(steps).unwrap();
        let stride = sim.wall_stride();
        let p = &sim.particles;
        let bits = p
            .index_of()
            .iter()
            .flat_map(|&k| {
                let k = k as usize;
                let wh = &sim.wall_hist[k * stride..(k + 1) * stride];
                p.x[k]
                    .iter()
                    .chain(p.v[k].iter())
                    .chain(p.omega[k].iter())
                    .chain(p.f[k].iter())
                    .chain(p.torque[k].iter())
                    .chain(wh.iter().flat_map(|h| h.iter()))
                    .map(|c| c.to_bits())
                    .collect::<Vec<_>>()
            })
            .collect();
        (bits, sim.work, sim.neighbors.builds)
    })
}

#[test]
fn culled_walls_give_the_bits_of_testing_every_wall() {
    let (sparse, work, builds) = run(1, ForceForm::Sparse);
    // The scene does what it is for: the rising floor reaches the spheres and does work, and
    // the pair list is built seldom, so that the walls' list is made again for the floor's
    // lift (every 20 steps) between builds.
    assert!(
        work.wall_input > 0.0,
        "the rising floor must do work: {work:?}"
    );
    assert!(builds <= 12, "pair-list builds: {builds} (9 when written)");
    for t in [1, 2, 3] {
        let (dense, w, _) = run(t, ForceForm::Dense);
        assert!(
            dense == sparse,
            "the dense form (walls culled) on {t} threads differs from the sparse form"
        );
        assert_eq!(w, work, "the dense form's works on {t} threads");
    }
}

/// 100 spheres resting on a floor 2 µm into it, spinning (so that their wall histories are not
/// zero), and the floor lowered at 50 m/s from step 50: 0.5 mm, more than the skin (0.4 mm), in
/// its first step. The walls' list is made again at the next step (the floor moved more than
/// half a skin) and culls every sphere with its history still held: it must reset them, as the
/// full pass resets the contacts that have ended. With that reset removed the dense form keeps
/// the old histories (and the debug assertion that a skipped sphere holds none fails).
#[test]
fn a_wall_that_jumps_away_leaves_no_history_behind() {
    let scene = || {
        let mut p = common::sand_lattice(
            Region::Box {
                lo: Vect::<3>::new(0.0, 0.0, 0.0),
                hi: Vect::<3>::new(0.044, 0.044, 0.0044),
            },
            D_GRAIN,
            0.0,
            1,
            None,
        );
        let mut rng = Rng::new(3);
        for k in 0..p.len() {
            p.omega[k] = nalgebra::Vector3::new(rng.normal(), rng.normal(), 0.0) * 20.0;
        }
        let cfg = SimConfig {
            dt: 1.0e-5,
            skin: 0.1 * D_GRAIN,
            gravity: Some(Gravity {
                g: Vect::<3>::new(0.0, 0.0, -9.81),
            }),
            ..Default::default()
        };
        let low = (0..p.len())
            .map(|k| p.x[k][2] - p.radius[k])
            .fold(f64::MAX, f64::min);
        let mut floor = Wall::plane(
            "floor",
            Vect::<3>::new(0.0, 0.0, low + 2.0e-6),
            Vect::<3>::new(0.0, 0.0, 1.0),
        );
        floor.lift = Some(Lift {
            start: 5.0e-4,
            speed: -50.0,
        });
        Simulation::new(cfg, p, vec![floor]).unwrap()
    };
    // Before the drop: every sphere on the floor, with a history.
    let mut before = scene();
    before.run(50).unwrap();
    let held = before
        .wall_hist
        .iter()
        .filter(|h| h.iter().any(|c| *c != 0.0))
        .count();
    assert_eq!(
        held,
        before.particles.len(),
        "spheres holding a floor history"
    );
    let (sparse, _, _) = run_scene(scene(), 1, ForceForm::Sparse, 200);
    let (dense, _, _) = run_scene(scene(), 1, ForceForm::Dense, 200);
    assert!(
        dense == sparse,
        "the dense form kept a history the sparse form reset"
    );
}
