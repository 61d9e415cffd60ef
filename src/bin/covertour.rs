//! The `covertour` command: solve and benchmark instance files.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use covertour::settings::{Backend, Branching, CutPolicy, NodeSelection, Settings, Verbosity};
use covertour::{io, Solution};

/// Exact branch-and-cut for probabilistic set cover with an embedded TSP.
#[derive(Parser)]
#[command(name = "covertour", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Solve one instance file (covertour/1 JSON, TSPLIB .tsp or GTSPLIB .gtsp).
    Solve {
        /// The instance file.
        file: PathBuf,
        #[command(flatten)]
        options: SolveOptions,
        /// Print the solution as JSON on stdout (and no log).
        #[arg(long)]
        json: bool,
        /// No solve log on stderr.
        #[arg(long)]
        quiet: bool,
    },
    /// Solve several instance files and print a table: instance, nodes,
    /// status, objective, root gap, time.
    Bench {
        /// The instance files.
        files: Vec<PathBuf>,
        #[command(flatten)]
        options: SolveOptions,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum NodeSelectionArg {
    BestBound,
    DepthFirst,
    BestEstimate,
}

#[derive(Clone, Copy, ValueEnum)]
enum BranchingArg {
    MostFractional,
    Pseudocost,
    Reliability,
}

#[derive(Clone, Copy, ValueEnum)]
enum BackendArg {
    Simplex,
    InteriorPoint,
    DualSimplex,
}

#[derive(Clone, Copy, ValueEnum)]
enum CutPolicyArg {
    RootOnly,
    EveryNode,
}

#[derive(Args, Clone)]
struct SolveOptions {
    /// Wall-clock limit in seconds (default: none).
    #[arg(long, value_name = "SECONDS")]
    time_limit: Option<f64>,
    /// Limit on branch-and-bound nodes (default: none).
    #[arg(long)]
    node_limit: Option<u64>,
    /// Stop at this relative gap (default 0: prove optimality).
    #[arg(long, default_value_t = 0.0)]
    gap: f64,
    /// Node selection.
    #[arg(long, value_enum, default_value = "best-estimate")]
    node_selection: NodeSelectionArg,
    /// Branching rule.
    #[arg(long, value_enum, default_value = "reliability")]
    branching: BranchingArg,
    /// Relaxation backend.
    #[arg(long, value_enum, default_value = "dual-simplex")]
    backend: BackendArg,
    /// Where fractional subtour cuts are separated.
    #[arg(long, value_enum, default_value = "every-node")]
    cut_policy: CutPolicyArg,
    /// Do not separate fractional points by minimum cuts.
    #[arg(long)]
    no_fractional_cuts: bool,
    /// Do not run primal heuristics.
    #[arg(long)]
    no_heuristics: bool,
}

impl SolveOptions {
    fn settings(&self) -> Result<Settings> {
        let mut settings = Settings::default()
            .with_gap_limit(self.gap)
            .with_node_selection(match self.node_selection {
                NodeSelectionArg::BestBound => NodeSelection::BestBound,
                NodeSelectionArg::DepthFirst => NodeSelection::DepthFirst,
                NodeSelectionArg::BestEstimate => NodeSelection::BestEstimate,
            })
            .with_branching(match self.branching {
                BranchingArg::MostFractional => Branching::MostFractional,
                BranchingArg::Pseudocost => Branching::Pseudocost,
                BranchingArg::Reliability => Branching::Reliability,
            })
            .with_backend(match self.backend {
                BackendArg::Simplex => Backend::Simplex,
                BackendArg::InteriorPoint => Backend::InteriorPoint,
                BackendArg::DualSimplex => Backend::DualSimplex,
            })
            .with_cut_policy(match self.cut_policy {
                CutPolicyArg::RootOnly => CutPolicy::RootOnly,
                CutPolicyArg::EveryNode => CutPolicy::EveryNode,
            })
            .with_fractional_separation(!self.no_fractional_cuts)
            .with_heuristics(!self.no_heuristics);
        if let Some(seconds) = self.time_limit {
            let limit = Duration::try_from_secs_f64(seconds)
                .with_context(|| format!("--time-limit {seconds} is not a valid duration"))?;
            settings = settings.with_time_limit(limit);
        }
        if let Some(limit) = self.node_limit {
            settings = settings.with_node_limit(limit);
        }
        settings.validate()?;
        Ok(settings)
    }
}

fn solve_file(
    file: &std::path::Path,
    settings: &Settings,
) -> Result<(covertour::Instance, Solution)> {
    let instance = io::read_instance_file(file)?;
    let solution = covertour::solve(&instance, settings)?;
    Ok((instance, solution))
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Solve {
            file,
            options,
            json,
            quiet,
        } => {
            let mut settings = options.settings()?;
            if !json && !quiet {
                settings = settings.with_verbosity(Verbosity::Normal);
            }
            let (instance, solution) = solve_file(&file, &settings)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&solution)?);
            } else {
                println!("instance   {}", instance.name());
                println!("status     {:?}", solution.status);
                match solution.objective {
                    Some(objective) => println!("objective  {objective:.9}"),
                    None => println!("objective  none"),
                }
                println!("bound      {:.9}", solution.bound);
                println!("route      {:?}", solution.route);
                println!(
                    "nodes {}  lp solves {}  time {:.3} s",
                    solution.stats.nodes, solution.stats.lp_solves, solution.stats.time_seconds
                );
            }
        }
        Command::Bench { files, options } => {
            let settings = options.settings()?;
            println!("| instance | nodes | status | objective | root gap | B&B nodes | time (s) |");
            println!("|---|---:|---|---:|---:|---:|---:|");
            for file in &files {
                let (instance, solution) = solve_file(file, &settings)?;
                let objective = solution.objective.unwrap_or(f64::NAN);
                let root_gap =
                    covertour::solution::relative_gap(objective, solution.stats.root_bound);
                let label = file.file_stem().map_or_else(
                    || instance.name().to_string(),
                    |stem| stem.to_string_lossy().into_owned(),
                );
                println!(
                    "| {} | {} | {:?} | {:.6} | {:.4}% | {} | {:.3} |",
                    label,
                    instance.node_count(),
                    solution.status,
                    objective,
                    100.0 * root_gap,
                    solution.stats.nodes,
                    solution.stats.time_seconds
                );
            }
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error:#}");
            ExitCode::FAILURE
        }
    }
}
