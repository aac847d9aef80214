//! Set-up shared by dem-core's integration tests: lattice packings of sand-like grains, and
//! running a closure on a thread pool of a given size.
#![allow(dead_code)]

use dem_core::packing::{generate, Arrangement, Fill, Region};
use dem_core::Particles;

/// Grains of quartz sand, ρ = 2650 kg/m³, on a lattice filling `region`: diameter `diameter`
/// with relative size spread `spread`, drawn with `seed`, at most `max_count` of them.
pub fn sand_lattice<const D: usize>(
    region: Region<D>,
    diameter: f64,
    spread: f64,
    seed: u64,
    max_count: Option<usize>,
) -> Particles<D> {
    let mut p = Particles::<D>::default();
    generate(
        &Fill {
            region,
            diameter,
            spread,
            arrangement: Arrangement::Lattice,
            density: 2650.0,
            seed,
            max_count,
        },
        &mut p,
    )
    .unwrap();
    p
}

/// `f`'s result, run inside a rayon pool of `threads` threads (the step's parallel passes use
/// the pool they run in).
pub fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}
