//! Scene-file error reporting (docs/scenes.md, "Errors"): each broken scene must give one clear
//! error that names the field and the line it is on, and the paper's two time steps (Table 1 in
//! 2D, Table 2 in 3D) must be accepted without error and without warnings.
//!
//! Every test only parses a scene and builds its particles, walls and settings
//! (`Scene::parse` + `Scene::build`); nothing is simulated, so the whole file runs in well under
//! 1 s.
//!
//! The broken scenes are one-line edits of two base scenes whose line numbers are fixed, so the
//! line numbers asserted below are exact (each is also checked to hold the offending key).

use harness::scene::{Built, Scene, SceneError};
use std::path::Path;

const PATH: &str = "data/scenes/broken.toml";

/// Paper Table 2 (3D): d = 2 mm, ρ = 2650 kg/m³, k_n = 10 MPa, k_t = 2.86 MPa, γ_n = 0.1,
/// γ_t = 0.05 (1/(m·s)), dt = 1e-5 s; a 10 cm tall fill (the v_ref height), 50 grains.
const TABLE2_3D: &str = r#"# Paper Table 2 material (3D).
name = "table2"
dimension = 3

[domain]
lo = ["-2 cm", "-2 cm", "0 cm"]
hi = ["2 cm", "2 cm", "12 cm"]

[material]
density = "2650 kg/m^3"
kn = "10 MPa"
kt = "2.86 MPa"
gamma_n = 0.1
gamma_t = 0.05
friction = 0.5

[[particles]]
box = { lo = ["-1 cm", "-1 cm", "0 cm"], hi = ["1 cm", "1 cm", "10 cm"] }
diameter = "2 mm"
count = 50

[effects]
gravity = [0, 0, -9.81]

[run]
duration = "1 ms"
dt = "1e-5 s"
"#;

/// Paper Table 1 (2D): d = 0.05 m, ρ = 2000 kg/m³, k_n = 1 MPa, k_t = 0.29 MPa, γ_n = 0.001,
/// γ_t = 0.0005 (1/(m·s)), dt = 1e-4 s. The block is 12 m × 10 m in the paper; here a 1 m × 1 m
/// box (256 grains) with `v_max` = √(2 g · 10 m) ≈ 14 m/s stands in for the 10 m height.
const TABLE1_2D: &str = r#"# Paper Table 1 material (2D).
name = "table1"
dimension = 2

[domain]
lo = [0, 0]
hi = [40, 12]

[material]
density = 2000
kn = "1 MPa"
kt = "0.29 MPa"
gamma_n = 0.001
gamma_t = 0.0005
friction = 0.5

[[particles]]
box = { lo = [0, 0], hi = [1, 1] }
diameter = 0.05

[effects]
gravity = [0, -9.81]

[run]
duration = "1 ms"
dt = "1e-4 s"
v_max = "14 m/s"
"#;

/// `base` with the one occurrence of `from` replaced by `to`.
fn edit(base: &str, from: &str, to: &str) -> String {
    assert_eq!(base.matches(from).count(), 1, "`{from}` must occur once");
    base.replacen(from, to, 1)
}

/// Checks that line `line` (1-based) of `text` holds `key` (guards the hard-coded numbers).
fn assert_line_holds(text: &str, line: usize, key: &str) {
    let l = text.lines().nth(line - 1).unwrap_or("");
    assert!(
        l.contains(key),
        "line {line} is `{l}`, not the line of `{key}`"
    );
}

/// The message of a parse error (unknown key, missing field, unit, sign, non-finite value),
/// checked to name the file and exactly one line: `line`.
fn parse_err(text: &str, line: usize) -> String {
    let err = Scene::parse(text, Path::new(PATH)).expect_err("the scene must not parse");
    let shown = err.to_string();
    println!("{shown}");
    let SceneError::Parse { path, message } = err else {
        panic!("expected a parse error, got {err:?}");
    };
    assert_eq!(path, Path::new(PATH));
    assert!(
        shown.starts_with(&format!("scene file {PATH}: ")),
        "{shown}"
    );
    assert_eq!(
        message.matches("TOML parse error at line").count(),
        1,
        "{message}"
    );
    assert!(
        message.contains(&format!("TOML parse error at line {line}, column")),
        "expected line {line}: {message}"
    );
    message
}

/// A build error of a scene that parses: (line, field, message), with the file checked.
fn build_err<const D: usize>(text: &str) -> (usize, String, String) {
    let scene = Scene::parse(text, Path::new(PATH)).expect("the scene must parse");
    let err = scene
        .build::<D>(text, Path::new(PATH))
        .expect_err("the scene must not build");
    println!("{err}");
    let SceneError::Invalid {
        path,
        line,
        field,
        message,
    } = err
    else {
        panic!("expected a build error naming a field, got {err:?}");
    };
    assert_eq!(path, Path::new(PATH));
    (line, field, message)
}

/// A scene that parses and builds.
fn build_ok<const D: usize>(text: &str) -> Built<D> {
    let scene = Scene::parse(text, Path::new(PATH)).unwrap_or_else(|e| panic!("{e}"));
    scene
        .build::<D>(text, Path::new(PATH))
        .unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn unknown_key_names_the_key_and_its_line() {
    let text = edit(TABLE2_3D, "density = ", "densty = ");
    assert_line_holds(&text, 10, "densty");
    let m = parse_err(&text, 10);
    assert!(m.contains("10 | densty = \"2650 kg/m^3\""), "{m}");
    assert!(
        m.contains("unknown field `densty`, expected one of `density`"),
        "{m}"
    );
}

#[test]
fn missing_density_names_the_field_and_its_table() {
    // The line is replaced by a comment, so the other lines keep their numbers.
    let text = edit(TABLE2_3D, "density = \"2650 kg/m^3\"", "# no density");
    assert_line_holds(&text, 9, "[material]");
    let m = parse_err(&text, 9);
    assert!(m.contains("missing field `density`"), "{m}");
}

#[test]
fn wrong_unit_names_the_dimension_and_the_unit() {
    let text = edit(TABLE2_3D, "kn = \"10 MPa\"", "kn = \"10 m\"");
    assert_line_holds(&text, 11, "kn");
    let m = parse_err(&text, 11);
    assert!(m.contains("11 | kn = \"10 m\""), "{m}");
    assert!(
        m.contains(
            "expected a pressure (SI unit Pa), got \"10 m\": m is a length; \
             write e.g. 1e6 or \"1 MPa\""
        ),
        "{m}"
    );
}

#[test]
fn negative_stiffness_is_refused() {
    let text = edit(TABLE2_3D, "kn = \"10 MPa\"", "kn = -1e6");
    let m = parse_err(&text, 11);
    assert!(m.contains("11 | kn = -1e6"), "{m}");
    assert!(
        m.contains("pressure must be > 0, got -1e6 Pa (a pressure that is not positive"),
        "{m}"
    );
}

#[test]
fn non_finite_value_is_refused() {
    let text = edit(TABLE2_3D, "friction = 0.5", "friction = nan");
    assert_line_holds(&text, 15, "friction");
    let m = parse_err(&text, 15);
    assert!(m.contains("15 | friction = nan"), "{m}");
    assert!(
        m.contains("expected a dimensionless number (no unit), got NaN: must be a finite number"),
        "{m}"
    );
}

#[test]
fn dt_above_the_verlet_limit_names_run_dt_and_suggests_a_dt() {
    let text = edit(TABLE2_3D, "dt = \"1e-5 s\"", "dt = \"1e-3 s\"");
    assert_line_holds(&text, 27, "dt");
    let (line, field, m) = build_err::<3>(&text);
    assert_eq!((line, field.as_str()), (27, "run.dt"));
    assert!(
        m.starts_with("time step dt = 1.000e-3 s is above the Verlet stability limit"),
        "{m}"
    );
    // The suggestion is the `auto` time step of the same scene, rounded down to 3 digits so
    // that the value as printed is never above it.
    let auto = build_ok::<3>(&edit(TABLE2_3D, "dt = \"1e-5 s\"", "dt = \"auto\""));
    assert_eq!(auto.config.dt, auto.bounds.dt_auto);
    let tail = m.rsplit("or at most ").next().unwrap();
    let suggest = tail.strip_suffix(" s").unwrap();
    let value: f64 = suggest.parse().unwrap();
    assert!(
        value <= auto.bounds.dt_auto && value > 0.99 * auto.bounds.dt_auto,
        "{m}"
    );
    // ... and the suggested value, written as shown, builds without a warning.
    let b = build_ok::<3>(&edit(
        TABLE2_3D,
        "dt = \"1e-5 s\"",
        &format!("dt = \"{suggest} s\""),
    ));
    assert!(b.warnings.is_empty(), "{:?}", b.warnings);
}

#[test]
fn dt_between_auto_and_the_limit_warns() {
    let b = build_ok::<3>(&edit(TABLE2_3D, "dt = \"1e-5 s\"", "dt = \"5e-5 s\""));
    assert!(
        b.bounds.dt_auto < 5e-5 && 5e-5 < b.bounds.dt_limit,
        "{:?}",
        b.bounds
    );
    assert_eq!(b.warnings.len(), 1, "{:?}", b.warnings);
    assert!(
        b.warnings[0].contains("is above the recommended 0.2·min(t_R, t_c)"),
        "{:?}",
        b.warnings
    );
}

#[test]
fn cylinder_in_2d_is_refused() {
    // A cylinder region ...
    let text = edit(
        TABLE1_2D,
        "box = { lo = [0, 0], hi = [1, 1] }",
        "cylinder = { center = [0.5, 0.5], radius = 0.5, z_lo = 0, z_hi = 1 }",
    );
    assert_line_holds(&text, 18, "cylinder");
    let (line, field, m) = build_err::<2>(&text);
    assert_eq!((line, field.as_str()), (18, "particles[0].cylinder"));
    assert_eq!(m, "a cylinder region needs dimension = 3; in 2D use a box");

    // ... and a cylinder wall (appended: lines 29-31).
    let text = format!(
        "{TABLE1_2D}\n[[walls]]\nname = \"tube\"\n\
         cylinder = {{ center = [0.5, 0.5], radius = 0.5, z_lo = 0, z_hi = 1 }}\n"
    );
    assert_line_holds(&text, 31, "cylinder");
    let (line, field, m) = build_err::<2>(&text);
    assert_eq!((line, field.as_str()), (31, "walls.tube.cylinder"));
    assert_eq!(
        m,
        "a cylinder wall needs dimension = 3; in 2D use two planes"
    );
}

#[test]
fn vector_with_the_wrong_number_of_components() {
    let text = edit(TABLE2_3D, "gravity = [0, 0, -9.81]", "gravity = [0, -9.81]");
    assert_line_holds(&text, 23, "gravity");
    let (line, field, m) = build_err::<3>(&text);
    assert_eq!((line, field.as_str()), (23, "effects.gravity"));
    assert_eq!(m, "needs 3 components for dimension = 3, got 2");
}

#[test]
fn papers_2d_time_step_is_accepted() {
    // 1 m × 1 m box, v_ref = max(√(2 g · 1 m), v_max) = v_max = 14 m/s.
    let b = build_ok::<2>(TABLE1_2D);
    assert_eq!(b.particles.len(), 256);
    assert_eq!(b.config.dt, 1e-4);
    assert_eq!(b.bounds.v_ref, 14.0);
    // The only warning: the paper's soft grains overlap by more than half a radius at 14 m/s
    // (issue 8's overlap warning); the time step itself draws none.
    assert!(
        b.warnings.len() == 1 && b.warnings[0].contains("predicted largest overlap"),
        "{:?}",
        b.warnings
    );

    // The full 12 m × 10 m block (first 100 grains only): v_ref = √(2 g H), H = 10 m from the
    // region's top to domain.lo, without v_max.
    let text = edit(
        &edit(TABLE1_2D, "v_max = \"14 m/s\"\n", ""),
        "box = { lo = [0, 0], hi = [1, 1] }\ndiameter = 0.05",
        "box = { lo = [0, 0], hi = [12, 10] }\ndiameter = 0.05\ncount = 100",
    );
    let b = build_ok::<2>(&text);
    assert_eq!(b.particles.len(), 100);
    assert!(
        (b.bounds.v_ref - (2.0f64 * 9.81 * 10.0).sqrt()).abs() < 1e-12,
        "{:?}",
        b.bounds
    );
    assert!(
        b.warnings.len() == 1 && b.warnings[0].contains("predicted largest overlap"),
        "{:?}",
        b.warnings
    );
}

#[test]
fn papers_3d_time_step_is_accepted() {
    let b = build_ok::<3>(TABLE2_3D);
    assert_eq!(b.particles.len(), 50);
    assert_eq!(b.config.dt, 1e-5);
    assert!(
        (b.bounds.v_ref - (2.0f64 * 9.81 * 0.1).sqrt()).abs() < 1e-12,
        "{:?}",
        b.bounds
    );
    assert!(b.warnings.is_empty(), "{:?}", b.warnings);
}

#[test]
fn poisson_out_of_range_is_refused_at_its_line() {
    // ν ≥ 0.5 would make the Rayleigh bound NaN and silently drop it from dt = "auto".
    let text = edit(TABLE2_3D, "friction = 0.5", "friction = 0.5\npoisson = 1.5");
    let (line, field, m) = build_err::<3>(&text);
    assert_eq!((line, field.as_str()), (16, "material.poisson"));
    assert!(m.contains("[0, 0.5)"), "{m}");
}

#[test]
fn a_non_finite_settle_threshold_is_refused() {
    let text = format!("{TABLE2_3D}\n[settle]\nt_max = \"1 s\"\nthreshold = nan\n");
    let m = parse_err(&text, 31);
    assert!(m.contains("must be a finite number"), "{m}");
}

#[test]
fn count_zero_and_no_regions_name_the_right_field_and_line() {
    let text = edit(TABLE2_3D, "count = 50", "count = 0");
    let (line, field, m) = build_err::<3>(&text);
    // Line 17 is the `[[particles]]` header of the region.
    assert_eq!((line, field.as_str()), (17, "particles[0]"));
    assert!(m.contains("at least 1"), "{m}");
    // No [[particles]] at all but an empty array: the error points at it, not at line 1.
    let start = TABLE2_3D.find("[[particles]]").unwrap();
    let end = TABLE2_3D.find("[effects]").unwrap();
    let without = format!("{}{}", &TABLE2_3D[..start], &TABLE2_3D[end..]);
    let text = edit(&without, "dimension = 3", "dimension = 3\nparticles = []");
    let (line, field, _) = build_err::<3>(&text);
    assert_eq!((line, field.as_str()), (4, "particles"));
}

// Contact sub-models of `[material]` (docs/scenes.md): `restitution` and `rolling`.

#[test]
fn restitution_beside_non_zero_gamma_names_both_fields() {
    // Line 13 is `gamma_n = 0.1`: the conflict is reported there, naming both fields.
    let text = edit(
        TABLE2_3D,
        "friction = 0.5",
        "friction = 0.5\nrestitution = 0.5",
    );
    assert_line_holds(&text, 13, "gamma_n");
    let (line, field, m) = build_err::<3>(&text);
    assert_eq!((line, field.as_str()), (13, "material.gamma_n"));
    assert!(
        m.contains("`material.gamma_n`") && m.contains("`material.restitution`"),
        "{m}"
    );
    // γ_n = 0 is no conflict, but γ_t = 0.05 still is (line 14).
    let text = edit(&text, "gamma_n = 0.1", "gamma_n = 0");
    let (line, field, m) = build_err::<3>(&text);
    assert_eq!((line, field.as_str()), (14, "material.gamma_t"));
    assert!(m.contains("`material.restitution`"), "{m}");
}

#[test]
fn restitution_makes_the_gammas_optional() {
    use dem_core::contact::restitution_damping::DampingModel;
    let text = edit(
        TABLE2_3D,
        "gamma_n = 0.1\ngamma_t = 0.05",
        "restitution = 0.5\n# no gammas",
    );
    let b = build_ok::<3>(&text);
    assert_eq!(b.config.damping, DampingModel::Restitution { e: 0.5 });
    assert_eq!(
        (b.config.contact.gamma_n, b.config.contact.gamma_t),
        (0.0, 0.0)
    );
    // Zero gammas beside it are accepted too; without it the default stays LAMMPS γ damping.
    let zeros = edit(
        TABLE2_3D,
        "gamma_n = 0.1\ngamma_t = 0.05",
        "gamma_n = 0\ngamma_t = 0\nrestitution = 0.9",
    );
    assert_eq!(
        build_ok::<3>(&zeros).config.damping,
        DampingModel::Restitution { e: 0.9 }
    );
    let plain = build_ok::<3>(TABLE2_3D);
    assert_eq!(plain.config.damping, DampingModel::LammpsGamma);
    assert_eq!(plain.config.rolling, None);
}

#[test]
fn missing_gamma_without_restitution_names_the_field() {
    let text = edit(TABLE2_3D, "gamma_t = 0.05", "# no gamma_t");
    let (line, field, m) = build_err::<3>(&text);
    // Line 9 is the `[material]` header.
    assert_eq!((line, field.as_str()), (9, "material.gamma_t"));
    assert!(
        m.contains("missing field `gamma_t`") && m.contains("restitution"),
        "{m}"
    );
}

#[test]
fn restitution_out_of_range_is_refused_at_its_line() {
    let text = edit(
        TABLE2_3D,
        "gamma_n = 0.1\ngamma_t = 0.05",
        "restitution = 1.5\n#",
    );
    let (line, field, m) = build_err::<3>(&text);
    assert_eq!((line, field.as_str()), (13, "material.restitution"));
    assert!(m.contains("(0, 1]"), "{m}");
    // e = 0 is refused while parsing (a positive number), at its line.
    let text = edit(
        TABLE2_3D,
        "gamma_n = 0.1\ngamma_t = 0.05",
        "restitution = 0\n#",
    );
    parse_err(&text, 13);
}

#[test]
fn rolling_resistance_is_read_and_checked() {
    use dem_core::contact::rolling::RollingModel;
    let with = |v: &str| {
        edit(
            TABLE2_3D,
            "friction = 0.5",
            &format!("friction = 0.5\nrolling = {v}"),
        )
    };
    let b = build_ok::<3>(&with(r#"{ model = "epsd2", mu_r = 0.1 }"#));
    assert_eq!(b.config.rolling, Some(RollingModel::Epsd2 { mu_r: 0.1 }));
    let b = build_ok::<3>(&with(r#"{ model = "cdt", mu_r = "0.05" }"#));
    assert_eq!(b.config.rolling, Some(RollingModel::Cdt { mu_r: 0.05 }));
    // An unknown model, a missing μ_r and a negative μ_r are refused at line 16.
    let m = parse_err(&with(r#"{ model = "epsd", mu_r = 0.1 }"#), 16);
    assert!(m.contains("epsd2") && m.contains("cdt"), "{m}");
    let m = parse_err(&with(r#"{ model = "cdt" }"#), 16);
    assert!(m.contains("mu_r"), "{m}");
    parse_err(&with(r#"{ model = "cdt", mu_r = -0.1 }"#), 16);
}

// The normal law `[material] normal = "hertz" | "hooke"` (docs/scenes.md): the units of k_n,
// k_t (Pa | N/m) and γ_n, γ_t (1/(m·s) | 1/s) follow it.

/// Paper Table 1 read as Hooke: k_n = 1·10⁶ N/m, k_t = 0.29·10⁶ N/m, γ in 1/s.
fn table1_hooke() -> String {
    let t = edit(
        TABLE1_2D,
        "density = 2000",
        "density = 2000\nnormal = \"hooke\"",
    );
    let t = edit(&t, "kn = \"1 MPa\"", "kn = \"1e6 N/m\"");
    let t = edit(&t, "kt = \"0.29 MPa\"", "kt = \"0.29e6 N/m\"");
    edit(&t, "gamma_n = 0.001", "gamma_n = \"0.001 1/s\"")
}

#[test]
fn hooke_law_is_read_with_its_units_and_the_papers_dt_is_accepted() {
    use dem_core::contact::normal::NormalModel;
    let b = build_ok::<2>(&table1_hooke());
    assert_eq!(b.config.normal, NormalModel::Hooke);
    assert_eq!((b.config.contact.kn, b.config.contact.kt), (1.0e6, 0.29e6));
    assert_eq!(b.config.contact.gamma_n, 0.001);
    assert_eq!(b.bounds.law, NormalModel::Hooke);
    assert!(b.warnings.is_empty(), "{:?}", b.warnings);
    // Plain numbers are SI of the law's unit; the default law is Hertz.
    let plain = edit(&table1_hooke(), "kn = \"1e6 N/m\"", "kn = 1e6");
    assert_eq!(build_ok::<2>(&plain).config.contact.kn, 1.0e6);
    assert_eq!(build_ok::<2>(TABLE1_2D).config.normal, NormalModel::Hertz);
}

#[test]
fn stiffness_in_the_other_laws_unit_names_the_field_and_the_fix() {
    // Hertz (default) with k_n in N/m: line 11 is `kn`.
    let text = edit(TABLE2_3D, "kn = \"10 MPa\"", "kn = \"1e4 N/m\"");
    assert_line_holds(&text, 11, "kn");
    let (line, field, m) = build_err::<3>(&text);
    assert_eq!((line, field.as_str()), (11, "material.kn"));
    assert!(
        m.contains("is a stiffness (N/m)")
            && m.contains("write it in Pa")
            && m.contains("`material.normal = \"hooke\"`"),
        "{m}"
    );
    // Hooke with k_t in Pa: line 13 of the Hooke scene is `kt`.
    let text = edit(&table1_hooke(), "kt = \"0.29e6 N/m\"", "kt = \"0.29 MPa\"");
    assert_line_holds(&text, 13, "kt");
    let (line, field, m) = build_err::<2>(&text);
    assert_eq!((line, field.as_str()), (13, "material.kt"));
    assert!(
        m.contains("is a pressure (Pa)")
            && m.contains("write it in N/m")
            && m.contains("`material.normal = \"hertz\"`"),
        "{m}"
    );
    // Hooke with γ_n in 1/(m·s) (line 14), and a settling γ in 1/s under Hertz.
    let text = edit(
        &table1_hooke(),
        "gamma_n = \"0.001 1/s\"",
        "gamma_n = \"0.001 1/(m s)\"",
    );
    let (line, field, m) = build_err::<2>(&text);
    assert_eq!((line, field.as_str()), (14, "material.gamma_n"));
    assert!(m.contains("write it in 1/s"), "{m}");
    let text = format!("{TABLE2_3D}\n[settle]\nt_max = \"1 s\"\ngamma_n = \"10 1/s\"\n");
    let (_, field, m) = build_err::<3>(&text);
    assert_eq!(field, "settle.gamma_n");
    assert!(m.contains("write it in 1/(m s)"), "{m}");
    // A unit of neither dimension is refused while parsing, naming both.
    let text = edit(TABLE2_3D, "kn = \"10 MPa\"", "kn = \"10 m\"");
    let m = parse_err(&text, 11);
    assert!(m.contains("stiffness in N/m"), "{m}");
    // An unknown law is refused while parsing, listing the two.
    let text = edit(
        TABLE2_3D,
        "density = \"2650 kg/m^3\"",
        "density = \"2650 kg/m^3\"\nnormal = \"linear\"",
    );
    let m = parse_err(&text, 11);
    assert!(m.contains("hertz") && m.contains("hooke"), "{m}");
}
