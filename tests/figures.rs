//! The figures, read and rendered by a real SVG renderer (resvg): the plan
//! figures of the shipped scenes (`rhtp plan --svg`) are small, well formed,
//! with their axes, legend and labels, and show the embedded heat map and
//! region layer; the experiment figure shows its failed runs. The
//! renderings are left in Cargo's test scratch folder
//! (`target/tmp/plan-figures/`) to look at.

use std::path::{Path, PathBuf};
use std::process::Command;

use resvg::{tiny_skia, usvg};

/// The legend's obstacle key (`rhtp::draw::OBSTACLE_KEY`).
const OBSTACLE_KEY: &str = rhtp::draw::OBSTACLE_KEY;
/// How an obstacle's polygon starts in an SVG of `rhtp::draw`: its grey
/// (150, 150, 150) at opacity 0.8, then its corners.
const OBSTACLE_POLYGON: &str = "<polygon opacity=\"0.8\" fill=\"#969696\" points=\"";

/// The figure budget of issue 16.
const MAX_SVG_BYTES: usize = 300 * 1024;

fn shipped_scenes() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("instances");
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(&root)
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .filter(|path| {
            path.extension()
                .is_some_and(|extension| extension == "rhtp")
        })
        .collect();
    scenes.extend((1..=6).map(|index| root.join(format!("experiments/density-7-{index:02}.rhtp"))));
    scenes.sort();
    scenes
}

fn output_folder() -> PathBuf {
    let folder = Path::new(env!("CARGO_TARGET_TMPDIR")).join("plan-figures");
    std::fs::create_dir_all(&folder).unwrap();
    folder
}

/// Runs `rhtp` with the arguments `arguments` adds; fails unless it
/// succeeds.
fn rhtp(arguments: impl FnOnce(&mut Command)) -> std::process::Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_rhtp"));
    arguments(&mut command);
    let output = command.output().unwrap();
    assert!(
        output.status.success(),
        "{command:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

/// Plans `scene` with `--svg` and `--json`; returns the SVG and the plan.
fn plan_figure(scene: &Path) -> (String, serde_json::Value) {
    let stem = scene.file_stem().unwrap().to_string_lossy().to_string();
    let svg_path = output_folder().join(format!("{stem}.svg"));
    let output = rhtp(|command| {
        command
            .arg("plan")
            .arg(scene)
            .arg("--json")
            .arg("--svg")
            .arg(&svg_path);
    });
    let plan = serde_json::from_slice(&output.stdout).unwrap();
    (std::fs::read_to_string(&svg_path).unwrap(), plan)
}

/// Every text of the tree, in document order; each must have glyphs.
fn texts(group: &usvg::Group, into: &mut Vec<String>) {
    for node in group.children() {
        match node {
            usvg::Node::Group(group) => texts(group, into),
            usvg::Node::Text(text) => {
                let words: Vec<String> = text
                    .chunks()
                    .iter()
                    .map(|chunk| chunk.text().to_string())
                    .collect();
                assert!(
                    !text.flattened().children().is_empty(),
                    "text without glyph outlines: {words:?}"
                );
                into.extend(words);
            }
            _ => {}
        }
    }
}

fn images(group: &usvg::Group) -> usize {
    group
        .children()
        .iter()
        .map(|node| match node {
            usvg::Node::Group(group) => images(group),
            usvg::Node::Image(_) => 1,
            _ => 0,
        })
        .sum()
}

/// usvg options with the system fonts.
fn render_options() -> usvg::Options<'static> {
    let options = rhtp::draw::render_options();
    assert!(
        options.fontdb.faces().any(|face| face
            .families
            .iter()
            .any(|(family, _)| family.contains("Sans"))),
        "no sans-serif system font for resvg to draw the labels with"
    );
    options
}

/// Renders `tree` and saves it as `name.png` in the output folder.
fn render(tree: &usvg::Tree, name: &str) -> tiny_skia::Pixmap {
    let size = tree.size().to_int_size();
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height()).unwrap();
    resvg::render(tree, tiny_skia::Transform::default(), &mut pixmap.as_mut());
    pixmap
        .save_png(output_folder().join(format!("{name}.png")))
        .unwrap();
    pixmap
}

#[test]
fn plan_figures_of_the_shipped_scenes_are_small_complete_and_render() {
    let options = render_options();
    let scenes = shipped_scenes();
    assert!(scenes.len() >= 10, "{scenes:?}");
    for scene in &scenes {
        let name = scene.file_stem().unwrap().to_string_lossy().to_string();
        let (svg, plan) = plan_figure(scene);
        assert!(
            svg.len() <= MAX_SVG_BYTES,
            "{name}: {} bytes, more than {MAX_SVG_BYTES}",
            svg.len()
        );
        // Well-formed XML and valid SVG (usvg parses with roxmltree).
        let tree = usvg::Tree::from_str(&svg, &options)
            .unwrap_or_else(|error| panic!("{name}: not a valid SVG: {error}"));
        assert_eq!(images(tree.root()), 2, "{name}: the two raster layers");
        let mut found = Vec::new();
        texts(tree.root(), &mut found);
        let targets = plan["success"].as_array().unwrap().len();
        let stops = plan["stops"].as_array().unwrap().len();
        let mut expected: Vec<String> = [
            "x (m)",
            "y (m)",
            "start",
            "goal",
            "PTRM max_i p_i (colour)",
            "δ = 0.7",
            "TROI (radius r_i)",
            "target T_i (TROI centre)",
            "stop: base pose, in visiting order",
            "path through the poses",
            "chosen region, piece with the stop",
            "chosen region, piece without a stop",
            "region not chosen",
            "field W^g",
        ]
        .iter()
        .map(|text| text.to_string())
        .collect();
        let obstacles = std::fs::read_to_string(scene)
            .unwrap()
            .contains("[[obstacles]]");
        if obstacles {
            expected.push(rhtp::draw::OBSTACLE_KEY.to_string());
        } else {
            assert!(
                !found.iter().any(|text| text == rhtp::draw::OBSTACLE_KEY),
                "{name}: an obstacle entry without obstacles"
            );
        }
        expected.extend((0..targets).map(|target| format!("T{target}")));
        expected.extend((1..=stops).map(|stop| stop.to_string()));
        for text in &expected {
            assert!(
                found.contains(text),
                "{name}: no text {text:?} among {found:?}"
            );
        }
        assert!(
            found
                .iter()
                .any(|text| text.ends_with(" m") && text.len() < 8),
            "{name}: no scale bar among {found:?}"
        );
        let title = if stops == 1 {
            "1 stop".to_string()
        } else {
            format!("{stops} stops")
        };
        assert!(
            found
                .iter()
                .any(|text| text.ends_with(&format!("plan: {title}"))),
            "{name}: {found:?}"
        );

        let pixmap = render(&tree, &name);
        let size = tree.size().to_int_size();
        let pixels = pixmap.pixels();
        let all = pixels.len();
        let count = |test: &dyn Fn(usize, u8, u8, u8) -> bool| {
            pixels
                .iter()
                .enumerate()
                .filter(|(index, pixel)| test(*index, pixel.red(), pixel.green(), pixel.blue()))
                .count()
        };
        let white = count(&|_, red, green, blue| red > 250 && green > 250 && blue > 250);
        assert!(
            white < all * 9 / 10,
            "{name}: {white} of {all} pixels white"
        );
        // The heat map's reds are on the page, and the region layer's pale
        // colours fill much of the right panel: the embedded images were
        // decoded and drawn.
        let heat = count(&|_, red, green, blue| red > 150 && green < 80 && blue < 80);
        assert!(heat > 2_000, "{name}: {heat} heat-map pixels");
        let width = size.width() as usize;
        let pale = count(&|index, red, green, blue| {
            let (high, low) = (red.max(green).max(blue), red.min(green).min(blue));
            index % width > width / 2 && high - low > 12 && low > 150
        });
        assert!(
            pale > all / 20,
            "{name}: {pale} of {all} pixels of region colour"
        );
    }
}

#[test]
fn labels_of_the_shipped_scenes_meet_no_marker_and_no_other_label() {
    use rhtp::deadline::Deadline;
    use rhtp::plan::{build_instance, plan_built, Request};
    for path in shipped_scenes() {
        let scene = rhtp::Scene::from_file(&path).unwrap();
        let deadline = Deadline::none();
        let map = rhtp::ptrm::ReachabilityMap::initial(&scene, &deadline).unwrap();
        let request = Request::initial(&scene, &map);
        let built = build_instance(&request, &deadline).unwrap();
        let settings = covertour::Settings::default();
        let plan = plan_built(&request, &built, &settings, &deadline, 0.0).unwrap();
        let labels = rhtp::draw::label_layout(&scene, &built.partition, Some(&plan));
        assert_eq!(labels.boxes.len(), scene.targets.len() + 2);
        for (index, (request, placed)) in labels.requests.iter().zip(&labels.boxes).enumerate() {
            for marker in &labels.markers {
                assert!(
                    !placed.overlaps(marker),
                    "{}: label {:?} at {placed:?} covers the marker {marker:?}",
                    scene.name,
                    request.text
                );
            }
            for (other, other_box) in labels.requests.iter().zip(&labels.boxes).take(index) {
                assert!(
                    !placed.overlaps(other_box),
                    "{}: labels {:?} and {:?} collide",
                    scene.name,
                    request.text,
                    other.text
                );
            }
        }
    }
}

/// Under the `paper` partition RHTP cannot plan 17 of the 50 scenes: the
/// figure counts those runs and marks the points, instead of leaving them
/// out.
#[test]
fn the_experiment_figure_shows_failed_runs() {
    let out = output_folder().join("experiment-paper");
    let clock = std::time::Instant::now();
    let output = rhtp(|command| {
        command
            .args(["experiment", "density", "--samples", "2"])
            .args([
                "--partition",
                "paper",
                "--coverage-model",
                "region-average",
                "--out",
            ])
            .arg(&out);
    });
    // Progress on a pipe: plain lines at each tenth (or every 5 s), not one
    // per run.
    let seconds = clock.elapsed().as_secs();
    let stderr = String::from_utf8_lossy(&output.stderr);
    let lines: Vec<&str> = stderr.lines().collect();
    assert!(lines.len() as u64 <= 11 + seconds / 5 + 1, "{stderr}");
    assert!(
        lines[lines.len() - 1].starts_with("progress: 100/100 runs (100%), "),
        "{stderr}"
    );
    let svg = std::fs::read_to_string(out.join("density.svg")).unwrap();
    let tree = usvg::Tree::from_str(&svg, &render_options()).unwrap();
    let mut found = Vec::new();
    texts(tree.root(), &mut found);
    for text in [
        "RHTP: 34 of 100 runs failed",
        "Naive-CAPM: 0 of 100 runs failed",
        "failed runs (%)",
        "mean of the finished runs only (some failed)",
        "every run failed: no mean (on the x axis)",
        // Density 1: all 5 scenes fail; density 5: 1 of 15.
        "10/10",
        "2/30",
    ] {
        assert!(
            found.iter().any(|found| found == text),
            "no {text:?} in {found:?}"
        );
    }
    let pixmap = render(&tree, "experiment-paper");
    let white = pixmap
        .pixels()
        .iter()
        .filter(|pixel| pixel.red() > 250 && pixel.green() > 250 && pixel.blue() > 250)
        .count();
    assert!(white < pixmap.pixels().len() * 97 / 100);
}

/// Every text of an SVG file rendered with the system fonts, and the
/// rendering saved as `name.png`; fails on a blank image.
fn rendered_texts(svg_path: &Path, name: &str) -> Vec<String> {
    let svg = std::fs::read_to_string(svg_path).unwrap();
    let tree = usvg::Tree::from_str(&svg, &render_options()).unwrap();
    let mut found = Vec::new();
    texts(tree.root(), &mut found);
    let pixmap = render(&tree, name);
    let white = pixmap
        .pixels()
        .iter()
        .filter(|pixel| pixel.red() > 250 && pixel.green() > 250 && pixel.blue() > 250)
        .count();
    assert!(white < pixmap.pixels().len() * 99 / 100, "{name} is blank");
    found
}

/// `rhtp field --svg`: the strip of a 12 m row renders, with axes in
/// metres, a title naming the sample, and a legend whose stop counts are
/// the run's (from the JSON summary of the one sample).
#[test]
fn the_field_strip_renders_with_the_runs_stops() {
    let folder = output_folder();
    let scene = folder.join("strip-field.rhtp");
    rhtp(|command| {
        command
            .args(["generate-field", "--length", "12", "--density", "3"])
            .args(["--seed", "2", "-o"])
            .arg(&scene);
    });
    let svg_path = folder.join("field-strip.svg");
    let output = rhtp(|command| {
        command
            .arg("field")
            .arg(&scene)
            .args(["--samples", "1", "--json", "--svg"])
            .arg(&svg_path);
    });
    let summary: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let stops = |planner: &str| summary[planner]["total"]["stops"]["mean"].as_f64().unwrap();
    let found = rendered_texts(&svg_path, "field-strip");
    let expected = [
        format!("RHTP path and stops ({})", stops("rhtp")),
        format!("Naive-CAPM path and stops ({})", stops("naive")),
        format!("weeds, TROI centres ({})", summary["targets"]),
        "edge of a camera view".to_string(),
        "regenerative point (photo)".to_string(),
        "x along the row (m)".to_string(),
        "y (m)".to_string(),
    ];
    for text in &expected {
        assert!(found.contains(text), "no {text:?} in {found:?}");
    }
    assert!(
        found
            .iter()
            .any(|text| text.starts_with("field-thomas-12x1-d3-seed2: sample 0 of 1 (")),
        "{found:?}"
    );
    // No obstacles, no obstacle key.
    assert!(!found.iter().any(|text| text == OBSTACLE_KEY), "{found:?}");
    // 12 m of row and the ends: two panels of about 6.5 m.
    assert_eq!(
        found
            .iter()
            .filter(|text| *text == "x along the row (m)")
            .count(),
        2
    );
}

/// `rhtp experiment view`: the figure renders with its panels and legend,
/// and its counts of failed runs and runs at a limit are those of
/// summary.csv (a time limit this short stops some plans).
#[test]
fn the_view_figure_counts_runs_at_a_limit() {
    let out = output_folder().join("experiment-view");
    rhtp(|command| {
        command
            .args([
                "experiment",
                "view",
                "--views",
                "0.65,2",
                "--densities",
                "2,6",
            ])
            .args([
                "--length",
                "4",
                "--samples",
                "2",
                "--time-limit",
                "0.02",
                "--out",
            ])
            .arg(&out);
    });
    let (counts, rows) = view_counts(&out);
    // 2 densities x 2 view lengths x 2 planners; 2 densities x (7 + 2
    // cycles) x 2 samples.
    assert_eq!((rows, counts.2), (8, 36));
    let found = rendered_texts(&out.join("view.svg"), "experiment-view");
    for text in [
        "energy of eq. (2) per metre of row",
        "RHTP planning seconds per metre of row",
        "RHTP runs failed or with a plan stopped by a limit",
        "camera view length (m)",
        "Naive-CAPM (energy, for reference)",
    ] {
        assert!(
            found.iter().any(|found| found == text),
            "no {text:?} in {found:?}"
        );
    }
    assert_legend_counts(&found, counts);
    assert!(
        found
            .iter()
            .any(|text| text.starts_with("6 weeds per square metre (")),
        "{found:?}"
    );
    assert!(
        counts.0 + counts.1 > 0,
        "the 0.02 s limit stopped no plan: {counts:?}"
    );
}

/// The committed figure of `papers/view-length.md` renders, and its counts
/// of failed runs and runs at a limit are those of the committed
/// `summary.csv` beside it.
#[test]
fn the_committed_view_figure_renders_with_its_summary() {
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("papers/results/view");
    let (counts, rows) = view_counts(&folder);
    // 7 densities x 6 view lengths x 2 planners.
    assert_eq!(rows, 84);
    let found = rendered_texts(&folder.join("view.svg"), "view-length-paper");
    assert_legend_counts(&found, counts);
}

/// RHTP's failed runs, runs at a limit and all runs over the rows of the
/// view study's `summary.csv` in `folder`, and the number of rows.
fn view_counts(folder: &Path) -> ((usize, usize, usize), usize) {
    let summary = std::fs::read_to_string(folder.join("summary.csv")).unwrap();
    let mut reader = csv::Reader::from_reader(summary.as_bytes());
    let header = reader.headers().unwrap().clone();
    let column = |name: &str| header.iter().position(|field| field == name).unwrap();
    let (mut counts, mut rows) = ((0, 0, 0), 0);
    for record in reader.records() {
        let record = record.unwrap();
        rows += 1;
        if &record[column("planner")] == "rhtp" {
            let number = |name: &str| record[column(name)].parse::<usize>().unwrap();
            counts.0 += number("failed");
            counts.1 += number("limited_runs");
            counts.2 += number("runs") + number("failed");
        }
    }
    (counts, rows)
}

/// The view figure's legend states `counts` (failed, at a limit, all).
fn assert_legend_counts(found: &[String], counts: (usize, usize, usize)) {
    let (failed, limited, all) = counts;
    for text in [
        format!("RHTP: {failed} of {all} runs failed (no plan within the limits, infeasible"),
        format!("{limited} finished with a plan stopped by the time limit (kept: best"),
    ] {
        assert!(found.contains(&text), "no {text:?} in {found:?}");
    }
}

/// `rhtp field --svg` on a row with obstacles draws them as the plan
/// figure does (grey, outlined, with the legend's obstacle key), and each
/// move round them as travelled.
#[test]
fn the_field_strip_draws_the_obstacles() {
    let folder = output_folder();
    let scene = folder.join("obstacle-field.rhtp");
    rhtp(|command| {
        command
            .args(["generate-field", "--length", "4", "--density", "3"])
            .args(["--obstacles", "3", "--obstacle-size", "0.12"])
            .args(["--seed", "5", "-o"])
            .arg(&scene);
    });
    let scene_text = std::fs::read_to_string(&scene).unwrap();
    let obstacles = scene_text.matches("[[obstacles]]").count();
    assert_eq!(obstacles, 3, "{scene_text}");
    let svg_path = folder.join("field-obstacles.svg");
    rhtp(|command| {
        command
            .arg("field")
            .arg(&scene)
            .args(["--samples", "1", "--json", "--svg"])
            .arg(&svg_path);
    });
    let found = rendered_texts(&svg_path, "field-obstacles");
    assert!(found.iter().any(|text| text == OBSTACLE_KEY), "{found:?}");
    // The obstacles' polygons, filled with their grey (plotters writes
    // the colour as hex; Naive-CAPM's stops and path share the colour but
    // are circles and polylines): one per obstacle in the one panel of a
    // 4 m row.
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    let polygons: Vec<Vec<(f64, f64)>> = svg
        .split(OBSTACLE_POLYGON)
        .skip(1)
        .map(|rest| {
            rest[..rest.find('"').unwrap()]
                .split_whitespace()
                .map(|pair| {
                    let (x, y) = pair.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect()
        })
        .collect();
    assert_eq!(polygons.len(), obstacles, "{polygons:?}");
    // And they show: the rendering is that grey, at 0.8 over the row's
    // light green, at the centre of each.
    let tree = usvg::Tree::from_str(&svg, &render_options()).unwrap();
    let pixmap = render(&tree, "field-obstacles-pixels");
    for polygon in &polygons {
        let count = polygon.len() as f64;
        let x = polygon.iter().map(|point| point.0).sum::<f64>() / count;
        let y = polygon.iter().map(|point| point.1).sum::<f64>() / count;
        let pixel = pixmap.pixel(x as u32, y as u32).unwrap();
        let shade = [pixel.red(), pixel.green(), pixel.blue()];
        assert!(
            shade.iter().all(|&value| (160..=172).contains(&value)),
            "{shade:?} at the centre ({x}, {y}) of {polygon:?}"
        );
    }
}
