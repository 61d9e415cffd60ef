//! Points of the ground plane.

use serde::Serialize;

/// A point of the ground plane, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Point {
    /// First coordinate.
    pub x: f64,
    /// Second coordinate.
    pub y: f64,
}

impl Point {
    /// A point from its coordinates.
    pub const fn new(x: f64, y: f64) -> Self {
        Point { x, y }
    }

    /// Euclidean distance to another point (`sqrt(dx^2 + dy^2)`: the
    /// coordinates are metres of a field, far from overflow, and `hypot`'s
    /// care costs several times more in the raster loops).
    pub fn distance(self, other: Point) -> f64 {
        let (dx, dy) = (self.x - other.x, self.y - other.y);
        (dx * dx + dy * dy).sqrt()
    }
}
