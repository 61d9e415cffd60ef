//! Fields of several parallel rows: the `field.rows` and
//! `field.row_spacing` keys and their errors, generated fields of several
//! rows, the cycles row after row (back and forth, the headland turn in
//! the last cycle of a row) and whole runs.

mod common;
use common::{assert_names, error_of};
use std::path::Path;

use rhtp::field::{
    cycles, generate_field, generate_rows, summarise, summary_csv, FieldPattern, FieldSpec,
    RowLayout,
};
use rhtp::scene::Scene;
use rhtp::Point;

/// Three rows 4 m long and 1 m wide, 1.5 m apart (gaps of 0.5 m).
const ROWS: &str = r#"
name = "rows"
[field]
min = [0.0, 0.0]
max = [4.0, 1.0]
rows = 3
row_spacing = 1.5
[planning]
resolution = 0.02
[camera]
[[targets]]
center = [1.0, 0.5]
radius = 0.2
"#;

use common::field_spec as spec;

/// A generated field of several rows, written and read back.
fn rows_field(spec: &FieldSpec, layout: RowLayout) -> Scene {
    common::round_trip(generate_rows(spec, layout).unwrap())
}

#[test]
fn rows_are_read_and_placed_one_spacing_apart() {
    let scene = Scene::from_toml(ROWS, Path::new("rows.rhtp")).unwrap();
    assert_eq!((scene.field.rows, scene.field.row_spacing), (3, 1.5));
    let third = scene.field.row(2);
    assert_eq!(
        (third.min, third.max),
        (Point::new(0.0, 3.0), Point::new(4.0, 4.0))
    );
    for (y, row) in [
        (0.0, Some(0)),
        (1.0, Some(0)),
        (1.2, None),
        (1.5, Some(1)),
        (3.7, Some(2)),
        (4.01, None),
    ] {
        assert_eq!(scene.field.row_of(Point::new(2.0, y)), row, "y = {y}");
    }
    assert_eq!(scene.field.row_of(Point::new(4.5, 0.5)), None);
    // Rows that touch: a point on the shared edge is in the lower row.
    let touching = ROWS.replace("row_spacing = 1.5", "row_spacing = 1.0");
    let scene = Scene::from_toml(&touching, Path::new("rows.rhtp")).unwrap();
    assert_eq!(scene.field.row_of(Point::new(2.0, 1.0)), Some(0));
    assert_eq!(scene.field.row_of(Point::new(2.0, 2.0)), Some(1));
}

#[test]
fn row_errors_name_the_file_the_field_and_the_value() {
    let cases: [(&str, &str, &[&str]); 6] = [
        ("rows = 3", "rows = 0", &["field.rows = 0", "1..=10000"]),
        ("rows = 3", "rows = 10001", &["field.rows = 10001"]),
        (
            "row_spacing = 1.5\n",
            "",
            &["field.row_spacing = missing", "field.rows = 3"],
        ),
        (
            "row_spacing = 1.5",
            "row_spacing = 0.5",
            &[
                "field.row_spacing = 0.5",
                "the row's width 1",
                "must not overlap",
            ],
        ),
        (
            "row_spacing = 1.5",
            "row_spacing = inf",
            &["field.row_spacing = inf"],
        ),
        (
            "[camera]\n",
            "",
            &["field.rows = 3", "without a [camera] table"],
        ),
    ];
    for (from, to, parts) in cases {
        assert_names(&error_of(&ROWS.replace(from, to)), parts);
    }
}

/// A weed between two rows, beyond the last or past a row's end is
/// outside every row: one line naming the file, the target and its centre.
#[test]
fn weeds_outside_every_row_are_refused() {
    for center in ["[1.0, 1.25]", "[1.0, 4.5]", "[4.2, 1.7]", "[1.0, -0.1]"] {
        let text = ROWS.replace("center = [1.0, 0.5]", &format!("center = {center}"));
        assert_names(
            &error_of(&text),
            &[
                &format!("targets[0].center = {center}"),
                "one of the field's 3 rows",
                "weeds outside every row",
            ],
        );
    }
    // Inside the second and the third rows: accepted.
    for center in ["[1.0, 1.5]", "[3.9, 4.0]"] {
        let text = ROWS.replace("center = [1.0, 0.5]", &format!("center = {center}"));
        Scene::from_toml(&text, Path::new("rows.rhtp")).unwrap();
    }
}

/// The camera must also photograph the end of the field from the goal's
/// end of the rows that are run backwards.
#[test]
fn a_camera_that_misses_the_end_of_the_second_row_is_refused() {
    let text = ROWS.replace("[robot]", "").replace(
        "[planning]",
        "[robot]\nstart = [-0.5, 0.5]\ngoal = [5.5, 0.5]\n[planning]",
    );
    assert_names(
        &error_of(&text),
        &[
            "camera.offset = [1.0, 0.0]",
            "first photo of the second row",
            "x = 4",
            "spans x = 4..5",
            "outside the field",
        ],
    );
    // One row: the goal's end does not matter.
    let one = text.replace("rows = 3\nrow_spacing = 1.5\n", "");
    Scene::from_toml(&one, Path::new("rows.rhtp")).unwrap();
}

/// Rows are run back and forth: even rows along +x from the start's end,
/// odd rows along -x from the goal's end, each row's last cycle ending at
/// the next row's start (the headland turn), the last at the last row's
/// end. A target belongs to the view of its centre within its row.
#[test]
fn cycles_run_row_after_row_back_and_forth() {
    let mut text = ROWS.to_string();
    for center in ["[0.2, 1.6]", "[3.8, 1.6]", "[1.0, 2.5]", "[3.5, 3.1]"] {
        text.push_str(&format!("[[targets]]\ncenter = {center}\nradius = 0.2\n"));
    }
    let scene = Scene::from_toml(&text, Path::new("rows.rhtp")).unwrap();
    let cycles = cycles(&scene);
    assert_eq!(cycles.len(), 12);
    for (index, cycle) in cycles.iter().enumerate() {
        assert_eq!(cycle.index, index);
        assert_eq!(cycle.row, index / 4);
        assert_eq!(cycle.row_length, 1.0);
    }
    // Row 0 forwards, as a field of one row.
    assert_eq!(cycles[0].start, scene.robot.start);
    assert_eq!(cycles[1].start, Point::new(0.5, 0.5));
    assert_eq!((cycles[0].view_min.x, cycles[0].view_max.x), (0.0, 1.0));
    // The turn: row 0 ends where row 1 starts, at the goal's end.
    assert_eq!(cycles[3].goal, Point::new(4.5, 2.0));
    assert_eq!(cycles[4].start, Point::new(4.5, 2.0));
    // Row 1 backwards: views [3, 4], [2, 3), ...; regenerative points on
    // its centre line y = 2.
    assert_eq!((cycles[4].view_min.x, cycles[4].view_max.x), (3.0, 4.0));
    assert_eq!((cycles[7].view_min.x, cycles[7].view_max.x), (0.0, 1.0));
    assert_eq!((cycles[4].view_min.y, cycles[4].view_max.y), (1.5, 2.5));
    assert_eq!(cycles[5].start, Point::new(3.5, 2.0));
    assert_eq!(cycles[7].goal, Point::new(-0.5, 3.5));
    // Row 2 forwards, ending at its own end.
    assert_eq!(cycles[8].start, Point::new(-0.5, 3.5));
    assert_eq!(cycles[11].goal, Point::new(4.5, 3.5));
    // Targets: 0 in row 0 view 1; 1 and 2 at either end of row 1; 3 on
    // row 1's top edge; 4 in row 2's last view.
    let members: Vec<Vec<usize>> = cycles.iter().map(|cycle| cycle.targets.clone()).collect();
    let expected: Vec<Vec<usize>> = vec![
        vec![],
        vec![0],
        vec![],
        vec![],
        vec![2],
        vec![],
        vec![],
        vec![1, 3],
        vec![],
        vec![],
        vec![],
        vec![4],
    ];
    assert_eq!(members, expected);
    // A cycle's scene is its row's, cut to its view.
    let scene_of_row_one = cycles[7].scene(&scene);
    assert_eq!(scene_of_row_one.field.min, Point::new(0.0, 1.5));
    assert_eq!(scene_of_row_one.field.max, Point::new(1.0, 2.5));
    assert_eq!(scene_of_row_one.field.rows, 1);
}

#[test]
fn the_first_of_several_generated_rows_is_the_field_of_one_row() {
    for pattern in [FieldPattern::Uniform, FieldPattern::Thomas] {
        let one = generate_field(&spec(5.0, 4.0, pattern, 3)).unwrap();
        let three = rows_field(
            &spec(5.0, 4.0, pattern, 3),
            RowLayout {
                rows: 3,
                spacing: 1.75,
            },
        );
        assert_eq!((three.field.rows, three.field.row_spacing), (3, 1.75));
        let first_row: Vec<_> = three
            .targets
            .iter()
            .filter(|target| target.center.y <= 1.0)
            .cloned()
            .collect();
        assert_eq!(first_row, one.targets);
        assert_eq!(three.robot, one.robot);
        // Every row gets weeds, each inside its row.
        for row in 0..3 {
            let rectangle = three.field.row(row);
            let count = three
                .targets
                .iter()
                .filter(|target| {
                    target.center.y >= rectangle.min.y && target.center.y <= rectangle.max.y
                })
                .count();
            assert!(count > 5, "{pattern:?} row {row}: {count} weeds");
        }
        assert_eq!(
            three.targets.len(),
            three
                .targets
                .iter()
                .filter(|target| three.field.row_of(target.center).is_some())
                .count()
        );
    }
}

#[test]
fn bad_row_layouts_are_refused() {
    for (rows, spacing, part) in [
        (0, 2.0, "--rows 0"),
        (1001, 2.0, "--rows 1001"),
        (2, 0.5, "--row-spacing 0.5"),
        (2, f64::NAN, "--row-spacing NaN"),
    ] {
        let error = generate_rows(
            &spec(5.0, 1.0, FieldPattern::Uniform, 1),
            RowLayout { rows, spacing },
        )
        .unwrap_err()
        .to_string();
        assert!(error.contains(part), "{part:?} missing from: {error}");
        assert!(!error.contains('\n'));
    }
}

/// A whole field of three rows: every weed planned in exactly one cycle,
/// none left unflamed, and the rows' sums add up to the field's.
#[test]
fn every_weed_of_several_rows_is_flamed_exactly_once() {
    for (pattern, seed) in [(FieldPattern::Uniform, 2), (FieldPattern::Thomas, 4)] {
        let scene = rows_field(
            &spec(3.0, 2.0, pattern, seed),
            RowLayout {
                rows: 3,
                spacing: 2.0,
            },
        );
        let field_run = common::run_in_pool(&scene, 2, 5, 2);
        common::assert_each_weed_in_one_cycle_and_flamed(&scene, &field_run);
        let summary = summarise(&scene, &field_run);
        assert_eq!(summary.unflamed, 0);
        assert_eq!((summary.rows, summary.per_row.len()), (3, 3));
        assert_eq!(summary.row_length, 9.0);
        assert_eq!(
            summary.per_row.iter().map(|row| row.targets).sum::<usize>(),
            scene.targets.len()
        );
        let row_energy: f64 = summary.per_row.iter().map(|row| row.rhtp.energy.mean).sum();
        assert!(
            (row_energy - summary.rhtp.total.energy.mean).abs() < 1e-9,
            "{row_energy} vs {}",
            summary.rhtp.total.energy.mean
        );
        // Every cycle's path is at least its straight line, the turns
        // across the headland included.
        let lines: f64 = field_run
            .cycles
            .iter()
            .map(|cycle| cycle.start.distance(cycle.goal))
            .sum();
        assert!(lines > 3.0 * 4.0);
        assert!(summary.rhtp.total.path_length.mean >= lines - 1e-9);
        let csv = summary_csv(&summary);
        assert!(csv.contains("\nrow-2,rhtp,energy,"), "{csv}");
    }
}
