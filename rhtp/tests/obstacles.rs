//! Fields with obstacles: the `[[obstacles]]` schema and its errors, free
//! base positions, and geodesic travel (region distances against a brute
//! force over cell pairs with an independent shortest path, the detour
//! around a wall, and plans that never stand in or cross an obstacle).

mod common;
use common::{assert_names, error_of};
use std::path::Path;

use proptest::prelude::*;

use rhtp::deadline::Deadline;
use rhtp::obstacles::Obstacles;
use rhtp::partition::Partition;
use rhtp::plan::plan_scene;
use rhtp::ptrm::ReachabilityMap;
use rhtp::scene::Scene;
use rhtp::Point;

const BASE: &str = r#"
name = "walls"
[field]
min = [0.0, 0.0]
max = [1.0, 1.0]
[robot]
start = [-0.5, 0.5]
goal = [1.5, 0.5]
[planning]
resolution = 0.05
[[targets]]
center = [0.3, 0.4]
radius = 0.2
[[targets]]
center = [0.7, 0.6]
radius = 0.2
"#;

fn with_obstacles(polygons: &[&str]) -> String {
    let mut text = BASE.to_string();
    for polygon in polygons {
        text.push_str(&format!("[[obstacles]]\npolygon = {polygon}\n"));
    }
    text
}

fn scene(text: &str) -> Scene {
    Scene::from_toml(text, Path::new("test.rhtp")).unwrap()
}

#[test]
fn obstacles_round_trip_through_the_scene_file() {
    let scene = scene(&with_obstacles(&["[[0.45, 0.2], [0.55, 0.2], [0.5, 0.8]]"]));
    assert_eq!(scene.obstacles.obstacles.len(), 1);
    let again = Scene::from_toml(&scene.to_toml(), Path::new("again.rhtp")).unwrap();
    assert_eq!(again, scene);
}

#[test]
fn a_polygon_of_two_corners_is_refused() {
    let message = error_of(&with_obstacles(&["[[0.1, 0.1], [0.2, 0.2]]"]));
    assert_names(&message, &["obstacles[0].polygon", "at least 3 corners"]);
}

#[test]
fn a_corner_that_is_not_a_finite_number_is_refused() {
    let message = error_of(&with_obstacles(&[
        "[[0.1, 0.1], [0.2, 0.2], [0.1, 0.2]]",
        "[[0.1, 0.1], [0.2, nan], [0.1, 0.2]]",
    ]));
    assert_names(&message, &["obstacles[1].polygon[1]", "NaN"]);
}

#[test]
fn a_polygon_whose_edges_cross_is_refused() {
    // A bow tie: edges 0 and 2 cross.
    let message = error_of(&with_obstacles(&[
        "[[0.1, 0.1], [0.3, 0.3], [0.3, 0.1], [0.1, 0.3]]",
    ]));
    assert_names(
        &message,
        &["obstacles[0].polygon", "simple polygon", "edges 0 and 2"],
    );
    // A spike folding back over itself.
    let message = error_of(&with_obstacles(&["[[0.1, 0.1], [0.3, 0.1], [0.2, 0.1]]"]));
    assert_names(&message, &["obstacles[0].polygon", "simple polygon"]);
}

#[test]
fn a_start_or_goal_inside_an_obstacle_is_refused() {
    let message = error_of(&with_obstacles(&[
        "[[-0.6, 0.4], [-0.4, 0.4], [-0.4, 0.6], [-0.6, 0.6]]",
    ]));
    assert_names(&message, &["robot.start", "[-0.5, 0.5]", "obstacles[0]"]);
    // On the boundary counts as inside: the base may not stand there.
    let message = error_of(&with_obstacles(&[
        "[[0.0, 0.0], [0.1, 0.0], [0.1, 0.1]]",
        "[[1.5, 0.4], [1.7, 0.4], [1.7, 0.6], [1.5, 0.6]]",
    ]));
    assert_names(&message, &["robot.goal", "[1.5, 0.5]", "obstacles[1]"]);
}

#[test]
fn a_target_that_no_free_base_position_reaches_is_refused() {
    // A square covering every base position within reach of both weeds
    // (not the start and goal, moved out of it).
    let text = with_obstacles(&["[[-0.6, -0.5], [1.6, -0.5], [1.6, 1.5], [-0.6, 1.5]]"])
        .replace("start = [-0.5, 0.5]", "start = [-1.0, 0.5]")
        .replace("goal = [1.5, 0.5]", "goal = [2.0, 0.5]");
    let message = error_of(&text);
    assert_names(&message, &["targets[0].center", "free base position"]);
}

/// The corners of every obstacle (convex or not), for the independent
/// shortest path below.
fn all_corners(scene: &Scene) -> Vec<Point> {
    scene
        .obstacles
        .obstacles
        .iter()
        .flat_map(|obstacle| obstacle.polygon.iter().copied())
        .collect()
}

/// Shortest distances between the corners by Dijkstra from each, over the
/// free segments between them (an O(n^2) Dijkstra without a heap).
fn corner_distances(scene: &Scene, corners: &[Point]) -> Vec<Vec<f64>> {
    let count = corners.len();
    let free = |a: usize, b: usize| scene.obstacles.segment_free(corners[a], corners[b]);
    (0..count)
        .map(|source| {
            let mut distance = vec![f64::INFINITY; count];
            let mut done = vec![false; count];
            distance[source] = 0.0;
            for _ in 0..count {
                let Some(next) = (0..count)
                    .filter(|&node| !done[node] && distance[node].is_finite())
                    .min_by(|&a, &b| distance[a].total_cmp(&distance[b]))
                else {
                    break;
                };
                done[next] = true;
                for other in 0..count {
                    if !done[other] && free(next, other) {
                        let through = distance[next] + corners[next].distance(corners[other]);
                        if through < distance[other] {
                            distance[other] = through;
                        }
                    }
                }
            }
            distance
        })
        .collect()
}

/// The geodesic between two points: straight if free, otherwise through
/// a first and a last corner.
fn geodesic(
    scene: &Scene,
    distances: &[Vec<f64>],
    (a, seen_a): (Point, &[(usize, f64)]),
    (b, seen_b): (Point, &[(usize, f64)]),
) -> f64 {
    if scene.obstacles.segment_free(a, b) {
        return a.distance(b);
    }
    let mut best = f64::INFINITY;
    for &(first, to_first) in seen_a {
        for &(last, from_last) in seen_b {
            best = best.min(to_first + distances[first][last] + from_last);
        }
    }
    best
}

/// A cell centre and the corners seen from it, with their distances.
type SeenCell = (Point, Vec<(usize, f64)>);

fn seen(scene: &Scene, corners: &[Point], point: Point) -> Vec<(usize, f64)> {
    corners
        .iter()
        .enumerate()
        .filter(|&(_, &corner)| scene.obstacles.segment_free(point, corner))
        .map(|(index, &corner)| (index, point.distance(corner)))
        .collect()
}

/// Asserts that every region distance of the scene's partition is the
/// least geodesic over the two regions' cell pairs, by brute force with the
/// independent shortest path above; the number of pairs whose distance is
/// a detour (longer than their straight least distance).
fn assert_region_distances_are_geodesic(scene: &Scene) -> usize {
    let map = ReachabilityMap::initial(scene, &Deadline::none()).unwrap();
    let partition = Partition::build(scene, &map, &Deadline::none()).unwrap();
    let matrix = partition.region_distances(&Deadline::none()).unwrap();
    let corners = all_corners(scene);
    let distances = corner_distances(scene, &corners);
    let cells: Vec<Vec<SeenCell>> = partition
        .regions
        .iter()
        .map(|region| {
            region
                .cells
                .iter()
                .map(|&cell| {
                    let point = partition.raster.center_of(cell as usize);
                    (point, seen(scene, &corners, point))
                })
                .collect()
        })
        .collect();
    // Each region's reach of each corner of the visibility graph: the
    // least geodesic from one of its cells.
    let reach = partition
        .corner_reach(&Deadline::none())
        .unwrap()
        .expect("the scene has obstacles");
    for (target, &corner) in scene.obstacles.corners().iter().enumerate() {
        let index = corners
            .iter()
            .position(|&point| point == corner)
            .expect("a graph corner is a polygon corner");
        for (region, region_cells) in cells.iter().enumerate() {
            let brute = region_cells
                .iter()
                .map(|(a, seen_a)| {
                    if scene.obstacles.segment_free(*a, corner) {
                        a.distance(corner)
                    } else {
                        seen_a
                            .iter()
                            .map(|&(first, to_first)| to_first + distances[first][index])
                            .fold(f64::INFINITY, f64::min)
                    }
                })
                .fold(f64::INFINITY, f64::min);
            let fast = reach.via[region][target];
            assert!(
                fast == brute || (fast - brute).abs() <= 1e-12,
                "region {region} to corner {target}: {fast} vs brute force {brute}"
            );
        }
    }
    let mut detours = 0;
    for first in 0..partition.region_count() {
        for second in first + 1..partition.region_count() {
            let mut brute = f64::INFINITY;
            let mut straight = f64::INFINITY;
            for (a, seen_a) in &cells[first] {
                for (b, seen_b) in &cells[second] {
                    straight = straight.min(a.distance(*b));
                    brute = brute.min(geodesic(scene, &distances, (*a, seen_a), (*b, seen_b)));
                }
            }
            let fast = matrix[first][second];
            assert!(
                (fast - brute).abs() <= 1e-12,
                "regions {first} and {second}: {fast} vs brute force {brute}"
            );
            assert_eq!(matrix[second][first], fast);
            if brute > straight + 1e-9 {
                detours += 1;
            }
        }
    }
    detours
}

#[test]
fn region_distances_are_the_least_geodesic_over_cell_pairs() {
    // A wall between the weeds and a non-convex L beside them.
    let scene = scene(&with_obstacles(&[
        "[[0.48, -0.2], [0.52, -0.2], [0.52, 0.9], [0.48, 0.9]]",
        "[[0.9, 0.1], [1.3, 0.1], [1.3, 0.2], [1.0, 0.2], [1.0, 0.5], [0.9, 0.5]]",
    ]));
    let detours = assert_region_distances_are_geodesic(&scene);
    assert!(detours > 0, "no pair of regions needed a detour");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(8))]

    #[test]
    fn region_distances_round_random_obstacles_are_the_least_geodesic(
        // Thin walls among the weeds, where they block the nearest pairs
        // of many regions.
        walls in proptest::collection::vec((0.0..1.0f64, -0.2..0.8f64, 0.02..0.1f64, 0.2..0.8f64), 1..4),
        triangle in (-0.3..1.3f64, -0.3..1.3f64, 0.1..0.5f64),
    ) {
        let mut polygons: Vec<String> = walls
            .iter()
            .map(|(x, y, width, height)| {
                let (x1, y1) = (x + width, y + height);
                format!("[[{x}, {y}], [{x1}, {y}], [{x1}, {y1}], [{x}, {y1}]]")
            })
            .collect();
        let (x, y, size) = triangle;
        polygons.push(format!("[[{x}, {y}], [{}, {y}], [{}, {}]]", x + size, x + 0.3 * size, y + size));
        let text = with_obstacles(&polygons.iter().map(String::as_str).collect::<Vec<_>>());
        // A random obstacle may hold the start or the goal, or cover a
        // weed's every base position: refused, nothing to check.
        let Ok(scene) = Scene::from_toml(&text, Path::new("random.rhtp")) else {
            return Ok(());
        };
        assert_region_distances_are_geodesic(&scene);
    }
}

#[test]
fn no_cell_of_a_region_lies_in_an_obstacle() {
    let scene = scene(&with_obstacles(&[
        "[[0.2, 0.2], [0.8, 0.2], [0.8, 0.3], [0.2, 0.3]]",
    ]));
    let map = ReachabilityMap::initial(&scene, &Deadline::none()).unwrap();
    let partition = Partition::build(&scene, &map, &Deadline::none()).unwrap();
    let mut blocked = 0;
    for region in &partition.regions {
        for &cell in &region.cells {
            assert!(scene
                .obstacles
                .is_free(partition.raster.center_of(cell as usize)));
        }
    }
    for cell in 0..partition.labels.len() {
        if !scene.obstacles.is_free(partition.raster.center_of(cell)) {
            blocked += 1;
        }
    }
    assert!(blocked > 0);
}

#[test]
fn poses_either_side_of_a_wall_are_joined_by_the_detour() {
    // Two weeds far apart across a wall the base must walk round.
    let text = r#"
name = "wall"
[field]
min = [0.0, 0.0]
max = [3.0, 1.0]
[robot]
start = [-0.5, 0.5]
goal = [3.5, 0.5]
[planning]
resolution = 0.05
[[targets]]
center = [0.5, 0.5]
radius = 0.1
[[targets]]
center = [2.5, 0.5]
radius = 0.1
[[obstacles]]
polygon = [[1.45, -1.0], [1.55, -1.0], [1.55, 1.8], [1.45, 1.8]]
"#;
    let scene = scene(text);
    let plan = plan_scene(&scene, &covertour::Settings::default()).unwrap();
    assert_eq!(plan.stops.len(), 2);
    let (first, second) = (plan.stops[0].pose, plan.stops[1].pose);
    // The wall separates the two poses; the legs to the start and the goal
    // are straight.
    assert!(first.x < 1.45 && second.x > 1.55, "{first:?} {second:?}");
    assert!(!scene.obstacles.segment_free(first, second));
    // Round the wall's top end or its bottom end, by hand.
    let round = |near: Point, far: Point| first.distance(near) + 0.1 + far.distance(second);
    let detour = round(Point::new(1.45, 1.8), Point::new(1.55, 1.8))
        .min(round(Point::new(1.45, -1.0), Point::new(1.55, -1.0)));
    let expected = plan.start.distance(first) + detour + second.distance(plan.goal);
    assert!(
        (plan.path_length - expected).abs() < 1e-12,
        "{} vs {expected}",
        plan.path_length
    );
    assert!(detour > first.distance(second) + 0.1);
    assert_eq!(plan.path.len(), 6, "{:?}", plan.path);
    let length: f64 = plan
        .path
        .windows(2)
        .map(|leg| leg[0].distance(leg[1]))
        .sum();
    assert_eq!(length, plan.path_length);
    assert_eq!(
        plan.energy,
        (plan.stops.len() + 1) as f64 + scene.planning.gamma * plan.path_length
    );
}

#[test]
fn without_obstacles_the_path_is_the_start_the_poses_and_the_goal() {
    let plan = plan_scene(&scene(BASE), &covertour::Settings::default()).unwrap();
    let expected: Vec<Point> = std::iter::once(plan.start)
        .chain(plan.stops.iter().map(|stop| stop.pose))
        .chain([plan.goal])
        .collect();
    assert_eq!(plan.path, expected);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(10))]

    #[test]
    fn a_plan_never_stands_in_nor_crosses_an_obstacle(
        boxes in proptest::collection::vec((0.0..1.0f64, 0.0..1.0f64, 0.05..0.3f64, 0.05..0.6f64), 1..4),
        weeds in proptest::collection::vec((0.05..0.95f64, 0.05..0.95f64), 1..4),
    ) {
        let mut text = "name = \"random\"\n[field]\nmin = [0.0, 0.0]\nmax = [1.0, 1.0]\n[robot]\nstart = [-0.5, 0.5]\ngoal = [1.5, 0.5]\n[planning]\nresolution = 0.04\n".to_string();
        for (x, y) in &weeds {
            text.push_str(&format!("[[targets]]\ncenter = [{x}, {y}]\nradius = 0.15\n"));
        }
        for (x, y, width, height) in &boxes {
            let (x1, y1) = (x + width, y + height);
            text.push_str(&format!(
                "[[obstacles]]\npolygon = [[{x}, {y}], [{x1}, {y}], [{x1}, {y1}], [{x}, {y1}]]\n"
            ));
        }
        // A random box may cover a weed's every base position: such a scene
        // is refused with an error, and is not a plan to check.
        let Ok(scene) = Scene::from_toml(&text, Path::new("random.rhtp")) else {
            return Ok(());
        };
        // Obstacles may also leave a weed short of delta, or enclose a
        // region: the only errors a valid random scene may get.
        let plan = match plan_scene(&scene, &covertour::Settings::default()) {
            Ok(plan) => plan,
            Err(rhtp::PlanError::Infeasible { .. } | rhtp::PlanError::Enclosed { .. }) => return Ok(()),
            Err(other) => return Err(TestCaseError::fail(format!("{other}"))),
        };
        for stop in &plan.stops {
            prop_assert!(scene.obstacles.is_free(stop.pose), "pose {:?} in an obstacle", stop.pose);
        }
        prop_assert_eq!(plan.path[0], plan.start);
        prop_assert_eq!(plan.path[plan.path.len() - 1], plan.goal);
        for leg in plan.path.windows(2) {
            prop_assert!(scene.obstacles.segment_free(leg[0], leg[1]), "leg {:?} crosses an obstacle", leg);
        }
        let mut poses = plan.stops.iter().map(|stop| stop.pose).peekable();
        for point in &plan.path {
            if poses.peek() == Some(point) {
                poses.next();
            }
        }
        prop_assert!(poses.peek().is_none(), "a pose is missing from the path");
    }
}

#[test]
fn simulated_runs_stand_only_on_free_positions_and_travel_round_the_obstacles() {
    use rhtp::simulate::{
        sample_mpois, simulate_naive_traced, simulate_rhtp_traced, NaiveCapm, SimulationSettings,
    };
    let scene = scene(&with_obstacles(&[
        "[[-0.2, 0.46], [1.2, 0.46], [1.2, 0.54], [-0.2, 0.54]]",
        "[[0.25, 0.25], [0.35, 0.25], [0.35, 0.35], [0.25, 0.35]]",
    ]));
    let settings = SimulationSettings::default();
    let naive = NaiveCapm::new(&scene);
    for seed in 0..10 {
        let truth = sample_mpois(&scene, seed);
        let (rhtp_run, rhtp_poses) = simulate_rhtp_traced(&scene, &truth, None, &settings).unwrap();
        let (naive_run, naive_poses) = simulate_naive_traced(&scene, &truth, &naive);
        for (outcome, poses) in [(&rhtp_run, &rhtp_poses), (&naive_run, &naive_poses)] {
            assert_eq!(outcome.unflamed, 0, "seed {seed}");
            assert!(outcome.energy.is_finite(), "seed {seed}");
            for pose in poses {
                assert!(scene.obstacles.is_free(*pose), "seed {seed}: pose {pose:?}");
            }
            // The run's length is the sum of its moves' geodesics, each at
            // least the straight distance.
            let geodesic: f64 = poses
                .windows(2)
                .map(|leg| scene.obstacles.travel_distance(leg[0], leg[1]))
                .sum();
            let straight: f64 = poses.windows(2).map(|leg| leg[0].distance(leg[1])).sum();
            assert!((outcome.path_length - geodesic).abs() < 1e-9, "seed {seed}");
            assert!(geodesic >= straight);
        }
    }
}

/// Points of the box `[low, high]`: a 4 x 4 grid over it, corners
/// included.
fn box_points((low, high): (Point, Point)) -> Vec<Point> {
    let steps = [0.0, 0.3, 0.7, 1.0];
    steps
        .iter()
        .flat_map(|&u| {
            steps.iter().map(move |&v| {
                Point::new(low.x + u * (high.x - low.x), low.y + v * (high.y - low.y))
            })
        })
        .collect()
}

#[test]
fn a_wall_blocks_two_boxes_only_when_it_blocks_their_upper_corners_too() {
    let (left, right) = (
        (Point::new(0.0, 0.0), Point::new(0.1, 1.0)),
        (Point::new(0.9, 0.0), Point::new(1.0, 1.0)),
    );
    // A wall between the boxes up to half their height: the segments
    // between the lower corners enter it, those between the upper ones
    // pass above it.
    let short = Obstacles::new(vec![vec![
        Point::new(0.45, -1.0),
        Point::new(0.55, -1.0),
        Point::new(0.55, 0.5),
        Point::new(0.45, 0.5),
    ]]);
    assert!(short.segment_free(Point::new(0.1, 1.0), Point::new(0.9, 1.0)));
    assert!(!short.blocks_boxes(left, right));
    // Taller than both boxes: every segment between them enters it.
    let tall = Obstacles::new(vec![vec![
        Point::new(0.45, -1.0),
        Point::new(0.55, -1.0),
        Point::new(0.55, 2.0),
        Point::new(0.45, 2.0),
    ]]);
    assert!(tall.blocks_boxes(left, right));
    // A box and a point (a degenerate box) likewise.
    let corner = Point::new(1.2, 0.5);
    assert!(tall.blocks_boxes(left, (corner, corner)));
    assert!(!short.blocks_boxes(left, (corner, corner)));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// `blocks_boxes` never claims a blocked pair of boxes with a free
    /// segment between them (points of a grid over each box).
    #[test]
    fn blocked_boxes_have_no_free_segment_between_them(
        triangle in ((0.2..0.8f64, 0.2..0.8f64), (0.2..0.8f64, 0.2..0.8f64), (0.2..0.8f64, 0.2..0.8f64)),
        first in (0.0..1.0f64, 0.0..1.0f64, 0.0..0.4f64, 0.0..0.4f64),
        second in (0.0..1.0f64, 0.0..1.0f64, 0.0..0.4f64, 0.0..0.4f64),
    ) {
        let (a, b, c) = triangle;
        let corners = vec![Point::new(a.0, a.1), Point::new(b.0, b.1), Point::new(c.0, c.1)];
        let area = (corners[1].x - corners[0].x) * (corners[2].y - corners[0].y)
            - (corners[2].x - corners[0].x) * (corners[1].y - corners[0].y);
        prop_assume!(area.abs() > 0.01);
        let obstacles = Obstacles::new(vec![corners]);
        let as_box = |(x, y, width, height): (f64, f64, f64, f64)| {
            (Point::new(x - 0.5, y - 0.5), Point::new(x - 0.5 + width, y - 0.5 + height))
        };
        // The boxes either side of the triangle's area, so that many
        // pairs are blocked.
        let (first, second) = (as_box(first), as_box(second));
        let second = (
            Point::new(second.0.x + 1.0, second.0.y + 1.0),
            Point::new(second.1.x + 1.0, second.1.y + 1.0),
        );
        if obstacles.blocks_boxes(first, second) {
            for from in box_points(first) {
                for to in box_points(second) {
                    prop_assert!(
                        !obstacles.segment_free(from, to),
                        "{from:?} to {to:?} is free between blocked boxes {first:?} and {second:?}"
                    );
                }
            }
        }
    }
}
