//! `harness fig3` at the `ci` size (DEM d = 0.25 m, ~3,300 discs; CIP 200 × 80 cells of 0.25 m):
//! the scores are finite and within bounds set at about twice the errors measured at this coarse
//! size (front advance 23 %, profile 1.5, IoU 0.30 at 1.0 s), and a run with gravity off — in
//! which nothing collapses — fails every score (SPEC §4). Then a small `--sweep` (2 DEM × 2 CIP
//! runs on the same packing): every pair is scored, the best point minimises J at 0.5 s, the
//! report and heat map are written, and a second sweep takes every run from the cache.
//! Cost: settling ~36,000 steps of 3,300 discs, three 1 s runs of both methods and four short
//! sweep runs, ~60 s.

mod common;

use harness::fig3::{run, Fig3Options};
use harness::fig3_sweep::{self, SweepOptions, SweepSpec};

#[test]
fn ci_size_scores_are_finite_and_bounded_and_gravity_off_fails_them() {
    let dir = common::scratch_dir("fig3");
    std::env::set_var("GEOFLOW_CACHE", dir.join("cache"));
    let opts = Fig3Options {
        size: "ci".into(),
        until: 1.0,
        report_dir: dir.join("reports"),
        out_dir: dir.join("out"),
        progress: false,
        no_gravity: false,
        peers: false,
        normal_law: Default::default(),
    };
    let r = run(&opts).unwrap();
    assert_eq!(r.snapshots.len(), 3);
    for s in &r.snapshots {
        let sc = &s.scores;
        assert!(
            sc.profile_error.is_finite() && sc.iou_changed.is_finite(),
            "{s:?}"
        );
        assert!(sc.front_advance_error.is_finite(), "{s:?}");
    }
    let last = &r.snapshots[2].scores;
    assert!(last.front_advance_error <= 0.5, "{last:?}");
    assert!(last.profile_error <= 3.0, "{last:?}");
    assert!(last.iou_changed >= 0.15, "{last:?}");
    assert!(
        r.cip_mass_error < 1e-9,
        "CIP-CSL2 conserves mass: {}",
        r.cip_mass_error
    );
    assert!(dir.join("reports/fig3.png").exists() && dir.join("reports/fig3.md").exists());

    let still = run(&Fig3Options {
        no_gravity: true,
        ..opts
    })
    .unwrap();
    let s = &still.snapshots[2].scores;
    // NaN (nothing advanced) counts as a failure too: each comparison is then false.
    let front_ok = s.front_advance_error <= 0.5;
    let profile_ok = s.profile_error <= 3.0;
    let iou_ok = s.iou_changed >= 0.15;
    assert!(
        !front_ok && !profile_ok && !iou_ok,
        "a run without gravity must fail every score: {s:?}"
    );

    // A small sweep on the same (cached) packing.
    let sweep = SweepOptions {
        size: "ci".into(),
        report_dir: dir.join("reports"),
        progress: false,
        fresh: false,
        spec: Some(SweepSpec {
            calibrate_at: 0.5,
            friction: vec![0.3],
            drag: vec![0.0, 5.0],
            eta0: vec![10.0, 100.0],
            cohesion: vec![800.0],
            kn_factors: vec![1.0],
            kn_size: None,
            kn_grid: false,
        }),
    };
    let a = fig3_sweep::run(&sweep).unwrap();
    assert_eq!(a.grid.len(), 4);
    let j = |p: &fig3_sweep::Pair| p.objective(0.5);
    assert!(a.grid.iter().all(|p| j(&a.best) <= j(p)), "{a:?}");
    assert!(j(&a.best).is_finite() && j(&a.best) < 2.0, "{:?}", a.best);
    assert!(
        dir.join("reports/fig3_sweep.md").exists() && dir.join("reports/fig3_sweep.png").exists()
    );
    let again = fig3_sweep::run(&sweep).unwrap();
    assert_eq!(again.runs.0, 0, "a second sweep redoes nothing");
    assert_eq!(again.best.scores, a.best.scores);
    let _ = std::fs::remove_dir_all(&dir);
}
