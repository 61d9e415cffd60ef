//! The one stop check of the long loops: a dual simplex, its backend and
//! the cardinality-bounded enumeration stop with a limit status when a
//! limit is reached, and a stopped enumeration's bound stays valid.

use std::time::{Duration, Instant};

use covertour::enumerate::enumerate_routes_until;
use covertour::exact::{solve_exact, ExactLimits};
use covertour::generate::random_instance;
use covertour::limits::StopCheck;
use covertour::relax::{
    DualSimplex, DualSimplexBackend, LpModel, LpRow, Relaxation, RelaxationOutcome, RowSense,
    SimplexStatus,
};
use covertour::settings::Interrupt;
use covertour::Status;

/// A covering LP that takes the dual simplex more than a few dozen
/// iterations: `min sum c_j x_j` with `x_j + x_{j+1} + x_{j+2} >= 1`.
fn chain(columns: usize) -> LpModel {
    let mut model = LpModel::default();
    for column in 0..columns {
        model.add_column(1.0 + (column % 7) as f64, 0.0, 1.0);
    }
    for first in 0..columns - 2 {
        model.rows.push(LpRow {
            terms: vec![(first, 1.0), (first + 1, 1.0), (first + 2, 1.0)],
            sense: RowSense::GreaterEqual,
            rhs: 1.0,
        });
    }
    model
}

#[test]
fn a_past_deadline_stops_the_dual_simplex() {
    let model = chain(300);
    let mut free = DualSimplex::from_model(&model);
    assert_eq!(free.solve(), SimplexStatus::Optimal);
    assert!(free.iterations() > 32, "{} iterations", free.iterations());
    let mut stopped = DualSimplex::from_model(&model);
    stopped.set_stop(StopCheck::new(Some(Instant::now()), None, None));
    assert_eq!(stopped.solve(), SimplexStatus::Stopped);
    assert_eq!(stopped.stopped_by(), Some(Status::TimeLimit));
    assert!(stopped.iterations() <= 32);
}

#[test]
fn an_interrupt_stops_the_backend_with_its_status() {
    let model = chain(300);
    let interrupt = Interrupt::new();
    let mut backend = DualSimplexBackend::new();
    backend.set_stop(StopCheck::new(None, Some(interrupt.clone()), None));
    assert!(matches!(
        backend.solve(&model),
        RelaxationOutcome::Optimal { .. }
    ));
    interrupt.raise();
    let mut tighter = model.clone();
    tighter.lower[0] = 1.0;
    tighter.lower[150] = 1.0;
    let mut fresh = DualSimplexBackend::new();
    fresh.set_stop(StopCheck::new(None, Some(interrupt), None));
    assert_eq!(
        fresh.solve(&tighter),
        RelaxationOutcome::Stopped(Status::Interrupted)
    );
}

#[test]
fn a_stopped_enumeration_is_no_proof_and_its_bound_is_valid() {
    let mut stopped = 0;
    let mut bounded = 0;
    for seed in 0..400u64 {
        let count = 4 + (seed % 7) as usize;
        let instance = random_instance(count, (seed % 3) as u8, seed);
        let reference = solve_exact(&instance, &ExactLimits::default()).unwrap();
        let Some(optimum) = reference.objective else {
            continue;
        };
        let incumbent = optimum + 10.0;
        // A deadline already past: the enumeration stops at its first look.
        let past = StopCheck::new(Some(Instant::now()), None, None);
        if let Some(found) = enumerate_routes_until(&instance, incumbent, 1e-9, u64::MAX, past) {
            if found.stopped.is_some() {
                assert_eq!(found.stopped, Some(Status::TimeLimit));
                assert!(!found.proven, "seed {seed}");
                stopped += 1;
            }
            assert!(found.bound <= optimum + 1e-9, "seed {seed}");
        }
        // A small budget: levels end early, the bound still holds.
        let far = StopCheck::new(Some(Instant::now() + Duration::from_secs(3600)), None, None);
        if let Some(found) = enumerate_routes_until(&instance, incumbent, 1e-9, 30, far) {
            assert_eq!(found.stopped, None);
            let best = found.improved.as_ref().map_or(incumbent, |entry| entry.1);
            let lower = found.bound.min(best);
            assert!(
                lower <= optimum + 1e-9,
                "seed {seed}: bound {lower} > {optimum}"
            );
            if !found.proven && found.bound > f64::NEG_INFINITY && found.bound > 0.0 {
                bounded += 1;
            }
        }
    }
    assert!(stopped >= 20, "only {stopped} stopped enumerations");
    assert!(
        bounded >= 20,
        "only {bounded} positive bounds from partial enumerations"
    );
}

/// Two disjoint triangles on six mandatory nodes: an integer point that is
/// not a tour, which the component cuts separate. A past deadline stops
/// the separation before it builds any cut; no deadline finds them.
#[test]
fn a_past_deadline_stops_subtour_separation() {
    use covertour::cuts::separate_subtours_until;
    use covertour::formulation::Formulation;
    use covertour::model::{Distances, Instance, Node, RouteKind};
    let nodes: Vec<Node> = (0..6)
        .map(|index| Node {
            position: Some((index as f64, (index % 2) as f64)),
            mandatory: true,
            ..Node::with_cost(0.0)
        })
        .collect();
    let instance = Instance::new(
        "two-triangles",
        RouteKind::FreeTour,
        nodes,
        Distances::Euclidean,
        1.0,
        Vec::new(),
    )
    .unwrap();
    let formulation = Formulation::new(&instance);
    let mut point = vec![0.0; formulation.model.column_count()];
    point[..6].iter_mut().for_each(|value| *value = 1.0);
    for triangle in [[0, 1, 2], [3, 4, 5]] {
        for (first, second) in [(0, 1), (1, 2), (0, 2)] {
            let edge = formulation.edge_between(triangle[first], triangle[second]);
            point[formulation.edge_column(edge)] = 1.0;
        }
    }
    let free = separate_subtours_until(&formulation, &point, true, 50, &mut StopCheck::never());
    assert!(!free.is_empty());
    let mut past = StopCheck::new(Some(Instant::now()), None, None);
    let stopped = separate_subtours_until(&formulation, &point, true, 50, &mut past);
    assert!(
        stopped.is_empty(),
        "{} cuts after the deadline",
        stopped.len()
    );
    assert_eq!(past.reached(), Some(Status::TimeLimit));
}
