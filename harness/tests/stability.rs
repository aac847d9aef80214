//! The stability suite (`harness::stability`, issue 8), one test per case, at the `--quick`
//! size. Each case runs once (shared by its test and by the thread test of case 7, which checks
//! the 1- vs 2-thread rows of every case); every row of the case must pass. The rows are printed
//! (`cargo test --test stability -- --nocapture` shows them). Costs are for the optimised test
//! profile on the 2-core development machine, both thread counts included.

use harness::stability::{self, Check};
use std::sync::OnceLock;

fn print(rows: &[Check]) {
    for r in rows {
        println!(
            "{}: {} — measured {:.4e}, bound {:.4e}: {} [{:.2} s] — {}",
            r.case,
            r.criterion,
            r.measured,
            r.limit,
            if r.passed { "pass" } else { "FAIL" },
            r.seconds,
            r.note
        );
    }
}

/// Asserts the rows of a case other than the thread rows (those are case 7's).
fn assert_case(rows: &[Check]) {
    let own: Vec<Check> = rows.iter().filter(|r| !r.is_threads()).cloned().collect();
    assert!(!own.is_empty(), "a case returned no checks");
    print(&own);
    let failed: Vec<String> = own
        .iter()
        .filter(|r| !r.passed)
        .map(|r| {
            format!(
                "{} ({:.4e} against {:.4e}): {}",
                r.case, r.measured, r.limit, r.note
            )
        })
        .collect();
    assert!(failed.is_empty(), "failed:\n{}", failed.join("\n"));
}

macro_rules! cached {
    ($name:ident, $f:path) => {
        fn $name() -> &'static [Check] {
            static ROWS: OnceLock<Vec<Check>> = OnceLock::new();
            ROWS.get_or_init(|| $f(true))
        }
    };
}

cached!(case1, stability::dt_limit);
cached!(case2, stability::contact_stiffness);
cached!(case3, stability::high_speed_impact);
cached!(case4, stability::cohesion_damping);
cached!(case5, stability::pile_at_rest);
cached!(case6, stability::cip_hard);

/// Case 1. Reference: the velocity-Verlet stability limit of a damped contact,
/// ω dt ≤ 2(√(1 + ζ²) − ζ) (Belytschko, Liu & Moran 2000, §6.2; `dem-core/src/timestep.rs`),
/// evaluated at the largest Hertz overlap reached at v_ref = √(2 g H). At 0.9 × the run ends
/// with its kinetic energy below the energy available; 1.1 × is refused by the scene check and,
/// forced, stops with a NonFinite error naming a particle and "time step too large" within the
/// scene's steps. A cloud of ~200 (2D) / ~400 (3D) grains falling 5 cm.
/// Cost: ~1.3 s (0.9 × and 1.1 ×, 2D and 3D, 1 and 2 threads).
#[test]
fn case1_dt_at_0_9_and_1_1_times_the_hard_limit() {
    assert_case(case1());
}

/// Case 2. Reference: the Hertz force balance k_n √R_eff δ^{3/2} = (weight above the contact)
/// (LAMMPS Hertz form, paper eq. 2) for the 10 contacts of a frictionless column, k_n = 1e4 …
/// 1e10 Pa in decades, dt = auto; within 1e-6; the mechanical energy never above its initial
/// value (by more than 1e-3 of the energy released). Cost: ~1.1 s.
#[test]
fn case2_very_stiff_and_very_soft_contacts() {
    assert_case(case2());
}

/// Case 3. References: tunnelling is a centre behind the floor or a contact at δ/R ≥ 1; the
/// issue's δ_max/R ≤ 0.05 for glass beads (E = 70 GPa, ν = 0.25 → k_n = 2E/(3(1 − ν²))) at 10,
/// 30 and 100 m/s; Hertz's δ_max = (15 m_eff v²/(16 E* √R_eff))^{2/5} for the warning on the
/// paper's soft grains (warned exactly when the prediction exceeds 0.5). Hertz itself gives
/// δ_max/R = 0.093 for one bead on the wall at 100 m/s, so the 0.05 bound fails there (and at
/// 30 m/s inside the cloud): a failure of the criterion, reported as measured. Cost: ~2 s.
#[test]
fn case3_high_speed_impact() {
    assert_case(case3());
}

/// Case 4. Reference: LAMMPS issue #4180 (cohesion + restitution damping gave NaN positions in
/// a sphere-on-sphere impact) and LAMMPS `limit_damping` (PR #2698: the normal force clipped at
/// zero before cohesion); the LAMMPS golden fixtures `parity3d` (without `limit_damping`) and
/// `parity3d_limit` (with it) to 1e-10. Cost: ~0.05 s.
#[test]
fn case4_cohesion_and_damping_at_large_overlap() {
    assert_case(case4());
}

/// Case 5. Reference: SPEC §2's at-rest measure E_kin,trans/(N m g d) < 1e-6, and a creep bound
/// of 1e-3 d fixed before the run. A settled pile (230 grains in 2D, 96 in 3D) held 10⁵ steps
/// here (the full suite: 10⁶) with restitution damping e = 0.5. Cost: ~14 s.
#[test]
fn case5_pile_at_rest() {
    assert_case(case5());
}

/// Case 6. References: CIP-CSL2 conserves the material exactly (|mass error| ≤ 1e-6); every
/// pressure PCG solve below its tolerance. Bingham η_max/η₀ = 1e6, ρ 2000 : 1.2, a thin sheet
/// and a falling jet, to 1 s. The energy row is the next test's. Cost: ~12 s.
#[test]
fn case6_cip_at_its_hardest_contrasts() {
    let rows: Vec<Check> = case6()
        .iter()
        .filter(|r| !r.case.contains("kinetic energy"))
        .cloned()
        .collect();
    assert_case(&rows);
}

/// Case 6, energy: the energy balance of an incompressible viscous flow, KE(t) ≤ PE(0) − PE(t)
/// (1 % allowance). Before the bound limiter of CIP-CSL2 this failed: with real air φ left
/// [0, 1] after ~0.8 s and grew to −3·10³ … 10⁴ where the jet met the floor, and the kinetic
/// energy exceeded what was released by 19 % (measured with the limiter: KE − ΔPE ≤ −9e-5 of
/// the largest ΔPE, φ in [0, 1.02]). Cost: shares the runs of the test above.
#[test]
fn case6_cip_kinetic_energy_stays_below_the_energy_released() {
    let rows: Vec<Check> = case6()
        .iter()
        .filter(|r| r.case.contains("kinetic energy"))
        .cloned()
        .collect();
    assert!(!rows.is_empty(), "no kinetic-energy row");
    assert_case(&rows);
}

/// Case 7. Reference: dem-core's and cip-reference's determinism contract (fixed-order
/// reductions): the final states of every case above on 1 and 2 threads are bit-identical, 2D
/// and 3D. Cost: shares the runs of cases 1–6.
#[test]
fn case7_two_and_three_dimensions_one_and_two_threads() {
    let all: Vec<Check> = [case1(), case2(), case3(), case4(), case5(), case6()]
        .iter()
        .flat_map(|rows| rows.iter().filter(|r| r.is_threads()).cloned())
        .collect();
    assert!(all.len() >= 10, "too few thread rows: {}", all.len());
    for d in ["2D", "3D"] {
        assert!(
            all.iter().any(|r| r.case.contains(d)),
            "no thread row in {d}"
        );
    }
    print(&all);
    let failed: Vec<&str> = all
        .iter()
        .filter(|r| !r.passed)
        .map(|r| r.case.as_str())
        .collect();
    assert!(failed.is_empty(), "failed: {failed:?}");
}

/// Every scene file of `data/stability/` is in the suite and parses. Cost: nothing.
#[test]
fn every_scene_file_is_in_the_suite() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/stability");
    let mut files: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.ok()?.path();
            let stem = p.file_stem()?.to_string_lossy().into_owned();
            (p.extension()? == "toml").then_some(stem)
        })
        .collect();
    files.sort();
    let mut names: Vec<String> = stability::SCENES
        .iter()
        .map(|(n, _)| n.to_string())
        .collect();
    names.sort();
    assert_eq!(files, names);
}
