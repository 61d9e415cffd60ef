//! The renewal process: plan, move, observe, flame, replan, until every
//! target is flamed, for RHTP and for the Naive-CAPM baseline.
//!
//! **True MPOIs** are drawn from each target's truncated-normal prior by
//! rejection (Box-Muller with the Cholesky factor of the covariance) from a
//! PCG stream of their own seeded per run ([`crate::random`]), so the same
//! seed gives the same points on any machine and with any number of
//! threads.
//!
//! **RHTP execution** (observe first, manipulate later): at each stop the
//! robot observes every unfinished target whose observation annulus
//! `R_o(T_i)` (by default the support `S_i`) contains the base; the belief of
//! an observed target collapses to its true point; every observed target
//! whose manipulation annulus `R_m(X_i)` contains the base is flamed. After
//! each stop the rest of the plan is kept while its remaining stops still
//! reach every unfinished target with probability at least delta: an
//! observed target counts 1 for a remaining pose inside `R_m(X_i)` and 0
//! otherwise, an unobserved one counts what the plan counted on it
//! ([`crate::plan::Stop::counted`]): `p_i` at the pose under the default
//! pose coverage model, the region probability `P_ij` under the paper's
//! region-average model. Otherwise, and when the plan runs out with targets left,
//! the robot replans from where it stands with the updated beliefs of the
//! unfinished targets. The last leg goes to the goal.
//!
//! **Metrics** (the paper's): path length, stops, energy by eq. (2) (each
//! base move costs `1 + gamma * distance`, the last move to the goal
//! included), replans (planning iterations after the first), plus targets
//! left unflamed and planning time.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

use covertour::Settings;
use serde::Serialize;

use crate::deadline::Deadline;
use crate::error::PlanError;
use crate::geometry::Point;
use crate::obstacles::Obstacles;
use crate::plan::{plan, Plan, Request};
use crate::ptrm::{reach_of, Annulus, Belief, ReachabilityMap};
use crate::random::{generator, normal_pair, Rng, Stream};
use crate::scene::{Scene, TargetRegion};

/// Default limit on planning iterations of one RHTP run (see
/// [`SimulationSettings::max_plans`]).
pub const DEFAULT_MAX_PLANS: usize = 100;

/// Tolerance of the "remaining stops still reach delta" test.
pub const CONTINUE_TOLERANCE: f64 = 1e-9;

/// Settings of a simulated run.
#[derive(Debug, Clone)]
pub struct SimulationSettings {
    /// The solver's settings for every plan. Default: `Settings::default()`.
    pub solver: Settings,
    /// Planning iterations allowed per run before it is stopped and
    /// reported as capped (never silently). Default [`DEFAULT_MAX_PLANS`].
    pub max_plans: usize,
}

impl Outcome {
    /// The outcome of a run that could not be made (every metric NaN, every
    /// target unflamed).
    pub fn missing(targets: usize) -> Outcome {
        Outcome {
            path_length: f64::NAN,
            stops: 0,
            energy: f64::NAN,
            replans: 0,
            unflamed: targets,
            planning_seconds: 0.0,
            capped: false,
            limited_plans: 0,
        }
    }
}

impl Default for SimulationSettings {
    fn default() -> Self {
        SimulationSettings {
            solver: Settings::default(),
            max_plans: DEFAULT_MAX_PLANS,
        }
    }
}

/// What one simulated run measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    /// Total length of the base path, goal leg included, metres.
    pub path_length: f64,
    /// Base stops (the goal not counted).
    pub stops: usize,
    /// Energy of eq. (2): `(stops + 1) + gamma * path_length`.
    pub energy: f64,
    /// Planning iterations after the first.
    pub replans: usize,
    /// Targets never flamed (0 unless the run was capped).
    pub unflamed: usize,
    /// Seconds spent planning.
    pub planning_seconds: f64,
    /// Whether the run hit [`SimulationSettings::max_plans`].
    pub capped: bool,
    /// Plans whose solve a limit stopped (status other than optimal): their
    /// stops are the best found, not proven optimal.
    pub limited_plans: usize,
}

/// One draw of a target's MPOI from its truncated-normal prior.
pub fn sample_mpoi<R: Rng + ?Sized>(region: &TargetRegion, rng: &mut R) -> Point {
    let [[xx, xy], [_, yy]] = region.covariance;
    let first_scale = xx.sqrt();
    let mixing = xy / first_scale;
    let second_scale = (yy - mixing * mixing).sqrt();
    loop {
        let (first, second) = normal_pair(rng);
        let point = Point::new(
            region.center.x + first_scale * first,
            region.center.y + mixing * first + second_scale * second,
        );
        if point.distance(region.center) <= region.radius {
            return point;
        }
    }
}

/// The true MPOIs of one run, drawn on [`Stream::TrueMpois`] from `seed`.
pub fn sample_mpois(scene: &Scene, seed: u64) -> Vec<Point> {
    let mut rng = generator(Stream::TrueMpois, seed);
    scene
        .targets
        .iter()
        .map(|region| sample_mpoi(region, &mut rng))
        .collect()
}

/// The observation annulus of a target: the scene's, or the support `S_i`.
pub fn observation_annulus(scene: &Scene, target: usize) -> Annulus {
    match scene.robot.observe {
        Some((inner, outer)) => Annulus { inner, outer },
        None => {
            let radius = scene.targets[target].radius;
            Annulus {
                inner: (scene.robot.reach_min - radius).max(0.0),
                outer: scene.robot.reach_max + radius,
            }
        }
    }
}

/// The robot's state during a run, with the OFML bookkeeping.
struct Execution<'a> {
    scene: &'a Scene,
    truth: &'a [Point],
    position: Point,
    observed: Vec<bool>,
    flamed: Vec<bool>,
    path_length: f64,
    stops: usize,
    /// The base poses so far, the start first.
    poses: Vec<Point>,
}

impl<'a> Execution<'a> {
    /// The robot at the scene's start, nothing observed or flamed.
    fn start(scene: &'a Scene, truth: &'a [Point]) -> Execution<'a> {
        Execution {
            scene,
            truth,
            position: scene.robot.start,
            observed: vec![false; truth.len()],
            flamed: vec![false; truth.len()],
            path_length: 0.0,
            stops: 0,
            poses: vec![scene.robot.start],
        }
    }

    fn move_to(&mut self, pose: Point) {
        self.path_length += self.scene.obstacles.travel_distance(self.position, pose);
        self.position = pose;
        self.stops += 1;
        self.poses.push(pose);
    }

    /// The base poses of the run: the start, every stop, the goal.
    fn trail(&mut self) -> Vec<Point> {
        let mut poses = std::mem::take(&mut self.poses);
        poses.push(self.scene.robot.goal);
        poses
    }

    fn flame(&mut self, target: usize) {
        // OFML (Def. 2): no target is flamed before it is observed.
        assert!(
            self.observed[target],
            "OFML violated: target {target} flamed before it was observed"
        );
        self.flamed[target] = true;
    }

    /// Observe and flame at the current stop (RHTP rule).
    fn work_here(&mut self) {
        let reach = reach_of(self.scene);
        for target in 0..self.truth.len() {
            if self.flamed[target] {
                continue;
            }
            let here = self.position;
            if !self.observed[target]
                && observation_annulus(self.scene, target)
                    .contains_distance(here.distance(self.scene.targets[target].center))
            {
                self.observed[target] = true;
            }
            if self.observed[target] && reach.contains_distance(here.distance(self.truth[target])) {
                self.flame(target);
            }
        }
    }

    fn unfinished(&self) -> Vec<usize> {
        (0..self.truth.len())
            .filter(|&target| !self.flamed[target])
            .collect()
    }

    fn finish(self, gamma: f64, replans: usize, planning_seconds: f64, capped: bool) -> Outcome {
        let goal = self.scene.robot.goal;
        let path_length =
            self.path_length + self.scene.obstacles.travel_distance(self.position, goal);
        Outcome {
            path_length,
            stops: self.stops,
            energy: (self.stops + 1) as f64 + gamma * path_length,
            replans,
            unflamed: self.flamed.iter().filter(|&&flamed| !flamed).count(),
            planning_seconds,
            capped,
            limited_plans: 0,
        }
    }
}

/// Whether the stops after `index` still reach every unfinished target with
/// probability at least delta.
fn rest_still_reaches(execution: &Execution<'_>, plan: &Plan, index: usize) -> bool {
    let reach = reach_of(execution.scene);
    let delta = execution.scene.planning.delta;
    execution.unfinished().into_iter().all(|target| {
        let failure: f64 = plan.stops[index + 1..]
            .iter()
            .map(|stop| {
                let success = if execution.observed[target] {
                    if reach.contains_distance(stop.pose.distance(execution.truth[target])) {
                        1.0
                    } else {
                        0.0
                    }
                } else {
                    stop.counted(plan.coverage_model)
                        .iter()
                        .find(|&&(scene_target, _)| scene_target == target)
                        .map_or(0.0, |&(_, probability)| probability)
                };
                1.0 - success
            })
            .product();
        1.0 - failure >= delta - CONTINUE_TOLERANCE
    })
}

/// Simulates RHTP on one draw of the MPOIs.
///
/// `initial` may hold the plan of the scene with nothing observed (it is
/// the same for every draw, so experiments compute it once); otherwise it is
/// planned here.
///
/// # Errors
/// A [`PlanError`] when a (re)plan fails.
pub fn simulate_rhtp(
    scene: &Scene,
    truth: &[Point],
    initial: Option<&Plan>,
    settings: &SimulationSettings,
) -> Result<Outcome, PlanError> {
    simulate_rhtp_traced(scene, truth, initial, settings).map(|(outcome, _)| outcome)
}

/// [`simulate_rhtp`], with the base poses of the run in order: the start,
/// every stop, the goal.
///
/// # Errors
/// A [`PlanError`] when a (re)plan fails.
pub fn simulate_rhtp_traced(
    scene: &Scene,
    truth: &[Point],
    initial: Option<&Plan>,
    settings: &SimulationSettings,
) -> Result<(Outcome, Vec<Point>), PlanError> {
    let mut execution = Execution::start(scene, truth);
    let mut plans = 0;
    let mut limited_plans = 0;
    let mut planning_seconds = 0.0;
    loop {
        let unfinished = execution.unfinished();
        if unfinished.is_empty() {
            break;
        }
        if plans >= settings.max_plans {
            let poses = execution.trail();
            let mut outcome = execution.finish(
                scene.planning.gamma,
                plans.saturating_sub(1),
                planning_seconds,
                true,
            );
            outcome.limited_plans = limited_plans;
            return Ok((outcome, poses));
        }
        let owned;
        let current: &Plan = match (plans, initial) {
            (0, Some(plan)) => plan,
            _ => {
                let clock = Instant::now();
                let deadline = Deadline::new(clock, &settings.solver);
                let beliefs: Vec<Belief> = unfinished
                    .iter()
                    .map(|&target| {
                        if execution.observed[target] {
                            Belief::Observed(truth[target])
                        } else {
                            Belief::Prior(scene.targets[target].clone())
                        }
                    })
                    .collect();
                let map = ReachabilityMap::new(scene, &beliefs, &deadline)?;
                let request = Request {
                    scene,
                    map: &map,
                    targets: unfinished.clone(),
                    start: execution.position,
                };
                owned = plan(&request, &settings.solver, &deadline, 0.0)?;
                planning_seconds += clock.elapsed().as_secs_f64();
                &owned
            }
        };
        plans += 1;
        if current.status != covertour::Status::Optimal {
            limited_plans += 1;
        }
        for (index, stop) in current.stops.iter().enumerate() {
            execution.move_to(stop.pose);
            execution.work_here();
            if execution.unfinished().is_empty() || !rest_still_reaches(&execution, current, index)
            {
                break;
            }
        }
    }
    let poses = execution.trail();
    let mut outcome = execution.finish(
        scene.planning.gamma,
        plans.saturating_sub(1),
        planning_seconds,
        false,
    );
    outcome.limited_plans = limited_plans;
    Ok((outcome, poses))
}

/// Points of the annulus tried by [`nearest_free_in_annulus`] when the
/// nearest one is not free: this many angles on each of three radii.
pub const FREE_ANNULUS_ANGLES: usize = 72;

/// The nearest point of the annulus `R_m(point)` to `from`
/// ([`nearest_in_annulus`]) if it is a free base position; otherwise the
/// free one of least geodesic travel among [`FREE_ANNULUS_ANGLES`] angles
/// on the annulus' inner, middle and outer radius (the nearest point if
/// none is free). Naive-CAPM's second move in a field with obstacles.
pub fn nearest_free_in_annulus(
    from: Point,
    point: Point,
    reach: Annulus,
    obstacles: &Obstacles,
) -> Point {
    let nearest = nearest_in_annulus(from, point, reach);
    if obstacles.is_empty() || obstacles.is_free(nearest) {
        return nearest;
    }
    let mut best = (nearest, f64::INFINITY);
    let width = reach.outer - reach.inner;
    for radius in [
        reach.inner + 0.01 * width,
        0.5 * (reach.inner + reach.outer),
        reach.outer - 0.01 * width,
    ] {
        for step in 0..FREE_ANNULUS_ANGLES {
            let angle = std::f64::consts::TAU * step as f64 / FREE_ANNULUS_ANGLES as f64;
            let candidate = Point::new(
                point.x + radius * angle.cos(),
                point.y + radius * angle.sin(),
            );
            if obstacles.is_free(candidate) {
                let travel = obstacles.travel_distance(from, candidate);
                if travel < best.1 {
                    best = (candidate, travel);
                }
            }
        }
    }
    best.0
}

/// The nearest point of the annulus `R_m(point)` to `from`.
pub fn nearest_in_annulus(from: Point, point: Point, reach: Annulus) -> Point {
    let distance = from.distance(point);
    if reach.contains_distance(distance) {
        return from;
    }
    let (dx, dy) = if distance > 0.0 {
        ((from.x - point.x) / distance, (from.y - point.y) / distance)
    } else {
        (1.0, 0.0)
    };
    let radius = distance.clamp(reach.inner, reach.outer);
    Point::new(point.x + radius * dx, point.y + radius * dy)
}

/// Draws of each target's prior used to evaluate Naive-CAPM's expected
/// energy (fixed, seeded: the baseline is deterministic).
pub const NAIVE_PRIOR_SAMPLES: usize = 4096;
/// Radii per target at which Naive-CAPM's expected cost is tabulated.
pub const NAIVE_RADIUS_STEPS: usize = 512;
/// Angles per radius of the polar pose grid of an anisotropic prior.
pub const NAIVE_ANGLE_STEPS: usize = 64;

/// Naive-CAPM, the paper's baseline, made precise: targets are handled one
/// at a time, always the unflamed one whose TROI centre is closest to the
/// robot (ties to the lowest index). For it the robot goes to the single
/// base pose `x_b` minimising the expected energy of that target alone,
///
/// ```text
/// 1 + gamma |x - x_b| + P(miss) + gamma E[ dist(x_b, R_m(X)) ; miss ],
/// ```
///
/// where a miss is `X` outside reach of `x_b` (then one more stop goes to the
/// nearest pose of `R_m(X)`); it observes that target only, flames it if in
/// reach, otherwise makes that one extra stop and flames it. One planning
/// iteration per target. The expectation is taken over
/// [`NAIVE_PRIOR_SAMPLES`] fixed draws of the prior; candidate poses lie on
/// the ray from the TROI centre towards the robot (optimal by symmetry for
/// an isotropic prior), at [`NAIVE_RADIUS_STEPS`] radii, or for an
/// anisotropic prior on a polar grid of [`NAIVE_ANGLE_STEPS`] angles.
///
/// The expected miss costs are tabulated relative to the TROI centre: the
/// draws of target `i` are offsets from its centre (seeded by `i` on
/// [`Stream::NaivePrior`]), so the table of a target depends only on its
/// index, its prior's shape (radius and covariance), the reach annulus and
/// gamma, not on where the TROI lies. [`NaiveTables`] shares one table
/// between every target of those values, across scenes (the cycles of a
/// field, the scenes of an experiment).
#[derive(Debug, Clone)]
pub struct NaiveCapm {
    targets: Vec<NaiveTarget>,
}

#[derive(Debug, Clone)]
struct NaiveTarget {
    center: Point,
    table: Arc<NaiveTable>,
}

/// One target's candidate poses and their expected miss costs.
#[derive(Debug)]
struct NaiveTable {
    /// Candidate offsets from the centre and the expected cost of a miss
    /// there (`P(miss) + gamma E[extra; miss]`).
    candidates: Vec<(Point, f64)>,
    isotropic: bool,
}

/// What a [`NaiveTable`] depends on: the target's index (its seed), the
/// bits of its radius and covariance, of the reach annulus and of gamma.
type NaiveTableKey = [u64; 9];

/// Naive-CAPM's tables, shared between the targets (of any scenes) whose
/// table is the same (see [`NaiveCapm`]); safe to use from many threads,
/// and every table is computed once.
#[derive(Debug, Default)]
pub struct NaiveTables {
    tables: Mutex<HashMap<NaiveTableKey, Arc<OnceLock<Arc<NaiveTable>>>>>,
}

impl NaiveTables {
    /// An empty set of tables.
    pub fn new() -> NaiveTables {
        NaiveTables::default()
    }

    /// Number of distinct tables computed or being computed.
    pub fn len(&self) -> usize {
        self.tables.lock().map_or(0, |tables| tables.len())
    }

    /// Whether no table has been asked for.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The table of target `index` with prior `region`, computed on first
    /// use.
    fn table(
        &self,
        index: usize,
        region: &TargetRegion,
        reach: Annulus,
        gamma: f64,
    ) -> Arc<NaiveTable> {
        let [[xx, xy], [yx, yy]] = region.covariance;
        let key = [
            index as u64,
            region.radius.to_bits(),
            xx.to_bits(),
            xy.to_bits(),
            yx.to_bits(),
            yy.to_bits(),
            reach.inner.to_bits(),
            reach.outer.to_bits(),
            gamma.to_bits(),
        ];
        // A poisoned lock only means another thread panicked while holding
        // it; the map itself is always consistent.
        let slot = {
            let mut tables = self
                .tables
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            Arc::clone(tables.entry(key).or_default())
        };
        Arc::clone(slot.get_or_init(|| Arc::new(NaiveTable::new(index, region, reach, gamma))))
    }
}

impl NaiveTable {
    /// The table of target `index` (its seed on [`Stream::NaivePrior`])
    /// with prior `region`, relative to the region's centre.
    fn new(index: usize, region: &TargetRegion, reach: Annulus, gamma: f64) -> NaiveTable {
        let centred = TargetRegion {
            center: Point::new(0.0, 0.0),
            ..region.clone()
        };
        let mut rng = generator(Stream::NaivePrior, index as u64);
        let samples: Vec<Point> = (0..NAIVE_PRIOR_SAMPLES)
            .map(|_| sample_mpoi(&centred, &mut rng))
            .collect();
        let [[xx, xy], [_, yy]] = region.covariance;
        let isotropic = xy == 0.0 && xx == yy;
        let outer = reach.outer + region.radius;
        let angles = if isotropic { 1 } else { NAIVE_ANGLE_STEPS };
        let mut candidates = Vec::with_capacity(NAIVE_RADIUS_STEPS * angles);
        for step in 0..NAIVE_RADIUS_STEPS {
            let radius = outer * step as f64 / (NAIVE_RADIUS_STEPS - 1) as f64;
            for angle_step in 0..angles {
                let angle = 2.0 * std::f64::consts::PI * angle_step as f64 / angles as f64;
                let offset = Point::new(radius * angle.cos(), radius * angle.sin());
                let miss_cost: f64 = samples
                    .iter()
                    .map(|&point| {
                        let distance = offset.distance(point);
                        if reach.contains_distance(distance) {
                            0.0
                        } else {
                            1.0 + gamma * nearest_in_annulus(offset, point, reach).distance(offset)
                        }
                    })
                    .sum::<f64>()
                    / samples.len() as f64;
                candidates.push((offset, miss_cost));
            }
        }
        NaiveTable {
            candidates,
            isotropic,
        }
    }
}

impl NaiveCapm {
    /// Precomputes the expected miss costs of every target of a scene
    /// (tables of its own: [`NaiveCapm::with_tables`] shares them).
    pub fn new(scene: &Scene) -> NaiveCapm {
        NaiveCapm::with_tables(scene, &NaiveTables::new())
    }

    /// The expected miss costs of every target of a scene, taken from
    /// `tables` where another target (of this or another scene) has the
    /// same table, computed and added to it otherwise.
    pub fn with_tables(scene: &Scene, tables: &NaiveTables) -> NaiveCapm {
        let reach = reach_of(scene);
        let gamma = scene.planning.gamma;
        let targets = scene
            .targets
            .iter()
            .enumerate()
            .map(|(index, region)| NaiveTarget {
                center: region.center,
                table: tables.table(index, region, reach, gamma),
            })
            .collect();
        NaiveCapm { targets }
    }

    /// The pose Naive-CAPM goes to for `target` from `from`, and its
    /// expected energy for that target.
    pub fn pose(&self, target: usize, from: Point, gamma: f64) -> (Point, f64) {
        self.pose_around(target, from, gamma, &Obstacles::none())
    }

    /// [`NaiveCapm::pose`] in a field with obstacles: only candidate poses
    /// that are free base positions, each costed by its geodesic travel
    /// from `from` (exactly [`NaiveCapm::pose`] without obstacles). With no
    /// free candidate the target's centre and an infinite energy.
    pub fn pose_around(
        &self,
        target: usize,
        from: Point,
        gamma: f64,
        obstacles: &Obstacles,
    ) -> (Point, f64) {
        let entry = &self.targets[target];
        let table = &entry.table;
        let towards = from.distance(entry.center);
        let direction = if towards > 0.0 {
            (
                (from.x - entry.center.x) / towards,
                (from.y - entry.center.y) / towards,
            )
        } else {
            (1.0, 0.0)
        };
        let mut best = (entry.center, f64::INFINITY);
        for &(offset, miss_cost) in &table.candidates {
            let base = if table.isotropic {
                // The offset's radius along the ray towards the robot.
                let radius = offset.x;
                Point::new(
                    entry.center.x + radius * direction.0,
                    entry.center.y + radius * direction.1,
                )
            } else {
                Point::new(entry.center.x + offset.x, entry.center.y + offset.y)
            };
            let travel = if obstacles.is_empty() {
                from.distance(base)
            } else if obstacles.is_free(base) {
                obstacles.travel_distance(from, base)
            } else {
                continue;
            };
            let expected = 1.0 + gamma * travel + miss_cost;
            if expected < best.1 {
                best = (base, expected);
            }
        }
        best
    }
}

/// Simulates Naive-CAPM on one draw of the MPOIs.
pub fn simulate_naive(scene: &Scene, truth: &[Point], naive: &NaiveCapm) -> Outcome {
    simulate_naive_traced(scene, truth, naive).0
}

/// [`simulate_naive`], with the base poses of the run in order: the start,
/// every stop, the goal.
pub fn simulate_naive_traced(
    scene: &Scene,
    truth: &[Point],
    naive: &NaiveCapm,
) -> (Outcome, Vec<Point>) {
    let mut planning_seconds = 0.0;
    let reach = reach_of(scene);
    let gamma = scene.planning.gamma;
    let mut execution = Execution::start(scene, truth);
    let mut iterations: usize = 0;
    loop {
        let here = execution.position;
        let Some(target) = execution.unfinished().into_iter().min_by(|&a, &b| {
            here.distance(scene.targets[a].center)
                .total_cmp(&here.distance(scene.targets[b].center))
                .then(a.cmp(&b))
        }) else {
            break;
        };
        let decision = Instant::now();
        let (pose, _) = naive.pose_around(target, here, gamma, &scene.obstacles);
        planning_seconds += decision.elapsed().as_secs_f64();
        iterations += 1;
        execution.move_to(pose);
        execution.observed[target] = true;
        if !reach.contains_distance(pose.distance(truth[target])) {
            let second = nearest_free_in_annulus(pose, truth[target], reach, &scene.obstacles);
            execution.move_to(second);
        }
        execution.flame(target);
    }
    let poses = execution.trail();
    let outcome = execution.finish(gamma, iterations.saturating_sub(1), planning_seconds, false);
    (outcome, poses)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(centers: &[(f64, f64)], radius: f64) -> Scene {
        let mut text = String::from(
            "name = \"naive\"\n[field]\nmin = [0.0, 0.0]\nmax = [30.0, 1.0]\n\
             [robot]\nstart = [-0.5, 0.5]\ngoal = [30.5, 0.5]\n",
        );
        for (x, y) in centers {
            text.push_str(&format!(
                "[[targets]]\ncenter = [{x}, {y}]\nradius = {radius}\n"
            ));
        }
        Scene::from_toml(&text, std::path::Path::new("naive.rhtp")).unwrap()
    }

    #[test]
    fn naive_tables_are_shared_by_index_and_shape_across_scenes() {
        let tables = NaiveTables::new();
        let near = scene(&[(0.5, 0.5), (0.9, 0.3)], 0.2);
        let far = scene(&[(20.5, 0.6), (21.0, 0.4), (22.0, 0.5)], 0.2);
        let wider = scene(&[(5.0, 0.5)], 0.25);
        let shared_near = NaiveCapm::with_tables(&near, &tables);
        assert_eq!(tables.len(), 2);
        let shared_far = NaiveCapm::with_tables(&far, &tables);
        // Indices 0 and 1 of the same shape reuse their tables; index 2 is
        // new.
        assert_eq!(tables.len(), 3);
        assert!(Arc::ptr_eq(
            &shared_near.targets[1].table,
            &shared_far.targets[1].table
        ));
        // Another radius is another table, even at index 0.
        NaiveCapm::with_tables(&wider, &tables);
        assert_eq!(tables.len(), 4);
        // A shared table gives exactly what a table of the scene's own
        // gives.
        let own = NaiveCapm::new(&far);
        for target in 0..3 {
            let from = Point::new(19.0 + target as f64, 0.2);
            assert_eq!(
                shared_far.pose(target, from, 1.12),
                own.pose(target, from, 1.12)
            );
        }
        // And the pose relative to the centre does not depend on where the
        // TROI lies (up to the rounding of the translation).
        let (near_pose, near_cost) = shared_near.pose(1, Point::new(0.1, 0.8), 1.12);
        let (far_pose, far_cost) = shared_far.pose(1, Point::new(20.2, 0.9), 1.12);
        assert!((near_pose.x - 0.9 - (far_pose.x - 21.0)).abs() < 1e-9);
        assert!((near_pose.y - 0.3 - (far_pose.y - 0.4)).abs() < 1e-9);
        assert!((near_cost - far_cost).abs() < 1e-9);
    }
}
