//! A geoflow CIP scene as an OpenFOAM v1912 `interFoam` case: VOF two-phase flow, the material
//! a Herschel–Bulkley fluid, one cell thick in z (`empty` front and back), run serially with
//! `blockMesh`, `setFields`, `interFoam`; the α field of each written time is read back into
//! the harness's grid-profile code, the same as the CIP's φ.
//!
//! Mapping (OpenFOAM `viscosityModels::HerschelBulkley`, kinematic:
//! ν = min(ν₀, (τ₀ + k γ̇ⁿ)/γ̇)):
//!
//! | CIP (SPEC §3) | interFoam |
//! |---|---|
//! | Bingham η' = η₀ + τ_y/γ̇ capped at η_max, τ_y = c (φ_f = 0) | `HerschelBulkley` n = 1, k = η₀/ρ, τ₀ = c/ρ, ν₀ = η_max/ρ |
//! | air ρ_air, η_air | `Newtonian` ν = η_air/ρ_air |
//! | grid dx, the 50 × 20 m box | `blockMesh` nx × ny × 1 cells of dx |
//! | `no_slip` walls | `noSlip` on left, right and bottom |
//! | initial rectangles of material | `setFields` `boxToCell` α = 1 |
//! | CFL, dt_max | `maxCo`, `maxAlphaCo`, `maxDeltaT` |
//!
//! Differences (returned as notes): the top is open to the atmosphere (damBreak's
//! `totalPressure` / `inletOutlet`) where the CIP box is closed — 10 m of air above the block;
//! no surface tension (σ = 0; the CIP has none); interFoam's MULES interface compression versus
//! the CIP-CSL2 advection of φ; a pressure-dependent yield stress (φ_f > 0) is refused, since
//! Herschel–Bulkley's τ₀ is constant.

use super::{write_in, Peer};
use anyhow::{bail, Context};
use cip_reference::config::{Boundary, CipConfig};
use cip_reference::solver::Rect;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A CIP scene to run in interFoam.
pub struct FoamCase<'a> {
    /// The CIP's configuration.
    pub config: &'a CipConfig,
    /// Initial material.
    pub rects: &'a [Rect],
    /// Simulated seconds.
    pub duration: f64,
    /// Interval between written times (s).
    pub write_every: f64,
}

const HEADER: &str = "/* written by geoflow harness (harness/src/peers/openfoam.rs) */\nFoamFile\n{\n    version     2.0;\n    format      ascii;\n";

fn header(class: &str, object: &str, location: Option<&str>) -> String {
    let mut s = HEADER.to_string();
    let _ = writeln!(s, "    class       {class};");
    if let Some(l) = location {
        let _ = writeln!(s, "    location    \"{l}\";");
    }
    let _ = writeln!(s, "    object      {object};\n}}\n");
    s
}

/// Cells in x and y.
pub fn grid(c: &CipConfig) -> (usize, usize) {
    (
        (c.lx / c.dx).round() as usize,
        (c.ly / c.dx).round() as usize,
    )
}

/// Writes the case into `dir` (which must be empty or absent); returns the notes.
///
/// # Errors
///
/// A friction angle (pressure-dependent yield), a free-slip boundary, or an I/O error.
pub fn write_case(dir: &Path, case: &FoamCase<'_>) -> anyhow::Result<Vec<String>> {
    let c = case.config;
    if c.friction_angle_deg != 0.0 {
        bail!(
            "friction angle φ_f = {}°: Herschel–Bulkley's yield stress is constant; not translated",
            c.friction_angle_deg
        );
    }
    if c.boundary != Boundary::NoSlip || c.periodic_x {
        bail!("only no-slip, non-periodic boxes are translated to interFoam");
    }
    let (nx, ny) = grid(c);
    let dz = c.dx;
    let rho = c.rho_material;
    for sub in ["system", "constant", "0"] {
        std::fs::create_dir_all(dir.join(sub))?;
    }
    let mut b = header("dictionary", "blockMeshDict", Some("system"));
    let (lx, ly) = (c.lx, c.ly);
    let _ = write!(
        b,
        "convertToMeters 1;\n\nvertices\n(\n    (0 0 0) ({lx:?} 0 0) ({lx:?} {ly:?} 0) (0 {ly:?} 0)\n    \
         (0 0 {dz:?}) ({lx:?} 0 {dz:?}) ({lx:?} {ly:?} {dz:?}) (0 {ly:?} {dz:?})\n);\n\n\
         blocks\n(\n    hex (0 1 2 3 4 5 6 7) ({nx} {ny} 1) simpleGrading (1 1 1)\n);\n\nedges\n(\n);\n\n\
         boundary\n(\n    walls\n    {{\n        type wall;\n        faces\n        (\n            (0 4 7 3)\n            \
         (2 6 5 1)\n            (1 5 4 0)\n        );\n    }}\n    atmosphere\n    {{\n        type patch;\n        \
         faces\n        (\n            (3 7 6 2)\n        );\n    }}\n    frontAndBack\n    {{\n        type empty;\n        \
         faces\n        (\n            (0 3 2 1)\n            (4 5 6 7)\n        );\n    }}\n);\n\nmergePatchPairs\n(\n);\n"
    );
    write_in(dir, "system/blockMeshDict", &b)?;

    let mut sf = header("dictionary", "setFieldsDict", Some("system"));
    sf.push_str("defaultFieldValues\n(\n    volScalarFieldValue alpha.water 0\n);\n\nregions\n(\n");
    for r in case.rects {
        let _ = writeln!(
            sf,
            "    boxToCell\n    {{\n        box ({:?} {:?} -1) ({:?} {:?} 1);\n        fieldValues\n        (\n            \
             volScalarFieldValue alpha.water 1\n        );\n    }}",
            r.x0, r.y0, r.x1, r.y1
        );
    }
    sf.push_str(");\n");
    write_in(dir, "system/setFieldsDict", &sf)?;

    let mut cd = header("dictionary", "controlDict", Some("system"));
    let _ = write!(
        cd,
        "application     interFoam;\nstartFrom       startTime;\nstartTime       0;\nstopAt          endTime;\n\
         endTime         {:?};\ndeltaT          {:?};\nwriteControl    adjustableRunTime;\nwriteInterval   {:?};\n\
         purgeWrite      0;\nwriteFormat     ascii;\nwritePrecision  8;\nwriteCompression off;\ntimeFormat      general;\n\
         timePrecision   8;\nrunTimeModifiable no;\nadjustTimeStep  yes;\nmaxCo           {:?};\nmaxAlphaCo      {:?};\n\
         maxDeltaT       {:?};\n",
        case.duration,
        (0.1 * c.dt_max).min(1e-3),
        case.write_every,
        c.cfl,
        c.cfl,
        c.dt_max
    );
    write_in(dir, "system/controlDict", &cd)?;

    let mut fs = header("dictionary", "fvSchemes", Some("system"));
    fs.push_str(
        "ddtSchemes\n{\n    default         Euler;\n}\n\ngradSchemes\n{\n    default         Gauss linear;\n}\n\n\
         divSchemes\n{\n    div(rhoPhi,U)   Gauss linearUpwind grad(U);\n    div(phi,alpha)  Gauss vanLeer;\n    \
         div(phirb,alpha) Gauss linear;\n    div(((rho*nuEff)*dev2(T(grad(U))))) Gauss linear;\n}\n\n\
         laplacianSchemes\n{\n    default         Gauss linear corrected;\n}\n\ninterpolationSchemes\n{\n    \
         default         linear;\n}\n\nsnGradSchemes\n{\n    default         corrected;\n}\n",
    );
    write_in(dir, "system/fvSchemes", &fs)?;

    let mut fv = header("dictionary", "fvSolution", Some("system"));
    fv.push_str(
        "solvers\n{\n    \"alpha.water.*\"\n    {\n        nAlphaCorr      2;\n        nAlphaSubCycles 1;\n        \
         cAlpha          1;\n        MULESCorr       yes;\n        nLimiterIter    3;\n        solver          smoothSolver;\n        \
         smoother        symGaussSeidel;\n        tolerance       1e-8;\n        relTol          0;\n    }\n    \
         \"pcorr.*\"\n    {\n        solver          PCG;\n        preconditioner  DIC;\n        tolerance       1e-5;\n        \
         relTol          0;\n    }\n    p_rgh\n    {\n        solver          GAMG;\n        smoother        DIC;\n        \
         tolerance       1e-7;\n        relTol          0.05;\n    }\n    p_rghFinal\n    {\n        $p_rgh;\n        \
         relTol          0;\n    }\n    U\n    {\n        solver          smoothSolver;\n        smoother        symGaussSeidel;\n        \
         tolerance       1e-6;\n        relTol          0;\n    }\n}\n\nPIMPLE\n{\n    momentumPredictor no;\n    \
         nOuterCorrectors 1;\n    nCorrectors     3;\n    nNonOrthogonalCorrectors 0;\n}\n\n\
         relaxationFactors\n{\n    equations\n    {\n        \".*\" 1;\n    }\n}\n",
    );
    write_in(dir, "system/fvSolution", &fv)?;

    let mut tp = header("dictionary", "transportProperties", Some("constant"));
    let _ = write!(
        tp,
        "phases (water air);\n\nwater\n{{\n    transportModel  HerschelBulkley;\n    HerschelBulkleyCoeffs\n    {{\n        \
         k               [0 2 -1 0 0 0 0] {:?};\n        n               [0 0 0 0 0 0 0] 1;\n        \
         tau0            [0 2 -2 0 0 0 0] {:?};\n        nu0             [0 2 -1 0 0 0 0] {:?};\n    }}\n    \
         rho             [1 -3 0 0 0 0 0] {rho:?};\n}}\n\nair\n{{\n    transportModel  Newtonian;\n    \
         nu              [0 2 -1 0 0 0 0] {:?};\n    rho             [1 -3 0 0 0 0 0] {:?};\n}}\n\n\
         sigma           [1 0 -2 0 0 0 0] 0;\n",
        c.eta0 / rho,
        c.cohesion / rho,
        c.eta_max / rho,
        c.eta_air / c.rho_air,
        c.rho_air
    );
    write_in(dir, "constant/transportProperties", &tp)?;
    let mut g = header("uniformDimensionedVectorField", "g", Some("constant"));
    let _ = write!(
        g,
        "dimensions      [0 1 -2 0 0 0 0];\nvalue           ({:?} {:?} 0);\n",
        c.gravity[0], c.gravity[1]
    );
    write_in(dir, "constant/g", &g)?;
    let mut tu = header("dictionary", "turbulenceProperties", Some("constant"));
    tu.push_str("simulationType  laminar;\n");
    write_in(dir, "constant/turbulenceProperties", &tu)?;

    let mut u = header("volVectorField", "U", Some("0"));
    u.push_str(
        "dimensions      [0 1 -1 0 0 0 0];\ninternalField   uniform (0 0 0);\nboundaryField\n{\n    walls\n    {\n        \
         type            noSlip;\n    }\n    atmosphere\n    {\n        type            pressureInletOutletVelocity;\n        \
         value           uniform (0 0 0);\n    }\n    frontAndBack\n    {\n        type            empty;\n    }\n}\n",
    );
    write_in(dir, "0/U", &u)?;
    let mut p = header("volScalarField", "p_rgh", Some("0"));
    p.push_str(
        "dimensions      [1 -1 -2 0 0 0 0];\ninternalField   uniform 0;\nboundaryField\n{\n    walls\n    {\n        \
         type            fixedFluxPressure;\n        value           uniform 0;\n    }\n    atmosphere\n    {\n        \
         type            totalPressure;\n        p0              uniform 0;\n    }\n    frontAndBack\n    {\n        \
         type            empty;\n    }\n}\n",
    );
    write_in(dir, "0/p_rgh", &p)?;
    let mut a = header("volScalarField", "alpha.water", Some("0"));
    a.push_str(
        "dimensions      [0 0 0 0 0 0 0];\ninternalField   uniform 0;\nboundaryField\n{\n    walls\n    {\n        \
         type            zeroGradient;\n    }\n    atmosphere\n    {\n        type            inletOutlet;\n        \
         inletValue      uniform 0;\n        value           uniform 0;\n    }\n    frontAndBack\n    {\n        \
         type            empty;\n    }\n}\n",
    );
    write_in(dir, "0/alpha.water", &a)?;
    Ok(vec![
        "the interFoam box is open at the top (atmosphere, p = 0) where the CIP's is closed; \
         10 m of air lie above the block"
            .into(),
        "interFoam advects α with MULES interface compression, the CIP φ with CSL2; the \
         profiles of both are ∫φ dy over the body cells, by the same code"
            .into(),
        format!(
            "Herschel–Bulkley n = 1, k = η₀/ρ = {:.3e} m²/s, τ₀ = c/ρ = {:.3e} m²/s², ν₀ = \
             η_max/ρ = {:.3e} m²/s: the CIP's regularised Bingham law",
            c.eta0 / rho,
            c.cohesion / rho,
            c.eta_max / rho
        ),
    ])
}

/// Where Debian's OpenFOAM keeps its `etc` (the solvers need `WM_PROJECT_DIR`).
fn project_dir() -> PathBuf {
    for d in ["/usr/share/openfoam", "/usr/lib/openfoam/openfoam1912"] {
        if Path::new(d).join("etc/controlDict").exists() {
            return PathBuf::from(d);
        }
    }
    PathBuf::from("/usr/share/openfoam")
}

fn utility(dir: &Path, program: &str) -> anyhow::Result<(f64, String)> {
    let exe = super::find_on_path(program)
        .with_context(|| format!("{program} not found; {}", super::missing(Peer::OpenFoam)))?;
    let start = std::time::Instant::now();
    let mut cmd = Command::new(&exe);
    cmd.current_dir(dir);
    if std::env::var_os("WM_PROJECT_DIR").is_none() {
        cmd.env("WM_PROJECT_DIR", project_dir());
    }
    let out = cmd
        .output()
        .with_context(|| format!("starting {}", exe.display()))?;
    let wall = start.elapsed().as_secs_f64();
    let log = String::from_utf8_lossy(&out.stdout).to_string();
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    write_in(dir, &format!("log.{program}"), &format!("{log}{err}"))?;
    if !out.status.success() {
        bail!(
            "{program} failed ({}) in {}:\n{}",
            out.status,
            dir.display(),
            super::tail(&format!("{log}{err}"), 12)
        );
    }
    Ok((wall, log))
}

/// The outcome of an interFoam run.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct FoamRun {
    /// Package version.
    pub version: String,
    /// Cells.
    pub cells: usize,
    /// Time steps.
    pub steps: u64,
    /// Wall seconds of interFoam (mesh and setFields excluded).
    pub wall_seconds: f64,
}

impl FoamRun {
    /// Cell-steps per second.
    pub fn rate(&self) -> f64 {
        self.cells as f64 * self.steps as f64 / self.wall_seconds.max(1e-12)
    }
}

/// Runs `blockMesh`, `setFields` and `interFoam` in the case `dir`.
///
/// # Errors
///
/// OpenFOAM missing or a utility failing (the message has the tail of its log).
pub fn run(dir: &Path, cells: usize) -> anyhow::Result<FoamRun> {
    utility(dir, "blockMesh")?;
    utility(dir, "setFields")?;
    let (wall, log) = utility(dir, "interFoam")?;
    let steps = log.lines().filter(|l| l.starts_with("Time = ")).count() as u64;
    Ok(FoamRun {
        version: super::find(Peer::OpenFoam)
            .package_version
            .unwrap_or_else(|| "unknown".into()),
        cells,
        steps,
        wall_seconds: wall,
    })
}

/// The written time folders of a case, sorted, with their times.
pub fn times(dir: &Path) -> Vec<(f64, PathBuf)> {
    let mut v: Vec<(f64, PathBuf)> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let t = e.file_name().to_str()?.parse::<f64>().ok()?;
            e.path().join("alpha.water").exists().then(|| (t, e.path()))
        })
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v
}

/// Reads the `internalField` of an ASCII `volScalarField` file with `cells` cells.
///
/// # Errors
///
/// No internalField, a count that is not `cells`, or a value that is not a number.
pub fn read_scalar_field(path: &Path, cells: usize) -> anyhow::Result<Vec<f64>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    parse_scalar_field(&text, cells).with_context(|| format!("in {}", path.display()))
}

/// See [`read_scalar_field`].
///
/// # Errors
///
/// As [`read_scalar_field`].
pub fn parse_scalar_field(text: &str, cells: usize) -> anyhow::Result<Vec<f64>> {
    let at = text
        .find("internalField")
        .context("no `internalField` entry")?;
    let rest = &text[at + "internalField".len()..];
    let rest = rest.trim_start();
    if let Some(u) = rest.strip_prefix("uniform") {
        let v = u
            .trim_start()
            .split(|c: char| c == ';' || c.is_whitespace())
            .next()
            .unwrap_or("");
        let x: f64 = v
            .parse()
            .with_context(|| format!("uniform value `{v}` is not a number"))?;
        return Ok(vec![x; cells]);
    }
    let rest = rest
        .strip_prefix("nonuniform")
        .context("internalField is neither uniform nor nonuniform")?;
    let open = rest.find('(').context("no `(` after nonuniform List")?;
    let head = rest[..open].split_whitespace().last().unwrap_or("");
    let n: usize = head
        .parse()
        .with_context(|| format!("list size `{head}` is not a count"))?;
    if n != cells {
        bail!("the field has {n} values, the mesh {cells} cells");
    }
    let close = rest[open..].find(')').context("no `)` closing the list")? + open;
    let vals: Vec<f64> = rest[open + 1..close]
        .split_whitespace()
        .map(|v| {
            v.parse::<f64>()
                .with_context(|| format!("value `{v}` is not a number"))
        })
        .collect::<anyhow::Result<_>>()?;
    if vals.len() != n {
        bail!("the list announces {n} values and holds {}", vals.len());
    }
    Ok(vals)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_uniform_and_nonuniform_fields() {
        let u = "FoamFile{}\ninternalField   uniform 0;\nboundaryField{}";
        assert_eq!(parse_scalar_field(u, 3).unwrap(), vec![0.0; 3]);
        let n = "internalField   nonuniform List<scalar> \n3\n(\n1\n0.5\n2e-3\n)\n;\n";
        assert_eq!(parse_scalar_field(n, 3).unwrap(), vec![1.0, 0.5, 2e-3]);
        assert!(parse_scalar_field(n, 4).is_err());
        assert!(parse_scalar_field("nothing", 1).is_err());
    }
}
