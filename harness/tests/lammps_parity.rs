//! Parity with real LAMMPS: `pair_style gran/hertz/history` + `fix wall/gran hertz/history` +
//! `fix gravity` + `fix nve/sphere` (+ `fix enforce2d` in 2D), through [`harness::parity`].
//!
//! Reference: the golden fixtures in `data/fixtures/lammps/` (see its README.md), produced by
//! `LAMMPS (29 Sep 2021 - Update 2)` (Debian 12 package `lammps 20220106.git7586adbb6a+ds1-2+b2`,
//! serial, `units si`). Each case is compared at steps 0, 1, 10 and 100 in x, v, ω, F, τ, the
//! pair and wall shear histories and the contact sets; it must match to [`parity::TOL`] = 1e-10
//! (norm-wise relative, with the floor [`parity::FLOOR_FRAC`] explained there).
//!
//! Three more tests perturb the physics (γ_t → −γ_t; μ = 0.49 instead of 0.5; the Hertz law on
//! the Hooke fixture) and require a mismatch above 1e-6, to show that the comparison can fail.
//!
//! Cost: each case is ~200 particles × 100 steps plus parsing ~0.5 MB of text, ~10 ms
//! single-threaded optimised (the workspace's test profile is opt-level 3); the whole file runs
//! in well under 0.1 s.

use harness::parity::{self, ParityReport, Perturbation, TOL};

fn assert_parity(case: &str) {
    let rep = parity::run_case(case).unwrap_or_else(|e| panic!("{e:#}"));
    println!("{rep}");
    assert!(rep.contact_sets_match, "{case}: {:?}", rep.mismatches);
    assert!(
        rep.worst <= TOL,
        "{case}: differs from LAMMPS by {:.3e} (> {TOL:e}): {:?}",
        rep.worst,
        rep.max_rel
    );
    assert!(rep.passed());
}

fn assert_detected(rep: &ParityReport) {
    println!("{rep}");
    assert!(rep.worst > 1e-6, "max error only {:.3e}", rep.worst);
    assert!(!rep.passed());
}

/// Reference: `parity3d` fixture (195 spheres, floor zplane 0), LAMMPS 29 Sep 2021 - Update 2.
/// Cost: ~10 ms optimised.
#[test]
fn parity3d_matches_lammps() {
    assert_parity("parity3d");
}

/// Reference: `parity3d_cyl` fixture (181 spheres, floor + zcylinder R_c = 0.0158 with
/// r_wall = −2 R_c), LAMMPS 29 Sep 2021 - Update 2. Cost: ~10 ms optimised.
#[test]
fn parity3d_cyl_matches_lammps() {
    assert_parity("parity3d_cyl");
}

/// Reference: `parity3d_limit` fixture (data.parity3d, 50× damping, pair `limit_damping`, the
/// wall without it), LAMMPS 29 Sep 2021 - Update 2. Cost: ~10 ms optimised.
#[test]
fn parity3d_limit_matches_lammps() {
    assert_parity("parity3d_limit");
}

/// Reference: `parity2d` fixture (200 discs, floor yplane 0, enforce2d), LAMMPS 29 Sep 2021 -
/// Update 2. Cost: ~10 ms optimised.
#[test]
fn parity2d_matches_lammps() {
    assert_parity("parity2d");
}

/// Reference: `parity3d_hooke` fixture (data.parity3d, `pair_style gran/hooke/history` and
/// `fix wall/gran hooke/history`, k_n = 2e4 N/m, k_t = 5.72e3 N/m, γ_n = 5e3 1/s, γ_t = 2.5e3
/// 1/s, μ = 0.5): dem-core's Hooke normal law. LAMMPS 29 Sep 2021 - Update 2. Cost: ~10 ms.
#[test]
fn parity3d_hooke_matches_lammps() {
    assert_parity("parity3d_hooke");
}

/// Reference: `parity2d_hooke` fixture (data.parity2d, `gran/hooke/history` with the Hooke
/// reading of the paper's Table 1, k_n = 1e6 N/m, k_t = 2.9e5 N/m, γ_n = 1e3 1/s, enforce2d),
/// LAMMPS 29 Sep 2021 - Update 2. Cost: ~10 ms.
#[test]
fn parity2d_hooke_matches_lammps() {
    assert_parity("parity2d_hooke");
}

/// The Hooke fixture is not passed by the Hertz law: the same system with `normal = Hertz`
/// must differ from it by more than 1e-6 (the law is really exercised). Cost: ~10 ms.
#[test]
fn parity_detects_the_wrong_normal_law() {
    let rep = parity::run_perturbed("parity3d_hooke", Perturbation::HertzLaw)
        .unwrap_or_else(|e| panic!("{e:#}"));
    assert_detected(&rep);
}

/// Every listed case has a test above.
#[test]
fn cases_are_the_tested_ones() {
    assert_eq!(
        parity::CASES,
        [
            "parity3d",
            "parity3d_cyl",
            "parity3d_limit",
            "parity2d",
            "parity3d_hooke",
            "parity2d_hooke"
        ]
    );
}

/// The check is sensitive: parity3d with the tangential damping's sign flipped (γ_t → −γ_t, set
/// after `Simulation::new` because validation refuses a negative γ_t) must differ from the same
/// LAMMPS fixture by more than 1e-6 somewhere by step 100. Cost: ~10 ms optimised.
#[test]
fn parity_detects_flipped_tangential_damping() {
    let rep = parity::run_perturbed("parity3d", Perturbation::FlipTangentialDamping)
        .unwrap_or_else(|e| panic!("{e:#}"));
    assert_detected(&rep);
}

/// The check is sensitive to the history/Coulomb branch: parity3d with μ = 0.49 instead of 0.5
/// must differ from the LAMMPS fixture by more than 1e-6 somewhere by step 100.
/// Cost: ~10 ms optimised.
#[test]
fn parity_detects_changed_friction() {
    let rep = parity::run_perturbed("parity3d", Perturbation::Friction(0.49))
        .unwrap_or_else(|e| panic!("{e:#}"));
    assert_detected(&rep);
}

/// A missing case is an error, not a panic.
#[test]
fn unknown_case_is_an_error() {
    let e = parity::run_case("no_such_case").unwrap_err();
    assert!(format!("{e:#}").contains("in.no_such_case"), "{e:#}");
}
