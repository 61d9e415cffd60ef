//! The `rhtp` command: plan a scene, export its `covertour` instance, run
//! experiments and fields.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};

#[path = "shared/errors.rs"]
mod errors;
use clap::{Args, Parser, Subcommand, ValueEnum};
use covertour::Settings;
use errors::{interrupt, one_line};
use rhtp::coverage::CoverageModel;
use rhtp::deadline::{Deadline, DEFAULT_TIME_LIMIT_SECONDS};
use rhtp::plan::{
    build_instance, build_instance_with, plan, plan_built, DistanceMode, Plan, PoseSearch, Request,
};
use rhtp::ptrm::ReachabilityMap;
use rhtp::refinement::Refinement;
use rhtp::scene::Scene;
use rhtp::shard::{Shard, ShardFile};

/// Energy-efficient planning for repetitive heterogeneous tasks (weed
/// flaming with a mobile manipulator), solved exactly by covertour.
#[derive(Parser)]
#[command(name = "rhtp", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Plan a scene: stops, poses, targets per stop, probabilities, energy.
    Plan {
        /// The scene file (.rhtp, TOML).
        scene: PathBuf,
        /// Print the plan as JSON on stdout.
        #[arg(long)]
        json: bool,
        /// Draw the scene, the PTRM, the partition and the plan as SVG.
        #[arg(long, value_name = "FILE")]
        svg: Option<PathBuf>,
        /// Draw the same figure as a PNG image (rendered from the SVG with
        /// resvg and the system's sans-serif font).
        #[arg(long, value_name = "FILE")]
        png: Option<PathBuf>,
        /// Partition rule (default: the scene's, itself `levels` by default).
        #[arg(long, value_enum)]
        partition: Option<PartitionArg>,
        /// Coverage model (default: the scene's, itself `pose` by default:
        /// every stop's pose meets delta for its targets; `region-average`
        /// is the paper's).
        #[arg(long, value_enum)]
        coverage_model: Option<CoverageModelArg>,
        /// Time limit of the whole plan (map, partition, distances, solve,
        /// poses) in seconds. At the limit the best plan found is printed
        /// with its status, bound and gap.
        #[arg(long, value_name = "SECONDS", default_value_t = DEFAULT_TIME_LIMIT_SECONDS)]
        time_limit: f64,
    },
    /// Write the scene's covertour/1 instance (JSON).
    Export {
        /// The scene file (.rhtp, TOML).
        scene: PathBuf,
        /// The instance file to write.
        #[arg(short, long, value_name = "FILE")]
        output: PathBuf,
        /// Partition rule (default: the scene's).
        #[arg(long, value_enum)]
        partition: Option<PartitionArg>,
        /// Coverage model (default: the scene's, itself `pose` by default:
        /// every stop's pose meets delta for its targets; `region-average`
        /// is the paper's).
        #[arg(long, value_enum)]
        coverage_model: Option<CoverageModelArg>,
    },
    /// Reproduce the paper's Fig. 5 (density) or Fig. 6 (radius): RHTP
    /// against Naive-CAPM on common random MPOI draws; writes runs.csv,
    /// summary.csv, summary.md and an SVG plot into --out. With --shard K/N
    /// it runs one part of the study across machines; `rhtp merge` then
    /// writes the same outputs.
    Experiment(ExperimentOptions),
    /// Write the 50 generated scenes of the experiments (Thomas process
    /// along a crop row, seeded) as .rhtp files.
    GenerateScenes {
        /// The folder to write into.
        #[arg(short, long, default_value = "instances/experiments")]
        output: PathBuf,
    },
    /// Write a generated field: one row of length L and width W with a
    /// Poisson number of weeds (mean D L W), placed uniformly or by the
    /// experiment scenes' Thomas process, and the default camera.
    GenerateField(GenerateFieldOptions),
    /// Run a field cycle by cycle (one camera view per cycle), RHTP against
    /// Naive-CAPM on the same draws: per-cycle and total energy, stops,
    /// path length, replans and plan time, and long-run averages per
    /// cycle, per target and per metre of row. With --shard K/N it runs one
    /// part of the study across machines; `rhtp merge` then writes the same
    /// outputs.
    Field(FieldOptions),
    /// Merge the shard files of a sharded `field` or `experiment` run
    /// (`--shard K/N`) and write what the unsharded run writes (the same
    /// but for timing).
    Merge(MergeOptions),
    /// Plan scenes repeatedly and print the median time of each pipeline
    /// stage and the process's peak memory, as a markdown table.
    Bench {
        /// The scene files.
        scenes: Vec<PathBuf>,
        /// Plans per scene (the median is reported).
        #[arg(long, default_value_t = 11)]
        repeat: usize,
        /// Partition rule (default: each scene's).
        #[arg(long, value_enum)]
        partition: Option<PartitionArg>,
        /// Coverage model (default: the scene's, itself `pose` by default:
        /// every stop's pose meets delta for its targets; `region-average`
        /// is the paper's).
        #[arg(long, value_enum)]
        coverage_model: Option<CoverageModelArg>,
        /// Time limit per plan in seconds (default: none).
        #[arg(long, value_name = "SECONDS")]
        time_limit: Option<f64>,
    },
}

#[derive(Args)]
struct GenerateFieldOptions {
    /// Row length along x, metres.
    #[arg(long, allow_negative_numbers = true)]
    length: f64,
    /// Row width across it, metres.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    width: f64,
    /// Weeds per square metre (the mean of the Poisson count).
    #[arg(long, allow_negative_numbers = true)]
    density: f64,
    /// How weeds are placed.
    #[arg(long, value_enum, default_value = "thomas")]
    pattern: PatternArg,
    /// Parallel rows, run back and forth one after the other.
    #[arg(long, default_value_t = 1)]
    rows: usize,
    /// Distance across from one row to the next, metres (default: twice
    /// the row's width, a gap as wide as a row).
    #[arg(long, allow_negative_numbers = true)]
    row_spacing: Option<f64>,
    /// The seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Crop-row strips per row as obstacles (late season), an even number:
    /// strip j centred at (j + 1/2) W / K across the row, the base
    /// travelling the middle furrow (see docs/obstacles.md).
    #[arg(long, default_value_t = 0)]
    crop_strips: usize,
    /// Width of a crop-row strip, metres.
    #[arg(long, default_value_t = rhtp::field::DEFAULT_STRIP_WIDTH, allow_negative_numbers = true)]
    strip_width: f64,
    /// Random square obstacles per row (kept off the row's centre line).
    #[arg(long, default_value_t = 0)]
    obstacles: usize,
    /// Side of a random obstacle, metres.
    #[arg(long, default_value_t = rhtp::field::DEFAULT_OBSTACLE_SIZE, allow_negative_numbers = true)]
    obstacle_size: f64,
    /// The scene file to write (.rhtp).
    #[arg(short, long, value_name = "FILE")]
    output: PathBuf,
}

#[derive(Clone, Copy, ValueEnum)]
enum PatternArg {
    /// Uniformly over the field.
    Uniform,
    /// The experiment scenes' Thomas cluster process along the row.
    Thomas,
}

#[derive(Args)]
struct FieldOptions {
    /// The field scene (.rhtp; a scene without [camera] is one cycle).
    scene: PathBuf,
    /// MPOI draws of the whole field.
    #[arg(long, default_value_t = 1)]
    samples: usize,
    /// Seed of the draws (each cycle's derives from it, the cycle and the
    /// sample).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Print the summary as one JSON object on stdout.
    #[arg(long)]
    json: bool,
    /// Write runs.csv and summary.csv into this folder.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Draw a strip of the row with both planners' paths and stops in the
    /// first sample (sample 0) of the run, axes in metres, as SVG.
    #[arg(long, value_name = "FILE")]
    svg: Option<PathBuf>,
    /// Solver time limit per plan in seconds: a plan stopped by it keeps its
    /// best stops and is counted as a limited plan in the output.
    #[arg(long, value_name = "SECONDS", default_value_t = DEFAULT_FIELD_PLAN_SECONDS)]
    time_limit: f64,
    /// Also write every cycle's own scene (the view's targets, its start and
    /// goal) as DIR/cycle-K.rhtp, to plan or export one view alone.
    #[arg(long, value_name = "DIR")]
    cycle_scenes: Option<PathBuf>,
    /// Coverage model (default: the scene's, itself `pose` by default:
    /// every stop's pose meets delta for its targets; `region-average`
    /// is the paper's).
    #[arg(long, value_enum)]
    coverage_model: Option<CoverageModelArg>,
    /// Run shard K of N only (K from 1, as Slurm's --array=1-N and GNU
    /// parallel's {#}): a contiguous chunk of the (cycle, sample) pairs in
    /// cycle order, written as DIR/shard-K-of-N.json into --out; `rhtp
    /// merge` writes the outputs.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
}

/// The default solver time limit of each plan of `rhtp field`, in seconds:
/// one hard camera view must not hold up a whole field (a plan it stops
/// keeps its best stops and is counted in the output).
const DEFAULT_FIELD_PLAN_SECONDS: f64 = 10.0;

/// The enumeration budget of every plan of `rhtp` (`plan`, `bench`,
/// `field`, `experiment`): unlimited. RHTP instances are paths with
/// probability targets, where the cardinality-bounded enumeration with its
/// walk bounds is complete and proves (or bounds at the time limit) in
/// little memory: a camera view needs two to four stops, and a whole row's
/// plan keeps improving its bound level by level. The branch-and-cut of a
/// scene of 1,000 to 3,000 regions needs hundreds of MB to 1.5 GB for its
/// formulation and does not close the gap (50 % on the 10 m row, against
/// the enumeration's 2 %).
const PLAN_ENUMERATION_BUDGET: u64 = u64::MAX;

#[derive(Clone, Copy, ValueEnum, PartialEq)]
enum SweepArg {
    /// Fig. 5: every scene, metrics against weed density.
    Density,
    /// Fig. 6: the density-5 scenes at TROI radii 0.15, 0.20, 0.25, 0.30 m.
    Radius,
    /// The camera-view study: generated rows (one per density) run as
    /// fields under cameras of several view lengths; energy and planning
    /// time per metre of row against view length (see papers/view-length.md).
    View,
}

#[derive(Clone, Copy, ValueEnum)]
enum PartitionArg {
    Paper,
    Levels,
}

#[derive(Clone, Copy, ValueEnum)]
enum CoverageModelArg {
    /// Each region counts its least cell probability: the plan's guarantee
    /// holds at the poses.
    Pose,
    /// Each region counts its average `P_ij` (the paper's eq. (10)).
    RegionAverage,
}

/// Reads a scene, with the partition rule and the coverage model of the
/// command line where they are given.
fn load(
    path: &Path,
    partition: Option<PartitionArg>,
    coverage_model: Option<CoverageModelArg>,
) -> Result<Scene> {
    Ok(with_overrides(
        Scene::from_file(path)?,
        partition,
        coverage_model,
    ))
}

/// The scene with the partition rule and the coverage model of the command
/// line where they are given.
fn with_overrides(
    scene: Scene,
    partition: Option<PartitionArg>,
    coverage_model: Option<CoverageModelArg>,
) -> Scene {
    let scene = match partition {
        None => scene,
        Some(PartitionArg::Paper) => scene.with_refinement(Refinement::Paper),
        Some(PartitionArg::Levels) => scene.with_refinement(Refinement::Levels),
    };
    match coverage_model {
        None => scene,
        Some(CoverageModelArg::Pose) => scene.with_coverage_model(CoverageModel::Pose),
        Some(CoverageModelArg::RegionAverage) => {
            scene.with_coverage_model(CoverageModel::RegionAverage)
        }
    }
}

fn print_plan(plan: &Plan, scene: &Scene) {
    println!(
        "scene {}: {} targets, partition {} ({} regions, {} slivers dropped, {:.1} cm2, {} kept for coverage)",
        plan.scene,
        scene.targets.len(),
        plan.refinement,
        plan.regions,
        plan.dropped_slivers.0,
        plan.dropped_slivers.1 * 1e4,
        plan.kept_slivers
    );
    println!(
        "start ({:.3}, {:.3}) -> {} -> goal ({:.3}, {:.3})",
        plan.start.x,
        plan.start.y,
        rhtp::draw::stops_phrase(plan.stops.len()),
        plan.goal.x,
        plan.goal.y
    );
    for (index, stop) in plan.stops.iter().enumerate() {
        let targets: Vec<String> = stop
            .targets
            .iter()
            .zip(&stop.region_minima)
            .zip(&stop.pose_probabilities)
            .map(|((&(target, region), &(_, least)), &(_, pose))| {
                format!("T{target} (region {region:.3}, least {least:.3}, pose {pose:.3})")
            })
            .collect();
        println!(
            "  stop {}: pose ({:.3}, {:.3}) in region Q{}: {}",
            index + 1,
            stop.pose.x,
            stop.pose.y,
            stop.region,
            targets.join(", ")
        );
    }
    let success: Vec<String> = plan
        .success
        .iter()
        .zip(&plan.pose_success)
        .zip(&plan.pose_meets_delta)
        .map(|((&(target, region), &(_, pose)), &(_, meets))| {
            let mark = if meets { "" } else { " < delta" };
            format!("T{target} {region:.3} ({pose:.3}{mark})")
        })
        .collect();
    println!(
        "success probability per target, by region P (at the poses): {}",
        success.join(", ")
    );
    let broken: Vec<String> = plan
        .pose_meets_delta
        .iter()
        .filter(|&&(_, meets)| !meets)
        .map(|&(target, _)| format!("T{target}"))
        .collect();
    println!(
        "coverage model {}: {}",
        plan.coverage_model,
        if broken.is_empty() {
            format!(
                "every target meets delta = {} at the poses (the promise holds)",
                scene.planning.delta
            )
        } else {
            format!(
                "{} of {} targets below delta = {} at the poses (the promise holds for the region averages only): {}",
                broken.len(),
                plan.pose_meets_delta.len(),
                scene.planning.delta,
                broken.join(", ")
            )
        }
    );
    println!(
        "path length {:.4} m, energy by eq. (2) {:.4}{}",
        plan.path_length,
        plan.energy,
        match plan.pose_search {
            PoseSearch::Shortest => "",
            PoseSearch::Greedy =>
                " (poses chosen greedily: the time limit cut the pose search short)",
        }
    );
    println!(
        "solver: {}{}, objective {:.6}, bound {}, gap {}",
        plan.status,
        plan.time_limit
            .map(|seconds| format!(" (time limit {seconds} s)"))
            .unwrap_or_default(),
        plan.objective,
        plan.bound
            .map(|bound| format!("{bound:.6}"))
            .unwrap_or_else(|| "none".into()),
        plan.gap
            .filter(|gap| gap.is_finite())
            .map(|gap| format!("{:.3}%", gap * 100.0))
            .unwrap_or_else(|| "unknown (no bound)".into())
    );
    let times = &plan.times;
    println!(
        "time: ptrm {:.2} ms, partition {:.2} ms, distances {:.2} ms, solve {:.2} ms, poses {:.2} ms, total {:.2} ms",
        times.ptrm * 1e3,
        times.partition * 1e3,
        times.distances * 1e3,
        times.solve * 1e3,
        times.poses * 1e3,
        times.total() * 1e3
    );
}

fn settings(time_limit: Option<f64>) -> Result<Settings> {
    let mut settings = Settings::default()
        .with_interrupt(interrupt())
        .with_enumeration_budget(PLAN_ENUMERATION_BUDGET);
    if let Some(seconds) = time_limit {
        let limit = Duration::try_from_secs_f64(seconds)
            .ok()
            .filter(|limit| !limit.is_zero());
        let Some(limit) = limit else {
            anyhow::bail!(
                "--time-limit {}: expected a positive number of seconds",
                covertour::error::display_number(seconds)
            );
        };
        settings = settings.with_time_limit(limit);
    }
    Ok(settings)
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Plan {
            scene,
            json,
            svg,
            png,
            partition,
            coverage_model,
            time_limit,
        } => {
            let started = Instant::now();
            let path = scene;
            let settings = settings(Some(time_limit))?;
            let scene = load(&path, partition, coverage_model)?;
            let deadline = Deadline::new(started, &settings);
            let cannot_plan = || format!("{}: cannot plan", path.display());
            let clock = Instant::now();
            let map = ReachabilityMap::initial(&scene, &deadline).with_context(cannot_plan)?;
            let ptrm_seconds = clock.elapsed().as_secs_f64();
            let request = Request::initial(&scene, &map);
            let built = build_instance(&request, &deadline).with_context(cannot_plan)?;
            let plan = plan_built(&request, &built, &settings, &deadline, ptrm_seconds)
                .with_context(cannot_plan)?;
            if svg.is_some() || png.is_some() {
                let drawing = rhtp::draw::scene_svg(&scene, &map, &built.partition, Some(&plan))?;
                if let Some(png_path) = &png {
                    let image = rhtp::draw::svg_to_png(&drawing)?;
                    std::fs::write(png_path, image)
                        .with_context(|| format!("cannot write {}", png_path.display()))?;
                }
                if let Some(svg_path) = &svg {
                    std::fs::write(svg_path, drawing)
                        .with_context(|| format!("cannot write {}", svg_path.display()))?;
                }
            }
            if json {
                println!("{}", serde_json::to_string_pretty(&plan)?);
            } else {
                print_plan(&plan, &scene);
            }
        }
        Command::Bench {
            scenes,
            repeat,
            partition,
            coverage_model,
            time_limit,
        } => {
            anyhow::ensure!(repeat >= 1, "--repeat {repeat}: expected at least 1");
            let settings = settings(time_limit)?;
            println!("| scene | targets | regions | stops | objective | status | ptrm ms | partition ms | distances ms | solve ms | poses ms | total ms |");
            println!("|---|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|");
            for path in scenes {
                let scene = load(&path, partition, coverage_model)?;
                let mut runs = Vec::with_capacity(repeat);
                for _ in 0..repeat {
                    let clock = Instant::now();
                    let deadline = Deadline::new(clock, &settings);
                    let cannot_plan = || format!("{}: cannot plan", path.display());
                    let map =
                        ReachabilityMap::initial(&scene, &deadline).with_context(cannot_plan)?;
                    let ptrm_seconds = clock.elapsed().as_secs_f64();
                    let plan = plan(
                        &Request::initial(&scene, &map),
                        &settings,
                        &deadline,
                        ptrm_seconds,
                    )
                    .with_context(cannot_plan)?;
                    runs.push(plan);
                }
                let median = |stage: fn(&Plan) -> f64| -> f64 {
                    let mut values: Vec<f64> = runs.iter().map(stage).collect();
                    values.sort_by(f64::total_cmp);
                    values[values.len() / 2] * 1e3
                };
                let last = &runs[runs.len() - 1];
                println!(
                    "| {} | {} | {} | {} | {:.6} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
                    scene.name,
                    scene.targets.len(),
                    last.regions,
                    last.stops.len(),
                    last.objective,
                    last.status,
                    median(|plan| plan.times.ptrm),
                    median(|plan| plan.times.partition),
                    median(|plan| plan.times.distances),
                    median(|plan| plan.times.solve),
                    median(|plan| plan.times.poses),
                    median(|plan| plan.times.total()),
                );
            }
            if let Some(peak) = peak_memory_mib() {
                println!("\npeak memory of this process (VmHWM): {peak:.1} MiB");
            }
        }
        Command::Experiment(options) => run_experiment(options)?,
        Command::GenerateField(options) => {
            let spec = rhtp::field::FieldSpec {
                length: options.length,
                width: options.width,
                density: options.density,
                pattern: match options.pattern {
                    PatternArg::Uniform => rhtp::field::FieldPattern::Uniform,
                    PatternArg::Thomas => rhtp::field::FieldPattern::Thomas,
                },
                seed: options.seed,
            };
            let layout = rhtp::field::RowLayout {
                rows: options.rows,
                spacing: options.row_spacing.unwrap_or(2.0 * options.width),
            };
            let mut scene = rhtp::field::generate_rows(&spec, layout)?;
            let mut rows = if layout.rows == 1 {
                String::new()
            } else {
                format!(
                    " --rows {} --row-spacing {}",
                    layout.rows, scene.field.row_spacing
                )
            };
            if options.crop_strips > 0 || options.obstacles > 0 {
                let obstacles = rhtp::field::FieldObstacles {
                    crop_strips: options.crop_strips,
                    strip_width: options.strip_width,
                    random: options.obstacles,
                    size: options.obstacle_size,
                };
                scene = rhtp::field::add_obstacles(scene, &obstacles, spec.seed)?;
                rows.push_str(&format!(
                    " --crop-strips {} --strip-width {} --obstacles {} --obstacle-size {}",
                    obstacles.crop_strips, obstacles.strip_width, obstacles.random, obstacles.size
                ));
            }
            let header = format!(
                "# Generated by `rhtp generate-field --length {} --width {} --density {} --pattern {}{rows} --seed {}`\n# ({} weeds; see docs/field.md).\n",
                spec.length,
                spec.width,
                spec.density,
                spec.pattern.name(),
                spec.seed,
                scene.targets.len()
            );
            let text = header + &scene.to_toml();
            // The file must read back as the scene it was made from.
            Scene::from_toml(&text, &options.output)?;
            covertour::io::write_atomically(&options.output, &text)
                .context("cannot write the field")?;
        }
        Command::Field(options) => run_field(options)?,
        Command::Merge(options) => run_merge(options)?,
        Command::GenerateScenes { output } => {
            std::fs::create_dir_all(&output)
                .with_context(|| format!("cannot create {}", output.display()))?;
            let scenes = rhtp::experiment::density_scenes();
            for (name, density, scene) in &scenes {
                let header = format!(
                    "# Generated by `rhtp generate-scenes`: {density} weeds per square metre, Thomas\n# process along the crop row (see rhtp::experiment).\n"
                );
                let path = output.join(format!("{name}.rhtp"));
                covertour::io::write_atomically(&path, &(header + &scene.to_toml()))
                    .context("cannot write the scene")?;
            }
            println!(
                "wrote {} scenes ({} to {} weeds per square metre) to {}",
                scenes.len(),
                scenes.first().map_or(0, |scene| scene.1),
                scenes.last().map_or(0, |scene| scene.1),
                output.display()
            );
        }
        Command::Export {
            scene,
            output,
            partition,
            coverage_model,
        } => {
            let path = scene;
            let scene = load(&path, partition, coverage_model)?;
            let deadline = Deadline::none();
            let cannot_build = || format!("{}: cannot build the instance", path.display());
            let map = ReachabilityMap::initial(&scene, &deadline).with_context(cannot_build)?;
            // The full matrix: the file holds every distance.
            let built = build_instance_with(
                &Request::initial(&scene, &map),
                &deadline,
                DistanceMode::Matrix,
            )
            .with_context(cannot_build)?;
            covertour::io::write_json_file(&built.instance, &output)?;
        }
    }
    Ok(())
}

#[derive(Args)]
struct ExperimentOptions {
    /// Which sweep.
    #[arg(value_enum)]
    sweep: SweepArg,
    /// MPOI draws per scene (default 1000; view: 3 draws of each row,
    /// rhtp::view::DEFAULT_SAMPLES).
    #[arg(long)]
    samples: Option<usize>,
    /// Experiment seed (draw seeds derive from it, the scene index and
    /// the sample index).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Output folder (a shard writes shard-K-of-N.json into it).
    #[arg(long, default_value = DEFAULT_EXPERIMENT_OUT)]
    out: PathBuf,
    /// The scene folder (default: the shipped instances/experiments; not
    /// of the view sweep, which generates its rows).
    #[arg(long)]
    scenes: Option<PathBuf>,
    /// View sweep: the camera view lengths in metres, comma-separated
    /// (default 0.65,1,1.5,2,3,4; each at least robot.reach_max, 0.65).
    #[arg(long, value_name = "METRES,...", value_delimiter = ',')]
    views: Option<Vec<f64>>,
    /// View sweep: weeds per square metre, one generated row each,
    /// comma-separated (default 1,2,3,4,5,6,7).
    #[arg(long, value_name = "D,...", value_delimiter = ',')]
    densities: Option<Vec<usize>>,
    /// View sweep: the length of every row in metres (default 12).
    #[arg(long, value_name = "METRES")]
    length: Option<f64>,
    /// RHTP's partition rule (default: each scene's, `levels`).
    #[arg(long, value_enum)]
    partition: Option<PartitionArg>,
    /// Coverage model (default: each scene's, `pose`:
    /// every stop's pose meets delta for its targets; `region-average`
    /// is the paper's).
    #[arg(long, value_enum)]
    coverage_model: Option<CoverageModelArg>,
    /// Solver time limit per plan in seconds (default: none; view: 5 s,
    /// rhtp::view::DEFAULT_PLAN_SECONDS). A plan it stops keeps its best
    /// stops and is counted; a run it leaves without a plan fails.
    #[arg(long, value_name = "SECONDS")]
    time_limit: Option<f64>,
    /// Run shard K of N only (K from 1, as Slurm's --array=1-N and GNU
    /// parallel's {#}): a contiguous chunk of the (scene, sample) pairs,
    /// written as OUT/shard-K-of-N.json; `rhtp merge` writes the outputs.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
}

/// The default output folder of `rhtp experiment` (and of `rhtp merge` of
/// experiment shards).
const DEFAULT_EXPERIMENT_OUT: &str = "experiment-out";

/// The default draws per scene of the density and radius sweeps.
const DEFAULT_EXPERIMENT_SAMPLES: usize = 1000;

#[derive(Args)]
struct MergeOptions {
    /// The shard files (shard-K-of-N.json), every K of 1..=N once, in any
    /// order.
    #[arg(required = true, value_name = "SHARD_FILES")]
    shards: Vec<PathBuf>,
    /// Output folder: runs.csv and summary.csv of a field (none without
    /// it); of an experiment also summary.md and the figure (default
    /// experiment-out).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Print a field's summary as one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

fn run_experiment(options: ExperimentOptions) -> Result<()> {
    use rhtp::experiment::{self, ExperimentScene};
    if options.sweep == SweepArg::View {
        return run_view(options);
    }
    for (given, option) in [
        (options.views.is_some(), "--views"),
        (options.densities.is_some(), "--densities"),
        (options.length.is_some(), "--length"),
    ] {
        anyhow::ensure!(!given, "{option}: an option of `rhtp experiment view` only");
    }
    let samples = options.samples.unwrap_or(DEFAULT_EXPERIMENT_SAMPLES);
    let shard = parse_shard(options.shard.as_deref())?;
    let folder = options
        .scenes
        .clone()
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("instances/experiments"));
    let mut files: Vec<PathBuf> = std::fs::read_dir(&folder)
        .with_context(|| format!("cannot read the scene folder {}", folder.display()))?
        .filter_map(|entry| entry.ok().map(|entry| entry.path()))
        .filter(|path| {
            path.extension()
                .is_some_and(|extension| extension == "rhtp")
        })
        .collect();
    files.sort();
    anyhow::ensure!(!files.is_empty(), "{}: no .rhtp scenes", folder.display());
    let mut scenes = Vec::new();
    for path in &files {
        let scene = load(path, options.partition, options.coverage_model)?;
        let density = experiment::scene_density(&scene);
        scenes.push(ExperimentScene { scene, density });
    }
    if options.sweep == SweepArg::Radius {
        let base: Vec<ExperimentScene> = scenes
            .into_iter()
            .filter(|entry| entry.density == 5)
            .collect();
        anyhow::ensure!(
            !base.is_empty(),
            "{}: no density-5 scenes for the radius sweep",
            folder.display()
        );
        scenes = experiment::radius_sweep(&base);
    }
    let solver = settings(options.time_limit)?;
    let simulation = rhtp::simulate::SimulationSettings {
        solver,
        ..Default::default()
    };
    let parameters = rhtp::shard::ExperimentParameters {
        sweep: match options.sweep {
            SweepArg::Density => experiment::Sweep::Density,
            SweepArg::Radius => experiment::Sweep::Radius,
            SweepArg::View => experiment::Sweep::View,
        },
        samples,
        seed: options.seed,
        time_limit: options.time_limit,
        partition: scenes[0].scene.planning.refinement,
        coverage_model: scenes[0].scene.planning.coverage_model,
        scenes: scenes.len(),
        scenes_fingerprint: rhtp::shard::scenes_fingerprint(&scenes),
        view: None,
    };
    let whole = shard.unwrap_or(Shard::WHOLE);
    let total = whole.chunk(scenes.len() * samples).len() as u64;
    let (records, seconds) = with_progress(options.threads, total, "runs", |progress| {
        experiment::run_shard(&scenes, samples, options.seed, whole, &simulation, progress)
    })?;
    finish_experiment(&parameters, &records, shard, &options.out, seconds, total)
}

/// Runs `work` on a pool of `threads` workers (default: all cores) under a
/// [`Progress`] of `items` items named `unit`, which `work` is handed to
/// count them; answers its result and its wall seconds.
fn with_progress<T: Send>(
    threads: Option<usize>,
    items: u64,
    unit: &'static str,
    work: impl FnOnce(&(dyn Fn() + Sync)) -> T + Send,
) -> Result<(T, f64)> {
    let pool = thread_pool(threads)?;
    let progress = Progress::new(items, unit)?;
    let clock = Instant::now();
    let result = pool.install(|| work(&|| progress.inc()));
    progress.finish();
    Ok((result, clock.elapsed().as_secs_f64()))
}

/// `rhtp experiment view`: the rows, their cameras and the runs of
/// [`rhtp::view`], written as the other sweeps are.
fn run_view(options: ExperimentOptions) -> Result<()> {
    use rhtp::view;
    anyhow::ensure!(
        options.scenes.is_none(),
        "--scenes: the view sweep generates its rows (--densities, --length)"
    );
    let shard = parse_shard(options.shard.as_deref())?;
    let samples = options.samples.unwrap_or(view::DEFAULT_SAMPLES);
    anyhow::ensure!(samples >= 1, "--samples {samples}: expected at least 1");
    let defaults = view::ViewStudy::default();
    let study = view::ViewStudy {
        view_lengths: options.views.unwrap_or(defaults.view_lengths),
        densities: options.densities.unwrap_or(defaults.densities),
        row_length: options.length.unwrap_or(defaults.row_length),
    };
    let (partition, coverage_model) = (options.partition, options.coverage_model);
    let fields = study.fields(options.seed, &|scene| {
        with_overrides(scene, partition, coverage_model)
    })?;
    let time_limit = options.time_limit.unwrap_or(view::DEFAULT_PLAN_SECONDS);
    let simulation = rhtp::simulate::SimulationSettings {
        solver: settings(Some(time_limit))?,
        ..Default::default()
    };
    let scenes = view::experiment_scenes(&fields);
    let parameters = rhtp::shard::ExperimentParameters {
        sweep: rhtp::experiment::Sweep::View,
        samples,
        seed: options.seed,
        time_limit: Some(time_limit),
        partition: scenes[0].scene.planning.refinement,
        coverage_model: scenes[0].scene.planning.coverage_model,
        scenes: scenes.len(),
        scenes_fingerprint: rhtp::shard::scenes_fingerprint(&scenes),
        view: Some(study),
    };
    let whole = shard.unwrap_or(Shard::WHOLE);
    let total = whole.chunk(scenes.len() * samples).len() as u64;
    let items = view::progress_items(&fields, samples, whole) as u64;
    let unit = "initial plans and cycle runs";
    let (records, seconds) = with_progress(options.threads, items, unit, |progress| {
        view::run_shard(&fields, samples, options.seed, whole, &simulation, progress)
    })?;
    finish_experiment(&parameters, &records, shard, &options.out, seconds, total)
}

/// After the runs of an experiment: its shard file, or its outputs.
fn finish_experiment(
    parameters: &rhtp::shard::ExperimentParameters,
    records: &[rhtp::experiment::RunRecord],
    shard: Option<Shard>,
    out: &Path,
    seconds: f64,
    total: u64,
) -> Result<()> {
    let interrupted = interrupt().is_raised();
    if let Some(shard) = shard {
        if interrupted {
            eprintln!(
                "interrupted: {} of the shard's {total} runs complete; the shard file holds complete runs only",
                records.len() / 2
            );
        }
        let study = rhtp::shard::Study::experiment(parameters.clone(), records);
        let file = ShardFile::new(shard, study, interrupted, seconds);
        return write_shard(out, &file, records.len() / 2, total);
    }
    report_experiment(parameters, records, out, seconds, interrupted)
}

/// `--shard K/N`, if given.
fn parse_shard(text: Option<&str>) -> Result<Option<Shard>> {
    Ok(text.map(str::parse).transpose()?)
}

/// Writes a shard's file into `folder` and says so on stdout.
fn write_shard(folder: &Path, file: &ShardFile, done: usize, pairs: u64) -> Result<()> {
    std::fs::create_dir_all(folder)
        .with_context(|| format!("cannot create {}", folder.display()))?;
    let path = folder.join(file.shard.file_name());
    covertour::io::write_atomically(&path, &(serde_json::to_string(file)? + "\n"))
        .context("cannot write the shard file")?;
    println!(
        "shard {} of the {}: {done} of its {pairs} pairs in {:.1} s; wrote {} (rhtp merge puts the shards together)",
        file.shard,
        file.study.kind(),
        file.seconds,
        path.display()
    );
    Ok(())
}

/// The outputs of an experiment run, unsharded or merged: runs.csv,
/// summary.csv, summary.md and the figure into `out`, the table and a
/// line of counts and timing on stdout.
fn report_experiment(
    parameters: &rhtp::shard::ExperimentParameters,
    records: &[rhtp::experiment::RunRecord],
    out: &Path,
    seconds: f64,
    interrupted: bool,
) -> Result<()> {
    use rhtp::experiment::{self, Planner, RunStatus};
    let total = parameters.scenes * parameters.samples;
    if interrupted {
        eprintln!(
            "interrupted: {} of {} runs complete; the outputs hold complete runs only",
            records.len() / 2,
            total
        );
    }
    let sweep = parameters.sweep;
    let (sweep_name, sweep_label) = (sweep.name(), sweep.label());
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let write = |name: &str, text: &str| -> Result<()> {
        let path = out.join(name);
        covertour::io::write_atomically(&path, text).context("cannot write the experiment's output")
    };
    let Some(value) = sweep.value() else {
        return report_view(parameters, records, &write, seconds);
    };
    let summary = experiment::summarise(records, value);
    write("runs.csv", &experiment::records_csv(records))?;
    write(
        "summary.csv",
        &experiment::summary_csv(&summary, sweep_name),
    )?;
    let markdown = experiment::summary_markdown(&summary, sweep_name);
    write("summary.md", &markdown)?;
    let title = format!(
        "RHTP vs Naive-CAPM against {sweep_name} ({} scenes x {} draws, partition {}, coverage model {})",
        parameters.scenes, parameters.samples, parameters.partition, parameters.coverage_model
    );
    let svg = experiment::plot_svg(&summary, sweep_label, &title)?;
    write(&format!("{sweep_name}.svg"), &svg)?;
    print!("{markdown}");
    let infeasible: std::collections::BTreeSet<&str> = records
        .iter()
        .filter(|record| record.status == RunStatus::Infeasible)
        .map(|record| record.scene.as_str())
        .collect();
    let capped = records
        .iter()
        .filter(|record| record.status == RunStatus::Capped)
        .count();
    let no_plan = records
        .iter()
        .filter(|record| record.status == RunStatus::NoPlan)
        .count();
    let plans: f64 = records
        .iter()
        .filter(|record| record.planner == Planner::Rhtp)
        .map(|record| record.outcome.planning_seconds)
        .sum();
    let replans: usize = records
        .iter()
        .filter(|record| record.planner == Planner::Rhtp)
        .map(|record| record.outcome.replans)
        .sum();
    println!(
        "\n{} runs in {seconds:.1} s ({:.3} ms per simulated run pair); RHTP replans {replans}, {:.3} ms per replan; scenes RHTP could not plan: {}{}; capped runs: {capped}; runs without a plan within the limits: {no_plan}",
        records.len(),
        seconds * 1e3 / (records.len() / 2).max(1) as f64,
        plans * 1e3 / replans.max(1) as f64,
        infeasible.len(),
        if infeasible.is_empty() {
            String::new()
        } else {
            format!(" ({})", infeasible.into_iter().collect::<Vec<_>>().join(", "))
        }
    );
    if let Some(peak) = peak_memory_mib() {
        println!("peak memory (VmHWM): {peak:.1} MiB");
    }
    Ok(())
}

/// The outputs of the view sweep (`write` puts a file into the output
/// folder): runs.csv, summary.csv, summary.md and view.svg, the table and
/// a line of counts, limits and timing on stdout.
fn report_view(
    parameters: &rhtp::shard::ExperimentParameters,
    records: &[rhtp::experiment::RunRecord],
    write: &dyn Fn(&str, &str) -> Result<()>,
    seconds: f64,
) -> Result<()> {
    use rhtp::experiment::{Planner, RunStatus};
    use rhtp::view;
    let study = parameters
        .view
        .as_ref()
        .context("the view sweep's parameters lack its view lengths and densities")?;
    // The rows again, as the runs made them (the shards' scenes, checked by
    // their fingerprint).
    let partition = parameters.partition;
    let coverage_model = parameters.coverage_model;
    let fields = study.fields(parameters.seed, &|scene| {
        scene
            .with_refinement(partition)
            .with_coverage_model(coverage_model)
    })?;
    let fingerprint = rhtp::shard::scenes_fingerprint(&view::experiment_scenes(&fields));
    anyhow::ensure!(
        fingerprint == parameters.scenes_fingerprint,
        "scenes_fingerprint = {}: expected {fingerprint}, the rows this version of rhtp generates for {study} seed {} (were the shards written by another version?)",
        parameters.scenes_fingerprint,
        parameters.seed
    );
    let rows = view::summarise(&fields, records);
    write("runs.csv", &view::runs_csv(&fields, records))?;
    write("summary.csv", &view::summary_csv(&rows))?;
    let markdown = view::summary_markdown(&rows);
    write("summary.md", &markdown)?;
    let time_limit = parameters
        .time_limit
        .map_or_else(|| "none".into(), |limit| format!("{limit} s"));
    let title = format!(
        "camera view length: {} m rows, {} draws, plan time limit {time_limit}, partition {}, coverage model {}",
        study.row_length, parameters.samples, parameters.partition, parameters.coverage_model
    );
    write("view.svg", &view::plot_svg(&rows, &title)?)?;
    print!("{markdown}");
    let rhtp: Vec<&rhtp::experiment::RunRecord> = records
        .iter()
        .filter(|record| record.planner == Planner::Rhtp)
        .collect();
    let count = |status: RunStatus| rhtp.iter().filter(|record| record.status == status).count();
    let limited_plans: usize = rhtp
        .iter()
        .filter(|record| record.status == RunStatus::Ok)
        .map(|record| record.outcome.limited_plans)
        .sum();
    println!(
        "\n{} cycle runs in {seconds:.1} s; RHTP plans stopped at the time limit of {time_limit} per plan (best stops kept, not proven optimal): {limited_plans}; RHTP runs failed: {} of {} (no plan within the limits {}, infeasible {}, capped {})",
        records.len(),
        rhtp.len() - count(RunStatus::Ok),
        rhtp.len(),
        count(RunStatus::NoPlan),
        count(RunStatus::Infeasible) + count(RunStatus::ReplanInfeasible),
        count(RunStatus::Capped),
    );
    if let Some(peak) = peak_memory_mib() {
        println!("peak memory (VmHWM): {peak:.1} MiB");
    }
    Ok(())
}

/// A rayon pool of `threads` workers (default: all cores).
fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(threads) = threads {
        anyhow::ensure!(threads >= 1, "--threads {threads}: expected at least 1");
        pool = pool.num_threads(threads);
    }
    Ok(pool.build()?)
}

/// Progress over `total` items (runs of an experiment, cycle runs of a
/// field), called from the worker threads.
///
/// On a terminal it is a bar drawn at once and redrawn four times a second,
/// whose estimate of the time left comes from the items finished so far
/// (their rate since the first one finished, so that the set-up before it
/// does not count) and is `--` until [`ETA_AFTER`] items have finished.
/// When stderr is not a terminal it prints plain lines instead: one at the
/// start, then one at each further tenth of the items or after
/// [`PLAIN_EVERY`] without one, whichever comes first.
struct Progress {
    bar: indicatif::ProgressBar,
    timing: std::sync::Arc<Timing>,
    plain: Option<std::sync::Mutex<PlainLines>>,
}

/// Items finished before the time left is estimated.
const ETA_AFTER: u64 = 4;
/// The longest pause between two plain progress lines with items
/// finishing.
const PLAIN_EVERY: Duration = Duration::from_secs(5);

struct Timing {
    unit: &'static str,
    total: u64,
    started: Instant,
    done: std::sync::atomic::AtomicU64,
    first: std::sync::OnceLock<Instant>,
}

impl Timing {
    /// The time left, once [`ETA_AFTER`] items have finished.
    fn left(&self, done: u64, now: Instant) -> Option<Duration> {
        let first = *self.first.get()?;
        estimate_left(done, self.total, now.saturating_duration_since(first))
    }
}

struct PlainLines {
    printed_at: Instant,
    tenths: u64,
}

/// The time left when `done` of `total` items have finished, `since_first`
/// after the first: the rate of the `done - 1` items since then, once at
/// least [`ETA_AFTER`] are done.
fn estimate_left(done: u64, total: u64, since_first: Duration) -> Option<Duration> {
    if done < ETA_AFTER.min(total.max(1)) || done < 2 {
        return None;
    }
    let per_item = since_first.as_secs_f64() / (done - 1) as f64;
    Some(Duration::from_secs_f64(
        per_item * total.saturating_sub(done) as f64,
    ))
}

/// `4 s`, `2 min 05 s`, `1 h 02 min`.
fn short_duration(duration: Duration) -> String {
    let seconds = duration.as_secs_f64().round() as u64;
    if seconds < 60 {
        format!("{seconds} s")
    } else if seconds < 3600 {
        format!("{} min {:02} s", seconds / 60, seconds % 60)
    } else {
        format!("{} h {:02} min", seconds / 3600, seconds % 3600 / 60)
    }
}

impl Progress {
    /// Progress over `total` items named `unit` (plural).
    fn new(total: u64, unit: &'static str) -> Result<Progress> {
        use std::io::IsTerminal;
        let timing = std::sync::Arc::new(Timing {
            unit,
            total,
            started: Instant::now(),
            done: Default::default(),
            first: Default::default(),
        });
        if !std::io::stderr().is_terminal() {
            let progress = Progress {
                bar: indicatif::ProgressBar::hidden(),
                timing,
                plain: Some(std::sync::Mutex::new(PlainLines {
                    printed_at: Instant::now(),
                    tenths: 0,
                })),
            };
            progress.print_line(0, Instant::now());
            return Ok(progress);
        }
        let bar = indicatif::ProgressBar::new(total);
        let eta_timing = timing.clone();
        bar.set_style(
            indicatif::ProgressStyle::with_template(&format!(
                "{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {unit}, eta {{left}}"
            ))?
            .with_key(
                "left",
                move |state: &indicatif::ProgressState, out: &mut dyn std::fmt::Write| {
                    let left = eta_timing.left(state.pos(), Instant::now());
                    let _ = out.write_str(&left.map_or_else(|| "--".into(), short_duration));
                },
            )
            .progress_chars("=> "),
        );
        bar.tick();
        bar.enable_steady_tick(Duration::from_millis(250));
        Ok(Progress {
            bar,
            timing,
            plain: None,
        })
    }

    /// One more item finished.
    fn inc(&self) {
        let now = Instant::now();
        let _ = self.timing.first.set(now);
        let done = self
            .timing
            .done
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed)
            + 1;
        self.bar.inc(1);
        let Some(plain) = &self.plain else { return };
        let Ok(mut lines) = plain.lock() else { return };
        let tenths = done * 10 / self.timing.total.max(1);
        if tenths > lines.tenths || now.duration_since(lines.printed_at) >= PLAIN_EVERY {
            lines.tenths = tenths;
            lines.printed_at = now;
            self.print_line(done, now);
        }
    }

    fn print_line(&self, done: u64, now: Instant) {
        let timing = &self.timing;
        eprintln!(
            "progress: {done}/{} {} ({:.0}%), {} elapsed, eta {}",
            timing.total,
            timing.unit,
            100.0 * done as f64 / timing.total.max(1) as f64,
            short_duration(now.duration_since(timing.started)),
            timing
                .left(done, now)
                .map_or_else(|| "--".into(), short_duration)
        );
    }

    /// Removes the bar (plain lines stay).
    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

fn run_field(options: FieldOptions) -> Result<()> {
    use rhtp::field;
    let shard = parse_shard(options.shard.as_deref())?;
    if let Some(shard) = shard {
        anyhow::ensure!(
            options.out.is_some(),
            "--shard {shard}: needs --out DIR, the folder of its shard file"
        );
        anyhow::ensure!(
            !options.json,
            "--shard {shard}: --json is the merged summary's (rhtp merge SHARD_FILES... --json)"
        );
        anyhow::ensure!(
            options.svg.is_none(),
            "--shard {shard}: --svg draws a whole run's first sample; run `rhtp field --svg` with --samples 1 for it"
        );
    }
    anyhow::ensure!(
        options.samples >= 1,
        "--samples {}: expected at least 1",
        options.samples
    );
    let scene = load(&options.scene, None, options.coverage_model)?;
    let simulation = rhtp::simulate::SimulationSettings {
        solver: settings(Some(options.time_limit))?,
        ..Default::default()
    };
    let cycles = field::cycles(&scene);
    if let Some(folder) = &options.cycle_scenes {
        std::fs::create_dir_all(folder)
            .with_context(|| format!("cannot create {}", folder.display()))?;
        for cycle in &cycles {
            let path = folder.join(format!("cycle-{}.rhtp", cycle.index));
            covertour::io::write_atomically(&path, &cycle.scene(&scene).to_toml())
                .context("cannot write a cycle's scene")?;
        }
    }
    let whole = shard.unwrap_or(Shard::WHOLE);
    let total = whole.chunk(cycles.len() * options.samples).len() as u64;
    // The strip draws sample 0.
    let traced = options.svg.is_some().then_some(0);
    let (field_run, seconds) = with_progress(options.threads, total, "cycle runs", |progress| {
        let (samples, seed) = (options.samples, options.seed);
        field::run_shard(&scene, samples, seed, whole, &simulation, progress, traced)
    })?;
    let interrupted = interrupt().is_raised();
    match (shard, &options.out) {
        (Some(shard), Some(folder)) => {
            if interrupted {
                eprintln!(
                    "interrupted: the shard file holds the {} samples whose every pair of the shard is complete",
                    field_run.samples.len()
                );
            }
            let parameters = rhtp::shard::FieldParameters {
                scene: scene.to_toml(),
                samples: options.samples,
                seed: options.seed,
                time_limit: options.time_limit,
            };
            let study = rhtp::shard::Study::field(parameters, &field_run);
            let file = ShardFile::new(shard, study, interrupted, seconds);
            write_shard(folder, &file, field_run.runs.len() / 2, total)
        }
        _ => {
            report_field(
                &scene,
                &field_run,
                options.out.as_deref(),
                options.json,
                seconds,
                interrupted,
            )?;
            if let Some(path) = &options.svg {
                let drawing = rhtp::draw::field_svg(&scene, &field_run)?;
                std::fs::write(path, drawing)
                    .with_context(|| format!("cannot write {}", path.display()))?;
            }
            Ok(())
        }
    }
}

/// The outputs of a field run, unsharded or merged: runs.csv and
/// summary.csv into `out`, the summary on stdout (as JSON with `json`).
fn report_field(
    scene: &Scene,
    field_run: &rhtp::field::FieldRun,
    out: Option<&Path>,
    json: bool,
    seconds: f64,
    interrupted: bool,
) -> Result<()> {
    use rhtp::field;
    if interrupted {
        eprintln!(
            "interrupted: {} of {} samples complete; the outputs hold complete samples only",
            field_run.samples.len(),
            field_run.samples_requested
        );
    }
    let summary = field::summarise(scene, field_run);
    if let Some(folder) = out {
        std::fs::create_dir_all(folder)
            .with_context(|| format!("cannot create {}", folder.display()))?;
        let write = |name: &str, text: &str| -> Result<()> {
            covertour::io::write_atomically(&folder.join(name), text)
                .context("cannot write the field's output")
        };
        write("runs.csv", &field::runs_csv(field_run))?;
        write("summary.csv", &field::summary_csv(&summary))?;
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print_field(&summary, seconds);
    }
    Ok(())
}

/// `rhtp merge`: reads the shard files, merges them and writes what the
/// unsharded command writes.
fn run_merge(options: MergeOptions) -> Result<()> {
    let mut files = Vec::with_capacity(options.shards.len());
    for path in &options.shards {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("{}: cannot read the shard file", path.display()))?;
        let file: ShardFile = serde_json::from_str(&text).with_context(|| {
            format!(
                "{}: not a shard file of {}",
                path.display(),
                rhtp::shard::SHARD_FORMAT
            )
        })?;
        files.push((path.clone(), file));
    }
    match rhtp::shard::merge(files)? {
        rhtp::shard::Merged::Field(merged) => report_field(
            &merged.scene,
            &merged.run,
            options.out.as_deref(),
            options.json,
            merged.seconds,
            merged.interrupted,
        ),
        rhtp::shard::Merged::Experiment(merged) => {
            anyhow::ensure!(
                !options.json,
                "--json: experiment shards have no JSON summary (their outputs go to --out)"
            );
            let out = options
                .out
                .unwrap_or_else(|| PathBuf::from(DEFAULT_EXPERIMENT_OUT));
            report_experiment(
                &merged.parameters,
                &merged.records,
                &out,
                merged.seconds,
                merged.interrupted,
            )
        }
    }
}

fn print_field(summary: &rhtp::field::FieldSummary, seconds: f64) {
    let cell = |estimate: rhtp::experiment::Estimate| {
        if !estimate.mean.is_finite() {
            "n/a".to_string()
        } else if estimate.half_width.is_finite() {
            format!("{:.3} ± {:.3}", estimate.mean, estimate.half_width)
        } else {
            format!("{:.3}", estimate.mean)
        }
    };
    println!(
        "field {}: {:.3} m of row{}, {} targets, {} cycles, {} of {} samples complete",
        summary.scene,
        summary.row_length,
        if summary.rows > 1 {
            format!(" in {} rows", summary.rows)
        } else {
            String::new()
        },
        summary.targets,
        summary.cycles,
        summary.samples,
        summary.samples_requested
    );
    println!("\n| cycle | targets | row (m) | RHTP energy | stops | path (m) | replans | plan (ms) | Naive energy | Naive stops |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for cycle in &summary.per_cycle {
        println!(
            "| {} | {} | {:.3} | {:.3} | {:.2} | {:.3} | {:.2} | {:.2} | {:.3} | {:.2} |",
            cycle.cycle,
            cycle.targets,
            cycle.row_length,
            cycle.rhtp.energy.mean,
            cycle.rhtp.stops.mean,
            cycle.rhtp.path_length.mean,
            cycle.rhtp.replans.mean,
            cycle.rhtp.plan_seconds.mean * 1e3,
            cycle.naive.energy.mean,
            cycle.naive.stops.mean
        );
    }
    if summary.rows > 1 {
        println!("\n| row | cycles | targets | row (m) | RHTP energy | stops | path (m) | plan (s) | Naive energy | Naive stops |");
        println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
        for row in &summary.per_row {
            println!(
                "| {} | {} | {} | {:.3} | {} | {} | {} | {} | {} | {} |",
                row.row,
                row.cycles,
                row.targets,
                row.row_length,
                cell(row.rhtp.energy),
                cell(row.rhtp.stops),
                cell(row.rhtp.path_length),
                cell(row.rhtp.plan_seconds),
                cell(row.naive.energy),
                cell(row.naive.stops)
            );
        }
        println!("(rows are run back and forth; a row's last cycle ends at the next row's start, so its energy holds the turn across the headland)");
    }
    println!("\n| planner | energy | stops | path (m) | replans | plan (s) | per cycle | per target | per metre | unflamed | failed runs |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for planner in [&summary.rhtp, &summary.naive] {
        println!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            planner.planner.legend(),
            cell(planner.total.energy),
            cell(planner.total.stops),
            cell(planner.total.path_length),
            cell(planner.total.replans),
            cell(planner.total.plan_seconds),
            cell(planner.energy_per_cycle),
            cell(planner.energy_per_target),
            cell(planner.energy_per_metre),
            planner.unflamed,
            planner.failed
        );
    }
    println!(
        "\n{} samples in {seconds:.2} s; totals are per pass of the field (sum of its cycles), intervals 95%",
        summary.samples
    );
    if summary.rhtp.limited_plans > 0 {
        println!(
            "{} RHTP plans stopped at the solver time limit (their best stops, not proven optimal; --time-limit to change it)",
            summary.rhtp.limited_plans
        );
    }
    if let Some(peak) = peak_memory_mib() {
        println!("peak memory (VmHWM): {peak:.1} MiB");
    }
}

/// The process's peak resident memory in MiB (Linux `VmHWM`), if known.
fn peak_memory_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|line| line.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            // The prefix of clap's own usage errors, and of `covertour`.
            eprintln!("error: {}", one_line(&error));
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_time_left_waits_for_a_few_items_and_ignores_the_set_up() {
        let second = Duration::from_secs(1);
        assert_eq!(estimate_left(0, 100, second), None);
        assert_eq!(estimate_left(ETA_AFTER - 1, 100, second), None);
        // 4 done, 3 of them in the 3 s since the first: 1 s each, 96 left.
        assert_eq!(
            estimate_left(4, 100, 3 * second),
            Some(Duration::from_secs(96))
        );
        assert_eq!(estimate_left(100, 100, 3 * second), Some(Duration::ZERO));
        assert_eq!(estimate_left(1, 1, second), None);
    }

    #[test]
    fn durations_read_short() {
        assert_eq!(short_duration(Duration::from_millis(4_400)), "4 s");
        assert_eq!(short_duration(Duration::from_secs(125)), "2 min 05 s");
        assert_eq!(short_duration(Duration::from_secs(3_720)), "1 h 02 min");
    }
}
