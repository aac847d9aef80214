//! The `harness` binary: runs scenes, benchmarks and (later) the paper's benchmarks.

use anyhow::Result;
use clap::{Parser, Subcommand};
use harness::{bench, run};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "harness",
    version,
    about = "geoflow: DEM and CIP runs, metrics and reports"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum PeersAction {
    /// Which peers are installed, where, and which version.
    Check,
    /// Install the missing peers from Debian's packages (apt-get; needs root).
    Install {
        /// Only print the apt-get command.
        #[arg(long)]
        dry_run: bool,
        /// Peers to install (default: all): lammps, liggghts, yade, openfoam.
        #[arg(value_delimiter = ',')]
        only: Vec<String>,
    },
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene (a file, or a name under data/scenes/): VTK frames + summary.json.
    Run {
        /// Scene file or name.
        scene: String,
        /// Output folder (default out/<scene name>); never silently overwritten.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Replace an existing output folder once the new run has finished.
        #[arg(long)]
        overwrite: bool,
        /// No progress bars.
        #[arg(long)]
        quiet: bool,
        /// Write a checkpoint every T seconds of simulated time (e.g. 0.05).
        #[arg(long, value_name = "T")]
        checkpoint_every: Option<f64>,
        /// Continue this scene's interrupted run (same --out) from its last checkpoint.
        #[arg(long)]
        resume: bool,
    },
    /// The paper's 3D sand-column collapse against the experiment: reports/column.{md,png}.
    Column {
        /// `ci` (seconds, d = 8 mm), `default` (minutes, d = 5 mm), `paper` (118,700 grains of 2 mm).
        #[arg(long, default_value = "default")]
        size: String,
        /// Lift the tube at this speed (m/s) instead of removing it at once.
        #[arg(long, value_name = "V")]
        lift_speed: Option<f64>,
        /// Aspect ratios h0/R0 to run with the calibrated set (default: the size's list).
        #[arg(long, value_delimiter = ',', value_name = "A")]
        aspect: Option<Vec<f64>>,
        /// Parameter sets to run (default: the size's list): literal, published, calibrated.
        #[arg(long, value_delimiter = ',')]
        sets: Option<Vec<String>>,
        /// Seeds (packings) per set (default: the size's list).
        #[arg(long, value_delimiter = ',')]
        seeds: Option<Vec<u64>>,
        /// Run the calibration sweep at this size.
        #[arg(long)]
        sweep: bool,
        /// Ignore cached runs.
        #[arg(long)]
        fresh: bool,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Folder for the report and the figures.
        #[arg(long, default_value = "reports")]
        report_dir: PathBuf,
        /// No progress bars.
        #[arg(long)]
        quiet: bool,
        /// Also run LAMMPS (set 1) and LIGGGHTS (set 2) on the same packings, side by side
        /// (installed peers only; the others are reported as missing).
        #[arg(long)]
        peers: bool,
    },
    /// What accuracy costs in time: resolution ladders of the DEM and the CIP on Figure 3
    /// (`fig3`) or the sand column (`column`), data/benchmarks/cost.toml → reports/cost.md,
    /// cost_fig3.png, cost_column.png. Finished runs are cached: rerun to resume.
    Cost {
        /// `fig3` or `column`.
        case: String,
        /// Ladder set of cost.toml: `ci` (3 rungs, the test) or `default` (the report).
        #[arg(long, default_value = "default")]
        size: String,
        /// Ignore cached runs (they are still written).
        #[arg(long)]
        fresh: bool,
        /// Time again the cached runs that were timed on a loaded machine.
        #[arg(long)]
        rerun_loaded: bool,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Folder for the report and the figures.
        #[arg(long, default_value = "reports")]
        report_dir: PathBuf,
        /// No progress bars.
        #[arg(long)]
        quiet: bool,
    },
    /// The peer codes (LAMMPS, LIGGGHTS, YADE, OpenFOAM): which are installed, or install them.
    Peers {
        #[command(subcommand)]
        action: PeersAction,
    },
    /// List the scenes under data/scenes/.
    Scenes,
    /// The paper's Figure 3: DEM vs CIP profiles, scores, reports/fig3.{md,png,svg}.
    Fig3 {
        /// `ci` (under a minute), `default` (a few minutes), `paper` (d = 0.05 m, dt = 1e-4 s).
        #[arg(long, default_value = "default")]
        size: String,
        /// Run to this time (s); 3–5 s shows the rheology.
        #[arg(long, default_value_t = 1.0)]
        until: f64,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Folder for the report and the figure.
        #[arg(long, default_value = "reports")]
        report_dir: PathBuf,
        /// No progress bars.
        #[arg(long)]
        quiet: bool,
        /// Calibrate μ, drag η (DEM) and η₀ (CIP) over the `[sweep]` grid of fig3.toml on
        /// t = 0.5 s, plus the cohesion and k_n studies: reports/fig3_sweep.{md,png}.
        #[arg(long)]
        sweep: bool,
        /// With --sweep: ignore cached runs.
        #[arg(long)]
        fresh: bool,
        /// Also run the DEM block in LAMMPS from the same packing (without cohesion, which
        /// LAMMPS 2021 lacks) and score it beside geoflow and the CIP.
        #[arg(long)]
        peers: bool,
        /// The reading of the paper's "k_n = 1 MPa": `hertz` (LAMMPS Hertz units, k_n in Pa)
        /// or `hooke` (linear spring, k_n = 1e6 N/m; writes reports/fig3_hooke.{md,png,svg}
        /// and out/fig3-<size>-hooke/, beside the Hertz run's).
        #[arg(long, default_value = "hertz", value_parser = ["hertz", "hooke"])]
        normal_law: String,
    },
    /// The verification suite: analytic DEM cases, LAMMPS golden parity and the CIP cases; writes a report and
    /// exits non-zero on any failure.
    Verify {
        /// Fewer speeds and steps where the check stays meaningful.
        #[arg(long)]
        quick: bool,
        /// Where to write the Markdown report.
        #[arg(long, default_value = "reports/verification.md")]
        report: PathBuf,
    },
    /// The stability suite (issue 8): the hard scenes of data/stability/ with their pass
    /// criteria, 2D and 3D, 1 and 2 threads; writes a report and exits non-zero on any failure.
    Stability {
        /// The size the tests run: shorter holds, fewer speeds and stiffnesses.
        #[arg(long)]
        quick: bool,
        /// Where to write the Markdown report.
        #[arg(long, default_value = "reports/stability.md")]
        report: PathBuf,
    },
    /// Throughput of whole steps: the workloads of data/benchmarks/bench.toml (or one DEM
    /// scene), 1 thread and all, optionally beside LAMMPS.
    Bench {
        /// One DEM scene instead of the suite (a name under data/scenes/ or a file).
        #[arg(long)]
        scene: Option<String>,
        /// Steps timed per thread count, instead of each suite workload's own (with --scene:
        /// default 1000). `--workload e-column-paper --steps 60000` times the column's full
        /// 0.6 s.
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
        steps: Option<u64>,
        /// Only these workloads of the suite (by name).
        #[arg(long, value_delimiter = ',')]
        workload: Vec<String>,
        /// Thread counts to time (default: 1 and all cores).
        #[arg(long, value_delimiter = ',')]
        threads: Vec<usize>,
        /// Write the table to this Markdown file too.
        #[arg(long)]
        report: Option<PathBuf>,
        /// Also run the same packing in LAMMPS, alternating with geoflow, and print the ratio.
        #[arg(long)]
        peers: bool,
        /// Rounds of each code per thread count; the best is reported, the slowest beside it
        /// (default: 2 with --peers, else 1).
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
        rounds: Option<u64>,
        /// The energy-budget settings timed: `both` (the scene's and, when it books the budget,
        /// without), `scene`, or `off` (without only: what LAMMPS computes).
        #[arg(long, value_enum, default_value_t = bench::Budgets::Both)]
        budget: bench::Budgets,
    },
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Run {
            scene,
            out,
            threads,
            overwrite,
            quiet,
            checkpoint_every,
            resume,
        } => {
            let path = run::resolve_scene(&scene)?;
            let text = std::fs::read_to_string(&path)?;
            let opts = run::RunOptions {
                out: out.clone(),
                threads,
                overwrite,
                progress: !quiet,
                checkpoint_every,
                resume,
                stop_after: None,
            };
            if harness::cip_run::is_cip_scene(&text) {
                let s = harness::cip_run::run_cip_scene(&path, &opts)?;
                let out = out.unwrap_or_else(|| PathBuf::from("out").join(&s.scene));
                println!(
                    "{}: CIP {}×{} cells of {} m, {} steps to t = {:.4} s in {:.1} s on {} threads: {:.3e} cell-steps/s",
                    s.scene, s.grid[0], s.grid[1], s.dx, s.steps, s.time, s.wall_seconds, s.threads, s.cell_steps_per_second
                );
                println!(
                    "pressure iterations {} (max {} per step), viscous {} (max {}); max |mass error| {:.2e}",
                    s.pressure_iterations[0], s.pressure_iterations[1], s.viscous_iterations[0], s.viscous_iterations[1], s.max_mass_error
                );
                for x in &s.series {
                    println!(
                        "  t = {:.3} s: front(0.1 m) = {}, mass error {:.2e}",
                        x.time,
                        x.fronts
                            .get("0.1")
                            .copied()
                            .flatten()
                            .map_or("none".into(), |f| format!("{f:.3} m")),
                        x.mass_error
                    );
                }
                println!(
                    "wrote {}/cip.pvd and {}/summary.json",
                    out.display(),
                    out.display()
                );
                return Ok(());
            }
            let s = run::run_scene(&path, &opts)?;
            let out = out.unwrap_or_else(|| PathBuf::from("out").join(&s.scene));
            println!(
                "{}: {} particles, {} steps to t = {:.4} s in {:.1} s on {} threads: {:.3e} particle-steps/s",
                s.scene, s.particles, s.steps, s.time, s.wall_seconds, s.threads, s.particle_steps_per_second
            );
            if !s.energy.tracked {
                println!(
                    "energy: mechanical {:.6e} J (initial {:.6e} J); works and residual not tracked (the scene sets [run] energy_budget = false)",
                    s.energy.mechanical, s.energy.initial_mechanical
                );
            } else {
                println!(
                "energy: mechanical {:.6e} J (initial {:.6e} J), dissipated normal {:.3e} J, tangential {:.3e} J, drag {:.3e} J; residual {:.2e} J ({:.2e} of the initial potential energy)",
                s.energy.mechanical,
                s.energy.initial_mechanical,
                s.energy.work.normal_damping,
                s.energy.dissipated_tangential,
                s.energy.work.drag,
                s.energy.residual,
                s.energy_residual_relative
            );
            }
            println!(
                "wrote {}/particles.pvd and {}/summary.json",
                out.display(),
                out.display()
            );
        }
        Command::Verify { quick, report } => {
            let results = harness::verify::run_all(quick);
            println!(
                "{:<4} {:<8} {:>12} {:>12} {:>9} {:>8}  case (reference source)",
                "#", "result", "reference", "measured", "rel.err", "tol"
            );
            for (k, r) in results.iter().enumerate() {
                println!(
                    "{:<4} {:<8} {:>12.5e} {:>12.5e} {:>9.2e} {:>8.1e}  {} ({})",
                    k + 1,
                    if r.passed { "pass" } else { "FAIL" },
                    r.reference,
                    r.measured,
                    r.rel_error,
                    r.tolerance,
                    r.case,
                    r.source
                );
            }
            if let Some(dir) = report.parent() {
                std::fs::create_dir_all(dir)?;
            }
            harness::verify::write_report(&results, &report)?;
            let failed = results.iter().filter(|r| !r.passed).count();
            println!(
                "{} of {} checks passed; report written to {}",
                results.len() - failed,
                results.len(),
                report.display()
            );
            if failed > 0 {
                std::process::exit(1);
            }
        }
        Command::Stability { quick, report } => {
            let checks = harness::stability::run_all(quick);
            println!(
                "{:<4} {:<8} {:>12} {:>12} {:>8}  case",
                "#", "result", "measured", "bound", "time(s)"
            );
            for (k, r) in checks.iter().enumerate() {
                println!(
                    "{:<4} {:<8} {:>12.4e} {:>12.4e} {:>8.2}  {}",
                    k + 1,
                    if r.passed { "pass" } else { "FAIL" },
                    r.measured,
                    r.limit,
                    r.seconds,
                    r.case
                );
            }
            harness::stability::write_report(&checks, quick, &report)?;
            let failed = checks.iter().filter(|r| !r.passed).count();
            println!(
                "{} of {} checks passed; report written to {}",
                checks.len() - failed,
                checks.len(),
                report.display()
            );
            if failed > 0 {
                std::process::exit(1);
            }
        }
        Command::Fig3 {
            size,
            until,
            threads,
            report_dir,
            quiet,
            sweep,
            fresh,
            peers,
            normal_law,
        } => {
            let law = match normal_law.as_str() {
                "hooke" => dem_core::contact::normal::NormalModel::Hooke,
                _ => dem_core::contact::normal::NormalModel::Hertz,
            };
            if sweep && law != dem_core::contact::normal::NormalModel::Hertz {
                anyhow::bail!(
                    "--sweep calibrates the Hertz reading; --normal-law hooke runs one Figure 3 \
                     (leave out --sweep)"
                );
            }
            let threads = threads
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()?;
            if sweep {
                let r = pool.install(|| {
                    harness::fig3_sweep::run(&harness::fig3_sweep::SweepOptions {
                        size,
                        report_dir: report_dir.clone(),
                        progress: !quiet,
                        fresh,
                        spec: None,
                    })
                })?;
                let b = &r.best;
                println!(
                    "fig3 sweep ({}): {} pairs, best μ = {}, η = {} Pa·s, η₀ = {} Pa·s; {} runs computed, {} cached, {:.0} s",
                    r.size, r.grid.len(), b.dem.friction, b.dem.drag, b.cip.eta0, r.runs.0, r.runs.1, r.wall
                );
                for (t, s) in &b.scores {
                    println!(
                        "  t = {t:.2} s: front advance error {:.1} %, profile error {:.3}, IoU {:.3}",
                        100.0 * s.front_advance_error,
                        s.profile_error,
                        s.iou_changed
                    );
                }
                println!(
                    "wrote {}/fig3_sweep.md, fig3_sweep.png",
                    report_dir.display()
                );
                return Ok(());
            }
            let r = pool.install(|| {
                harness::fig3::run(&harness::fig3::Fig3Options {
                    size,
                    until,
                    report_dir: report_dir.clone(),
                    out_dir: PathBuf::from("out"),
                    progress: !quiet,
                    no_gravity: false,
                    peers,
                    normal_law: law,
                })
            })?;
            println!(
                "fig3 ({}): DEM {} particles ({:.1} s), CIP {}×{} cells ({:.1} s)",
                r.size, r.particles, r.dem_wall.0, r.cip_grid[0], r.cip_grid[1], r.cip_wall.0
            );
            for s in &r.snapshots {
                println!(
                    "  t = {:.2} s: front advance error {:.1} %, profile error {:.3}, IoU {:.3}",
                    s.time,
                    100.0 * s.scores.front_advance_error,
                    s.scores.profile_error,
                    s.scores.iou_changed
                );
            }
            let stem = harness::fig3::report_stem(law);
            println!(
                "wrote {}/{stem}.md, {stem}.png, {stem}.svg; VTK in out/{}/",
                report_dir.display(),
                harness::fig3::vtk_dir_name(&r.size, law)
            );
        }
        Command::Column {
            size,
            lift_speed,
            aspect,
            sets,
            seeds,
            sweep,
            fresh,
            threads,
            report_dir,
            quiet,
            peers,
        } => {
            let threads = threads
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()?;
            let opts = harness::column::ColumnOptions {
                peers,
                size,
                lift_speed,
                aspects: aspect,
                sets,
                seeds,
                sweep: sweep.then_some(true),
                fresh,
                threads,
                report_dir: report_dir.clone(),
                out_dir: PathBuf::from("out"),
                progress: !quiet,
            };
            let r = pool.install(|| harness::column::run(&opts))?;
            let (_, exp) = harness::column::load()?;
            for (key, _, runs) in &r.sets {
                let d: Vec<f64> = runs.iter().map(|x| x.final_pile.d_h).collect();
                let (m, s) = harness::column::mean_sd(&d);
                println!(
                    "{key}: final D_h = {:.2} ± {:.2} cm over {} seeds ({:+.1} % against {:.2} cm)",
                    100.0 * m,
                    100.0 * s,
                    d.len(),
                    100.0 * (m - exp.final_diameter) / exp.final_diameter,
                    100.0 * exp.final_diameter
                );
            }
            println!("wrote {}/column.md and column.png", report_dir.display());
        }
        Command::Peers { action } => match action {
            PeersAction::Check => {
                use harness::peers;
                for info in peers::check() {
                    match &info.program {
                        Some(p) => println!(
                            "{:9} found: {} (Debian {} {})",
                            info.peer.name(),
                            p.display(),
                            info.peer.package(),
                            info.package_version.as_deref().unwrap_or("version unknown")
                        ),
                        None => println!(
                            "{:9} missing: {}",
                            info.peer.name(),
                            peers::missing(info.peer)
                        ),
                    }
                }
            }
            PeersAction::Install { dry_run, only } => {
                use harness::peers::{self, Peer};
                let list: Vec<Peer> = if only.is_empty() {
                    Peer::ALL.to_vec()
                } else {
                    only.iter()
                        .map(|n| {
                            Peer::ALL
                                .iter()
                                .copied()
                                .find(|p| p.package() == n.to_lowercase())
                                .ok_or_else(|| {
                                    anyhow::anyhow!(
                                        "unknown peer `{n}` (lammps, liggghts, yade, openfoam)"
                                    )
                                })
                        })
                        .collect::<Result<_>>()?
                };
                peers::install(&list, dry_run)?;
            }
        },
        Command::Scenes => {
            for (name, desc) in run::list_scenes()? {
                println!("{name:24} {desc}");
            }
        }
        Command::Cost {
            case,
            size,
            fresh,
            rerun_loaded,
            threads,
            report_dir,
            quiet,
        } => {
            if let Some(n) = threads {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build_global()?;
            }
            let r = harness::cost::run(
                &case,
                &harness::cost::CostOptions {
                    size,
                    report_dir: report_dir.clone(),
                    progress: !quiet,
                    fresh,
                    rerun_loaded,
                },
            )?;
            println!(
                "{} runs ({} failed); wrote {}",
                r.points.len(),
                r.points.iter().filter(|p| p.failed.is_some()).count(),
                report_dir.join("cost.md").display()
            );
        }
        Command::Bench {
            scene,
            steps,
            workload,
            threads,
            report,
            peers,
            rounds,
            budget,
        } => {
            let how = bench::Timing {
                threads,
                rounds: rounds.map(|r| r as usize),
                budget,
                steps,
            };
            match scene {
                Some(scene) => bench::bench(&scene, &how, report.as_deref(), peers)?,
                None => bench::suite(&how, &workload, report.as_deref(), peers)?,
            }
        }
    }
    Ok(())
}
