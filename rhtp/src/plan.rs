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
//! The coverage coefficients are those of the scene's coverage model
//! ([`crate::coverage`], [`Partition::coefficients`]): under the default
//! [`CoverageModel::Pose`] each region counts the least `p_i` over its
//! cells, so whatever cell the pose search below picks, the plan's
//! guarantee `1 - prod (1 - p_i(pose)) >= delta` holds at the poses; the
//! plan checks it ([`PlanError::PromiseBroken`] otherwise). Under
//! [`CoverageModel::RegionAverage`] (the paper's) each region counts its
//! average `P_ij` and the plan reports, per target, whether the poses meet
//! delta as well.
//!
//! Poses: the shortest start -> poses -> goal path with one pose in each
//! chosen region, in the solver's order, over the raster's cell centres
//! (exact to the raster: a layered shortest path over all cells of each
//! region). Any cell of a region may be picked, which is why the pose
//! model counts the region's least cell probability.
//!
//! Time: `Settings::time_limit` bounds the whole request from the
//! [`Deadline`]'s start. Every stage before the solve looks at the deadline
//! and fails with [`PlanError::TimeLimit`] once it has passed (there is no
//! plan without the instance); the solver gets what remains, less
//! [`POSE_RESERVE_FRACTION`] of the limit (at most [`POSE_RESERVE_MAX`]) kept
//! for the pose search; a pose search that still runs out of time chooses
//! the remaining poses greedily ([`PoseSearch::Greedy`]), so that a plan the
//! solver found is never thrown away.

use std::sync::Arc;
use std::time::{Duration, Instant};

use serde::Serialize;

use covertour::model::{Demand, Distances, Node, RouteKind, Target};
use covertour::{Instance, ModelError, Settings, Status};

use crate::coverage::{joint_success, meets_delta, CoverageModel};
use crate::deadline::Deadline;
use crate::distances::{Enclosure, RegionOracle};
use crate::error::PlanError;
use crate::geometry::Point;
use crate::nearest::{weighted_nearest, weighted_nearest_where, TiledPoints, TILE_CELLS};
use crate::obstacles::Obstacles;
use crate::partition::Partition;
use crate::ptrm::ReachabilityMap;
use crate::refinement::Refinement;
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
    /// The partition it was built from (shared with the instance's
    /// distance oracle).
    pub partition: Arc<Partition>,
    /// The `covertour` instance: regions `0..r`, then start `r`, goal `r + 1`.
    pub instance: Instance,
    /// Seconds spent on the distances before the solve: the set-up of the
    /// [`RegionOracle`] (the regions' shapes, the start's and the goal's
    /// rows, the largest distance), and under [`DistanceMode::Matrix`]
    /// every region pair; under [`DistanceMode::Lazy`] the pairs are
    /// measured inside the solve.
    pub distance_seconds: f64,
    /// Seconds spent on the partition (raster, signatures, `P`).
    pub partition_seconds: f64,
    /// Region pairs the oracle measured before the solve, to find the
    /// largest distance ([`RegionOracle::measured_pairs`]).
    pub oracle_pairs: usize,
}

/// Share of the time limit kept back from the solver for the pose search.
pub const POSE_RESERVE_FRACTION: f64 = 0.02;

/// Most time kept back from the solver for the pose search.
pub const POSE_RESERVE_MAX: Duration = Duration::from_millis(500);

/// Least time limit handed to the solver when the stages before it used up
/// the rest (it then returns its status at once, usually without a route).
const MIN_SOLVER_TIME: Duration = Duration::from_millis(1);

/// Builds the partition and the `covertour` instance of a request.
///
/// # Errors
/// [`PlanError::Infeasible`] when a target cannot reach delta even with every
/// region selected (with the coverage model's coefficients), [`PlanError::NoRegion`] when a target has no region, the
/// memory errors of [`Partition::build`] (before the memory is allocated),
/// [`PlanError::TimeLimit`] or [`PlanError::Interrupted`] when the deadline
/// passes.
pub fn build_instance(
    request: &Request<'_>,
    deadline: &Deadline,
) -> Result<PlanningInstance, PlanError> {
    build_instance_with(request, deadline, DistanceMode::Auto)
}

/// Partitions of at most this many regions get their distances lazily
/// under [`DistanceMode::Auto`], larger ones as a full matrix. Measured
/// (one `rhtp plan` process per run, CPU time): on the 1 m x 1 m 7-weed
/// scenes at 1 cm (100-280 regions) and the obstacle scenes (about 300) the
/// solver reads 20-60 % of the pairs and the lazy plans take 20-30 % less
/// CPU (`row-7` 19 against 24 ms, `obstacles-3` 17-22 against 23-35 ms);
/// on whole rows (470 regions and more) its walk bounds read every pair,
/// and the matrix is faster (`row-10` 0.19 against 0.27 s, `row-20` 1.0
/// against 1.7 s wall).
pub const LAZY_REGION_LIMIT: usize = 400;

/// How [`build_instance_with`] hands the distances to the solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DistanceMode {
    /// [`DistanceMode::Lazy`] for partitions of at most
    /// [`LAZY_REGION_LIMIT`] regions, else [`DistanceMode::Matrix`] (the
    /// default, [`build_instance`]).
    #[default]
    Auto,
    /// A [`RegionOracle`] ([`Distances::Lazy`]): each region pair measured
    /// when the solver first asks for it.
    Lazy,
    /// The full matrix ([`Distances::RowMajor`]), every pair measured
    /// before the solve (`rhtp export`, and the tests that compare both).
    Matrix,
}

/// [`build_instance`] with the distances handed over as `mode` says; the
/// values, and so the plans, are the same either way.
///
/// # Errors
/// See [`build_instance`].
pub fn build_instance_with(
    request: &Request<'_>,
    deadline: &Deadline,
    mode: DistanceMode,
) -> Result<PlanningInstance, PlanError> {
    let clock = Instant::now();
    let partition = Partition::build(request.scene, request.map, deadline)?;
    let partition_seconds = clock.elapsed().as_secs_f64();
    let clock = Instant::now();
    let regions = partition.region_count();
    let refinement = partition.refinement;
    for (local, row) in partition.probabilities.iter().enumerate() {
        if row.iter().all(|&probability| probability <= 0.0) {
            return Err(PlanError::NoRegion {
                target: request.targets[local],
                refinement,
            });
        }
    }
    let (start, goal) = (regions, regions + 1);
    let partition = Arc::new(partition);
    let oracle = match RegionOracle::new(
        Arc::clone(&partition),
        request.start,
        request.scene.robot.goal,
        deadline,
    )? {
        Ok(oracle) => oracle,
        Err(enclosure) => {
            return Err(PlanError::Enclosed {
                what: match enclosure {
                    Enclosure::Start => {
                        format!("the start {:?}", [request.start.x, request.start.y])
                    }
                    Enclosure::Goal => "the goal".to_string(),
                    Enclosure::Region(region) => format!(
                        "partition region {region} (of targets {:?})",
                        partition.regions[region]
                            .parents
                            .iter()
                            .map(|&local| request.targets[local])
                            .collect::<Vec<_>>()
                    ),
                },
            })
        }
    };
    let oracle_pairs = oracle.measured_pairs().1;
    let lazy = match mode {
        DistanceMode::Auto => regions <= LAZY_REGION_LIMIT,
        DistanceMode::Lazy => true,
        DistanceMode::Matrix => false,
    };
    let distances = if lazy {
        Distances::Lazy(Arc::new(oracle))
    } else {
        // One matrix of (regions + 2)^2 numbers, bounded by MAX_REGIONS,
        // which Partition::build checked before anything of this size was
        // allocated; row-major, handed to the instance as it is.
        Distances::RowMajor(oracle.dense_matrix(deadline)?)
    };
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
        .coefficients()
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
        distances,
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
            refinement,
            model: partition.coverage_model,
        },
        other => PlanError::Model(other),
    })?;
    Ok(PlanningInstance {
        partition,
        instance,
        oracle_pairs,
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
    /// The least `p_i` over the region's cells, for the same targets: the
    /// coefficient of [`CoverageModel::Pose`].
    pub region_minima: Vec<(usize, f64)>,
    /// `p_i` at the pose itself, for the same targets.
    pub pose_probabilities: Vec<(usize, f64)>,
}

impl Stop {
    /// What the plan counts on this stop for, per target (scene indices):
    /// `p_i` at the pose under [`CoverageModel::Pose`] (at least the region
    /// minimum the solver counted), `P_ij` under
    /// [`CoverageModel::RegionAverage`].
    pub fn counted(&self, model: CoverageModel) -> &[(usize, f64)] {
        match model {
            CoverageModel::Pose => &self.pose_probabilities,
            CoverageModel::RegionAverage => &self.targets,
        }
    }
}

/// Seconds spent in each stage of planning.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct StageTimes {
    /// Building the reachability map (tables).
    pub ptrm: f64,
    /// Raster, signatures, regions and `P`.
    pub partition: f64,
    /// Region distances `e_d` before the solve ([`PlanningInstance::distance_seconds`]:
    /// the oracle's set-up; the pairs the solver asks for are measured
    /// within `solve`).
    pub distances: f64,
    /// The `covertour` solve.
    pub solve: f64,
    /// Poses.
    pub poses: f64,
}

/// How the poses of a plan were found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum PoseSearch {
    /// The shortest pose path (exact to the raster).
    Shortest,
    /// The time limit cut the layered shortest path short: from the layer
    /// where it stopped on, each pose is the cell of its region nearest to
    /// the previous pose. The plan is as valid (the regions are the same),
    /// its path only possibly longer.
    Greedy,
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
    /// Partition refinement used (written `paper` or `levels`).
    pub refinement: Refinement,
    /// The coverage model the plan was made under (written `pose` or
    /// `region-average`).
    pub coverage_model: CoverageModel,
    /// Number of regions, and slivers dropped (count, area).
    pub regions: usize,
    /// Slivers dropped: count and total area (square metres).
    pub dropped_slivers: (usize, f64),
    /// Regions below `planning.min_region_area` kept because a target needs
    /// them to reach delta.
    pub kept_slivers: usize,
    /// Where the plan starts.
    pub start: Point,
    /// Where it ends.
    pub goal: Point,
    /// The stops, in order.
    pub stops: Vec<Stop>,
    /// Success probability per target (scene index) under the regions'
    /// averages `P`: `1 - prod over stops (1 - P_ij)`; each is at least
    /// delta under [`CoverageModel::RegionAverage`].
    pub success: Vec<(usize, f64)>,
    /// Success probability per target at the poses themselves
    /// (`1 - prod (1 - p_i(pose))`); each is at least delta under
    /// [`CoverageModel::Pose`].
    pub pose_success: Vec<(usize, f64)>,
    /// Per target, whether its success at the poses meets delta
    /// ([`meets_delta`]): the promise kept at the poses. Always `true`
    /// under [`CoverageModel::Pose`] (checked); under
    /// [`CoverageModel::RegionAverage`] it may be `false`.
    pub pose_meets_delta: Vec<(usize, bool)>,
    /// The polyline travelled: the start, every pose, the goal, and
    /// between them the obstacle corners a detour turns at (without
    /// obstacles: exactly the start, the poses and the goal).
    pub path: Vec<Point>,
    /// Length of the path travelled (start -> poses -> goal, around the
    /// obstacles), metres.
    pub path_length: f64,
    /// Energy of eq. (2) of the pose path: one per move (stops + 1) plus
    /// gamma times the length.
    pub energy: f64,
    /// The solver's objective (stops + gamma * sum of `e_d`), a lower bound
    /// on `energy - 1`.
    pub objective: f64,
    /// The solver's status (`Optimal` unless a limit stopped it).
    pub status: Status,
    /// The solver's proven lower bound on the objective (`None` if it has
    /// none, e.g. stopped before the first relaxation).
    pub bound: Option<f64>,
    /// The solver's final relative gap, `(objective - bound) / objective`.
    pub gap: Option<f64>,
    /// The time limit of the whole request, seconds, if there was one.
    pub time_limit: Option<f64>,
    /// How the poses were found.
    pub pose_search: PoseSearch,
    /// Time per stage.
    pub times: StageTimes,
    /// Distances measured and pairs of nodes, `[measured, pairs]`: the
    /// pairs the solver computed plus those the oracle measured for its
    /// largest distance (a pair measured by both counts twice), of the
    /// `(r + 2)(r + 1) / 2` pairs of distinct nodes; `None` for an instance
    /// built with its full matrix ([`DistanceMode::Matrix`]).
    pub distance_pairs: Option<(usize, usize)>,
}

/// Plans a request: partition, instance, solve, poses, all within the
/// deadline (made from the same `settings`; see the module documentation).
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
    deadline: &Deadline,
    ptrm_seconds: f64,
) -> Result<Plan, PlanError> {
    let built = build_instance(request, deadline)?;
    plan_built(request, &built, settings, deadline, ptrm_seconds)
}

/// The solver's settings under a deadline: its time limit is what remains,
/// less the pose reserve.
fn solver_settings(settings: &Settings, deadline: &Deadline) -> Settings {
    let mut solver = settings.clone();
    if let (Some(limit), Some(remaining)) = (deadline.limit(), deadline.remaining()) {
        let reserve = limit.mul_f64(POSE_RESERVE_FRACTION).min(POSE_RESERVE_MAX);
        solver.time_limit = Some(remaining.saturating_sub(reserve).max(MIN_SOLVER_TIME));
    }
    solver
}

/// Plans a request whose instance [`build_instance`] already built (so that
/// a caller that also needs the partition, e.g. to draw it, builds it once).
///
/// # Errors
/// [`PlanError::NoSolution`] when the solver stops at a limit without any
/// route; invalid settings; [`PlanError::PromiseBroken`] if, under
/// [`CoverageModel::Pose`], a target's success at the poses is below delta
/// (which the coefficients rule out).
pub fn plan_built(
    request: &Request<'_>,
    built: &PlanningInstance,
    settings: &Settings,
    deadline: &Deadline,
    ptrm_seconds: f64,
) -> Result<Plan, PlanError> {
    let clock = Instant::now();
    let solution = covertour::solve(&built.instance, &solver_settings(settings, deadline))?;
    let solve_seconds = clock.elapsed().as_secs_f64();
    let time_limit = deadline.limit().map(|limit| limit.as_secs_f64());
    let Some(objective) = solution.objective else {
        return Err(PlanError::NoSolution {
            status: solution.status,
            bound: solution.bound,
            time_limit,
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
    let (poses, pose_search) = shortest_poses(
        partition,
        &chosen,
        request.start,
        request.scene.robot.goal,
        deadline,
    );
    let poses_seconds = clock.elapsed().as_secs_f64();

    let path = travelled_path(
        &partition.obstacles,
        request.start,
        &poses,
        request.scene.robot.goal,
    );
    let path_length: f64 = path.windows(2).map(|leg| leg[0].distance(leg[1])).sum();
    let stops: Vec<Stop> = chosen
        .iter()
        .zip(&poses)
        .map(|(&region, &pose)| {
            let mut targets = Vec::new();
            let mut region_minima = Vec::new();
            let mut pose_probabilities = Vec::new();
            for (local, row) in partition.probabilities.iter().enumerate() {
                if row[region] > 0.0 {
                    let target = request.targets[local];
                    targets.push((target, row[region]));
                    region_minima.push((target, partition.minima[local][region]));
                    pose_probabilities.push((target, request.map.probability(local, pose)));
                }
            }
            Stop {
                region,
                pose,
                targets,
                region_minima,
                pose_probabilities,
            }
        })
        .collect();
    let success = partition
        .probabilities
        .iter()
        .enumerate()
        .map(|(local, row)| {
            let probabilities = chosen.iter().map(|&region| row[region]);
            (request.targets[local], joint_success(probabilities))
        })
        .collect();
    let delta = request.scene.planning.delta;
    let mut pose_success = Vec::with_capacity(request.targets.len());
    let mut pose_meets_delta = Vec::with_capacity(request.targets.len());
    for (local, &target) in request.targets.iter().enumerate() {
        let probabilities = || {
            poses
                .iter()
                .map(move |&pose| request.map.probability(local, pose))
        };
        let at_poses = joint_success(probabilities());
        let meets = meets_delta(probabilities(), delta);
        if partition.coverage_model == CoverageModel::Pose && !meets {
            return Err(PlanError::PromiseBroken {
                target,
                at_poses,
                delta,
            });
        }
        pose_success.push((target, at_poses));
        pose_meets_delta.push((target, meets));
    }
    let gamma = request.scene.planning.gamma;
    Ok(Plan {
        scene: request.scene.name.clone(),
        refinement: partition.refinement,
        coverage_model: partition.coverage_model,
        regions,
        dropped_slivers: partition.dropped,
        kept_slivers: partition.kept_slivers,
        start: request.start,
        goal: request.scene.robot.goal,
        energy: (stops.len() + 1) as f64 + gamma * path_length,
        stops,
        success,
        pose_success,
        pose_meets_delta,
        path,
        path_length,
        objective,
        status: solution.status,
        bound: solution.bound.is_finite().then_some(solution.bound),
        gap: solution.gap,
        time_limit,
        pose_search,
        times: StageTimes {
            ptrm: ptrm_seconds,
            partition: built.partition_seconds,
            distances: built.distance_seconds,
            solve: solve_seconds,
            poses: poses_seconds,
        },
        distance_pairs: built
            .instance
            .computed_distances()
            .map(|(computed, pairs)| (computed + built.oracle_pairs, pairs)),
    })
}

/// Plans a whole scene from its start with nothing observed, within the
/// time limit of `settings` counted from the call.
///
/// # Errors
/// See [`plan`].
pub fn plan_scene(scene: &Scene, settings: &Settings) -> Result<Plan, PlanError> {
    let clock = Instant::now();
    let deadline = Deadline::new(clock, settings);
    let map = ReachabilityMap::initial(scene, &deadline)?;
    let ptrm_seconds = clock.elapsed().as_secs_f64();
    plan(
        &Request::initial(scene, &map),
        settings,
        &deadline,
        ptrm_seconds,
    )
}

/// The polyline travelled from `start` through `poses` to `goal`: each
/// leg a shortest obstacle-avoiding path ([`Obstacles::travel_path`]),
/// straight without obstacles.
pub fn travelled_path(
    obstacles: &Obstacles,
    start: Point,
    poses: &[Point],
    goal: Point,
) -> Vec<Point> {
    let mut path = vec![start];
    for &next in poses.iter().chain(std::iter::once(&goal)) {
        let previous = path[path.len() - 1];
        if obstacles.is_empty() {
            path.push(next);
        } else {
            path.extend(obstacles.travel_path(previous, next).into_iter().skip(1));
        }
    }
    path
}

/// The shortest path `start -> one cell of each region, in order -> goal`
/// over cell centres: a layered shortest path (exact to the raster), its
/// legs the shortest travel around the partition's obstacles.
///
/// The deadline is looked at between tiles of each layer; once it has
/// passed, the layers done so far are closed by their best cell and the
/// rest are chosen greedily (each the nearest cell to the previous pose),
/// and the search is reported as [`PoseSearch::Greedy`].
pub fn shortest_poses(
    partition: &Partition,
    regions: &[usize],
    start: Point,
    goal: Point,
    deadline: &Deadline,
) -> (Vec<Point>, PoseSearch) {
    if regions.is_empty() {
        return (Vec::new(), PoseSearch::Shortest);
    }
    let raster = &partition.raster;
    let obstacles = &partition.obstacles;
    let travel = |from: Point, to: Point| {
        if obstacles.is_empty() {
            from.distance(to)
        } else {
            obstacles.travel_distance(from, to)
        }
    };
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
        .map(|&point| travel(start, point))
        .collect();
    let mut parents: Vec<Vec<usize>> = Vec::with_capacity(regions.len());
    parents.push(Vec::new());
    for layer in 1..layer_points.len() {
        let sources = TiledPoints::new(&layer_points[layer - 1], &costs, tile);
        let queries = TiledPoints::unweighted(&layer_points[layer], tile);
        let answers = if obstacles.is_empty() {
            weighted_nearest(&sources, &queries, deadline)
        } else {
            geodesic_layer(
                obstacles,
                &sources,
                &queries,
                (&layer_points[layer - 1], &costs),
                &layer_points[layer],
                deadline,
            )
        };
        let Some(answers) = answers else {
            // Out of time: close the layers done by their cheapest cell,
            // then go on greedily.
            let best = least_index(costs.iter().copied());
            let mut poses = backtrack(&layer_points, &parents, layer - 1, best);
            for points in &layer_points[layer..] {
                let previous = poses[poses.len() - 1];
                let nearest = least_index(points.iter().map(|&point| travel(previous, point)));
                poses.push(points[nearest]);
            }
            return (poses, PoseSearch::Greedy);
        };
        let (next_costs, next_parents): (Vec<f64>, Vec<usize>) = answers.into_iter().unzip();
        costs = next_costs;
        parents.push(next_parents);
    }
    let last = layer_points.len() - 1;
    let best = least_index(
        layer_points[last]
            .iter()
            .zip(&costs)
            .map(|(&point, cost)| cost + travel(point, goal)),
    );
    (
        backtrack(&layer_points, &parents, last, best),
        PoseSearch::Shortest,
    )
}

/// One layer of the pose path around obstacles: for every query point the
/// least `cost(s) + geodesic(s, query)` over the sources and the source
/// that gives it. A geodesic is the straight segment when that is free
/// ([`weighted_nearest_where`]); otherwise it turns at a corner `v` last,
/// and `W(v) + |v - query|` with `W(v)` the least cost of reaching `v` from
/// a source (straight to a first corner `u` seen from it, then the corner
/// graph) covers it.
fn geodesic_layer(
    obstacles: &Obstacles,
    sources: &TiledPoints,
    queries: &TiledPoints,
    (source_points, costs): (&[Point], &[f64]),
    query_points: &[Point],
    deadline: &Deadline,
) -> Option<Vec<(f64, usize)>> {
    let mut answers = weighted_nearest_where(sources, queries, deadline, |from, to| {
        obstacles.segment_free(from, to)
    })?;
    let corners = obstacles.corners();
    // The cheapest source seen from each corner.
    let first: Vec<(f64, usize)> = corners
        .iter()
        .map(|&corner| {
            let mut best = (f64::INFINITY, usize::MAX);
            for (index, (&point, &cost)) in source_points.iter().zip(costs).enumerate() {
                let value = cost + point.distance(corner);
                if value < best.0 && obstacles.segment_free(point, corner) {
                    best = (value, index);
                }
            }
            best
        })
        .collect();
    let through: Vec<(f64, usize)> = (0..corners.len())
        .map(|last| {
            first
                .iter()
                .enumerate()
                .map(|(corner, &(value, source))| {
                    (value + obstacles.corner_distance(corner, last), source)
                })
                .fold((f64::INFINITY, usize::MAX), |best, candidate| {
                    if candidate.0 < best.0 {
                        candidate
                    } else {
                        best
                    }
                })
        })
        .collect();
    if deadline.expired() {
        return None;
    }
    for (answer, &query) in answers.iter_mut().zip(query_points) {
        for (corner, length) in obstacles.visible_corners(query) {
            let value = through[corner].0 + length;
            if value < answer.0 {
                *answer = (value, through[corner].1);
            }
        }
    }
    Some(answers)
}

/// Index of the least value (the first of equal ones; 0 if empty).
fn least_index(values: impl Iterator<Item = f64>) -> usize {
    let mut best = (f64::INFINITY, 0);
    for (index, value) in values.enumerate() {
        if value < best.0 {
            best = (value, index);
        }
    }
    best.1
}

/// The poses of layers `0..=last` ending at cell `index` of layer `last`,
/// following the parents back.
fn backtrack(
    layer_points: &[Vec<Point>],
    parents: &[Vec<usize>],
    last: usize,
    index: usize,
) -> Vec<Point> {
    let mut chosen = vec![0; last + 1];
    chosen[last] = index;
    for layer in (1..=last).rev() {
        chosen[layer - 1] = parents[layer][chosen[layer]];
    }
    chosen
        .iter()
        .enumerate()
        .map(|(layer, &index)| layer_points[layer][index])
        .collect()
}
