//! Scene files (`.rhtp`): a field, a robot, planning parameters and the
//! targets' regions of interest, as human-editable TOML.
//!
//! [`Scene::from_file`] and [`Scene::from_toml`] parse with `serde` and the
//! `toml` crate (unknown keys are errors) and then validate every value; the
//! result is a [`Scene`] whose numbers are all usable. Defaults of the robot
//! (see [`DEFAULT_REACH_MIN`], [`DEFAULT_REACH_MAX`], [`DEFAULT_END_OFFSET`])
//! are the project's choice for a Unitree Z1 arm on a Spot base and are
//! justified in the README.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use covertour::error::{display_number, TextReadError};

use crate::coverage::CoverageModel;
use crate::error::SceneError;
use crate::geometry::Point;
use crate::obstacles::{segment_point_distance, segments_meet, Obstacle, Obstacles};
use crate::raster::Raster;
use crate::refinement::Refinement;

/// Default inner radius of the manipulation annulus, metres: the arm cannot
/// flame under the body of the base (half of Spot's width plus clearance).
pub const DEFAULT_REACH_MIN: f64 = 0.30;
/// Default outer radius of the manipulation annulus, metres: the Z1 arm's
/// 0.74 m reach less a margin for the nozzle's angle above the ground.
pub const DEFAULT_REACH_MAX: f64 = 0.65;
/// Default distance of the start and goal from the field's left and right
/// edges, on the field's middle line, metres.
pub const DEFAULT_END_OFFSET: f64 = 0.5;
/// Absolute tolerance (metres) of the containment check of eq. (6), so
/// that an annulus written with the exact decimal radii is accepted.
pub const GEOMETRY_TOLERANCE: f64 = 1e-9;
/// Default energy ratio gamma between the variable and the fixed cost of a
/// base move (the paper's hardware value).
pub const DEFAULT_GAMMA: f64 = 1.12;
/// Default required success probability per target (the paper's value).
pub const DEFAULT_DELTA: f64 = 0.7;
/// Default raster cell size, metres.
pub const DEFAULT_RESOLUTION: f64 = 0.01;
/// Default area below which a partition region is a raster sliver and is
/// dropped, square metres (2 cm x 2 cm).
pub const DEFAULT_MIN_REGION_AREA: f64 = 4e-4;
/// Default memory budget of the raster, in cells (each cell costs 4 bytes
/// of region label while planning: 16 MiB at the default).
pub const DEFAULT_MAX_RASTER_CELLS: u64 = 4_000_000;

/// Largest scene file [`Scene::from_file`] reads, in bytes (16 MiB; the
/// shipped scenes have a few kilobytes).
pub const MAX_SCENE_BYTES: u64 = 16 * 1024 * 1024;

/// One line for a TOML error: `line L, column C: message (at `text`)` (the
/// position and the text from the error's span; the message of the TOML
/// reader without its multi-line source excerpt).
fn toml_message(error: &toml::de::Error, text: &str) -> String {
    let message = error.message().trim().replace('\n', " ");
    match error.span() {
        Some(span) => {
            let before = text.get(..span.start).unwrap_or(text);
            let line = 1 + before.matches('\n').count();
            let column = 1 + before
                .rsplit('\n')
                .next()
                .map_or(0, |last| last.chars().count());
            let spanned = text.get(span.clone()).unwrap_or("").trim();
            if spanned.is_empty() || spanned.len() > 40 || spanned.contains('\n') {
                format!("line {line}, column {column}: {message}")
            } else {
                format!("line {line}, column {column}: {message} (at `{spanned}`)")
            }
        }
        None => message,
    }
}

/// Hard ceiling of `planning.max_raster_cells` (2^30 cells, 4 GiB of
/// region labels): raster cells are indexed by `u32`, and a larger budget
/// would only let a typo allocate the machine's memory.
pub const MAX_RASTER_CELLS_CEILING: u64 = 1 << 30;

/// Largest raster cell index along an axis (2^52): cell indices are
/// computed in `f64` and must stay exact.
const MAX_CELL_INDEX: f64 = 4_503_599_627_370_496.0;

/// Largest number of target evaluations of one partition (raster cells
/// times targets, 2e9: about a minute of work): the partition evaluates
/// every target's PTRM in every cell and keeps per-region sums of every
/// target, so a fine raster with many targets would otherwise hang or
/// exhaust memory within the cell budget.
pub const MAX_RASTER_WORK: u64 = 2_000_000_000;

/// Largest accepted energy ratio gamma (the paper's is 1.12): beyond it the
/// energies of eq. (2) lose all meaning and overflow.
pub const MAX_GAMMA: f64 = 1e6;

/// Most cycles (camera views) along a field: a bound on the work of one
/// pass before anything is planned.
pub const MAX_CYCLES: usize = 1_000_000;

/// Largest absolute value of a coordinate in a scene, metres (1000 km):
/// keeps every distance, raster index and squared distance far from
/// overflow.
pub const MAX_COORDINATE: f64 = 1e6;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    name: String,
    field: FieldFile,
    #[serde(default)]
    robot: RobotFile,
    #[serde(default)]
    planning: PlanningFile,
    camera: Option<CameraFile>,
    #[serde(default)]
    targets: Vec<TargetFile>,
    #[serde(default)]
    obstacles: Vec<ObstacleFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObstacleFile {
    polygon: Vec<[f64; 2]>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct CameraFile {
    view_length: Option<f64>,
    view_width: Option<f64>,
    offset: Option<[f64; 2]>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FieldFile {
    min: [f64; 2],
    max: [f64; 2],
    rows: Option<usize>,
    row_spacing: Option<f64>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RobotFile {
    start: Option<[f64; 2]>,
    goal: Option<[f64; 2]>,
    reach_min: Option<f64>,
    reach_max: Option<f64>,
    observe_min: Option<f64>,
    observe_max: Option<f64>,
    base_min: Option<[f64; 2]>,
    base_max: Option<[f64; 2]>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct PlanningFile {
    gamma: Option<f64>,
    delta: Option<f64>,
    resolution: Option<f64>,
    partition: Option<Refinement>,
    coverage_model: Option<String>,
    levels: Option<Vec<f64>>,
    min_region_area: Option<f64>,
    max_raster_cells: Option<u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TargetFile {
    center: [f64; 2],
    radius: f64,
    covariance: Option<[[f64; 2]; 2]>,
    label: Option<String>,
}

/// The robot: where it starts and ends, and its reach.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Robot {
    /// The start pose `x_s`.
    pub start: Point,
    /// The goal pose `x_g`.
    pub goal: Point,
    /// Inner radius of the manipulation annulus `R_m`.
    pub reach_min: f64,
    /// Outer radius of the manipulation annulus `R_m`.
    pub reach_max: f64,
    /// The observation annulus around a target's centre, if the scene gives
    /// one (checked against eq. (6)); `None` means the support `S_i`.
    pub observe: Option<(f64, f64)>,
    /// Where the base may stand (lower and upper corner); `None`: anywhere.
    pub base_area: Option<(Point, Point)>,
}

/// Planning parameters.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Planning {
    /// Energy ratio gamma of eq. (2). Default [`DEFAULT_GAMMA`].
    pub gamma: f64,
    /// Required success probability per target. Default [`DEFAULT_DELTA`].
    pub delta: f64,
    /// Raster cell size, metres. Default [`DEFAULT_RESOLUTION`].
    pub resolution: f64,
    /// The partition rule. Default [`Refinement::Levels`].
    pub refinement: Refinement,
    /// Which probability of a region the plan counts on
    /// (`planning.coverage_model`). Default [`CoverageModel::Pose`]: every
    /// stop's pose meets delta for the targets the plan counts on it for.
    pub coverage_model: CoverageModel,
    /// Level-set thresholds of [`Refinement::Levels`], increasing, each in
    /// `(0, 1]`. Default: `[delta]`.
    pub levels: Vec<f64>,
    /// Regions smaller than this (square metres) are dropped as raster
    /// slivers. Default [`DEFAULT_MIN_REGION_AREA`].
    pub min_region_area: f64,
    /// Memory budget of the raster in cells. Default
    /// [`DEFAULT_MAX_RASTER_CELLS`].
    pub max_raster_cells: u64,
}

/// One target's region of interest (TROI) and its MPOI prior.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TargetRegion {
    /// Centre `X_i^c`.
    pub center: Point,
    /// Truncation radius `r_i`.
    pub radius: f64,
    /// Covariance of the (untruncated) normal prior. Default: the paper's
    /// `Sigma_i = r_i I`.
    pub covariance: [[f64; 2]; 2],
    /// Optional name.
    pub label: Option<String>,
}

/// Most parallel rows of one field (`field.rows`).
pub const MAX_ROWS: usize = 10_000;

/// The field `W^g` (where the targets are): one row, the rectangle
/// `[min, max]`, or several parallel rows along `x`, that rectangle and its
/// copies shifted across (`+y`) by `row_spacing`, `2 row_spacing`, ...
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Field {
    /// Lower corner of the first row.
    pub min: Point,
    /// Upper corner of the first row.
    pub max: Point,
    /// Number of parallel rows (`field.rows`, default 1, at most
    /// [`MAX_ROWS`]).
    pub rows: usize,
    /// Distance across (`y`) from one row to the next, metres
    /// (`field.row_spacing`, needed with more than one row; at least the
    /// row's width, so that rows do not overlap). With one row it is the
    /// row's width and means nothing.
    pub row_spacing: f64,
}

impl Field {
    /// One row `[min, max]`.
    pub fn single(min: Point, max: Point) -> Field {
        Field {
            min,
            max,
            rows: 1,
            row_spacing: max.y - min.y,
        }
    }

    /// Row `row` (from 0) alone, as a field of one row.
    pub fn row(&self, row: usize) -> Field {
        let shift = row as f64 * self.row_spacing;
        Field::single(
            Point::new(self.min.x, self.min.y + shift),
            Point::new(self.max.x, self.max.y + shift),
        )
    }

    /// The first row that holds `point` (edges included), if any.
    pub fn row_of(&self, point: Point) -> Option<usize> {
        if point.x < self.min.x || point.x > self.max.x {
            return None;
        }
        let height = point.y - self.min.y;
        if height < 0.0 {
            return None;
        }
        let row = ((height / self.row_spacing).floor() as usize).min(self.rows - 1);
        // The rows beside it too: the row below's top edge holds the point
        // when rows touch, and the quotient may round either way.
        let (below, above) = (row.saturating_sub(1), (row + 1).min(self.rows - 1));
        (below..=above).find(|&candidate| {
            let rectangle = self.row(candidate);
            point.y >= rectangle.min.y && point.y <= rectangle.max.y
        })
    }
}

/// Default length of the camera's view along the row, metres: the paper's
/// 1 m x 1 m workspace.
pub const DEFAULT_VIEW_LENGTH: f64 = 1.0;
/// Default width of the camera's view across the row, metres (the paper's
/// workspace).
pub const DEFAULT_VIEW_WIDTH: f64 = 1.0;
/// Default position of the view's centre relative to the robot's base when
/// the photo is taken, metres ahead along the row and to the left across
/// it: with the default view the photo starts 0.5 m ahead of the base,
/// which is where the shipped scenes put the start before their 1 m x 1 m
/// field ([`DEFAULT_END_OFFSET`]).
pub const DEFAULT_VIEW_OFFSET: [f64; 2] = [DEFAULT_END_OFFSET + 0.5 * DEFAULT_VIEW_LENGTH, 0.0];

/// The overhead camera of a field scene (the `[camera]` table): at each
/// regenerative point the robot photographs the rectangle of this size
/// whose centre lies `offset` from its base; the rows run along `x`.
///
/// A scene with a camera is a *field*: [`crate::field`] runs it cycle by
/// cycle, one cycle per view.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Camera {
    /// Length of the view along the row (`x`), metres. Default
    /// [`DEFAULT_VIEW_LENGTH`]; at least `robot.reach_max`.
    pub view_length: f64,
    /// Width of the view across the row (`y`), metres. Default
    /// [`DEFAULT_VIEW_WIDTH`]; at least `robot.reach_max`, and the view must
    /// hold the field's whole width.
    pub view_width: f64,
    /// The view's centre relative to the base at the regenerative point:
    /// `[ahead, left]`, metres. Default [`DEFAULT_VIEW_OFFSET`].
    pub offset: [f64; 2],
}

impl Default for Camera {
    fn default() -> Self {
        Camera {
            view_length: DEFAULT_VIEW_LENGTH,
            view_width: DEFAULT_VIEW_WIDTH,
            offset: DEFAULT_VIEW_OFFSET,
        }
    }
}

/// A validated scene.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scene {
    /// Name of the scene.
    pub name: String,
    /// The field.
    pub field: Field,
    /// The robot.
    pub robot: Robot,
    /// Planning parameters.
    pub planning: Planning,
    /// The overhead camera, for a field scene (`[camera]`); `None`: the
    /// scene is one cycle, planned whole.
    pub camera: Option<Camera>,
    /// The targets (none only in a field scene).
    pub targets: Vec<TargetRegion>,
    /// The obstacles (`[[obstacles]]`, none by default): where the base may
    /// neither stand nor travel ([`crate::obstacles`]).
    pub obstacles: Obstacles,
}

struct Checker<'a> {
    file: &'a Path,
}

impl Checker<'_> {
    fn invalid(&self, field: &str, value: impl std::fmt::Display, expected: &str) -> SceneError {
        SceneError::InvalidValue {
            file: self.file.to_path_buf(),
            field: field.to_string(),
            value: value.to_string(),
            expected: expected.to_string(),
        }
    }

    fn finite(&self, field: &str, value: f64) -> Result<f64, SceneError> {
        if value.is_finite() {
            Ok(value)
        } else {
            Err(self.invalid(field, display_number(value), "a finite number"))
        }
    }

    fn point(&self, field: &str, value: [f64; 2]) -> Result<Point, SceneError> {
        if value
            .iter()
            .all(|coordinate| coordinate.is_finite() && coordinate.abs() <= MAX_COORDINATE)
        {
            Ok(Point::new(value[0], value[1]))
        } else {
            Err(self.invalid(
                field,
                format!("{value:?}"),
                &format!("two finite coordinates within +-{MAX_COORDINATE} m"),
            ))
        }
    }

    fn positive(&self, field: &str, value: f64) -> Result<f64, SceneError> {
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(self.invalid(field, display_number(value), "a finite number > 0"))
        }
    }

    fn rectangle(
        &self,
        field_min: &str,
        field_max: &str,
        min: [f64; 2],
        max: [f64; 2],
    ) -> Result<(Point, Point), SceneError> {
        let low = self.point(field_min, min)?;
        let high = self.point(field_max, max)?;
        if high.x <= low.x || high.y <= low.y {
            return Err(self.invalid(
                field_max,
                format!("{max:?}"),
                &format!("a corner above and right of {field_min} = {min:?}"),
            ));
        }
        Ok((low, high))
    }

    /// `field.rows` and `field.row_spacing` about the first row `[min,
    /// max]`.
    fn rows(&self, field_file: &FieldFile, min: Point, max: Point) -> Result<Field, SceneError> {
        let rows = field_file.rows.unwrap_or(1);
        if !(1..=MAX_ROWS).contains(&rows) {
            return Err(self.invalid(
                "field.rows",
                rows,
                &format!("a number of parallel rows in 1..={MAX_ROWS}"),
            ));
        }
        let width = max.y - min.y;
        let row_spacing = match (field_file.row_spacing, rows) {
            (None, 1) => width,
            (None, _) => {
                return Err(self.invalid(
                    "field.row_spacing",
                    "missing",
                    &format!("the distance across from one row to the next, metres, beside field.rows = {rows}"),
                ))
            }
            (Some(spacing), _) => spacing,
        };
        let last_top = max.y + (rows - 1) as f64 * row_spacing;
        if !(row_spacing.is_finite() && row_spacing >= width && last_top <= MAX_COORDINATE) {
            return Err(self.invalid(
                "field.row_spacing",
                display_number(row_spacing),
                &format!(
                    "a finite distance of at least the row's width {} (rows must not overlap), the last row within {MAX_COORDINATE} m",
                    display_number(width)
                ),
            ));
        }
        Ok(Field {
            min,
            max,
            rows,
            row_spacing,
        })
    }

    /// The `[robot]` table: start, goal, reach annulus and base area. The
    /// observation annulus is checked later, against the targets, and left
    /// `None` here.
    fn robot(&self, robot_file: &RobotFile, field: &Field) -> Result<Robot, SceneError> {
        let middle = 0.5 * (field.min.y + field.max.y);
        let start = match robot_file.start {
            Some(start) => self.point("robot.start", start)?,
            None => Point::new(field.min.x - DEFAULT_END_OFFSET, middle),
        };
        let goal = match robot_file.goal {
            Some(goal) => self.point("robot.goal", goal)?,
            None => Point::new(field.max.x + DEFAULT_END_OFFSET, middle),
        };
        let reach_min = robot_file.reach_min.unwrap_or(DEFAULT_REACH_MIN);
        if !reach_min.is_finite() || reach_min < 0.0 {
            return Err(self.invalid(
                "robot.reach_min",
                display_number(reach_min),
                "a finite number >= 0",
            ));
        }
        let reach_max = self.positive(
            "robot.reach_max",
            robot_file.reach_max.unwrap_or(DEFAULT_REACH_MAX),
        )?;
        if reach_min >= reach_max {
            return Err(self.invalid(
                "robot.reach_min",
                display_number(reach_min),
                &format!("less than robot.reach_max = {reach_max}"),
            ));
        }
        let base_area = match (robot_file.base_min, robot_file.base_max) {
            (None, None) => None,
            (Some(min), Some(max)) => {
                Some(self.rectangle("robot.base_min", "robot.base_max", min, max)?)
            }
            (Some(min), None) => {
                return Err(self.invalid(
                    "robot.base_min",
                    format!("{min:?}"),
                    "robot.base_max beside it (a base area needs both corners)",
                ))
            }
            (None, Some(max)) => {
                return Err(self.invalid(
                    "robot.base_max",
                    format!("{max:?}"),
                    "robot.base_min beside it (a base area needs both corners)",
                ))
            }
        };
        Ok(Robot {
            start,
            goal,
            reach_min,
            reach_max,
            observe: None,
            base_area,
        })
    }

    /// The `[camera]` table of a field scene: a view at least as long and
    /// as wide as the reach annulus' outer radius, that holds the field's
    /// whole width, and whose first photo (taken at `robot.start`) reaches
    /// back to the start of the field without lying wholly before it.
    fn camera(
        &self,
        camera_file: &CameraFile,
        field: &Field,
        robot: &Robot,
    ) -> Result<Camera, SceneError> {
        let reach_rule = format!(
            "a finite number of at least robot.reach_max = {} (a view smaller than the reach annulus)",
            display_number(robot.reach_max)
        );
        let at_least_reach = |name: &str, value: f64| -> Result<f64, SceneError> {
            if value.is_finite() && value >= robot.reach_max && value <= MAX_COORDINATE {
                Ok(value)
            } else {
                Err(self.invalid(name, display_number(value), &reach_rule))
            }
        };
        let view_length = at_least_reach(
            "camera.view_length",
            camera_file.view_length.unwrap_or(DEFAULT_VIEW_LENGTH),
        )?;
        let view_width = at_least_reach(
            "camera.view_width",
            camera_file.view_width.unwrap_or(DEFAULT_VIEW_WIDTH),
        )?;
        let offset = camera_file.offset.unwrap_or(DEFAULT_VIEW_OFFSET);
        let offset_point = self.point("camera.offset", offset)?;
        let field_width = field.max.y - field.min.y;
        if view_width < field_width {
            return Err(self.invalid(
                "camera.view_width",
                display_number(view_width),
                &format!(
                    "at least the field's width {} (a view that does not hold the row across would skip weeds)",
                    display_number(field_width)
                ),
            ));
        }
        let middle = 0.5 * (field.min.y + field.max.y);
        let (view_low, view_high) = (
            middle + offset_point.y - 0.5 * view_width,
            middle + offset_point.y + 0.5 * view_width,
        );
        if view_low > field.min.y || view_high < field.max.y {
            return Err(self.invalid(
                "camera.offset",
                format!("{offset:?}"),
                &format!(
                    "a sideways offset of at most {} m: the view from the row's centre line spans y = {}..{}, outside the field's {}..{}",
                    display_number(0.5 * (view_width - field_width)),
                    display_number(view_low),
                    display_number(view_high),
                    display_number(field.min.y),
                    display_number(field.max.y)
                ),
            ));
        }
        // The first photo of a pass must hold the field's edge where the
        // pass starts: `edge` of the field at `edge_x`, the photo spanning
        // `low..high`; `skipped` names the weeds it would leave out, `None`
        // when it looks outside the field.
        let photo_error = |photo: &str,
                           edge: &str,
                           edge_x: f64,
                           (low, high): (f64, f64),
                           skipped: Option<&str>| {
            self.invalid(
                "camera.offset",
                format!("{offset:?}"),
                &format!(
                    "a camera whose first photo{photo} holds the {edge} of the field x = {}: it spans x = {}..{}{}",
                    display_number(edge_x),
                    display_number(low),
                    display_number(high),
                    match skipped {
                        Some(side) => format!(" (weeds {side} it would never be photographed)"),
                        None => " (the camera looks outside the field)".to_string(),
                    }
                ),
            )
        };
        let first_low = robot.start.x + offset_point.x - 0.5 * view_length;
        if first_low > field.min.x || first_low + view_length <= field.min.x {
            return Err(photo_error(
                ", taken at robot.start,",
                "start",
                field.min.x,
                (first_low, first_low + view_length),
                (first_low > field.min.x).then_some("before"),
            ));
        }
        // Rows after the first are run back and forth: the odd ones from
        // robot.goal's end (shifted to the row) towards the start, the
        // camera looking ahead along -x.
        let reverse_high = robot.goal.x - offset_point.x + 0.5 * view_length;
        if field.rows > 1
            && (reverse_high < field.max.x || reverse_high - view_length >= field.max.x)
        {
            return Err(photo_error(
                " of the second row, taken at robot.goal's end of it (the rows are run back and forth),",
                "end",
                field.max.x,
                (reverse_high - view_length, reverse_high),
                (reverse_high < field.max.x).then_some("after"),
            ));
        }
        let forward_cycles = ((field.max.x - first_low) / view_length).ceil();
        let reverse_cycles = ((reverse_high - field.min.x) / view_length).ceil();
        let cycles = forward_cycles * field.rows.div_ceil(2) as f64
            + reverse_cycles * (field.rows / 2) as f64;
        if cycles > MAX_CYCLES as f64 {
            return Err(self.invalid(
                "camera.view_length",
                display_number(view_length),
                &format!(
                    "a view long enough for at most {MAX_CYCLES} cycles along the field's rows (it needs {cycles})"
                ),
            ));
        }
        Ok(Camera {
            view_length,
            view_width,
            offset,
        })
    }

    /// The `[planning]` table; the resolution is checked against the
    /// robot's reach annulus.
    fn planning(&self, planning_file: PlanningFile, robot: &Robot) -> Result<Planning, SceneError> {
        let gamma = self.positive(
            "planning.gamma",
            planning_file.gamma.unwrap_or(DEFAULT_GAMMA),
        )?;
        if gamma > MAX_GAMMA {
            return Err(self.invalid(
                "planning.gamma",
                display_number(gamma),
                &format!("an energy ratio in (0, {}]", display_number(MAX_GAMMA)),
            ));
        }
        let delta = planning_file.delta.unwrap_or(DEFAULT_DELTA);
        if !(delta > 0.0 && delta <= 1.0) {
            return Err(self.invalid(
                "planning.delta",
                display_number(delta),
                "a probability in (0, 1]",
            ));
        }
        let resolution = self.positive(
            "planning.resolution",
            planning_file.resolution.unwrap_or(DEFAULT_RESOLUTION),
        )?;
        let annulus_width = robot.reach_max - robot.reach_min;
        if resolution >= annulus_width {
            // A cell as wide as the manipulation annulus cannot resolve it.
            return Err(self.invalid(
                "planning.resolution",
                display_number(resolution),
                &format!(
                    "a cell size below the width of the reach annulus, robot.reach_max - robot.reach_min = {}",
                    display_number(annulus_width)
                ),
            ));
        }
        let coverage_model = match planning_file.coverage_model {
            None => CoverageModel::default(),
            Some(name) => CoverageModel::from_name(&name).ok_or_else(|| {
                self.invalid(
                    "planning.coverage_model",
                    format!("{name:?}"),
                    "\"pose\" (every stop's pose meets delta) or \"region-average\" (the paper's)",
                )
            })?,
        };
        let levels = self.levels(planning_file.levels.unwrap_or_else(|| vec![delta]))?;
        let min_region_area = planning_file
            .min_region_area
            .unwrap_or(DEFAULT_MIN_REGION_AREA);
        if !min_region_area.is_finite() || min_region_area < 0.0 {
            return Err(self.invalid(
                "planning.min_region_area",
                display_number(min_region_area),
                "a finite area >= 0",
            ));
        }
        let max_raster_cells = planning_file
            .max_raster_cells
            .unwrap_or(DEFAULT_MAX_RASTER_CELLS);
        if !(1..=MAX_RASTER_CELLS_CEILING).contains(&max_raster_cells) {
            return Err(self.invalid(
                "planning.max_raster_cells",
                max_raster_cells,
                &format!("a budget in 1..={MAX_RASTER_CELLS_CEILING}"),
            ));
        }
        Ok(Planning {
            gamma,
            delta,
            resolution,
            refinement: planning_file.partition.unwrap_or_default(),
            coverage_model,
            levels,
            min_region_area,
            max_raster_cells,
        })
    }

    /// `planning.levels`: at least one, each a probability, increasing.
    fn levels(&self, levels: Vec<f64>) -> Result<Vec<f64>, SceneError> {
        if levels.is_empty() {
            return Err(self.invalid("planning.levels", "[]", "at least one level"));
        }
        for (index, &level) in levels.iter().enumerate() {
            if !(level > 0.0 && level <= 1.0) {
                return Err(self.invalid(
                    &format!("planning.levels[{index}]"),
                    display_number(level),
                    "a probability in (0, 1]",
                ));
            }
            if index > 0 && level <= levels[index - 1] {
                return Err(self.invalid(
                    &format!("planning.levels[{index}]"),
                    display_number(level),
                    "levels in increasing order",
                ));
            }
        }
        Ok(levels)
    }

    /// The `[[targets]]` entries, each centred inside the field, with a
    /// positive radius and a valid covariance. A scene may have none: its
    /// plan is a walk from the start to the goal (a camera view or a stretch
    /// of row without weeds).
    fn targets(
        &self,
        target_files: Vec<TargetFile>,
        field: &Field,
    ) -> Result<Vec<TargetRegion>, SceneError> {
        let mut targets = Vec::with_capacity(target_files.len());
        for (index, target) in target_files.into_iter().enumerate() {
            let center = self.point(&format!("targets[{index}].center"), target.center)?;
            if field.row_of(center).is_none() {
                let expected = if field.rows == 1 {
                    "a point inside the field".to_string()
                } else {
                    format!(
                        "a point inside one of the field's {} rows: x in {}..{}, y in {}..{} plus a multiple of field.row_spacing = {} (weeds outside every row)",
                        field.rows,
                        display_number(field.min.x),
                        display_number(field.max.x),
                        display_number(field.min.y),
                        display_number(field.max.y),
                        display_number(field.row_spacing)
                    )
                };
                return Err(self.invalid(
                    &format!("targets[{index}].center"),
                    format!("{:?}", target.center),
                    &expected,
                ));
            }
            let radius = self.positive(&format!("targets[{index}].radius"), target.radius)?;
            let covariance = match target.covariance {
                None => [[radius, 0.0], [0.0, radius]],
                Some(matrix) => self.covariance(&format!("targets[{index}].covariance"), matrix)?,
            };
            targets.push(TargetRegion {
                center,
                radius,
                covariance,
                label: target.label,
            });
        }
        Ok(targets)
    }

    /// A target's covariance: finite, symmetric, positive definite.
    fn covariance(&self, field: &str, matrix: [[f64; 2]; 2]) -> Result<[[f64; 2]; 2], SceneError> {
        for row in &matrix {
            for &entry in row {
                self.finite(field, entry)?;
            }
        }
        let symmetric = (matrix[0][1] - matrix[1][0]).abs()
            <= 1e-12 * (matrix[0][1].abs() + matrix[1][0].abs()).max(1.0);
        let determinant = matrix[0][0] * matrix[1][1] - matrix[0][1] * matrix[1][0];
        if !symmetric || matrix[0][0] <= 0.0 || determinant <= 0.0 {
            return Err(self.invalid(
                field,
                format!("{matrix:?}"),
                "a symmetric positive definite 2x2 matrix",
            ));
        }
        Ok(matrix)
    }

    /// The observation annulus, if the scene gives either radius (the other
    /// defaults to the widest support): it must contain every target's
    /// support (eq. (6)).
    fn observation(
        &self,
        robot_file: &RobotFile,
        robot: &Robot,
        targets: &[TargetRegion],
    ) -> Result<Option<(f64, f64)>, SceneError> {
        if robot_file.observe_min.is_none() && robot_file.observe_max.is_none() {
            return Ok(None);
        }
        let (reach_min, reach_max) = (robot.reach_min, robot.reach_max);
        let widest = targets
            .iter()
            .map(|target| target.radius)
            .fold(0.0, f64::max);
        let observe_min = robot_file
            .observe_min
            .unwrap_or((reach_min - widest).max(0.0));
        let observe_max = robot_file.observe_max.unwrap_or(reach_max + widest);
        self.finite("robot.observe_min", observe_min)?;
        self.finite("robot.observe_max", observe_max)?;
        for (index, target) in targets.iter().enumerate() {
            let needed_min = (reach_min - target.radius).max(0.0);
            let needed_max = reach_max + target.radius;
            if observe_min > needed_min + GEOMETRY_TOLERANCE
                || observe_max < needed_max - GEOMETRY_TOLERANCE
            {
                return Err(SceneError::ObservationAnnulus {
                    file: self.file.to_path_buf(),
                    target: index,
                    radius: target.radius,
                    observe_min,
                    observe_max,
                    needed_min,
                    needed_max,
                });
            }
        }
        Ok(Some((observe_min, observe_max)))
    }

    /// Every target's support must meet the base area.
    fn reachable_from_base(
        &self,
        robot: &Robot,
        targets: &[TargetRegion],
        base_min: Point,
        base_max: Point,
    ) -> Result<(), SceneError> {
        for (index, target) in targets.iter().enumerate() {
            let support_outer = robot.reach_max + target.radius;
            let support_inner = (robot.reach_min - target.radius).max(0.0);
            if !annulus_meets_rectangle(
                target.center,
                support_inner,
                support_outer,
                base_min,
                base_max,
            ) {
                return Err(SceneError::Unreachable {
                    file: self.file.to_path_buf(),
                    target: index,
                    center: [target.center.x, target.center.y],
                    base_min: [base_min.x, base_min.y],
                    base_max: [base_max.x, base_max.y],
                });
            }
        }
        Ok(())
    }

    /// The `[[obstacles]]` entries: each a simple polygon of at least three
    /// finite corners; neither the start nor the goal may lie in one
    /// (boundary included: a base may not stand there).
    fn obstacles(
        &self,
        obstacle_files: Vec<ObstacleFile>,
        robot: &Robot,
    ) -> Result<Obstacles, SceneError> {
        let mut polygons = Vec::with_capacity(obstacle_files.len());
        for (index, obstacle) in obstacle_files.into_iter().enumerate() {
            let field = format!("obstacles[{index}].polygon");
            if obstacle.polygon.len() < 3 {
                return Err(self.invalid(
                    &field,
                    format!("{:?}", obstacle.polygon),
                    "a polygon of at least 3 corners [x, y]",
                ));
            }
            let mut corners = Vec::with_capacity(obstacle.polygon.len());
            for (corner, &value) in obstacle.polygon.iter().enumerate() {
                corners.push(self.point(&format!("{field}[{corner}]"), value)?);
            }
            if let Some(problem) = not_simple(&corners) {
                return Err(self.invalid(
                    &field,
                    format!("{:?}", obstacle.polygon),
                    &format!("a simple polygon ({problem})"),
                ));
            }
            polygons.push(corners);
        }
        let obstacles = Obstacles::new(polygons);
        for (name, point) in [("robot.start", robot.start), ("robot.goal", robot.goal)] {
            if let Some(holder) = obstacles.holding(point) {
                return Err(self.invalid(
                    name,
                    format!("[{}, {}]", display_number(point.x), display_number(point.y)),
                    &format!("a point outside every obstacle (it lies in obstacles[{holder}], boundary included)"),
                ));
            }
        }
        Ok(obstacles)
    }

    /// Every target must have a free base position within its support, on
    /// the raster of the scene's resolution (cell centres at `(k + 1/2)
    /// resolution`) and inside the base area if there is one.
    fn reachable_past_obstacles(
        &self,
        robot: &Robot,
        planning: &Planning,
        targets: &[TargetRegion],
        obstacles: &Obstacles,
    ) -> Result<(), SceneError> {
        let resolution = planning.resolution;
        for (index, target) in targets.iter().enumerate() {
            let outer = robot.reach_max + target.radius;
            let inner = (robot.reach_min - target.radius).max(0.0);
            let to_cell = |value: f64| (value / resolution - 0.5).floor() as i64;
            let (low_x, high_x) = (
                to_cell(target.center.x - outer),
                to_cell(target.center.x + outer) + 1,
            );
            let (low_y, high_y) = (
                to_cell(target.center.y - outer),
                to_cell(target.center.y + outer) + 1,
            );
            let in_base_area = |point: Point| {
                robot.base_area.is_none_or(|(low, high)| {
                    point.x >= low.x && point.x <= high.x && point.y >= low.y && point.y <= high.y
                })
            };
            let reachable = (low_y..=high_y).any(|row| {
                (low_x..=high_x).any(|column| {
                    let cell = Point::new(
                        (column as f64 + 0.5) * resolution,
                        (row as f64 + 0.5) * resolution,
                    );
                    let distance = cell.distance(target.center);
                    distance < outer
                        && distance > inner
                        && in_base_area(cell)
                        && obstacles.is_free(cell)
                })
            });
            if !reachable {
                return Err(self.invalid(
                    &format!("targets[{index}].center"),
                    format!("[{}, {}]", display_number(target.center.x), display_number(target.center.y)),
                    &format!(
                        "a target some free base position can reach: the obstacles cover every cell within reach of it at planning.resolution = {}",
                        display_number(resolution)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The raster a scene implies must fit its cell budget, keep its cell
    /// indices exact, and bound the partition's work.
    fn raster_budget(&self, scene: &Scene) -> Result<(), SceneError> {
        if scene.camera.is_some() {
            // A field is planned one view at a time: every cycle's scene
            // must fit the budget, the whole field need not.
            for cycle in crate::field::cycles(scene) {
                self.raster_budget(&cycle.scene(scene))?;
            }
            return Ok(());
        }
        let cells = scene.covering_raster().cell_count();
        if cells > scene.planning.max_raster_cells {
            return Err(SceneError::RasterTooLarge {
                file: self.file.to_path_buf(),
                resolution: scene.planning.resolution,
                cells,
                limit: scene.planning.max_raster_cells,
            });
        }
        // Cell indices are computed in f64 and stored as i64: the farthest
        // support edge, in cells, must stay exactly representable.
        let extent = scene
            .targets
            .iter()
            .map(|target| {
                target.center.x.abs().max(target.center.y.abs())
                    + scene.robot.reach_max
                    + target.radius
            })
            .fold(0.0, f64::max);
        if extent / scene.planning.resolution > MAX_CELL_INDEX {
            return Err(self.invalid(
                "planning.resolution",
                display_number(scene.planning.resolution),
                &format!(
                    "a cell size of at least {} for supports reaching {} m from the origin (cell indices must stay below 2^52)",
                    display_number(extent / MAX_CELL_INDEX),
                    display_number(extent)
                ),
            ));
        }
        let target_count = scene.targets.len() as u64;
        if cells.saturating_mul(target_count) > MAX_RASTER_WORK {
            return Err(self.invalid(
                "targets",
                format!("{target_count} entries"),
                &format!(
                    "at most {} targets on a raster of {cells} cells (the partition evaluates every target in every cell, at most {MAX_RASTER_WORK} evaluations): use a coarser planning.resolution",
                    (MAX_RASTER_WORK / cells.max(1)).max(1)
                ),
            ));
        }
        Ok(())
    }
}

impl Scene {
    /// Reads and validates a scene file.
    ///
    /// # Errors
    /// A [`SceneError`] naming the file, the field and the value.
    pub fn from_file(path: &Path) -> Result<Scene, SceneError> {
        let text = covertour::io::read_text_bounded(path, MAX_SCENE_BYTES).map_err(|error| {
            match error {
                TextReadError::Io(source) => SceneError::Io {
                    file: path.to_path_buf(),
                    source,
                },
                // Too large, not UTF-8: the message names the size or the
                // line and offset.
                other => SceneError::Parse {
                    file: path.to_path_buf(),
                    message: other.to_string(),
                },
            }
        })?;
        Scene::from_toml(&text, path)
    }

    /// Parses and validates scene text; `file` names it in errors. A
    /// leading UTF-8 byte order mark is ignored (TOML allows CRLF line
    /// endings too).
    ///
    /// # Errors
    /// A [`SceneError`] naming the file, the field and the value.
    pub fn from_toml(text: &str, file: &Path) -> Result<Scene, SceneError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let parsed: SceneFile = toml::from_str(text).map_err(|error| SceneError::Parse {
            file: file.to_path_buf(),
            message: toml_message(&error, text),
        })?;
        Scene::validate(parsed, file)
    }

    fn validate(parsed: SceneFile, file: &Path) -> Result<Scene, SceneError> {
        let check = Checker { file };
        let (min, max) =
            check.rectangle("field.min", "field.max", parsed.field.min, parsed.field.max)?;
        let field = check.rows(&parsed.field, min, max)?;
        let robot_file = parsed.robot;
        let mut robot = check.robot(&robot_file, &field)?;
        let planning = check.planning(parsed.planning, &robot)?;
        let camera = match parsed.camera {
            Some(camera_file) => Some(check.camera(&camera_file, &field, &robot)?),
            None if field.rows > 1 => {
                return Err(check.invalid(
                    "field.rows",
                    field.rows,
                    "1 in a scene without a [camera] table (parallel rows are run one camera view at a time, row after row)",
                ))
            }
            None => None,
        };
        let targets = check.targets(parsed.targets, &field)?;
        robot.observe = check.observation(&robot_file, &robot, &targets)?;
        if let Some((base_min, base_max)) = robot.base_area {
            check.reachable_from_base(&robot, &targets, base_min, base_max)?;
        }
        let obstacles = check.obstacles(parsed.obstacles, &robot)?;
        let scene = Scene {
            name: parsed.name,
            field,
            robot,
            planning,
            camera,
            targets,
            obstacles,
        };
        check.raster_budget(&scene)?;
        if !scene.obstacles.is_empty() {
            check.reachable_past_obstacles(
                &scene.robot,
                &scene.planning,
                &scene.targets,
                &scene.obstacles,
            )?;
        }
        Ok(scene)
    }

    /// The raster covering the union of the targets' supports under their
    /// priors, clipped to the base area when the scene has one: the raster
    /// the scene file is checked against (`planning.max_raster_cells`). It
    /// does not allocate.
    pub fn covering_raster(&self) -> Raster {
        Raster::around_discs(
            self.targets
                .iter()
                .map(|target| (target.center, self.robot.reach_max + target.radius)),
            self.planning.resolution,
            self.robot.base_area,
        )
    }

    /// The same scene with another partition rule.
    pub fn with_refinement(mut self, refinement: Refinement) -> Scene {
        self.planning.refinement = refinement;
        self
    }

    /// The same scene with another coverage model.
    pub fn with_coverage_model(mut self, coverage_model: CoverageModel) -> Scene {
        self.planning.coverage_model = coverage_model;
        self
    }

    /// Writes the scene as TOML in the file schema (every default spelled
    /// out), so that generated scenes can be shipped and re-read.
    pub fn to_toml(&self) -> String {
        let mut text = String::new();
        let pair = |point: Point| format!("[{}, {}]", point.x, point.y);
        text.push_str(&format!("name = {:?}\n\n[field]\n", self.name));
        text.push_str(&format!(
            "min = {}\nmax = {}\n",
            pair(self.field.min),
            pair(self.field.max)
        ));
        if self.field.rows > 1 {
            text.push_str(&format!(
                "rows = {}\nrow_spacing = {}\n",
                self.field.rows, self.field.row_spacing
            ));
        }
        text.push_str("\n[robot]\n");
        text.push_str(&format!(
            "start = {}\ngoal = {}\nreach_min = {}\nreach_max = {}\n",
            pair(self.robot.start),
            pair(self.robot.goal),
            self.robot.reach_min,
            self.robot.reach_max
        ));
        if let Some((observe_min, observe_max)) = self.robot.observe {
            text.push_str(&format!(
                "observe_min = {observe_min}\nobserve_max = {observe_max}\n"
            ));
        }
        if let Some((base_min, base_max)) = self.robot.base_area {
            text.push_str(&format!(
                "base_min = {}\nbase_max = {}\n",
                pair(base_min),
                pair(base_max)
            ));
        }
        let planning = &self.planning;
        text.push_str(&format!(
            "\n[planning]\ngamma = {}\ndelta = {}\nresolution = {}\npartition = {:?}\n",
            planning.gamma,
            planning.delta,
            planning.resolution,
            planning.refinement.name()
        ));
        if planning.coverage_model != CoverageModel::default() {
            text.push_str(&format!(
                "coverage_model = {:?}\n",
                planning.coverage_model.name()
            ));
        }
        if planning.levels != [planning.delta] {
            text.push_str(&format!("levels = {:?}\n", planning.levels));
        }
        if planning.min_region_area != DEFAULT_MIN_REGION_AREA {
            text.push_str(&format!("min_region_area = {}\n", planning.min_region_area));
        }
        if planning.max_raster_cells != DEFAULT_MAX_RASTER_CELLS {
            text.push_str(&format!(
                "max_raster_cells = {}\n",
                planning.max_raster_cells
            ));
        }
        if let Some(camera) = &self.camera {
            text.push_str(&format!(
                "\n[camera]\nview_length = {}\nview_width = {}\noffset = [{}, {}]\n",
                camera.view_length, camera.view_width, camera.offset[0], camera.offset[1]
            ));
        }
        for target in &self.targets {
            text.push_str(&format!(
                "\n[[targets]]\ncenter = {}\nradius = {}\n",
                pair(target.center),
                target.radius
            ));
            let default = [[target.radius, 0.0], [0.0, target.radius]];
            if target.covariance != default {
                text.push_str(&format!("covariance = {:?}\n", target.covariance));
            }
            if let Some(label) = &target.label {
                text.push_str(&format!("label = {label:?}\n"));
            }
        }
        for obstacle in &self.obstacles.obstacles {
            let corners: Vec<String> = obstacle
                .polygon
                .iter()
                .map(|&corner| pair(corner))
                .collect();
            text.push_str(&format!(
                "\n[[obstacles]]\npolygon = [{}]\n",
                corners.join(", ")
            ));
        }
        text
    }
}

/// Whether the closed annulus `inner <= |x - center| <= outer` meets the
/// rectangle `[min, max]`.
fn annulus_meets_rectangle(center: Point, inner: f64, outer: f64, min: Point, max: Point) -> bool {
    let nearest = Point::new(center.x.clamp(min.x, max.x), center.y.clamp(min.y, max.y));
    let nearest_distance = nearest.distance(center);
    let farthest_distance = [
        Point::new(min.x, min.y),
        Point::new(min.x, max.y),
        Point::new(max.x, min.y),
        Point::new(max.x, max.y),
    ]
    .into_iter()
    .map(|corner| corner.distance(center))
    .fold(0.0, f64::max);
    nearest_distance < outer && farthest_distance > inner
}

/// Why a polygon is not simple, if it is not: two edges that meet away
/// from a shared corner, two consecutive edges that fold back over each
/// other, or no area.
fn not_simple(corners: &[Point]) -> Option<String> {
    let count = corners.len();
    let edge = |index: usize| (corners[index], corners[(index + 1) % count]);
    for first in 0..count {
        let (a, b) = edge(first);
        if a.distance(b) <= crate::obstacles::BOUNDARY_TOLERANCE {
            return Some(format!(
                "corners {first} and {} coincide",
                (first + 1) % count
            ));
        }
        let (_, c) = edge((first + 1) % count);
        if segment_point_distance(b, c, a) <= crate::obstacles::BOUNDARY_TOLERANCE
            || segment_point_distance(a, b, c) <= crate::obstacles::BOUNDARY_TOLERANCE
        {
            return Some(format!(
                "edges {first} and {} fold back over each other",
                (first + 1) % count
            ));
        }
        for second in first + 2..count {
            if first == 0 && second == count - 1 {
                continue;
            }
            let (c, d) = edge(second);
            if segments_meet(a, b, c, d) {
                return Some(format!(
                    "edges {first} and {second} meet away from a shared corner"
                ));
            }
        }
    }
    let area = Obstacle::new(corners.to_vec()).signed_double_area().abs();
    (area <= crate::obstacles::BOUNDARY_TOLERANCE).then(|| "it has no area".to_string())
}

/// The file a scene came from, for messages (used by callers that build
/// scenes in memory).
pub fn in_memory() -> PathBuf {
    PathBuf::from("<memory>")
}
