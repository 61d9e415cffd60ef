//! From a partition to a `covertour` instance, and from its solution to a
//! plan of base poses.
//!
//! The instance is a path from the start pose to the goal pose through the
//! chosen regions: one node per region with stop cost 1, the start and the
//! goal with cost 0, travel weight gamma, distances `e_d`, and one
//! probability target per scene target with the regions' `P_ij` and delta.
//! Its optimum is therefore `K - 1 + gamma * sum e_d` in the notation of
//! eq. (2), where `K` counts every base move including the last one to the
//! goal (the constant 1 does not change the optimum; the plan reports the
//! energy of eq. (2) itself).
//!
//! Poses: the shortest start -> poses -> goal path with one pose in each
//! chosen region, in the solver's order, over the raster's cell centres
//! (exact to the raster: a layered shortest path over all cells of each
//! region).

use std::time::Instant;

use serde::Serialize;

use covertour::model::{Demand, Distances, Node, RouteKind, Target};
use covertour::{Instance, ModelError, Settings, Status};

use crate::error::PlanError;
use crate::geometry::Point;
use crate::nearest::{weighted_nearest, TiledPoints, TILE_CELLS};
use crate::partition::Partition;
use crate::ptrm::ReachabilityMap;
use crate::scene::Scene;

/// What a planning request covers: the map of the targets still to be done
/// (their indices in the scene beside it) and where the robot stands.
#[derive(Debug, Clone)]
pub struct Request<'a> {
    /// The scene (parameters, goal).
    pub scene: &'a Scene,
    /// The reachability map of the targets to plan for.
    pub map: &'a ReachabilityMap,
    /// Scene index of each target of `map`.
    pub targets: Vec<usize>,
    /// Where the robot stands.
    pub start: Point,
}

impl<'a> Request<'a> {
    /// The initial request of a scene: every target, from the scene's start.
    pub fn initial(scene: &'a Scene, map: &'a ReachabilityMap) -> Request<'a> {
        Request {
            scene,
            map,
            targets: (0..scene.targets.len()).collect(),
            start: scene.robot.start,
        }
    }
}

/// The planning instance with what is needed to read its solution back.
#[derive(Debug, Clone)]
pub struct PlanningInstance {
    /// The partition it was built from.
    pub partition: Partition,
    /// The `covertour` instance: regions `0..r`, then start `r`, goal `r + 1`.
    pub instance: Instance,
    /// Seconds spent on `e_d`.
    pub distance_seconds: f64,
    /// Seconds spent on the partition (raster, signatures, `P`).
    pub partition_seconds: f64,
}

/// Builds the partition and the `covertour` instance of a request.
///
/// # Errors
/// [`PlanError::Infeasible`] when a target cannot reach delta even with every
/// region selected, [`PlanError::NoRegion`] when a target has no region.
pub fn build_instance(request: &Request<'_>) -> Result<PlanningInstance, PlanError> {
    let clock = Instant::now();
    let partition = Partition::build(request.scene, request.map);
    let partition_seconds = clock.elapsed().as_secs_f64();
    let clock = Instant::now();
    let regions = partition.region_count();
    let refinement = partition.refinement.name().to_string();
    for (local, row) in partition.probabilities.iter().enumerate() {
        if row.iter().all(|&probability| probability <= 0.0) {
            return Err(PlanError::NoRegion {
                target: request.targets[local],
                refinement,
            });
        }
    }
    let between = partition.region_distances();
    let from_start = partition.point_distances(request.start);
    let from_goal = partition.point_distances(request.scene.robot.goal);
    let (start, goal) = (regions, regions + 1);
    let mut matrix = vec![vec![0.0; regions + 2]; regions + 2];
    for (row, values) in between.iter().enumerate() {
        matrix[row][..regions].copy_from_slice(values);
        matrix[row][start] = from_start[row];
        matrix[start][row] = from_start[row];
        matrix[row][goal] = from_goal[row];
        matrix[goal][row] = from_goal[row];
    }
    let direct = request.start.distance(request.scene.robot.goal);
    matrix[start][goal] = direct;
    matrix[goal][start] = direct;
    let distance_seconds = clock.elapsed().as_secs_f64();

    let mut nodes: Vec<Node> = partition
        .regions
        .iter()
        .enumerate()
        .map(|(index, region)| Node {
            label: Some(format!(
                "Q{index}:{}",
                region
                    .parents
                    .iter()
                    .map(|&local| request.targets[local].to_string())
                    .collect::<Vec<_>>()
                    .join("+")
            )),
            ..Node::with_cost(1.0)
        })
        .collect();
    nodes.push(Node {
        label: Some("start".into()),
        ..Node::with_cost(0.0)
    });
    nodes.push(Node {
        label: Some("goal".into()),
        ..Node::with_cost(0.0)
    });
    let targets: Vec<Target> = partition
        .probabilities
        .iter()
        .map(|row| Target {
            demand: Demand::Probability(request.scene.planning.delta),
            cover: row
                .iter()
                .enumerate()
                .filter(|&(_, &probability)| probability > 0.0)
                .map(|(region, &probability)| (region, probability))
                .collect(),
        })
        .collect();
    let instance = Instance::new(
        request.scene.name.clone(),
        RouteKind::Path { start, end: goal },
        nodes,
        Distances::Matrix(matrix),
        request.scene.planning.gamma,
        targets,
    )
    .map_err(|error| match error {
        ModelError::UncoverableTarget {
            target,
            delta,
            best,
        } => PlanError::Infeasible {
            target: request.targets[target],
            best,
            delta,
            refinement: refinement.clone(),
        },
        other => PlanError::Model(other),
    })?;
    Ok(PlanningInstance {
        partition,
        instance,
        distance_seconds,
        partition_seconds,
    })
}

/// One stop of a plan.
#[derive(Debug, Clone, Serialize)]
pub struct Stop {
    /// The region chosen (index into the partition).
    pub region: usize,
    /// The base pose (a cell centre of the region).
    pub pose: Point,
    /// Targets the region may serve, with `P_ij` of the region (scene
    /// indices), i.e. the task assignment `I_k` with its probabilities.
    pub targets: Vec<(usize, f64)>,
    /// `p_i` at the pose itself, for the same targets.
    pub pose_probabilities: Vec<(usize, f64)>,
}

/// Seconds spent in each stage of planning.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct StageTimes {
    /// Building the reachability map (tables).
    pub ptrm: f64,
    /// Raster, signatures, regions and `P`.
    pub partition: f64,
    /// Region distances `e_d`.
    pub distances: f64,
    /// The `covertour` solve.
    pub solve: f64,
    /// Poses.
    pub poses: f64,
}

impl StageTimes {
    /// The sum of the stages.
    pub fn total(&self) -> f64 {
        self.ptrm + self.partition + self.distances + self.solve + self.poses
    }
}

/// A plan `pi = [(pose, targets)]`.
#[derive(Debug, Clone, Serialize)]
pub struct Plan {
    /// The scene name.
    pub scene: String,
    /// Partition refinement used.
    pub refinement: String,
    /// Number of regions, and slivers dropped (count, area).
    pub regions: usize,
    /// Slivers dropped: count and total area (square metres).
    pub dropped_slivers: (usize, f64),
    /// Where the plan starts.
    pub start: Point,
    /// Where it ends.
    pub goal: Point,
    /// The stops, in order.
    pub stops: Vec<Stop>,
    /// Success probability per target (scene index) under the regions' `P`:
    /// `1 - prod over stops (1 - P_ij)`; each is at least delta.
    pub success: Vec<(usize, f64)>,
    /// Success probability per target at the poses themselves
    /// (`1 - prod (1 - p_i(pose))`).
    pub pose_success: Vec<(usize, f64)>,
    /// Length of the pose path start -> poses -> goal, metres.
    pub path_length: f64,
    /// Energy of eq. (2) of the pose path: one per move (stops + 1) plus
    /// gamma times the length.
    pub energy: f64,
    /// The solver's objective (stops + gamma * sum of `e_d`), a lower bound
    /// on `energy - 1`.
    pub objective: f64,
    /// The solver's status (`Optimal` unless a limit stopped it).
    pub status: Status,
    /// The solver's final relative gap.
    pub gap: Option<f64>,
    /// Time per stage.
    pub times: StageTimes,
}

/// Plans a request: partition, instance, solve, poses.
///
/// `ptrm_seconds` is the time the caller spent building the map, reported
/// in the plan's stage times.
///
/// # Errors
/// See [`build_instance`]; also [`PlanError::NoSolution`] when the solver
/// stops at a limit without any route.
pub fn plan(
    request: &Request<'_>,
    settings: &Settings,
    ptrm_seconds: f64,
) -> Result<Plan, PlanError> {
    let built = build_instance(request)?;
    plan_built(request, &built, settings, ptrm_seconds)
}

/// Plans a request whose instance [`build_instance`] already built (so that
/// a caller that also needs the partition, e.g. to draw it, builds it once).
///
/// # Errors
/// [`PlanError::NoSolution`] when the solver stops at a limit without any
/// route; invalid settings.
pub fn plan_built(
    request: &Request<'_>,
    built: &PlanningInstance,
    settings: &Settings,
    ptrm_seconds: f64,
) -> Result<Plan, PlanError> {
    let clock = Instant::now();
    let solution = covertour::solve(&built.instance, settings)?;
    let solve_seconds = clock.elapsed().as_secs_f64();
    let Some(objective) = solution.objective else {
        return Err(PlanError::NoSolution {
            status: solution.status,
        });
    };
    let clock = Instant::now();
    let regions = built.partition.region_count();
    let chosen: Vec<usize> = solution
        .route
        .iter()
        .copied()
        .filter(|&node| node < regions)
        .collect();
    let partition = &built.partition;
    let poses = shortest_poses(partition, &chosen, request.start, request.scene.robot.goal);
    let poses_seconds = clock.elapsed().as_secs_f64();

    let mut path_length = 0.0;
    let mut previous = request.start;
    for &pose in poses
        .iter()
        .chain(std::iter::once(&request.scene.robot.goal))
    {
        path_length += previous.distance(pose);
        previous = pose;
    }
    let stops: Vec<Stop> = chosen
        .iter()
        .zip(&poses)
        .map(|(&region, &pose)| {
            let mut targets = Vec::new();
            let mut pose_probabilities = Vec::new();
            for (local, row) in partition.probabilities.iter().enumerate() {
                if row[region] > 0.0 {
                    targets.push((request.targets[local], row[region]));
                    pose_probabilities
                        .push((request.targets[local], request.map.probability(local, pose)));
                }
            }
            Stop {
                region,
                pose,
                targets,
                pose_probabilities,
            }
        })
        .collect();
    let success = partition
        .probabilities
        .iter()
        .enumerate()
        .map(|(local, row)| {
            let failure: f64 = chosen.iter().map(|&region| 1.0 - row[region]).product();
            (request.targets[local], 1.0 - failure)
        })
        .collect();
    let pose_success = (0..request.targets.len())
        .map(|local| {
            let failure: f64 = poses
                .iter()
                .map(|&pose| 1.0 - request.map.probability(local, pose))
                .product();
            (request.targets[local], 1.0 - failure)
        })
        .collect();
    let gamma = request.scene.planning.gamma;
    Ok(Plan {
        scene: request.scene.name.clone(),
        refinement: partition.refinement.name().to_string(),
        regions,
        dropped_slivers: partition.dropped,
        start: request.start,
        goal: request.scene.robot.goal,
        energy: (stops.len() + 1) as f64 + gamma * path_length,
        stops,
        success,
        pose_success,
        path_length,
        objective,
        status: solution.status,
        gap: solution.gap,
        times: StageTimes {
            ptrm: ptrm_seconds,
            partition: built.partition_seconds,
            distances: built.distance_seconds,
            solve: solve_seconds,
            poses: poses_seconds,
        },
    })
}

/// Plans a whole scene from its start with nothing observed.
///
/// # Errors
/// See [`plan`].
pub fn plan_scene(scene: &Scene, settings: &Settings) -> Result<Plan, PlanError> {
    let clock = Instant::now();
    let map = ReachabilityMap::initial(scene);
    let ptrm_seconds = clock.elapsed().as_secs_f64();
    plan(&Request::initial(scene, &map), settings, ptrm_seconds)
}

/// The shortest path `start -> one cell of each region, in order -> goal`
/// over cell centres: a layered shortest path (exact to the raster).
pub fn shortest_poses(
    partition: &Partition,
    regions: &[usize],
    start: Point,
    goal: Point,
) -> Vec<Point> {
    if regions.is_empty() {
        return Vec::new();
    }
    let raster = &partition.raster;
    let layer_points: Vec<Vec<Point>> = regions
        .iter()
        .map(|&region| {
            partition.regions[region]
                .cells
                .iter()
                .map(|&cell| raster.center_of(cell as usize))
                .collect()
        })
        .collect();
    let tile = TILE_CELLS * raster.resolution;
    let mut costs: Vec<f64> = layer_points[0]
        .iter()
        .map(|point| point.distance(start))
        .collect();
    let mut parents: Vec<Vec<usize>> = Vec::with_capacity(regions.len());
    parents.push(Vec::new());
    for layer in 1..layer_points.len() {
        let sources = TiledPoints::new(&layer_points[layer - 1], &costs, tile);
        let queries = TiledPoints::unweighted(&layer_points[layer], tile);
        let (next_costs, next_parents): (Vec<f64>, Vec<usize>) =
            weighted_nearest(&sources, &queries).into_iter().unzip();
        costs = next_costs;
        parents.push(next_parents);
    }
    let last = layer_points.len() - 1;
    let mut best = (f64::INFINITY, 0);
    for (index, (point, cost)) in layer_points[last].iter().zip(&costs).enumerate() {
        let total = cost + point.distance(goal);
        if total < best.0 {
            best = (total, index);
        }
    }
    let mut chosen = vec![0; regions.len()];
    chosen[last] = best.1;
    for layer in (1..=last).rev() {
        chosen[layer - 1] = parents[layer][chosen[layer]];
    }
    chosen
        .iter()
        .enumerate()
        .map(|(layer, &index)| layer_points[layer][index])
        .collect()
}
