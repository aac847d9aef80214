//! `harness cost fig3 --size ci` (issue 7): three-rung ladders of the DEM time step, the DEM
//! grain diameter, the CIP cell size and the CIP CFL number on Figure 3 at the `ci` size, three
//! seeds per DEM rung. Asserted, against the finest rung of each ladder (the reference, same
//! seed): the DEM discretisation error falls from the coarsest grain to the middle one by more
//! than the two rungs' seed spreads together (measured 37 ± 5 % → 18 ± 2 %); the time-step
//! ladder's mean error falls (measured 4.7 ± 1.3 % → 3.2 ± 0.7 %: less than the spread, so only
//! the means are compared); the CIP's falls with the cell size and the CFL number (deterministic:
//! one run per rung; measured 5.4 % → 2.5 % and 0.7 % → 0.2 %); the skins give bit-identical
//! profiles; the recommendation's check run (new seed, not from the cache) lands within its
//! bound; the report and figure are written; and a second invocation takes every run but the
//! check from the cache.
//! Cost: settling of 3 seeds at 3 grain sizes + the check seed (~3,300 discs at d = 0.25 m),
//! ~25 DEM runs of 1 s and 6 CIP runs, about 3 min on 2 cores.

mod common;

use harness::cost::{self, Knob};

fn ladder(r: &cost::CaseReport, k: Knob) -> &cost::Ladder {
    r.ladders.iter().find(|l| l.knob == k).unwrap()
}

#[test]
fn ci_ladders_converge_and_the_recommendation_holds_for_a_new_seed() {
    let (dir, opts) = common::cost_ci("cost-fig3");
    let r = cost::run("fig3", &opts).unwrap();
    assert!(
        r.points.iter().all(|p| p.failed.is_none() && !p.missing),
        "{:?}",
        r.points
            .iter()
            .filter(|p| p.failed.is_some())
            .collect::<Vec<_>>()
    );
    let d = ladder(&r, Knob::Diameter);
    assert_eq!(d.rungs.len(), 3);
    common::assert_falls_beyond_spread(d);
    let dt = ladder(&r, Knob::DtFraction);
    assert!(dt.rungs.iter().all(|g| g.runs >= 3));
    assert!(
        dt.rungs[0].disc.0 > dt.rungs[1].disc.0,
        "time-step error must fall: {:?} → {:?}",
        dt.rungs[0].disc,
        dt.rungs[1].disc
    );
    for k in [Knob::CellSize, Knob::Cfl] {
        let l = ladder(&r, k);
        assert!(
            l.rungs[0].disc.0 > l.rungs[1].disc.0 && l.rungs[1].disc.0 > 0.0,
            "{k:?}: {:?}",
            l.rungs.iter().map(|g| g.disc.0).collect::<Vec<_>>()
        );
        assert_eq!(l.rungs[2].disc.0, 0.0, "the finest rung is the reference");
        assert!(
            l.order.is_some_and(|p| p > 0.0),
            "{k:?} order {:?}",
            l.order
        );
    }
    assert_eq!(
        r.skin_identical,
        Some(true),
        "the skin is not an accuracy knob"
    );
    let check = r.check.as_ref().expect("a check run");
    assert!(check.passed, "{check:?}");
    assert!(dir.join("reports/cost.md").exists());
    assert!(dir.join("reports/cost_fig3.png").exists());

    // Everything but the check comes from the cache the second time.
    let again = cost::run("fig3", &opts).unwrap();
    assert!(
        again.points.iter().all(|p| p.cached),
        "second run recomputed"
    );
    assert_eq!(again.points.len(), r.points.len());
}
