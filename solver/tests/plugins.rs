//! The plugin architecture: a [`Solver`] calls the caller's separators,
//! heuristics, branching rule, node selector and observer, honours
//! schedules and starting routes, refuses what it cannot honour, and
//! proves the same optimum as [`covertour::solve`] whatever is registered.

use std::cell::RefCell;
use std::rc::Rc;

use covertour::branch::{BranchContext, BranchingResult, BranchingRule, ChildSpec, MostFractional};
use covertour::generate::random_instance;
use covertour::nodesel::{BestBound, NodeSelector, OpenNode, SelectionContext};
use covertour::plugin::{
    Event, HeuristicContext, HeuristicResult, HeuristicTiming, Observer, PrimalHeuristic, Schedule,
    SeparationContext, SeparationResult, Separator,
};
use covertour::settings::SettingsError;
use covertour::{solve, Instance, Settings, SolveError, Solver, Status};
use proptest::prelude::*;

/// Relative agreement of two optima.
const AGREEMENT: f64 = 1e-6;

/// Settings under which the search itself runs (the enumeration would
/// prove the small instances before any relaxation).
fn searching() -> Settings {
    Settings::default().with_enumeration_budget(0)
}

/// A separator that finds nothing and counts its calls.
struct Counting {
    name: &'static str,
    calls: Rc<RefCell<u64>>,
    result: fn() -> SeparationResult,
}

impl Separator for Counting {
    fn name(&self) -> &str {
        self.name
    }

    fn separate(&mut self, _context: &SeparationContext<'_>) -> SeparationResult {
        *self.calls.borrow_mut() += 1;
        (self.result)()
    }
}

fn counting(name: &'static str, result: fn() -> SeparationResult) -> (Counting, Rc<RefCell<u64>>) {
    let calls = Rc::new(RefCell::new(0));
    (
        Counting {
            name,
            calls: calls.clone(),
            result,
        },
        calls,
    )
}

/// A heuristic proposing one fixed (possibly illegal) route before the
/// search.
struct Proposes(Vec<usize>);

impl PrimalHeuristic for Proposes {
    fn name(&self) -> &str {
        "proposes"
    }

    fn run(&mut self, context: &HeuristicContext<'_>) -> HeuristicResult {
        if context.timing != HeuristicTiming::BeforeSearch {
            return HeuristicResult::DidNotRun;
        }
        HeuristicResult::Found(vec![self.0.clone()])
    }
}

/// Most-fractional branching that counts its decisions and, when asked,
/// splits the first candidate into two children by hand.
struct CountingRule {
    calls: Rc<RefCell<u64>>,
    by_hand: bool,
}

impl BranchingRule for CountingRule {
    fn choose(&mut self, context: &mut BranchContext<'_>) -> BranchingResult {
        *self.calls.borrow_mut() += 1;
        if self.by_hand {
            let column = context.candidates[0].column;
            return BranchingResult::Children(vec![
                ChildSpec {
                    fixings: vec![(column, 0.0)],
                    bound: None,
                },
                ChildSpec {
                    fixings: vec![(column, 1.0)],
                    bound: None,
                },
            ]);
        }
        MostFractional.choose(context)
    }

    fn name(&self) -> &'static str {
        "counting"
    }
}

struct CountingSelector(Rc<RefCell<u64>>);

impl NodeSelector for CountingSelector {
    fn select(&mut self, open: &[OpenNode], context: SelectionContext<'_>) -> usize {
        *self.0.borrow_mut() += 1;
        BestBound.select(open, context)
    }

    fn name(&self) -> &'static str {
        "counting"
    }
}

/// Records the incumbents an observer hears of.
struct Incumbents(Rc<RefCell<Vec<(f64, String)>>>);

impl Observer for Incumbents {
    fn notify(&mut self, event: &Event) {
        if let Event::NewIncumbent {
            objective, source, ..
        } = event
        {
            self.0.borrow_mut().push((*objective, source.clone()));
        }
    }
}

fn agree(first: Option<f64>, second: Option<f64>) -> bool {
    match (first, second) {
        (Some(a), Some(b)) => (a - b).abs() <= AGREEMENT * a.abs().max(b.abs()),
        (None, None) => true,
        _ => false,
    }
}

/// A TSP that branches: ten points whose relaxation is fractional.
fn branching_instance() -> Instance {
    (0..200)
        .map(|seed| random_instance(9, 1, seed))
        .find(|instance| {
            solve(
                instance,
                &searching()
                    .with_heuristics(false)
                    .with_fractional_separation(false),
            )
            .is_ok_and(|solution| solution.stats.nodes > 3)
        })
        .expect("some random instance branches")
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// A separator, a heuristic, a branching rule and a node selector of
    /// the caller's leave the optimum unchanged, and every one is called.
    #[test]
    fn user_plugins_keep_the_optimum(count in 4usize..9, kind in 0u8..3, seed in 0u64..1_000_000) {
        let instance = random_instance(count, kind, seed);
        let settings = searching();
        let plain = solve(&instance, &settings).expect("valid settings");
        let (separator, separator_calls) = counting("nothing", || SeparationResult::NothingFound);
        let rule_calls = Rc::new(RefCell::new(0));
        let selector_calls = Rc::new(RefCell::new(0));
        let solution = Solver::new(&instance, settings)
            .with_separator(separator)
            .with_heuristic(Proposes(vec![0]))
            .with_branching_rule(CountingRule { calls: rule_calls.clone(), by_hand: false })
            .with_node_selector(CountingSelector(selector_calls.clone()))
            .solve()
            .expect("valid solver");
        prop_assert_eq!(solution.status, plain.status);
        prop_assert!(agree(solution.objective, plain.objective),
            "{:?} vs {:?}", solution.objective, plain.objective);
        let calls_of = |name: &str| {
            solution.stats.plugins.iter().find(|plugin| plugin.name == name).map(|plugin| plugin.calls)
        };
        // Ours runs after the built-in subtour separator, whenever it does.
        prop_assert_eq!(calls_of("nothing"), Some(*separator_calls.borrow()));
        prop_assert_eq!(calls_of("nothing"), calls_of("subtour"));
        prop_assert_eq!(*selector_calls.borrow(), solution.stats.nodes);
        if solution.stats.nodes > 1 {
            prop_assert!(*rule_calls.borrow() > 0);
        }
        let heuristic = solution.stats.plugins.iter().find(|plugin| plugin.name == "proposes");
        prop_assert!(heuristic.is_some_and(|plugin| plugin.calls == 1));
    }

    /// Switching a built-in separator off by its schedule changes the
    /// search, never the optimum.
    #[test]
    fn schedules_switch_plugins_off(count in 4usize..9, kind in 0u8..3, seed in 0u64..1_000_000) {
        let instance = random_instance(count, kind, seed);
        let plain = solve(&instance, &searching()).expect("valid settings");
        let never = Schedule { frequency: None, ..Schedule::EVERY_NODE };
        let settings = searching()
            .with_schedule("blossom", never)
            .with_schedule("greedy-cover", never);
        let solution = solve(&instance, &settings).expect("valid settings");
        prop_assert_eq!(solution.status, plain.status);
        prop_assert!(agree(solution.objective, plain.objective));
        for name in ["blossom", "greedy-cover"] {
            let stats = solution.stats.plugins.iter().find(|plugin| plugin.name == name);
            prop_assert!(stats.is_some_and(|plugin| plugin.calls == 0), "{name} ran");
        }
    }
}

#[test]
fn children_of_a_rule_are_searched() {
    let instance = branching_instance();
    let plain = solve(&instance, &searching()).expect("valid settings");
    let calls = Rc::new(RefCell::new(0));
    let solution = Solver::new(&instance, searching().with_heuristics(false))
        .with_branching_rule(CountingRule {
            calls: calls.clone(),
            by_hand: true,
        })
        .solve()
        .expect("valid solver");
    assert_eq!(solution.status, Status::Optimal);
    assert!(agree(solution.objective, plain.objective));
    assert!(*calls.borrow() > 0, "the rule was never asked");
}

#[test]
fn a_cutoff_discards_the_node() {
    let instance = branching_instance();
    let (separator, calls) = counting("cuts-off", || SeparationResult::Cutoff);
    let solution = Solver::new(&instance, searching().with_heuristics(false))
        .with_separator(separator)
        .solve()
        .expect("valid solver");
    // Every node is cut off before a route is found: nothing is left.
    assert_eq!(solution.status, Status::Infeasible);
    assert!(*calls.borrow() > 0);
    let stats = solution
        .stats
        .plugins
        .iter()
        .find(|plugin| plugin.name == "cuts-off")
        .expect("stats by name");
    assert!(stats.cutoffs > 0);
}

#[test]
fn a_starting_route_is_the_first_incumbent() {
    let (instance, optimum) = (0..100)
        .map(|seed| random_instance(7, 1, seed))
        .find_map(|instance| {
            let optimum = solve(&instance, &searching()).expect("valid settings");
            (optimum.status == Status::Optimal && optimum.route.len() >= 3)
                .then_some((instance, optimum))
        })
        .expect("a feasible instance");
    let heard = Rc::new(RefCell::new(Vec::new()));
    let solution = Solver::new(&instance, searching())
        .with_start(optimum.route.clone())
        .with_observer(Incumbents(heard.clone()))
        .solve()
        .expect("a legal start");
    assert_eq!(solution.status, Status::Optimal);
    assert!(agree(solution.objective, optimum.objective));
    let heard = heard.borrow();
    assert!(!heard.is_empty());
    let small_tours = heard
        .iter()
        .take_while(|entry| entry.1 == "small tour")
        .count();
    assert_eq!(heard[small_tours].1, "starting route", "{heard:?}");
    for pair in heard.windows(2) {
        assert!(pair[1].0 < pair[0].0, "incumbents must improve: {heard:?}");
    }
}

#[test]
fn what_cannot_be_honoured_is_an_error() {
    let instance = random_instance(6, 0, 11);
    let start = Solver::new(&instance, Settings::default())
        .with_start(vec![instance.node_count() + 5])
        .solve();
    assert!(
        matches!(start, Err(SolveError::InvalidStart(_))),
        "{start:?}"
    );
    let (first, _) = counting("twin", || SeparationResult::NothingFound);
    let (second, _) = counting("twin", || SeparationResult::NothingFound);
    let twins = Solver::new(&instance, Settings::default())
        .with_separator(first)
        .with_separator(second)
        .solve();
    assert!(
        matches!(twins, Err(SolveError::DuplicatePlugin { ref name, .. }) if name == "twin"),
        "{twins:?}"
    );
    let unknown = solve(
        &instance,
        &Settings::default().with_schedule("no-such-plugin", Schedule::EVERY_NODE),
    );
    match unknown {
        Err(SettingsError::UnknownPlugin { name, known }) => {
            assert_eq!(name, "no-such-plugin");
            assert!(known.contains("subtour"), "{known}");
        }
        other => panic!("expected UnknownPlugin, got {other:?}"),
    }
}

/// The time by part adds up from the pieces it names: separation and
/// heuristics are the sums of their plugins' times, a search that solved
/// relaxations spent time in them, an enumeration that ran spent time in
/// it, and no part exceeds the wall time.
#[test]
fn time_by_part_accounts_for_the_search() {
    let within_wall = |solution: &covertour::Solution| {
        let timings = &solution.stats.timings;
        for (name, seconds) in timings.parts() {
            assert!(
                (0.0..=solution.stats.time_seconds + 1e-9).contains(&seconds),
                "{name}: {seconds} s of {} s",
                solution.stats.time_seconds
            );
        }
    };
    let searched = solve(&branching_instance(), &searching()).unwrap();
    let timings = &searched.stats.timings;
    assert!(searched.stats.lp_solves > 0);
    assert!(timings.relaxation > 0.0, "{timings:?}");
    assert!(timings.formulation > 0.0, "{timings:?}");
    assert_eq!(timings.enumeration, 0.0, "the enumeration was off");
    let plugin_time = |names: &[&str]| -> f64 {
        searched
            .stats
            .plugins
            .iter()
            .filter(|plugin| names.contains(&plugin.name.as_str()))
            .map(|plugin| plugin.time_seconds)
            .sum()
    };
    let heuristics = plugin_time(&[
        "greedy-cover",
        "cover-search",
        "relaxation-rounding",
        "iterated-tour",
    ]);
    let all = plugin_time(
        &searched
            .stats
            .plugins
            .iter()
            .map(|plugin| plugin.name.as_str())
            .collect::<Vec<_>>(),
    );
    assert!((timings.heuristics - heuristics).abs() <= 1e-12);
    assert!((timings.separation - (all - heuristics)).abs() <= 1e-12);
    within_wall(&searched);
    assert!(timings.largest().is_some());

    let rhtp_like = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../instances/reference/rhtp/rhtp-like-30-300.json");
    let instance = covertour::io::read_instance_file(&rhtp_like).unwrap();
    let enumerated = solve(&instance, &Settings::default()).unwrap();
    assert!(enumerated.stats.enumerated_subsets > 0);
    assert!(enumerated.stats.timings.enumeration > 0.0);
    within_wall(&enumerated);
}

/// Calls of the heuristic named `name` in a solution's plugin table.
fn heuristic_calls(solution: &covertour::Solution, name: &str) -> u64 {
    solution
        .stats
        .plugins
        .iter()
        .find(|stats| stats.name == name)
        .map_or(0, |stats| stats.calls)
}

/// The short enumeration after the first route proves an RHTP scene at
/// once, so the improvement heuristics do not run; without an enumeration
/// they do, and both find the same optimum.
#[test]
fn a_probe_that_proves_skips_the_improvement_heuristics() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../instances/reference/rhtp/partition-levels-scene-4.json");
    let instance = covertour::io::read_instance_file(&path).expect("a reference instance");
    let probed = Solver::new(&instance, Settings::default())
        .solve()
        .expect("solves");
    assert_eq!(probed.status, Status::Optimal);
    assert_eq!(heuristic_calls(&probed, "greedy-cover"), 1);
    assert_eq!(heuristic_calls(&probed, "cover-search"), 0);
    let without = Solver::new(&instance, Settings::default().with_enumeration_budget(0))
        .solve()
        .expect("solves");
    assert_eq!(without.status, Status::Optimal);
    assert_eq!(heuristic_calls(&without, "cover-search"), 1);
    assert!((probed.objective.unwrap() - without.objective.unwrap()).abs() <= 1e-9);
}
