//! Criterion micro-benchmarks of the DEM, per particle-step or per contact (criterion
//! "elements"):
//! - `dem_step`: whole steps, 3D Hertz + history + Coulomb + gravity on a lattice block of 8,000
//!   spheres (d = 4 mm, 10 % size spread) resting on a floor, dt = 1e-5 s, skin 0.2 d;
//! - `neighbour_build`: one rebuild of that block's list (cell grid, (cell, id) re-sort, pairs,
//!   history carry-over, gather index), per particle;
//! - `contact_law`: the force kernel alone, `Geometry::pair` + `interact` (Hertz, history,
//!   Coulomb) on 1,000 touching pairs of the block, per contact.
//!
//! The whole-run benchmark on the 50k settled packing is `harness bench`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use dem_core::contact::{interact, Geometry, LammpsSlots};
use dem_core::effects::gravity::Gravity;
use dem_core::packing::{generate, Arrangement, Fill, Region};
use dem_core::walls::Wall;
use dem_core::{Particles, SimConfig, Simulation, Vect};

fn block(n: usize) -> Simulation<3> {
    let mut p = Particles::<3>::default();
    generate(
        &Fill {
            region: Region::Box {
                lo: Vect::<3>::zeros(),
                hi: Vect::<3>::new(0.084, 0.084, 0.2),
            },
            diameter: 4.0e-3,
            spread: 0.1,
            arrangement: Arrangement::Lattice,
            density: 2650.0,
            seed: 1,
            max_count: Some(n),
        },
        &mut p,
    )
    .expect("packing");
    let floor = Wall::plane("floor", Vect::<3>::zeros(), Vect::<3>::new(0.0, 0.0, 1.0));
    let cfg = SimConfig {
        dt: 1.0e-5,
        skin: 0.8e-3,
        gravity: Some(Gravity {
            g: Vect::<3>::new(0.0, 0.0, -9.81),
        }),
        ..Default::default()
    };
    let mut sim = Simulation::new(cfg, p, vec![floor]).expect("simulation");
    // Let the block sag into contact so the benchmark measures a contact-rich state.
    sim.run(2000).expect("sag");
    sim
}

fn bench_step(c: &mut Criterion) {
    let n = 8000;
    let mut sim = block(n);
    let mut g = c.benchmark_group("dem_step");
    g.throughput(Throughput::Elements(10 * n as u64));
    g.sample_size(20);
    g.bench_function("3d_hertz_history_gravity_8000_x10_steps", |b| {
        b.iter(|| sim.run(10).expect("step"))
    });
    g.finish();
}

fn bench_neighbour_build(c: &mut Criterion) {
    let n = 8000;
    let sim = block(n);
    let mut g = c.benchmark_group("neighbour_build");
    g.throughput(Throughput::Elements(n as u64));
    g.sample_size(20);
    // With the re-sort (a build where one is due) and without (most builds).
    for (name, sort) in [("rebuild_8000", true), ("rebuild_8000_no_sort", false)] {
        g.bench_function(name, |b| {
            b.iter_batched(
                || sim.clone(),
                |mut s| {
                    let stride = s.wall_stride();
                    s.neighbors
                        .rebuild(&mut s.particles, &mut s.wall_hist, stride, None, sort);
                    s
                },
                criterion::BatchSize::LargeInput,
            )
        });
    }
    g.finish();
}

fn bench_contact_law(c: &mut Criterion) {
    let sim = block(8000);
    let (p, nl) = (&sim.particles, &sim.neighbors);
    let touching: Vec<(usize, usize)> = (0..nl.pi.len())
        .map(|k| (nl.pi[k] as usize, nl.pj[k] as usize))
        .filter(|&(i, j)| {
            let rs = p.radius[i] + p.radius[j];
            (p.x[i] - p.x[j]).norm_squared() < rs * rs
        })
        .take(1000)
        .collect();
    assert_eq!(touching.len(), 1000, "the sagged block has contacts");
    let mut hist: Vec<Vect<3>> = touching.iter().map(|_| Vect::<3>::zeros()).collect();
    let cp = sim.config.contact;
    let slots = LammpsSlots::default();
    let mut g = c.benchmark_group("contact_law");
    g.throughput(Throughput::Elements(touching.len() as u64));
    g.bench_function("hertz_history_coulomb_1000_contacts", |b| {
        b.iter(|| {
            let mut f = Vect::<3>::zeros();
            for (&(i, j), h) in touching.iter().zip(hist.iter_mut()) {
                let geo = Geometry::pair(
                    &p.x[i],
                    &p.x[j],
                    &p.v[i],
                    &p.v[j],
                    &p.omega[i],
                    &p.omega[j],
                    p.radius[i],
                    p.radius[j],
                    p.mass[i],
                    p.mass[j],
                )
                .expect("touching");
                let mut rh = nalgebra::Vector3::zeros();
                let it = interact(
                    &cp,
                    &slots,
                    &geo,
                    || 0.0,
                    nalgebra::Vector3::zeros,
                    h,
                    &mut rh,
                    sim.config.dt,
                    true,
                );
                f += it.force;
            }
            f
        })
    });
    g.finish();
}

criterion_group!(
    benches,
    bench_step,
    bench_neighbour_build,
    bench_contact_law
);
criterion_main!(benches);
