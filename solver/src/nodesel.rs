//! Node selection: which open node the search processes next.

use crate::settings::NodeSelection;

/// An open node of the search tree.
#[derive(Debug, Clone, PartialEq)]
pub struct OpenNode {
    /// Unique, increasing creation number.
    pub id: u64,
    /// A valid lower bound on every route in the subtree.
    pub bound: f64,
    /// The bound plus an estimate of the cost of integrality.
    pub estimate: f64,
    /// Depth in the tree (the root is 0).
    pub depth: u32,
    /// Column fixings from the root: `(column, value)`.
    pub fixings: Vec<(usize, f64)>,
}

/// What a selector knows besides the open nodes.
#[derive(Debug, Clone, Copy)]
pub struct SelectionContext<'a> {
    /// Ids of the children created by the last processed node.
    pub last_children: &'a [u64],
    /// The incumbent's objective, if any.
    pub incumbent: Option<f64>,
    /// The smallest bound over the open nodes.
    pub global_bound: f64,
}

/// A node selection rule.
pub trait NodeSelector {
    /// The index in `open` (non-empty) of the node to process next.
    fn select(&mut self, open: &[OpenNode], context: SelectionContext<'_>) -> usize;

    /// The rule's name, for logs.
    fn name(&self) -> &'static str;
}

fn index_of_min(open: &[OpenNode], key: impl Fn(&OpenNode) -> (f64, i64)) -> usize {
    let mut best = 0;
    for index in 1..open.len() {
        let (a, b) = (key(&open[index]), key(&open[best]));
        if a.0 < b.0 || (a.0 == b.0 && a.1 < b.1) {
            best = index;
        }
    }
    best
}

/// The smallest bound, ties to the deepest and then the newest node.
#[derive(Debug, Default)]
pub struct BestBound;

impl NodeSelector for BestBound {
    fn select(&mut self, open: &[OpenNode], _context: SelectionContext<'_>) -> usize {
        index_of_min(open, |node| {
            (
                node.bound,
                -(node.depth as i64) * (1 << 40) - node.id as i64,
            )
        })
    }
    fn name(&self) -> &'static str {
        "best-bound"
    }
}

/// The newest node (the engine creates the preferred child last).
#[derive(Debug, Default)]
pub struct DepthFirst;

impl NodeSelector for DepthFirst {
    fn select(&mut self, open: &[OpenNode], _context: SelectionContext<'_>) -> usize {
        index_of_min(open, |node| (0.0, -(node.id as i64)))
    }
    fn name(&self) -> &'static str {
        "depth-first"
    }
}

/// Plunges into a child of the last node while its estimate stays within
/// the plunge window of the gap, otherwise takes the best estimate.
#[derive(Debug)]
pub struct BestEstimate {
    /// Fraction of the gap `incumbent - global_bound` a child's estimate may
    /// exceed the global bound by and still be plunged into. Default 0.5.
    pub plunge_window: f64,
}

impl Default for BestEstimate {
    fn default() -> Self {
        BestEstimate { plunge_window: 0.5 }
    }
}

impl NodeSelector for BestEstimate {
    fn select(&mut self, open: &[OpenNode], context: SelectionContext<'_>) -> usize {
        let limit = match context.incumbent {
            Some(incumbent) => {
                context.global_bound + self.plunge_window * (incumbent - context.global_bound)
            }
            None => f64::INFINITY,
        };
        let child = open
            .iter()
            .enumerate()
            .filter(|(_, node)| context.last_children.contains(&node.id) && node.estimate <= limit)
            .min_by(|a, b| {
                a.1.estimate
                    .total_cmp(&b.1.estimate)
                    .then(b.1.id.cmp(&a.1.id))
            });
        if let Some((index, _)) = child {
            return index;
        }
        index_of_min(open, |node| (node.estimate, -(node.id as i64)))
    }
    fn name(&self) -> &'static str {
        "best-estimate"
    }
}

/// The selector a setting names.
pub fn selector_for(setting: NodeSelection) -> Box<dyn NodeSelector> {
    match setting {
        NodeSelection::BestBound => Box::new(BestBound),
        NodeSelection::DepthFirst => Box::new(DepthFirst),
        NodeSelection::BestEstimate => Box::new(BestEstimate::default()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn node(id: u64, bound: f64, estimate: f64) -> OpenNode {
        OpenNode {
            id,
            bound,
            estimate,
            depth: id as u32,
            fixings: vec![],
        }
    }

    fn context(children: &[u64]) -> SelectionContext<'_> {
        SelectionContext {
            last_children: children,
            incumbent: Some(10.0),
            global_bound: 1.0,
        }
    }

    #[test]
    fn best_bound_takes_the_smallest_bound() {
        let open = [node(0, 3.0, 3.0), node(1, 1.0, 9.0), node(2, 2.0, 2.0)];
        assert_eq!(BestBound.select(&open, context(&[])), 1);
    }

    #[test]
    fn depth_first_takes_the_newest() {
        let open = [node(4, 3.0, 3.0), node(7, 1.0, 9.0), node(2, 2.0, 2.0)];
        assert_eq!(DepthFirst.select(&open, context(&[])), 1);
    }

    #[test]
    fn best_estimate_plunges_then_jumps() {
        let open = [node(0, 1.0, 2.0), node(1, 1.5, 5.0), node(2, 1.5, 9.0)];
        let mut selector = BestEstimate::default();
        // Child 1 is within 1 + 0.5 * 9 = 5.5: plunge.
        assert_eq!(selector.select(&open, context(&[1, 2])), 1);
        // Child 2 alone is outside the window: take the best estimate.
        assert_eq!(selector.select(&open, context(&[2])), 0);
    }
}
