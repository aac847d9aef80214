//! Criterion benchmark of the same workload as `harness bench`: the DEM step loop on the settled
//! 50k-sphere random packing in a tube of `data/scenes/bench-packing.toml` (Hertz + history +
//! Coulomb + gravity, d = 2 mm, ~5 contacts per particle, dt = 1e-5 s, skin 0.2 d), on the
//! default rayon pool. The packing is settled once and cached (`.cache/packings/` at the
//! repository root, or `$GEOFLOW_CACHE`); the first run settles it, which takes about 15 minutes
//! on 2 cores. Throughput is reported in particle-steps.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use harness::run::prepare;
use harness::scene::Scene;
use std::path::PathBuf;

fn bench_packing(c: &mut Criterion) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    if std::env::var_os("GEOFLOW_CACHE").is_none() {
        std::env::set_var("GEOFLOW_CACHE", root.join(".cache/packings"));
    }
    let path = root.join("data/scenes/bench-packing.toml");
    let (scene, text) = Scene::load(&path).expect("bench scene");
    let (mut sim, _, _) = prepare::<3>(&scene, &text, &path, false).expect("settled packing");
    sim.setup();
    sim.run(10).expect("warm-up");
    let n = sim.particles.len() as u64;
    let mut g = c.benchmark_group("dem_step");
    g.throughput(Throughput::Elements(10 * n));
    g.sample_size(10);
    g.bench_function("settled_packing_50k_x10_steps", |b| {
        b.iter(|| sim.run(10).expect("step"))
    });
    g.finish();
}

criterion_group!(benches, bench_packing);
criterion_main!(benches);
