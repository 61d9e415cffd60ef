//! The planning pipeline: PTRM against Monte Carlo, partition invariants
//! (Def. 3), convergence under raster refinement, exact poses, and the
//! shipped scenes.

mod common;

use std::path::{Path, PathBuf};

use covertour::generate::Rng;
use covertour::Settings;
use proptest::prelude::*;
use rhtp::deadline::Deadline;
use rhtp::partition::{Partition, NO_REGION};
use rhtp::plan::{plan_scene, shortest_poses, PoseSearch};
use rhtp::ptrm::{reach_of, Belief, Prior, ReachabilityMap, TargetMap};
use rhtp::refinement::Refinement;
use rhtp::scene::{Scene, TargetRegion};
use rhtp::Point;

fn uniform(rng: &mut Rng) -> f64 {
    (rng.next() >> 11) as f64 / (1u64 << 53) as f64
}

/// A sample of the truncated normal by rejection (Box-Muller, Cholesky).
fn sample(region: &TargetRegion, rng: &mut Rng) -> Point {
    let [[xx, xy], [_, yy]] = region.covariance;
    let l11 = xx.sqrt();
    let l21 = xy / l11;
    let l22 = (yy - l21 * l21).sqrt();
    loop {
        let radius = (-2.0 * (1.0 - uniform(rng)).ln()).sqrt();
        let angle = 2.0 * std::f64::consts::PI * uniform(rng);
        let (first, second) = (radius * angle.cos(), radius * angle.sin());
        let point = Point::new(
            region.center.x + l11 * first,
            region.center.y + l21 * first + l22 * second,
        );
        if point.distance(region.center) <= region.radius {
            return point;
        }
    }
}

fn scene_text(targets: &[(f64, f64, f64)], resolution: f64, extra_target: &str) -> String {
    let mut text = format!(
        "name = \"test\"\n[field]\nmin = [0.0, 0.0]\nmax = [1.0, 1.0]\n[planning]\nresolution = {resolution}\n"
    );
    for &(x, y, radius) in targets {
        text.push_str(&format!(
            "[[targets]]\ncenter = [{x}, {y}]\nradius = {radius}\n{extra_target}\n"
        ));
    }
    text
}

/// Monte Carlo samples per base position, and the tolerance: four standard
/// errors of the estimate plus the table's interpolation error.
const MONTE_CARLO_SAMPLES: usize = 100_000;
const INTERPOLATION_TOLERANCE: f64 = 2e-3;

fn check_against_monte_carlo(covariance: Option<&str>) {
    let extra = covariance
        .map(|matrix| format!("covariance = {matrix}"))
        .unwrap_or_default();
    let scene = Scene::from_toml(
        &scene_text(&[(0.5, 0.5, 0.2)], 0.02, &extra),
        Path::new("mc"),
    )
    .unwrap();
    let region = &scene.targets[0];
    let map = TargetMap::new(
        &Belief::Prior(region.clone()),
        reach_of(&scene),
        &Deadline::none(),
    )
    .unwrap();
    let mut rng = Rng::new(7);
    let samples: Vec<Point> = (0..MONTE_CARLO_SAMPLES)
        .map(|_| sample(region, &mut rng))
        .collect();
    let reach = reach_of(&scene);
    for (distance, angle) in [
        (0.0, 0.0),
        (0.12, 0.3),
        (0.3, 1.0),
        (0.45, 2.0),
        (0.6, 4.0),
        (0.75, 5.0),
        (0.84, 0.5),
    ] {
        let base = Point::new(
            0.5 + distance * f64::cos(angle),
            0.5 + distance * f64::sin(angle),
        );
        let hits = samples
            .iter()
            .filter(|point| reach.contains_distance(point.distance(base)))
            .count();
        let estimate = hits as f64 / MONTE_CARLO_SAMPLES as f64;
        let computed = map.probability(base);
        let standard_error = (estimate * (1.0 - estimate) / MONTE_CARLO_SAMPLES as f64).sqrt();
        assert!(
            (computed - estimate).abs() <= 4.0 * standard_error + INTERPOLATION_TOLERANCE,
            "p at distance {distance}: quadrature {computed}, Monte Carlo {estimate}"
        );
    }
}

#[test]
fn ptrm_of_the_isotropic_prior_matches_monte_carlo() {
    check_against_monte_carlo(None);
}

#[test]
fn ptrm_of_an_anisotropic_prior_matches_monte_carlo() {
    check_against_monte_carlo(Some("[[0.02, 0.01], [0.01, 0.05]]"));
}

#[test]
fn anisotropic_quadrature_agrees_with_the_radial_one_on_a_round_prior() {
    let scene =
        Scene::from_toml(&scene_text(&[(0.5, 0.5, 0.2)], 0.02, ""), Path::new("x")).unwrap();
    let round = scene.targets[0].clone();
    let mut nearly_round = round.clone();
    nearly_round.covariance[0][1] = 1e-9;
    nearly_round.covariance[1][0] = 1e-9;
    let (radial, general) = (Prior::new(&round), Prior::new(&nearly_round));
    assert!(radial.isotropic() && !general.isotropic());
    for step in 0..40 {
        let base = Point::new(0.5 + step as f64 * 0.021, 0.5 + step as f64 * 0.004);
        let (first, second) = (
            radial.probability(base, reach_of(&scene)),
            general.probability(base, reach_of(&scene)),
        );
        assert!(
            (first - second).abs() < 1e-6,
            "{first} vs {second} at {base:?}"
        );
    }
}

#[test]
fn observed_belief_is_the_annulus_indicator() {
    let scene =
        Scene::from_toml(&scene_text(&[(0.5, 0.5, 0.2)], 0.02, ""), Path::new("x")).unwrap();
    let observed = Point::new(0.55, 0.45);
    let map = TargetMap::new(
        &Belief::Observed(observed),
        reach_of(&scene),
        &Deadline::none(),
    )
    .unwrap();
    assert_eq!(map.probability(Point::new(0.55 + 0.5, 0.45)), 1.0);
    assert_eq!(map.probability(Point::new(0.55 + 0.2, 0.45)), 0.0);
    assert_eq!(map.probability(Point::new(0.55 + 0.7, 0.45)), 0.0);
}

fn signature_of(map: &ReachabilityMap, levels: &[f64], point: Point) -> Vec<bool> {
    let count = map.targets().len();
    let mut bits = vec![false; count * (1 + levels.len())];
    for target in 0..count {
        let value = map.probability(target, point);
        bits[target] = value > 0.0;
        for (index, &level) in levels.iter().enumerate() {
            bits[count * (1 + index) + target] = value > 0.0 && value >= level;
        }
    }
    bits
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]
    #[test]
    fn partition_satisfies_definition_3(
        targets in proptest::collection::vec((0.0..1.0f64, 0.0..1.0f64, 0.1..0.3f64), 1..5),
        paper in any::<bool>(),
    ) {
        let refinement = if paper { Refinement::Paper } else { Refinement::Levels };
        let scene = Scene::from_toml(&scene_text(&targets, 0.03, ""), Path::new("random"))
            .unwrap()
            .with_refinement(refinement);
        let map = ReachabilityMap::initial(&scene, &Deadline::none()).unwrap();
        let partition = Partition::build(&scene, &map, &Deadline::none()).unwrap();
        let levels: &[f64] = if paper { &[] } else { &scene.planning.levels };
        let raster = &partition.raster;
        let mut unlabelled_support_cells = 0;
        for (cell, &label) in partition.labels.iter().enumerate() {
            let point = raster.center_of(cell);
            let bits = signature_of(&map, levels, point);
            let in_support = bits[..scene.targets.len()].iter().any(|&bit| bit);
            if label == NO_REGION {
                if in_support {
                    unlabelled_support_cells += 1;
                }
            } else {
                // (a)/(c): every labelled cell lies in a support and carries
                // its region's signature.
                prop_assert!(in_support);
                let region = &partition.regions[label as usize];
                let expected: Vec<bool> = region.signature.iter().map(|bit| *bit).collect();
                prop_assert_eq!(&bits, &expected);
            }
        }
        // (a): the only support cells left out are the dropped slivers'.
        let cell_area = raster.resolution * raster.resolution;
        prop_assert!((unlabelled_support_cells as f64 * cell_area - partition.dropped.1).abs() < 1e-9);
        // (b): each cell is in at most one region, and regions list their own cells.
        let mut total = 0;
        for (index, region) in partition.regions.iter().enumerate() {
            for &cell in &region.cells {
                prop_assert_eq!(partition.labels[cell as usize], index as u32);
            }
            total += region.cells.len();
        }
        prop_assert_eq!(total, partition.labels.iter().filter(|&&label| label != NO_REGION).count());
        // (c): no two regions share a signature.
        for first in 0..partition.regions.len() {
            for second in first + 1..partition.regions.len() {
                prop_assert_ne!(&partition.regions[first].signature, &partition.regions[second].signature);
            }
        }
        // P is the cell average of p (eq. (10)), within [0, 1].
        for (target, row) in partition.probabilities.iter().enumerate() {
            for (index, region) in partition.regions.iter().enumerate() {
                let mean = region.cells.iter().map(|&cell| map.probability(target, raster.center_of(cell as usize))).sum::<f64>() / region.cells.len() as f64;
                prop_assert!((row[index] - mean).abs() < 1e-9);
                // The pose model's coefficient is the least cell value, exactly.
                let least = region.cells.iter().map(|&cell| map.probability(target, raster.center_of(cell as usize))).fold(f64::INFINITY, f64::min);
                prop_assert_eq!(partition.minima[target][index], least);
            }
        }
    }
}

#[test]
fn distances_and_poses_equal_brute_force() {
    let scene = Scene::from_toml(
        &scene_text(&[(0.3, 0.4, 0.2), (0.7, 0.5, 0.2)], 0.04, ""),
        Path::new("x"),
    )
    .unwrap();
    let map = ReachabilityMap::initial(&scene, &Deadline::none()).unwrap();
    let partition = Partition::build(&scene, &map, &Deadline::none()).unwrap();
    let raster = &partition.raster;
    let points = |region: usize| -> Vec<Point> {
        partition.regions[region]
            .cells
            .iter()
            .map(|&cell| raster.center_of(cell as usize))
            .collect()
    };
    let distances = partition.region_distances(&Deadline::none()).unwrap();
    let count = partition.region_count();
    assert!(count >= 3, "{count} regions");
    for (first, row) in distances.iter().enumerate() {
        for (second, &distance) in row.iter().enumerate() {
            let brute = if first == second {
                0.0
            } else {
                points(first)
                    .iter()
                    .flat_map(|a| points(second).into_iter().map(move |b| a.distance(b)))
                    .fold(f64::INFINITY, f64::min)
            };
            assert!((distance - brute).abs() < 1e-12);
        }
    }
    let (start, goal) = (scene.robot.start, scene.robot.goal);
    let chosen = [0, count / 2, count - 1];
    let (poses, search) = shortest_poses(&partition, &chosen, start, goal, &Deadline::none());
    assert_eq!(search, PoseSearch::Shortest);
    let length = |poses: &[Point]| {
        let mut total = 0.0;
        let mut previous = start;
        for &pose in poses.iter().chain(std::iter::once(&goal)) {
            total += previous.distance(pose);
            previous = pose;
        }
        total
    };
    let mut best = f64::INFINITY;
    for a in points(chosen[0]) {
        for b in points(chosen[1]) {
            for c in points(chosen[2]) {
                best = best.min(length(&[a, b, c]));
            }
        }
    }
    assert!(
        (length(&poses) - best).abs() < 1e-12,
        "{} vs {best}",
        length(&poses)
    );
    for (pose, &region) in poses.iter().zip(&chosen) {
        assert_eq!(
            partition.labels[raster.cell_at(*pose).unwrap()],
            region as u32
        );
    }
}

/// Relative tolerance of the plan's cost between a 2 cm and a 1 cm raster.
const REFINEMENT_COST_TOLERANCE: f64 = 0.02;
/// Absolute tolerance of the best region probability per target.
const REFINEMENT_PROBABILITY_TOLERANCE: f64 = 0.03;

#[test]
fn plan_converges_as_the_raster_is_refined() {
    let targets = [(0.3, 0.3, 0.2), (0.45, 0.6, 0.2), (0.8, 0.4, 0.2)];
    let plans: Vec<_> = [0.02, 0.01]
        .iter()
        .map(|&resolution| {
            let scene =
                Scene::from_toml(&scene_text(&targets, resolution, ""), Path::new("x")).unwrap();
            let map = ReachabilityMap::initial(&scene, &Deadline::none()).unwrap();
            let partition = Partition::build(&scene, &map, &Deadline::none()).unwrap();
            let best: Vec<f64> = partition
                .probabilities
                .iter()
                .map(|row| row.iter().copied().fold(0.0, f64::max))
                .collect();
            (plan_scene(&scene, &Settings::default()).unwrap(), best)
        })
        .collect();
    let (coarse, fine) = (&plans[0], &plans[1]);
    assert!(
        (coarse.0.objective - fine.0.objective).abs()
            <= REFINEMENT_COST_TOLERANCE * fine.0.objective,
        "{} vs {}",
        coarse.0.objective,
        fine.0.objective
    );
    for (first, second) in coarse.1.iter().zip(&fine.1) {
        assert!((first - second).abs() <= REFINEMENT_PROBABILITY_TOLERANCE);
    }
}

#[test]
fn a_scene_one_stop_can_serve_plans_one_stop() {
    let scene = Scene::from_toml(
        &scene_text(&[(0.5, 0.5, 0.1), (0.52, 0.55, 0.1)], 0.02, ""),
        Path::new("x"),
    )
    .unwrap();
    let plan = plan_scene(&scene, &Settings::default()).unwrap();
    assert_eq!(plan.stops.len(), 1);
    assert_eq!(plan.status, covertour::Status::Optimal);
}

#[test]
fn paper_partition_of_a_single_target_is_reported_infeasible() {
    let scene = Scene::from_toml(&scene_text(&[(0.5, 0.5, 0.2)], 0.02, ""), Path::new("x"))
        .unwrap()
        .with_refinement(Refinement::Paper);
    let error = plan_scene(&scene, &Settings::default()).unwrap_err();
    let message = error.to_string();
    assert!(
        message.contains("target 0") && message.contains("infeasible"),
        "{message}"
    );
}

fn shipped_scenes() -> Vec<PathBuf> {
    common::scenes_in("../instances")
}

/// Solver time limit per shipped scene in the test: a plan stopped by it is
/// still a valid plan (the incumbent), which is what the test checks; the
/// status is printed.
const SHIPPED_SCENE_TIME_LIMIT: std::time::Duration = std::time::Duration::from_secs(3);

#[test]
fn shipped_scenes_plan_and_cover_every_target() {
    let scenes = shipped_scenes();
    assert!(scenes.len() >= 3, "{scenes:?}");
    for path in scenes {
        let scene = Scene::from_file(&path).unwrap();
        let settings = Settings::default().with_time_limit(SHIPPED_SCENE_TIME_LIMIT);
        let plan = plan_scene(&scene, &settings)
            .unwrap_or_else(|error| panic!("{}: {error}", path.display()));
        println!(
            "{}: {} stops, objective {:.6}, {:?}",
            path.display(),
            plan.stops.len(),
            plan.objective,
            plan.status
        );
        assert_eq!(plan.success.len(), scene.targets.len());
        for &(target, probability) in &plan.success {
            assert!(
                probability >= scene.planning.delta - 1e-9,
                "{}: target {target} covered with {probability}",
                path.display()
            );
        }
        assert!(plan.energy >= plan.objective + 1.0 - 1e-9);
    }
}
