//! Route helpers shared by the cut-validity suites: integer points of node
//! sequences, every legal route of a small instance, random points of the
//! degree rows.

use covertour::formulation::Formulation;
use covertour::generate::Rng;
use covertour::model::{Instance, RouteKind};

/// The integer point of a node sequence: closed for tours, open for paths.
pub fn point_of(
    formulation: &Formulation,
    cycles: &[Vec<usize>],
    path: Option<&[usize]>,
) -> Vec<f64> {
    let mut values = vec![0.0; formulation.model.column_count()];
    let mut mark = |sequence: &[usize], closed: bool| {
        for &node in sequence {
            values[node] = 1.0;
        }
        let mut pairs: Vec<(usize, usize)> = sequence.windows(2).map(|w| (w[0], w[1])).collect();
        if closed {
            pairs.push((sequence[sequence.len() - 1], sequence[0]));
        }
        for (a, b) in pairs {
            values[formulation.edge_column(formulation.edge_between(a, b))] = 1.0;
        }
    };
    if let Some(path) = path {
        mark(path, false);
    }
    for cycle in cycles {
        mark(cycle, true);
    }
    values
}

/// Every legal route with at least three nodes (tours) or any path, by
/// brute force over subsets and orders.
pub fn all_routes(instance: &Instance) -> Vec<Vec<usize>> {
    let count = instance.node_count();
    let mut routes = Vec::new();
    for mask in 1u32..(1 << count) {
        let nodes: Vec<usize> = (0..count).filter(|&n| mask & (1 << n) != 0).collect();
        let mut order = nodes.clone();
        permute(&mut order, 0, &mut |sequence| {
            if instance.check_route(sequence).is_ok() {
                routes.push(sequence.to_vec());
            }
        });
    }
    routes
}

fn permute(items: &mut Vec<usize>, start: usize, visit: &mut dyn FnMut(&[usize])) {
    if start == items.len() {
        visit(items);
        return;
    }
    for index in start..items.len() {
        items.swap(start, index);
        permute(items, start + 1, visit);
        items.swap(start, index);
    }
}

/// A random union of disjoint cycles (each of at least three nodes) and, for
/// a path, a path from start to end: an integer point of the degree rows.
pub fn random_degree_point(
    instance: &Instance,
    formulation: &Formulation,
    rng: &mut Rng,
) -> Vec<f64> {
    let count = instance.node_count();
    let mut free: Vec<usize> = (0..count).collect();
    let mut path = None;
    if let RouteKind::Path { start, end } = instance.route() {
        free.retain(|&n| n != start && n != end);
        let mut inner = Vec::new();
        for _ in 0..rng.below(free.len() + 1) {
            let pick = free.swap_remove(rng.below(free.len()));
            inner.push(pick);
        }
        let mut sequence = vec![start];
        sequence.extend(inner);
        sequence.push(end);
        path = Some(sequence);
    }
    let mut cycles = Vec::new();
    while free.len() >= 3 && rng.below(3) != 0 {
        let length = 3 + rng.below(free.len() - 2);
        let cycle: Vec<usize> = (0..length)
            .map(|_| free.swap_remove(rng.below(free.len())))
            .collect();
        cycles.push(cycle);
    }
    point_of(formulation, &cycles, path.as_deref())
}
