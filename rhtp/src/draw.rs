//! Plain SVG drawings of a scene, in the spirit of the paper's Fig. 2-3:
//! the left panel shows the TROIs over the PTRM (`max_i p_i` as a heat map),
//! the right panel the partition regions, the chosen ones highlighted, and
//! the plan's poses and path. No browser or font library is needed.

use std::fmt::Write;

use crate::geometry::Point;
use crate::partition::{Partition, NO_REGION};
use crate::plan::Plan;
use crate::ptrm::ReachabilityMap;
use crate::scene::Scene;

/// Width of one panel, pixels.
pub const PANEL_PIXELS: f64 = 480.0;
/// Tiles per axis of the heat map and of the region layer (the raster is
/// sampled at tile centres).
pub const TILES: usize = 160;

struct Frame {
    low: Point,
    scale: f64,
    height: f64,
    offset: f64,
}

impl Frame {
    fn x(&self, x: f64) -> f64 {
        self.offset + (x - self.low.x) * self.scale
    }
    fn y(&self, y: f64) -> f64 {
        self.height - (y - self.low.y) * self.scale
    }
}

fn heat_colour(value: f64) -> String {
    // White (0) to dark red (1).
    let value = value.clamp(0.0, 1.0);
    let red = 255.0 - 80.0 * value;
    let green = 255.0 * (1.0 - value);
    let blue = 255.0 * (1.0 - value).powi(2);
    format!("rgb({:.0},{:.0},{:.0})", red, green, blue)
}

/// A pastel colour per region (golden-angle hues, as `rgb()` so that every
/// SVG renderer reads it).
fn region_colour(region: u32) -> String {
    let hue = (region as f64 * 137.508) % 360.0 / 60.0;
    let (saturation, lightness) = (0.55, 0.75);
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
    format!(
        "rgb({:.0},{:.0},{:.0})",
        255.0 * (red + offset),
        255.0 * (green + offset),
        255.0 * (blue + offset)
    )
}

/// Draws a scene, its map and partition, and optionally a plan.
pub fn scene_svg(
    scene: &Scene,
    map: &ReachabilityMap,
    partition: &Partition,
    plan: Option<&Plan>,
) -> String {
    let raster = &partition.raster;
    let mut low = raster.center(0, 0);
    let mut high = raster.center(
        raster.rows.saturating_sub(1),
        raster.columns.saturating_sub(1),
    );
    for point in [scene.robot.start, scene.robot.goal] {
        low = Point::new(low.x.min(point.x), low.y.min(point.y));
        high = Point::new(high.x.max(point.x), high.y.max(point.y));
    }
    let margin = 0.05 * (high.x - low.x).max(high.y - low.y).max(0.1);
    low = Point::new(low.x - margin, low.y - margin);
    high = Point::new(high.x + margin, high.y + margin);
    let scale = PANEL_PIXELS / (high.x - low.x).max(high.y - low.y);
    let height = (high.y - low.y) * scale;
    let width = (high.x - low.x) * scale;
    let mut svg = String::new();
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{:.0}" height="{:.0}" viewBox="0 0 {:.1} {:.1}" font-family="sans-serif" font-size="12">"#,
        2.0 * width + 20.0,
        height + 24.0,
        2.0 * width + 20.0,
        height + 24.0
    );
    let _ = writeln!(svg, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let tile = ((high.x - low.x).max(high.y - low.y) / TILES as f64).max(raster.resolution);
    let tile_columns = ((high.x - low.x) / tile).ceil() as usize;
    let tile_rows = ((high.y - low.y) / tile).ceil() as usize;
    let chosen: Vec<usize> = plan
        .map(|plan| plan.stops.iter().map(|stop| stop.region).collect())
        .unwrap_or_default();
    for (panel, offset) in [(0, 0.0), (1, width + 20.0)] {
        let frame = Frame {
            low,
            scale,
            height,
            offset,
        };
        let _ = writeln!(
            svg,
            r#"<text x="{:.1}" y="{:.1}">{}</text>"#,
            offset + 4.0,
            height + 18.0,
            if panel == 0 {
                format!("{}: PTRM max_i p_i", scene.name)
            } else {
                format!(
                    "partition ({}, {} regions), plan",
                    partition.refinement.name(),
                    partition.region_count()
                )
            }
        );
        for row in 0..tile_rows {
            // Run-length encode equal tiles of one row into one rectangle.
            let mut run: Option<(usize, String)> = None;
            let y = low.y + (row as f64 + 0.5) * tile;
            let flush = |svg: &mut String, start: usize, end: usize, colour: &str| {
                let _ = writeln!(
                    svg,
                    r#"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="{}"/>"#,
                    frame.x(low.x + start as f64 * tile),
                    frame.y(low.y + (row + 1) as f64 * tile),
                    (end - start) as f64 * tile * scale + 0.3,
                    tile * scale + 0.3,
                    colour
                );
            };
            for column in 0..=tile_columns {
                let colour = (column < tile_columns).then(|| {
                    let point = Point::new(low.x + (column as f64 + 0.5) * tile, y);
                    if panel == 0 {
                        let value = (0..map.targets().len())
                            .map(|target| map.probability(target, point))
                            .fold(0.0, f64::max);
                        (value > 0.0).then(|| heat_colour(value))
                    } else {
                        raster
                            .cell_at(point)
                            .map(|cell| partition.labels[cell])
                            .filter(|&label| label != NO_REGION)
                            .map(|label| {
                                if chosen.contains(&(label as usize)) {
                                    "rgb(40,120,220)".to_string()
                                } else {
                                    region_colour(label)
                                }
                            })
                    }
                });
                let colour = colour.flatten();
                match (&run, colour) {
                    (Some((_, current)), Some(next)) if *current == next => {}
                    (_, next) => {
                        if let Some((start, current)) = run.take() {
                            flush(&mut svg, start, column, &current);
                        }
                        run = next.map(|next| (column, next));
                    }
                }
            }
        }
        for (index, target) in scene.targets.iter().enumerate() {
            let _ = writeln!(
                svg,
                r#"<circle cx="{:.1}" cy="{:.1}" r="{:.1}" fill="none" stroke="green" stroke-width="1.5"/><text x="{:.1}" y="{:.1}" fill="darkgreen">T{}</text>"#,
                frame.x(target.center.x),
                frame.y(target.center.y),
                target.radius * scale,
                frame.x(target.center.x) + 3.0,
                frame.y(target.center.y) - 3.0,
                index
            );
        }
        for (point, name) in [(scene.robot.start, "start"), (scene.robot.goal, "goal")] {
            let _ = writeln!(
                svg,
                r#"<rect x="{:.1}" y="{:.1}" width="8" height="8" fill="black"/><text x="{:.1}" y="{:.1}">{}</text>"#,
                frame.x(point.x) - 4.0,
                frame.y(point.y) - 4.0,
                frame.x(point.x) - 12.0,
                frame.y(point.y) - 8.0,
                name
            );
        }
        if let (1, Some(plan)) = (panel, plan) {
            let mut points = vec![plan.start];
            points.extend(plan.stops.iter().map(|stop| stop.pose));
            points.push(plan.goal);
            let path: Vec<String> = points
                .iter()
                .map(|point| format!("{:.1},{:.1}", frame.x(point.x), frame.y(point.y)))
                .collect();
            let _ = writeln!(
                svg,
                r#"<polyline points="{}" fill="none" stroke="black" stroke-width="2"/>"#,
                path.join(" ")
            );
            for (index, stop) in plan.stops.iter().enumerate() {
                let _ = writeln!(
                    svg,
                    r#"<circle cx="{:.1}" cy="{:.1}" r="5" fill="orange" stroke="black"/><text x="{:.1}" y="{:.1}">{}</text>"#,
                    frame.x(stop.pose.x),
                    frame.y(stop.pose.y),
                    frame.x(stop.pose.x) + 6.0,
                    frame.y(stop.pose.y) + 12.0,
                    index + 1
                );
            }
        }
    }
    svg.push_str("</svg>\n");
    svg
}
