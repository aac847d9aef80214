//! The analytic verification suite (`harness::verify`), one test per case. Each test runs the
//! full (not quick) variant and asserts that every check of the case passes; the rows are
//! printed (`cargo test -- --nocapture` shows them). Costs are for the optimised test profile on
//! a 2-core machine.

use harness::verify::{self, CaseResult};

fn assert_all(rows: &[CaseResult]) {
    assert!(!rows.is_empty(), "a case returned no checks");
    for r in rows {
        println!(
            "{}: reference {:.6e}, measured {:.6e}, rel. error {:.3e} (tol {:.1e}) {} [{:.3} s] — {}",
            r.case,
            r.reference,
            r.measured,
            r.rel_error,
            r.tolerance,
            if r.passed { "pass" } else { "FAIL" },
            r.seconds,
            r.note
        );
    }
    let failed: Vec<&str> = rows
        .iter()
        .filter(|r| !r.passed)
        .map(|r| r.case.as_str())
        .collect();
    assert!(failed.is_empty(), "failed: {failed:?}");
}

/// Case 1. Reference: Johnson, *Contact Mechanics* (1985) §11.4, Hertz impact duration
/// t_c = 2.868 (m_eff²/(R_eff E*² v))^{1/5}, E* = 3k_n/4; elastic contact ⇒ e = 1. Sphere–sphere
/// (unequal radii and masses) and sphere–wall at 0.01, 0.1, 1 m/s, dt = t_c/200.
/// Cost: 6 collisions of ~200 steps, ~0.01 s.
#[test]
fn hertz_undamped_collision() {
    assert_all(&verify::hertz_undamped_collision(false));
}

/// Case 2. Reference: Kuwabara & Kono, Jpn. J. Appl. Phys. 26, 1230 (1987); Brilliantov et al.,
/// PRE 53, 5382 (1996): for damping ∝ √δ δ̇, 1 − e ∝ v^{1/5} (exponent 0.20 ± 0.01 over 100× in v);
/// prefactor C₁ = 1.15344 (Schwager & Pöschel, PRE 57, 650, 1998). Cost: 5 collisions, ~0.01 s.
#[test]
fn hertz_damped_restitution() {
    assert_all(&verify::hertz_damped_restitution(false));
}

/// Case 2b. Reference: the damped linear oscillator (LAMMPS `gran/hooke/history`, dem-core's
/// Hooke law): t_c = π/√(k_n/m_eff − (γ_n/2)²), e = exp(−γ_n t_c/2), pair and wall, ζ = 0 and
/// 0.2, at 0.1 and 1 m/s, dt = t_c/2000. Cost: 8 collisions of ~2,100 steps, ~0.05 s.
#[test]
fn hooke_collision() {
    assert_all(&verify::hooke_collision(false));
}

/// Case 3. Reference: Hertz force balance k_n √R_eff δ^{3/2} = (load), LAMMPS Hertz form (paper
/// eq. 2; Johnson 1985 §4.2): sphere on a plane (2D, 3D) and a frictionless column of 10 spheres,
/// within 1e-6. Damping: critical γ_n (+ Stokes drag for the column; neither acts at rest).
/// Cost: 3000 + 3000 + 20 000 steps, ~0.15 s.
#[test]
fn static_overlaps() {
    assert_all(&verify::static_overlaps(false));
}

/// Case 4. Reference: rigid-body mechanics of a sphere on a plane with Coulomb friction (e.g.
/// Routh, *Dynamics of a System of Rigid Bodies*): deceleration μ g while sliding, rolling at
/// 5/7 v₀ (I = 2/5 m R², also in 2D), within 1 %. Cost: 2 × ~2500 steps, < 0.01 s.
#[test]
fn sliding_to_rolling() {
    assert_all(&verify::sliding_to_rolling(false));
}

/// Case 5. Reference: Stokes' law f = −3πηd(v − u) (the paper's eq. 4): v(t) = v_T(1 − e^{−t/τ}),
/// τ = m/(3πηd), v_T = u + g τ; max error over 8 τ within 0.5 % of v_T, for u = 0 and a
/// horizontal u (3D and 2D). Cost: 3 × 1600 steps of one particle, < 0.01 s.
#[test]
fn stokes_fall() {
    assert_all(&verify::stokes_fall(false));
}

/// Case 6. Reference: SJKR (LIGGGHTS `cohesion sjkr`, c·A with the exact lens-circle area)
/// balanced against Hertz, k_n √R_eff δ^{3/2} = c A(δ), solved by bisection; within 1e-6.
/// Cost: 3000 steps of two particles, ~0.02 s.
#[test]
fn sjkr_equilibrium() {
    assert_all(&verify::sjkr_equilibrium(false));
}

/// Case 7. Reference: energy conservation of Hamiltonian dynamics (velocity Verlet is symplectic:
/// no secular drift): 343 frictionless undamped spheres in a box of 6 planes, dt = t_c/50, max
/// |E − E₀|/E₀ over 10⁴ steps below 1e-4. Cost: 10⁴ steps × 343 particles, ~0.1–0.5 s.
#[test]
fn elastic_gas_energy() {
    assert_all(&verify::elastic_gas_energy(false));
}

/// Case 8. Reference: Newton's third law (Σ m v constant to round-off) and the angular-momentum
/// balance of LAMMPS `gran/hertz/history` lever arms (dL/dt = −Σ δ n × F_t, see the
/// `harness::verify` module doc), tolerance 1e-12 of Σ m|v| and Σ m|x||v| + I|ω|; histories stay
/// tangential (SPEC §2). Cost: 2 × 3000 steps of ~100 particles, ~0.2 s.
#[test]
fn momentum_conservation() {
    assert_all(&verify::momentum_conservation(false));
}

/// The CIP cases 1–8 (`verify::cip_cases`) in quick mode: every row passes, and every case of the
/// issue has at least one row. References: `cip_reference::verification` (each case's doc);
/// each case is also a cargo test in cip-reference/tests/. Cost ~20 s (dam break ~4 s, the
/// 0.5 / 0.25 m collapse ~7 s).
#[test]
fn cip_cases_quick() {
    let rows = verify::cip_cases(true);
    assert_all(&rows);
    for key in [
        "1D advection: square",
        "1D advection: sin²",
        "Zalesak",
        "tank at rest",
        "Poiseuille",
        "Bingham",
        "0.5 H_c",
        "2 H_c",
        "Ritter",
        "Martin & Moyce",
        "collapse",
    ] {
        assert!(
            rows.iter().any(|r| r.case.contains(key)),
            "no row for {key}"
        );
    }
}

/// `run_all` in quick mode and `write_report`: every check passes, and the Markdown file has the
/// header and one table row per check. Costs about 20 s (the DEM cases ~0.5 s, the CIP cases in
/// quick mode the rest, see `verify::cip_cases`).
#[test]
fn quick_suite_and_report() {
    let rows = verify::run_all(true);
    assert_all(&rows);
    let dir = std::env::temp_dir().join(format!("geoflow-verify-{}", std::process::id()));
    let path = dir.join("verification.md");
    verify::write_report(&rows, &path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with(
        "# geoflow verification: analytic DEM cases, LAMMPS golden parity and CIP cases"
    ));
    assert!(text.contains("- machine: ") && text.contains("- version: geoflow "));
    let table_rows = text
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| # "))
        .count();
    assert_eq!(table_rows, rows.len());
    assert!(!text.contains("FAIL"));
    std::fs::remove_dir_all(&dir).unwrap();
}
