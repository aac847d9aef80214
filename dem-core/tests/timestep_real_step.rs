//! Velocity Verlet's damped stability limit (`dem_core::timestep::verlet_limit`, the module doc
//! of `timestep.rs`) checked on the dem-core step itself, not on the model map: a sphere at rest
//! on a plane under gravity, displaced slightly, decays below the limit and grows above it.
//! (Moved here from `timestep.rs`'s unit tests so that the crate's unit-test binary does not
//! compile the step: a unit test that runs a simulation makes that binary compile every
//! instance of the step.) Cost: 5 × 400 steps of one sphere, milliseconds.

use dem_core::contact::hooke::Hooke;
use dem_core::contact::normal::{NormalLaw, NormalModel};
use dem_core::contact::ContactParams;
use dem_core::effects::gravity::Gravity;
use dem_core::particles::sphere_mass;
use dem_core::timestep::verlet_limit;
use dem_core::walls::Wall;
use dem_core::{Particles, SimConfig, Simulation, Vect};

/// A sphere of radius `r` on a plane under gravity (9.81 m/s²) with the `normal` law,
/// released 1e-3 of its static overlap `ds` above rest, normal damping `gamma_n`, no
/// friction: its largest deviation from rest over steps 350–399 of step `dt`, in units of
/// the initial displacement (∞ when the run fails).
#[allow(clippy::too_many_arguments)]
fn resting_sphere_growth(
    normal: NormalModel,
    r: f64,
    rho: f64,
    kn: f64,
    gamma_n: f64,
    ds: f64,
    dt: f64,
) -> f64 {
    let eps = 1e-3 * ds;
    let mut p = Particles::<3>::default();
    p.push(Vect::<3>::new(0.0, 0.0, r - ds + eps), r, rho);
    let cfg = SimConfig {
        dt,
        skin: 0.1 * r,
        contact: ContactParams {
            kn,
            kt: 0.3 * kn,
            gamma_n,
            gamma_t: 0.0,
            mu: 0.0,
            limit_damping: false,
        },
        normal,
        gravity: Some(Gravity {
            g: Vect::<3>::new(0.0, 0.0, -9.81),
        }),
        check_every: 1,
        ..Default::default()
    };
    let floor = Wall::plane("floor", Vect::<3>::zeros(), Vect::<3>::new(0.0, 0.0, 1.0));
    let mut sim = Simulation::new(cfg, p, vec![floor]).unwrap();
    let mut worst = 0.0f64;
    for step in 0..400 {
        if sim.run(1).is_err() {
            return f64::INFINITY;
        }
        let dev = (sim.particles.x[0][2] - (r - ds)).abs();
        if step >= 350 {
            worst = worst.max(dev);
        }
    }
    worst / eps
}

#[test]
fn the_damped_limit_holds_for_the_real_step() {
    // The dem-core step itself, not the model map: a sphere (R = 1 mm, k_n = 10 MPa) at
    // rest on a plane under gravity, displaced by 1e-3 of its static overlap δ_s, with γ_n
    // critical (ζ = 1) for the linearised contact at δ_s. Reference: the limit
    // 4/(√(a² + 4ω²) + a), ω² = 1.5 k_n √(R δ_s)/m, a = γ_n √(R δ_s). At 0.9 × the limit the
    // displacement decays (below 1e-6 ε after 350 steps); at 1.1 × it grows (eigenvalue −1.29
    // per step) by more than 100 × until the contact
    // breaks or the state is non-finite; at 0.9 × the *undamped* 2/ω it grows as well,
    // which is what the damping term is for. Cost: 3 × 400 steps of one sphere.
    let (r, rho, kn, g) = (1.0e-3, 2650.0, 1.0e7, 9.81);
    let m = sphere_mass(r, rho);
    let ds = (m * g / (kn * r.sqrt())).powf(2.0 / 3.0);
    let omega = (1.5 * kn * (r * ds).sqrt() / m).sqrt();
    let gamma_n = 2.0 * omega / (r * ds).sqrt();
    let a = gamma_n * (r * ds).sqrt();
    let limit = verlet_limit(omega, a);
    let growth = |dt| resting_sphere_growth(NormalModel::Hertz, r, rho, kn, gamma_n, ds, dt);
    let stable = growth(0.9 * limit);
    let unstable = growth(1.1 * limit);
    let undamped = growth(0.9 * 2.0 / omega);
    assert!(stable < 1e-6, "0.9 × damped limit: |Δz|/ε = {stable}");
    assert!(unstable > 1e2, "1.1 × damped limit: |Δz|/ε = {unstable}");
    assert!(undamped > 1e2, "0.9 × undamped limit: |Δz|/ε = {undamped}");
}

#[test]
fn the_hooke_limit_holds_for_the_real_step() {
    // The dem-core step with the Hooke law: a sphere at rest on a plane under gravity,
    // displaced by 1e-3 of its static overlap, γ_n critical (a = 2ω, ω² = k_n/m). Reference:
    // the damped limit 4/(√(a² + 4ω²) + a) (module doc): at 0.9 × it the displacement
    // decays, at 1.1 × it grows. Cost: 2 × 400 steps of one sphere.
    let (r, rho, kn, g) = (1.0e-3, 2650.0, 2.0e3, 9.81);
    let m = sphere_mass(r, rho);
    let ds = m * g / kn;
    let omega = (kn / m).sqrt();
    let gamma_n = 2.0 * omega;
    let limit = verlet_limit(omega, gamma_n);
    assert_eq!(Hooke::NAME, "hooke");
    let growth = |dt| resting_sphere_growth(NormalModel::Hooke, r, rho, kn, gamma_n, ds, dt);
    let stable = growth(0.9 * limit);
    let unstable = growth(1.1 * limit);
    assert!(stable < 1e-6, "0.9 × limit: |Δz|/ε = {stable}");
    assert!(unstable > 1e2, "1.1 × limit: |Δz|/ε = {unstable}");
}
