//! Obstacles: polygons of the ground where the base may neither stand nor
//! travel (the arm may reach over them), and the shortest obstacle-avoiding
//! travel between two points.
//!
//! A scene lists them as `[[obstacles]] polygon = [[x, y], ...]`, simple
//! polygons of at least three corners ([`crate::scene`] checks them). The
//! base may touch an obstacle's boundary while it travels (a shortest path
//! runs along edges and turns at corners) but never enters its interior;
//! it may not stand on the boundary: a raster cell is a *free* base
//! position when its centre lies outside every obstacle, boundary excluded
//! ([`Obstacles::is_free`]).
//!
//! Travel distances are geodesic: the straight segment when it does not
//! enter an obstacle, otherwise the shortest path that turns only at the
//! convex corners of the obstacles, found on their visibility graph. The
//! graph is small (a few corners per obstacle), so its all-pairs distances
//! are computed once, by Floyd-Warshall, when the obstacles are built: a
//! geodesic between two points is then the least `|a - u| + D(u, v) + |v -
//! b|` over the corners `u` seen from `a` and `v` seen from `b`.
//!
//! Segment tests are written here rather than taken from a geometry crate:
//! a segment enters a polygon's interior exactly when one of the pieces it
//! is cut into by the polygon's edges has its midpoint strictly inside, and
//! that is twenty lines over `f64` points (the tolerance is
//! [`BOUNDARY_TOLERANCE`]).

use serde::Serialize;

use crate::geometry::Point;

/// Distance (metres) within which a point counts as on an obstacle's
/// boundary: far below any raster cell, far above the rounding of
/// coordinates within [`crate::scene::MAX_COORDINATE`].
pub const BOUNDARY_TOLERANCE: f64 = 1e-9;

/// One obstacle: a simple polygon and its bounding box.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Obstacle {
    /// Its corners, in the order given (either orientation).
    pub polygon: Vec<Point>,
    /// Lower corner of its bounding box.
    pub low: Point,
    /// Upper corner of its bounding box.
    pub high: Point,
    /// For a convex polygon, its edges' lines as `(normal, offset)` with
    /// the unit normal pointing inwards: a point `x` is strictly inside
    /// when `normal . x - offset > BOUNDARY_TOLERANCE` for every edge.
    #[serde(skip)]
    half_planes: Option<Vec<(Point, f64)>>,
}

impl Obstacle {
    /// An obstacle from the corners of a simple polygon (at least three;
    /// [`crate::scene`] checks scene files).
    pub fn new(polygon: Vec<Point>) -> Obstacle {
        let low = polygon
            .iter()
            .fold(Point::new(f64::INFINITY, f64::INFINITY), |low, corner| {
                Point::new(low.x.min(corner.x), low.y.min(corner.y))
            });
        let high = polygon.iter().fold(
            Point::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
            |high, corner| Point::new(high.x.max(corner.x), high.y.max(corner.y)),
        );
        let mut obstacle = Obstacle {
            polygon,
            low,
            high,
            half_planes: None,
        };
        let count = obstacle.polygon.len();
        if count >= 3 && obstacle.convex_corners().len() == count {
            let orientation = obstacle.signed_double_area().signum();
            obstacle.half_planes = Some(
                obstacle
                    .edges()
                    .map(|(from, to)| {
                        let length = from.distance(to);
                        // The left normal for a counter-clockwise polygon.
                        let normal = Point::new(
                            -orientation * (to.y - from.y) / length,
                            orientation * (to.x - from.x) / length,
                        );
                        (normal, normal.x * from.x + normal.y * from.y)
                    })
                    .collect(),
            );
        }
        obstacle
    }

    /// Whether it is convex (every corner turns the same way).
    pub fn is_convex(&self) -> bool {
        self.half_planes.is_some()
    }

    /// The edges, each from a corner to the next (the last back to the
    /// first).
    pub fn edges(&self) -> impl Iterator<Item = (Point, Point)> + '_ {
        let count = self.polygon.len();
        (0..count).map(move |index| (self.polygon[index], self.polygon[(index + 1) % count]))
    }

    /// Twice the signed area (positive for counter-clockwise corners).
    pub fn signed_double_area(&self) -> f64 {
        self.edges()
            .map(|(from, to)| from.x * to.y - to.x * from.y)
            .sum()
    }

    /// Whether the point is on the boundary, within [`BOUNDARY_TOLERANCE`].
    pub fn on_boundary(&self, point: Point) -> bool {
        self.edges()
            .any(|(from, to)| segment_point_distance(from, to, point) <= BOUNDARY_TOLERANCE)
    }

    /// Whether the point lies strictly inside (not on the boundary).
    pub fn strictly_contains(&self, point: Point) -> bool {
        if point.x < self.low.x
            || point.x > self.high.x
            || point.y < self.low.y
            || point.y > self.high.y
        {
            return false;
        }
        !self.on_boundary(point) && self.crossings_odd(point)
    }

    /// Whether the point lies inside or on the boundary.
    pub fn contains(&self, point: Point) -> bool {
        let margin = BOUNDARY_TOLERANCE;
        if point.x < self.low.x - margin
            || point.x > self.high.x + margin
            || point.y < self.low.y - margin
            || point.y > self.high.y + margin
        {
            return false;
        }
        self.on_boundary(point) || self.crossings_odd(point)
    }

    /// The even-odd rule: a ray towards `+x` crosses the boundary an odd
    /// number of times.
    fn crossings_odd(&self, point: Point) -> bool {
        let mut inside = false;
        for (from, to) in self.edges() {
            if (from.y > point.y) != (to.y > point.y) {
                let crossing = from.x + (point.y - from.y) / (to.y - from.y) * (to.x - from.x);
                if point.x < crossing {
                    inside = !inside;
                }
            }
        }
        inside
    }

    /// Whether the segment `from..to` enters the interior: it is cut at
    /// every point where it meets an edge, and a piece whose midpoint lies
    /// strictly inside is inside whole. A segment beside the bounding box
    /// is answered here, inline, without the cuts.
    #[inline]
    pub fn segment_enters(&self, from: Point, to: Point) -> bool {
        let margin = BOUNDARY_TOLERANCE;
        if from.x.max(to.x) < self.low.x - margin
            || from.x.min(to.x) > self.high.x + margin
            || from.y.max(to.y) < self.low.y - margin
            || from.y.min(to.y) > self.high.y + margin
        {
            return false;
        }
        self.segment_enters_near(from, to)
    }

    /// [`Obstacle::segment_enters`] for a segment that meets the bounding
    /// box (with its margin).
    #[inline(never)]
    fn segment_enters_near(&self, from: Point, to: Point) -> bool {
        let margin = BOUNDARY_TOLERANCE;
        let direction = Point::new(to.x - from.x, to.y - from.y);
        let length_squared = direction.x * direction.x + direction.y * direction.y;
        if length_squared == 0.0 {
            return self.strictly_contains(from);
        }
        if let Some(half_planes) = &self.half_planes {
            // Convex: clip the segment's parameter to where it is strictly
            // inside every edge's half-plane.
            let (mut low, mut high) = (0.0_f64, 1.0_f64);
            for &(normal, offset) in half_planes {
                let at_start = normal.x * from.x + normal.y * from.y - offset - margin;
                let slope = normal.x * direction.x + normal.y * direction.y;
                if slope == 0.0 {
                    if at_start <= 0.0 {
                        return false;
                    }
                } else {
                    let crossing = -at_start / slope;
                    if slope > 0.0 {
                        low = low.max(crossing);
                    } else {
                        high = high.min(crossing);
                    }
                    if high <= low {
                        return false;
                    }
                }
            }
            return high > low;
        }
        let mut cuts: Vec<f64> = vec![0.0, 1.0];
        for (start, end) in self.edges() {
            let edge = Point::new(end.x - start.x, end.y - start.y);
            let denominator = cross(direction, edge);
            let offset = Point::new(start.x - from.x, start.y - from.y);
            if denominator.abs()
                > f64::EPSILON * (length_squared + edge.x * edge.x + edge.y * edge.y)
            {
                let along = cross(offset, edge) / denominator;
                let on_edge = cross(offset, direction) / denominator;
                if (0.0..=1.0).contains(&along) && (-1e-12..=1.0 + 1e-12).contains(&on_edge) {
                    cuts.push(along);
                }
            } else {
                // Parallel: the edge's ends, projected, cut the segment.
                for corner in [start, end] {
                    let along = ((corner.x - from.x) * direction.x
                        + (corner.y - from.y) * direction.y)
                        / length_squared;
                    if (0.0..=1.0).contains(&along) {
                        cuts.push(along);
                    }
                }
            }
        }
        cuts.sort_by(f64::total_cmp);
        cuts.windows(2).any(|pair| {
            let middle = 0.5 * (pair[0] + pair[1]);
            pair[1] > pair[0]
                && self.strictly_contains(Point::new(
                    from.x + middle * direction.x,
                    from.y + middle * direction.y,
                ))
        })
    }

    /// Indices of the convex corners (interior angle below 180 degrees):
    /// the only ones a shortest path turns at.
    fn convex_corners(&self) -> Vec<usize> {
        let orientation = self.signed_double_area().signum();
        let count = self.polygon.len();
        (0..count)
            .filter(|&index| {
                let previous = self.polygon[(index + count - 1) % count];
                let corner = self.polygon[index];
                let next = self.polygon[(index + 1) % count];
                let turn = cross(
                    Point::new(corner.x - previous.x, corner.y - previous.y),
                    Point::new(next.x - corner.x, next.y - corner.y),
                );
                turn * orientation > 0.0
            })
            .collect()
    }
}

/// The cross product `a.x b.y - a.y b.x`.
fn cross(first: Point, second: Point) -> f64 {
    first.x * second.y - first.y * second.x
}

/// Distance from `point` to the segment `from..to`.
pub fn segment_point_distance(from: Point, to: Point, point: Point) -> f64 {
    let direction = Point::new(to.x - from.x, to.y - from.y);
    let length_squared = direction.x * direction.x + direction.y * direction.y;
    if length_squared == 0.0 {
        return point.distance(from);
    }
    let along = (((point.x - from.x) * direction.x + (point.y - from.y) * direction.y)
        / length_squared)
        .clamp(0.0, 1.0);
    point.distance(Point::new(
        from.x + along * direction.x,
        from.y + along * direction.y,
    ))
}

/// Whether the closed segments `a..b` and `c..d` meet.
pub fn segments_meet(a: Point, b: Point, c: Point, d: Point) -> bool {
    let orient = |p: Point, q: Point, r: Point| {
        cross(
            Point::new(q.x - p.x, q.y - p.y),
            Point::new(r.x - p.x, r.y - p.y),
        )
    };
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    segment_point_distance(c, d, a) <= BOUNDARY_TOLERANCE
        || segment_point_distance(c, d, b) <= BOUNDARY_TOLERANCE
        || segment_point_distance(a, b, c) <= BOUNDARY_TOLERANCE
        || segment_point_distance(a, b, d) <= BOUNDARY_TOLERANCE
}

/// The obstacles of a scene with their visibility graph: the convex
/// corners that lie in no other obstacle, and the shortest obstacle-avoiding
/// distance between every two of them.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Obstacles {
    /// The obstacles, in the scene's order.
    pub obstacles: Vec<Obstacle>,
    /// The corners a shortest path may turn at.
    #[serde(skip)]
    corners: Vec<Point>,
    /// `distances[u][v]`: the shortest travel between corners `u` and `v`
    /// (infinite if none).
    #[serde(skip)]
    distances: Vec<Vec<f64>>,
    /// `next[u][v]`: the corner after `u` on a shortest path to `v`.
    #[serde(skip)]
    next: Vec<Vec<usize>>,
}

impl Obstacles {
    /// No obstacles.
    pub fn none() -> Obstacles {
        Obstacles::default()
    }

    /// The obstacles of these polygons (each simple, at least three
    /// corners), with their visibility graph.
    pub fn new(polygons: Vec<Vec<Point>>) -> Obstacles {
        let obstacles: Vec<Obstacle> = polygons.into_iter().map(Obstacle::new).collect();
        let mut corners = Vec::new();
        for (index, obstacle) in obstacles.iter().enumerate() {
            for corner in obstacle.convex_corners() {
                let point = obstacle.polygon[corner];
                let buried = obstacles
                    .iter()
                    .enumerate()
                    .any(|(other, wall)| other != index && wall.strictly_contains(point));
                if !buried {
                    corners.push(point);
                }
            }
        }
        let mut result = Obstacles {
            obstacles,
            corners,
            distances: Vec::new(),
            next: Vec::new(),
        };
        let count = result.corners.len();
        let mut distances = vec![vec![f64::INFINITY; count]; count];
        let mut next = vec![vec![usize::MAX; count]; count];
        for first in 0..count {
            distances[first][first] = 0.0;
            next[first][first] = first;
            for second in first + 1..count {
                let (a, b) = (result.corners[first], result.corners[second]);
                if result.segment_free(a, b) {
                    let length = a.distance(b);
                    distances[first][second] = length;
                    distances[second][first] = length;
                    next[first][second] = second;
                    next[second][first] = first;
                }
            }
        }
        for middle in 0..count {
            for first in 0..count {
                let to_middle = distances[first][middle];
                if to_middle == f64::INFINITY {
                    continue;
                }
                for second in 0..count {
                    let through = to_middle + distances[middle][second];
                    if through < distances[first][second] {
                        distances[first][second] = through;
                        next[first][second] = next[first][middle];
                    }
                }
            }
        }
        result.distances = distances;
        result.next = next;
        result
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.obstacles.is_empty()
    }

    /// The corners of the visibility graph.
    pub fn corners(&self) -> &[Point] {
        &self.corners
    }

    /// The shortest travel between corners `first` and `second`.
    pub fn corner_distance(&self, first: usize, second: usize) -> f64 {
        self.distances[first][second]
    }

    /// Whether a base may stand at `point`: outside every obstacle, its
    /// boundary excluded.
    pub fn is_free(&self, point: Point) -> bool {
        !self
            .obstacles
            .iter()
            .any(|obstacle| obstacle.contains(point))
    }

    /// The first obstacle holding `point` (boundary included), if any.
    pub fn holding(&self, point: Point) -> Option<usize> {
        self.obstacles
            .iter()
            .position(|obstacle| obstacle.contains(point))
    }

    /// Whether some obstacle's bounding box meets the box `[low, high]`.
    pub fn meets_box(&self, low: Point, high: Point) -> bool {
        self.obstacles.iter().any(|obstacle| {
            obstacle.low.x <= high.x
                && obstacle.high.x >= low.x
                && obstacle.low.y <= high.y
                && obstacle.high.y >= low.y
        })
    }

    /// Whether every segment from a point of the box `first` to one of the
    /// box `second` enters one convex obstacle: true when the four
    /// segments joining the boxes' corners of the same side (lower left
    /// to lower left, lower right to lower right, and so on) all enter the
    /// same convex obstacle. A segment that misses a convex obstacle has a
    /// line between them; the half-plane of that line away from the
    /// obstacle holds, of each box, the corner farthest along the line's
    /// normal, and for both boxes that is the corner of the same side (the
    /// one the normal's quadrant points to), so the segment joining those
    /// two corners misses the obstacle too.
    pub fn blocks_boxes(&self, first: (Point, Point), second: (Point, Point)) -> bool {
        let corners = |(low, high): (Point, Point)| {
            [
                low,
                Point::new(high.x, low.y),
                high,
                Point::new(low.x, high.y),
            ]
        };
        let (from, to) = (corners(first), corners(second));
        self.obstacles.iter().any(|obstacle| {
            obstacle.is_convex()
                && from
                    .iter()
                    .zip(&to)
                    .all(|(&a, &b)| obstacle.segment_enters(a, b))
        })
    }

    /// Whether the segment `from..to` enters no obstacle's interior.
    pub fn segment_free(&self, from: Point, to: Point) -> bool {
        !self
            .obstacles
            .iter()
            .any(|obstacle| obstacle.segment_enters(from, to))
    }

    /// The corners seen from `point` (the segment to them is free), with
    /// their distance.
    pub fn visible_corners(&self, point: Point) -> Vec<(usize, f64)> {
        self.corners
            .iter()
            .enumerate()
            .filter(|&(_, &corner)| self.segment_free(point, corner))
            .map(|(index, &corner)| (index, point.distance(corner)))
            .collect()
    }

    /// The shortest obstacle-avoiding travel distance from `from` to `to`
    /// (infinite if obstacles enclose one of them); the straight distance,
    /// bit for bit, when the segment is free.
    pub fn travel_distance(&self, from: Point, to: Point) -> f64 {
        self.detour(from, to).0
    }

    /// The polyline of a shortest travel from `from` to `to`: both ends and
    /// the corners it turns at between them.
    pub fn travel_path(&self, from: Point, to: Point) -> Vec<Point> {
        let (_, corners) = self.detour(from, to);
        let mut path = Vec::with_capacity(corners.len() + 2);
        path.push(from);
        path.extend(corners.into_iter().map(|corner| self.corners[corner]));
        path.push(to);
        path
    }

    /// The shortest travel's length and the corners it turns at.
    fn detour(&self, from: Point, to: Point) -> (f64, Vec<usize>) {
        if self.segment_free(from, to) {
            return (from.distance(to), Vec::new());
        }
        let seen_from = self.visible_corners(from);
        let seen_to = self.visible_corners(to);
        let mut best = (f64::INFINITY, usize::MAX, usize::MAX);
        for &(first, to_first) in &seen_from {
            for &(last, from_last) in &seen_to {
                let length = to_first + self.distances[first][last] + from_last;
                if length < best.0 {
                    best = (length, first, last);
                }
            }
        }
        if best.0 == f64::INFINITY {
            return (f64::INFINITY, Vec::new());
        }
        let (length, mut corner, last) = best;
        let mut corners = vec![corner];
        while corner != last {
            corner = self.next[corner][last];
            corners.push(corner);
        }
        (length, corners)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(low: (f64, f64), high: (f64, f64)) -> Vec<Point> {
        vec![
            Point::new(low.0, low.1),
            Point::new(high.0, low.1),
            Point::new(high.0, high.1),
            Point::new(low.0, high.1),
        ]
    }

    #[test]
    fn a_segment_through_a_square_enters_it_one_along_its_edge_does_not() {
        let wall = Obstacle::new(square((0.0, 0.0), (1.0, 1.0)));
        assert!(wall.segment_enters(Point::new(-1.0, 0.5), Point::new(2.0, 0.5)));
        assert!(!wall.segment_enters(Point::new(-1.0, 0.0), Point::new(2.0, 0.0)));
        assert!(!wall.segment_enters(Point::new(-1.0, 1.0), Point::new(1.0, 3.0)));
        // Corner to corner across the diagonal: inside.
        assert!(wall.segment_enters(Point::new(0.0, 0.0), Point::new(1.0, 1.0)));
        assert!(!wall.segment_enters(Point::new(-1.0, -1.0), Point::new(-0.5, 3.0)));
        assert!(
            wall.contains(Point::new(1.0, 0.5)) && !wall.strictly_contains(Point::new(1.0, 0.5))
        );
    }

    #[test]
    fn two_points_either_side_of_a_wall_get_the_detour_around_its_end() {
        // A wall from y = -1 to y = 1 at x = 0, 0.1 thick.
        let obstacles = Obstacles::new(vec![square((-0.05, -1.0), (0.05, 1.0))]);
        let (from, to) = (Point::new(-1.0, 0.0), Point::new(1.0, 0.0));
        let detour = obstacles.travel_distance(from, to);
        let expected = Point::new(-1.0, 0.0).distance(Point::new(-0.05, 1.0))
            + 0.1
            + Point::new(0.05, 1.0).distance(Point::new(1.0, 0.0));
        assert!((detour - expected).abs() < 1e-12, "{detour} vs {expected}");
        assert!(detour > from.distance(to) + 0.5);
        let path = obstacles.travel_path(from, to);
        assert_eq!(path.len(), 4, "{path:?}");
        for pair in path.windows(2) {
            assert!(obstacles.segment_free(pair[0], pair[1]));
        }
        // A free segment is measured straight.
        let (above, right) = (Point::new(-1.0, 1.5), Point::new(1.0, 1.5));
        assert_eq!(
            obstacles.travel_distance(above, right),
            above.distance(right)
        );
    }
}
