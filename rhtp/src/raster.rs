//! The raster: an axis-aligned grid of square cells over the ground plane,
//! whose cell centres lie at `(index + 1/2) * resolution` so that rasters of
//! one resolution align across scenes.
//!
//! It knows nothing of scenes or partitions: the scene check counts the
//! cells of its raster before it accepts a file ([`crate::scene`]), and the
//! partition labels them ([`crate::partition`]), both through this module.

use crate::geometry::Point;

/// An axis-aligned grid of square cells.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Raster {
    /// Cell size, metres.
    pub resolution: f64,
    /// Grid index of the first column (cell centres at `(index + 1/2) *
    /// resolution`).
    pub first_column: i64,
    /// Grid index of the first row.
    pub first_row: i64,
    /// Number of columns.
    pub columns: usize,
    /// Number of rows.
    pub rows: usize,
}

impl Raster {
    /// The raster of cell size `resolution` spanning the bounding box of
    /// discs `(centre, radius)`, clipped to the rectangle `clip` (lower and
    /// upper corner) when there is one. It does not allocate:
    /// [`Raster::cell_count`] is what a memory budget checks.
    pub fn around_discs(
        discs: impl Iterator<Item = (Point, f64)>,
        resolution: f64,
        clip: Option<(Point, Point)>,
    ) -> Raster {
        let mut low = Point::new(f64::INFINITY, f64::INFINITY);
        let mut high = Point::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
        for (center, radius) in discs {
            low.x = low.x.min(center.x - radius);
            low.y = low.y.min(center.y - radius);
            high.x = high.x.max(center.x + radius);
            high.y = high.y.max(center.y + radius);
        }
        Raster::spanning(low, high, resolution, clip)
    }

    /// The raster of cell size `resolution` spanning the box from `low` to
    /// `high`, clipped to the rectangle `clip` when there is one.
    pub fn spanning(
        mut low: Point,
        mut high: Point,
        resolution: f64,
        clip: Option<(Point, Point)>,
    ) -> Raster {
        if let Some((clip_min, clip_max)) = clip {
            low = Point::new(low.x.max(clip_min.x), low.y.max(clip_min.y));
            high = Point::new(high.x.min(clip_max.x), high.y.min(clip_max.y));
        }
        let first_column = (low.x / resolution).floor();
        let first_row = (low.y / resolution).floor();
        let columns = ((high.x / resolution).ceil() - first_column).max(0.0);
        let rows = ((high.y / resolution).ceil() - first_row).max(0.0);
        // Saturating float-to-int casts: a huge count is refused by the
        // memory budget before anything is allocated.
        Raster {
            resolution,
            first_column: first_column as i64,
            first_row: first_row as i64,
            columns: columns as usize,
            rows: rows as usize,
        }
    }

    /// Number of cells (saturating).
    pub fn cell_count(&self) -> u64 {
        (self.columns as u64).saturating_mul(self.rows as u64)
    }

    /// Centre of a cell.
    pub fn center(&self, row: usize, column: usize) -> Point {
        Point::new(
            (self.first_column as f64 + column as f64 + 0.5) * self.resolution,
            (self.first_row as f64 + row as f64 + 0.5) * self.resolution,
        )
    }

    /// Centre of the cell with linear index `cell` (row-major).
    pub fn center_of(&self, cell: usize) -> Point {
        self.center(cell / self.columns, cell % self.columns)
    }

    /// The cell containing a point, if inside the raster.
    pub fn cell_at(&self, point: Point) -> Option<usize> {
        let column = (point.x / self.resolution).floor() as i64 - self.first_column;
        let row = (point.y / self.resolution).floor() as i64 - self.first_row;
        (column >= 0 && row >= 0 && (column as usize) < self.columns && (row as usize) < self.rows)
            .then(|| row as usize * self.columns + column as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_is_covered_by_whole_aligned_cells_and_clipped() {
        // Binary fractions throughout, so that every quotient is exact.
        let disc = || [(Point::new(0.5, 0.5), 0.25)].into_iter();
        let raster = Raster::around_discs(disc(), 0.25, None);
        assert_eq!((raster.first_column, raster.first_row), (1, 1));
        assert_eq!((raster.columns, raster.rows), (2, 2));
        assert_eq!(raster.cell_count(), 4);
        assert_eq!(raster.center(0, 0), Point::new(0.375, 0.375));
        assert_eq!(raster.center_of(3), Point::new(0.625, 0.625));
        assert_eq!(raster.cell_at(Point::new(0.3, 0.3)), Some(0));
        assert_eq!(raster.cell_at(Point::new(0.7, 0.3)), Some(1));
        assert_eq!(raster.cell_at(Point::new(0.1, 0.1)), None);
        let clip = (Point::new(0.5, 0.0), Point::new(1.0, 1.0));
        let clipped = Raster::around_discs(disc(), 0.25, Some(clip));
        assert_eq!(
            (clipped.first_column, clipped.columns, clipped.rows),
            (2, 1, 2)
        );
        let empty = Raster::around_discs(std::iter::empty(), 0.25, None);
        assert_eq!(empty.cell_count(), 0);
    }
}
