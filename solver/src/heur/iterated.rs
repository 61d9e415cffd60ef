//! Iterated local search over the order of a closed tour: 2-opt and Or-opt
//! moves restricted to near neighbours, with "don't look" bits, restarted
//! after random segment-swap kicks (the double bridge of Martin, Otto and
//! Felten), keeping a kicked tour only when it is no longer than the tour
//! before the kick.
//!
//! The node set never changes; only its order does. Moves are costed with
//! exact deltas over the direct edges, so no triangle inequality is
//! assumed, but distances must be symmetric (as every closed tour of the
//! model's edge formulation is).
//!
//! # References
//! - O. Martin, S. W. Otto, E. W. Felten. Large-step Markov chains for the
//!   traveling salesman problem. Complex Systems 5(3):299-326, 1991.
//! - D. S. Johnson, L. A. McGeoch. The traveling salesman problem: a case
//!   study in local optimization. In Local Search in Combinatorial
//!   Optimization, Wiley, 1997 (neighbour lists, don't-look bits).

use std::collections::VecDeque;

use super::travel_epsilon;
use crate::generate::Rng;
use crate::limits::StopCheck;
use crate::model::Instance;

/// [`iterated_tour_search_until`] looks at its stop check every this many
/// kicks (a kick and its repair take microseconds).
pub const KICKS_PER_STOP_CHECK: usize = 16;

/// Neighbours per node that the moves consider.
pub const ITERATED_NEIGHBOURS: usize = 10;

/// Longest segment a kick swaps (and the window it is drawn in): kicks stay
/// local so that the local search repairs them in few moves.
pub const KICK_SEGMENT_LENGTH: usize = 50;

/// Tours shorter than this are left to [`super::improve_route`]: kicks need
/// room for three segments.
pub const ITERATED_MIN_NODES: usize = 8;

/// The tour being improved: the order, each node's position, and the
/// nearest neighbours, all over local indices `0..n` (`nodes` maps them to
/// the instance's nodes).
struct Tour<'a> {
    instance: &'a Instance,
    nodes: Vec<usize>,
    order: Vec<usize>,
    position: Vec<usize>,
    neighbours: Vec<Vec<usize>>,
    epsilon: f64,
}

impl Tour<'_> {
    fn distance(&self, a: usize, b: usize) -> f64 {
        self.instance.distance(self.nodes[a], self.nodes[b])
    }

    fn len(&self) -> usize {
        self.order.len()
    }

    fn next(&self, local: usize) -> usize {
        self.order[(self.position[local] + 1) % self.len()]
    }

    fn previous(&self, local: usize) -> usize {
        self.order[(self.position[local] + self.len() - 1) % self.len()]
    }

    fn length(&self) -> f64 {
        (0..self.len())
            .map(|index| self.distance(self.order[index], self.order[(index + 1) % self.len()]))
            .sum()
    }

    fn reposition(&mut self, from: usize, to: usize) {
        for index in from..=to {
            self.position[self.order[index]] = index;
        }
    }

    /// Reverses the cyclic stretch of positions `from..=to` (forward), or
    /// its complement when that is shorter (the same tour).
    fn reverse(&mut self, from: usize, to: usize) {
        let count = self.len();
        let mut span = (to + count - from) % count + 1;
        let (mut left, mut right) = (from, to);
        if 2 * span > count {
            left = (to + 1) % count;
            right = (from + count - 1) % count;
            span = count - span;
        }
        for _ in 0..span / 2 {
            self.order.swap(left, right);
            self.position[self.order[left]] = left;
            self.position[self.order[right]] = right;
            left = (left + 1) % count;
            right = (right + count - 1) % count;
        }
    }

    /// The best improving 2-opt move at `a`, applied: for `a`'s successor
    /// (then predecessor) `b` and each neighbour `c` closer to `a` than
    /// `b`, replaces `ab` and `cd` (`d` on the same side of `c`) by `ac`
    /// and `bd`. Returns the four nodes whose edges changed.
    fn two_opt(&mut self, a: usize) -> Option<[usize; 4]> {
        let mut best: Option<(f64, bool, usize)> = None;
        for forward in [true, false] {
            let b = if forward {
                self.next(a)
            } else {
                self.previous(a)
            };
            let ab = self.distance(a, b);
            for &c in &self.neighbours[a] {
                let ac = self.distance(a, c);
                if ac >= ab - self.epsilon {
                    break;
                }
                let d = if forward {
                    self.next(c)
                } else {
                    self.previous(c)
                };
                if c == b || d == a {
                    continue;
                }
                let delta = ac + self.distance(b, d) - ab - self.distance(c, d);
                if delta < -self.epsilon && best.is_none_or(|(value, ..)| delta < value) {
                    best = Some((delta, forward, c));
                }
            }
        }
        let (_, forward, c) = best?;
        let (b, d) = if forward {
            (self.next(a), self.next(c))
        } else {
            (self.previous(a), self.previous(c))
        };
        // Forward: a b ... c d becomes a c ... b d (reverse b..=c).
        // Backward: d c ... b a becomes d b ... c a (reverse c..=b).
        if forward {
            self.reverse(self.position[b], self.position[c]);
        } else {
            self.reverse(self.position[c], self.position[b]);
        }
        Some([a, b, c, d])
    }

    /// The best improving Or-opt move of a segment of 1 to 3 nodes starting
    /// at `a` (forward), applied: the segment is moved, either orientation,
    /// between a neighbour of one of its ends and that neighbour's
    /// successor. Segments through position 0 wrap and are skipped (the
    /// order is rotated between rounds). Returns the nodes whose edges
    /// changed.
    fn or_opt(&mut self, a: usize) -> Option<[usize; 6]> {
        let count = self.len();
        let start = self.position[a];
        let mut best: Option<(f64, usize, usize, bool)> = None;
        for size in 1..=3usize {
            let stop = start + size - 1;
            if start == 0 || stop + 1 >= count {
                break;
            }
            let (first, last) = (self.order[start], self.order[stop]);
            let (before, after) = (self.order[start - 1], self.order[stop + 1]);
            let saving = self.distance(before, first) + self.distance(last, after)
                - self.distance(before, after);
            if saving <= self.epsilon {
                continue;
            }
            for end in [first, last] {
                for &c in &self.neighbours[end] {
                    if self.distance(end, c) >= saving - self.epsilon {
                        break;
                    }
                    let at = self.position[c];
                    if (start..=stop).contains(&at) || at + 1 == start {
                        continue;
                    }
                    let v = self.order[(at + 1) % count];
                    if at + 1 == count {
                        // Inserting between the last and the first node wraps.
                        continue;
                    }
                    let base = self.distance(c, v);
                    let kept = self.distance(c, first) + self.distance(last, v) - base;
                    let flipped = self.distance(c, last) + self.distance(first, v) - base;
                    let (added, reversed) = if flipped < kept {
                        (flipped, true)
                    } else {
                        (kept, false)
                    };
                    let delta = added - saving;
                    if delta < -self.epsilon && best.is_none_or(|(value, ..)| delta < value) {
                        best = Some((delta, size, at, reversed));
                    }
                }
            }
        }
        let (_, size, at, reversed) = best?;
        let stop = start + size - 1;
        let (first, last) = (self.order[start], self.order[stop]);
        let (before, after) = (self.order[start - 1], self.order[stop + 1]);
        let c = self.order[at];
        let v = self.order[at + 1];
        let (low, high, placed) = if at > stop {
            self.order[start..=at].rotate_left(size);
            (start, at, at + 1 - size)
        } else {
            self.order[at + 1..=stop].rotate_right(size);
            (at + 1, stop, at + 1)
        };
        if reversed {
            self.order[placed..placed + size].reverse();
        }
        self.reposition(low, high);
        Some([before, after, first, last, c, v])
    }

    /// Local search from the nodes of `queue` until no move improves.
    fn descend(&mut self, queue: &mut VecDeque<usize>, queued: &mut [bool]) {
        while let Some(a) = queue.pop_front() {
            queued[a] = false;
            let touched: Vec<usize> = if let Some(nodes) = self.two_opt(a) {
                nodes.to_vec()
            } else if let Some(nodes) = self.or_opt(a) {
                nodes.to_vec()
            } else {
                continue;
            };
            for node in touched {
                if !queued[node] {
                    queued[node] = true;
                    queue.push_back(node);
                }
            }
        }
    }

    /// Swaps two adjacent segments inside a random window (a double
    /// bridge) and returns the six nodes at the changed edges.
    fn kick(&mut self, random: &mut Rng) -> [usize; 6] {
        let count = self.len();
        let window = (KICK_SEGMENT_LENGTH * 2).min(count - 2);
        let origin = random.below(count - window - 1);
        // Positions origin < cut < end, both segments non-empty.
        let cut = origin + 1 + random.below(window - 1);
        let end = cut + 1 + random.below(origin + window - cut);
        let before = self.order[origin];
        let (first_start, first_end) = (self.order[origin + 1], self.order[cut]);
        let (second_start, second_end) = (self.order[cut + 1], self.order[end]);
        let after = self.order[(end + 1) % count];
        self.order[origin + 1..=end].rotate_left(cut - origin);
        self.reposition(origin + 1, end);
        [
            before,
            first_start,
            first_end,
            second_start,
            second_end,
            after,
        ]
    }
}

/// Improves the order of a closed tour `route` (every node once; the tour
/// returns from the last to the first) by iterated local search with
/// `kicks` kicks drawn from `seed`; returns a rotation of the improved tour
/// that starts with `route[0]`. The tour's travel never increases; tours of
/// fewer than [`ITERATED_MIN_NODES`] nodes are returned as they are.
pub fn iterated_tour_search(
    instance: &Instance,
    route: &[usize],
    kicks: usize,
    seed: u64,
) -> Vec<usize> {
    iterated_tour_search_until(instance, route, kicks, seed, &mut StopCheck::never())
}

/// [`iterated_tour_search`] that stops kicking when `stop` reports a limit
/// (looked at every [`KICKS_PER_STOP_CHECK`] kicks), with the best tour so
/// far.
pub fn iterated_tour_search_until(
    instance: &Instance,
    route: &[usize],
    kicks: usize,
    seed: u64,
    stop: &mut StopCheck,
) -> Vec<usize> {
    let count = route.len();
    if count < ITERATED_MIN_NODES {
        return route.to_vec();
    }
    let nodes = route.to_vec();
    let neighbours: Vec<Vec<usize>> = (0..count)
        .map(|a| {
            let mut others: Vec<usize> = (0..count).filter(|&b| b != a).collect();
            let key = |b: &usize| instance.distance(nodes[a], nodes[*b]);
            others.sort_by(|x, y| key(x).total_cmp(&key(y)).then(x.cmp(y)));
            others.truncate(ITERATED_NEIGHBOURS);
            others
        })
        .collect();
    let mut tour = Tour {
        instance,
        nodes,
        order: (0..count).collect(),
        position: (0..count).collect(),
        neighbours,
        epsilon: travel_epsilon(instance),
    };
    let mut queue: VecDeque<usize> = (0..count).collect();
    let mut queued = vec![true; count];
    tour.descend(&mut queue, &mut queued);
    let mut length = tour.length();
    let mut random = Rng::new(seed);
    let mut saved = tour.order.clone();
    for kick in 0..kicks {
        if kick % KICKS_PER_STOP_CHECK == 0 && stop.check().is_some() {
            break;
        }
        // Every so often turn the order so that moves near position 0
        // (which Or-opt skips) are tried too.
        if kick % 64 == 63 {
            tour.order.rotate_left(count / 3);
            tour.reposition(0, count - 1);
        }
        saved.clone_from(&tour.order);
        for node in tour.kick(&mut random) {
            if !queued[node] {
                queued[node] = true;
                queue.push_back(node);
            }
        }
        tour.descend(&mut queue, &mut queued);
        let kicked = tour.length();
        if kicked < length + tour.epsilon {
            length = kicked;
        } else {
            tour.order.clone_from(&saved);
            tour.reposition(0, count - 1);
        }
    }
    let first = tour.position[0];
    tour.order.rotate_left(first);
    let improved: Vec<usize> = tour.order.iter().map(|&local| route[local]).collect();
    let before: f64 = (0..count)
        .map(|index| instance.distance(route[index], route[(index + 1) % count]))
        .sum();
    let after: f64 = (0..count)
        .map(|index| instance.distance(improved[index], improved[(index + 1) % count]))
        .sum();
    if after <= before {
        improved
    } else {
        route.to_vec()
    }
}
