//! Exact nearest-point queries between raster point sets, pruned by tiles.
//!
//! Points are bucketed into square tiles; a tile pair whose bounding boxes
//! are farther apart than the best value found so far is skipped. The
//! answers are exactly those of the brute-force double loop (same
//! floating-point distances), only faster: the region distances `e_d` and
//! the layered pose path both use it.

use std::collections::HashMap;

use crate::deadline::Deadline;
use crate::geometry::Point;

/// Edge of a tile, in raster cells.
pub const TILE_CELLS: f64 = 16.0;

#[derive(Debug, Clone)]
struct Tile {
    low: Point,
    high: Point,
    start: usize,
    end: usize,
    min_weight: f64,
}

/// A weighted point set bucketed into tiles.
#[derive(Debug, Clone)]
pub struct TiledPoints {
    points: Vec<Point>,
    weights: Vec<f64>,
    original: Vec<usize>,
    tiles: Vec<Tile>,
}

impl TiledPoints {
    /// Buckets points (with one weight each) into tiles of `tile` metres.
    pub fn new(points: &[Point], weights: &[f64], tile: f64) -> TiledPoints {
        let mut buckets: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
        for (index, point) in points.iter().enumerate() {
            let key = (
                (point.x / tile).floor() as i64,
                (point.y / tile).floor() as i64,
            );
            buckets.entry(key).or_default().push(index);
        }
        let mut keys: Vec<(i64, i64)> = buckets.keys().copied().collect();
        keys.sort_unstable();
        let mut sorted_points = Vec::with_capacity(points.len());
        let mut sorted_weights = Vec::with_capacity(points.len());
        let mut original = Vec::with_capacity(points.len());
        let mut tiles = Vec::with_capacity(keys.len());
        for key in keys {
            let start = sorted_points.len();
            let mut low = Point::new(f64::INFINITY, f64::INFINITY);
            let mut high = Point::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
            let mut min_weight = f64::INFINITY;
            for &index in &buckets[&key] {
                let point = points[index];
                low = Point::new(low.x.min(point.x), low.y.min(point.y));
                high = Point::new(high.x.max(point.x), high.y.max(point.y));
                min_weight = min_weight.min(weights[index]);
                sorted_points.push(point);
                sorted_weights.push(weights[index]);
                original.push(index);
            }
            tiles.push(Tile {
                low,
                high,
                start,
                end: sorted_points.len(),
                min_weight,
            });
        }
        TiledPoints {
            points: sorted_points,
            weights: sorted_weights,
            original,
            tiles,
        }
    }

    /// Unweighted points.
    pub fn unweighted(points: &[Point], tile: f64) -> TiledPoints {
        TiledPoints::new(points, &vec![0.0; points.len()], tile)
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}

fn box_distance_squared(first: &Tile, second: &Tile) -> f64 {
    let dx = (first.low.x - second.high.x)
        .max(second.low.x - first.high.x)
        .max(0.0);
    let dy = (first.low.y - second.high.y)
        .max(second.low.y - first.high.y)
        .max(0.0);
    dx * dx + dy * dy
}

fn box_distance(first: &Tile, second: &Tile) -> f64 {
    box_distance_squared(first, second).sqrt()
}

/// For every query point (in the order they were given), the least
/// `weight(s) + |query - s|` over the sources `s`, and the index of that
/// source as given. Ties go to the lowest source index.
///
/// The deadline is looked at before each tile of queries; `None` when it
/// has passed before every answer was found.
pub fn weighted_nearest(
    sources: &TiledPoints,
    queries: &TiledPoints,
    deadline: &Deadline,
) -> Option<Vec<(f64, usize)>> {
    let mut answers = vec![(f64::INFINITY, usize::MAX); queries.len()];
    let mut order: Vec<(f64, usize)> = Vec::with_capacity(sources.tiles.len());
    for query_tile in &queries.tiles {
        if deadline.expired() {
            return None;
        }
        order.clear();
        order.extend(
            sources
                .tiles
                .iter()
                .enumerate()
                .map(|(index, tile)| (tile.min_weight + box_distance(tile, query_tile), index)),
        );
        order.sort_by(|a, b| a.0.total_cmp(&b.0));
        for position in query_tile.start..query_tile.end {
            let query = queries.points[position];
            let mut best = (f64::INFINITY, usize::MAX);
            for &(bound, tile_index) in &order {
                if bound > best.0 {
                    break;
                }
                let tile = &sources.tiles[tile_index];
                for source in tile.start..tile.end {
                    let value = sources.weights[source] + sources.points[source].distance(query);
                    let index = sources.original[source];
                    if value < best.0 || (value == best.0 && index < best.1) {
                        best = (value, index);
                    }
                }
            }
            answers[queries.original[position]] = best;
        }
    }
    Some(answers)
}

/// The least distance between two point sets (infinite if one is empty).
pub fn least_distance(first: &TiledPoints, second: &TiledPoints) -> f64 {
    // First pass: the closest pair of tiles gives an upper bound; second
    // pass: every tile pair whose boxes are not farther apart than it.
    let mut closest = (f64::INFINITY, 0, 0);
    for (first_index, first_tile) in first.tiles.iter().enumerate() {
        for (second_index, second_tile) in second.tiles.iter().enumerate() {
            let bound = box_distance_squared(first_tile, second_tile);
            if bound < closest.0 {
                closest = (bound, first_index, second_index);
            }
        }
    }
    if closest.0.is_infinite() {
        return f64::INFINITY;
    }
    let pair_squared = |first_tile: &Tile, second_tile: &Tile| {
        let mut best = f64::INFINITY;
        for a in &first.points[first_tile.start..first_tile.end] {
            for b in &second.points[second_tile.start..second_tile.end] {
                let (dx, dy) = (a.x - b.x, a.y - b.y);
                best = best.min(dx * dx + dy * dy);
            }
        }
        best
    };
    let mut best_squared = pair_squared(&first.tiles[closest.1], &second.tiles[closest.2]);
    for first_tile in &first.tiles {
        for second_tile in &second.tiles {
            if box_distance_squared(first_tile, second_tile) < best_squared {
                best_squared = best_squared.min(pair_squared(first_tile, second_tile));
            }
        }
    }
    best_squared.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn points_strategy() -> impl Strategy<Value = Vec<(i32, i32, u8)>> {
        proptest::collection::vec((0..60i32, 0..60i32, 0..50u8), 1..80)
    }

    fn to_points(raw: &[(i32, i32, u8)]) -> (Vec<Point>, Vec<f64>) {
        raw.iter()
            .map(|&(x, y, w)| {
                (
                    Point::new(x as f64 * 0.01 + 0.005, y as f64 * 0.01 + 0.005),
                    w as f64 * 0.003,
                )
            })
            .unzip()
    }

    proptest! {
        #[test]
        fn weighted_nearest_equals_brute_force(sources in points_strategy(), queries in points_strategy()) {
            let (source_points, weights) = to_points(&sources);
            let (query_points, _) = to_points(&queries);
            let tiled_sources = TiledPoints::new(&source_points, &weights, 0.08);
            let tiled_queries = TiledPoints::unweighted(&query_points, 0.08);
            let answers = weighted_nearest(&tiled_sources, &tiled_queries, &Deadline::none())
                .expect("no deadline");
            for (query, answer) in query_points.iter().zip(&answers) {
                let mut best = (f64::INFINITY, usize::MAX);
                for (index, (source, weight)) in source_points.iter().zip(&weights).enumerate() {
                    let value = weight + source.distance(*query);
                    if value < best.0 {
                        best = (value, index);
                    }
                }
                prop_assert_eq!(*answer, best);
            }
        }

        #[test]
        fn least_distance_equals_brute_force(first in points_strategy(), second in points_strategy()) {
            let (first_points, _) = to_points(&first);
            let (second_points, _) = to_points(&second);
            let brute = first_points
                .iter()
                .flat_map(|a| second_points.iter().map(move |b| a.distance(*b)))
                .fold(f64::INFINITY, f64::min);
            let fast = least_distance(
                &TiledPoints::unweighted(&first_points, 0.08),
                &TiledPoints::unweighted(&second_points, 0.08),
            );
            prop_assert!((fast - brute).abs() <= 1e-12, "{} vs {}", fast, brute);
        }
    }
}
