//! The sand column (`ci` size) run by LAMMPS and LIGGGHTS from geoflow's packing, through the
//! translators of `harness/src/peers/`, measured by the same pile code; the Figure 3 block in
//! LAMMPS and LIGGGHTS, its CIP scene in interFoam; YADE's Hertz–Mindlin probed (issue 10).
//!
//! Each test needs its peer installed. Without it the test says so and passes, unless the
//! environment variable `GEOFLOW_REQUIRE_PEERS` names the peer (`.ci/run` installs LAMMPS and
//! LIGGGHTS and sets it), so CI cannot skip them silently.
//!
//! Cost: per test one `ci` preparation (shared with tests/column.rs through the packing cache,
//! ~10 s when not cached) and 1,485 spheres × 37,500 steps in each code: ~10 s geoflow, ~10 s
//! LAMMPS, ~20 s LIGGGHTS on 2 cores.

use harness::column::{self, Law};
use harness::column_peers::{self, early_worst, EARLY_BAND, EARLY_UNTIL};
use harness::peers::{self, Peer};

fn required(p: Peer) -> bool {
    std::env::var("GEOFLOW_REQUIRE_PEERS")
        .is_ok_and(|v| v.split(',').any(|x| x.trim() == p.package()))
}

/// Runs the comparison of `set` (fresh, not from the cache) or returns `None` when the peer is
/// missing and not required.
fn compare(peer: Peer, set: &str) -> Option<column_peers::Comparison> {
    if !peers::find(peer).available() {
        assert!(!required(peer), "{}", peers::missing(peer));
        eprintln!("skipped: {}", peers::missing(peer));
        return None;
    }
    let (b, _) = column::load().expect("column.toml");
    let law: Law = column::law_of(&b.sets[set], None).expect("law");
    // One folder per test (the tests run in parallel in one process; a shared folder was
    // removed by the first to finish while the other still ran).
    let out = std::env::temp_dir().join(format!("geoflow-peers-test-{}-{set}", std::process::id()));
    let rep = column_peers::run(
        &b,
        "ci",
        &[1],
        &[(set.to_string(), law)],
        &out,
        false,
        true,
        true,
    )
    .expect("comparison runs");
    let _ = std::fs::remove_dir_all(&out);
    assert!(rep.skipped.is_empty(), "skipped: {:?}", rep.skipped);
    let c = rep
        .comparisons
        .into_iter()
        .find(|c| c.peer == peer)
        .expect("a comparison");
    let p = &c.pairs[0];
    // The translation ran and its dump parsed: one frame per sample, every sphere in it.
    assert_eq!(p.peer.series.len(), p.geoflow.series.len(), "frames");
    assert_eq!(p.peer.particles, p.geoflow.particles);
    assert!(p.peer.steps > 0 && p.peer.wall_seconds > 0.0);
    Some(c)
}

/// LAMMPS `gran/hertz/history` on set 1 (the paper literally, a law LAMMPS has exactly): D99
/// within 0.5 % up to t = 0.16 s, while the two runs still follow the same trajectory.
/// The golden parity fixtures (tests/lammps_parity.rs) show agreement to 1e-10 over the first
/// 100 steps; after that the runs differ by round-off amplified by the collisions until chaos
/// separates them. Issue 10's criterion, D99 within 2 % up to 0.2 s, is judged by the report
/// (`harness column --peers`, default size, 3 seeds; worst 0.48–1.21 %). At this `ci` size
/// (1,486 grains of 8 mm) 0.2 s is past the separation: measured after the force pass began
/// summing in partner-index order (issue 9; the physics unchanged), seeds 1–3 agree to 4
/// digits up to 0.14 s, differ by at most 0.12 % at 0.16 s and by 2.35 / 1.73 / 0.66 % at
/// 0.20 s (seed 1 under the earlier partner-id order: 0.35 %). So this test holds the part
/// before the separation to a band 4× the largest difference measured there, and prints the
/// worst difference up to 0.2 s; a mistranslated law (damping, friction, the wall) moves D99
/// by several per cent within the first 0.1 s.
#[test]
fn lammps_column_d99_within_half_a_percent_to_0_16_s() {
    let Some(c) = compare(Peer::Lammps, "literal") else {
        return;
    };
    let p = &c.pairs[0];
    let at = |s: &[column_peers::Point], t: f64| {
        s.iter()
            .find(|q| (q.t - t).abs() < 1e-3)
            .map(|q| q.d99)
            .expect("a sample at t")
    };
    let worst_until = |until: f64| {
        p.geoflow
            .series
            .iter()
            .filter(|g| g.t <= until + 1e-9)
            .map(|g| (g.d99 - at(&p.peer.series, g.t)).abs() / at(&p.peer.series, g.t))
            .fold(0.0, f64::max)
    };
    eprintln!(
        "D99 worst difference: {:.2} % up to 0.16 s, {:.2} % up to {EARLY_UNTIL} s (report band \
         {:.0} %)",
        100.0 * worst_until(0.16),
        100.0 * early_worst(p),
        100.0 * EARLY_BAND
    );
    let w = worst_until(0.16);
    assert!(
        w <= 0.005,
        "D99 differs by {:.2} % before t = 0.16 s",
        100.0 * w
    );
    // The pile spreads in both (from 9.6 cm to ~30 cm by 0.2 s at this size).
    assert!(at(&p.peer.series, 0.2) > 2.0 * p.peer.series[0].d99);
}

/// LIGGGHTS `model hertz tangential history rolling_friction epsd2` on set 2 (restitution
/// damping, EPSD2), geoflow with LIGGGHTS's k_t: the final D_h within 5 % of geoflow's.
/// Band: 2 × the difference measured on this seed (2.3 %; D99 within 1.34 % up to 0.2 s),
/// which comes from the one law difference left, LIGGGHTS's sliding rule (spring capped at
/// μ|F_n|, no damping while sliding), and from chaos after 0.2 s (the seed spread of D_h at the
/// default size is 0.3–1.6 %); a translation error (a wrong Y, e or μ_r) moves D_h far more (the
/// sweep's D_h spans 24–29 cm over μ_r 0.1–0.6 and e 0.3–0.6).
#[test]
fn liggghts_column_final_diameter_within_5_percent() {
    let Some(c) = compare(Peer::Liggghts, "published") else {
        return;
    };
    let p = &c.pairs[0];
    let g = p.geoflow.series.last().expect("series").d_h;
    let l = p.peer.series.last().expect("series").d_h;
    assert!(
        g > 0.15 && l > 0.15,
        "piles spread: geoflow {g} m, LIGGGHTS {l} m"
    );
    assert!(
        (g - l).abs() / l <= 0.05,
        "final D_h: geoflow {:.2} cm, LIGGGHTS {:.2} cm",
        100.0 * g,
        100.0 * l
    );
    assert!(p.geoflow.at_rest == Some(true), "set 2 comes to rest");
}

/// The Figure 3 DEM block (`ci` size) in LAMMPS without cohesion, beside geoflow on the same
/// cohesionless scene and packing: the changed regions of the two codes overlap (IoU ≥ 0.9) and
/// their front advances agree within 10 % at every snapshot time. Measured: IoU 1.000 / 1.000 /
/// 0.978 and front advance error 0 / 0 / 2.7 % at 0.1 / 0.5 / 1.0 s; the bands are ~4× the
/// measured differences, which grow from round-off through the collisions; a wrong drag
/// coefficient (`fix viscous`) or a lost wall moves the 1 s front by metres (the drag rate is
/// 3 /s at d = 0.25 m). Cost: ~3,300 discs × 2,000 steps per code, a few seconds.
#[test]
fn lammps_fig3_block_matches_geoflow_without_cohesion() {
    if !peers::find(Peer::Lammps).available() {
        assert!(!required(Peer::Lammps), "{}", peers::missing(Peer::Lammps));
        eprintln!("skipped: {}", peers::missing(Peer::Lammps));
        return;
    }
    let b = harness::fig3::load_benchmark().expect("fig3.toml");
    let (dp, _) = harness::fig3::default_params(&b).expect("params");
    let out = std::env::temp_dir().join(format!("geoflow-fig3-peers-{}", std::process::id()));
    let pair = harness::fig3_peers::run(&b, "ci", 1.0, &dp, &out, false, true, true)
        .expect("runs")
        .expect("computed");
    let _ = std::fs::remove_dir_all(&out);
    for t in [0.1, 0.5, 1.0] {
        let l = harness::fig3::sample_at(&pair.peer.samples, t).expect("LAMMPS sample");
        let s = pair
            .geoflow
            .scores_against(&l.profile, &pair.peer.profile0, t, b.h_f)
            .expect("scores");
        assert!(s.iou_changed >= 0.9, "t = {t}: {s:?}");
        assert!(s.front_advance_error <= 0.1, "t = {t}: {s:?}");
    }
}

/// The Figure 3 DEM block (`ci` size) in LIGGGHTS **with** SJKR cohesion (2D discs,
/// `soft_particles yes` for the 1 MPa material), beside geoflow on LIGGGHTS's law (k_t = 8G*,
/// restitution e matching γ_n) from the same packing: IoU of the changed regions ≥ 0.88 and
/// front advance error ≤ 12 % at every snapshot time. Measured (ci, 2 cores): IoU 0.999 / 0.967
/// / 0.945 and front advance error 0 / 5.6 / 0 % at 0.1 / 0.5 / 1.0 s; 5.6 % is one 0.25 m
/// profile column of the 4.5 m advance, so the front band is two columns and the IoU band twice
/// the measured 1 − IoU. What is left between the codes is LIGGGHTS's sliding rule and its
/// Coulomb limit with cohesion (both noted in the report) and round-off grown by collisions. A
/// translation error moves far more: the 3D density basis (LIGGGHTS's 2D mass is π r² ρ) would
/// give grains 0.17× the mass and a 6× faster drag rate, a wrong `fix viscous` coefficient
/// moves the 1 s front by metres (the LAMMPS test above). Cost: ~3,300 discs × 2,000 steps,
/// ~11 s LIGGGHTS and ~2 s geoflow on 2 cores, plus the shared `ci` packing.
#[test]
fn liggghts_fig3_block_matches_geoflow_with_cohesion() {
    if !peers::find(Peer::Liggghts).available() {
        assert!(
            !required(Peer::Liggghts),
            "{}",
            peers::missing(Peer::Liggghts)
        );
        eprintln!("skipped: {}", peers::missing(Peer::Liggghts));
        return;
    }
    let b = harness::fig3::load_benchmark().expect("fig3.toml");
    let (dp, _) = harness::fig3::default_params(&b).expect("params");
    assert!(dp.cohesion > 0.0, "the Figure 3 scene has cohesion");
    let out = std::env::temp_dir().join(format!("geoflow-fig3-liggghts-{}", std::process::id()));
    let pair = harness::fig3_peers::run_liggghts(&b, "ci", 1.0, &dp, &out, false, true, true)
        .expect("runs")
        .expect("computed");
    let _ = std::fs::remove_dir_all(&out);
    assert_eq!(pair.peer.particles, pair.geoflow.particles);
    assert!(pair.notes.iter().any(|n| n.contains("soft_particles")));
    for t in [0.1, 0.5, 1.0] {
        let l = harness::fig3::sample_at(&pair.peer.samples, t).expect("LIGGGHTS sample");
        let s = pair
            .geoflow
            .scores_against(&l.profile, &pair.peer.profile0, t, b.h_f)
            .expect("scores");
        assert!(s.iou_changed >= 0.88, "t = {t}: {s:?}");
        assert!(s.front_advance_error <= 0.12, "t = {t}: {s:?}");
    }
}

/// YADE's Hertz–Mindlin, the reason `harness column --peers` does not run it
/// (`peers/yade.rs`), measured on the installed YADE: at fixed tangential slip a 4× overlap
/// increase leaves the shear force unchanged (incremental spring; geoflow's total spring would
/// double it: √4), and a sphere resting on a wall implies R_eff = R/2 (geoflow: R); two spheres
/// give R_eff = R/2 in both (a check of the probe). References: `pkg/dem/HertzMindlin.cpp`
/// (`shearElastic -= ks·v_s·dt`) and `Ig2_Wall_Sphere_ScGeom` (`radius1 = radius2 = R`).
/// Measured with yade 2023.02a: ×1.006, R_eff/R = 0.50000, pair 1.00000. If a YADE release
/// changes either, the test fails and the YADE translation should be reconsidered. Cost: ~3 s.
#[test]
fn yade_hertz_mindlin_differs_where_the_report_says() {
    if !peers::find(Peer::Yade).available() {
        assert!(!required(Peer::Yade), "{}", peers::missing(Peer::Yade));
        eprintln!("skipped: {}", peers::missing(Peer::Yade));
        return;
    }
    let dir = std::env::temp_dir().join(format!("geoflow-yade-probe-{}", std::process::id()));
    let p = harness::peers::yade::run_probe(&dir).expect("probe runs");
    let _ = std::fs::remove_dir_all(&dir);
    assert!((p.overlap_ratio - 4.0).abs() < 0.05, "{p:?}");
    assert!(
        (p.shear_ratio - 1.0).abs() < 0.02,
        "incremental shear: {p:?}"
    );
    assert!((p.wall_reff_ratio - 0.5).abs() < 1e-3, "wall R_eff: {p:?}");
    assert!((p.pair_reff_ratio - 1.0).abs() < 1e-3, "pair R_eff: {p:?}");
}

/// The Figure 3 CIP scene (`ci` size, 0.25 m cells) in OpenFOAM interFoam against geoflow's
/// CIP: two solvers of the same Bingham two-phase problem (different advection: MULES vs CSL2,
/// open vs closed top). At 1.0 s: front advance error ≤ 20 % and IoU of the changed region ≥ 0.7.
/// Measured 8.8 % and 0.868 (0.5 s: 9.1 %, 0.717); the front bands are twice the measured
/// difference, which is one or two 0.25 m profile columns. Needs `openfoam` (not installed by
/// CI: 100 MB); skipped without it unless `GEOFLOW_REQUIRE_PEERS` names it. Cost: ~10 s CIP,
/// ~10 s interFoam.
#[test]
fn openfoam_fig3_matches_cip() {
    if !peers::find(Peer::OpenFoam).available() {
        assert!(
            !required(Peer::OpenFoam),
            "{}",
            peers::missing(Peer::OpenFoam)
        );
        eprintln!("skipped: {}", peers::missing(Peer::OpenFoam));
        return;
    }
    let b = harness::fig3::load_benchmark().expect("fig3.toml");
    let (_, cp) = harness::fig3::default_params(&b).expect("params");
    let cip = harness::fig3::run_cip(&b, "ci", 1.0, &cp, false, &[], &mut |_| Ok(())).expect("CIP");
    let out = std::env::temp_dir().join(format!("geoflow-foam-peers-{}", std::process::id()));
    let foam = harness::fig3_peers::run_openfoam(&b, "ci", 1.0, &cp, &out, true, true)
        .expect("runs")
        .expect("computed");
    let _ = std::fs::remove_dir_all(&out);
    let a = harness::fig3::sample_at(&foam.samples, 1.0).expect("interFoam at 1 s");
    let c = harness::fig3::sample_at(&cip.samples, 1.0).expect("CIP at 1 s");
    let s = harness::metrics::scores(&a.profile, &c.profile, &foam.profile0, &cip.profile0, b.h_f);
    assert!(s.front_advance_error <= 0.2, "{s:?}");
    assert!(s.iou_changed >= 0.7, "{s:?}");
}
