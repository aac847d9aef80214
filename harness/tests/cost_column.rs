//! `harness cost column --size ci` (issue 7): three-rung ladders of the DEM time step and the
//! grain diameter (R₀/d = 3.1, 4.5, 6.25: coarse-graining) of the sand column, three seeds per
//! rung, set 2 (published sand values). Asserted: the final-diameter error against the finest
//! grain falls from the coarsest rung to the middle one by more than the two rungs' seed spreads
//! together; every skin gives bit-identical final positions; the check of the time-step
//! recommendation (a new seed, not from the cache) lands within its bound; the report is
//! written. The time-step ladder is reported, not asserted: at this size D_h changes by less
//! than the seed spread between 0.1 and 0.4 of the hard limit (measured 2.6 ± 1.1 % and
//! 2.2 ± 2.1 % against 0.1).
//! Cost: 4 packings at 8 mm (1,485 spheres) and 3 each at 11 and 16 mm, ~20 runs of up to
//! 1.5 s simulated, about 3 min on 2 cores.

mod common;

use harness::cost::{self, Knob};

#[test]
fn ci_grain_ladder_converges_beyond_the_seed_spread() {
    let (dir, opts) = common::cost_ci("cost-column");
    let r = cost::run("column", &opts).unwrap();
    assert!(r.points.iter().all(|p| p.failed.is_none() && !p.missing));
    let d = r.ladders.iter().find(|l| l.knob == Knob::Diameter).unwrap();
    assert_eq!(d.rungs.len(), 3);
    common::assert_falls_beyond_spread(d);
    assert_eq!(r.skin_identical, Some(true));
    let check = r.check.as_ref().expect("a check run");
    assert!(check.passed, "{check:?}");
    assert!(dir.join("reports/cost.md").exists());
    assert!(dir.join("reports/cost_column.png").exists());
}
