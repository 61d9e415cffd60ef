//! The probabilistic target reachability map (PTRM), eq. (8)-(9) of Xie,
//! Goldberg and Song.
//!
//! For target `i` with MPOI prior `X_i ~ N_T(X_i^c, Sigma_i, r_i)` (a normal
//! truncated to the disc of radius `r_i` around the centre), the map is
//!
//! ```text
//! p_i(x_b) = P( reach_min <= |x_b - X_i| <= reach_max ),
//! ```
//!
//! the probability that a base at `x_b` can flame the target. Its support
//! `S_i` is the open annulus `max(0, reach_min - r_i) < |x_b - X_i^c| <
//! reach_max + r_i`.
//!
//! Computation: in polar coordinates `X = X^c + s (cos t, sin t)` the set of
//! angles `t` that satisfy the annulus condition for one `s` is an arc known
//! in closed form (the law of cosines), so only the radial integral (and for
//! an anisotropic prior the density along the arcs) needs quadrature:
//! Gauss-Legendre panels split at the radii where the arcs appear or vanish.
//! An isotropic prior makes `p_i` a function of `|x_b - X^c|` alone, which is
//! tabulated once ([`RADIAL_TABLE_POINTS`] samples) and interpolated; an
//! anisotropic one is tabulated on a square grid ([`GRID_TABLE_POINTS`] per
//! axis) and interpolated bilinearly. After an observation the map becomes
//! the indicator of the manipulation annulus around the observed point.

use std::f64::consts::PI;
use std::sync::Arc;

use rayon::prelude::*;

use crate::deadline::{Deadline, Stage};
use crate::error::PlanError;
use crate::geometry::Point;
use crate::scene::{Scene, TargetRegion};

/// Samples of the radial table of an isotropic prior, over `[0, outer
/// support radius]`.
pub const RADIAL_TABLE_POINTS: usize = 1024;
/// Samples per axis of the grid table of an anisotropic prior.
pub const GRID_TABLE_POINTS: usize = 161;
/// Gauss-Legendre points per radial panel.
pub const RADIAL_QUADRATURE_POINTS: usize = 16;
/// Gauss-Legendre points per arc of an anisotropic prior.
pub const ARC_QUADRATURE_POINTS: usize = 16;
/// Two covariance entries closer than this (relative) count as equal when
/// deciding whether a prior is isotropic.
pub const ISOTROPY_TOLERANCE: f64 = 1e-12;

/// The manipulation annulus `R_m(X) = {x_b : inner <= |x_b - X| <= outer}`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Annulus {
    /// Inner radius.
    pub inner: f64,
    /// Outer radius.
    pub outer: f64,
}

impl Annulus {
    /// Whether a base at distance `distance` from the point is inside.
    pub fn contains_distance(&self, distance: f64) -> bool {
        distance >= self.inner && distance <= self.outer
    }
}

/// Gauss-Legendre nodes and weights on `[-1, 1]` (Newton's method on the
/// Legendre polynomial; accurate to machine precision for the sizes used).
pub fn gauss_legendre(count: usize) -> (Vec<f64>, Vec<f64>) {
    let mut nodes = vec![0.0; count];
    let mut weights = vec![0.0; count];
    let order = count as f64;
    for index in 0..count.div_ceil(2) {
        let mut root = (PI * (index as f64 + 0.75) / (order + 0.5)).cos();
        let mut derivative = 0.0;
        for _ in 0..100 {
            let (mut current, mut previous) = (1.0, 0.0);
            for degree in 1..=count {
                let degree = degree as f64;
                let next =
                    ((2.0 * degree - 1.0) * root * current - (degree - 1.0) * previous) / degree;
                previous = current;
                current = next;
            }
            derivative = order * (root * current - previous) / (root * root - 1.0);
            let step = current / derivative;
            root -= step;
            if step.abs() < 1e-15 {
                break;
            }
        }
        let weight = 2.0 / ((1.0 - root * root) * derivative * derivative);
        nodes[index] = -root;
        nodes[count - 1 - index] = root;
        weights[index] = weight;
        weights[count - 1 - index] = weight;
    }
    (nodes, weights)
}

/// The half-arc of relative angles `psi` in `[0, pi]` at which a point at
/// radius `s` from the centre lies within the annulus of a base at distance
/// `rho` from the centre, or `None`.
fn arc(rho: f64, s: f64, reach: Annulus) -> Option<(f64, f64)> {
    if rho * s <= 0.0 {
        // Every angle gives the same distance max(rho, s).
        let distance = rho.max(s);
        return reach.contains_distance(distance).then_some((0.0, PI));
    }
    let twice = 2.0 * rho * s;
    let base = rho * rho + s * s;
    let upper_cos = (base - reach.inner * reach.inner) / twice;
    let lower_cos = (base - reach.outer * reach.outer) / twice;
    if upper_cos < -1.0 || lower_cos > 1.0 {
        return None;
    }
    let low = upper_cos.min(1.0).acos();
    let high = lower_cos.max(-1.0).acos();
    (high > low).then_some((low, high))
}

/// Radii in `(0, radius)` where an arc appears, vanishes or becomes full.
fn breakpoints(rho: f64, radius: f64, reach: Annulus) -> Vec<f64> {
    let mut points = vec![0.0, radius];
    for edge in [reach.inner, reach.outer] {
        for candidate in [rho - edge, rho + edge, edge - rho] {
            if candidate > 0.0 && candidate < radius {
                points.push(candidate);
            }
        }
    }
    points.sort_by(f64::total_cmp);
    points.dedup();
    points
}

/// A belief about one target's MPOI.
#[derive(Debug, Clone, PartialEq)]
pub enum Belief {
    /// Not observed yet: the truncated-normal prior of the scene.
    Prior(TargetRegion),
    /// Observed at this point.
    Observed(Point),
}

#[derive(Debug)]
enum Table {
    Radial {
        step: f64,
        values: Vec<f64>,
    },
    /// A square grid whose first sample lies at the map's `grid_origin`.
    Grid {
        step: f64,
        size: usize,
        values: Vec<f64>,
    },
    Indicator,
}

/// The PTRM of one target: `p_i(x_b)` for any base position.
///
/// The table is shared (an `Arc`) by the maps of every target of the same
/// prior shape ([`TargetMap::translated`]), so that a window of many TROIs
/// of one shape holds one table.
#[derive(Debug, Clone)]
pub struct TargetMap {
    center: Point,
    support_inner: f64,
    support_outer: f64,
    /// Where every point of the TROI is in reach: `p = 1` exactly.
    certain: (f64, f64),
    reach: Annulus,
    /// The position of the grid table's first sample (unused by the
    /// others).
    grid_origin: Point,
    table: Arc<Table>,
}

impl TargetMap {
    /// Builds the map of one belief, looking at the deadline between table
    /// rows.
    ///
    /// # Errors
    /// [`PlanError::TimeLimit`] or [`PlanError::Interrupted`] when the
    /// deadline passes while the table is built.
    pub fn new(
        belief: &Belief,
        reach: Annulus,
        deadline: &Deadline,
    ) -> Result<TargetMap, PlanError> {
        Ok(match belief {
            Belief::Observed(point) => TargetMap {
                center: *point,
                support_inner: reach.inner,
                support_outer: reach.outer,
                certain: (reach.inner, reach.outer),
                reach,
                grid_origin: *point,
                table: Arc::new(Table::Indicator),
            },
            Belief::Prior(region) => {
                let support_inner = (reach.inner - region.radius).max(0.0);
                let support_outer = reach.outer + region.radius;
                let prior = Prior::new(region);
                let mut grid_origin = region.center;
                let table = if prior.isotropic() {
                    let step = support_outer / (RADIAL_TABLE_POINTS - 1) as f64;
                    let mut values = Vec::with_capacity(RADIAL_TABLE_POINTS);
                    for index in 0..RADIAL_TABLE_POINTS {
                        if index % GRID_TABLE_POINTS == 0 {
                            deadline.check(Stage::Ptrm)?;
                        }
                        values.push(prior.probability_at_radius(index as f64 * step, reach));
                    }
                    Table::Radial { step, values }
                } else {
                    let size = GRID_TABLE_POINTS;
                    let step = 2.0 * support_outer / (size - 1) as f64;
                    let origin = Point::new(
                        region.center.x - support_outer,
                        region.center.y - support_outer,
                    );
                    let mut values = vec![0.0; size * size];
                    for row in 0..size {
                        deadline.check(Stage::Ptrm)?;
                        for column in 0..size {
                            let base = Point::new(
                                origin.x + column as f64 * step,
                                origin.y + row as f64 * step,
                            );
                            values[row * size + column] = prior.probability(base, reach);
                        }
                    }
                    grid_origin = origin;
                    Table::Grid { step, size, values }
                };
                TargetMap {
                    center: region.center,
                    support_inner,
                    support_outer,
                    certain: (reach.inner + region.radius, reach.outer - region.radius),
                    reach,
                    grid_origin,
                    table: Arc::new(table),
                }
            }
        })
    }

    /// The same map moved to another centre (the tables are translation
    /// invariant; the moved map shares this one's table).
    pub fn translated(&self, center: Point) -> TargetMap {
        let mut moved = self.clone();
        if let Table::Grid { .. } = *moved.table {
            moved.grid_origin.x += center.x - self.center.x;
            moved.grid_origin.y += center.y - self.center.y;
        }
        moved.center = center;
        moved
    }

    /// The centre of the support annulus (the TROI centre, or the observed
    /// MPOI).
    pub fn center(&self) -> Point {
        self.center
    }

    /// Inner and outer radius of the support annulus `S_i`.
    pub fn support(&self) -> (f64, f64) {
        (self.support_inner, self.support_outer)
    }

    /// Whether the belief is collapsed to an observed point.
    pub fn is_observed(&self) -> bool {
        matches!(*self.table, Table::Indicator)
    }

    /// `p_i(x_b)`.
    pub fn probability(&self, base: Point) -> f64 {
        let rho = base.distance(self.center);
        match &*self.table {
            Table::Indicator => {
                if self.reach.contains_distance(rho) {
                    1.0
                } else {
                    0.0
                }
            }
            _ if rho <= self.support_inner || rho >= self.support_outer => 0.0,
            // The whole TROI is in reach: certain, exactly (so that
            // delta = 1 can be planned for).
            _ if rho >= self.certain.0 && rho <= self.certain.1 => 1.0,
            Table::Radial { step, values } => {
                let position = rho / step;
                let index = (position as usize).min(values.len() - 2);
                let fraction = position - index as f64;
                values[index] * (1.0 - fraction) + values[index + 1] * fraction
            }
            Table::Grid { step, size, values } => {
                let origin = &self.grid_origin;
                let column_position = ((base.x - origin.x) / step).clamp(0.0, (size - 1) as f64);
                let row_position = ((base.y - origin.y) / step).clamp(0.0, (size - 1) as f64);
                let column = (column_position as usize).min(size - 2);
                let row = (row_position as usize).min(size - 2);
                let (horizontal, vertical) =
                    (column_position - column as f64, row_position - row as f64);
                let at = |row: usize, column: usize| values[row * size + column];
                (at(row, column) * (1.0 - horizontal) + at(row, column + 1) * horizontal)
                    * (1.0 - vertical)
                    + (at(row + 1, column) * (1.0 - horizontal)
                        + at(row + 1, column + 1) * horizontal)
                        * vertical
            }
        }
    }
}

/// A truncated-normal MPOI prior, evaluated by quadrature (no table).
#[derive(Debug, Clone)]
pub struct Prior {
    center: Point,
    radius: f64,
    precision: [[f64; 2]; 2],
    nodes: Vec<f64>,
    weights: Vec<f64>,
    arc_nodes: Vec<f64>,
    arc_weights: Vec<f64>,
    normalisation: f64,
    isotropic_variance: Option<f64>,
}

impl Prior {
    /// The prior of one target region.
    pub fn new(region: &TargetRegion) -> Prior {
        let [[xx, xy], [yx, yy]] = region.covariance;
        let determinant = xx * yy - xy * yx;
        let precision = [
            [yy / determinant, -xy / determinant],
            [-yx / determinant, xx / determinant],
        ];
        let scale = xx.abs().max(yy.abs());
        let isotropic = (xy.abs() <= ISOTROPY_TOLERANCE * scale)
            && ((xx - yy).abs() <= ISOTROPY_TOLERANCE * scale);
        let (nodes, weights) = gauss_legendre(RADIAL_QUADRATURE_POINTS);
        let (arc_nodes, arc_weights) = gauss_legendre(ARC_QUADRATURE_POINTS);
        let mut prior = Prior {
            center: region.center,
            radius: region.radius,
            precision,
            nodes,
            weights,
            arc_nodes,
            arc_weights,
            normalisation: 1.0,
            isotropic_variance: isotropic.then_some(xx),
        };
        prior.normalisation = prior.disc_mass();
        prior
    }

    /// Whether the covariance is a multiple of the identity.
    pub fn isotropic(&self) -> bool {
        self.isotropic_variance.is_some()
    }

    /// The unnormalised density at offset `(dx, dy)` from the centre.
    fn density(&self, dx: f64, dy: f64) -> f64 {
        let [[a, b], [c, d]] = self.precision;
        (-0.5 * (dx * (a * dx + b * dy) + dy * (c * dx + d * dy))).exp()
    }

    /// The unnormalised mass of the whole disc (the normalisation).
    fn disc_mass(&self) -> f64 {
        if let Some(variance) = self.isotropic_variance {
            return 2.0
                * PI
                * variance
                * (1.0 - (-self.radius * self.radius / (2.0 * variance)).exp());
        }
        let full = Annulus {
            inner: 0.0,
            outer: f64::INFINITY,
        };
        self.integrate(Point::new(self.center.x, self.center.y), full)
    }

    /// `integral over the disc of density * indicator(annulus around base)`,
    /// unnormalised.
    fn integrate(&self, base: Point, reach: Annulus) -> f64 {
        let rho = base.distance(self.center);
        let direction = (base.y - self.center.y).atan2(base.x - self.center.x);
        let points = breakpoints(rho, self.radius, reach);
        let mut total = 0.0;
        for panel in points.windows(2) {
            let (low, high) = (panel[0], panel[1]);
            let half = 0.5 * (high - low);
            let middle = 0.5 * (high + low);
            for (node, weight) in self.nodes.iter().zip(&self.weights) {
                let s = middle + half * node;
                let Some((psi_low, psi_high)) = arc(rho, s, reach) else {
                    continue;
                };
                let along = match self.isotropic_variance {
                    Some(variance) => {
                        (-s * s / (2.0 * variance)).exp() * 2.0 * (psi_high - psi_low)
                    }
                    None => {
                        let arc_half = 0.5 * (psi_high - psi_low);
                        let arc_middle = 0.5 * (psi_high + psi_low);
                        let mut sum = 0.0;
                        for (arc_node, arc_weight) in self.arc_nodes.iter().zip(&self.arc_weights) {
                            let psi = arc_middle + arc_half * arc_node;
                            for angle in [direction + psi, direction - psi] {
                                sum += arc_weight
                                    * arc_half
                                    * self.density(s * angle.cos(), s * angle.sin());
                            }
                        }
                        sum
                    }
                };
                total += weight * half * s * along;
            }
        }
        total
    }

    /// `p(x_b)` by quadrature.
    pub fn probability(&self, base: Point, reach: Annulus) -> f64 {
        (self.integrate(base, reach) / self.normalisation).clamp(0.0, 1.0)
    }

    /// `p` at distance `rho` from the centre (isotropic priors; for others
    /// this is the value along the first axis).
    pub fn probability_at_radius(&self, rho: f64, reach: Annulus) -> f64 {
        self.probability(Point::new(self.center.x + rho, self.center.y), reach)
    }
}

/// The PTRM of every target of a scene under a belief state.
#[derive(Debug, Clone)]
pub struct ReachabilityMap {
    targets: Vec<TargetMap>,
}

impl ReachabilityMap {
    /// The map of the scene's priors (nothing observed yet).
    ///
    /// # Errors
    /// See [`ReachabilityMap::new`].
    pub fn initial(scene: &Scene, deadline: &Deadline) -> Result<ReachabilityMap, PlanError> {
        let beliefs: Vec<Belief> = scene.targets.iter().cloned().map(Belief::Prior).collect();
        ReachabilityMap::new(scene, &beliefs, deadline)
    }

    /// The map of a belief state (one belief per target of the scene).
    ///
    /// Priors that differ only in their centre share one table (it is
    /// translation invariant), so a scene whose TROIs have one radius and
    /// covariance tabulates once.
    ///
    /// # Errors
    /// [`PlanError::TimeLimit`] or [`PlanError::Interrupted`] when the
    /// deadline passes while the tables are built.
    pub fn new(
        scene: &Scene,
        beliefs: &[Belief],
        deadline: &Deadline,
    ) -> Result<ReachabilityMap, PlanError> {
        let reach = reach_of(scene);
        let shape = |belief: &Belief| match belief {
            Belief::Prior(region) => Some([
                region.radius.to_bits(),
                region.covariance[0][0].to_bits(),
                region.covariance[0][1].to_bits(),
                region.covariance[1][0].to_bits(),
                region.covariance[1][1].to_bits(),
            ]),
            Belief::Observed(_) => None,
        };
        let mut representatives: Vec<usize> = Vec::new();
        for (index, belief) in beliefs.iter().enumerate() {
            let key = shape(belief);
            if key.is_none()
                || !representatives
                    .iter()
                    .any(|&other| shape(&beliefs[other]) == key)
            {
                representatives.push(index);
            }
        }
        let built: Vec<TargetMap> = representatives
            .par_iter()
            .map(|&index| TargetMap::new(&beliefs[index], reach, deadline))
            .collect::<Result<_, _>>()?;
        let targets = beliefs
            .iter()
            .enumerate()
            .map(|(index, belief)| {
                let key = shape(belief);
                let position = representatives
                    .iter()
                    .position(|&other| {
                        other == index || (key.is_some() && shape(&beliefs[other]) == key)
                    })
                    .unwrap_or(0);
                let center = match belief {
                    Belief::Prior(region) => region.center,
                    Belief::Observed(point) => *point,
                };
                built[position].translated(center)
            })
            .collect();
        Ok(ReachabilityMap { targets })
    }

    /// The map from already built per-target maps.
    pub fn from_targets(targets: Vec<TargetMap>) -> ReachabilityMap {
        ReachabilityMap { targets }
    }

    /// The per-target maps.
    pub fn targets(&self) -> &[TargetMap] {
        &self.targets
    }

    /// `p_i(x_b)`.
    pub fn probability(&self, target: usize, base: Point) -> f64 {
        self.targets[target].probability(base)
    }
}

/// The scene's manipulation annulus.
pub fn reach_of(scene: &Scene) -> Annulus {
    Annulus {
        inner: scene.robot.reach_min,
        outer: scene.robot.reach_max,
    }
}
