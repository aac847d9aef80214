//! Analytic verification of dem-core: small scenes whose outcome is known in closed form; and
//! the CIP verification cases of `cip_reference::verification` ([`cip_cases`]).
//!
//! Each case is a public function returning one [`CaseResult`] row per check (a case may check
//! several speeds, dimensions or quantities); [`run_all`] runs them all and [`write_report`]
//! writes the Markdown table. `harness/tests/verify.rs` runs each case as a cargo test.
//!
//! | case | reference | source |
//! |---|---|---|
//! | [`hertz_undamped_collision`] | e = 1; t_c = 2.868 (m_eff²/(R_eff E*² v))^{1/5} | Johnson, *Contact Mechanics* (1985) §11.4 |
//! | [`hertz_damped_restitution`] | 1 − e ∝ v^{1/5} | Kuwabara & Kono (1987); Brilliantov et al. (1996) |
//! | [`static_overlaps`] | δ = (k m g/(k_n √R_eff))^{2/3} | Hertz force balance |
//! | [`sliding_to_rolling`] | deceleration μ g, final speed 5/7 v₀ | rigid-body mechanics (e.g. Routh) |
//! | [`stokes_fall`] | v(t) = v_T + (v₀ − v_T) e^{−t/τ}, τ = m/(3πηd) | Stokes' law |
//! | [`sjkr_equilibrium`] | k_n √R_eff δ^{3/2} = c A(δ) | LIGGGHTS `cohesion sjkr` + Hertz |
//! | [`elastic_gas_energy`] | mechanical energy constant | Hamiltonian dynamics, velocity Verlet |
//! | [`momentum_conservation`] | Σ m v constant; dL/dt = −Σ δ n × F_t | Newton's third law; LAMMPS lever arms |
//!
//! Units SI throughout. Materials are glass-bead-like (R ≈ 1 mm, ρ = 2650 kg/m³,
//! k_n = 10 MPa in LAMMPS Hertz units) unless a case says otherwise.
//!
//! Angular momentum: `gran/hertz/history` (and so dem-core, SPEC §2) applies the tangential
//! force with the full radii as lever arms, torque −R_i n × F_t on i and −R_j n × F_t on j,
//! while the pair's forces are ±F_t at centres a distance r = R_i + R_j − δ apart. The total
//! angular momentum about the origin therefore changes at dL/dt = −Σ_contacts δ (n × F_t) — not
//! round-off. [`momentum_conservation`] checks that L changes by exactly this defect (computed
//! independently, per pair, from the stored histories) and reports the raw drift.

use dem_core::contact::hooke;
use dem_core::contact::normal::NormalModel;
use dem_core::contact::{interact, ContactParams, Geometry, LammpsSlots};
use dem_core::effects::gravity::Gravity;
use dem_core::effects::sjkr_cohesion::{pair_area, Sjkr};
use dem_core::effects::stokes_drag::StokesDrag;
use dem_core::particles::{sphere_mass, INERTIA_FACTOR};
use dem_core::rng::Rng;
use dem_core::vector::cross3;
use dem_core::walls::Wall;
use dem_core::{Particles, SimConfig, Simulation, Vect};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// One check of the verification suite.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CaseResult {
    /// Case and variant, e.g. `hertz-undamped pair v=0.1 m/s: t_c`.
    pub case: String,
    /// The analytic value.
    pub reference: f64,
    /// Where the reference comes from.
    pub source: String,
    /// What the simulation gave.
    pub measured: f64,
    /// |measured − reference| / scale (the scale is the reference unless `note` says otherwise).
    pub rel_error: f64,
    /// The largest accepted `rel_error`.
    pub tolerance: f64,
    /// `rel_error ≤ tolerance` (and finite).
    pub passed: bool,
    /// Wall-clock seconds of the simulation(s) behind this row.
    pub seconds: f64,
    /// Set-up, damping used, error scale, side observations.
    pub note: String,
}

/// Relative error |measured − reference| / |scale|.
fn rel(measured: f64, reference: f64, scale: f64) -> f64 {
    (measured - reference).abs() / scale.abs()
}

#[allow(clippy::too_many_arguments)]
fn row(
    case: impl Into<String>,
    reference: f64,
    source: &str,
    measured: f64,
    rel_error: f64,
    tolerance: f64,
    seconds: f64,
    note: impl Into<String>,
) -> CaseResult {
    CaseResult {
        case: case.into(),
        reference,
        source: source.into(),
        measured,
        rel_error,
        tolerance,
        passed: rel_error.is_finite() && rel_error <= tolerance,
        seconds,
        note: note.into(),
    }
}

/// Turns an error of a case's set-up or run into one failed row.
fn guarded(case: &str, f: impl FnOnce() -> anyhow::Result<Vec<CaseResult>>) -> Vec<CaseResult> {
    match f() {
        Ok(rows) => rows,
        Err(e) => vec![failed(case, e)],
    }
}

/// Runs every case. `quick` uses fewer speeds and steps where the check stays meaningful.
pub fn run_all(quick: bool) -> Vec<CaseResult> {
    let mut out = Vec::new();
    out.extend(hertz_undamped_collision(quick));
    out.extend(hertz_damped_restitution(quick));
    out.extend(hooke_collision(quick));
    out.extend(static_overlaps(quick));
    out.extend(sliding_to_rolling(quick));
    out.extend(stokes_fall(quick));
    out.extend(sjkr_equilibrium(quick));
    out.extend(elastic_gas_energy(quick));
    out.extend(momentum_conservation(quick));
    out.extend(lammps_parity(quick));
    out.extend(cip_cases(quick));
    out
}

/// Golden parity with LAMMPS (`crate::parity`): every fixture case (Hertz and Hooke) must match
/// to [`crate::parity::TOL`], and three perturbed runs (γ_t → −γ_t, μ = 0.49, the Hertz law on
/// the Hooke fixture) must miss by more than 1e-6, which shows that the comparison can fail.
/// Cost: ~0.06 s.
pub fn lammps_parity(_quick: bool) -> Vec<CaseResult> {
    use crate::parity::{self, Perturbation};
    let source = "LAMMPS 29 Sep 2021 (Debian lammps), data/fixtures/lammps".to_string();
    let mut out = Vec::new();
    for case in parity::CASES {
        let (r, seconds) = timed(|| parity::run_case(case));
        out.push(match r {
            Ok(rep) => CaseResult {
                case: format!("LAMMPS parity {case}: worst relative error over x, v, ω, F, τ, histories at steps 0/1/10/100"),
                reference: 0.0,
                source: source.clone(),
                measured: rep.worst,
                rel_error: rep.worst,
                tolerance: parity::TOL,
                passed: rep.passed(),
                seconds,
                note: if rep.contact_sets_match {
                    format!("{} particles; contact sets identical", rep.particles)
                } else {
                    format!("contact sets differ: {}", rep.mismatches.join("; "))
                },
            },
            Err(e) => failed(&format!("LAMMPS parity {case}"), e),
        });
    }
    for (case, name, p) in [
        (
            "parity3d",
            "γ_t → −γ_t",
            Perturbation::FlipTangentialDamping,
        ),
        ("parity3d", "μ = 0.49", Perturbation::Friction(0.49)),
        ("parity3d_hooke", "the Hertz law", Perturbation::HertzLaw),
    ] {
        let (r, seconds) = timed(|| parity::run_perturbed(case, p));
        out.push(match r {
            Ok(rep) => at_least(
                format!("LAMMPS parity sensitivity: {case} with {name} must miss by ≥ 1e-6"),
                1.0e-6,
                &source,
                rep.worst,
                seconds,
                "a perturbed physics must fail the parity check",
            ),
            Err(e) => failed(&format!("LAMMPS parity sensitivity {name}"), e),
        });
    }
    out
}

// ---------------------------------------------------------------------------------------------
// CIP cases (cip_reference::verification; each also a cargo test in cip-reference/tests/)

/// The Martin & Moyce (1952) n² = 2 surge-front points, (T, Z); source in the file's header.
pub const MARTIN_MOYCE_1952_N2: &str =
    include_str!("../../data/experiments/martin_moyce_1952_n2.csv");

/// Tolerance of the dam break's relative RMS of Z_sim − Z_exp against Martin & Moyce: 10 %,
/// the spread of published VOF/SPH/MPS codes against these data (e.g. Koshizuka & Oka,
/// Nucl. Sci. Eng. 123 (1996) 421, Fig. 7; Lethe's and PySPH's dam-break examples), set from
/// the literature, not from our result.
pub const DAM_BREAK_REL_RMS_TOL: f64 = 0.10;

/// A one-sided check: passes when `measured ≤ limit` (rel_error = measured / limit).
fn at_most(
    case: impl Into<String>,
    limit: f64,
    source: &str,
    measured: f64,
    seconds: f64,
    note: impl Into<String>,
) -> CaseResult {
    CaseResult {
        case: case.into(),
        reference: limit,
        source: source.into(),
        measured,
        rel_error: measured / limit,
        tolerance: 1.0,
        passed: measured.is_finite() && measured <= limit,
        seconds,
        note: note.into(),
    }
}

/// A one-sided check: passes when `measured ≥ limit` (rel_error = limit / measured).
fn at_least(
    case: impl Into<String>,
    limit: f64,
    source: &str,
    measured: f64,
    seconds: f64,
    note: impl Into<String>,
) -> CaseResult {
    CaseResult {
        case: case.into(),
        reference: limit,
        source: source.into(),
        measured,
        rel_error: limit / measured,
        tolerance: 1.0,
        passed: measured.is_finite() && measured >= limit,
        seconds,
        note: note.into(),
    }
}

/// Runs `f`, returning its value and the wall-clock seconds.
pub(crate) fn timed<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let start = Instant::now();
    let v = f();
    (v, start.elapsed().as_secs_f64())
}

/// The CIP verification cases 1–8 of the issue (`cip_reference::verification`, where each
/// case's set-up, reference and source are documented), as report rows. One-sided criteria
/// (a ratio ≥ 6, an error ≤ a bound) have `reference` = the bound, `rel_error` = measured /
/// bound (or bound / measured) and tolerance 1.
///
/// Costs (optimised, 2-core development machine): cases 1–6 ~6 s together; case 7 (dam
/// break, 180 × 30 cells, ~650 steps) ~4 s; case 8, quick: the collapse at 0.5 / 0.25 m
/// (~7 s), full: 0.4 / 0.2 / 0.1 m (~3.5 min, 3 / 18 / 190 s). The issue's
/// 0.2 / 0.1 / 0.05 m ladder (~20 min) is not run here: it is the ignored test
/// `collapse_front_issue_ladder` in cip-reference/tests/grid_convergence.rs.
pub fn cip_cases(quick: bool) -> Vec<CaseResult> {
    use cip_reference::verification as v;
    use cip_reference::Boundary;
    let mut out = Vec::new();

    // 1. advection
    let yabe = "Yabe, Xiao & Utsumi, J. Comput. Phys. 169 (2001) 556; issue criterion";
    let (sq, s) = timed(|| v::advection_square_wave(200, 0.2));
    out.push(at_least(
        "CIP 1D advection: square wave, 200 cells, CFL 0.2, one period: L1 upwind / L1 CIP ≥ 6",
        6.0,
        yabe,
        sq.ratio,
        s,
        format!("L1 CIP {:.3e}, upwind {:.3e}", sq.l1_cip, sq.l1_upwind),
    ));
    let (sp, s) = timed(|| v::advection_smooth_pulse(&[50, 100, 200, 400], 0.2));
    let worst = sp.orders.iter().cloned().fold(f64::INFINITY, f64::min);
    out.push(at_least(
        "CIP 1D advection: sin²(πx), 50…400 cells, CFL 0.2: lowest observed order ≥ 2.7",
        2.7,
        yabe,
        worst,
        s,
        format!("orders {:?}; L1 {:?}", sp.orders, sp.l1),
    ));

    // 2. Zalesak
    let zal = "Zalesak, J. Comput. Phys. 31 (1979) 335 (exact: the initial disc)";
    for scheme in [
        v::ZalesakScheme::Cip,
        v::ZalesakScheme::QuasiMonotoneCip,
        v::ZalesakScheme::Csl2,
        v::ZalesakScheme::LimitedCsl2,
    ] {
        let (z, s) = timed(|| v::zalesak(scheme));
        out.push(at_most(
            format!("CIP Zalesak slotted disc {scheme:?}, 100 × 100, one revolution: shape error ≤ 10 %"),
            0.10,
            zal,
            z.shape,
            s,
            format!(
                "half turn {:.2} %; L1 {:.1} %; mass error {:.2e}; φ in [{:.3}, {:.3}]",
                100.0 * z.half_turn_shape,
                100.0 * z.l1,
                z.mass_error,
                z.phi_min,
                z.phi_max
            ),
        ));
        if matches!(
            scheme,
            v::ZalesakScheme::Csl2 | v::ZalesakScheme::LimitedCsl2
        ) {
            out.push(at_most(
                format!("CIP Zalesak slotted disc, conservative {scheme:?}: |mass error| ≤ 1e-6"),
                1e-6,
                zal,
                z.mass_error.abs(),
                0.0,
                "same run as the row above",
            ));
        }
    }

    // 3. tank at rest
    for (boundary, conservative, h) in [
        (Boundary::NoSlip, false, 1.0),
        (Boundary::FreeSlip, true, 1.025),
    ] {
        let label = format!(
            "{boundary:?}, {}, h = {h} m",
            if conservative { "CSL2" } else { "CIP" }
        );
        let case = format!("CIP tank at rest ({label})");
        out.extend(guarded(&case, || {
            let (r, s) = timed(|| v::tank_at_rest(boundary, conservative, h));
            let r = r?;
            Ok(vec![
                at_most(
                    format!("{case}: max |u| after 1000 steps < 1e-6 m/s"),
                    1e-6,
                    "hydrostatics (fluid at rest)",
                    r.max_speed,
                    s,
                    format!(
                        "1 m × 2 m box, 20 × 40 cells, Δt = 1 ms; mass error {:.1e}",
                        r.mass_error
                    ),
                ),
                row(
                    format!("{case}: bottom pressure ρ_m g h + ρ_a g (L_y − h)"),
                    0.0,
                    "hydrostatics",
                    r.bottom_pressure_error,
                    r.bottom_pressure_error,
                    1e-3,
                    0.0,
                    "measured = worst relative error over the bottom cells (same run as above)",
                ),
            ])
        }));
    }

    // 4. Poiseuille
    out.extend(guarded("CIP plane Poiseuille", || {
        let (r, s) = timed(v::poiseuille);
        let r = r?;
        Ok(vec![row(
            "CIP plane Poiseuille (40 cells across, t = 3 s): max |u − u_exact| / u_max",
            0.0,
            "u = ρ g y (W − y)/(2η) (Batchelor 1967 §4.2)",
            r.profile_error,
            r.profile_error,
            0.01,
            s,
            format!("{} steps; max |v| {:.1e}", r.steps, r.max_v),
        )])
    }));

    // 5. Bingham channel
    out.extend(guarded("CIP Bingham channel", || {
        let (r, s) = timed(v::bingham_channel);
        let r = r?;
        let src = "Bird, Dai & Yarusso, Rev. Chem. Eng. 1 (1983) 1: s_p = τ_y/|dp/dx|";
        Ok(vec![
            row(
                "CIP Bingham channel (80 cells): plug half-width from the shear-rate fit (m)",
                r.plug_exact,
                src,
                r.plug_from_shear,
                rel(r.plug_from_shear, r.plug_exact, r.plug_exact),
                0.02,
                s,
                format!("steady: drift over the last second {:.1e} u_p", r.drift),
            ),
            row(
                "CIP Bingham channel: plug half-width from the plug velocity (m)",
                r.plug_exact,
                src,
                r.plug_from_velocity,
                rel(r.plug_from_velocity, r.plug_exact, r.plug_exact),
                0.02,
                0.0,
                format!(
                    "u_p {:.5} vs {:.5} m/s (same run)",
                    r.plug_velocity, r.plug_velocity_exact
                ),
            ),
            row(
                "CIP Bingham channel: sheared profile, max |u − u_exact| / u_p",
                0.0,
                src,
                r.profile_error,
                r.profile_error,
                0.02,
                0.0,
                "same run",
            ),
        ])
    }));

    // 6. critical height
    let taylor = "Taylor 1948, Fundamentals of Soil Mechanics: H_c ≈ 3.83 c/(ρ g)";
    out.extend(guarded("CIP cohesive block 0.5 H_c", || {
        let (r, s) = timed(|| v::cohesive_block(0.5));
        let r = r?;
        Ok(vec![at_most(
            "CIP cohesive block 0.5 H_c stands: |front advance| in 1 s < 1 cell",
            1.0,
            taylor,
            r.front_advance_cells.abs(),
            s,
            format!("{} steps; max |u| at 1 s {:.1e} m/s", r.steps, r.max_speed),
        )])
    }));
    out.extend(guarded("CIP cohesive block 2 H_c", || {
        let (r, s) = timed(|| v::cohesive_block(2.0));
        let r = r?;
        Ok(vec![at_least(
            "CIP cohesive block 2 H_c collapses: front advance in 1 s > 1 cell",
            1.0,
            taylor,
            r.front_advance_cells,
            s,
            format!(
                "{} steps; advance {:.2} m",
                r.steps,
                r.front_advance_cells * 0.1
            ),
        )])
    }));

    // 7. dam break
    out.extend(guarded("CIP water dam break", || {
        let exp = v::parse_tz_csv(MARTIN_MOYCE_1952_N2).map_err(anyhow::Error::msg)?;
        let setup = v::DamBreakSetup::default();
        let (r, s) = timed(|| v::dam_break(setup, &exp));
        let r = r?;
        let worst = r
            .comparison
            .iter()
            .map(|c| (c.2 - c.1).abs())
            .fold(0.0, f64::max);
        Ok(vec![
            at_most(
                "CIP dam break (a = 2¼ in, 2a high, water, real air): front − Ritter front ≤ ½ cell",
                0.5,
                "Ritter (1892), Z. Ver. Dtsch. Ing. 36, 947: x = a + 2√(g·2a) t",
                r.ritter_max_excess_cells,
                s,
                format!(
                    "max x_f − x_R at T = {:.2} (½ cell = the front measure's offset of a step at t = 0); \
                     {} steps; 10 cells per a, 180 × 30 cells, h_f = 1 cell; mass error {:.1e}",
                    r.ritter_max_excess_at, r.steps, r.mass_error
                ),
            ),
            row(
                "CIP dam break vs Martin & Moyce n² = 2: relative RMS of Z_sim − Z_exp",
                0.0,
                "Martin & Moyce, Phil. Trans. R. Soc. A 244 (1952) 312, Fig. 3 (a = 2.25 in), digitised in PySPH",
                r.rel_rms,
                r.rel_rms,
                DAM_BREAK_REL_RMS_TOL,
                0.0,
                format!(
                    "{} points, T = {:.2}…{:.2}; RMS {:.3} (in Z = x/a), worst |ΔZ| {worst:.3}; same run as above",
                    r.comparison.len(),
                    r.comparison.first().map_or(f64::NAN, |c| c.0),
                    r.comparison.last().map_or(f64::NAN, |c| c.0),
                    r.rms
                ),
            ),
        ])
    }));

    // 8. grid convergence
    let ladder: &[f64] = if quick {
        &[0.5, 0.25]
    } else {
        &[0.4, 0.2, 0.1]
    };
    out.extend(guarded("CIP collapse grid convergence", || {
        let (r, s) = timed(|| v::grid_convergence(ladder, 1.0));
        let r = r?;
        let runs: Vec<String> = r
            .runs
            .iter()
            .map(|x| format!("{} m: {:.3} m ({} steps, {:.1} s)", x.dx, x.advance, x.steps, x.seconds))
            .collect();
        let n = r.runs.len();
        Ok(vec![row(
            format!(
                "CIP 50 × 20 m collapse, front advance at 1 s: change between {} m and {} m",
                ladder[n - 2],
                ladder[n - 1]
            ),
            r.runs[n - 1].advance,
            "self-convergence (issue: < 5 % between the two finest of 0.2/0.1/0.05 m)",
            r.runs[n - 2].advance,
            r.finest_change,
            0.05,
            s,
            format!(
                "advances {}; h_f 0.1 m on 0.25 m columns; the issue's 0.2/0.1/0.05 m ladder (~20 min) \
                 is not run here (cost): cargo test -p cip-reference --release --test grid_convergence -- --ignored",
                runs.join(", ")
            ),
        )])
    }));
    out
}

fn failed(case: &str, e: anyhow::Error) -> CaseResult {
    CaseResult {
        case: case.into(),
        reference: f64::NAN,
        source: String::new(),
        measured: f64::NAN,
        rel_error: f64::NAN,
        tolerance: 0.0,
        passed: false,
        seconds: 0.0,
        note: format!("error: {e:#}"),
    }
}

/// Escapes a Markdown table cell.
pub(crate) fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// Writes the Markdown report: header (version, machine, threads), summary, the table, notes.
pub fn write_report(results: &[CaseResult], path: &Path) -> anyhow::Result<()> {
    let passed = results.iter().filter(|r| r.passed).count();
    let total_s: f64 = results.iter().map(|r| r.seconds).sum();
    let mut s = String::new();
    writeln!(
        s,
        "# geoflow verification: analytic DEM cases, LAMMPS golden parity and CIP cases\n"
    )?;
    writeln!(s, "- version: {}", crate::run::version())?;
    writeln!(s, "- machine: {}", crate::run::machine())?;
    writeln!(s, "- rayon threads: {}", rayon::current_num_threads())?;
    writeln!(
        s,
        "- result: {passed} of {} checks passed; simulation wall time {total_s:.2} s\n",
        results.len()
    )?;
    writeln!(
        s,
        "Relative error = |measured − reference| / scale, the scale being the reference unless the \
         note says otherwise. Generated by `harness::verify` (`cargo test -p harness --test verify` \
         runs the same cases).\n"
    )?;
    writeln!(
        s,
        "| # | case | reference | source | measured | rel. error | tolerance | pass | time (s) |"
    )?;
    writeln!(s, "|---|---|---|---|---|---|---|---|---|")?;
    for (k, r) in results.iter().enumerate() {
        writeln!(
            s,
            "| {} | {} | {:.6e} | {} | {:.6e} | {:.2e} | {:.1e} | {} | {:.3} |",
            k + 1,
            cell(&r.case),
            r.reference,
            cell(&r.source),
            r.measured,
            r.rel_error,
            r.tolerance,
            if r.passed { "pass" } else { "**FAIL**" },
            r.seconds
        )?;
    }
    writeln!(s, "\n## Notes\n")?;
    for (k, r) in results.iter().enumerate() {
        if !r.note.is_empty() {
            writeln!(s, "{}. **{}**: {}", k + 1, r.case, r.note)?;
        }
    }
    crate::run::write_text(path, &s)
}

// ---------------------------------------------------------------------------------------------
// Shared set-up

const RHO: f64 = 2650.0;
const KN: f64 = 1.0e7;
const G: f64 = 9.81;

/// The Hertz contact time t_c = 2.868 (m_eff²/(R_eff E*² v))^{1/5}, E* = 3 k_n/4
/// (Johnson 1985, §11.4; LAMMPS Hertz form F = k_n √R_eff δ^{3/2} = 4/3 E* √R_eff δ^{3/2}).
pub fn hertz_contact_time(m_eff: f64, r_eff: f64, kn: f64, v: f64) -> f64 {
    let e_star = 0.75 * kn;
    2.868 * (m_eff * m_eff / (r_eff * e_star * e_star * v)).powf(0.2)
}

/// Static Hertz overlap under a load `force`: (F/(k_n √R_eff))^{2/3}.
pub fn hertz_static_overlap(force: f64, r_eff: f64, kn: f64) -> f64 {
    (force / (kn * r_eff.sqrt())).powf(2.0 / 3.0)
}

/// Angular frequency of small oscillations about a static Hertz overlap δ:
/// ω² = (dF/dδ)/m = 1.5 k_n √(R_eff δ)/m.
fn hertz_omega(kn: f64, r_eff: f64, delta: f64, m: f64) -> f64 {
    (1.5 * kn * (r_eff * delta).sqrt() / m).sqrt()
}

/// γ_n that damps the small oscillation about δ critically: m γ_n √(R_eff δ) = 2 m ω.
fn gamma_critical(kn: f64, r_eff: f64, delta: f64, m: f64) -> f64 {
    2.0 * hertz_omega(kn, r_eff, delta, m) / (r_eff * delta).sqrt()
}

fn contact(gamma_n: f64, gamma_t: f64, mu: f64) -> ContactParams {
    ContactParams {
        kn: KN,
        kt: KN * 2.0 / 7.0,
        gamma_n,
        gamma_t,
        mu,
        limit_damping: false,
    }
}

fn config<const D: usize>(dt: f64, skin: f64, contact: ContactParams) -> SimConfig<D> {
    SimConfig {
        dt,
        skin,
        contact,
        check_every: 1000,
        dt_limit: None,
        ..Default::default()
    }
}

fn plane<const D: usize>(name: &str, point: Vect<D>, normal: Vect<D>) -> Wall<D> {
    Wall::plane(name, point, normal)
}

/// Unit vector along the last axis (up: y in 2D, z in 3D).
fn up<const D: usize>() -> Vect<D> {
    let mut e = Vect::<D>::zeros();
    e[D - 1] = 1.0;
    e
}

fn gravity<const D: usize>() -> Gravity<D> {
    Gravity { g: up::<D>() * -G }
}

/// Least-squares slope of y against x.
fn slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

// ---------------------------------------------------------------------------------------------
// Cases 1 and 2: head-on collisions

/// Outcome of one head-on collision.
#[derive(Clone, Copy, Debug)]
pub struct Collision {
    /// Contact time from the interpolated first and last δ = 0 crossings (s).
    pub t_contact: f64,
    /// Restitution: separation speed / approach speed (normal components).
    pub restitution: f64,
    /// The analytic contact time at this speed (s): Johnson's Hertz t_c, or for the Hooke law
    /// the damped oscillator's π/√(k_n/m_eff − (γ_n/2)²) ([`collide_with`]).
    pub t_hertz: f64,
    /// Time step used (s).
    pub dt: f64,
    /// Steps run.
    pub steps: u64,
}

/// What collides: two spheres, or a sphere and a fixed plane.
#[derive(Clone, Copy, Debug)]
pub enum Target {
    /// Sphere (R₁, ρ₁) against sphere (R₂, ρ₂).
    Sphere {
        /// Radius of the first sphere (m).
        r1: f64,
        /// Density of the first sphere (kg/m³).
        rho1: f64,
        /// Radius of the second sphere (m).
        r2: f64,
        /// Density of the second sphere (kg/m³).
        rho2: f64,
    },
    /// Sphere (R, ρ) against a plane.
    Wall {
        /// Radius (m).
        r: f64,
        /// Density (kg/m³).
        rho: f64,
    },
}

/// A head-on collision at normal approach speed `v` along the oblique direction (1, 2, 2)/3,
/// frictionless, normal damping `gamma_n`, time step t_c/`steps_per_contact`. The crossings of
/// δ = 0 are interpolated linearly in δ between the steps around them (before contact the
/// motion is free, so the entry crossing is exact; at the exit the force vanishes like δ^{3/2}).
pub fn collide(
    target: Target,
    v: f64,
    gamma_n: f64,
    steps_per_contact: f64,
) -> anyhow::Result<Collision> {
    collide_with(
        target,
        v,
        gamma_n,
        steps_per_contact,
        NormalModel::Hertz,
        KN,
    )
}

/// [`collide`] under the normal law `law` with k_n = `kn` (Pa for Hertz, N/m for Hooke; k_t =
/// 2/7 k_n). For Hooke the reference time (and the time step's scale) is the damped
/// oscillator's t_c = π/√(k_n/m_eff − (γ_n/2)²) (γ_n in 1/s).
pub fn collide_with(
    target: Target,
    v: f64,
    gamma_n: f64,
    steps_per_contact: f64,
    law: NormalModel,
    kn: f64,
) -> anyhow::Result<Collision> {
    let e = Vect::<3>::new(1.0, 2.0, 2.0) / 3.0;
    let mut p = Particles::<3>::default();
    let (m_eff, r_eff, walls, r_sum) = match target {
        Target::Sphere { r1, rho1, r2, rho2 } => {
            let (m1, m2) = (sphere_mass(r1, rho1), sphere_mass(r2, rho2));
            (m1 * m2 / (m1 + m2), r1 * r2 / (r1 + r2), vec![], r1 + r2)
        }
        Target::Wall { r, rho } => (
            sphere_mass(r, rho),
            r,
            vec![plane("wall", Vect::<3>::zeros(), e)],
            r,
        ),
    };
    let t_hertz = match law {
        NormalModel::Hertz => hertz_contact_time(m_eff, r_eff, kn, v),
        NormalModel::Hooke => hooke::contact_time(kn, m_eff, gamma_n)
            .ok_or_else(|| anyhow::anyhow!("over-damped Hooke contact: no bounce"))?,
    };
    let dt = t_hertz / steps_per_contact;
    let gap = 5.5 * v * dt;
    match target {
        Target::Sphere { r1, rho1, r2, rho2 } => {
            let (m1, m2) = (sphere_mass(r1, rho1), sphere_mass(r2, rho2));
            p.push(Vect::<3>::zeros(), r1, rho1);
            p.push(e * (r1 + r2 + gap), r2, rho2);
            // Zero total momentum; approach speed v.
            p.v[0] = e * (v * m2 / (m1 + m2));
            p.v[1] = -e * (v * m1 / (m1 + m2));
        }
        Target::Wall { r, rho } => {
            p.push(e * (r + gap), r, rho);
            p.v[0] = -e * v;
        }
    }
    let skin = 0.2 * r_sum;
    let mut cfg = config::<3>(dt, skin, contact(gamma_n, 0.0, 0.0));
    cfg.contact.kn = kn;
    cfg.contact.kt = kn * 2.0 / 7.0;
    cfg.normal = law;
    let mut sim = Simulation::new(cfg, p, walls)?;
    let is_pair = matches!(target, Target::Sphere { .. });
    // Overlap and the normal velocity of approach (positive when closing).
    let state = |s: &Simulation<3>| -> (f64, f64) {
        let p = &s.particles;
        if is_pair {
            let idx = p.index_of();
            let (a, b) = (idx[0] as usize, idx[1] as usize);
            let d = r_sum - (p.x[b] - p.x[a]).norm();
            (d, (p.v[a] - p.v[b]).dot(&e))
        } else {
            (r_sum - p.x[0].dot(&e), -p.v[0].dot(&e))
        }
    };
    let (mut t_prev, mut d_prev) = (0.0, state(&sim).0);
    let (mut t_in, mut t_out) = (None, None);
    let max_steps = (20.0 * steps_per_contact) as u64 + 100;
    while sim.step < max_steps {
        sim.run(1)?;
        let (d, _) = state(&sim);
        let t = sim.time;
        if t_in.is_none() && d > 0.0 && d_prev <= 0.0 {
            t_in = Some(t_prev + (t - t_prev) * (-d_prev) / (d - d_prev));
        }
        if t_in.is_some() && d <= 0.0 && d_prev > 0.0 {
            t_out = Some(t_prev + (t - t_prev) * d_prev / (d_prev - d));
            break;
        }
        (t_prev, d_prev) = (t, d);
    }
    let (Some(t_in), Some(t_out)) = (t_in, t_out) else {
        anyhow::bail!("the collision did not end within {max_steps} steps");
    };
    // After the last overlapping step the force is zero: the velocities are final.
    let (_, vn) = state(&sim);
    Ok(Collision {
        t_contact: t_out - t_in,
        restitution: -vn / v,
        t_hertz,
        dt,
        steps: sim.step,
    })
}

/// Time steps per Hertz contact time in cases 1 and 2 (the issue asks dt ≤ t_c/200).
const STEPS_PER_CONTACT: f64 = 200.0;

const TARGET_PAIR: Target = Target::Sphere {
    r1: 1.0e-3,
    rho1: 2650.0,
    r2: 0.6e-3,
    rho2: 7800.0,
};
const TARGET_WALL: Target = Target::Wall {
    r: 0.8e-3,
    rho: 2650.0,
};

/// Case 1: undamped, frictionless Hertz collisions, sphere–sphere (R = 1 and 0.6 mm, ρ = 2650
/// and 7800 kg/m³) and sphere–wall, at v = 0.01, 0.1, 1 m/s (t_c ∝ v^{−1/5}), dt = t_c/200.
/// Checks |1 − e| < 1e-6 and the contact time against Johnson's t_c within 0.5 %.
pub fn hertz_undamped_collision(_quick: bool) -> Vec<CaseResult> {
    guarded("hertz-undamped", || {
        let mut rows = Vec::new();
        for (name, target) in [("pair", TARGET_PAIR), ("wall", TARGET_WALL)] {
            for v in [0.01, 0.1, 1.0] {
                let t0 = Instant::now();
                let c = collide(target, v, 0.0, STEPS_PER_CONTACT)?;
                let secs = t0.elapsed().as_secs_f64();
                let note = format!(
                    "dt = t_c/{STEPS_PER_CONTACT} = {:.3e} s, {} steps; t_c ∝ v^(-1/5) over the three \
                     speeds; the exact constant of this force law is 2.94334·(15/16)^(2/5) = 2.86833, \
                     1.2e-4 above Johnson's rounded 2.868",
                    c.dt, c.steps
                );
                rows.push(row(
                    format!("1 hertz-undamped {name} v={v} m/s: contact time"),
                    c.t_hertz,
                    "Johnson, Contact Mechanics (1985) §11.4: t_c = 2.868 (m_eff²/(R_eff E*² v))^(1/5), E* = 3k_n/4",
                    c.t_contact,
                    rel(c.t_contact, c.t_hertz, c.t_hertz),
                    5.0e-3,
                    secs,
                    note.clone(),
                ));
                rows.push(row(
                    format!("1 hertz-undamped {name} v={v} m/s: restitution"),
                    1.0,
                    "elastic Hertz contact (no damping): e = 1",
                    c.restitution,
                    rel(c.restitution, 1.0, 1.0),
                    1.0e-6,
                    secs,
                    note,
                ));
            }
        }
        Ok(rows)
    })
}

/// First-order coefficient of the viscoelastic Hertz restitution: for
/// ξ̈ + ρ ξ^{3/2} + b √ξ ξ̇ = 0 (approach speed v), the energy lost along the elastic path gives
/// 1 − e = C₁ (b/ρ) ρ^{2/5} v^{1/5} + O(b²), C₁ = (4/5)(5/4)^{3/5} B(3/5, 3/2) = 1.15344
/// (Kuwabara & Kono 1987; Schwager & Pöschel, PRE 57, 650, 1998). For the LAMMPS law
/// m_eff ξ̈ = −k_n √R_eff ξ^{3/2} − m_eff γ_n √(R_eff ξ) ξ̇: ρ = k_n √R_eff/m_eff and
/// b/ρ = m_eff γ_n/k_n.
pub const KK_C1: f64 = 1.15344;

/// Case 2: the LAMMPS damping F_d = m_eff γ_n √(δ R_eff) δ̇ is the Kuwabara–Kono form
/// (viscous stress in the Hertz contact area, ∝ √δ δ̇), for which 1 − e ∝ v^{1/5} at small
/// damping. Sphere–sphere pair of case 1, five speeds over 0.01–1 m/s (three in quick mode),
/// dt = t_c/200, γ_n chosen for 1 − e ≈ 0.01 at 1 m/s (≈ 0.004 at 0.01 m/s). Checks the fitted
/// exponent of ln(1 − e) against ln v, 0.20 ± 0.01, and 1 − e at the lowest speed against the
/// first-order prefactor [`KK_C1`] within 2 % (the second-order term is ≈ 0.7 (1 − e) relative,
/// i.e. ≈ 0.3 %).
pub fn hertz_damped_restitution(quick: bool) -> Vec<CaseResult> {
    guarded("hertz-damped", || {
        let Target::Sphere { r1, rho1, r2, rho2 } = TARGET_PAIR else {
            unreachable!()
        };
        let (m1, m2) = (sphere_mass(r1, rho1), sphere_mass(r2, rho2));
        let m_eff = m1 * m2 / (m1 + m2);
        let r_eff = r1 * r2 / (r1 + r2);
        let rho = KN * r_eff.sqrt() / m_eff;
        // 1 − e ≈ C₁ (m_eff γ_n/k_n) ρ^{2/5} v^{1/5} = 0.01 at v = 1 m/s.
        let gamma_n = 0.01 / (KK_C1 * rho.powf(0.4)) * KN / m_eff;
        let first_order = |v: f64| KK_C1 * m_eff * gamma_n / KN * rho.powf(0.4) * v.powf(0.2);
        let speeds: Vec<f64> = if quick {
            vec![0.01, 0.1, 1.0]
        } else {
            vec![0.01, 0.01f64.powf(0.75), 0.1, 0.1f64.sqrt(), 1.0]
        };
        let t0 = Instant::now();
        let mut lx = Vec::new();
        let mut ly = Vec::new();
        let mut detail = String::new();
        for &v in &speeds {
            let c = collide(TARGET_PAIR, v, gamma_n, STEPS_PER_CONTACT)?;
            write!(
                detail,
                "v = {v:.4} m/s: 1 − e = {:.5e} (first order {:.5e}); ",
                1.0 - c.restitution,
                first_order(v)
            )?;
            lx.push(v.ln());
            ly.push((1.0 - c.restitution).ln());
        }
        let secs = t0.elapsed().as_secs_f64();
        let k = slope(&lx, &ly);
        let note = format!(
            "γ_n = {gamma_n:.4e} 1/(m·s), no friction, dt = t_c/{STEPS_PER_CONTACT}, {} speeds over 100×; {detail}",
            speeds.len()
        );
        let low = ly[0].exp();
        let low_ref = first_order(speeds[0]);
        Ok(vec![
            row(
                "2 hertz-damped pair: exponent of 1−e in v",
                0.2,
                "Kuwabara & Kono, Jpn. J. Appl. Phys. 26 (1987); Brilliantov et al., PRE 53 (1996): 1 − e ∝ v^(1/5)",
                k,
                rel(k, 0.2, 0.2),
                0.01 / 0.2,
                secs,
                format!("tolerance ±0.01 absolute on the exponent (5 % relative); {note}"),
            ),
            row(
                format!("2 hertz-damped pair v={}: 1−e prefactor", speeds[0]),
                low_ref,
                "1 − e = C₁ (m_eff γ_n/k_n)(k_n √R_eff/m_eff)^(2/5) v^(1/5), C₁ = 1.15344 (Schwager & Pöschel, PRE 57, 1998)",
                low,
                rel(low, low_ref, low_ref),
                0.02,
                secs,
                note,
            ),
        ])
    })
}

/// k_n of the Hooke collisions (N/m): t_c ≈ 0.15 ms for the pair of case 1, δ_max/R ≈ 8 % at
/// 1 m/s.
const KN_HOOKE: f64 = 2.0e3;

/// Time steps per contact time of the Hooke collisions: the damping term lags half a step
/// (LAMMPS `fix nve/sphere`), an O(ζ dt/t_c) error, 1e-4 here.
const STEPS_PER_HOOKE_CONTACT: f64 = 2000.0;

/// Case 2b: the Hooke (linear spring–dashpot) law, LAMMPS `gran/hooke/history`: head-on
/// collisions of the pair and the wall of case 1 at 0.1 and 1 m/s (only 1 m/s in quick mode),
/// undamped and at damping ratio ζ = 0.2 (γ_n = 2ζω, 1/s), frictionless. Reference: the damped
/// linear oscillator, t_c = π/√(k_n/m_eff − (γ_n/2)²) and e = exp(−γ_n t_c/2), independent of the
/// speed. Tolerance 1e-5 undamped (interpolated crossings, O(dt²)), 1e-3 damped (the half-step
/// damping lag, measured ~1e-4 at t_c/2000).
pub fn hooke_collision(quick: bool) -> Vec<CaseResult> {
    guarded("hooke", || {
        let mut rows = Vec::new();
        let speeds: &[f64] = if quick { &[1.0] } else { &[0.1, 1.0] };
        for (name, target) in [("pair", TARGET_PAIR), ("wall", TARGET_WALL)] {
            let m_eff = match target {
                Target::Sphere { r1, rho1, r2, rho2 } => {
                    let (m1, m2) = (sphere_mass(r1, rho1), sphere_mass(r2, rho2));
                    m1 * m2 / (m1 + m2)
                }
                Target::Wall { r, rho } => sphere_mass(r, rho),
            };
            let omega = hooke::angular_frequency(KN_HOOKE, m_eff);
            for zeta in [0.0, 0.2] {
                let gamma_n = 2.0 * zeta * omega;
                let e_ref = hooke::restitution(KN_HOOKE, m_eff, gamma_n);
                let tol = if zeta == 0.0 { 1e-5 } else { 1e-3 };
                for &v in speeds {
                    let t0 = Instant::now();
                    let c = collide_with(
                        target,
                        v,
                        gamma_n,
                        STEPS_PER_HOOKE_CONTACT,
                        NormalModel::Hooke,
                        KN_HOOKE,
                    )?;
                    let secs = t0.elapsed().as_secs_f64();
                    let note = format!(
                        "k_n = {KN_HOOKE:e} N/m, γ_n = {gamma_n:.4e} 1/s (ζ = {zeta}), \
                         dt = t_c/{STEPS_PER_HOOKE_CONTACT} = {:.3e} s, {} steps",
                        c.dt, c.steps
                    );
                    let src = "damped linear oscillator: t_c = π/√(k_n/m_eff − (γ_n/2)²), \
                               e = exp(−γ_n t_c/2) (LAMMPS gran/hooke/history)";
                    rows.push(row(
                        format!("2b hooke {name} ζ={zeta} v={v} m/s: contact time"),
                        c.t_hertz,
                        src,
                        c.t_contact,
                        rel(c.t_contact, c.t_hertz, c.t_hertz),
                        tol,
                        secs,
                        note.clone(),
                    ));
                    rows.push(row(
                        format!("2b hooke {name} ζ={zeta} v={v} m/s: restitution"),
                        e_ref,
                        src,
                        c.restitution,
                        rel(c.restitution, e_ref, 1.0),
                        tol,
                        secs,
                        note,
                    ));
                }
            }
        }
        Ok(rows)
    })
}

// ---------------------------------------------------------------------------------------------
// Case 3: static overlaps

fn sphere_on_plane<const D: usize>() -> anyhow::Result<CaseResult> {
    let r = 1.0e-3;
    let m = sphere_mass(r, RHO);
    let delta_ref = hertz_static_overlap(m * G, r, KN);
    let omega = hertz_omega(KN, r, delta_ref, m);
    let gamma_n = gamma_critical(KN, r, delta_ref, m);
    let dt = 2.0 * std::f64::consts::PI / omega / 100.0;
    let mut p = Particles::<D>::default();
    p.push(up::<D>() * r, r, RHO); // touching, at rest
    let mut cfg = config::<D>(dt, 0.2 * r, contact(gamma_n, 0.0, 0.0));
    cfg.gravity = Some(gravity::<D>());
    let walls = vec![plane("floor", Vect::<D>::zeros(), up::<D>())];
    let mut sim = Simulation::new(cfg, p, walls)?;
    let steps = 3000;
    let t0 = Instant::now();
    sim.run(steps)?;
    let secs = t0.elapsed().as_secs_f64();
    let delta = r - sim.particles.x[0][D - 1];
    Ok(row(
        format!("3 static sphere on plane (D={D}): overlap"),
        delta_ref,
        "Hertz force balance k_n √R δ^(3/2) = m g (Johnson 1985 §4.2, LAMMPS form)",
        delta,
        rel(delta, delta_ref, delta_ref),
        1.0e-6,
        secs,
        format!(
            "R = 1 mm, k_n = 10 MPa; damped by γ_n = {gamma_n:.3e} (critical at the static overlap), \
             {steps} steps of 2π/ω/100 = {dt:.3e} s from touching at rest"
        ),
    ))
}

fn column() -> anyhow::Result<CaseResult> {
    let n = 10;
    let r = 1.0e-3;
    let m = sphere_mass(r, RHO);
    let r_pair = 0.5 * r;
    // Reference overlaps, from the bottom: the floor carries n spheres, the contact between
    // spheres i−1 and i carries the n − i spheres from i up.
    let mut refs = vec![hertz_static_overlap(n as f64 * m * G, r, KN)];
    for i in 1..n {
        refs.push(hertz_static_overlap((n - i) as f64 * m * G, r_pair, KN));
    }
    // Damping: γ_n critical for a pair contact carrying half the column, and Stokes drag with
    // relaxation time ~ 1/ω of the whole column's lowest mode. Neither acts at rest, so neither
    // changes the static overlaps.
    let mid = hertz_static_overlap(0.5 * n as f64 * m * G, r_pair, KN);
    let gamma_n = gamma_critical(KN, r_pair, mid, 0.5 * m);
    let omega_max = hertz_omega(KN, r, refs[0], 0.5 * m);
    let omega_low = hertz_omega(KN, r, refs[0], n as f64 * m);
    let drag_coef = m * omega_low; // c/m = ω_low
    let viscosity = drag_coef / (6.0 * std::f64::consts::PI * r);
    let dt = 2.0 * std::f64::consts::PI / omega_max / 100.0;
    let mut p = Particles::<3>::default();
    for i in 0..n {
        p.push(Vect::<3>::new(0.0, 0.0, r + 2.0 * r * i as f64), r, RHO);
    }
    let mut cfg = config::<3>(dt, 0.2 * r, contact(gamma_n, 0.0, 0.0));
    cfg.gravity = Some(gravity::<3>());
    cfg.drag = Some(StokesDrag {
        viscosity,
        fluid_velocity: Vect::<3>::zeros(),
    });
    let walls = vec![plane("floor", Vect::<3>::zeros(), up::<3>())];
    let mut sim = Simulation::new(cfg, p, walls)?;
    let steps = 20_000;
    let t0 = Instant::now();
    sim.run(steps)?;
    let secs = t0.elapsed().as_secs_f64();
    let idx = sim.particles.index_of();
    let z = |i: usize| sim.particles.x[idx[i] as usize][2];
    let mut worst = (0.0f64, 0usize, 0.0);
    for (i, &dref) in refs.iter().enumerate() {
        let d = if i == 0 {
            r - z(0)
        } else {
            2.0 * r - (z(i) - z(i - 1))
        };
        let e = rel(d, dref, dref);
        if e >= worst.0 {
            worst = (e, i, d);
        }
    }
    let (err, i, d) = worst;
    let k = n - i;
    Ok(row(
        "3 static column of 10 (D=3): worst contact overlap",
        refs[i],
        "Hertz force balance δ_k = (k m g/(k_n √R_eff))^(2/3), k spheres above the contact",
        d,
        err,
        1.0e-6,
        secs,
        format!(
            "frictionless column of 10 spheres R = 1 mm; the worst of the 10 contacts is {} (k = {k}); \
             damped by γ_n = {gamma_n:.3e} (critical for a pair at half load) and Stokes drag \
             η = {viscosity:.3e} Pa·s (3πηd/m = ω of the column's lowest mode); drag and damping vanish \
             at rest, so the static overlaps are unchanged; {steps} steps of {dt:.3e} s from touching",
            if i == 0 {
                "the floor".to_string()
            } else {
                format!("between spheres {} and {i} from the bottom", i - 1)
            }
        ),
    ))
}

/// Case 3: static overlaps under gravity: one sphere on a plane (D = 2 and 3) and a frictionless
/// vertical column of 10 spheres on a plane (worst of the 10 contacts), within 1e-6 relative.
pub fn static_overlaps(_quick: bool) -> Vec<CaseResult> {
    guarded("static-overlaps", || {
        Ok(vec![
            sphere_on_plane::<2>()?,
            sphere_on_plane::<3>()?,
            column()?,
        ])
    })
}

// ---------------------------------------------------------------------------------------------
// Case 4: sliding to rolling

fn slide_roll<const D: usize>() -> anyhow::Result<Vec<CaseResult>> {
    let r = 1.0e-3;
    let m = sphere_mass(r, RHO);
    let mu = 0.3;
    let v0 = 0.1;
    let delta = hertz_static_overlap(m * G, r, KN);
    let omega_n = hertz_omega(KN, r, delta, m);
    let gamma_n = gamma_critical(KN, r, delta, m);
    // Tangential: spring k_t √(Rδ) against the contact point's effective mass m/(1 + m R²/I)
    // = m/3.5; critical damping m γ_t √(Rδ) = 2 (m/3.5) ω_t.
    let kt = KN * 2.0 / 7.0;
    let omega_t = (3.5 * kt * (r * delta).sqrt() / m).sqrt();
    let gamma_t = 2.0 * omega_t / (3.5 * (r * delta).sqrt());
    let dt = 2.0 * std::f64::consts::PI / omega_n / 100.0;
    let t_slide = 2.0 * v0 / (7.0 * mu * G);
    let mut p = Particles::<D>::default();
    // At the static overlap, so that the normal force is m g from the first step.
    p.push(up::<D>() * (r - delta), r, RHO);
    p.v[0][0] = v0;
    let mut cfg = config::<D>(dt, 0.2 * r, contact(gamma_n, gamma_t, mu));
    cfg.gravity = Some(gravity::<D>());
    let walls = vec![plane("floor", Vect::<D>::zeros(), up::<D>())];
    let mut sim = Simulation::new(cfg, p, walls)?;
    let t0 = Instant::now();
    let (mut ts, mut vs) = (Vec::new(), Vec::new());
    let steps = (3.0 * t_slide / dt).ceil() as u64;
    for _ in 0..steps {
        sim.run(1)?;
        if sim.time > 0.2 * t_slide && sim.time < 0.8 * t_slide {
            ts.push(sim.time);
            vs.push(sim.particles.v[0][0]);
        }
    }
    let secs = t0.elapsed().as_secs_f64();
    let decel = -slope(&ts, &vs);
    let v_end = sim.particles.v[0][0];
    let w_end = sim.particles.omega[0];
    let slip = if D == 3 {
        v_end - w_end[1] * r
    } else {
        v_end + w_end[2] * r
    };
    let note = format!(
        "R = 1 mm, μ = {mu}, v₀ = {v0} m/s, ω₀ = 0, inertia 2/5 m R²; starts at the static \
         overlap; γ_n, γ_t critical ({gamma_n:.3e}, {gamma_t:.3e}); dt = {dt:.3e} s, {steps} steps \
         = 3 t_slide (t_slide = 2v₀/(7μg) = {t_slide:.4e} s); deceleration fitted over \
         0.2–0.8 t_slide; final contact slip v − ωR = {slip:.2e} m/s"
    );
    Ok(vec![
        row(
            format!("4 sliding sphere (D={D}): deceleration"),
            mu * G,
            "Coulomb sliding: dv/dt = −μ g (rigid-body mechanics)",
            decel,
            rel(decel, mu * G, mu * G),
            0.01,
            secs,
            note.clone(),
        ),
        row(
            format!("4 sliding sphere (D={D}): rolling speed"),
            5.0 / 7.0 * v0,
            "angular momentum about the contact point: v = 5/7 v₀ (I = 2/5 m R²)",
            v_end,
            rel(v_end, 5.0 / 7.0 * v0, 5.0 / 7.0 * v0),
            0.01,
            secs,
            note,
        ),
    ])
}

/// Case 4: a sphere launched sliding without spin on a floor with friction μ = 0.3 under
/// gravity decelerates at μ g and then rolls without slip at 5/7 v₀, within 1 %, in 2D and 3D.
pub fn sliding_to_rolling(_quick: bool) -> Vec<CaseResult> {
    guarded("sliding-to-rolling", || {
        let mut rows = slide_roll::<2>()?;
        rows.extend(slide_roll::<3>()?);
        Ok(rows)
    })
}

// ---------------------------------------------------------------------------------------------
// Case 5: Stokes drag

fn stokes<const D: usize>(u: Vect<D>, label: &str) -> anyhow::Result<CaseResult> {
    let r = 1.0e-3;
    let m = sphere_mass(r, RHO);
    let viscosity = 0.1;
    let drag = StokesDrag {
        viscosity,
        fluid_velocity: u,
    };
    let tau = m / drag.coefficient(r);
    let g = gravity::<D>().g;
    let v_term = u + g * tau;
    let dt = tau / 200.0;
    let mut p = Particles::<D>::default();
    p.push(Vect::<D>::zeros(), r, RHO);
    let mut cfg = config::<D>(dt, 0.2 * r, contact(0.0, 0.0, 0.0));
    cfg.gravity = Some(Gravity { g });
    cfg.drag = Some(drag);
    let mut sim = Simulation::new(cfg, p, vec![])?;
    let steps = 1600; // 8 τ
    let t0 = Instant::now();
    let mut err = 0.0f64;
    for _ in 0..steps {
        sim.run(1)?;
        // v(t) = v_T + (v₀ − v_T) e^{−t/τ}, v₀ = 0
        let exact = v_term * (1.0 - (-sim.time / tau).exp());
        err = err.max((sim.particles.v[0] - exact).norm());
    }
    let secs = t0.elapsed().as_secs_f64();
    let vt = v_term.norm();
    Ok(row(
        format!("5 stokes fall (D={D}) {label}: max |v − v_exact| over 8τ"),
        vt,
        "Stokes' law f = −3πηd(v − u): v(t) = v_T(1 − e^(−t/τ)), τ = m/(3πηd), v_T = u + g τ",
        vt + err,
        err / vt,
        5.0e-3,
        secs,
        format!(
            "R = 1 mm, η = {viscosity} Pa·s, τ = {tau:.4e} s, dt = τ/200, no walls; reference = |v_T|, \
             measured = |v_T| + max error, relative error = max error / |v_T|. The drag is evaluated \
             at the half-step velocity (as LAMMPS fix viscous), which makes the half-step velocity a \
             forward-Euler recursion: the relaxation rate is (1/τ)(1 + dt/(2τ) + …), first order in dt, \
             and the expected max error is e^(−1) dt/(2τ) = {:.4e} of v_T",
            (-1.0f64).exp() * dt / (2.0 * tau)
        ),
    ))
}

/// Case 5: a sphere falling from rest under gravity in a Stokes fluid: the velocity follows
/// v_T(1 − e^{−t/τ}) within 0.5 % of v_T (max over 8 τ); also with a horizontal fluid
/// velocity u, to which the horizontal velocity relaxes (D = 3 and D = 2).
pub fn stokes_fall(_quick: bool) -> Vec<CaseResult> {
    guarded("stokes", || {
        Ok(vec![
            stokes::<3>(Vect::<3>::zeros(), "u=0")?,
            stokes::<3>(Vect::<3>::new(0.03, -0.02, 0.0), "u=(0.03,-0.02,0)")?,
            stokes::<2>(Vect::<2>::new(-0.04, 0.0), "u=(-0.04,0)")?,
        ])
    })
}

// ---------------------------------------------------------------------------------------------
// Case 6: SJKR cohesion

/// The overlap where Hertz balances SJKR: k_n √R_eff δ^{3/2} = c A(δ), by bisection with the
/// exact intersection area of [`pair_area`].
pub fn sjkr_balance(kn: f64, c: f64, r1: f64, r2: f64) -> f64 {
    let r_eff = r1 * r2 / (r1 + r2);
    let f = |d: f64| kn * r_eff.sqrt() * d.powf(1.5) - c * pair_area(r1 + r2 - d, r1, r2);
    let (mut lo, mut hi) = (1.0e-9 * r_eff, r1.min(r2));
    debug_assert!(f(lo) < 0.0 && f(hi) > 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Case 6: two touching spheres (R = 1 and 0.7 mm, no gravity, damped) with SJKR cohesion
/// c = 150 kPa settle at the overlap where Hertz equals c·A (δ/R_eff ≈ 1 %), within 1e-6.
pub fn sjkr_equilibrium(_quick: bool) -> Vec<CaseResult> {
    guarded("sjkr", || {
        let (r1, r2) = (1.0e-3, 0.7e-3);
        let c = 1.5e5;
        let r_eff = r1 * r2 / (r1 + r2);
        let (m1, m2) = (sphere_mass(r1, RHO), sphere_mass(r2, RHO));
        let m_eff = m1 * m2 / (m1 + m2);
        let d_ref = sjkr_balance(KN, c, r1, r2);
        // Stiffness at the balance: dF_H/dδ − c dA/dδ ≈ 1.5 F/δ − F/δ = F/(2δ).
        let f_eq = KN * r_eff.sqrt() * d_ref.powf(1.5);
        let omega = (0.5 * f_eq / d_ref / m_eff).sqrt();
        let gamma_n = 2.0 * omega / (r_eff * d_ref).sqrt();
        let dt = 2.0 * std::f64::consts::PI / omega / 100.0;
        let mut p = Particles::<3>::default();
        p.push(Vect::<3>::new(0.0, 0.0, 0.0), r1, RHO);
        // Touching with a small overlap (0.3 δ_eq), at rest.
        let e = Vect::<3>::new(2.0, -1.0, 2.0) / 3.0;
        p.push(e * (r1 + r2 - 0.3 * d_ref), r2, RHO);
        let mut cfg = config::<3>(dt, 0.2 * r2, contact(gamma_n, 0.0, 0.0));
        cfg.cohesion = Some(Sjkr { energy_density: c });
        let mut sim = Simulation::new(cfg, p, vec![])?;
        let steps = 3000;
        let t0 = Instant::now();
        sim.run(steps)?;
        let secs = t0.elapsed().as_secs_f64();
        let x = &sim.particles.x;
        let d = r1 + r2 - (x[1] - x[0]).norm();
        let small = 4.0 * std::f64::consts::PI.powi(2) * c * c * r_eff / (KN * KN);
        Ok(vec![row(
            "6 sjkr pair: equilibrium overlap",
            d_ref,
            "k_n √R_eff δ^(3/2) = c A(δ), A the exact lens-circle area (LIGGGHTS cohesion sjkr), bisection",
            d,
            rel(d, d_ref, d_ref),
            1.0e-6,
            secs,
            format!(
                "R = 1 and 0.7 mm, c = {c:.3e} Pa, k_n = 10 MPa, no gravity; δ_eq/R_eff = {:.3e} \
                 (small-δ estimate 4π²c²R_eff/k_n² = {small:.4e} m); γ_n = {gamma_n:.3e} (critical at δ_eq); \
                 {steps} steps of {dt:.3e} s from δ = 0.3 δ_eq at rest",
                d_ref / r_eff
            ),
        )])
    })
}

// ---------------------------------------------------------------------------------------------
// Case 7: elastic gas

/// Case 7: 343 spheres (R uniform in 0.8–1.2 mm) in a box of 6 planes, frictionless and
/// undamped, Gaussian velocities with rms speed 1 m/s, dt = t_c/50 at the rms speed for the
/// smallest pair: max |E(t) − E(0)|/E(0) over 10⁴ steps (2000 in quick mode) below 1e-4, E
/// the mechanical energy (kinetic + Hertz potential (2/5) k_n √R_eff δ^{5/2}).
pub fn elastic_gas_energy(quick: bool) -> Vec<CaseResult> {
    guarded("elastic-gas", || {
        let side_n = 7usize;
        let l = 0.024; // box side (m): solid fraction ≈ 0.1
        let mut rng = Rng::new(7);
        let mut p = Particles::<3>::default();
        let h = l / side_n as f64;
        for i in 0..side_n {
            for j in 0..side_n {
                for k in 0..side_n {
                    let x = Vect::<3>::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * h;
                    p.push(x, 1.0e-3 * rng.range(0.8, 1.2), RHO);
                }
            }
        }
        let n = p.len();
        let sigma = 1.0 / 3.0f64.sqrt();
        for a in 0..n {
            p.v[a] = Vect::<3>::new(rng.normal(), rng.normal(), rng.normal()) * sigma;
        }
        let mean = p.v.iter().sum::<Vect<3>>() / n as f64;
        for v in &mut p.v {
            *v -= mean;
        }
        let v_rms = (p.v.iter().map(|v| v.norm_squared()).sum::<f64>() / n as f64).sqrt();
        let r_min = p.radius.iter().copied().fold(f64::INFINITY, f64::min);
        let m_min = sphere_mass(r_min, RHO);
        let t_c = hertz_contact_time(0.5 * m_min, 0.5 * r_min, KN, v_rms);
        let dt = t_c / 50.0;
        let mut walls = Vec::new();
        for axis in 0..3 {
            let mut nrm = Vect::<3>::zeros();
            nrm[axis] = 1.0;
            walls.push(plane(&format!("lo{axis}"), Vect::<3>::zeros(), nrm));
            walls.push(plane(&format!("hi{axis}"), nrm * l, -nrm));
        }
        let mut sim = Simulation::new(config::<3>(dt, 0.4e-3, contact(0.0, 0.0, 0.0)), p, walls)?;
        let steps = if quick { 2000 } else { 10_000 };
        let t0 = Instant::now();
        sim.setup();
        let e0 = sim.energy().mechanical;
        let mut err = 0.0f64;
        let mut max_elastic = 0.0f64;
        for _ in 0..steps {
            sim.run(1)?;
            let e = sim.energy();
            err = err.max((e.mechanical - e0).abs() / e0);
            max_elastic = max_elastic.max(e.elastic_normal / e0);
        }
        let secs = t0.elapsed().as_secs_f64();
        let end = (sim.energy().mechanical - e0) / e0;
        Ok(vec![row(
            "7 elastic gas: max relative energy deviation",
            e0,
            "Hamiltonian dynamics: kinetic + Hertz potential (2/5) k_n √R_eff δ^(5/2) is constant (velocity Verlet, symplectic)",
            e0 * (1.0 + err),
            err,
            1.0e-4,
            secs,
            format!(
                "{n} spheres, box {l} m, μ = γ = 0, dt = t_c/50 = {dt:.3e} s (t_c at v_rms = {v_rms:.3} m/s, \
                 smallest pair), {steps} steps, sampled every step; {} neighbour builds; final drift \
                 {end:.2e}; largest elastic share of E {max_elastic:.2e}",
                sim.neighbors.builds
            ),
        )])
    })
}

// ---------------------------------------------------------------------------------------------
// Case 8: momentum

/// Σ m v, Σ m |v|, Σ m x × v + I ω, Σ m |x||v| + I |ω|.
fn momenta<const D: usize>(p: &Particles<D>) -> (Vect<D>, f64, Vector3<f64>, f64) {
    let mut pl = Vect::<D>::zeros();
    let mut sp = 0.0;
    let mut l = Vector3::zeros();
    let mut sl = 0.0;
    for a in 0..p.len() {
        let m = p.mass[a];
        let i = INERTIA_FACTOR * m * p.radius[a] * p.radius[a];
        pl += p.v[a] * m;
        sp += m * p.v[a].norm();
        l += cross3(&p.x[a], &p.v[a]) * m + p.omega[a] * i;
        sl += m * p.x[a].norm() * p.v[a].norm() + i * p.omega[a].norm();
    }
    (pl, sp, l, sl)
}

/// The lever-arm defect −Σ δ n × F_t of the current state, recomputed per pair from the stored
/// (already updated) histories, and the largest |s·n|/|s| of the histories. `half_step`: the
/// forces of the last step were evaluated at v_{n+1/2} = v − ½Δt F/m (and ω alike).
fn lever_defect<const D: usize>(sim: &Simulation<D>, half_step: bool) -> (Vector3<f64>, f64) {
    let p = &sim.particles;
    let dtf = if half_step { 0.5 * sim.config.dt } else { 0.0 };
    let vh: Vec<Vect<D>> = (0..p.len())
        .map(|a| p.v[a] - p.f[a] * (dtf / p.mass[a]))
        .collect();
    let wh: Vec<Vector3<f64>> = (0..p.len())
        .map(|a| {
            let i = INERTIA_FACTOR * p.mass[a] * p.radius[a] * p.radius[a];
            p.omega[a] - p.torque[a] * (dtf / i)
        })
        .collect();
    let nl = &sim.neighbors;
    let mut defect = Vector3::zeros();
    let mut normal_part = 0.0f64;
    for k in 0..nl.pi.len() {
        let (i, j) = (nl.pi[k] as usize, nl.pj[k] as usize);
        let Some(g) = Geometry::pair(
            &p.x[i],
            &p.x[j],
            &vh[i],
            &vh[j],
            &wh[i],
            &wh[j],
            p.radius[i],
            p.radius[j],
            p.mass[i],
            p.mass[j],
        ) else {
            continue;
        };
        let mut s = nl.hist[k];
        // Scale of the terms whose round-off enters s: |s| and the damping offset m γ_t v_tr/k_t
        // of the Coulomb rescaling.
        let scale =
            s.norm() + g.vtr.norm() * g.m_eff * sim.config.contact.gamma_t / sim.config.contact.kt;
        if s.norm() > 0.0 {
            normal_part = normal_part.max(s.dot(&g.n).abs() / scale);
        }
        let it = interact(
            &sim.config.contact,
            &LammpsSlots::default(),
            &g,
            || 0.0,
            Vector3::zeros,
            &mut s,
            &mut Vector3::zeros(),
            sim.config.dt,
            false,
        );
        defect -= cross3(&g.n, &it.tangential) * g.delta;
    }
    (defect, normal_part)
}

fn momentum_cloud<const D: usize>(quick: bool) -> anyhow::Result<Vec<CaseResult>> {
    let n = if D == 3 { 120 } else { 80 };
    let r0 = 1.0e-3;
    let mut rng = Rng::new(80 + D as u64);
    // Random cloud off the origin, centre distances ≥ 0.9 (R_i + R_j): overlaps up to 10 %.
    let (side, centre) = if D == 3 {
        (0.0105, Vect::<D>::from_fn(|k, _| 0.01 * (k + 1) as f64))
    } else {
        (0.02, Vect::<D>::from_fn(|k, _| 0.01 * (k + 1) as f64))
    };
    let mut xs: Vec<(Vect<D>, f64)> = Vec::new();
    let mut tries = 0;
    while xs.len() < n {
        tries += 1;
        anyhow::ensure!(tries < 1_000_000, "could not place the cloud");
        let x = centre + Vect::<D>::from_fn(|_, _| rng.range(-0.5, 0.5) * side);
        let r = r0 * rng.range(0.8, 1.2);
        if xs.iter().all(|(y, ry)| (x - y).norm() >= 0.9 * (r + ry)) {
            xs.push((x, r));
        }
    }
    let mut p = Particles::<D>::default();
    for (x, r) in &xs {
        p.push(*x, *r, RHO);
    }
    for a in 0..n {
        p.v[a] = Vect::<D>::from_fn(|_, _| 0.1 * rng.normal());
        p.omega[a] = if D == 3 {
            Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 100.0
        } else {
            Vector3::new(0.0, 0.0, 100.0 * rng.normal())
        };
    }
    let cp = ContactParams {
        kn: KN,
        kt: KN * 2.0 / 7.0,
        gamma_n: 2.0e7,
        gamma_t: 1.0e7,
        mu: 0.5,
        limit_damping: false,
    };
    let dt = 1.0e-6;
    let mut sim = Simulation::new(config::<D>(dt, 0.2 * r0, cp), p, vec![])?;
    let steps = if quick { 1000 } else { 3000 };
    let t0 = Instant::now();
    sim.setup();
    let (p0, _, l0, _) = momenta(&sim.particles);
    let torque_sum = |s: &Simulation<D>| -> Vector3<f64> {
        let p = &s.particles;
        (0..p.len())
            .map(|a| cross3(&p.x[a], &p.f[a]) + p.torque[a])
            .sum()
    };
    let (mut d_prev, _) = lever_defect(&sim, false);
    let mut expected = Vector3::zeros();
    let (mut err_p, mut err_l, mut raw_l, mut err_g, mut tangency) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut contacts_max = 0usize;
    for _ in 0..steps {
        sim.run(1)?;
        let (d, tan) = lever_defect(&sim, true);
        let g = torque_sum(&sim);
        let gscale: f64 = (0..sim.particles.len())
            .map(|a| {
                let p = &sim.particles;
                (cross3(&p.x[a], &p.f[a])).norm() + p.torque[a].norm()
            })
            .sum();
        err_g = err_g.max((g - d).norm() / gscale.max(f64::MIN_POSITIVE));
        expected += (d_prev + d) * (0.5 * dt);
        d_prev = d;
        tangency = tangency.max(tan);
        let (pl, sp, l, sl) = momenta(&sim.particles);
        err_p = err_p.max((pl - p0).norm() / sp);
        err_l = err_l.max((l - l0 - expected).norm() / sl);
        raw_l = raw_l.max((l - l0).norm() / sl);
        let touching = (0..sim.neighbors.pi.len())
            .filter(|&k| sim.neighbors.hist[k] != Vect::<D>::zeros())
            .count();
        contacts_max = contacts_max.max(touching);
    }
    let secs = t0.elapsed().as_secs_f64();
    let setup = format!(
        "{n} spheres R = 0.8–1.2 mm, overlaps up to 10 % of R_i + R_j, cloud centred at {:?} m, \
         v ~ N(0, 0.1 m/s), ω ~ N(0, 100 rad/s), μ = 0.5, γ_n = 2e7, γ_t = 1e7, no walls or gravity; \
         dt = 1 µs, {steps} steps, up to {contacts_max} sliding/sticking contacts",
        centre.as_slice()
    );
    Ok(vec![
        row(
            format!("8 momentum cloud (D={D}): linear momentum drift"),
            0.0,
            "Newton's third law: Σ F = 0, so Σ m v is constant",
            err_p,
            err_p,
            1.0e-12,
            secs,
            format!("max_t |P(t) − P(0)| / Σ m|v(t)| (round-off); {setup}"),
        ),
        row(
            format!("8 momentum cloud (D={D}): angular momentum balance"),
            0.0,
            "Σ x × F + T = −Σ δ n × F_t (LAMMPS full-radius lever arms), so L(t) − L(0) = ∫ −Σ δ n × F_t dt",
            err_l,
            err_l,
            1.0e-12,
            secs,
            format!(
                "max_t |L(t) − L(0) − ∫defect| / Σ(m|x||v| + I|ω|), L = Σ m x × v + I ω about the origin, \
                 the defect recomputed per pair from the stored histories (trapezoid rule = velocity \
                 Verlet's two half kicks); the raw, uncorrected drift |L(t) − L(0)|/scale reached {raw_l:.2e}, \
                 which is the model's (not round-off); per-evaluation |Σ x×F + T − defect| / Σ(|x×F| + |T|) \
                 ≤ {err_g:.1e}; {setup}"
            ),
        ),
        row(
            format!("8 momentum cloud (D={D}): history tangential"),
            0.0,
            "SPEC §2 step 2: the history is projected onto the tangent plane, s·n = 0",
            tangency,
            tangency,
            1.0e-12,
            secs,
            format!(
                "max over contacts and steps of |s·n|/(|s| + m_eff γ_t |v_tr|/k_t) after each step; {setup}"
            ),
        ),
    ])
}

/// Case 8: a random overlapping cloud (no walls or gravity; friction and damping on), D = 3
/// and 2: total linear momentum constant to round-off (1e-12 of Σ m|v|), and angular momentum
/// about the origin changing by exactly the LAMMPS lever-arm defect (1e-12 of
/// Σ m|x||v| + I|ω|); also checks that the histories stay tangential.
pub fn momentum_conservation(quick: bool) -> Vec<CaseResult> {
    guarded("momentum", || {
        let mut rows = momentum_cloud::<3>(quick)?;
        rows.extend(momentum_cloud::<2>(quick)?);
        Ok(rows)
    })
}
