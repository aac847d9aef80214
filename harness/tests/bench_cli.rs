//! `harness bench`'s command line: a workload name that is not in the suite is refused with
//! the suite's names, before anything is prepared or timed. Nothing is simulated (well under
//! 1 s); the timings themselves are never asserted (speed is a measurement, not a test).

use std::process::Command;

#[test]
fn an_unknown_workload_is_refused_with_the_suites_names() {
    let out = Command::new(env!("CARGO_BIN_EXE_harness"))
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .args(["bench", "--workload", "a-rest-5k", "--steps", "10"])
        .env("RUST_BACKTRACE", "0")
        .output()
        .expect("harness runs");
    assert!(!out.status.success(), "an unknown workload must fail");
    let err = String::from_utf8_lossy(&out.stderr);
    // The names of data/benchmarks/bench.toml.
    for want in [
        "--workload a-rest-5k",
        "a-rest-15k",
        "a-rest-50k",
        "e-column-paper",
    ] {
        assert!(err.contains(want), "stderr lacks {want:?}:\n{err}");
    }
}
