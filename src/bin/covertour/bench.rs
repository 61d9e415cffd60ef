//! `covertour bench`: a matrix of strategies over instance files, a markdown
//! table per run and per strategy, and a CSV.
//!
//! Every run is deterministic given its settings except for the time columns
//! (`time_s`, `time_to_best_s`, `primal_integral`): when no time limit is
//! reached, the same command gives the same CSV apart from them.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use clap::{Args, ValueEnum};
use covertour::settings::Settings;
use covertour::solution::relative_gap;
use covertour::{io, Instance, Solution, Status};

use super::{value_name, BackendArg, BranchingArg, CutPolicyArg, LimitOptions, NodeSelectionArg};

/// Shift of the shifted geometric mean of times (and of primal integrals),
/// in seconds.
pub const TIME_SHIFT: f64 = 1.0;

/// Shift of the shifted geometric mean of node counts.
pub const NODE_SHIFT: f64 = 10.0;

/// On or off, for the boolean strategy axes.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Switch {
    /// Enabled.
    On,
    /// Disabled.
    Off,
}

/// The options of `covertour bench`.
#[derive(Args, Clone)]
pub struct BenchOptions {
    #[command(flatten)]
    limits: LimitOptions,
    /// Node selections to sweep (comma-separated).
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "best-estimate"
    )]
    node_selection: Vec<NodeSelectionArg>,
    /// Branching rules to sweep (comma-separated).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "reliability")]
    branching: Vec<BranchingArg>,
    /// Relaxation backends to sweep (comma-separated).
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "dual-simplex"
    )]
    backend: Vec<BackendArg>,
    /// Cut policies to sweep (comma-separated).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "every-node")]
    cut_policy: Vec<CutPolicyArg>,
    /// Fractional separation settings to sweep (`on`, `off` or `on,off`).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "on")]
    fractional_cuts: Vec<Switch>,
    /// Heuristics settings to sweep (`on`, `off` or `on,off`).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "on")]
    heuristics: Vec<Switch>,
    /// Cardinality-bounded enumeration settings to sweep (`on`, `off` or
    /// `on,off`).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "on")]
    enumeration: Vec<Switch>,
    /// Same as `--enumeration off`.
    #[arg(long)]
    no_enumeration: bool,
    /// Same as `--fractional-cuts off`.
    #[arg(long)]
    no_fractional_cuts: bool,
    /// Same as `--heuristics off`.
    #[arg(long)]
    no_heuristics: bool,
    /// Sweep every value of every axis (3 x 3 x 3 x 2 x 2 x 2 x 2 = 432
    /// strategies), whatever the axis options say.
    #[arg(long)]
    full_matrix: bool,
    /// Write one CSV row per run to this file (through a temporary file that
    /// is renamed into place).
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
}

/// One point of the strategy matrix.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct Strategy {
    /// Node selection.
    pub node_selection: NodeSelectionArg,
    /// Branching rule.
    pub branching: BranchingArg,
    /// Relaxation backend.
    pub backend: BackendArg,
    /// Cut policy.
    pub cut_policy: CutPolicyArg,
    /// Fractional separation.
    pub fractional_cuts: bool,
    /// Primal heuristics.
    pub heuristics: bool,
    /// The cardinality-bounded enumeration before branch-and-cut.
    pub enumeration: bool,
}

impl Strategy {
    /// The settings of this strategy (no limits).
    pub fn settings(&self) -> Settings {
        Settings::default()
            .with_node_selection(self.node_selection.setting())
            .with_branching(self.branching.setting())
            .with_backend(self.backend.setting())
            .with_cut_policy(self.cut_policy.setting())
            .with_fractional_separation(self.fractional_cuts)
            .with_heuristics(self.heuristics)
            .with_enumeration_budget(if self.enumeration {
                Settings::default().enumeration_budget
            } else {
                0
            })
    }

    /// A label such as
    /// `best-estimate/reliability/dual-simplex/every-node/frac/heur/enum`.
    pub fn label(&self) -> String {
        format!(
            "{}/{}/{}/{}/{}/{}/{}",
            value_name(&self.node_selection),
            value_name(&self.branching),
            value_name(&self.backend),
            value_name(&self.cut_policy),
            if self.fractional_cuts {
                "frac"
            } else {
                "no-frac"
            },
            if self.heuristics { "heur" } else { "no-heur" },
            if self.enumeration { "enum" } else { "no-enum" },
        )
    }
}

impl BenchOptions {
    /// The strategies to run, in a fixed order (the axes nested as listed).
    fn strategies(&self) -> Vec<Strategy> {
        let all = |switches: &[Switch]| -> Vec<bool> {
            let values: Vec<bool> = switches
                .iter()
                .map(|&switch| switch == Switch::On)
                .collect();
            dedup(&values)
        };
        let enumerations = if self.full_matrix {
            vec![true, false]
        } else if self.no_enumeration {
            vec![false]
        } else {
            all(&self.enumeration)
        };
        let (selections, branchings, backends, policies, fractional, heuristics) =
            if self.full_matrix {
                (
                    NodeSelectionArg::value_variants().to_vec(),
                    BranchingArg::value_variants().to_vec(),
                    BackendArg::value_variants().to_vec(),
                    CutPolicyArg::value_variants().to_vec(),
                    vec![true, false],
                    vec![true, false],
                )
            } else {
                (
                    dedup(&self.node_selection),
                    dedup(&self.branching),
                    dedup(&self.backend),
                    dedup(&self.cut_policy),
                    if self.no_fractional_cuts {
                        vec![false]
                    } else {
                        all(&self.fractional_cuts)
                    },
                    if self.no_heuristics {
                        vec![false]
                    } else {
                        all(&self.heuristics)
                    },
                )
            };
        let mut strategies = Vec::new();
        for &node_selection in &selections {
            for &branching in &branchings {
                for &backend in &backends {
                    for &cut_policy in &policies {
                        for &fractional_cuts in &fractional {
                            for &heuristics in &heuristics {
                                for &enumeration in &enumerations {
                                    strategies.push(Strategy {
                                        node_selection,
                                        branching,
                                        backend,
                                        cut_policy,
                                        fractional_cuts,
                                        heuristics,
                                        enumeration,
                                    });
                                }
                            }
                        }
                    }
                }
            }
        }
        strategies
    }
}

/// The values in their first-seen order, repeats dropped.
fn dedup<T: Copy + PartialEq>(values: &[T]) -> Vec<T> {
    let mut unique = Vec::new();
    for &value in values {
        if !unique.contains(&value) {
            unique.push(value);
        }
    }
    unique
}

/// One run: an instance under one strategy.
struct Run {
    label: String,
    node_count: usize,
    strategy: Strategy,
    solution: Solution,
}

impl Run {
    fn cuts(&self) -> u64 {
        let stats = &self.solution.stats;
        stats.cuts_subtour_integer
            + stats.cuts_subtour_fractional
            + stats.cuts_coverage
            + stats.cuts_node_cluster
            + stats.cuts_blossom
    }

    fn root_gap(&self) -> Option<f64> {
        self.solution
            .objective
            .map(|objective| relative_gap(objective, self.solution.stats.root_bound))
    }
}

/// The file stem, or the instance name when the path has none.
fn label_of(file: &Path, instance: &Instance) -> String {
    file.file_stem().map_or_else(
        || instance.name().to_string(),
        |stem| stem.to_string_lossy().into_owned(),
    )
}

/// Runs the matrix, prints the tables, writes the CSV.
///
/// # Errors
/// An unreadable instance file, invalid limits, or an unwritable CSV.
pub fn run(files: &[PathBuf], options: &BenchOptions) -> Result<()> {
    if files.is_empty() {
        bail!("bench needs at least one instance file");
    }
    let strategies = options.strategies();
    let mut instances = Vec::with_capacity(files.len());
    for file in files {
        let instance = io::read_instance_file(file)?;
        instances.push((label_of(file, &instance), instance));
    }
    let mut runs = Vec::with_capacity(instances.len() * strategies.len());
    for (label, instance) in &instances {
        for strategy in &strategies {
            let settings = options.limits.apply(strategy.settings())?;
            let solution = covertour::solve(instance, &settings)?;
            runs.push(Run {
                label: label.clone(),
                node_count: instance.node_count(),
                strategy: *strategy,
                solution,
            });
        }
    }
    print!("{}", runs_table(&runs));
    println!();
    print!("{}", summary_table(&runs, &strategies));
    if let Some(path) = &options.csv {
        io::write_atomically(path, &csv(&runs)?)?;
    }
    Ok(())
}

fn percent(value: Option<f64>) -> String {
    match value {
        Some(value) if value.is_finite() => format!("{:.4}%", 100.0 * value),
        Some(_) => "inf".into(),
        None => "-".into(),
    }
}

fn seconds(value: Option<f64>) -> String {
    value.map_or_else(|| "-".into(), |value| format!("{value:.3}"))
}

/// The per-run markdown table.
fn runs_table(runs: &[Run]) -> String {
    let mut text = String::new();
    text.push_str(
        "| instance | nodes | strategy | status | objective | B&B nodes | LP solves | cuts \
         | root gap | final gap | time (s) | time to best (s) | primal integral (s) |\n",
    );
    text.push_str("|---|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for run in runs {
        let solution = &run.solution;
        let _ = writeln!(
            text,
            "| {} | {} | {} | {:?} | {} | {} | {} | {} | {} | {} | {:.3} | {} | {:.3} |",
            run.label,
            run.node_count,
            run.strategy.label(),
            solution.status,
            solution
                .objective
                .map_or_else(|| "-".into(), |value| format!("{value:.6}")),
            solution.stats.nodes,
            solution.stats.lp_solves,
            run.cuts(),
            percent(run.root_gap()),
            percent(solution.gap),
            solution.stats.time_seconds,
            seconds(solution.stats.time_to_best),
            solution.stats.primal_integral,
        );
    }
    text
}

/// `exp(mean(ln(value + shift))) - shift`.
pub fn shifted_geometric_mean(values: &[f64], shift: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let sum: f64 = values.iter().map(|value| (value + shift).ln()).sum();
    (sum / values.len() as f64).exp() - shift
}

/// Per strategy: runs, proven optimal, and shifted geometric means.
fn summary_table(runs: &[Run], strategies: &[Strategy]) -> String {
    let mut text = String::new();
    let _ = writeln!(
        text,
        "Shifted geometric means per strategy over all instances (time and primal \
         integral shifted by {TIME_SHIFT} s, nodes by {NODE_SHIFT}; a run stopped by a \
         limit counts with its time at the limit):\n"
    );
    text.push_str(
        "| strategy | runs | optimal | time (s) | B&B nodes | LP solves | primal integral (s) |\n",
    );
    text.push_str("|---|---:|---:|---:|---:|---:|---:|\n");
    for strategy in strategies {
        let mine: Vec<&Run> = runs
            .iter()
            .filter(|run| run.strategy == *strategy)
            .collect();
        let collect = |value: &dyn Fn(&Run) -> f64| -> Vec<f64> {
            mine.iter().map(|run| value(run)).collect()
        };
        let optimal = mine
            .iter()
            .filter(|run| run.solution.status == Status::Optimal)
            .count();
        let _ = writeln!(
            text,
            "| {} | {} | {} | {:.3} | {:.1} | {:.1} | {:.3} |",
            strategy.label(),
            mine.len(),
            optimal,
            shifted_geometric_mean(&collect(&|run| run.solution.stats.time_seconds), TIME_SHIFT),
            shifted_geometric_mean(&collect(&|run| run.solution.stats.nodes as f64), NODE_SHIFT),
            shifted_geometric_mean(
                &collect(&|run| run.solution.stats.lp_solves as f64),
                NODE_SHIFT
            ),
            shifted_geometric_mean(
                &collect(&|run| run.solution.stats.primal_integral),
                TIME_SHIFT
            ),
        );
    }
    text
}

fn optional(value: Option<f64>) -> String {
    value.map_or_else(String::new, |value| value.to_string())
}

/// The column names of the run CSV.
const CSV_HEADER: [&str; 21] = [
    "instance",
    "instance_nodes",
    "strategy",
    "node_selection",
    "branching",
    "backend",
    "cut_policy",
    "fractional_cuts",
    "heuristics",
    "enumeration",
    "status",
    "objective",
    "bound",
    "bb_nodes",
    "lp_solves",
    "cuts",
    "root_gap",
    "final_gap",
    "time_s",
    "time_to_best_s",
    "primal_integral",
];

/// One header line and one line per run, written by the `csv` crate (which
/// quotes a field holding a comma, a quote or a line break).
fn csv(runs: &[Run]) -> Result<String> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    writer.write_record(CSV_HEADER)?;
    for run in runs {
        let solution = &run.solution;
        let strategy = &run.strategy;
        writer.write_record([
            run.label.clone(),
            run.node_count.to_string(),
            strategy.label(),
            value_name(&strategy.node_selection),
            value_name(&strategy.branching),
            value_name(&strategy.backend),
            value_name(&strategy.cut_policy),
            strategy.fractional_cuts.to_string(),
            strategy.heuristics.to_string(),
            strategy.enumeration.to_string(),
            format!("{:?}", solution.status),
            optional(solution.objective),
            solution.bound.to_string(),
            solution.stats.nodes.to_string(),
            solution.stats.lp_solves.to_string(),
            run.cuts().to_string(),
            optional(run.root_gap()),
            optional(solution.gap),
            solution.stats.time_seconds.to_string(),
            optional(solution.stats.time_to_best),
            solution.stats.primal_integral.to_string(),
        ])?;
    }
    Ok(String::from_utf8(writer.into_inner()?)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shifted_geometric_mean_of_equal_values_is_the_value() {
        assert!((shifted_geometric_mean(&[2.0, 2.0, 2.0], 1.0) - 2.0).abs() < 1e-12);
        // (1 + 1) * (3 + 1) = 8, sqrt 8 - 1.
        let mean = shifted_geometric_mean(&[1.0, 3.0], 1.0);
        assert!((mean - (8f64.sqrt() - 1.0)).abs() < 1e-12, "{mean}");
        assert!(shifted_geometric_mean(&[], 1.0).is_nan());
    }

    #[derive(clap::Parser)]
    struct Wrapper {
        #[command(flatten)]
        options: BenchOptions,
    }

    fn strategies(arguments: &[&str]) -> Vec<String> {
        use clap::Parser;
        let wrapper =
            Wrapper::try_parse_from(std::iter::once("bench").chain(arguments.iter().copied()))
                .expect("valid arguments");
        wrapper
            .options
            .strategies()
            .iter()
            .map(Strategy::label)
            .collect()
    }

    #[test]
    fn the_matrix_nests_the_axes_in_order_without_repeats() {
        assert_eq!(
            strategies(&[]),
            vec!["best-estimate/reliability/dual-simplex/every-node/frac/heur/enum"]
        );
        assert_eq!(
            strategies(&[
                "--node-selection",
                "depth-first,best-bound,depth-first",
                "--heuristics",
                "on,off,on"
            ]),
            vec![
                "depth-first/reliability/dual-simplex/every-node/frac/heur/enum",
                "depth-first/reliability/dual-simplex/every-node/frac/no-heur/enum",
                "best-bound/reliability/dual-simplex/every-node/frac/heur/enum",
                "best-bound/reliability/dual-simplex/every-node/frac/no-heur/enum",
            ]
        );
        assert_eq!(
            strategies(&["--fractional-cuts", "on,off", "--no-fractional-cuts"]),
            vec!["best-estimate/reliability/dual-simplex/every-node/no-frac/heur/enum"]
        );
        assert_eq!(strategies(&["--full-matrix"]).len(), 432);
    }

    #[test]
    fn csv_fields_with_commas_are_quoted() {
        let mut writer = csv::Writer::from_writer(Vec::new());
        writer
            .write_record(["a,b", "say \"hi\",", "plain"])
            .unwrap();
        let text = String::from_utf8(writer.into_inner().unwrap()).unwrap();
        assert_eq!(text, "\"a,b\",\"say \"\"hi\"\",\",plain\n");
    }
}
