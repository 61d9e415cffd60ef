//! Exact nearest-point queries between raster point sets.
//!
//! [`weighted_nearest`] (the layered pose path) buckets points into square
//! tiles; a tile whose bounding box is farther than the best value found so
//! far is skipped. [`least_cell_distance`] (the region distances `e_d`)
//! works on whole cells of one raster: a [`CellLines`] lists a set's cells
//! line by line (rows, and columns) as runs of consecutive cells, and a
//! pair of lines (or of blocks of lines) is looked at only while its
//! distance is not more than the best found so far. The answers are exactly those of the brute-force double loop
//! (the same floating-point distances, bit for bit), only faster.

use std::collections::HashMap;

use crate::deadline::Deadline;
use crate::geometry::Point;
use crate::obstacles::Obstacles;
use crate::raster::Raster;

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

fn box_distance(first: &Tile, second: &Tile) -> f64 {
    let dx = (first.low.x - second.high.x)
        .max(second.low.x - first.high.x)
        .max(0.0);
    let dy = (first.low.y - second.high.y)
        .max(second.low.y - first.high.y)
        .max(0.0);
    (dx * dx + dy * dy).sqrt()
}

/// The distance from a point to a tile's box (0 inside): never more than
/// the point's floating-point distance to a point of the tile (each step,
/// a difference, a square, a sum and the root, is monotone under rounding).
fn point_box_distance(point: Point, tile: &Tile) -> f64 {
    let dx = (tile.low.x - point.x).max(point.x - tile.high.x).max(0.0);
    let dy = (tile.low.y - point.y).max(point.y - tile.high.y).max(0.0);
    (dx * dx + dy * dy).sqrt()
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
    weighted_nearest_where(sources, queries, deadline, |_, _| true)
}

/// [`weighted_nearest`] over the sources `s` that `allowed(s, query)`
/// admits (the answer is `(infinity, usize::MAX)` where none does): the
/// layered pose path around obstacles admits a source whose segment to the
/// query is free. `allowed` is called only for a source that would improve
/// the answer.
pub fn weighted_nearest_where(
    sources: &TiledPoints,
    queries: &TiledPoints,
    deadline: &Deadline,
    allowed: impl Fn(Point, Point) -> bool,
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
                // The same bound from the query point itself, not its tile:
                // no source of the tile can improve the answer past it.
                if tile.min_weight + point_box_distance(query, tile) > best.0 {
                    continue;
                }
                for source in tile.start..tile.end {
                    // A source that cannot come down to `best` costs no
                    // square root: its weight passes it, or its squared
                    // distance passes the room left, raised by
                    // [`VALUE_MARGIN`] and [`SQUARED_MARGIN`] against
                    // rounding (the value is then above `best`, no tie).
                    let weight = sources.weights[source];
                    if weight > best.0 {
                        continue;
                    }
                    let point = sources.points[source];
                    let room = best.0 - weight + best.0 * VALUE_MARGIN;
                    let (dx, dy) = (point.x - query.x, point.y - query.y);
                    if dx * dx + dy * dy > room * room * (1.0 + SQUARED_MARGIN) {
                        continue;
                    }
                    let value = weight + point.distance(query);
                    let index = sources.original[source];
                    if (value < best.0 || (value == best.0 && index < best.1))
                        && allowed(sources.points[source], query)
                    {
                        best = (value, index);
                    }
                }
            }
            answers[queries.original[position]] = best;
        }
    }
    Some(answers)
}

/// The least distance between a point of `first` and one of `second`
/// whose segment enters no obstacle, if it is below `upper`; `upper`
/// otherwise. `lower` is a lower bound of every distance between the two
/// sets (their least straight distance): the search stops when it finds
/// a free pair that far apart. Tile pairs are looked at in increasing
/// distance of their boxes while that is below the best found; a pair of
/// tiles whose joint box meets no obstacle's box has every segment free
/// and skips the test, and one whose every segment one convex obstacle
/// blocks ([`Obstacles::blocks_boxes`]) is skipped.
/// The answer is the brute-force minimum over the free pairs (the same
/// floating-point distances) whenever that is below `upper`.
pub fn least_free_distance(
    first: &TiledPoints,
    second: &TiledPoints,
    (lower, upper): (f64, f64),
    obstacles: &Obstacles,
) -> f64 {
    let mut pairs: Vec<(f64, u32, u32)> = Vec::new();
    for (first_index, first_tile) in first.tiles.iter().enumerate() {
        for (second_index, second_tile) in second.tiles.iter().enumerate() {
            let bound = box_distance(first_tile, second_tile);
            if bound < upper {
                pairs.push((bound, first_index as u32, second_index as u32));
            }
        }
    }
    // The nearest pair of tiles first: it usually holds a free pair at the
    // lower bound, and then the others need no sorting.
    let mut best = upper;
    if let Some(nearest) = (0..pairs.len()).min_by(|&a, &b| pairs[a].0.total_cmp(&pairs[b].0)) {
        let (_, first_index, second_index) = pairs.swap_remove(nearest);
        best = free_pairs_of_tiles(first, second, (first_index, second_index), best, obstacles);
    }
    if best <= lower {
        return best;
    }
    // `best` only falls: a pair of tiles not nearer than it now never is.
    pairs.retain(|&(bound, _, _)| bound < best);
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (bound, first_index, second_index) in pairs {
        if bound >= best || best <= lower {
            break;
        }
        best = free_pairs_of_tiles(first, second, (first_index, second_index), best, obstacles);
    }
    best
}

/// Point pairs of two tiles above which [`Obstacles::blocks_boxes`] (4
/// segment tests per obstacle) is asked first whether every segment
/// between them is blocked.
const BLOCK_CHECK_PAIRS: usize = 16;

/// The least of `best` and the distances below it between a point of tile
/// `first_index` of `first` and one of tile `second_index` of `second`
/// whose segment is free (see [`least_free_distance`]).
fn free_pairs_of_tiles(
    first: &TiledPoints,
    second: &TiledPoints,
    (first_index, second_index): (u32, u32),
    mut best: f64,
    obstacles: &Obstacles,
) -> f64 {
    let (first_tile, second_tile) = (
        &first.tiles[first_index as usize],
        &second.tiles[second_index as usize],
    );
    let low = Point::new(
        first_tile.low.x.min(second_tile.low.x),
        first_tile.low.y.min(second_tile.low.y),
    );
    let high = Point::new(
        first_tile.high.x.max(second_tile.high.x),
        first_tile.high.y.max(second_tile.high.y),
    );
    let clear = !obstacles.meets_box(low, high);
    if !clear
        && (first_tile.end - first_tile.start) * (second_tile.end - second_tile.start)
            > BLOCK_CHECK_PAIRS
        && obstacles.blocks_boxes(
            (first_tile.low, first_tile.high),
            (second_tile.low, second_tile.high),
        )
    {
        return best;
    }
    // Squared distances are compared first, with a margin of
    // [`SQUARED_MARGIN`] against rounding, so that a point (or a pair)
    // that cannot come below `best` costs no square root; a pair that can
    // is measured by `Point::distance`, as the brute force does.
    let (low, high) = (second_tile.low, second_tile.high);
    let mut reach = best * best * (1.0 + SQUARED_MARGIN);
    for &from in &first.points[first_tile.start..first_tile.end] {
        let dx = (low.x - from.x).max(from.x - high.x).max(0.0);
        let dy = (low.y - from.y).max(from.y - high.y).max(0.0);
        if dx * dx + dy * dy > reach {
            continue;
        }
        for &to in &second.points[second_tile.start..second_tile.end] {
            let (dx, dy) = (from.x - to.x, from.y - to.y);
            if dx * dx + dy * dy > reach {
                continue;
            }
            let length = from.distance(to);
            if length < best && (clear || obstacles.segment_free(from, to)) {
                best = length;
                reach = best * best * (1.0 + SQUARED_MARGIN);
            }
        }
    }
    best
}

/// Relative margin of a squared-distance comparison in
/// [`free_pairs_of_tiles`] and [`weighted_nearest_where`]: far above the
/// rounding of a squared distance (a few units of 1e-16), far below any
/// difference of cell distances.
const SQUARED_MARGIN: f64 = 1e-9;

/// The room a source of [`weighted_nearest_where`] may have to the best
/// value is raised by this share of that value before the source is
/// skipped, so that the rounding of `best - weight` (a unit of `best`'s
/// last place) cannot skip a source at the best value.
const VALUE_MARGIN: f64 = 1e-12;

/// One orientation of a [`CellLines`]: the cells grouped by line (row or
/// column), each line's cells as runs of consecutive positions along it
/// (columns or rows), increasing.
#[derive(Debug, Clone, Default)]
struct Lines {
    /// Index of the first line.
    first: usize,
    /// `offsets[k]..offsets[k + 1]` are the runs of line `first + k`.
    offsets: Vec<u32>,
    /// Runs of cells (first and last position), line after line, each
    /// line's increasing and separated by at least one missing position.
    runs: Vec<(u32, u32)>,
    /// Least and greatest position of each line (`(u32::MAX, 0)` for a
    /// line without cells).
    spans: Vec<(u32, u32)>,
    /// Least and greatest position over each block of [`BLOCK_LINES`]
    /// lines (the first block starts at the first line).
    block_spans: Vec<(u32, u32)>,
}

/// Lines per block of [`Lines::block_spans`]: a block whose positions are
/// too far from a line is skipped whole.
const BLOCK_LINES: usize = 8;

/// The union of position ranges (`(u32::MAX, 0)` is empty).
fn span_union(spans: &[(u32, u32)]) -> (u32, u32) {
    spans
        .iter()
        .fold((u32::MAX, 0), |(low, high), &(line_low, line_high)| {
            (low.min(line_low), high.max(line_high))
        })
}

impl Lines {
    /// Lines of `(line, position)` pairs, any order.
    fn new(mut cells: Vec<(u32, u32)>) -> Lines {
        cells.sort_unstable();
        let Some(&(first, _)) = cells.first() else {
            return Lines::default();
        };
        cells.dedup();
        let last = cells[cells.len() - 1].0;
        let mut offsets = Vec::with_capacity((last - first) as usize + 2);
        let mut runs: Vec<(u32, u32)> = Vec::new();
        offsets.push(0);
        let mut line = first;
        for (cell_line, position) in cells {
            if line < cell_line {
                while line < cell_line {
                    offsets.push(runs.len() as u32);
                    line += 1;
                }
            } else if let Some(run) = runs[*offsets.last().unwrap_or(&0) as usize..].last() {
                if run.1 + 1 == position {
                    let end = runs.len() - 1;
                    runs[end].1 = position;
                    continue;
                }
            }
            runs.push((position, position));
        }
        offsets.push(runs.len() as u32);
        let spans: Vec<(u32, u32)> = offsets
            .windows(2)
            .map(|bounds| {
                let line = &runs[bounds[0] as usize..bounds[1] as usize];
                match (line.first(), line.last()) {
                    (Some(&(low, _)), Some(&(_, high))) => (low, high),
                    _ => (u32::MAX, 0),
                }
            })
            .collect();
        let block_spans = spans.chunks(BLOCK_LINES).map(span_union).collect();
        Lines {
            first: first as usize,
            offsets,
            runs,
            spans,
            block_spans,
        }
    }

    /// Index of the last line.
    fn last(&self) -> usize {
        self.first + self.count() - 1
    }

    /// Number of lines from the first to the last.
    fn count(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// The runs of line `first + index`.
    fn line(&self, index: usize) -> &[(u32, u32)] {
        &self.runs[self.offsets[index] as usize..self.offsets[index + 1] as usize]
    }
}

/// A set of cells of one raster, listed by row and by column, for
/// [`least_cell_distance`].
#[derive(Debug, Clone, Default)]
pub struct CellLines {
    by_row: Lines,
    by_column: Lines,
}

impl CellLines {
    /// The cells with linear indices `cells` (row-major, any order) of a
    /// raster with `columns` columns.
    pub fn new(cells: impl Iterator<Item = usize> + Clone, columns: usize) -> CellLines {
        let grid = |cell: usize| ((cell / columns) as u32, (cell % columns) as u32);
        let by_row: Vec<(u32, u32)> = cells.map(grid).collect();
        // The same cells column by column, by a counting sort on the
        // column: stable, so row-major cells (a region's) come out sorted
        // and `Lines::new`'s sort only checks them.
        let (low, high) = by_row
            .iter()
            .fold((u32::MAX, 0), |(low, high), &(_, column)| {
                (low.min(column), high.max(column))
            });
        let mut by_column = vec![(0, 0); by_row.len()];
        if !by_row.is_empty() {
            let mut starts = vec![0usize; (high - low) as usize + 2];
            for &(_, column) in &by_row {
                starts[(column - low) as usize + 1] += 1;
            }
            for index in 1..starts.len() {
                starts[index] += starts[index - 1];
            }
            for &(row, column) in &by_row {
                let next = &mut starts[(column - low) as usize];
                by_column[*next] = (column, row);
                *next += 1;
            }
        }
        CellLines {
            by_row: Lines::new(by_row),
            by_column: Lines::new(by_column),
        }
    }

    /// Whether there are no cells.
    pub fn is_empty(&self) -> bool {
        self.by_row.runs.is_empty()
    }
}

/// The gap between the integer ranges `[low_a, high_a]` and `[low_b,
/// high_b]` (0 if they overlap).
fn range_gap(low_a: usize, high_a: usize, low_b: usize, high_b: usize) -> usize {
    low_b
        .saturating_sub(high_a)
        .max(low_a.saturating_sub(high_b))
}

/// The least distance between the centres of two cell sets of `raster`
/// (infinite if one is empty): exactly the brute-force
/// `min sqrt(dx^2 + dy^2)` over every pair of centres
/// ([`Raster::center`]), bit for bit.
///
/// The search runs in whole cells: the integer squared distance `dr^2 +
/// dc^2` of the closest pairs, and among the pairs of that integer value
/// the least floating-point `dx^2 + dy^2`. The floating-point values keep
/// the integer order (their rounding is many orders of magnitude below one
/// cell's `resolution^2`), so that is the brute-force minimum. The sets are
/// read along rows, or along columns when their bounding boxes are farther
/// apart across columns than across rows, so that the lines looked at are
/// the few facing the other set: a pair of blocks of 8 lines
/// (`BLOCK_LINES`), or of lines, is skipped when the distance between
/// their lines and their ranges of positions is already more than the best
/// found. Within two lines only the facing ends of their runs can be
/// closest.
pub fn least_cell_distance(raster: &Raster, first: &CellLines, second: &CellLines) -> f64 {
    least_cells::<Squared>(raster, first, second)
        .squared()
        .sqrt()
}

/// [`least_cell_distance`] with a pair of cell centres at that distance:
/// `(distance, a, b)`, `a` of `first` and `b` of `second` (infinite and
/// two origin points if a set is empty).
pub fn least_cell_pair(
    raster: &Raster,
    first: &CellLines,
    second: &CellLines,
) -> (f64, Point, Point) {
    let best = least_cells::<SquaredWithPair>(raster, first, second);
    (best.1.sqrt(), best.2, best.3)
}

/// The search of [`least_cell_distance`], keeping what `B` keeps.
fn least_cells<B: Closest>(raster: &Raster, first: &CellLines, second: &CellLines) -> B {
    if first.is_empty() || second.is_empty() {
        return B::start();
    }
    let row_gap = range_gap(
        first.by_row.first,
        first.by_row.first + first.by_row.count() - 1,
        second.by_row.first,
        second.by_row.first + second.by_row.count() - 1,
    );
    let column_gap = range_gap(
        first.by_column.first,
        first.by_column.first + first.by_column.count() - 1,
        second.by_column.first,
        second.by_column.first + second.by_column.count() - 1,
    );
    // The distance is symmetric (and so is its floating-point value:
    // `(a - b)^2 == (b - a)^2`), so the set of fewer lines is read line by
    // line against the other; the pair is put back in the sets' order.
    if column_gap > row_gap {
        let (a, b, swapped) = fewer_lines_first(&first.by_column, &second.by_column);
        least_along::<B>(a, b, |column, row| raster.center(row, column)).in_order(swapped)
    } else {
        let (a, b, swapped) = fewer_lines_first(&first.by_row, &second.by_row);
        least_along::<B>(a, b, |row, column| raster.center(row, column)).in_order(swapped)
    }
}

/// What the nearest-cell search keeps: the least integer squared distance
/// and, among pairs of that value, the least floating-point one, and
/// possibly the pair.
trait Closest: Copy {
    /// Nothing found yet.
    fn start() -> Self;
    /// The least integer squared distance so far.
    fn value(&self) -> u64;
    /// The least floating-point squared distance so far.
    fn squared(&self) -> f64;
    /// Offers a pair of integer value `value` and floating-point squared
    /// distance `squared`, no more than [`Closest::value`].
    fn offer(&mut self, value: u64, squared: f64, a: Point, b: Point);
    /// The pair with its points swapped back when the sets were.
    fn in_order(self, swapped: bool) -> Self;
}

/// The distance only (the obstacle-free region distances).
#[derive(Clone, Copy)]
struct Squared(u64, f64);

impl Closest for Squared {
    fn start() -> Self {
        Squared(u64::MAX, f64::INFINITY)
    }
    fn value(&self) -> u64 {
        self.0
    }
    fn squared(&self) -> f64 {
        self.1
    }
    #[inline]
    fn offer(&mut self, value: u64, squared: f64, _: Point, _: Point) {
        if value < self.0 {
            *self = Squared(value, squared);
        } else {
            self.1 = self.1.min(squared);
        }
    }
    fn in_order(self, _: bool) -> Self {
        self
    }
}

/// The distance and a pair at it (the geodesic region distances).
#[derive(Clone, Copy)]
struct SquaredWithPair(u64, f64, Point, Point);

impl Closest for SquaredWithPair {
    fn start() -> Self {
        SquaredWithPair(u64::MAX, f64::INFINITY, Point::default(), Point::default())
    }
    fn value(&self) -> u64 {
        self.0
    }
    fn squared(&self) -> f64 {
        self.1
    }
    fn offer(&mut self, value: u64, squared: f64, a: Point, b: Point) {
        if value < self.0 || squared < self.1 {
            *self = SquaredWithPair(value, squared, a, b);
        }
    }
    fn in_order(self, swapped: bool) -> Self {
        if swapped {
            SquaredWithPair(self.0, self.1, self.3, self.2)
        } else {
            self
        }
    }
}

/// The two sets, the one of fewer lines first.
fn fewer_lines_first<'a>(first: &'a Lines, second: &'a Lines) -> (&'a Lines, &'a Lines, bool) {
    if second.count() < first.count() {
        (second, first, true)
    } else {
        (first, second, false)
    }
}

/// The least floating-point squared distance between two nonempty cell
/// sets read along one orientation (`center(line, position)` gives a cell's
/// centre), among the pairs of least integer squared distance.
///
/// The pair of blocks of [`BLOCK_LINES`] lines of least lower bound (the
/// squared distance between their line ranges plus that between their
/// position ranges) is looked at first, then every pair of blocks whose
/// bound does not pass the best value found; within two blocks, a pair of
/// lines is looked at when its own bound does not pass it.
fn least_along<B: Closest>(
    first: &Lines,
    second: &Lines,
    center: impl Fn(usize, usize) -> Point,
) -> B {
    let mut best = B::start();
    let block_lines = |lines: &Lines, block: usize| {
        let low = lines.first + block * BLOCK_LINES;
        (low, (low + BLOCK_LINES - 1).min(lines.last()))
    };
    let bound = |block_a: usize, block_b: usize| -> Option<u64> {
        let (low_a, high_a) = first.block_spans[block_a];
        let (low_b, high_b) = second.block_spans[block_b];
        if low_a > high_a || low_b > high_b {
            return None;
        }
        let (first_line_a, last_line_a) = block_lines(first, block_a);
        let (first_line_b, last_line_b) = block_lines(second, block_b);
        Some(
            square(range_gap(
                first_line_a,
                last_line_a,
                first_line_b,
                last_line_b,
            )) + square(range_gap(
                low_a as usize,
                high_a as usize,
                low_b as usize,
                high_b as usize,
            )),
        )
    };
    let block_pairs = || {
        (0..first.block_spans.len()).flat_map(|block_a| {
            (0..second.block_spans.len()).map(move |block_b| (block_a, block_b))
        })
    };
    let visit_blocks = |block_a: usize, block_b: usize, best: &mut B| {
        let (first_line_a, last_line_a) = block_lines(first, block_a);
        let (first_line_b, last_line_b) = block_lines(second, block_b);
        for line_a in first_line_a..=last_line_a {
            let (low_a, high_a) = first.spans[line_a - first.first];
            if low_a > high_a {
                continue;
            }
            for line_b in first_line_b..=last_line_b {
                let (low_b, high_b) = second.spans[line_b - second.first];
                if low_b > high_b {
                    continue;
                }
                let line_bound = square(line_a.abs_diff(line_b))
                    + square(range_gap(
                        low_a as usize,
                        high_a as usize,
                        low_b as usize,
                        high_b as usize,
                    ));
                if line_bound > best.value() {
                    continue;
                }
                closest_in_lines(
                    (line_a, first.line(line_a - first.first)),
                    (line_b, second.line(line_b - second.first)),
                    &center,
                    best,
                );
            }
        }
    };
    // The pair of blocks of the least bound first, for a good best value;
    // then every pair whose bound does not pass it.
    let Some((_, nearest_a, nearest_b)) = block_pairs()
        .filter_map(|(block_a, block_b)| bound(block_a, block_b).map(|b| (b, block_a, block_b)))
        .min()
    else {
        return B::start();
    };
    visit_blocks(nearest_a, nearest_b, &mut best);
    for (block_a, block_b) in block_pairs() {
        if (block_a, block_b) == (nearest_a, nearest_b) {
            continue;
        }
        if bound(block_a, block_b).is_some_and(|value| value <= best.value()) {
            visit_blocks(block_a, block_b, &mut best);
        }
    }
    best
}

/// The square of a count, as `u64`.
fn square(value: usize) -> u64 {
    (value as u64) * (value as u64)
}

/// Updates `best` (the least integer squared distance and, among pairs of
/// that value, the least floating-point one) with the pairs of two lines.
///
/// Of two runs, the closest cells are their facing ends, or, where the
/// runs overlap, any common position: the two cells then share their
/// coordinate along the lines exactly, and their floating-point distance
/// is the same for every such position.
fn closest_in_lines<B: Closest>(
    (line_a, runs_a): (usize, &[(u32, u32)]),
    (line_b, runs_b): (usize, &[(u32, u32)]),
    center: &impl Fn(usize, usize) -> Point,
    best: &mut B,
) {
    let line_squared = square(line_a.abs_diff(line_b));
    if line_squared > best.value() {
        return;
    }
    for &(low_a, high_a) in runs_a {
        for &(low_b, high_b) in runs_b {
            let (position_a, position_b) = if high_a < low_b {
                (high_a, low_b)
            } else if high_b < low_a {
                (low_a, high_b)
            } else {
                let common = low_a.max(low_b);
                (common, common)
            };
            let value = line_squared + square(position_a.abs_diff(position_b) as usize);
            if value > best.value() {
                continue;
            }
            let a = center(line_a, position_a as usize);
            let b = center(line_b, position_b as usize);
            let (dx, dy) = (a.x - b.x, a.y - b.y);
            best.offer(value, dx * dx + dy * dy, a, b);
        }
    }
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
        fn least_cell_distance_equals_brute_force_bit_for_bit(
            first in proptest::collection::vec((0..40usize, 0..40usize), 1..120),
            second in proptest::collection::vec((0..40usize, 0..40usize), 1..120),
            origin in (-200_000i64..200_000, -2_000i64..2_000),
            fine in any::<bool>(),
        ) {
            // Far from the origin (a long row) and at two resolutions, so
            // that the centres' rounding differs from cell to cell.
            let raster = Raster {
                resolution: if fine { 0.01 } else { 0.02 },
                first_column: origin.0,
                first_row: origin.1,
                columns: 40,
                rows: 40,
            };
            let cells = |set: &[(usize, usize)]| -> Vec<usize> {
                set.iter().map(|&(row, column)| row * 40 + column).collect()
            };
            let (first, second) = (cells(&first), cells(&second));
            let brute = first
                .iter()
                .flat_map(|&a| second.iter().map(move |&b| (a, b)))
                .map(|(a, b)| {
                    let (a, b) = (raster.center_of(a), raster.center_of(b));
                    let (dx, dy) = (a.x - b.x, a.y - b.y);
                    dx * dx + dy * dy
                })
                .fold(f64::INFINITY, f64::min)
                .sqrt();
            let fast = least_cell_distance(
                &raster,
                &CellLines::new(first.iter().copied(), 40),
                &CellLines::new(second.iter().copied(), 40),
            );
            prop_assert_eq!(fast.to_bits(), brute.to_bits(), "{} vs {}", fast, brute);
        }
    }
}
