//! `harness run` end to end on the undamped, frictionless column (data/scenes/column-elastic.toml):
//! the `.pvd` and its frames read back with vtkio with the right particle count and fields, the
//! energy budget in summary.json closes to 1e-6 of the initial potential energy (nothing
//! dissipates, so kinetic + gravitational + Hertz elastic energy is conserved up to velocity
//! Verlet's O(dt²) error: measured 1.1e-8 at dt = 5e-6 s), and an existing output folder is never overwritten
//! without --overwrite; a second run from the cached settled packing gives the same bits.
//! Cost: settling 2·10⁵ steps of 804 spheres plus 2 × 4·10⁴ steps, ~20 s.

mod common;

use common::*;
use harness::run::{run_scene, RunOptions, Summary};
use std::path::PathBuf;
use vtkio::model::{DataSet, Piece};

fn scene(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../data/scenes/{name}.toml"))
}

#[test]
fn elastic_column_writes_readable_vtk_and_closes_the_energy_budget() {
    let dir = scratch_dir("run");
    std::env::set_var("GEOFLOW_CACHE", dir.join("cache"));
    let out = dir.join("elastic");
    let opts = RunOptions {
        out: Some(out.clone()),
        threads: Some(2),
        ..Default::default()
    };
    let s = run_scene(&scene("column-elastic"), &opts).unwrap();

    // summary.json on disk is what the run returned.
    let on_disk: Summary =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(on_disk.particles, s.particles);
    assert!(s.particles > 500);
    assert_eq!(s.steps, 40_000);
    // The budget: no dissipation at all, so every work term is zero and the residual is the
    // integration error. Reference: exact conservation of the Hamiltonian system.
    assert_eq!(s.energy.work.normal_damping, 0.0);
    assert!(s.energy.work.tangential.abs() < 1e-15);
    assert!(
        s.energy_residual_relative < 1e-6,
        "energy residual {:e} of the initial potential energy",
        s.energy_residual_relative
    );
    // The settled column collapses: something must have moved (a broken run would not).
    let e = &s.energy;
    assert!(e.kinetic_translational > 1e-3 * e.initial_mechanical.abs());

    // The .pvd lists one frame per output and each frame reads back with vtkio.
    let pvd = std::fs::read_to_string(out.join("particles.pvd")).unwrap();
    let files: Vec<&str> = pvd
        .split("file=\"")
        .skip(1)
        .map(|r| &r[..r.find('"').unwrap()])
        .collect();
    assert_eq!(files.len(), s.series.len());
    let (vtk, _) = import(&out.join(files.last().unwrap()));
    let DataSet::PolyData { pieces, .. } = vtk.data else {
        panic!("not PolyData")
    };
    let Piece::Inline(piece) = &pieces[0] else {
        panic!("not inline")
    };
    assert_eq!(piece.points.len() / 3, s.particles);
    for (name, comps) in [
        ("radius", 1),
        ("velocity", 3),
        ("omega", 3),
        ("force", 3),
        ("id", 1),
    ] {
        let (elem, _) = array(&piece.data.point, name);
        assert_eq!(num_comp(elem), comps, "field {name}");
    }
    let (_, radius) = array(&piece.data.point, "radius");
    assert!(f64s(radius).iter().all(|&r| r > 1.5e-3 && r < 2.5e-3));

    // A second run into the same folder is refused and leaves the first run's files alone.
    let before = std::fs::read(out.join("summary.json")).unwrap();
    let err = run_scene(&scene("column-elastic"), &opts).unwrap_err();
    assert!(err.to_string().contains("exists"), "{err}");
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), before);
    // The settled packing was cached.
    let cached = s.settle.as_ref().map(|c| c.cached);
    assert_eq!(cached, Some(false));
    // ... and a run from the cache reproduces the fresh run bit for bit (the cache stores
    // f64 exactly: serde_json with float_roundtrip).
    let again = run_scene(
        &scene("column-elastic"),
        &RunOptions {
            out: Some(dir.join("again")),
            ..opts
        },
    )
    .unwrap();
    assert_eq!(again.settle.as_ref().map(|c| c.cached), Some(true));
    assert_eq!(
        again.energy.mechanical.to_bits(),
        s.energy.mechanical.to_bits()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `[run] energy_budget = false`: the run's summary says the budget was not tracked (residual
/// `null` in summary.json, NaN when read back) instead of a false zero, and the state's energy is
/// still reported. The trajectory's bit-identity with the budget on is dem-core's test
/// (`tests/energy_budget_switch.rs`). Cost: the column without settling, 2000 steps, < 1 s.
#[test]
fn a_run_without_the_budget_says_it_was_not_tracked() {
    let dir = scratch_dir("run-nobudget");
    let text = std::fs::read_to_string(scene("column-elastic")).unwrap();
    let start = text.find("[settle]").unwrap();
    let end = text.find("[run]").unwrap();
    let text = format!(
        "{}{}",
        &text[..start],
        text[end..].replace(
            "duration = \"0.2 s\"",
            "duration = \"0.01 s\"\nenergy_budget = false"
        )
    );
    assert!(text.contains("energy_budget = false"));
    let path = dir.join("nobudget.toml");
    std::fs::write(&path, text).unwrap();
    let out = dir.join("out");
    let s = run_scene(
        &path,
        &RunOptions {
            out: Some(out.clone()),
            threads: Some(2),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(s.steps, 2000);
    assert!(!s.energy.tracked);
    assert!(s.energy.residual.is_nan() && s.energy_residual_relative.is_nan());
    assert!(s.energy.mechanical.is_finite() && s.energy.mechanical != 0.0);
    let raw = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(
        raw.contains("\"residual\": null"),
        "summary.json: residual not null"
    );
    let back: Summary = serde_json::from_str(&raw).unwrap();
    assert!(!back.energy.tracked && back.energy_residual_relative.is_nan());
    let _ = std::fs::remove_dir_all(&dir);
}
