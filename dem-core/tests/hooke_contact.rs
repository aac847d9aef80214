//! The Hooke (linear spring–dashpot) normal law (`contact/hooke.rs`, LAMMPS
//! `gran/hooke/history`) in a head-on collision of two equal spheres, no gravity.
//!
//! Reference: the damped linear oscillator. With F_n = k_n δ − m_eff γ_n v_n the overlap obeys
//! δ'' + γ_n δ' + (k_n/m_eff) δ = 0 from first touch, so δ(t) = (v/ω_d) e^(−γ_n t/2) sin(ω_d t),
//! ω_d = √(k_n/m_eff − (γ_n/2)²): the contact lasts t_c = π/ω_d (δ returns to 0; LAMMPS lets the
//! damping pull, so the spheres separate exactly there) and the separation speed is
//! e = exp(−γ_n t_c/2) times the approach speed, at any impact speed. With the restitution slot
//! (LIGGGHTS `normal_model_hooke.h` mapping) e must be the requested value. The energy budget
//! must close as well (the spring and the tangential spring are exact for a linear law).
//!
//! dt = t_c/2000; the contact times are read from the gap crossing zero, linearly interpolated
//! between steps, so the measurement error is O(dt²). Undamped, t_c and e match to ~1e-7; with
//! damping the step's first-order error (the damping force uses the half-step velocity, LAMMPS
//! `fix nve/sphere`) is O(ζ dt/t_c): measured 2.8e-4 at ζ = 0.4, hence the 1e-3 tolerance, and
//! the error must fall by ≥ 3× when dt is divided by 4 (it is the step, not the model).
//!
//! Cost: 10 collisions of 2 spheres, 2,000–8,000 steps each: about 1.5 s optimised.

use dem_core::contact::hooke;
use dem_core::contact::normal::NormalModel;
use dem_core::contact::restitution_damping::DampingModel;
use dem_core::contact::ContactParams;
use dem_core::{Particles, SimConfig, Simulation, Vect};

const R: f64 = 1.0e-3;
const RHO: f64 = 2650.0;
/// N/m.
const KN: f64 = 2.0e3;

struct Collision {
    t_contact: f64,
    restitution: f64,
    budget_residual: f64,
}

/// A head-on collision at approach speed `v_app` with LAMMPS γ_n (1/s) or a restitution slot.
fn collide(gamma_n: f64, damping: DampingModel, v_app: f64, dt: f64) -> Collision {
    let mut p = Particles::<3>::default();
    let gap = 0.02 * R;
    p.push(Vect::<3>::new(-R - gap, 0.0, 0.0), R, RHO);
    p.push(Vect::<3>::new(R + gap, 0.0, 0.0), R, RHO);
    p.v[0] = Vect::<3>::new(0.5 * v_app, 0.0, 0.0);
    p.v[1] = Vect::<3>::new(-0.5 * v_app, 0.0, 0.0);
    let cfg = SimConfig::<3> {
        dt,
        skin: 0.2 * R,
        contact: ContactParams {
            kn: KN,
            kt: KN * 2.0 / 7.0,
            gamma_n,
            gamma_t: 0.5 * gamma_n,
            mu: 0.5,
            limit_damping: false,
        },
        damping,
        normal: NormalModel::Hooke,
        check_every: 0,
        ..Default::default()
    };
    let mut sim = Simulation::new(cfg, p, vec![]).expect("simulation");
    let gap_of = |sim: &Simulation<3>| {
        let x = &sim.particles.x;
        (x[1] - x[0]).norm() - 2.0 * R
    };
    let (mut t_in, mut t_out) = (None, None);
    let mut g_old = gap_of(&sim);
    let mut t_old = 0.0;
    while t_out.is_none() {
        sim.run(1).expect("run");
        let g = gap_of(&sim);
        let t = sim.time;
        let cross = t_old + (t - t_old) * g_old / (g_old - g);
        if g_old > 0.0 && g <= 0.0 {
            t_in = Some(cross);
        }
        if g_old <= 0.0 && g > 0.0 {
            t_out = Some(cross);
        }
        (g_old, t_old) = (g, t);
        assert!(t < 1.0, "the spheres never separated");
    }
    // Fly apart freely a little: the velocities are final.
    sim.run(10).expect("run");
    let idx = sim.particles.index_of();
    let (a, b) = (idx[0] as usize, idx[1] as usize);
    let v_sep = sim.particles.v[b][0] - sim.particles.v[a][0];
    let e = sim.energy();
    let e0 = 0.5 * (sim.particles.mass[0] + sim.particles.mass[1]) * (0.5 * v_app).powi(2);
    Collision {
        t_contact: t_out.unwrap() - t_in.unwrap(),
        restitution: v_sep / v_app,
        budget_residual: e.residual.abs() / e0,
    }
}

#[test]
fn head_on_contact_time_and_restitution_match_the_damped_oscillator() {
    let m_eff = 0.5 * dem_core::particles::sphere_mass(R, RHO);
    let omega = (KN / m_eff).sqrt();
    let mut report = String::new();
    for zeta in [0.0, 0.1, 0.4] {
        let gamma_n = 2.0 * zeta * omega;
        let tc = hooke::contact_time(KN, m_eff, gamma_n).unwrap();
        let e_ref = hooke::restitution(KN, m_eff, gamma_n);
        for v in [0.1, 1.0] {
            let c = collide(gamma_n, DampingModel::LammpsGamma, v, tc / 2000.0);
            let (err_t, err_e) = (c.t_contact / tc - 1.0, c.restitution - e_ref);
            report.push_str(&format!(
                "ζ = {zeta}, v = {v}: t_c {:.6e} vs {tc:.6e} ({err_t:.1e}), e {:.6} vs {e_ref:.6} \
                 ({err_e:.1e}), budget {:.1e}\n",
                c.t_contact, c.restitution, c.budget_residual
            ));
            let tol = if zeta == 0.0 { 1e-6 } else { 1e-3 };
            assert!(err_t.abs() < tol, "{report}");
            assert!(err_e.abs() < tol, "{report}");
            assert!(c.budget_residual < 1e-5, "{report}");
        }
    }
    println!("{report}");
    // First order in dt: a step 4× smaller cuts the damped errors by ≥ 3×.
    let gamma_n = 0.8 * omega;
    let tc = hooke::contact_time(KN, m_eff, gamma_n).unwrap();
    let coarse = collide(gamma_n, DampingModel::LammpsGamma, 0.1, tc / 2000.0);
    let fine = collide(gamma_n, DampingModel::LammpsGamma, 0.1, tc / 8000.0);
    let (ec, ef) = (
        (coarse.t_contact / tc - 1.0).abs(),
        (fine.t_contact / tc - 1.0).abs(),
    );
    println!("ζ = 0.4: t_c error {ec:.2e} at t_c/2000, {ef:.2e} at t_c/8000");
    assert!(ef < ec / 3.0, "t_c error {ec:.2e} → {ef:.2e}");
}

#[test]
fn hooke_restitution_slot_gives_the_requested_e() {
    // LIGGGHTS hooke: γ_n = √(4 m_eff k_n/(1 + (π/ln e)²)) (restitution_damping module doc).
    let m_eff = 0.5 * dem_core::particles::sphere_mass(R, RHO);
    let tc0 = std::f64::consts::PI * (m_eff / KN).sqrt();
    for e in [0.3, 0.8] {
        let c = collide(0.0, DampingModel::Restitution { e }, 0.5, tc0 / 2000.0);
        println!("e = {e}: measured {:.6}", c.restitution);
        assert!(
            (c.restitution - e).abs() < 1e-3,
            "e = {e}: {}",
            c.restitution
        );
        // The contact time is π/ω_d with the damping rate of that γ_n.
        let l = e.ln();
        let gamma = (4.0 * m_eff * KN / (1.0 + (std::f64::consts::PI / l).powi(2))).sqrt() / m_eff;
        let tc = hooke::contact_time(KN, m_eff, gamma).unwrap();
        assert!(
            (c.t_contact / tc - 1.0).abs() < 1e-3,
            "{} vs {tc}",
            c.t_contact
        );
    }
}
