//! Criterion micro-benchmark of one CIP step (C-CUP: properties, implicit viscous solve,
//! pressure projection, advection) on the paper's 2D collapse: the 12 m × 10 m block in the
//! 50 m × 20 m box, default material, at 0.2 m cells (250 × 100 = 25,000 cells; the 0.1 m and
//! 0.05 m grids are `harness bench` workloads d). Throughput is per cell-step. The state is
//! cloned from one that has taken 5 steps, so every sample times the same early-collapse step.

use cip_reference::{Cip, CipConfig, Rect};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

fn bench_cip_step(c: &mut Criterion) {
    let config = CipConfig {
        dx: 0.2,
        ..CipConfig::default()
    };
    let block = Rect {
        x0: 0.0,
        x1: 12.0,
        y0: 0.0,
        y1: 10.0,
    };
    let mut base = Cip::with_rectangles(config, &[block]).expect("collapse");
    for _ in 0..5 {
        base.step().expect("step");
    }
    let cells = base.grid().cells() as u64;
    let mut g = c.benchmark_group("cip_step");
    g.throughput(Throughput::Elements(cells));
    g.sample_size(20);
    g.bench_function("collapse_250x100_one_step", |b| {
        b.iter_batched(
            || base.clone(),
            |mut cip| cip.step().expect("step"),
            criterion::BatchSize::LargeInput,
        )
    });
    g.finish();
}

criterion_group!(benches, bench_cip_step);
criterion_main!(benches);
