//! Fields: long rows run as the paper's renewal process, one camera view
//! per cycle.
//!
//! **Generated fields** ([`generate_field`]): one row along `x`, the field
//! rectangle `[0, L] x [0, W]`. The number of weeds is Poisson with mean
//! `D * L * W` (counted as the arrivals of a unit-rate Poisson process in
//! `[0, D L W]`, so that any mean is exact); they are placed uniformly
//! ([`FieldPattern::Uniform`]) or by the experiment scenes' Thomas cluster
//! process along the row ([`crate::experiment::thomas_process`],
//! [`FieldPattern::Thomas`]), rounded to the millimetre and sorted along the
//! row. Every weed is a TROI of the experiment scenes' radius
//! ([`crate::experiment::DENSITY_SWEEP_RADIUS`]) with the project's robot
//! and planning defaults at the experiments' resolution; the start is
//! [`DEFAULT_END_OFFSET`] before the row and the goal as far after it, on
//! its middle line; the camera is the default one, widened to the row if
//! the row is wider. All numbers come from the PCG stream
//! [`Stream::Field`] of the seed, so a seed gives the same field on every
//! machine.
//!
//! **Parallel rows** ([`generate_rows`], `field.rows` and
//! `field.row_spacing` of a scene): row `r` is the first row's rectangle
//! shifted across by `r` times the spacing, and a generated field draws
//! its rows one after the other on the same stream (its first row is the
//! field of one row of the same seed). The rows are run back and forth,
//! one after the other: row `r`'s pass runs between `robot.start` and
//! `robot.goal` shifted across by its offset, from the start's end along
//! `+x` for even `r` and from the goal's end along `-x` for odd `r` (the
//! camera then looks along `-x`, its sideways offset mirrored). The last
//! cycle of a row ends at the start of the next row's pass, so the turn
//! across the headland is its last move: planned, travelled and costed by
//! eq. (2) with that cycle (and counted in its row). Everything below is
//! said of one row's pass along `+x`; a backward pass is its mirror image.
//!
//! **Cycles** ([`cycles`]): the regenerative points lie on the row's
//! centre line `y = c`, one view length `V` apart, from the start's `x`:
//! `R_k = (start.x + k V, c)`. At `R_k` the robot photographs view `k`,
//! the rectangle `[a + k V, a + (k + 1) V) x [c + o_y - w/2, c + o_y + w/2]`
//! with `a = start.x + o_x - V/2` (`o` the camera offset, `w` the view
//! width). Cycle 0 starts at the scene's start, cycle `k > 0` at `R_k`;
//! every cycle but the last ends at the next regenerative point, the last
//! at the scene's goal (of a field of several rows: at the next row's
//! start, or at the last row's end). Cycles are numbered on from one row
//! to the next. Validation makes the views tile the field along
//! `x` (the first reaches back to its start) and hold it across.
//!
//! **The edge of the view.** A TROI belongs to the one view that holds its
//! *centre* (views are half-open along the row, the last one closed), and
//! is planned whole in that cycle: the cycle's scene holds its full TROI,
//! and its raster, PTRM and partition cover the supports of that cycle's
//! TROIs only, so the window is in effect widened to whatever its TROIs
//! need. A TROI whose centre lies in a later view is not part of this
//! cycle, even where the robot could already see or reach it. Every weed
//! is therefore planned in exactly one cycle, and the simulator flames each
//! planned weed once: none is skipped, none is flamed twice.
//!
//! **Runs** ([`run`]): the cycles are independent given their start and
//! goal, so every (cycle, sample) pair is one run of
//! [`crate::experiment::run_pairs`] on the cycle's scene, RHTP and
//! Naive-CAPM on the same draw, on the experiment runner's threads, with
//! its progress and interrupt handling; pairs run sample by sample, and a
//! sample counts only when all its cycles are complete. A shard
//! ([`run_shard`], [`crate::shard`]) runs a contiguous chunk of the pairs
//! in cycle-major order.
//!
//! **Long-run averages** ([`summarise`]): by the renewal-reward theorem the
//! long-run energy per metre of row is `E[R] / E[L]` for a cycle's energy
//! `R` and row length `L` (per target: `L` = the cycle's targets; per
//! cycle: `L = 1`). It is estimated by `sum R / sum L` over every (cycle,
//! sample) pair, with the 95% interval of the ratio estimator,
//! `1.96 sqrt(sum (R_i - r L_i)^2 / (n (n - 1))) / mean(L)` (the cycles of a
//! row are treated as independent cycles of the renewal process).
//!
//! # References
//! S. Asmussen, P. W. Glynn, *Stochastic Simulation* (Springer, 2007),
//! Ch. III.3 (ratio estimators) and IV.4 (regenerative simulation).

use serde::Serialize;

use crate::error::FieldError;
use crate::experiment::{
    csv_text, prepare, round_mm, run_pairs, scene_indices, thomas_process, Estimate,
    ExperimentScene, Planner, RunStatus, Trail, DENSITY_SWEEP_RADIUS, EXPERIMENT_RESOLUTION,
};
use crate::geometry::Point;
use crate::random::{generator, uniform, Stream};
use crate::refinement::Refinement;
use crate::scene::{
    Camera, Field, Planning, Robot, Scene, TargetRegion, DEFAULT_DELTA, DEFAULT_END_OFFSET,
    DEFAULT_GAMMA, DEFAULT_MAX_RASTER_CELLS, DEFAULT_MIN_REGION_AREA, DEFAULT_REACH_MAX,
    DEFAULT_REACH_MIN,
};
use crate::shard::Shard;
use crate::simulate::{Outcome, SimulationSettings};

/// Most weeds a generated field may hold on average (a scene file holds
/// at most [`crate::scene::MAX_SCENE_BYTES`], some 60 bytes per weed).
pub const MAX_FIELD_WEEDS: usize = 200_000;

/// Longest generated row, metres (100 km).
pub const MAX_FIELD_LENGTH: f64 = 100_000.0;

/// Widest generated row, metres.
pub const MAX_FIELD_WIDTH: f64 = 100.0;

/// How the weeds of a generated field are placed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FieldPattern {
    /// Uniformly over the field (a homogeneous Poisson process).
    Uniform,
    /// The experiment scenes' Thomas cluster process along the row.
    Thomas,
}

impl FieldPattern {
    /// The name on the command line and in scene names.
    pub fn name(self) -> &'static str {
        match self {
            FieldPattern::Uniform => "uniform",
            FieldPattern::Thomas => "thomas",
        }
    }
}

/// What [`generate_field`] draws.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldSpec {
    /// Row length `L` along `x`, metres.
    pub length: f64,
    /// Row width `W` across it, metres.
    pub width: f64,
    /// Weeds per square metre `D` (the Poisson mean is `D L W`).
    pub density: f64,
    /// How weeds are placed.
    pub pattern: FieldPattern,
    /// The seed.
    pub seed: u64,
}

/// Most parallel rows of a generated field.
pub const MAX_FIELD_ROWS: usize = 1_000;

/// How many parallel rows a generated field has and how far apart they
/// lie (see [`generate_rows`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowLayout {
    /// Number of rows, 1 to [`MAX_FIELD_ROWS`].
    pub rows: usize,
    /// Distance across from one row to the next, metres, at least the
    /// row's width (ignored with one row).
    pub spacing: f64,
}

impl RowLayout {
    /// One row.
    pub const SINGLE: RowLayout = RowLayout {
        rows: 1,
        spacing: 0.0,
    };
}

/// A generated field of one row (see the module documentation):
/// [`generate_rows`] with [`RowLayout::SINGLE`].
///
/// # Errors
/// As [`generate_rows`].
pub fn generate_field(spec: &FieldSpec) -> Result<Scene, FieldError> {
    generate_rows(spec, RowLayout::SINGLE)
}

/// A generated field of `layout.rows` parallel rows (see the module
/// documentation): each row is drawn in turn, as [`generate_field`] draws
/// its one row, on the same stream, so the first row of a field of
/// several is the field of one row of the same spec.
///
/// # Errors
/// [`FieldError::InvalidParameter`] for a length, width, density, row
/// count or row spacing outside its domain, [`FieldError::TooManyWeeds`]
/// over [`MAX_FIELD_WEEDS`] on average (over all rows).
pub fn generate_rows(spec: &FieldSpec, layout: RowLayout) -> Result<Scene, FieldError> {
    let invalid = |parameter: &'static str, value: f64, expected: String| {
        Err(FieldError::InvalidParameter {
            parameter,
            value,
            expected,
        })
    };
    if !(spec.length > 0.0 && spec.length <= MAX_FIELD_LENGTH) {
        return invalid(
            "length",
            spec.length,
            format!("a length in (0, {MAX_FIELD_LENGTH}] metres"),
        );
    }
    if !(spec.width > 0.0 && spec.width <= MAX_FIELD_WIDTH) {
        return invalid(
            "width",
            spec.width,
            format!("a width in (0, {MAX_FIELD_WIDTH}] metres"),
        );
    }
    if !(spec.density >= 0.0 && spec.density.is_finite()) {
        return invalid(
            "density",
            spec.density,
            "a finite number of weeds per square metre >= 0".into(),
        );
    }
    if !(1..=MAX_FIELD_ROWS).contains(&layout.rows) {
        return invalid(
            "rows",
            layout.rows as f64,
            format!("a number of rows in 1..={MAX_FIELD_ROWS}"),
        );
    }
    let spacing = if layout.rows == 1 {
        spec.width
    } else {
        layout.spacing
    };
    if !(spacing >= spec.width && spacing <= MAX_FIELD_WIDTH) {
        return invalid(
            "row-spacing",
            spacing,
            format!(
                "a distance across rows of at least the row's width {} and at most {MAX_FIELD_WIDTH} metres",
                spec.width
            ),
        );
    }
    let mean = spec.density * spec.length * spec.width * layout.rows as f64;
    if mean > MAX_FIELD_WEEDS as f64 {
        return Err(FieldError::TooManyWeeds {
            length: spec.length,
            width: spec.width * layout.rows as f64,
            density: spec.density,
            mean,
            limit: MAX_FIELD_WEEDS,
        });
    }
    let field = Field {
        rows: layout.rows,
        row_spacing: spacing,
        ..Field::single(Point::new(0.0, 0.0), Point::new(spec.length, spec.width))
    };
    let row_mean = spec.density * spec.length * spec.width;
    let mut rng = generator(Stream::Field, spec.seed);
    let mut centers: Vec<Point> = Vec::new();
    for row in 0..layout.rows {
        let row_field = field.row(row);
        let (low, high) = (row_field.min.y, row_field.max.y);
        // Arrivals of a unit-rate Poisson process in [0, row_mean].
        let mut count = 0usize;
        let mut time = -(1.0 - uniform(&mut rng)).ln();
        while time <= row_mean {
            count += 1;
            time -= (1.0 - uniform(&mut rng)).ln();
        }
        let mut row_centers = match spec.pattern {
            FieldPattern::Uniform => (0..count)
                .map(|_| loop {
                    let point = Point::new(
                        round_mm(spec.length * uniform(&mut rng)),
                        round_mm(low + spec.width * uniform(&mut rng)),
                    );
                    if point.x <= spec.length && point.y >= low && point.y <= high {
                        break point;
                    }
                })
                .collect(),
            FieldPattern::Thomas => thomas_process(&mut rng, row_field, count),
        };
        row_centers.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
        centers.extend(row_centers);
    }
    let radius = DENSITY_SWEEP_RADIUS;
    let middle = 0.5 * spec.width;
    let rows_name = if layout.rows == 1 {
        String::new()
    } else {
        format!("-rows{}x{}", layout.rows, spacing)
    };
    let camera = Camera {
        view_width: Camera::default().view_width.max(spec.width),
        ..Camera::default()
    };
    Ok(Scene {
        name: format!(
            "field-{}-{}x{}{rows_name}-d{}-seed{}",
            spec.pattern.name(),
            spec.length,
            spec.width,
            spec.density,
            spec.seed
        ),
        field,
        robot: Robot {
            start: Point::new(-DEFAULT_END_OFFSET, middle),
            goal: Point::new(spec.length + DEFAULT_END_OFFSET, middle),
            reach_min: DEFAULT_REACH_MIN,
            reach_max: DEFAULT_REACH_MAX,
            observe: None,
            base_area: None,
        },
        planning: Planning {
            gamma: DEFAULT_GAMMA,
            delta: DEFAULT_DELTA,
            resolution: EXPERIMENT_RESOLUTION,
            refinement: Refinement::Levels,
            coverage_model: crate::coverage::CoverageModel::default(),
            levels: vec![DEFAULT_DELTA],
            min_region_area: DEFAULT_MIN_REGION_AREA,
            max_raster_cells: DEFAULT_MAX_RASTER_CELLS,
        },
        camera: Some(camera),
        targets: centers
            .into_iter()
            .map(|center| TargetRegion {
                center,
                radius,
                covariance: [[radius, 0.0], [0.0, radius]],
                label: None,
            })
            .collect(),
        obstacles: crate::obstacles::Obstacles::none(),
    })
}

/// Obstacles of a generated field ([`add_obstacles`], the obstacle options
/// of `rhtp generate-field`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldObstacles {
    /// Crop-row strips per row, an even number (0: none): strip `j` runs
    /// the row's length, centred across at `(j + 1/2) W / K` from the row's
    /// lower edge, so that the row's centre line, where the base travels
    /// between cycles, is the furrow between the two middle strips.
    pub crop_strips: usize,
    /// Width of a crop-row strip, metres, in `(0, W / K)` (strips never
    /// touch). Default [`DEFAULT_STRIP_WIDTH`].
    pub strip_width: f64,
    /// Random square obstacles per row (riser, post, stone).
    pub random: usize,
    /// Side of a random obstacle, metres, in `(0, W / 2 - FREE_LANE)`.
    /// Default [`DEFAULT_OBSTACLE_SIZE`].
    pub size: f64,
}

/// Default width of a crop-row strip, metres (a late-season row of
/// vegetables).
pub const DEFAULT_STRIP_WIDTH: f64 = 0.1;
/// Default side of a random obstacle, metres.
pub const DEFAULT_OBSTACLE_SIZE: f64 = 0.1;
/// Half-width of the lane along a row's centre line kept free of random
/// obstacles, metres: the regenerative points lie on that line.
pub const FREE_LANE: f64 = 0.05;

/// Adds obstacles to a generated field, in every row: the crop-row strips
/// of `obstacles`, then its random squares, each centred uniformly in the
/// row (on the PCG stream [`Stream::Obstacles`] of `seed`, so the weeds of
/// the seed do not change) and, if it would reach into the lane of
/// [`FREE_LANE`] around the centre line, moved across just out of it, on
/// the side its centre fell. Corners are rounded to the millimetre.
///
/// # Errors
/// [`FieldError::InvalidParameter`] for an odd number of strips, a strip
/// width or obstacle size outside its domain.
pub fn add_obstacles(
    mut scene: Scene,
    obstacles: &FieldObstacles,
    seed: u64,
) -> Result<Scene, FieldError> {
    let invalid = |parameter: &'static str, value: f64, expected: String| {
        Err(FieldError::InvalidParameter {
            parameter,
            value,
            expected,
        })
    };
    let width = scene.field.max.y - scene.field.min.y;
    let length = scene.field.max.x - scene.field.min.x;
    if obstacles.crop_strips % 2 == 1 || obstacles.crop_strips > MAX_CROP_STRIPS {
        return invalid(
            "crop-strips",
            obstacles.crop_strips as f64,
            format!("an even number of strips per row, at most {MAX_CROP_STRIPS} (the base travels the middle furrow)"),
        );
    }
    if obstacles.crop_strips > 0 {
        let room = width / obstacles.crop_strips as f64;
        if !(obstacles.strip_width > 0.0 && obstacles.strip_width < room) {
            return invalid(
                "strip-width",
                obstacles.strip_width,
                format!("a width in (0, {room}) metres (the row's width over the strips)"),
            );
        }
    }
    let most_size = 0.5 * width - FREE_LANE;
    if obstacles.random > 0 && !(obstacles.size > 0.0 && obstacles.size < most_size) {
        return invalid(
            "obstacle-size",
            obstacles.size,
            format!("a side in (0, {most_size}) metres (half the row's width less the free lane)"),
        );
    }
    if obstacles.random > MAX_RANDOM_OBSTACLES {
        return invalid(
            "obstacles",
            obstacles.random as f64,
            format!("at most {MAX_RANDOM_OBSTACLES} random obstacles per row"),
        );
    }
    let square = |low: Point, high: Point| {
        vec![
            Point::new(round_mm(low.x), round_mm(low.y)),
            Point::new(round_mm(high.x), round_mm(low.y)),
            Point::new(round_mm(high.x), round_mm(high.y)),
            Point::new(round_mm(low.x), round_mm(high.y)),
        ]
    };
    let mut polygons: Vec<Vec<Point>> = scene
        .obstacles
        .obstacles
        .iter()
        .map(|obstacle| obstacle.polygon.clone())
        .collect();
    let mut rng = generator(Stream::Obstacles, seed);
    for row in 0..scene.field.rows {
        let row_field = scene.field.row(row);
        for strip in 0..obstacles.crop_strips {
            let middle =
                row_field.min.y + (strip as f64 + 0.5) * width / obstacles.crop_strips as f64;
            polygons.push(square(
                Point::new(row_field.min.x, middle - 0.5 * obstacles.strip_width),
                Point::new(row_field.max.x, middle + 0.5 * obstacles.strip_width),
            ));
        }
        let centre_line = 0.5 * (row_field.min.y + row_field.max.y);
        for _ in 0..obstacles.random {
            let x = row_field.min.x + length * uniform(&mut rng);
            let mut y = row_field.min.y + width * uniform(&mut rng);
            let clearance = 0.5 * obstacles.size + FREE_LANE;
            if (y - centre_line).abs() < clearance {
                y = if y < centre_line {
                    centre_line - clearance
                } else {
                    centre_line + clearance
                };
            }
            let half = 0.5 * obstacles.size;
            polygons.push(square(
                Point::new(x - half, y - half),
                Point::new(x + half, y + half),
            ));
        }
    }
    scene.obstacles = crate::obstacles::Obstacles::new(polygons);
    Ok(scene)
}

/// Most crop-row strips per row of a generated field.
pub const MAX_CROP_STRIPS: usize = 100;
/// Most random obstacles per row of a generated field.
pub const MAX_RANDOM_OBSTACLES: usize = 1_000;

/// One cycle of a field: a camera view, the TROIs whose centres it holds,
/// and where the cycle starts and ends.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cycle {
    /// Its index along the field (counting on from one row to the next).
    pub index: usize,
    /// The row it runs along (0 for the first).
    pub row: usize,
    /// Lower corner of the view.
    pub view_min: Point,
    /// Upper corner of the view.
    pub view_max: Point,
    /// Where the cycle starts (the scene's start, or its regenerative
    /// point).
    pub start: Point,
    /// Where it ends (the next regenerative point, or the scene's goal).
    pub goal: Point,
    /// Scene indices of its targets, increasing.
    pub targets: Vec<usize>,
    /// Length of the row inside the view along `x`, metres (the lengths of
    /// all cycles add up to the field's).
    pub row_length: f64,
}

impl Cycle {
    /// The cycle's own scene: the field's parameters, the cycle's start,
    /// goal and targets, its row's rectangle cut to the view along the row,
    /// no camera.
    pub fn scene(&self, field_scene: &Scene) -> Scene {
        let field = field_scene.field.row(self.row);
        Scene {
            name: format!("{}/cycle-{}", field_scene.name, self.index),
            field: Field::single(
                Point::new(self.view_min.x.max(field.min.x), field.min.y),
                Point::new(self.view_max.x.min(field.max.x), field.max.y),
            ),
            robot: Robot {
                start: self.start,
                goal: self.goal,
                ..field_scene.robot.clone()
            },
            planning: field_scene.planning.clone(),
            camera: None,
            obstacles: field_scene.obstacles.clone(),
            targets: self
                .targets
                .iter()
                .map(|&target| field_scene.targets[target].clone())
                .collect(),
        }
    }
}

/// Where a pass along one row starts and ends, and which way it runs.
#[derive(Debug, Clone, Copy, PartialEq)]
struct RowPass {
    /// Where the pass starts: `robot.start` on the first row, the end of
    /// the previous row's pass shifted across to this row after it.
    start: Point,
    /// Where it ends (the other end of the row, shifted likewise).
    end: Point,
    /// `1.0` along `+x` (even rows), `-1.0` along `-x` (odd rows).
    direction: f64,
}

/// The pass along row `row` of a field: rows are run back and forth
/// (boustrophedon), every row's ends being `robot.start` and `robot.goal`
/// shifted across by the row's offset; even rows run from the start's end
/// to the goal's, odd rows back.
fn row_pass(scene: &Scene, row: usize) -> RowPass {
    let shift = row as f64 * scene.field.row_spacing;
    let shifted = |point: Point| {
        if row == 0 {
            point
        } else {
            Point::new(point.x, point.y + shift)
        }
    };
    let (start, goal) = (shifted(scene.robot.start), shifted(scene.robot.goal));
    if row.is_multiple_of(2) {
        RowPass {
            start,
            end: goal,
            direction: 1.0,
        }
    } else {
        RowPass {
            start: goal,
            end: start,
            direction: -1.0,
        }
    }
}

/// The cycles of a scene (see the module documentation), row after row;
/// a scene without a camera is one cycle over its whole field.
pub fn cycles(scene: &Scene) -> Vec<Cycle> {
    let field = &scene.field;
    let Some(camera) = scene.camera else {
        return vec![Cycle {
            index: 0,
            row: 0,
            view_min: field.min,
            view_max: field.max,
            start: scene.robot.start,
            goal: scene.robot.goal,
            targets: (0..scene.targets.len()).collect(),
            row_length: field.max.x - field.min.x,
        }];
    };
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); field.rows];
    for (index, target) in scene.targets.iter().enumerate() {
        // Validation put every centre in a row.
        if let Some(row) = field.row_of(target.center) {
            members[row].push(index);
        }
    }
    let mut cycles = Vec::new();
    for (row, row_targets) in members.into_iter().enumerate() {
        let next_start = (row + 1 < field.rows).then(|| row_pass(scene, row + 1).start);
        row_cycles(scene, camera, row, &row_targets, next_start, &mut cycles);
    }
    cycles
}

/// Appends the cycles of row `row` (its targets `row_targets`) to
/// `cycles`; its last cycle ends at `next_start`, the start of the next
/// row's pass (the turn across the headland), or at the end of the row's
/// pass after the last row.
fn row_cycles(
    scene: &Scene,
    camera: Camera,
    row: usize,
    row_targets: &[usize],
    next_start: Option<Point>,
    cycles: &mut Vec<Cycle>,
) {
    let field = scene.field.row(row);
    let pass = row_pass(scene, row);
    let direction = pass.direction;
    let length = camera.view_length;
    let middle = 0.5 * (field.min.y + field.max.y);
    // The near edge of the first view, along the pass.
    let first = if direction > 0.0 {
        pass.start.x + camera.offset[0] - 0.5 * length
    } else {
        pass.start.x - camera.offset[0] + 0.5 * length
    };
    let far_end = if direction > 0.0 {
        field.max.x
    } else {
        field.min.x
    };
    let count = (((direction * (far_end - first)) / length).ceil() as usize).max(1);
    let view_index =
        |x: f64| ((((direction * (x - first)) / length).floor().max(0.0)) as usize).min(count - 1);
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); count];
    for &index in row_targets {
        members[view_index(scene.targets[index].center.x)].push(index);
    }
    let point =
        |index: usize| Point::new(pass.start.x + direction * (index as f64 * length), middle);
    let sideways = middle + direction * camera.offset[1];
    let (low, high) = (
        sideways - 0.5 * camera.view_width,
        sideways + 0.5 * camera.view_width,
    );
    for (index, targets) in members.into_iter().enumerate() {
        let (left, right) = if direction > 0.0 {
            let left = first + index as f64 * length;
            (left, left + length)
        } else {
            let right = first - index as f64 * length;
            (right - length, right)
        };
        cycles.push(Cycle {
            index: cycles.len(),
            row,
            view_min: Point::new(left, low),
            view_max: Point::new(right, high),
            start: if index == 0 { pass.start } else { point(index) },
            goal: if index + 1 == count {
                next_start.unwrap_or(pass.end)
            } else {
                point(index + 1)
            },
            targets,
            row_length: (right.min(field.max.x) - left.max(field.min.x)).max(0.0),
        });
    }
}

/// One planner's run of one cycle on one draw.
#[derive(Debug, Clone, Serialize)]
pub struct CycleRun {
    /// Sample index.
    pub sample: usize,
    /// Cycle index.
    pub cycle: usize,
    /// The planner.
    pub planner: Planner,
    /// How the run ended.
    pub status: RunStatus,
    /// What it measured (NaN metrics when it could not be made).
    pub outcome: Outcome,
    /// Seconds of planning: RHTP's initial plan of the cycle (made once and
    /// shared by every draw) plus its replans; Naive-CAPM's decisions.
    pub plan_seconds: f64,
}

/// A whole field run over several draws.
#[derive(Debug, Clone, Serialize)]
pub struct FieldRun {
    /// The cycles.
    pub cycles: Vec<Cycle>,
    /// Samples asked for.
    pub samples_requested: usize,
    /// Samples whose every cycle is complete (all of them unless the run
    /// was interrupted); `runs` holds these only.
    pub samples: Vec<usize>,
    /// The runs, by sample, then cycle, then planner (RHTP first).
    pub runs: Vec<CycleRun>,
    /// The sample whose base poses were kept ([`run_shard`]), if it is
    /// complete.
    pub traced: Option<usize>,
    /// Its poses, by cycle (a [`Trail`]'s scene is the cycle's index), RHTP
    /// first; empty without a traced sample.
    pub trails: Vec<Trail>,
}

/// Runs a whole field (see the module documentation) on `samples` draws,
/// on the current rayon pool: [`run_shard`] of [`Shard::WHOLE`].
pub fn run(
    scene: &Scene,
    samples: usize,
    seed: u64,
    settings: &SimulationSettings,
    progress: &(dyn Fn() + Sync),
) -> FieldRun {
    run_shard(scene, samples, seed, Shard::WHOLE, settings, progress, None)
}

/// The `(cycle index, sample index)` pairs of a field of `cycles` cycles
/// run on `samples` draws, cycle by cycle: the order a [`Shard`] cuts into
/// chunks, so that a shard plans the initial plans of few cycles.
pub fn field_pairs(cycles: usize, samples: usize) -> Vec<(usize, usize)> {
    (0..cycles)
        .flat_map(|cycle| (0..samples).map(move |sample| (cycle, sample)))
        .collect()
}

/// Runs the `shard`'s contiguous chunk of a field's [`field_pairs`] on
/// `samples` draws ([`Shard::WHOLE`] for all of them), on the current rayon
/// pool; only the cycles of those pairs are planned, and the pairs run
/// sample by sample. `progress` is called
/// once per finished (cycle, sample) pair. After an interrupt (raised in
/// the solver settings' [`covertour::settings::Interrupt`]) only the
/// samples whose every pair of the shard is complete are kept.
///
/// Of a shard, [`FieldRun::samples`] lists the samples it has pairs of,
/// all of them complete; [`FieldRun::from_runs`] puts the runs of every
/// shard together into the run of the whole field, which is [`run`]'s.
///
/// With `traced`, the run keeps the base poses of both planners' runs of
/// that sample in every cycle ([`FieldRun::trails`], drawn by
/// [`crate::draw::field_svg`]).
pub fn run_shard(
    scene: &Scene,
    samples: usize,
    seed: u64,
    shard: Shard,
    settings: &SimulationSettings,
    progress: &(dyn Fn() + Sync),
    traced: Option<usize>,
) -> FieldRun {
    let cycles = cycles(scene);
    let scenes: Vec<ExperimentScene> = cycles
        .iter()
        .map(|cycle| ExperimentScene {
            scene: cycle.scene(scene),
            density: 0,
        })
        .collect();
    let all = field_pairs(cycles.len(), samples);
    let mut pairs = all[shard.chunk(all.len())].to_vec();
    pairs.sort_by_key(|&(cycle, sample)| (sample, cycle));
    let prepared = prepare(&scenes, &pairs, settings);
    let (records, trails) = run_pairs(&scenes, &prepared, &pairs, seed, settings, progress, traced);
    let by_name = scene_indices(&scenes);
    let mut runs: Vec<CycleRun> = Vec::with_capacity(records.len());
    for record in records {
        let Some(&cycle) = by_name.get(record.scene.as_str()) else {
            continue;
        };
        let initial_seconds = prepared[cycle]
            .as_ref()
            .map_or(0.0, |prepared| prepared.initial_seconds(record.planner));
        runs.push(CycleRun {
            sample: record.sample,
            cycle,
            planner: record.planner,
            status: record.status,
            plan_seconds: record.outcome.planning_seconds + initial_seconds,
            outcome: record.outcome,
        });
    }
    let mut expected = vec![0usize; samples];
    for &(_, sample) in &pairs {
        expected[sample] += 2;
    }
    let mut field_run = FieldRun::assemble(cycles, samples, runs, &expected);
    field_run.traced = traced.filter(|sample| field_run.samples.contains(sample));
    if field_run.traced.is_some() {
        field_run.trails = trails;
        field_run
            .trails
            .sort_by_key(|trail| (trail.scene, trail.planner));
    }
    field_run
}

impl FieldRun {
    /// The run of a whole field from its runs in any order (those of every
    /// shard, say): the samples whose every cycle has both planners' runs
    /// are kept, the others dropped, and the runs sorted by sample, cycle
    /// and planner, as [`run`] answers.
    pub fn from_runs(
        cycles: Vec<Cycle>,
        samples_requested: usize,
        runs: Vec<CycleRun>,
    ) -> FieldRun {
        let expected = vec![2 * cycles.len(); samples_requested];
        FieldRun::assemble(cycles, samples_requested, runs, &expected)
    }

    /// Keeps the samples with `expected[sample] > 0` runs that have all of
    /// them (a run of a sample beyond `expected` is dropped) and sorts.
    fn assemble(
        cycles: Vec<Cycle>,
        samples_requested: usize,
        mut runs: Vec<CycleRun>,
        expected: &[usize],
    ) -> FieldRun {
        let mut per_sample = vec![0usize; expected.len()];
        for run in &runs {
            if let Some(count) = per_sample.get_mut(run.sample) {
                *count += 1;
            }
        }
        let complete = |sample: usize| {
            expected
                .get(sample)
                .is_some_and(|&wanted| wanted > 0 && per_sample[sample] == wanted)
        };
        runs.retain(|run| complete(run.sample));
        runs.sort_by_key(|run| (run.sample, run.cycle, run.planner));
        FieldRun {
            cycles,
            samples_requested,
            samples: (0..expected.len())
                .filter(|&sample| complete(sample))
                .collect(),
            runs,
            traced: None,
            trails: Vec::new(),
        }
    }
}

/// Means over the samples of one planner's metrics (of one cycle, or of
/// the whole field), with 95% intervals over the samples.
#[derive(Debug, Clone, Serialize)]
pub struct Totals {
    /// Energy of eq. (2) (each cycle's moves, its last one to its goal
    /// included).
    pub energy: Estimate,
    /// Base stops.
    pub stops: Estimate,
    /// Path length, metres.
    pub path_length: Estimate,
    /// Replans.
    pub replans: Estimate,
    /// Planning seconds.
    pub plan_seconds: Estimate,
}

/// One planner's summary of a field run.
#[derive(Debug, Clone, Serialize)]
pub struct PlannerSummary {
    /// The planner.
    pub planner: Planner,
    /// Per field pass (sum over the cycles), over the samples.
    pub total: Totals,
    /// Long-run energy per cycle (renewal-reward, ratio estimator).
    pub energy_per_cycle: Estimate,
    /// Long-run energy per target.
    pub energy_per_target: Estimate,
    /// Long-run energy per metre of row.
    pub energy_per_metre: Estimate,
    /// Targets left unflamed over every run.
    pub unflamed: usize,
    /// Runs that did not end `ok` (capped, or no plan).
    pub failed: usize,
    /// Plans (initial plans and replans) that a solver limit stopped, with
    /// their best plan rather than a proven optimum.
    pub limited_plans: usize,
}

/// One cycle's means over the samples.
#[derive(Debug, Clone, Serialize)]
pub struct CycleSummary {
    /// The cycle's index.
    pub cycle: usize,
    /// Its targets.
    pub targets: usize,
    /// Its row length, metres.
    pub row_length: f64,
    /// RHTP's metrics.
    pub rhtp: Totals,
    /// Naive-CAPM's metrics.
    pub naive: Totals,
}

/// One row's means over the samples: the sums over its cycles (the last
/// one's turn across the headland to the next row included).
#[derive(Debug, Clone, Serialize)]
pub struct RowSummary {
    /// The row's index (0 for the first).
    pub row: usize,
    /// Its cycles.
    pub cycles: usize,
    /// Its targets.
    pub targets: usize,
    /// Its length of row, metres.
    pub row_length: f64,
    /// RHTP's metrics.
    pub rhtp: Totals,
    /// Naive-CAPM's metrics.
    pub naive: Totals,
}

/// The summary of a field run: the object `rhtp field --json` prints.
#[derive(Debug, Clone, Serialize)]
pub struct FieldSummary {
    /// The scene's name.
    pub scene: String,
    /// Row length, metres.
    pub row_length: f64,
    /// Targets of the field.
    pub targets: usize,
    /// Cycles per pass.
    pub cycles: usize,
    /// Parallel rows of the field.
    pub rows: usize,
    /// Complete samples.
    pub samples: usize,
    /// Samples asked for.
    pub samples_requested: usize,
    /// Targets RHTP left unflamed over every run (0 when every run ended
    /// `ok`).
    pub unflamed: usize,
    /// RHTP's long-run energy per metre of row (mean of
    /// `rhtp.energy_per_metre`).
    pub energy_per_metre: f64,
    /// RHTP's long-run energy per target.
    pub energy_per_target: f64,
    /// Naive-CAPM's long-run energy per metre of row.
    pub naive_energy_per_metre: f64,
    /// Naive-CAPM's long-run energy per target.
    pub naive_energy_per_target: f64,
    /// RHTP in full.
    pub rhtp: PlannerSummary,
    /// Naive-CAPM in full.
    pub naive: PlannerSummary,
    /// Every row, in the order they are run.
    pub per_row: Vec<RowSummary>,
    /// Every cycle.
    pub per_cycle: Vec<CycleSummary>,
}

/// Mean and 95% half-width of plain values (NaN half-width below two).
fn sample_estimate(values: &[f64]) -> Estimate {
    ratio_estimate(&values.iter().map(|&value| (value, 1.0)).collect::<Vec<_>>())
}

/// The ratio estimator `sum R / sum L` of `(R, L)` pairs with its 95%
/// half-width (NaN below two pairs or without any `L`).
pub fn ratio_estimate(pairs: &[(f64, f64)]) -> Estimate {
    let count = pairs.len() as f64;
    let reward: f64 = pairs.iter().map(|pair| pair.0).sum();
    let length: f64 = pairs.iter().map(|pair| pair.1).sum();
    if pairs.is_empty() || length <= 0.0 {
        return Estimate {
            mean: f64::NAN,
            half_width: f64::NAN,
        };
    }
    let ratio = reward / length;
    let half_width = if pairs.len() < 2 {
        f64::NAN
    } else {
        let residuals: f64 = pairs
            .iter()
            .map(|&(value, weight)| (value - ratio * weight).powi(2))
            .sum();
        1.96 * (residuals / (count * (count - 1.0))).sqrt() / (length / count)
    };
    Estimate {
        mean: ratio,
        half_width,
    }
}

/// Per-sample sums of one planner's runs (of one cycle or of all), as
/// estimates over the samples (a sample without runs counts zero).
fn totals(runs: &[&CycleRun], samples: &[usize]) -> Totals {
    let mut sums: std::collections::BTreeMap<usize, [f64; 5]> =
        samples.iter().map(|&sample| (sample, [0.0; 5])).collect();
    for run in runs {
        if let Some(sum) = sums.get_mut(&run.sample) {
            let values = [
                run.outcome.energy,
                run.outcome.stops as f64,
                run.outcome.path_length,
                run.outcome.replans as f64,
                run.plan_seconds,
            ];
            for (total, value) in sum.iter_mut().zip(values) {
                *total += value;
            }
        }
    }
    let metric = |position: usize| {
        sample_estimate(&sums.values().map(|sum| sum[position]).collect::<Vec<_>>())
    };
    Totals {
        energy: metric(0),
        stops: metric(1),
        path_length: metric(2),
        replans: metric(3),
        plan_seconds: metric(4),
    }
}

/// Summarises a field run (see the module documentation).
pub fn summarise(scene: &Scene, field_run: &FieldRun) -> FieldSummary {
    let cycles = &field_run.cycles;
    let planner_summary = |planner: Planner| {
        let runs: Vec<&CycleRun> = field_run
            .runs
            .iter()
            .filter(|run| run.planner == planner)
            .collect();
        let ratio = |length: &dyn Fn(&Cycle) -> f64| {
            ratio_estimate(
                &runs
                    .iter()
                    .map(|run| (run.outcome.energy, length(&cycles[run.cycle])))
                    .collect::<Vec<_>>(),
            )
        };
        PlannerSummary {
            planner,
            total: totals(&runs, &field_run.samples),
            energy_per_cycle: ratio(&|_| 1.0),
            energy_per_target: ratio(&|cycle| cycle.targets.len() as f64),
            energy_per_metre: ratio(&|cycle| cycle.row_length),
            unflamed: runs.iter().map(|run| run.outcome.unflamed).sum(),
            limited_plans: runs.iter().map(|run| run.outcome.limited_plans).sum(),
            failed: runs
                .iter()
                .filter(|run| run.status != RunStatus::Ok)
                .count(),
        }
    };
    let rhtp = planner_summary(Planner::Rhtp);
    let naive = planner_summary(Planner::NaiveCapm);
    let mut by_cycle: Vec<[Vec<&CycleRun>; 2]> = vec![[Vec::new(), Vec::new()]; cycles.len()];
    for run in &field_run.runs {
        by_cycle[run.cycle][usize::from(run.planner == Planner::NaiveCapm)].push(run);
    }
    let rows = cycles.iter().map(|cycle| cycle.row + 1).max().unwrap_or(1);
    let per_row = (0..rows)
        .map(|row| {
            let row_cycles: Vec<&Cycle> = cycles.iter().filter(|cycle| cycle.row == row).collect();
            let of = |planner: Planner| {
                let runs: Vec<&CycleRun> = row_cycles
                    .iter()
                    .flat_map(|cycle| {
                        by_cycle[cycle.index][usize::from(planner == Planner::NaiveCapm)]
                            .iter()
                            .copied()
                    })
                    .collect();
                totals(&runs, &field_run.samples)
            };
            RowSummary {
                row,
                cycles: row_cycles.len(),
                targets: row_cycles.iter().map(|cycle| cycle.targets.len()).sum(),
                row_length: row_cycles.iter().map(|cycle| cycle.row_length).sum(),
                rhtp: of(Planner::Rhtp),
                naive: of(Planner::NaiveCapm),
            }
        })
        .collect();
    let per_cycle = cycles
        .iter()
        .map(|cycle| {
            let of = |planner: Planner| {
                totals(
                    &by_cycle[cycle.index][usize::from(planner == Planner::NaiveCapm)],
                    &field_run.samples,
                )
            };
            CycleSummary {
                cycle: cycle.index,
                targets: cycle.targets.len(),
                row_length: cycle.row_length,
                rhtp: of(Planner::Rhtp),
                naive: of(Planner::NaiveCapm),
            }
        })
        .collect();
    FieldSummary {
        scene: scene.name.clone(),
        row_length: cycles.iter().map(|cycle| cycle.row_length).sum(),
        targets: scene.targets.len(),
        cycles: cycles.len(),
        rows,
        samples: field_run.samples.len(),
        samples_requested: field_run.samples_requested,
        unflamed: rhtp.unflamed,
        energy_per_metre: rhtp.energy_per_metre.mean,
        energy_per_target: rhtp.energy_per_target.mean,
        naive_energy_per_metre: naive.energy_per_metre.mean,
        naive_energy_per_target: naive.energy_per_target.mean,
        rhtp,
        naive,
        per_row,
        per_cycle,
    }
}

/// The columns of a cycle run in `runs.csv` of a field and of the view
/// study ([`cycle_columns`]), between the run's key and its timing.
pub const CYCLE_COLUMNS: [&str; 9] = [
    "targets",
    "row_length",
    "energy",
    "stops",
    "path_length",
    "replans",
    "unflamed",
    "capped",
    "limited_plans",
];

/// The [`CYCLE_COLUMNS`] of `outcome`, a run of `cycle`.
pub fn cycle_columns(cycle: &Cycle, outcome: &Outcome) -> [String; 9] {
    [
        cycle.targets.len().to_string(),
        cycle.row_length.to_string(),
        outcome.energy.to_string(),
        outcome.stops.to_string(),
        outcome.path_length.to_string(),
        outcome.replans.to_string(),
        outcome.unflamed.to_string(),
        outcome.capped.to_string(),
        outcome.limited_plans.to_string(),
    ]
}

/// Every run as CSV: one line per (sample, cycle, planner). Timing is the
/// last column, so that the rest compares across machines and threads.
pub fn runs_csv(field_run: &FieldRun) -> String {
    let header: Vec<&str> = ["sample", "cycle", "planner", "status"]
        .into_iter()
        .chain(CYCLE_COLUMNS)
        .chain(["plan_seconds"])
        .collect();
    csv_text(
        &header,
        field_run.runs.iter().map(|run| {
            [
                run.sample.to_string(),
                run.cycle.to_string(),
                run.planner.to_string(),
                run.status.to_string(),
            ]
            .into_iter()
            .chain(cycle_columns(&field_run.cycles[run.cycle], &run.outcome))
            .chain([run.plan_seconds.to_string()])
            .collect::<Vec<String>>()
        }),
    )
}

/// The summary as CSV: one line per (scope, planner, metric) with mean and
/// 95% half-width; scope `field` is a whole pass or a long-run average,
/// `row-R` one row's means (only in a field of several rows), `cycle-K` one
/// cycle's means.
pub fn summary_csv(summary: &FieldSummary) -> String {
    let mut lines: Vec<[String; 5]> = Vec::new();
    let mut line = |scope: &str, planner: Planner, metric: &str, estimate: Estimate| {
        lines.push([
            scope.to_string(),
            planner.to_string(),
            metric.to_string(),
            estimate.mean.to_string(),
            estimate.half_width.to_string(),
        ]);
    };
    fn totals_lines(
        line: &mut dyn FnMut(&str, Planner, &str, Estimate),
        scope: &str,
        planner: Planner,
        totals: &Totals,
    ) {
        line(scope, planner, "energy", totals.energy);
        line(scope, planner, "stops", totals.stops);
        line(scope, planner, "path_length", totals.path_length);
        line(scope, planner, "replans", totals.replans);
        line(scope, planner, "plan_seconds", totals.plan_seconds);
    }
    for planner_summary in [&summary.rhtp, &summary.naive] {
        let planner = planner_summary.planner;
        totals_lines(&mut line, "field", planner, &planner_summary.total);
        line(
            "field",
            planner,
            "energy_per_cycle",
            planner_summary.energy_per_cycle,
        );
        line(
            "field",
            planner,
            "energy_per_target",
            planner_summary.energy_per_target,
        );
        line(
            "field",
            planner,
            "energy_per_metre",
            planner_summary.energy_per_metre,
        );
    }
    if summary.rows > 1 {
        for row in &summary.per_row {
            let scope = format!("row-{}", row.row);
            totals_lines(&mut line, &scope, Planner::Rhtp, &row.rhtp);
            totals_lines(&mut line, &scope, Planner::NaiveCapm, &row.naive);
        }
    }
    for cycle in &summary.per_cycle {
        let scope = format!("cycle-{}", cycle.cycle);
        totals_lines(&mut line, &scope, Planner::Rhtp, &cycle.rhtp);
        totals_lines(&mut line, &scope, Planner::NaiveCapm, &cycle.naive);
    }
    csv_text(&["scope", "planner", "metric", "mean", "half_width"], lines)
}
