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
    queue: Vec<usize>,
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
            queue: Vec::with_capacity(vertices),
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
        self.queue.clear();
        self.level[source] = 0;
        self.queue.push(source);
        let mut head = 0;
        while head < self.queue.len() {
            let vertex = self.queue[head];
            head += 1;
            // Vertices at the sink's level or beyond lie on no shortest
            // augmenting path.
            if self.level[sink] >= 0 && self.level[vertex] >= self.level[sink] {
                break;
            }
            for &arc in &self.outgoing[vertex] {
                let next = self.arcs[arc].to;
                if self.arcs[arc].capacity > FLOW_EPSILON && self.level[next] < 0 {
                    self.level[next] = self.level[vertex] + 1;
                    self.queue.push(next);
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

    proptest::proptest! {
        /// The maximum flow equals the minimum cut found by brute force over
        /// every vertex subset, the reported source side is such a cut, and
        /// the network is reusable after `reset`.
        #[test]
        fn maximum_flow_equals_the_brute_force_minimum_cut(
            vertices in 2usize..=7,
            edges in proptest::collection::vec((0usize..7, 0usize..7, 0u32..=8), 0..18),
        ) {
            let mut network = FlowNetwork::new(vertices);
            let mut list = Vec::new();
            for &(a, b, quarters) in &edges {
                let (a, b) = (a % vertices, b % vertices);
                if a != b && quarters > 0 {
                    let capacity = f64::from(quarters) * 0.25;
                    network.add_edge(a, b, capacity);
                    list.push((a, b, capacity));
                }
            }
            let (source, sink) = (0, vertices - 1);
            let mut best = f64::INFINITY;
            for mask in 0u32..(1 << vertices) {
                if mask & 1 == 0 || mask & (1 << sink) != 0 {
                    continue;
                }
                let cut: f64 = list
                    .iter()
                    .filter(|&&(a, b, _)| ((mask >> a) & 1) != ((mask >> b) & 1))
                    .map(|&(_, _, capacity)| capacity)
                    .sum();
                best = best.min(cut);
            }
            for _ in 0..2 {
                let flow = network.max_flow(source, sink, f64::INFINITY);
                proptest::prop_assert!((flow - best).abs() < 1e-9, "flow {flow} vs cut {best}");
                let side = network.source_side(source);
                proptest::prop_assert!(side[source] && !side[sink]);
                let cut: f64 = list
                    .iter()
                    .filter(|&&(a, b, _)| side[a] != side[b])
                    .map(|&(_, _, capacity)| capacity)
                    .sum();
                proptest::prop_assert!((cut - best).abs() < 1e-9);
                network.reset();
            }
        }
    }
}
