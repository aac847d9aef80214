//! Results must not depend on the thread count or on the neighbour skin (SPEC §2, issue 2):
//! a collapsing 10⁴-sphere pile, 2000 steps with list rebuilds and re-sorts happening, run with
//! 1, 2, 3 and 7 threads must give bit-identical positions; skin 0.1 d and 0.4 d must agree to
//! 1e-12 (by construction they agree bit for bit: each particle sums its contacts in the order
//! of its partners' array index, the arrays are re-sorted on a schedule that does not involve
//! the skin, and pairs beyond contact add nothing).
//! Cost: 6 runs × 2·10⁷ particle-steps, about 30 s optimised on 2 cores.

mod common;

use dem_core::effects::gravity::Gravity;
use dem_core::effects::sjkr_cohesion::Sjkr;
use dem_core::packing::Region;
use dem_core::rng::Rng;
use dem_core::walls::{Lift, Wall};
use dem_core::{SimConfig, Simulation, Vect};

const D_GRAIN: f64 = 4.0e-3;

fn pile(skin: f64) -> Simulation<3> {
    let mut p = common::sand_lattice(
        Region::Box {
            lo: Vect::<3>::new(0.0, 0.0, 0.0),
            hi: Vect::<3>::new(0.0882, 0.0882, 0.12),
        },
        D_GRAIN,
        0.1,
        3,
        Some(10_000),
    );
    assert_eq!(p.len(), 10_000);
    let mut rng = Rng::new(11);
    for k in 0..p.len() {
        p.v[k] = Vect::<3>::new(rng.normal(), rng.normal(), rng.normal()) * 0.1;
        p.omega[k] = nalgebra::Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 20.0;
    }
    let cfg = SimConfig {
        dt: 1.0e-5,
        skin,
        gravity: Some(Gravity {
            g: Vect::<3>::new(0.0, 0.0, -9.81),
        }),
        ..Default::default()
    };
    let floor = Wall::plane("floor", Vect::<3>::zeros(), Vect::<3>::new(0.0, 0.0, 1.0));
    Simulation::new(cfg, p, vec![floor]).unwrap()
}

/// Positions ordered by particle id after `steps` steps on `threads` threads.
fn run(threads: usize, skin: f64, steps: u64) -> (Vec<Vect<3>>, u64, u64) {
    common::on_threads(threads, || {
        let mut sim = pile(skin);
        sim.run(steps).unwrap();
        let idx = sim.particles.index_of();
        let x = idx.iter().map(|&k| sim.particles.x[k as usize]).collect();
        (x, sim.neighbors.builds, sim.neighbors.sorts)
    })
}

#[test]
fn positions_are_bit_identical_for_1_2_3_7_threads_and_independent_of_skin() {
    let (x1, builds, sorts) = run(1, 0.1 * D_GRAIN, 2000);
    assert!(
        builds > 3 && sorts > 1,
        "the test must exercise rebuilds and re-sorts (got {builds}, {sorts})"
    );
    for t in [2, 3, 7] {
        let (xt, _, _) = run(t, 0.1 * D_GRAIN, 2000);
        let same = x1.iter().zip(&xt).all(|(a, b)| a == b);
        assert!(same, "{t} threads differ from 1 thread");
    }
    let (x4, builds4, sorts4) = run(2, 0.4 * D_GRAIN, 2000);
    assert_eq!(sorts4, sorts, "the re-sorts must not depend on the skin");
    assert!(builds4 < builds, "a larger skin rebuilds less often");
    let scale = 0.12;
    let worst = x1
        .iter()
        .zip(&x4)
        .map(|(a, b)| (a - b).norm() / scale)
        .fold(0.0, f64::max);
    assert!(
        worst <= 1e-12,
        "skin 0.1 d vs 0.4 d differ by {worst:e} (relative)"
    );
}

/// The force schedule (dem_core::schedule) needs the pairs grouped by owner; a list in another
/// order (as saved by versions before the schedule: grouped by the first particle) is
/// put in (owner, partner) order on its first use. Pair order must change no bit: here the
/// pair list of a running pile is reversed and both copies run on, on 3 threads (so the cross
/// pairs of the schedule are used). Cost: 2 × 300 steps of 10⁴ spheres after 400, about 3 s.
#[test]
fn pair_order_changes_no_bit() {
    common::on_threads(3, || {
        let mut a = pile(0.1 * D_GRAIN);
        a.run(400).unwrap();
        let mut b = a.clone();
        let nl = &mut b.neighbors;
        let np = nl.pi.len();
        nl.pi.reverse();
        nl.pj.reverse();
        nl.hist.reverse();
        nl.span = None;
        let owners: Vec<usize> = (0..np)
            .map(|k| dem_core::neighbor::owner(&nl.pi, &nl.pj, k))
            .collect();
        assert!(
            owners.windows(2).any(|w| w[0] > w[1]),
            "the reversed list must not be grouped by owner"
        );
        let b0 = b.neighbors.builds;
        a.run(300).unwrap();
        b.run(300).unwrap();
        assert_eq!(a.neighbors.builds, b.neighbors.builds);
        assert!(b.neighbors.builds > b0, "the run must rebuild the list too");
        let bits = |s: &Simulation<3>| -> Vec<u64> {
            let p = &s.particles;
            (0..p.len())
                .flat_map(|k| {
                    p.x[k]
                        .iter()
                        .chain(p.v[k].iter())
                        .chain(p.omega[k].iter())
                        .map(|c| c.to_bits())
                        .collect::<Vec<_>>()
                })
                .collect()
        };
        assert!(
            bits(&a) == bits(&b),
            "the pair order changed the trajectory"
        );
        assert_eq!(a.work, b.work);
    });
}

/// The bits of every particle's x, v, ω, F and torque, in id order (so that states whose arrays
/// were sorted differently compare equal when their particles do).
fn state_bits<const D: usize>(sim: &Simulation<D>) -> Vec<u64> {
    let p = &sim.particles;
    p.index_of()
        .iter()
        .flat_map(|&k| {
            let k = k as usize;
            p.x[k]
                .iter()
                .chain(p.v[k].iter())
                .chain(p.omega[k].iter())
                .chain(p.f[k].iter())
                .chain(p.torque[k].iter())
                .map(|c| c.to_bits())
                .collect::<Vec<_>>()
        })
        .collect()
}

/// The dense form of the force pass (the batched pair kernel, its flushes around the cross
/// pairs) must give the same bits as the sparse form (the scalar kernel, which every rolling
/// scene runs), each on any thread count. The pile's lattice is compressed by inflating every
/// radius 30 %, so that most listed pairs touch throughout and the batches fill; each run is forced into one form
/// (`Simulation::set_force_form`), with the energy budget tracked (its force parts are added to
/// the particles too) and the floor rising at 1 cm/s (so that the batched wall law of the dense
/// form sees a moving wall and books its work). Compared: x, v, ω, F, torque and the pair
/// histories of every sphere, and the booked works. Then the same with SJKR cohesion (its force
/// and its budget part, which the dense form sums apart from the others) on 1 and 2 threads.
/// Cost: 13 runs × 50 steps of 10⁴ spheres, about 5 s.
#[test]
fn dense_form_gives_the_sparse_forms_bits_on_1_2_3_7_threads() {
    use dem_core::ForceForm;
    let run_cohesive = |threads: usize, form: ForceForm, cohesion: Option<Sjkr>| {
        common::on_threads(threads, || {
            let base = pile(0.1 * D_GRAIN);
            let mut p = base.particles.clone();
            for k in 0..p.len() {
                p.radius[k] *= 1.3;
            }
            let mut cfg = base.config.clone();
            cfg.energy_budget = true;
            cfg.cohesion = cohesion;
            let mut walls = base.walls.clone();
            for w in &mut walls {
                w.lift = Some(Lift {
                    start: 0.0,
                    speed: 0.01,
                });
            }
            let mut sim = Simulation::new(cfg, p, walls).unwrap();
            sim.set_force_form(form);
            sim.run(50).unwrap();
            let fraction = sim.pairs_in_contact() as f64 / sim.neighbors.pi.len() as f64;
            let mut bits = state_bits(&sim);
            let p = &sim.particles;
            // Histories by id pair (the list order is the same for any thread count).
            let nl = &sim.neighbors;
            let mut hist: Vec<(u32, u32, [u64; 3])> = (0..nl.pi.len())
                .map(|k| {
                    let (i, j) = (nl.pi[k] as usize, nl.pj[k] as usize);
                    let h = nl.hist[k];
                    (
                        p.id[i],
                        p.id[j],
                        [h[0].to_bits(), h[1].to_bits(), h[2].to_bits()],
                    )
                })
                .collect();
            hist.sort_unstable();
            bits.extend(hist.iter().flat_map(|(a, b, h)| {
                [u64::from(*a), u64::from(*b)]
                    .into_iter()
                    .chain(h.iter().copied())
            }));
            (bits, sim.work, fraction)
        })
    };
    let run_form = |threads: usize, form: ForceForm| run_cohesive(threads, form, None);
    let (sparse, work, fraction) = run_form(1, ForceForm::Sparse);
    // Most listed pairs in contact, so that the batches fill and flush around the cross pairs
    // (the lattice compressed as above keeps 85 % of them touching after the 50 steps,
    // measured at dff5fa4).
    assert!(
        fraction > 0.5,
        "the pile must be dense (in contact: {fraction})"
    );
    assert!(
        work.normal_damping != 0.0 && work.wall_input != 0.0,
        "the budget must book work, the rising floor too: {work:?}"
    );
    // 64 threads: ranges shorter than the span, so that cross pairs reach past the next range.
    for t in [1, 2, 3, 7, 64] {
        let (d, w, _) = run_form(t, ForceForm::Dense);
        assert!(
            d == sparse,
            "the dense form on {t} threads differs from the sparse form"
        );
        assert_eq!(w, work, "the dense form's works on {t} threads");
    }
    // The sparse form on several threads (the other tests of this file run the dense form).
    for t in [2, 3, 7, 64] {
        let (s, w, _) = run_form(t, ForceForm::Sparse);
        assert!(
            s == sparse && w == work,
            "the sparse form on {t} threads differs from 1 thread"
        );
    }
    // With cohesion (c = 2·10⁴ Pa, as in energy_budget_switch.rs: it must book work).
    let sjkr = Some(Sjkr {
        energy_density: 2.0e4,
    });
    let (sparse, work, _) = run_cohesive(1, ForceForm::Sparse, sjkr);
    assert!(
        work.cohesion != 0.0,
        "the cohesive pile must book cohesion work: {work:?}"
    );
    for t in [1, 2] {
        let (d, w, _) = run_cohesive(t, ForceForm::Dense, sjkr);
        assert!(
            d == sparse,
            "the cohesive dense form on {t} threads differs from the sparse form"
        );
        assert_eq!(w, work, "the cohesive dense form's works on {t} threads");
    }
}

/// The same in 2D (discs; the dense walk's `Xr` records hold 24 bytes of data there, padded to
/// 32): a box of ~2,500 discs, radii inflated 30 % so that most listed pairs touch, stirred,
/// under gravity, with the budget tracked and the floor rising at 1 cm/s. The dense form on 1,
/// 2 and 3 threads must give the sparse form's bits: x, v, ω, F, torque and the booked works;
/// without and with SJKR cohesion (its budget part summed apart in the dense form); and with
/// the form switched twice within a run (dense, sparse, dense), which must change nothing:
/// the dense walk leaves its sums +0 for the next dense pass, and a sparse pass between two
/// dense ones leaves its own, which the next dense pass must clear.
/// Cost: 10 runs × 50 steps of 2,500 discs, about a second.
#[test]
fn dense_form_gives_the_sparse_forms_bits_in_2d() {
    use dem_core::ForceForm;
    let run_forms = |threads: usize, segments: &[(ForceForm, u64)], cohesion: Option<Sjkr>| {
        common::on_threads(threads, || {
            let p = pressed_discs(13);
            let cfg = SimConfig {
                dt: 1.0e-5,
                skin: 0.1 * D_GRAIN,
                gravity: Some(Gravity {
                    g: Vect::<2>::new(0.0, -9.81),
                }),
                energy_budget: true,
                cohesion,
                ..Default::default()
            };
            let floor = rising_floor_2d();
            let mut sim = Simulation::new(cfg, p, vec![floor]).unwrap();
            for &(form, steps) in segments {
                sim.set_force_form(form);
                sim.run(steps).unwrap();
            }
            let fraction = sim.pairs_in_contact() as f64 / sim.neighbors.pi.len() as f64;
            (state_bits(&sim), sim.work, fraction, sim.particles.len())
        })
    };
    let run_form = |threads: usize, form: ForceForm, cohesion: Option<Sjkr>| {
        run_forms(threads, &[(form, 50)], cohesion)
    };
    // With cohesion: c = 2·10⁴ Pa, as in energy_budget_switch.rs.
    for cohesion in [
        None,
        Some(Sjkr {
            energy_density: 2.0e4,
        }),
    ] {
        let (sparse, work, fraction, n) = run_form(1, ForceForm::Sparse, cohesion);
        assert!(n > 2000, "{n} discs");
        assert!(
            fraction > 0.5,
            "the box must be dense (in contact: {fraction})"
        );
        assert!(
            work.normal_damping != 0.0 && work.wall_input != 0.0,
            "the budget must book work, the rising floor too: {work:?}"
        );
        assert_eq!(
            work.cohesion != 0.0,
            cohesion.is_some(),
            "cohesion work booked: {work:?}"
        );
        for t in [1, 2, 3] {
            let (d, w, _, _) = run_form(t, ForceForm::Dense, cohesion);
            assert!(
                d == sparse,
                "the 2D dense form on {t} threads differs from the sparse form ({cohesion:?})"
            );
            assert_eq!(
                w, work,
                "the 2D dense form's works on {t} threads ({cohesion:?})"
            );
        }
        let switched = [
            (ForceForm::Dense, 20),
            (ForceForm::Sparse, 15),
            (ForceForm::Dense, 15),
        ];
        let (d, w, _, _) = run_forms(2, &switched, cohesion);
        assert!(
            d == sparse && w == work,
            "dense, sparse, dense in one run differs from the sparse form ({cohesion:?})"
        );
    }
}

/// A run's force passes take the next step's first half of velocity Verlet in their kicks
/// (`KickIn::drift` in `sim.rs`), except at the run's last step and at a check's; a run of one
/// step never does. So `run(n)` must give the bits of n calls of `run(1)`: the fused update is
/// the same operations on the same values as `initial_integrate`'s, and its neighbour check
/// the same test. Compared: x, v, ω, F and torque of every sphere, the booked works (energy
/// budget on), the list builds and sorts; in both force forms, on 2 threads, over 2000 steps
/// with rebuilds, re-sorts and 19 checks (every 100 steps) in them.
/// Cost: 4 runs × 2000 steps of 10⁴ spheres, about 15 s.
#[test]
fn one_run_gives_the_bits_of_single_steps() {
    use dem_core::ForceForm;
    for form in [ForceForm::Dense, ForceForm::Sparse] {
        common::on_threads(2, || {
            let mut a = pile(0.1 * D_GRAIN);
            a.config.energy_budget = true;
            a.set_force_form(form);
            let mut b = a.clone();
            a.run(2000).unwrap();
            for _ in 0..2000 {
                b.run(1).unwrap();
            }
            assert!(
                a.neighbors.builds > 3 && a.neighbors.sorts > 1,
                "the test must exercise rebuilds and re-sorts"
            );
            assert_eq!(
                (a.neighbors.builds, a.neighbors.sorts),
                (b.neighbors.builds, b.neighbors.sorts)
            );
            assert!(
                state_bits(&a) == state_bits(&b),
                "{form:?}: run(2000) differs from 2000 × run(1)"
            );
            assert_eq!(a.work, b.work);
        });
    }
}

/// The same in 2D with every effect the drift's kick handles: the EPSD2 rolling model (which
/// runs the sparse form, and adds its torque to the torque the next first half reads), Stokes
/// drag, SJKR cohesion, gravity and a rising floor, the budget on, on 1 and 2 threads:
/// `run(300)` must give the bits of 300 calls of `run(1)`, with three checks in between.
/// Cost: 4 runs × 300 steps of ~2,500 discs, about a second.
#[test]
fn one_run_gives_the_bits_of_single_steps_in_2d_with_rolling_drag_and_cohesion() {
    use dem_core::contact::rolling::RollingModel;
    use dem_core::effects::stokes_drag::StokesDrag;
    for threads in [1, 2] {
        common::on_threads(threads, || {
            let p = pressed_discs(17);
            let cfg = SimConfig {
                dt: 1.0e-5,
                skin: 0.1 * D_GRAIN,
                gravity: Some(Gravity {
                    g: Vect::<2>::new(0.0, -9.81),
                }),
                drag: Some(StokesDrag {
                    viscosity: 1.0e-3,
                    fluid_velocity: Vect::<2>::new(0.05, 0.0),
                }),
                rolling: Some(RollingModel::Epsd2 { mu_r: 0.1 }),
                cohesion: Some(Sjkr {
                    energy_density: 2.0e4,
                }),
                energy_budget: true,
                ..Default::default()
            };
            let floor = rising_floor_2d();
            let mut a = Simulation::new(cfg, p, vec![floor]).unwrap();
            let mut b = a.clone();
            a.run(300).unwrap();
            for _ in 0..300 {
                b.run(1).unwrap();
            }
            assert!(a.neighbors.builds > 1, "the test must exercise a rebuild");
            assert!(
                state_bits(&a) == state_bits(&b),
                "{threads} thread(s): run(300) differs from 300 × run(1)"
            );
            assert_eq!(a.work, b.work);
        });
    }
}

/// The 2D tests' discs: a lattice of ~2,500 in a 20 cm box, every radius inflated 30 % (so
/// that most listed pairs touch), with random velocities and spins (seed `seed`).
fn pressed_discs(seed: u64) -> dem_core::Particles<2> {
    let mut p = common::sand_lattice(
        Region::Box {
            lo: Vect::<2>::new(0.0, 0.0),
            hi: Vect::<2>::new(0.2, 0.2),
        },
        D_GRAIN,
        0.1,
        5,
        None,
    );
    let mut rng = Rng::new(seed);
    for k in 0..p.len() {
        p.radius[k] *= 1.3;
        p.v[k] = Vect::<2>::new(rng.normal(), rng.normal()) * 0.1;
        p.omega[k] = nalgebra::Vector3::new(0.0, 0.0, rng.normal() * 20.0);
    }
    p
}

/// The 2D tests' floor, rising at 1 cm/s from the start (a moving wall, whose work is booked).
fn rising_floor_2d() -> Wall<2> {
    let mut floor = Wall::plane("floor", Vect::<2>::zeros(), Vect::<2>::new(0.0, 1.0));
    floor.lift = Some(Lift {
        start: 0.0,
        speed: 0.01,
    });
    floor
}
