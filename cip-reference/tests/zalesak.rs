//! Verification case 2: Zalesak's slotted disc (Zalesak, J. Comput. Phys. 31 (1979) 335) in
//! solid-body rotation, one revolution, 100 × 100 cells. Set-up, shape-error definition and
//! measured values: [`cip_reference::verification::zalesak`]. The issue asks for a shape
//! error ≤ 10 % and a mass error ≤ 1e-6 with the conservative variant.

use cip_reference::verification::{zalesak, Zalesak, ZalesakScheme};

fn report(scheme: ZalesakScheme) -> Zalesak {
    let r = zalesak(scheme);
    println!(
        "Zalesak {scheme:?}: half turn shape {:.2} % (L1 {:.1} %); full turn shape {:.2} % \
         (L1 {:.1} %), mass error {:.2e}, phi in [{:.3}, {:.3}]",
        100.0 * r.half_turn_shape,
        100.0 * r.half_turn_l1,
        100.0 * r.shape,
        100.0 * r.l1,
        r.mass_error,
        r.phi_min,
        r.phi_max
    );
    assert!(
        r.half_turn_shape <= 0.10,
        "half-turn shape error {}",
        r.half_turn_shape
    );
    assert!(r.shape <= 0.10, "shape error {}", r.shape);
    r
}

#[test]
fn slotted_disc_one_revolution_cip() {
    // Cost: ~0.4 s (628 steps of 10⁴ cells). Reference: the function's doc (exact = initial disc).
    report(ZalesakScheme::Cip);
}

#[test]
fn slotted_disc_one_revolution_quasi_monotone_cip() {
    // Cost: ~0.4 s (628 steps of 10⁴ cells). Reference: the function's doc; the clipped
    // variant (the solver's default) must stay within [0, 1] and meet the same criterion.
    let r = report(ZalesakScheme::QuasiMonotoneCip);
    assert!(r.phi_min >= 0.0 && r.phi_max <= 1.0, "φ outside [0, 1]");
}

#[test]
fn slotted_disc_one_revolution_csl2() {
    // Cost: ~0.2 s (628 steps of 10⁴ cells, 2 sweeps × 2 line sets). Reference: the function's
    // doc; conservation is exact up to round-off (telescoping fluxes, no wall flux).
    let r = report(ZalesakScheme::Csl2);
    assert!(r.mass_error.abs() <= 1e-6, "mass error {}", r.mass_error);
}

#[test]
fn slotted_disc_one_revolution_limited_csl2() {
    // Cost: ~0.3 s (as above plus the limiter pass). Reference: the function's doc;
    // conservation exact as for CSL2 (the limiter changes the profile, not the flux form),
    // and the bound-limited 1D steps keep φ within [0, 1] up to the split compression, which is
    // zero for this divergence-free rotation up to round-off of the discrete divergence:
    // allowed 1e-3 outside.
    let r = report(ZalesakScheme::LimitedCsl2);
    assert!(r.mass_error.abs() <= 1e-6, "mass error {}", r.mass_error);
    assert!(
        r.phi_min >= -1e-3 && r.phi_max <= 1.0 + 1e-3,
        "φ in [{}, {}]",
        r.phi_min,
        r.phi_max
    );
}
