//! The plan figure, in the spirit of the paper's Fig. 2-3, drawn with
//! plotters: the left panel shows the TROIs over the PTRM (`max_i p_i` as a
//! heat map), the right panel the partition's regions, the chosen ones
//! highlighted, and the plan's poses and path. Both panels have axes in
//! metres, the field outline, start and goal; under them a colour bar of
//! the PTRM, a scale bar and a legend, outside the data.
//!
//! **Raster layers as images.** The heat map and the region layer are one
//! PNG each (the `png` crate), embedded base64 in the SVG and scaled
//! without smoothing, one image pixel per raster cell (or per few cells in
//! a large scene): a figure of a 7-weed scene is tens of kilobytes where
//! rectangles per tile took a megabyte.
//!
//! **Chosen regions.** A region is a set of cells with one signature, and
//! it can have several pieces (4-connected components). The robot stops in
//! one of them, so the piece holding a stop's pose is drawn solid blue, and
//! the other pieces of a chosen region are drawn hatched ("chosen region,
//! no stop here"): every cell of a chosen region is marked, consistently,
//! and only where the robot stands is it solid.
//!
//! **Obstacles.** They are drawn grey and outlined over both panels, with
//! a legend entry ([`OBSTACLE_KEY`]) in a scene that has some, and the
//! heat map is white at cells that are not free base positions.
//!
//! **Labels.** Stop numbers are written inside their markers; target,
//! start and goal labels are placed around their points at the first of
//! several candidate positions that meets no marker, no other label and
//! stays inside the plot ([`place_labels`]).

use std::collections::VecDeque;
use std::fmt::Write;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::geometry::Point;
use crate::partition::{Partition, NO_REGION};
use crate::plan::Plan;
use crate::ptrm::ReachabilityMap;
use crate::scene::Scene;

/// The longer side of each panel's plot area, pixels.
pub const PLOT_PIXELS: f64 = 440.0;
/// The most image pixels along either axis of a raster layer: a finer
/// raster is sampled every few cells.
pub const MAX_IMAGE_PIXELS: f64 = 400.0;

/// Pixels left of a plot area for the y axis (ticks and description).
const Y_AXIS_PIXELS: f64 = 58.0;
/// Pixels under a plot area for the x axis.
const X_AXIS_PIXELS: f64 = 42.0;
/// Pixels above a plot area for the panel title.
const TITLE_PIXELS: f64 = 30.0;
/// Pixels right of a plot area.
const RIGHT_PIXELS: f64 = 18.0;
/// Height of one legend row, pixels.
const LEGEND_ROW_PIXELS: f64 = 20.0;
/// Width of one legend column, pixels.
const LEGEND_COLUMN_PIXELS: f64 = 262.0;
/// Width of the block of colour bar and scale bar, pixels.
const BARS_PIXELS: f64 = 300.0;
/// Plotters' font size of the labels (SVG font size is this / 1.24).
const LABEL_FONT: f64 = 15.0;
/// Radius of a stop marker, pixels.
const STOP_RADIUS: f64 = 8.0;

/// Colour of a chosen region's piece where the robot stops.
const CHOSEN: (u8, u8, u8) = (40, 110, 210);
/// Background colour of a chosen region's piece without a stop (hatched
/// with [`CHOSEN`]).
const CHOSEN_ELSEWHERE: (u8, u8, u8) = (196, 214, 242);
/// Target colour.
const TARGET: RGBColor = RGBColor(0, 110, 40);
/// Stop marker colour.
const STOP: RGBColor = RGBColor(255, 165, 0);
/// Field outline colour.
const FIELD: RGBColor = RGBColor(90, 90, 90);
/// Fill of an obstacle (`[[obstacles]]`), where the base may not go.
const OBSTACLE: RGBColor = RGBColor(150, 150, 150);

/// Why a figure could not be drawn: a drawing backend's error, as text.
#[derive(Debug, Clone, thiserror::Error)]
#[error("cannot draw the figure: {message}")]
pub struct DrawError {
    message: String,
}

impl DrawError {
    /// An error with the backend's message.
    pub fn new(message: impl std::fmt::Display) -> DrawError {
        DrawError {
            message: message.to_string(),
        }
    }
}

/// The options under which resvg reads this module's figures: the system
/// fonts, with the first installed sans-serif face standing in for
/// `sans-serif` (which fontdb maps to Arial), as a browser's font
/// configuration would.
pub fn render_options() -> resvg::usvg::Options<'static> {
    let mut options = resvg::usvg::Options::default();
    options.fontdb_mut().load_system_fonts();
    let sans = options
        .fontdb
        .faces()
        .flat_map(|face| face.families.iter().map(|(family, _)| family.clone()))
        .find(|family| family.contains("Sans"));
    if let Some(sans) = sans {
        options.fontdb_mut().set_sans_serif_family(sans);
    }
    options
}

/// A PNG image of an SVG drawing (a plan or experiment figure), rendered at
/// its own size by resvg under [`render_options`].
///
/// # Errors
/// [`DrawError`] when the drawing cannot be read back, has no area, or the
/// image cannot be encoded.
pub fn svg_to_png(drawing: &str) -> Result<Vec<u8>, DrawError> {
    use resvg::{tiny_skia, usvg};
    let tree = usvg::Tree::from_str(drawing, &render_options()).map_err(DrawError::new)?;
    let size = tree.size().to_int_size();
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height())
        .ok_or_else(|| DrawError::new("the drawing has no area to render"))?;
    resvg::render(&tree, tiny_skia::Transform::default(), &mut pixmap.as_mut());
    pixmap.encode_png().map_err(DrawError::new)
}

/// A rectangle in pixels (`y` grows downwards).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelBox {
    /// Left edge.
    pub left: f64,
    /// Top edge.
    pub top: f64,
    /// Right edge.
    pub right: f64,
    /// Bottom edge.
    pub bottom: f64,
}

impl PixelBox {
    /// The square of half-side `radius` around a point.
    pub fn around(x: f64, y: f64, radius: f64) -> PixelBox {
        PixelBox {
            left: x - radius,
            top: y - radius,
            right: x + radius,
            bottom: y + radius,
        }
    }

    /// Whether the two boxes share interior points.
    pub fn overlaps(&self, other: &PixelBox) -> bool {
        self.left < other.right
            && other.left < self.right
            && self.top < other.bottom
            && other.top < self.bottom
    }

    /// Whether `other` lies inside this box.
    pub fn contains(&self, other: &PixelBox) -> bool {
        other.left >= self.left
            && other.right <= self.right
            && other.top >= self.top
            && other.bottom <= self.bottom
    }

    fn overlap_area(&self, other: &PixelBox) -> f64 {
        let width = self.right.min(other.right) - self.left.max(other.left);
        let height = self.bottom.min(other.bottom) - self.top.max(other.top);
        width.max(0.0) * height.max(0.0)
    }
}

/// A label to place: its text, the point it names and the radius of that
/// point's marker (the label keeps clear of it), pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelRequest {
    /// The text.
    pub text: String,
    /// The point, pixels.
    pub anchor: (f64, f64),
    /// The marker's radius, pixels.
    pub clearance: f64,
}

/// The box a label's text takes at `LABEL_FONT`: an estimate from the
/// character count (DejaVu Sans and Helvetica advance about 0.62 em for
/// letters and digits), with a pixel of padding.
pub fn label_size(text: &str) -> (f64, f64) {
    let font = LABEL_FONT / 1.24;
    (0.64 * font * text.chars().count() as f64 + 4.0, font + 4.0)
}

/// Places each label (in order) at the first candidate position around its
/// point, on rings of growing distance, whose box overlaps no obstacle
/// (markers), no label placed before and stays inside `bounds`; when no
/// candidate is free, the one with the least overlap. Returns the boxes.
pub fn place_labels(
    labels: &[LabelRequest],
    obstacles: &[PixelBox],
    bounds: PixelBox,
) -> Vec<PixelBox> {
    let mut placed: Vec<PixelBox> = Vec::with_capacity(labels.len());
    for label in labels {
        let (width, height) = label_size(&label.text);
        let (x, y) = label.anchor;
        let mut best: Option<(f64, PixelBox)> = None;
        'rings: for ring in [1.0, 5.0, 10.0, 18.0] {
            let gap = label.clearance + ring;
            let diagonal = 0.72 * gap;
            let corners = [
                (x + gap, y - height / 2.0),
                (x + diagonal, y - diagonal - height),
                (x - width / 2.0, y - gap - height),
                (x - diagonal - width, y - diagonal - height),
                (x - gap - width, y - height / 2.0),
                (x - diagonal - width, y + diagonal),
                (x - width / 2.0, y + gap),
                (x + diagonal, y + diagonal),
            ];
            for (left, top) in corners {
                let candidate = PixelBox {
                    left,
                    top,
                    right: left + width,
                    bottom: top + height,
                };
                let mut cost: f64 = obstacles
                    .iter()
                    .chain(&placed)
                    .map(|other| candidate.overlap_area(other))
                    .sum();
                if !bounds.contains(&candidate) {
                    cost += width * height;
                }
                if best.as_ref().is_none_or(|(least, _)| cost < *least) {
                    best = Some((cost, candidate));
                }
                if cost == 0.0 {
                    break 'rings;
                }
            }
        }
        if let Some((_, chosen)) = best {
            placed.push(chosen);
        }
    }
    placed
}

/// The pixel grid of the raster layers: square pixels of `pixel` metres,
/// `columns` x `rows`, the first column starting at `origin.x`, the first
/// row (the top of the image) ending at the top edge `origin.y + rows *
/// pixel`.
#[derive(Debug, Clone, Copy)]
struct ImageGrid {
    origin: Point,
    pixel: f64,
    columns: usize,
    rows: usize,
}

impl ImageGrid {
    /// The centre of image pixel (`column`, `row`), row 0 at the top.
    fn center(&self, column: usize, row: usize) -> Point {
        Point::new(
            self.origin.x + (column as f64 + 0.5) * self.pixel,
            self.origin.y + (self.rows - row) as f64 * self.pixel - 0.5 * self.pixel,
        )
    }

    fn high(&self) -> Point {
        Point::new(
            self.origin.x + self.columns as f64 * self.pixel,
            self.origin.y + self.rows as f64 * self.pixel,
        )
    }
}

/// The extent drawn (the raster, the field, start and goal, with a margin)
/// as a grid of whole pixels aligned with the raster's cells.
fn image_grid(scene: &Scene, partition: &Partition) -> ImageGrid {
    let raster = &partition.raster;
    let mut low = scene.field.min;
    let mut high = scene.field.max;
    let mut extend = |point: Point| {
        low = Point::new(low.x.min(point.x), low.y.min(point.y));
        high = Point::new(high.x.max(point.x), high.y.max(point.y));
    };
    extend(scene.robot.start);
    extend(scene.robot.goal);
    if raster.cell_count() > 0 {
        let half = 0.5 * raster.resolution;
        let first = raster.center(0, 0);
        let last = raster.center(raster.rows - 1, raster.columns - 1);
        extend(Point::new(first.x - half, first.y - half));
        extend(Point::new(last.x + half, last.y + half));
    }
    let span = (high.x - low.x).max(high.y - low.y).max(0.1);
    let margin = 0.04 * span;
    let span = span + 2.0 * margin;
    let resolution = raster.resolution;
    let cells = (span / resolution / MAX_IMAGE_PIXELS).ceil().max(1.0);
    let pixel = cells * resolution;
    let origin = Point::new(
        ((low.x - margin) / pixel).floor() * pixel,
        ((low.y - margin) / pixel).floor() * pixel,
    );
    ImageGrid {
        origin,
        pixel,
        columns: ((high.x + margin - origin.x) / pixel).ceil().max(1.0) as usize,
        rows: ((high.y + margin - origin.y) / pixel).ceil().max(1.0) as usize,
    }
}

/// The PTRM colour map, white (0) through yellow and orange to dark red
/// (1), piecewise linear.
pub fn heat_colour(value: f64) -> (u8, u8, u8) {
    const STOPS: [(f64, [f64; 3]); 5] = [
        (0.0, [255.0, 255.0, 255.0]),
        (0.25, [254.0, 224.0, 139.0]),
        (0.5, [253.0, 150.0, 70.0]),
        (0.75, [215.0, 40.0, 40.0]),
        (1.0, [110.0, 0.0, 30.0]),
    ];
    let value = if value.is_nan() {
        0.0
    } else {
        value.clamp(0.0, 1.0)
    };
    let upper = STOPS
        .iter()
        .position(|&(at, _)| at >= value)
        .unwrap_or(STOPS.len() - 1)
        .max(1);
    let (low_at, low) = STOPS[upper - 1];
    let (high_at, high) = STOPS[upper];
    let weight = (value - low_at) / (high_at - low_at);
    let channel = |index: usize| (low[index] + weight * (high[index] - low[index])).round() as u8;
    (channel(0), channel(1), channel(2))
}

/// A pale colour per region (golden-angle hues at low saturation, so that
/// the blue of the chosen regions stands out).
fn region_colour(region: u32) -> (u8, u8, u8) {
    let hue = (region as f64 * 137.508) % 360.0 / 60.0;
    let (saturation, lightness) = (0.35, 0.84);
    let chroma = (1.0 - (2.0 * lightness - 1.0_f64).abs()) * saturation;
    let second = chroma * (1.0 - (hue % 2.0 - 1.0).abs());
    let (red, green, blue) = match hue as u32 {
        0 => (chroma, second, 0.0),
        1 => (second, chroma, 0.0),
        2 => (0.0, chroma, second),
        3 => (0.0, second, chroma),
        4 => (second, 0.0, chroma),
        _ => (chroma, 0.0, second),
    };
    let offset = lightness - chroma / 2.0;
    let channel = |value: f64| (255.0 * (value + offset)).round() as u8;
    (channel(red), channel(green), channel(blue))
}

/// Per raster cell, whether it lies in a piece (a 4-connected component of
/// one region's cells) that holds a stop's pose.
fn stop_pieces(partition: &Partition, plan: Option<&Plan>) -> Vec<bool> {
    let raster = &partition.raster;
    let mut marked = vec![false; partition.labels.len()];
    let Some(plan) = plan else {
        return marked;
    };
    for stop in &plan.stops {
        let label = stop.region as u32;
        // The pose lies in its region; should rounding put it in a
        // neighbouring cell, the region's cell nearest to it is the seed.
        let seed = raster
            .cell_at(stop.pose)
            .filter(|&cell| partition.labels[cell] == label)
            .or_else(|| {
                partition.regions.get(stop.region).and_then(|region| {
                    region
                        .cells
                        .iter()
                        .map(|&cell| cell as usize)
                        .min_by(|&a, &b| {
                            let distance = |cell| raster.center_of(cell).distance(stop.pose);
                            distance(a).total_cmp(&distance(b))
                        })
                })
            });
        let Some(seed) = seed else { continue };
        let mut queue = VecDeque::from([seed]);
        marked[seed] = true;
        while let Some(cell) = queue.pop_front() {
            let (row, column) = (cell / raster.columns, cell % raster.columns);
            let neighbours = [
                (row > 0).then(|| cell - raster.columns),
                (row + 1 < raster.rows).then(|| cell + raster.columns),
                (column > 0).then(|| cell - 1),
                (column + 1 < raster.columns).then(|| cell + 1),
            ];
            for next in neighbours.into_iter().flatten() {
                if !marked[next] && partition.labels[next] == label {
                    marked[next] = true;
                    queue.push_back(next);
                }
            }
        }
    }
    marked
}

/// The RGB pixels of the two raster layers: the PTRM heat map and the
/// regions. The heat map is white where the base may not stand: at a pixel
/// whose raster cell (or, off the raster, whose own centre) is not free.
fn raster_layers(
    grid: &ImageGrid,
    map: &ReachabilityMap,
    partition: &Partition,
    plan: Option<&Plan>,
) -> (Vec<u8>, Vec<u8>) {
    let raster = &partition.raster;
    let chosen: Vec<u32> = plan
        .map(|plan| plan.stops.iter().map(|stop| stop.region as u32).collect())
        .unwrap_or_default();
    let pieces = stop_pieces(partition, plan);
    let targets: Vec<(Point, f64)> = map
        .targets()
        .iter()
        .map(|target| (target.center(), target.support().1))
        .collect();
    let mut heat = Vec::with_capacity(grid.columns * grid.rows * 3);
    let mut regions = Vec::with_capacity(grid.columns * grid.rows * 3);
    for row in 0..grid.rows {
        for column in 0..grid.columns {
            let point = grid.center(column, row);
            let free = partition.obstacles.is_empty()
                || partition.obstacles.is_free(
                    raster
                        .cell_at(point)
                        .map_or(point, |cell| raster.center_of(cell)),
                );
            let value = targets
                .iter()
                .filter(|_| free)
                .enumerate()
                .filter(|(_, &(center, outer))| center.distance(point) <= outer)
                .map(|(target, _)| map.probability(target, point))
                .fold(0.0, f64::max);
            let (red, green, blue) = heat_colour(value);
            heat.extend([red, green, blue]);
            let colour = match raster.cell_at(point) {
                Some(cell) if partition.labels[cell] != NO_REGION => {
                    let label = partition.labels[cell];
                    if pieces[cell] {
                        CHOSEN
                    } else if chosen.contains(&label) {
                        if (row + column) % 4 == 0 {
                            CHOSEN
                        } else {
                            CHOSEN_ELSEWHERE
                        }
                    } else {
                        region_colour(label)
                    }
                }
                _ => (255, 255, 255),
            };
            regions.extend([colour.0, colour.1, colour.2]);
        }
    }
    (heat, regions)
}

/// A PNG of RGB pixels.
fn png_bytes(width: usize, height: usize, pixels: &[u8]) -> Result<Vec<u8>, DrawError> {
    let mut bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut bytes, width as u32, height as u32);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::High);
    let mut writer = encoder.write_header().map_err(DrawError::new)?;
    writer.write_image_data(pixels).map_err(DrawError::new)?;
    writer.finish().map_err(DrawError::new)?;
    Ok(bytes)
}

/// Standard base64 (RFC 4648, with padding).
pub fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut text = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let word = (u32::from(chunk[0]) << 16)
            | (u32::from(*chunk.get(1).unwrap_or(&0)) << 8)
            | u32::from(*chunk.get(2).unwrap_or(&0));
        for position in 0..4 {
            if position <= chunk.len() {
                let index = (word >> (18 - 6 * position)) & 63;
                text.push(char::from(ALPHABET[index as usize]));
            } else {
                text.push('=');
            }
        }
    }
    text
}

/// Metres to pixels in one panel's plot area.
#[derive(Debug, Clone, Copy)]
struct Frame {
    low: Point,
    high: Point,
    left: f64,
    top: f64,
    scale: f64,
}

impl Frame {
    fn x(&self, x: f64) -> f64 {
        self.left + (x - self.low.x) * self.scale
    }

    fn y(&self, y: f64) -> f64 {
        self.top + (self.high.y - y) * self.scale
    }

    fn point(&self, point: Point) -> (f64, f64) {
        (self.x(point.x), self.y(point.y))
    }

    fn pixel(&self, point: Point) -> (i32, i32) {
        let (x, y) = self.point(point);
        (x.round() as i32, y.round() as i32)
    }

    fn plot_box(&self) -> PixelBox {
        PixelBox {
            left: self.left,
            top: self.top,
            right: self.x(self.high.x),
            bottom: self.y(self.low.y),
        }
    }
}

/// What the figure shows at each labelled point, in plot pixels relative
/// to the plot area's top-left corner (the same in both panels).
#[derive(Debug, Clone)]
pub struct Labels {
    /// The labels asked for: targets `T0`, `T1`, ..., then `start` and
    /// `goal`.
    pub requests: Vec<LabelRequest>,
    /// The markers the labels keep clear of: target centres, start, goal
    /// and stops.
    pub markers: Vec<PixelBox>,
    /// The boxes chosen, one per request.
    pub boxes: Vec<PixelBox>,
}

/// The label layout of a figure of `scene` with `plan` (see [`Labels`]).
pub fn label_layout(scene: &Scene, partition: &Partition, plan: Option<&Plan>) -> Labels {
    let grid = image_grid(scene, partition);
    let frame = frame_at(&grid, 0.0, 0.0);
    layout_labels(scene, plan, &frame)
}

fn layout_labels(scene: &Scene, plan: Option<&Plan>, frame: &Frame) -> Labels {
    let mut requests = Vec::new();
    let mut markers = Vec::new();
    for (index, target) in scene.targets.iter().enumerate() {
        let (x, y) = frame.point(target.center);
        requests.push(LabelRequest {
            text: format!("T{index}"),
            anchor: (x, y),
            clearance: 3.0,
        });
        markers.push(PixelBox::around(x, y, 3.0));
    }
    for (point, name) in [(scene.robot.start, "start"), (scene.robot.goal, "goal")] {
        let (x, y) = frame.point(point);
        requests.push(LabelRequest {
            text: name.to_string(),
            anchor: (x, y),
            clearance: 6.0,
        });
        markers.push(PixelBox::around(x, y, 6.0));
    }
    for stop in plan.map(|plan| plan.stops.as_slice()).unwrap_or_default() {
        let (x, y) = frame.point(stop.pose);
        markers.push(PixelBox::around(x, y, STOP_RADIUS));
    }
    let boxes = place_labels(&requests, &markers, frame.plot_box());
    Labels {
        requests,
        markers,
        boxes,
    }
}

fn frame_at(grid: &ImageGrid, left: f64, top: f64) -> Frame {
    let high = grid.high();
    let span = (high.x - grid.origin.x).max(high.y - grid.origin.y);
    Frame {
        low: grid.origin,
        high,
        left,
        top,
        scale: PLOT_PIXELS / span,
    }
}

/// The items of the legend, in order.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Key {
    Troi,
    Target,
    StartGoal,
    Path,
    Stop,
    ChosenStop,
    ChosenElsewhere,
    Other,
    Field,
    Obstacle,
}

impl Key {
    fn text(self) -> &'static str {
        match self {
            Key::Troi => "TROI (radius r_i)",
            Key::Target => "target T_i (TROI centre)",
            Key::StartGoal => "start (square), goal (triangle)",
            Key::Path => "path through the poses",
            Key::Stop => "stop: base pose, in visiting order",
            Key::ChosenStop => "chosen region, piece with the stop",
            Key::ChosenElsewhere => "chosen region, piece without a stop",
            Key::Other => "region not chosen",
            Key::Field => "field W^g",
            Key::Obstacle => OBSTACLE_KEY,
        }
    }
}

const KEYS: [Key; 9] = [
    Key::Troi,
    Key::Target,
    Key::StartGoal,
    Key::Path,
    Key::Stop,
    Key::ChosenStop,
    Key::ChosenElsewhere,
    Key::Other,
    Key::Field,
];

/// The legend's text for the obstacles (drawn only for a scene with some).
pub const OBSTACLE_KEY: &str = "obstacle: no base pose, no travel";

/// The legend items for a scene: [`KEYS`], and the obstacles' entry when
/// it has any.
fn legend_keys(scene: &Scene) -> Vec<Key> {
    let mut keys = KEYS.to_vec();
    if !scene.obstacles.is_empty() {
        keys.push(Key::Obstacle);
    }
    keys
}

fn error<E: std::fmt::Display>(error: E) -> DrawError {
    DrawError::new(error)
}

fn rgb((red, green, blue): (u8, u8, u8)) -> RGBColor {
    RGBColor(red, green, blue)
}

/// A metric "nice" length of about a fifth of `span`: 1, 2 or 5 times a
/// power of ten.
fn scale_bar_length(span: f64) -> f64 {
    let target = span / 5.0;
    let power = 10f64.powf(target.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|step| step * power)
        .find(|&length| length <= target)
        .unwrap_or(power)
}

fn metres(value: f64) -> String {
    let text = format!("{value:.2}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" {
        "0".into()
    } else {
        text.to_string()
    }
}

/// Draws a scene, its map and partition, and optionally a plan: two panels
/// (the PTRM with the TROIs; the regions with the plan) with axes in
/// metres, and under them a colour bar, a scale bar and a legend. See the
/// module documentation for what is drawn how.
///
/// # Errors
/// [`DrawError`] if a drawing backend fails (they write into memory, so
/// this is not expected).
pub fn scene_svg(
    scene: &Scene,
    map: &ReachabilityMap,
    partition: &Partition,
    plan: Option<&Plan>,
) -> Result<String, DrawError> {
    let grid = image_grid(scene, partition);
    let probe = frame_at(&grid, 0.0, 0.0);
    let plot = probe.plot_box();
    let (plot_width, plot_height) = (plot.right.ceil(), plot.bottom.ceil());
    let panel_width = Y_AXIS_PIXELS + plot_width + RIGHT_PIXELS;
    let panel_height = TITLE_PIXELS + plot_height + X_AXIS_PIXELS;
    let width = (2.0 * panel_width).max(BARS_PIXELS + 2.0 * LEGEND_COLUMN_PIXELS + 20.0);
    let legend_columns = ((width - BARS_PIXELS - 20.0) / LEGEND_COLUMN_PIXELS)
        .floor()
        .max(1.0);
    let legend_rows = (legend_keys(scene).len() as f64 / legend_columns).ceil();
    let strip_height = (legend_rows * LEGEND_ROW_PIXELS + 16.0).max(96.0);
    let height = panel_height + strip_height;
    let frames = [0.0, panel_width]
        .map(|left| frame_at(&grid, (left + Y_AXIS_PIXELS).round(), TITLE_PIXELS));

    let (heat, regions) = raster_layers(&grid, map, partition, plan);
    let images = [
        png_bytes(grid.columns, grid.rows, &heat)?,
        png_bytes(grid.columns, grid.rows, &regions)?,
    ];

    let mut overlay = String::new();
    {
        let root = SVGBackend::with_string(&mut overlay, (width as u32, height as u32))
            .into_drawing_area();
        let (panels, strip) = root.split_vertically(panel_height as u32);
        let (left, right) = panels.split_horizontally(panel_width as u32);
        let titles = [
            format!("{}: PTRM, max_i p_i", scene.name),
            format!(
                "partition {} ({} regions), plan: {}",
                partition.refinement.name(),
                partition.region_count(),
                match plan {
                    Some(plan) => stops_phrase(plan.stops.len()),
                    None => "none".into(),
                }
            ),
        ];
        for (panel, (area, title)) in [left, right].iter().zip(titles).enumerate() {
            draw_panel(area, &frames[panel], &title)?;
        }
        let labels = layout_labels(scene, plan, &frames[0]);
        for (panel, frame) in frames.iter().enumerate() {
            draw_overlay(
                &root,
                frame,
                scene,
                if panel == 1 { plan } else { None },
                &labels,
                frames[panel].left - frames[0].left,
            )?;
        }
        draw_strip(&strip, scene, &frames[0], width)?;
        root.present().map_err(error)?;
    }

    let mut svg =
        String::with_capacity(overlay.len() + images.iter().map(Vec::len).sum::<usize>() * 2);
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.0} {height:.0}">"#
    );
    let _ = writeln!(svg, r#"<rect width="100%" height="100%" fill="white"/>"#);
    for (frame, (image, layer)) in frames.iter().zip(images.iter().zip(["ptrm", "regions"])) {
        let box_ = frame.plot_box();
        let _ = writeln!(
            svg,
            r#"<image id="{layer}" x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" preserveAspectRatio="none" image-rendering="pixelated" style="image-rendering:pixelated" xlink:href="data:image/png;base64,{}"/>"#,
            box_.left,
            box_.top,
            box_.right - box_.left,
            box_.bottom - box_.top,
            base64(image)
        );
    }
    // The plotters drawing (axes, shapes, text) over the images.
    svg.push_str(overlay.trim_end());
    svg.push_str("\n</svg>\n");
    Ok(svg)
}

/// "1 stop", "3 stops".
pub fn stops_phrase(count: usize) -> String {
    if count == 1 {
        "1 stop".into()
    } else {
        format!("{count} stops")
    }
}

/// One panel's title and axes (ticks in metres) around its plot area.
fn draw_panel(
    area: &DrawingArea<SVGBackend, Shift>,
    frame: &Frame,
    title: &str,
) -> Result<(), DrawError> {
    let (title_area, chart_area) = area.split_vertically(TITLE_PIXELS as u32);
    title_area
        .draw(&Text::new(
            title.to_string(),
            (Y_AXIS_PIXELS as i32, 8),
            ("sans-serif", 17).into_font(),
        ))
        .map_err(error)?;
    let plot = frame.plot_box();
    let mut chart = ChartBuilder::on(&chart_area)
        .x_label_area_size(X_AXIS_PIXELS as u32)
        .y_label_area_size(Y_AXIS_PIXELS as u32)
        .margin_right(
            (chart_area.dim_in_pixel().0 as f64 - Y_AXIS_PIXELS - (plot.right - plot.left)).max(0.0)
                as u32,
        )
        .build_cartesian_2d(frame.low.x..frame.high.x, frame.low.y..frame.high.y)
        .map_err(error)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .x_labels(8)
        .y_labels(8)
        .x_label_formatter(&|value| metres(*value))
        .y_label_formatter(&|value| metres(*value))
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .draw()
        .map_err(error)?;
    Ok(())
}

/// TROIs, targets, field, start and goal, and in the plan panel the path
/// and the stops; labels at `labels` shifted right by `shift` pixels.
fn draw_overlay(
    root: &DrawingArea<SVGBackend, Shift>,
    frame: &Frame,
    scene: &Scene,
    plan: Option<&Plan>,
    labels: &Labels,
    shift: f64,
) -> Result<(), DrawError> {
    let plot = frame.plot_box();
    root.draw(&Rectangle::new(
        [
            (plot.left.round() as i32, plot.top.round() as i32),
            (plot.right.round() as i32, plot.bottom.round() as i32),
        ],
        BLACK.stroke_width(1),
    ))
    .map_err(error)?;
    root.draw(&Rectangle::new(
        [
            frame.pixel(Point::new(scene.field.min.x, scene.field.max.y)),
            frame.pixel(Point::new(scene.field.max.x, scene.field.min.y)),
        ],
        FIELD.stroke_width(2),
    ))
    .map_err(error)?;
    for obstacle in &scene.obstacles.obstacles {
        let corners: Vec<(i32, i32)> = obstacle
            .polygon
            .iter()
            .map(|&corner| frame.pixel(corner))
            .collect();
        root.draw(&Polygon::new(corners.clone(), OBSTACLE.mix(0.8).filled()))
            .map_err(error)?;
        let mut outline = corners.clone();
        outline.push(corners[0]);
        root.draw(&PathElement::new(outline, BLACK.stroke_width(1)))
            .map_err(error)?;
    }
    for target in &scene.targets {
        let radius = (target.radius * frame.scale).round() as i32;
        let center = frame.pixel(target.center);
        root.draw(&Circle::new(center, radius, TARGET.stroke_width(2)))
            .map_err(error)?;
        root.draw(&Circle::new(center, 3, TARGET.filled()))
            .map_err(error)?;
    }
    if let Some(plan) = plan {
        // The path travelled, with its detours round the obstacles.
        let points: Vec<(i32, i32)> = plan.path.iter().map(|&point| frame.pixel(point)).collect();
        root.draw(&PathElement::new(points, BLACK.stroke_width(2)))
            .map_err(error)?;
    }
    let start = frame.pixel(scene.robot.start);
    root.draw(&Rectangle::new(
        [(start.0 - 6, start.1 - 6), (start.0 + 6, start.1 + 6)],
        BLACK.filled(),
    ))
    .map_err(error)?;
    let goal = frame.pixel(scene.robot.goal);
    root.draw(&TriangleMarker::new(goal, 8, BLACK.filled()))
        .map_err(error)?;
    if let Some(plan) = plan {
        for (index, stop) in plan.stops.iter().enumerate() {
            let center = frame.pixel(stop.pose);
            root.draw(&Circle::new(center, STOP_RADIUS as i32, STOP.filled()))
                .map_err(error)?;
            root.draw(&Circle::new(
                center,
                STOP_RADIUS as i32,
                BLACK.stroke_width(1),
            ))
            .map_err(error)?;
            root.draw(&Text::new(
                (index + 1).to_string(),
                center,
                ("sans-serif", 13)
                    .into_font()
                    .color(&BLACK)
                    .pos(Pos::new(HPos::Center, VPos::Center)),
            ))
            .map_err(error)?;
        }
    }
    for (request, placed) in labels.requests.iter().zip(&labels.boxes) {
        let (left, top) = (
            (placed.left + shift).round() as i32,
            placed.top.round() as i32,
        );
        let (right, bottom) = (
            (placed.right + shift).round() as i32,
            placed.bottom.round() as i32,
        );
        root.draw(&Rectangle::new(
            [(left, top), (right, bottom)],
            WHITE.mix(0.75).filled(),
        ))
        .map_err(error)?;
        let colour = if request.text.starts_with('T') {
            TARGET
        } else {
            BLACK
        };
        root.draw(&Text::new(
            request.text.clone(),
            (left + 2, top + 2),
            ("sans-serif", LABEL_FONT)
                .into_font()
                .color(&colour)
                .pos(Pos::new(HPos::Left, VPos::Top)),
        ))
        .map_err(error)?;
    }
    Ok(())
}

/// The strip under the panels: the PTRM colour bar with delta marked, the
/// scale bar, and the legend.
fn draw_strip(
    strip: &DrawingArea<SVGBackend, Shift>,
    scene: &Scene,
    frame: &Frame,
    width: f64,
) -> Result<(), DrawError> {
    let text = |label: String, at: (i32, i32), anchor: Pos| {
        Text::new(
            label,
            at,
            ("sans-serif", 14).into_font().color(&BLACK).pos(anchor),
        )
    };
    let top_left = Pos::new(HPos::Left, VPos::Top);
    // Colour bar, 0 to 1.
    let (bar_left, bar_top, bar_width, bar_height) = (Y_AXIS_PIXELS as i32, 24, 220, 14);
    strip
        .draw(&text(
            "PTRM max_i p_i (colour)".into(),
            (bar_left, 4),
            top_left,
        ))
        .map_err(error)?;
    for step in 0..bar_width {
        let (red, green, blue) = heat_colour((f64::from(step) + 0.5) / f64::from(bar_width));
        strip
            .draw(&Rectangle::new(
                [
                    (bar_left + step, bar_top),
                    (bar_left + step + 1, bar_top + bar_height),
                ],
                RGBColor(red, green, blue).filled(),
            ))
            .map_err(error)?;
    }
    strip
        .draw(&Rectangle::new(
            [
                (bar_left, bar_top),
                (bar_left + bar_width, bar_top + bar_height),
            ],
            BLACK.stroke_width(1),
        ))
        .map_err(error)?;
    // Ticks 0, 0.5 and 1, and delta marked by a longer line; a tick too
    // close to delta gives way to it.
    let delta = scene.planning.delta;
    let ticks = [0.0, 0.5, 1.0]
        .into_iter()
        .filter(|tick: &f64| (tick - delta).abs() > 0.25)
        .map(|tick| (tick, metres(tick), false))
        .chain([(delta, format!("δ = {delta}"), true)]);
    for (tick, label, is_delta) in ticks {
        let x = bar_left + (tick * f64::from(bar_width)).round() as i32;
        strip
            .draw(&PathElement::new(
                if is_delta {
                    vec![(x, bar_top - 3), (x, bar_top + bar_height + 6)]
                } else {
                    vec![(x, bar_top + bar_height), (x, bar_top + bar_height + 4)]
                },
                BLACK.stroke_width(if is_delta { 2 } else { 1 }),
            ))
            .map_err(error)?;
        strip
            .draw(&text(
                label,
                (x, bar_top + bar_height + 8),
                Pos::new(HPos::Center, VPos::Top),
            ))
            .map_err(error)?;
    }
    // Scale bar.
    let span = frame.high.x - frame.low.x;
    let length = scale_bar_length(span);
    let pixels = (length * frame.scale).round() as i32;
    let scale_top = bar_top + bar_height + 36;
    strip
        .draw(&Rectangle::new(
            [(bar_left, scale_top), (bar_left + pixels, scale_top + 5)],
            BLACK.filled(),
        ))
        .map_err(error)?;
    strip
        .draw(&text(
            format!("{} m", metres(length)),
            (bar_left + pixels + 6, scale_top - 4),
            top_left,
        ))
        .map_err(error)?;
    // Legend.
    let columns = ((width - BARS_PIXELS - 20.0) / LEGEND_COLUMN_PIXELS)
        .floor()
        .max(1.0) as usize;
    for (index, key) in legend_keys(scene).iter().enumerate() {
        let x = BARS_PIXELS as i32 + (index % columns) as i32 * LEGEND_COLUMN_PIXELS as i32;
        let y = 8 + (index / columns) as i32 * LEGEND_ROW_PIXELS as i32;
        let middle = (x + 10, y + 8);
        match key {
            Key::Troi => strip.draw(&Circle::new(middle, 7, TARGET.stroke_width(2))),
            Key::Target => strip.draw(&Circle::new(middle, 3, TARGET.filled())),
            Key::StartGoal => strip
                .draw(&Rectangle::new(
                    [(x, y + 3), (x + 10, y + 13)],
                    BLACK.filled(),
                ))
                .and_then(|()| {
                    strip.draw(&TriangleMarker::new((x + 17, y + 9), 6, BLACK.filled()))
                }),
            Key::Path => strip.draw(&PathElement::new(
                vec![(x, y + 8), (x + 20, y + 8)],
                BLACK.stroke_width(2),
            )),
            Key::Stop => strip
                .draw(&Circle::new(middle, STOP_RADIUS as i32, STOP.filled()))
                .and_then(|()| {
                    strip.draw(&Circle::new(
                        middle,
                        STOP_RADIUS as i32,
                        BLACK.stroke_width(1),
                    ))
                })
                .and_then(|()| {
                    strip.draw(&Text::new(
                        "1",
                        middle,
                        ("sans-serif", 13)
                            .into_font()
                            .color(&BLACK)
                            .pos(Pos::new(HPos::Center, VPos::Center)),
                    ))
                }),
            Key::ChosenStop => strip.draw(&Rectangle::new(
                [(x, y), (x + 20, y + 16)],
                rgb(CHOSEN).filled(),
            )),
            Key::ChosenElsewhere => {
                strip
                    .draw(&Rectangle::new(
                        [(x, y), (x + 20, y + 16)],
                        rgb(CHOSEN_ELSEWHERE).filled(),
                    ))
                    .map_err(error)?;
                // "/" hatching, as in the region layer, clipped to the swatch.
                (-12..20).step_by(4).try_for_each(|offset: i32| {
                    let (first, last) = ((-offset).max(0), 16.min(20 - offset));
                    strip.draw(&PathElement::new(
                        vec![
                            (x + offset + first, y + 16 - first),
                            (x + offset + last, y + 16 - last),
                        ],
                        rgb(CHOSEN).stroke_width(1),
                    ))
                })
            }
            Key::Other => (0..3).try_for_each(|part| {
                strip.draw(&Rectangle::new(
                    [(x + 7 * part, y), (x + 7 * part + 7, y + 16)],
                    rgb(region_colour(part as u32 * 2 + 1)).filled(),
                ))
            }),
            Key::Field => strip.draw(&Rectangle::new(
                [(x, y + 1), (x + 20, y + 15)],
                FIELD.stroke_width(2),
            )),
            Key::Obstacle => strip
                .draw(&Rectangle::new(
                    [(x, y + 1), (x + 20, y + 15)],
                    OBSTACLE.mix(0.8).filled(),
                ))
                .and_then(|()| {
                    strip.draw(&Rectangle::new(
                        [(x, y + 1), (x + 20, y + 15)],
                        BLACK.stroke_width(1),
                    ))
                }),
        }
        .map_err(error)?;
        strip
            .draw(&text(key.text().into(), (x + 26, y + 1), top_left))
            .map_err(error)?;
    }
    Ok(())
}

/// Longest stretch of row one panel of [`field_svg`] shows, metres, for
/// rows up to [`FIELD_PANELS`] times as long; a longer row is cut into
/// [`FIELD_PANELS`] panels.
pub const FIELD_PANEL_METRES: f64 = 10.0;
/// Most panels of [`field_svg`].
pub const FIELD_PANELS: usize = 10;
/// Width of a panel's plot area of [`field_svg`], pixels.
const FIELD_PLOT_WIDTH: u32 = 1100;
/// Height of a panel of [`field_svg`] with its axes, pixels.
const FIELD_PANEL_HEIGHT: u32 = 200;
/// Left edge (pixels) of the obstacles' legend entry of [`field_svg`], on
/// the line of its note.
const FIELD_OBSTACLE_KEY_LEFT: i32 = 760;
/// Height of the title and legend above the panels of [`field_svg`].
const FIELD_HEADER_HEIGHT: u32 = 92;
/// Colour of RHTP's path and stops in [`field_svg`].
const RHTP_PATH: RGBColor = RGBColor(40, 110, 210);
/// Colour of Naive-CAPM's path and stops in [`field_svg`].
const NAIVE_PATH: RGBColor = RGBColor(150, 150, 150);

/// The part of the segment `from`-`to` with `low <= x <= high`, if any.
fn clip_to_columns(from: Point, to: Point, low: f64, high: f64) -> Option<(Point, Point)> {
    let (left, right) = if from.x <= to.x {
        (from, to)
    } else {
        (to, from)
    };
    if right.x < low || left.x > high {
        return None;
    }
    let at = |x: f64| {
        if right.x == left.x {
            Point::new(x, left.y)
        } else {
            let share = (x - left.x) / (right.x - left.x);
            Point::new(x, left.y + share * (right.y - left.y))
        }
    };
    let start = if left.x < low { at(low) } else { left };
    let end = if right.x > high { at(high) } else { right };
    Some((start, end))
}

/// The part of the polygon `corners` with `low <= x <= high` (clipped
/// against the two lines, Sutherland-Hodgman), empty if none.
fn polygon_in_columns(corners: &[Point], low: f64, high: f64) -> Vec<Point> {
    let clip = |corners: Vec<Point>, inside: &dyn Fn(Point) -> bool, edge: f64| {
        let mut kept = Vec::with_capacity(corners.len() + 2);
        for (index, &corner) in corners.iter().enumerate() {
            let previous = corners[(index + corners.len() - 1) % corners.len()];
            if inside(corner) != inside(previous) {
                let share = (edge - previous.x) / (corner.x - previous.x);
                kept.push(Point::new(
                    edge,
                    previous.y + share * (corner.y - previous.y),
                ));
            }
            if inside(corner) {
                kept.push(corner);
            }
        }
        kept
    };
    let right_of_low = clip(corners.to_vec(), &|point: Point| point.x >= low, low);
    clip(right_of_low, &|point: Point| point.x <= high, high)
}

/// A strip of a field run ([`crate::field::run_shard`] with a traced
/// sample): the row cut into panels of up to [`FIELD_PANEL_METRES`] (at
/// most [`FIELD_PANELS`] panels, longer ones for a longer row), each with
/// axes in metres; the
/// row, the weeds (TROI centres), the edges of the camera views, the
/// regenerative points, the obstacles (grey, outlined, as in
/// [`scene_svg`]), and the base path and stops of the traced sample's
/// runs of both planners (RHTP solid, Naive-CAPM grey and thin; each move
/// round the obstacles as travelled), with a title naming the sample and
/// a legend with the counts above the panels ([`OBSTACLE_KEY`] only for a
/// scene with obstacles).
///
/// # Errors
/// [`DrawError`] when the run kept no poses (no traced sample, or it did
/// not complete), or the drawing backend fails.
pub fn field_svg(scene: &Scene, field_run: &crate::field::FieldRun) -> Result<String, DrawError> {
    use crate::experiment::Planner;
    let Some(sample) = field_run.traced else {
        return Err(DrawError::new(
            "the field run kept no sample's poses (interrupted before one was complete?)",
        ));
    };
    let field = &scene.field;
    let poses_of = |planner: Planner| -> Vec<Point> {
        let mut poses: Vec<Point> = Vec::new();
        for trail in field_run
            .trails
            .iter()
            .filter(|trail| trail.planner == planner)
        {
            // A cycle starts where the last one ended.
            let skip = usize::from(poses.last() == trail.poses.first());
            poses.extend(trail.poses.iter().skip(skip));
        }
        if scene.obstacles.is_empty() {
            return poses;
        }
        // Each move as travelled: round the obstacles.
        let mut path: Vec<Point> = poses.first().copied().into_iter().collect();
        for pair in poses.windows(2) {
            path.extend(
                scene
                    .obstacles
                    .travel_path(pair[0], pair[1])
                    .into_iter()
                    .skip(1),
            );
        }
        path
    };
    let stops_of = |planner: Planner| -> Vec<Point> {
        field_run
            .trails
            .iter()
            .filter(|trail| trail.planner == planner && trail.poses.len() > 2)
            .flat_map(|trail| trail.poses[1..trail.poses.len() - 1].iter().copied())
            .collect()
    };
    let paths = [
        (
            Planner::Rhtp,
            poses_of(Planner::Rhtp),
            stops_of(Planner::Rhtp),
        ),
        (
            Planner::NaiveCapm,
            poses_of(Planner::NaiveCapm),
            stops_of(Planner::NaiveCapm),
        ),
    ];
    let all: Vec<Point> = paths
        .iter()
        .flat_map(|(_, poses, _)| poses.iter().copied())
        .chain([
            field.min,
            field.row(field.rows - 1).max,
            scene.robot.start,
            scene.robot.goal,
        ])
        .collect();
    let (x_low, x_high) = all
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(low, high), point| {
            (low.min(point.x), high.max(point.x))
        });
    let (y_low, y_high) = all
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(low, high), point| {
            (low.min(point.y), high.max(point.y))
        });
    let (y_low, y_high) = (y_low - 0.1, y_high + 0.1);
    let length = x_high - x_low;
    let panels = ((length / FIELD_PANEL_METRES).ceil() as usize).clamp(1, FIELD_PANELS);
    let panel_metres = length / panels as f64;
    let width = FIELD_PLOT_WIDTH + 90;
    let height = FIELD_HEADER_HEIGHT + panels as u32 * FIELD_PANEL_HEIGHT;
    let energy = |planner: Planner| -> f64 {
        field_run
            .runs
            .iter()
            .filter(|run| run.sample == sample && run.planner == planner)
            .map(|run| run.outcome.energy)
            .sum()
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(error)?;
        let (header, body) = root.split_vertically(FIELD_HEADER_HEIGHT);
        header
            .draw(&Text::new(
                format!(
                    "{}: sample {sample} of {} ({} weeds, {} camera views); RHTP energy {:.2}, Naive-CAPM {:.2}",
                    scene.name,
                    field_run.samples.len(),
                    scene.targets.len(),
                    field_run.cycles.len(),
                    energy(Planner::Rhtp),
                    energy(Planner::NaiveCapm)
                ),
                (12, 8),
                ("sans-serif", 17).into_font(),
            ))
            .map_err(error)?;
        let font = ("sans-serif", 14).into_font();
        let mut left = 12;
        let legend_y = 44;
        let entries: [(String, u8); 5] = [
            (format!("RHTP path and stops ({})", paths[0].2.len()), 0),
            (
                format!("Naive-CAPM path and stops ({})", paths[1].2.len()),
                1,
            ),
            (format!("weeds, TROI centres ({})", scene.targets.len()), 2),
            ("edge of a camera view".to_string(), 3),
            ("regenerative point (photo)".to_string(), 4),
        ];
        for (text, mark) in entries {
            let (x, y) = (left + 12, legend_y + 8);
            match mark {
                0 => {
                    header
                        .draw(&PathElement::new(
                            vec![(left, y), (left + 24, y)],
                            RHTP_PATH.stroke_width(2),
                        ))
                        .map_err(error)?;
                    header
                        .draw(&Circle::new((x, y), 5, STOP.filled()))
                        .map_err(error)?;
                }
                1 => {
                    header
                        .draw(&PathElement::new(
                            vec![(left, y), (left + 24, y)],
                            NAIVE_PATH.stroke_width(1),
                        ))
                        .map_err(error)?;
                    header
                        .draw(&Circle::new((x, y), 3, NAIVE_PATH.filled()))
                        .map_err(error)?;
                }
                2 => header
                    .draw(&Circle::new((x, y), 3, TARGET.filled()))
                    .map_err(error)?,
                3 => header
                    .draw(&PathElement::new(
                        vec![(x, y - 8), (x, y + 8)],
                        BLACK.mix(0.4).stroke_width(1),
                    ))
                    .map_err(error)?,
                _ => header
                    .draw(&TriangleMarker::new((x, y), 6, BLACK.filled()))
                    .map_err(error)?,
            }
            header
                .draw(&Text::new(
                    text.clone(),
                    (left + 32, legend_y),
                    font.clone(),
                ))
                .map_err(error)?;
            left += 40 + (text.len() as i32) * 7;
        }
        header
            .draw(&Text::new(
                "stops: base poses where the robot observes and flames; a view's weeds are planned in its cycle",
                (12, legend_y + 24),
                ("sans-serif", 13).into_font(),
            ))
            .map_err(error)?;
        if !scene.obstacles.is_empty() {
            let (x, y) = (FIELD_OBSTACLE_KEY_LEFT, legend_y + 24);
            header
                .draw(&Rectangle::new(
                    [(x, y + 1), (x + 24, y + 13)],
                    OBSTACLE.mix(0.8).filled(),
                ))
                .map_err(error)?;
            header
                .draw(&Rectangle::new(
                    [(x, y + 1), (x + 24, y + 13)],
                    BLACK.stroke_width(1),
                ))
                .map_err(error)?;
            header
                .draw(&Text::new(OBSTACLE_KEY, (x + 32, y), font.clone()))
                .map_err(error)?;
        }
        for (index, area) in body.split_evenly((panels, 1)).iter().enumerate() {
            let low = x_low + index as f64 * panel_metres;
            let high = low + panel_metres;
            let mut chart = ChartBuilder::on(area)
                .margin_top(6)
                .margin_right(20)
                .x_label_area_size(40)
                .y_label_area_size(62)
                .build_cartesian_2d(low..high, y_low..y_high)
                .map_err(error)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("x along the row (m)")
                .y_desc("y (m)")
                .x_labels(12)
                .y_labels(4)
                .x_label_formatter(&|value| metres(*value))
                .y_label_formatter(&|value| metres(*value))
                .label_style(("sans-serif", 13))
                .axis_desc_style(("sans-serif", 14))
                .draw()
                .map_err(error)?;
            let inside = |point: &Point| point.x >= low && point.x <= high;
            chart
                .draw_series((0..field.rows).map(|row| {
                    let row = field.row(row);
                    Rectangle::new(
                        [
                            (row.min.x.max(low), row.min.y),
                            (row.max.x.min(high), row.max.y),
                        ],
                        RGBColor(225, 240, 215).filled(),
                    )
                }))
                .map_err(error)?;
            for obstacle in &scene.obstacles.obstacles {
                let corners = polygon_in_columns(&obstacle.polygon, low, high);
                if corners.len() < 3 {
                    continue;
                }
                let coordinates: Vec<(f64, f64)> =
                    corners.iter().map(|corner| (corner.x, corner.y)).collect();
                let mut outline = coordinates.clone();
                outline.push(coordinates[0]);
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        coordinates,
                        OBSTACLE.mix(0.8).filled(),
                    )))
                    .map_err(error)?;
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        outline,
                        BLACK.stroke_width(1),
                    )))
                    .map_err(error)?;
            }
            for cycle in &field_run.cycles {
                let edge = cycle.view_min.x;
                if (low..=high).contains(&edge) {
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            if field.rows == 1 {
                                vec![(edge, y_low), (edge, y_high)]
                            } else {
                                vec![(edge, cycle.view_min.y), (edge, cycle.view_max.y)]
                            },
                            BLACK.mix(0.4).stroke_width(1),
                        )))
                        .map_err(error)?;
                }
            }
            chart
                .draw_series(
                    scene
                        .targets
                        .iter()
                        .map(|target| target.center)
                        .filter(inside)
                        .map(|center| Circle::new((center.x, center.y), 3, TARGET.filled())),
                )
                .map_err(error)?;
            for (planner, poses, stops) in paths.iter().rev() {
                let (colour, stroke, radius) = match planner {
                    Planner::Rhtp => (RHTP_PATH, 2, 5),
                    Planner::NaiveCapm => (NAIVE_PATH, 1, 3),
                };
                let segments = poses
                    .windows(2)
                    .filter_map(|pair| clip_to_columns(pair[0], pair[1], low, high));
                chart
                    .draw_series(segments.map(|(from, to)| {
                        PathElement::new(
                            vec![(from.x, from.y), (to.x, to.y)],
                            colour.stroke_width(stroke),
                        )
                    }))
                    .map_err(error)?;
                let fill = if *planner == Planner::Rhtp {
                    STOP
                } else {
                    colour
                };
                chart
                    .draw_series(
                        stops
                            .iter()
                            .filter(|point| inside(point))
                            .map(|stop| Circle::new((stop.x, stop.y), radius, fill.filled())),
                    )
                    .map_err(error)?;
            }
            chart
                .draw_series(
                    field_run
                        .cycles
                        .iter()
                        .map(|cycle| cycle.start)
                        .filter(inside)
                        .map(|point| TriangleMarker::new((point.x, point.y), 6, BLACK.filled())),
                )
                .map_err(error)?;
        }
        root.present().map_err(error)?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deadline::Deadline;

    /// One weed at the field's centre, under a square obstacle when
    /// `obstacle` (the base reaches it from around the square).
    fn weed_scene(obstacle: bool) -> Scene {
        let mut text = String::from(
            "name = \"covered\"\n[field]\nmin = [0.0, 0.0]\nmax = [1.0, 1.0]\n\
             [robot]\nstart = [-0.5, 0.5]\ngoal = [1.5, 0.5]\n\
             [planning]\nresolution = 0.02\n\
             [[targets]]\ncenter = [0.5, 0.5]\nradius = 0.2\n",
        );
        if obstacle {
            text.push_str(
                "[[obstacles]]\npolygon = [[0.41, 0.43], [0.63, 0.43], [0.63, 0.57], [0.41, 0.57]]\n",
            );
        }
        Scene::from_toml(&text, std::path::Path::new("covered.rhtp")).unwrap()
    }

    #[test]
    fn the_ptrm_layer_is_white_inside_obstacles_and_shaded_around_them() {
        let scene = weed_scene(true);
        let map = ReachabilityMap::initial(&scene, &Deadline::none()).unwrap();
        let partition = Partition::build(&scene, &map, &Deadline::none()).unwrap();
        let grid = image_grid(&scene, &partition);
        let (heat, _) = raster_layers(&grid, &map, &partition, None);
        let (mut blocked, mut shaded) = (0, 0);
        for row in 0..grid.rows {
            for column in 0..grid.columns {
                let point = grid.center(column, row);
                let pixel = &heat[3 * (row * grid.columns + column)..][..3];
                let in_troi = point.distance(Point::new(0.5, 0.5)) < 0.2;
                if !scene.obstacles.is_free(point) {
                    assert_eq!(pixel, [255, 255, 255], "shaded at {point:?}");
                    blocked += usize::from(in_troi);
                } else if in_troi && pixel != [255, 255, 255] {
                    shaded += 1;
                }
            }
        }
        // The obstacle covers the most probable part of the TROI, and the
        // free rest of it is shaded.
        assert!(blocked > 50 && shaded > 100, "{blocked} {shaded}");
    }

    #[test]
    fn the_legend_names_the_obstacles_only_in_a_scene_with_some() {
        for obstacle in [true, false] {
            let scene = weed_scene(obstacle);
            let map = ReachabilityMap::initial(&scene, &Deadline::none()).unwrap();
            let partition = Partition::build(&scene, &map, &Deadline::none()).unwrap();
            let svg = scene_svg(&scene, &map, &partition, None).unwrap();
            assert_eq!(svg.contains(OBSTACLE_KEY), obstacle);
        }
    }

    #[test]
    fn a_polygon_is_clipped_to_the_columns_of_a_panel() {
        let area = |corners: &[Point]| {
            (0..corners.len())
                .map(|index| {
                    let (from, to) = (corners[index], corners[(index + 1) % corners.len()]);
                    from.x * to.y - to.x * from.y
                })
                .sum::<f64>()
                .abs()
                / 2.0
        };
        let square = [
            Point::new(0.0, 0.0),
            Point::new(2.0, 0.0),
            Point::new(2.0, 1.0),
            Point::new(0.0, 1.0),
        ];
        let middle = polygon_in_columns(&square, 0.5, 1.25);
        assert!((area(&middle) - 0.75).abs() < 1e-12, "{middle:?}");
        assert!(middle.iter().all(|corner| (0.5..=1.25).contains(&corner.x)));
        assert_eq!(polygon_in_columns(&square, -1.0, 3.0), square.to_vec());
        assert!(polygon_in_columns(&square, 2.5, 3.0).is_empty());
        // A triangle cut by one line keeps its tip's side.
        let triangle = [
            Point::new(0.0, 0.0),
            Point::new(2.0, 0.0),
            Point::new(1.0, 2.0),
        ];
        let left = polygon_in_columns(&triangle, -1.0, 1.0);
        assert!((area(&left) - 1.0).abs() < 1e-12, "{left:?}");
    }

    #[test]
    fn base64_matches_the_rfc_4648_vectors() {
        let vectors = [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ];
        for (plain, encoded) in vectors {
            assert_eq!(base64(plain.as_bytes()), encoded, "{plain:?}");
        }
        assert_eq!(base64(&[0xff, 0xfe, 0xfd]), "//79");
    }

    #[test]
    fn heat_colours_run_from_white_to_dark_red() {
        assert_eq!(heat_colour(0.0), (255, 255, 255));
        assert_eq!(heat_colour(1.0), (110, 0, 30));
        assert_eq!(heat_colour(0.5), (253, 150, 70));
        assert_eq!(heat_colour(f64::NAN), heat_colour(0.0));
        assert_eq!(heat_colour(2.0), heat_colour(1.0));
        // Darker (smaller channel sum) as the probability grows.
        let darkness = |value: f64| {
            let (red, green, blue) = heat_colour(value);
            u32::from(red) + u32::from(green) + u32::from(blue)
        };
        for step in 0..20 {
            let value = f64::from(step) / 20.0;
            assert!(darkness(value + 0.05) < darkness(value), "{value}");
        }
    }

    #[test]
    fn labels_avoid_markers_and_each_other() {
        // Three labels on one crowded spot, with a marker just right of it.
        let requests: Vec<LabelRequest> = ["T0", "T1", "start"]
            .iter()
            .map(|text| LabelRequest {
                text: text.to_string(),
                anchor: (100.0, 100.0),
                clearance: 3.0,
            })
            .collect();
        let markers = vec![
            PixelBox::around(100.0, 100.0, 3.0),
            PixelBox::around(112.0, 100.0, 8.0),
        ];
        let bounds = PixelBox {
            left: 0.0,
            top: 0.0,
            right: 300.0,
            bottom: 300.0,
        };
        let boxes = place_labels(&requests, &markers, bounds);
        assert_eq!(boxes.len(), 3);
        for (index, placed) in boxes.iter().enumerate() {
            assert!(bounds.contains(placed));
            for marker in &markers {
                assert!(!placed.overlaps(marker), "{index}: {placed:?} {marker:?}");
            }
            for other in &boxes[..index] {
                assert!(!placed.overlaps(other), "{index}: {placed:?} {other:?}");
            }
        }
    }

    #[test]
    fn scale_bars_are_round_lengths() {
        assert_eq!(scale_bar_length(2.7), 0.5);
        assert_eq!(scale_bar_length(1.0), 0.2);
        assert_eq!(scale_bar_length(12.0), 2.0);
        assert_eq!(scale_bar_length(0.3), 0.05);
        assert_eq!(stops_phrase(1), "1 stop");
        assert_eq!(stops_phrase(0), "0 stops");
        assert_eq!(metres(0.5), "0.5");
        assert_eq!(metres(-0.0), "0");
        assert_eq!(metres(2.0), "2");
    }
}
