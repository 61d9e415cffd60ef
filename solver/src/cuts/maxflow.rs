//! Maximum flow (Dinic's algorithm) on a small undirected network with
//! floating-point capacities, and the minimum cut it proves.

/// Capacities at or below this are treated as saturated.
pub const FLOW_EPSILON: f64 = 1e-12;

#[derive(Debug, Clone)]
struct Arc {
    to: usize,
    capacity: f64,
}

/// An undirected network: every edge is a pair of opposite arcs with the
/// same capacity. Reusable for many source/sink pairs ([`FlowNetwork::reset`]).
#[derive(Debug, Clone, Default)]
pub struct FlowNetwork {
    arcs: Vec<Arc>,
    original: Vec<f64>,
    outgoing: Vec<Vec<usize>>,
    level: Vec<i64>,
    cursor: Vec<usize>,
}

impl FlowNetwork {
    /// A network with `vertices` vertices and no edges.
    pub fn new(vertices: usize) -> Self {
        FlowNetwork {
            arcs: Vec::new(),
            original: Vec::new(),
            outgoing: vec![Vec::new(); vertices],
            level: vec![0; vertices],
            cursor: vec![0; vertices],
        }
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.outgoing.len()
    }

    /// Adds an undirected edge of capacity `capacity` between `a` and `b`.
    pub fn add_edge(&mut self, a: usize, b: usize, capacity: f64) {
        let index = self.arcs.len();
        self.arcs.push(Arc { to: b, capacity });
        self.arcs.push(Arc { to: a, capacity });
        self.original.push(capacity);
        self.original.push(capacity);
        self.outgoing[a].push(index);
        self.outgoing[b].push(index + 1);
    }

    /// Restores every capacity after a flow computation.
    pub fn reset(&mut self) {
        for (arc, &capacity) in self.arcs.iter_mut().zip(&self.original) {
            arc.capacity = capacity;
        }
    }

    fn build_levels(&mut self, source: usize, sink: usize) -> bool {
        self.level.iter_mut().for_each(|level| *level = -1);
        let mut queue = std::collections::VecDeque::new();
        self.level[source] = 0;
        queue.push_back(source);
        while let Some(vertex) = queue.pop_front() {
            for &arc in &self.outgoing[vertex] {
                let next = self.arcs[arc].to;
                if self.arcs[arc].capacity > FLOW_EPSILON && self.level[next] < 0 {
                    self.level[next] = self.level[vertex] + 1;
                    queue.push_back(next);
                }
            }
        }
        self.level[sink] >= 0
    }

    fn push(&mut self, vertex: usize, sink: usize, amount: f64) -> f64 {
        if vertex == sink {
            return amount;
        }
        while self.cursor[vertex] < self.outgoing[vertex].len() {
            let arc = self.outgoing[vertex][self.cursor[vertex]];
            let next = self.arcs[arc].to;
            let capacity = self.arcs[arc].capacity;
            if capacity > FLOW_EPSILON && self.level[next] == self.level[vertex] + 1 {
                let pushed = self.push(next, sink, amount.min(capacity));
                if pushed > FLOW_EPSILON {
                    self.arcs[arc].capacity -= pushed;
                    self.arcs[arc ^ 1].capacity += pushed;
                    return pushed;
                }
            }
            self.cursor[vertex] += 1;
        }
        0.0
    }

    /// The maximum flow from `source` to `sink`, stopping early once it
    /// reaches `enough`. Call [`FlowNetwork::reset`] before the next pair.
    pub fn max_flow(&mut self, source: usize, sink: usize, enough: f64) -> f64 {
        let mut flow = 0.0;
        while flow < enough && self.build_levels(source, sink) {
            self.cursor.iter_mut().for_each(|cursor| *cursor = 0);
            loop {
                let pushed = self.push(source, sink, f64::INFINITY);
                if pushed <= FLOW_EPSILON {
                    break;
                }
                flow += pushed;
                if flow >= enough {
                    break;
                }
            }
        }
        flow
    }

    /// After [`FlowNetwork::max_flow`], the vertices reachable from `source`
    /// in the residual network (the source side of a minimum cut).
    pub fn source_side(&self, source: usize) -> Vec<bool> {
        let mut reached = vec![false; self.vertex_count()];
        let mut stack = vec![source];
        reached[source] = true;
        while let Some(vertex) = stack.pop() {
            for &arc in &self.outgoing[vertex] {
                let next = self.arcs[arc].to;
                if self.arcs[arc].capacity > FLOW_EPSILON && !reached[next] {
                    reached[next] = true;
                    stack.push(next);
                }
            }
        }
        reached
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flow_of_two_parallel_paths() {
        let mut network = FlowNetwork::new(4);
        network.add_edge(0, 1, 1.0);
        network.add_edge(1, 3, 0.5);
        network.add_edge(0, 2, 0.25);
        network.add_edge(2, 3, 1.0);
        let flow = network.max_flow(0, 3, f64::INFINITY);
        assert!((flow - 0.75).abs() < 1e-12);
        let side = network.source_side(0);
        assert!(side[0] && side[1] && !side[3]);
        network.reset();
        let flow = network.max_flow(0, 3, 0.3);
        assert!(flow >= 0.3 - 1e-12);
    }

    #[test]
    fn disconnected_sink_has_zero_flow() {
        let mut network = FlowNetwork::new(3);
        network.add_edge(0, 1, 2.0);
        assert_eq!(network.max_flow(0, 2, f64::INFINITY), 0.0);
        assert!(!network.source_side(0)[2]);
    }
}
