//! The `covertour` command: solve and benchmark instance files, generate
//! random instances, export an instance as a MILP.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Context, Result};

#[path = "shared/errors.rs"]
mod errors;
use clap::{Args, Parser, Subcommand, ValueEnum};
use covertour::generate::{generate, GeneratedRoute, GeneratorConfig};
use covertour::io::milp::{build_milp, write_milp_file, MilpFormat};
use covertour::settings::{Backend, Branching, CutPolicy, NodeSelection, Settings, Verbosity};
use covertour::{io, Solution};
use errors::{interrupt, one_line};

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
        /// Write the route to this file: a TSPLIB TOUR file (1-based ids,
        /// -1 terminated) for TSPLIB and GTSPLIB inputs, a covertour-route/1
        /// JSON file (0-based node indices) for covertour/1 inputs.
        #[arg(long, value_name = "OUT")]
        tour: Option<PathBuf>,
    },
    /// Run a matrix of strategies over instance files: a markdown table per
    /// run and shifted geometric means per strategy on stdout, optionally a
    /// CSV. Each strategy axis takes a comma-separated list of values to
    /// sweep; by default only the default strategy runs.
    Bench {
        /// The instance files.
        files: Vec<PathBuf>,
        #[command(flatten)]
        options: bench::BenchOptions,
    },
    /// Write a random instance (covertour/1 JSON) from the seeded generator.
    Generate {
        /// Number of candidate nodes.
        #[arg(long)]
        nodes: usize,
        /// Number of probability targets.
        #[arg(long, default_value_t = 5)]
        targets: usize,
        /// Probability that a node covers a given target, in (0, 1].
        #[arg(long, default_value_t = 0.3)]
        density: f64,
        /// Route kind: a path from node 0 to the last node, a tour through
        /// depot 0, or a free tour.
        #[arg(long, value_enum, default_value = "path")]
        kind: KindArg,
        /// Seed (the same arguments give the same instance).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output file.
        #[arg(short, long, value_name = "FILE.json")]
        output: PathBuf,
    },
    /// Write a compact MILP of an instance (single-commodity-flow
    /// connectivity) in LP or MPS format, for other MILP solvers.
    Export {
        /// The instance file.
        file: PathBuf,
        /// Output format.
        #[arg(long, value_enum, default_value = "lp")]
        format: FormatArg,
        /// Output file.
        #[arg(short, long, value_name = "OUT")]
        output: PathBuf,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum KindArg {
    Path,
    Tour,
    Free,
}

#[derive(Clone, Copy, ValueEnum)]
enum FormatArg {
    /// CPLEX LP text of the MILP.
    Lp,
    /// Free MPS text of the MILP.
    Mps,
    /// The instance itself as covertour/1 JSON with every distance written
    /// out as a matrix (for tools that do not implement the TSPLIB rules).
    Json,
}

#[path = "covertour/bench.rs"]
mod bench;

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum NodeSelectionArg {
    BestBound,
    DepthFirst,
    BestEstimate,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum BranchingArg {
    MostFractional,
    Pseudocost,
    Reliability,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum BackendArg {
    Simplex,
    InteriorPoint,
    DualSimplex,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum CutPolicyArg {
    RootOnly,
    EveryNode,
}

/// Limits shared by `solve` and `bench` (per run).
#[derive(Args, Clone)]
struct LimitOptions {
    /// Wall-clock limit in seconds (default: none).
    #[arg(long, value_name = "SECONDS")]
    time_limit: Option<f64>,
    /// Limit on branch-and-bound nodes (default: none).
    #[arg(long)]
    node_limit: Option<u64>,
    /// Stop at this relative gap (default 0: prove optimality).
    #[arg(long, default_value_t = 0.0)]
    gap: f64,
    /// Stop when the process's resident memory exceeds this many MiB
    /// (default: none; Linux only).
    #[arg(long, value_name = "MIB")]
    memory_limit: Option<u64>,
}

impl LimitOptions {
    /// Applies the limits to settings.
    fn apply(&self, mut settings: Settings) -> Result<Settings> {
        settings = settings
            .with_gap_limit(self.gap)
            .with_interrupt(interrupt());
        if let Some(seconds) = self.time_limit {
            let limit = Duration::try_from_secs_f64(seconds)
                .with_context(|| format!("--time-limit {seconds} is not a valid duration"))?;
            settings = settings.with_time_limit(limit);
        }
        if let Some(limit) = self.node_limit {
            settings = settings.with_node_limit(limit);
        }
        if let Some(mebibytes) = self.memory_limit {
            settings = settings.with_memory_limit(mebibytes.saturating_mul(1 << 20));
        }
        settings.validate()?;
        Ok(settings)
    }
}

#[derive(Args, Clone)]
struct SolveOptions {
    #[command(flatten)]
    limits: LimitOptions,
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
    /// Do not try the cardinality-bounded enumeration before branch-and-cut.
    #[arg(long)]
    no_enumeration: bool,
    /// Work units allowed for the cardinality-bounded enumeration (one per
    /// search step or route costed; default: the solver's, about a second).
    #[arg(long, value_name = "UNITS", conflicts_with = "no_enumeration")]
    enumeration_budget: Option<u64>,
    /// The enumeration visits subsets only of routes with at most this many
    /// nodes, 1 to 20 (default 10); paths and depot tours with probability
    /// targets go on past it with walk bounds.
    #[arg(long, value_name = "NODES", conflicts_with = "no_enumeration")]
    enumeration_route_nodes: Option<usize>,
    /// Switch to the next relaxation backend after this many unreliable
    /// answers in a row (0: never switch).
    #[arg(long, value_name = "ANSWERS", default_value_t = 3)]
    unreliable_fallback: u32,
    /// Let the search's path depend on the clock only through the time
    /// limit, so that runs repeat exactly (the enumeration's probe before
    /// the heuristics then has only its work budget, not also 20 ms).
    #[arg(long)]
    deterministic: bool,
}

impl SolveOptions {
    fn settings(&self) -> Result<Settings> {
        let strategy = bench::Strategy {
            node_selection: self.node_selection,
            branching: self.branching,
            backend: self.backend,
            cut_policy: self.cut_policy,
            fractional_cuts: !self.no_fractional_cuts,
            heuristics: !self.no_heuristics,
            enumeration: !self.no_enumeration,
        };
        let mut settings = strategy
            .settings()
            .with_unreliable_fallback(self.unreliable_fallback)
            .with_deterministic(self.deterministic);
        if let Some(budget) = self.enumeration_budget {
            settings = settings.with_enumeration_budget(budget);
        }
        if let Some(nodes) = self.enumeration_route_nodes {
            settings = settings.with_enumeration_route_nodes(nodes);
        }
        self.limits.apply(settings)
    }
}

impl NodeSelectionArg {
    fn setting(self) -> NodeSelection {
        match self {
            NodeSelectionArg::BestBound => NodeSelection::BestBound,
            NodeSelectionArg::DepthFirst => NodeSelection::DepthFirst,
            NodeSelectionArg::BestEstimate => NodeSelection::BestEstimate,
        }
    }
}

impl BranchingArg {
    fn setting(self) -> Branching {
        match self {
            BranchingArg::MostFractional => Branching::MostFractional,
            BranchingArg::Pseudocost => Branching::Pseudocost,
            BranchingArg::Reliability => Branching::Reliability,
        }
    }
}

impl BackendArg {
    fn setting(self) -> Backend {
        match self {
            BackendArg::Simplex => Backend::Simplex,
            BackendArg::InteriorPoint => Backend::InteriorPoint,
            BackendArg::DualSimplex => Backend::DualSimplex,
        }
    }
}

impl CutPolicyArg {
    fn setting(self) -> CutPolicy {
        match self {
            CutPolicyArg::RootOnly => CutPolicy::RootOnly,
            CutPolicyArg::EveryNode => CutPolicy::EveryNode,
        }
    }
}

/// The name clap gives a value (`best-bound`), for labels.
fn value_name<T: ValueEnum>(value: &T) -> String {
    value
        .to_possible_value()
        .map(|possible| possible.get_name().to_string())
        .unwrap_or_default()
}

fn solve_file(
    file: &std::path::Path,
    settings: &Settings,
) -> Result<(covertour::Instance, Solution, io::FileFormat)> {
    let instance = io::read_instance_file(file)?;
    let text = io::read_text_bounded(file, io::MAX_FILE_BYTES).unwrap_or_default();
    let format = io::detect_format(file, &text).unwrap_or(io::FileFormat::Json);
    let solution = covertour::solve(&instance, settings)?;
    Ok((instance, solution, format))
}

/// The route of a solution as a file: a TSPLIB TOUR file (1-based node
/// ids, `-1` terminated) for TSPLIB and GTSPLIB inputs, a small
/// covertour-route/1 JSON object for covertour/1 inputs.
fn route_file(
    instance: &covertour::Instance,
    solution: &Solution,
    format: io::FileFormat,
    source: &std::path::Path,
) -> String {
    let objective = solution.objective.map_or("none".into(), shown_value);
    match format {
        io::FileFormat::Json => {
            let document = serde_json::json!({
                "format": "covertour-route/1",
                "instance": instance.name(),
                "status": solution.status.to_string(),
                "objective": solution.objective,
                "route": solution.route,
            });
            format!("{document:#}\n")
        }
        _ => {
            let mut text = format!(
                "NAME : {}.tour\nCOMMENT : covertour on {}, {}, objective {objective}\nTYPE : TOUR\nDIMENSION : {}\nTOUR_SECTION\n",
                instance.name(),
                source.display(),
                solution.status,
                solution.route.len()
            );
            for node in &solution.route {
                text.push_str(&format!("{}\n", node + 1));
            }
            text.push_str("-1\nEOF\n");
            text
        }
    }
}

/// The same instance with its distances as an explicit matrix.
fn with_explicit_matrix(instance: &covertour::Instance) -> Result<covertour::Instance> {
    let rows = instance.distance_matrix();
    Ok(covertour::Instance::new(
        instance.name(),
        instance.route(),
        instance.nodes().to_vec(),
        covertour::model::Distances::Matrix(rows),
        instance.travel_weight(),
        instance.targets().to_vec(),
    )?)
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Solve {
            file,
            options,
            json,
            quiet,
            tour,
        } => {
            let mut settings = options.settings()?;
            if !json && !quiet {
                settings = settings.with_verbosity(Verbosity::Normal);
            }
            let (instance, solution, format) = solve_file(&file, &settings)?;
            // TSPLIB and GTSPLIB number their nodes from 1, covertour/1 from 0.
            let first_id = match format {
                io::FileFormat::Json => 0,
                _ => 1,
            };
            if let Some(path) = &tour {
                io::write_atomically(path, &route_file(&instance, &solution, format, &file))
                    .with_context(|| format!("cannot write the route to {}", path.display()))?;
            }
            if json {
                println!("{}", serde_json::to_string_pretty(&solution)?);
            } else {
                println!("instance   {}", instance.name());
                println!("status     {}", solution.status);
                match solution.objective {
                    Some(objective) => println!("objective  {}", shown_value(objective)),
                    None => println!("objective  none"),
                }
                println!("bound      {}", shown_value(solution.bound));
                println!(
                    "gap        {}",
                    solution
                        .gap
                        .map_or("none".into(), |gap| format!("{:.4}%", 100.0 * gap))
                );
                let ids: Vec<String> = solution
                    .route
                    .iter()
                    .map(|node| (node + first_id).to_string())
                    .collect();
                println!(
                    "route      {} ({}-based node ids)",
                    if ids.is_empty() {
                        "none".into()
                    } else {
                        ids.join(" ")
                    },
                    first_id
                );
                println!(
                    "nodes {}  lp solves {}  time {:.3} s",
                    solution.stats.nodes, solution.stats.lp_solves, solution.stats.time_seconds
                );
                let stats = &solution.stats;
                if stats.unreliable_solves + stats.unreliable_probes > 0 {
                    println!(
                        "unreliable relaxations: {} solves, {} probes",
                        stats.unreliable_solves, stats.unreliable_probes
                    );
                }
                for switch in &stats.backend_switches {
                    println!(
                        "backend switch at node {}: {} -> {}",
                        switch.node, switch.from, switch.to
                    );
                }
            }
        }
        Command::Bench { files, options } => bench::run(&files, &options)?,
        Command::Generate {
            nodes,
            targets,
            density,
            kind,
            seed,
            output,
        } => {
            let config = GeneratorConfig {
                nodes,
                targets,
                density,
                route: match kind {
                    KindArg::Path => GeneratedRoute::Path,
                    KindArg::Tour => GeneratedRoute::Tour,
                    KindArg::Free => GeneratedRoute::Free,
                },
                seed,
            };
            let instance = generate(&config)?;
            io::write_json_file(&instance, &output)?;
        }
        Command::Export {
            file,
            format,
            output,
        } => {
            let instance = io::read_instance_file(&file)?;
            let format = match format {
                FormatArg::Lp => MilpFormat::Lp,
                FormatArg::Mps => MilpFormat::Mps,
                FormatArg::Json => {
                    io::write_json_file(&with_explicit_matrix(&instance)?, &output)?;
                    return Ok(());
                }
            };
            write_milp_file(&build_milp(&instance), format, &output)?;
        }
    }
    Ok(())
}

/// An objective or bound for the text output: nine decimals, or nine
/// significant digits in scientific notation from 1e15 on (not hundreds of
/// digits for a huge value).
fn shown_value(value: f64) -> String {
    if value.is_finite() && value.abs() >= 1e15 {
        format!("{value:.9e}")
    } else {
        format!("{value:.9}")
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            // The prefix of clap's own usage errors, and of `rhtp`.
            eprintln!("error: {}", one_line(&error));
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn huge_values_are_shown_in_scientific_notation() {
        assert_eq!(shown_value(1.5), "1.500000000");
        assert_eq!(shown_value(2e300), "2.000000000e300");
        assert_eq!(shown_value(-3e15), "-3.000000000e15");
        assert_eq!(shown_value(f64::INFINITY), "inf");
    }

    #[test]
    fn one_line_leaves_out_causes_the_message_already_shows() {
        let error = anyhow::Error::new(std::io::Error::other("disk on fire"))
            .context("data.json: disk on fire")
            .context("cannot solve");
        assert_eq!(one_line(&error), "cannot solve: data.json: disk on fire");
    }
}
