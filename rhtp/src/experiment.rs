//! The paper's Section V experiments: an instance set like its own, RHTP
//! against Naive-CAPM on common random numbers, summaries and plots.
//!
//! **Instance set.** The paper's field images are not public, so scenes are
//! generated: a 1 m x 1 m field with `n` weeds for densities 1 to 7 per
//! square metre, 50 scenes in all with 15 at density 5 (5 scenes at density
//! 1, 6 at each other density). Weeds follow a Thomas cluster process along
//! the crop row: `ceil(n / 3)` patch centres, uniform along the row and
//! normal (sd [`ROW_SPREAD`]) across it, each weed at a normal offset (sd
//! [`PATCH_SPREAD`]) from a uniformly chosen centre, redrawn until it falls
//! inside the field. Weeds grow in patches (seed rain and soil seed banks
//! are clumped), which is what a Thomas process models, and the row
//! concentrates them around the planting line. Every TROI of the density
//! sweep has radius [`DENSITY_SWEEP_RADIUS`]; the radius sweep takes the 15
//! density-5 scenes at radii 0.15, 0.20, 0.25 and 0.30 m.
//!
//! **Runs.** For every scene and sample the true MPOIs are drawn once from a
//! seed that depends only on the experiment seed, the scene index and the
//! sample index ([`run_seed`], on the simulation's own PCG stream of
//! [`crate::random`]), and both planners run on that same draw. Results do
//! not depend on the number of threads. The scenes themselves were drawn
//! once, by [`generate_scene`], and are shipped.

use plotters::prelude::*;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::draw::DrawError;
use crate::error::PlanError;
use crate::geometry::Point;
use crate::plan::{plan_scene, Plan};
use crate::random::{mix, normal_pair, uniform, Pcg64, Rng};
use crate::refinement::Refinement;
use crate::scene::{Field, Planning, Robot, Scene, TargetRegion};
use crate::shard::Shard;
use crate::simulate::{
    sample_mpois, simulate_naive_traced, simulate_rhtp_traced, NaiveCapm, NaiveTables, Outcome,
    SimulationSettings,
};

/// Spread of patch centres across the row, metres.
pub const ROW_SPREAD: f64 = 0.15;
/// Spread of weeds around their patch centre, metres.
pub const PATCH_SPREAD: f64 = 0.10;
/// TROI radius of the density sweep, metres.
pub const DENSITY_SWEEP_RADIUS: f64 = 0.20;
/// TROI radii of the radius sweep, metres.
pub const RADIUS_SWEEP: [f64; 4] = [0.15, 0.20, 0.25, 0.30];

/// A scene's weed density, weeds per square metre of its field, rounded
/// (the density an experiment scene is filed under).
pub fn scene_density(scene: &Scene) -> usize {
    let field = &scene.field;
    let area = (field.max.x - field.min.x) * (field.max.y - field.min.y);
    (scene.targets.len() as f64 / area).round() as usize
}

/// The scenes of the Fig. 6 radius sweep: each of `base` (the density-5
/// scenes) at every radius of [`RADIUS_SWEEP`], named `NAME-rR.RR`, with the
/// paper's prior `r I` for each target.
pub fn radius_sweep(base: &[ExperimentScene]) -> Vec<ExperimentScene> {
    let mut scenes = Vec::with_capacity(RADIUS_SWEEP.len() * base.len());
    for radius in RADIUS_SWEEP {
        for entry in base {
            let mut scene = entry.scene.clone();
            scene.name = format!("{}-r{:.2}", scene.name, radius);
            for target in &mut scene.targets {
                target.radius = radius;
                target.covariance = [[radius, 0.0], [0.0, radius]];
            }
            scenes.push(ExperimentScene { scene, density: 5 });
        }
    }
    scenes
}
/// Raster resolution of the experiment scenes, metres: twice the planner's
/// default, for speed (the convergence test bounds the difference).
pub const EXPERIMENT_RESOLUTION: f64 = 0.02;
/// Scenes per density, densities 1 to 7.
pub const SCENES_PER_DENSITY: [usize; 7] = [5, 6, 6, 6, 15, 6, 6];

/// The random bits of the scene generator: covertour's splitmix64
/// instance-generator stream ([`covertour::generate::Rng`]), which drew the
/// shipped instance set `instances/experiments`. It is kept (and not moved to
/// [`crate::random`] with the simulation) so that [`density_scenes`] stays
/// exactly that set: the reference exports, the solver benchmarks and the
/// peer comparisons of the README are measured on those very scenes.
struct SceneBits(covertour::generate::Rng);

impl rand_pcg::rand_core::TryRng for SceneBits {
    type Error = std::convert::Infallible;

    fn try_next_u32(&mut self) -> Result<u32, Self::Error> {
        Ok(self.0.next() as u32)
    }

    fn try_next_u64(&mut self) -> Result<u64, Self::Error> {
        Ok(self.0.next())
    }

    fn try_fill_bytes(&mut self, destination: &mut [u8]) -> Result<(), Self::Error> {
        for chunk in destination.chunks_mut(8) {
            let bytes = self.0.next().to_le_bytes();
            chunk.copy_from_slice(&bytes[..chunk.len()]);
        }
        Ok(())
    }
}

/// The seed of one run.
pub fn run_seed(experiment_seed: u64, scene: usize, sample: usize) -> u64 {
    mix(mix(experiment_seed ^ mix(scene as u64)) ^ sample as u64)
}

/// The random numbers a scene generator needs: the bits of a `rand_core`
/// generator and a uniform index below a bound.
pub trait SceneRandom: Rng {
    /// A uniformly distributed index in `0..bound` (`bound >= 1`).
    fn below(&mut self, bound: usize) -> usize;
}

impl SceneRandom for SceneBits {
    fn below(&mut self, bound: usize) -> usize {
        self.0.below(bound)
    }
}

impl SceneRandom for Pcg64 {
    /// The high 64 bits of the next 64 random bits times `bound` (Lemire's
    /// multiply-shift: no division, a bias below `bound / 2^64`).
    fn below(&mut self, bound: usize) -> usize {
        ((u128::from(self.next_u64()) * bound as u128) >> 64) as usize
    }
}

/// The Thomas cluster process of the generated scenes along a crop row
/// that runs along `x` through the middle of `field`: `ceil(count / 3)`
/// (at least one) patch centres, uniform along the row and normal (sd
/// [`ROW_SPREAD`]) across it about its middle line, each redrawn until it
/// falls inside the field; then `count` weeds, each at a normal offset (sd
/// [`PATCH_SPREAD`]) from a uniformly chosen patch centre, rounded to the
/// millimetre and redrawn until it falls inside the field.
///
/// On the unit field with [`generate_scene`]'s bits it draws exactly the
/// shipped experiment scenes; [`crate::field`] draws long rows with it.
pub fn thomas_process<R: SceneRandom + ?Sized>(
    rng: &mut R,
    field: Field,
    count: usize,
) -> Vec<Point> {
    let inside = |point: Point| {
        point.x >= field.min.x
            && point.x <= field.max.x
            && point.y >= field.min.y
            && point.y <= field.max.y
    };
    let length = field.max.x - field.min.x;
    let middle = 0.5 * (field.min.y + field.max.y);
    let patches: Vec<Point> = (0..count.div_ceil(3).max(1))
        .map(|_| loop {
            let across = normal_pair(rng).0;
            let point = Point::new(
                field.min.x + length * uniform(rng),
                middle + ROW_SPREAD * across,
            );
            if inside(point) {
                break point;
            }
        })
        .collect();
    (0..count)
        .map(|_| {
            let patch = patches[rng.below(patches.len())];
            loop {
                let (dx, dy) = normal_pair(rng);
                let point = Point::new(
                    round_mm(patch.x + PATCH_SPREAD * dx),
                    round_mm(patch.y + PATCH_SPREAD * dy),
                );
                if inside(point) {
                    break point;
                }
            }
        })
        .collect()
}

/// A generated scene: `count` weeds in a 1 m x 1 m field (the
/// [`thomas_process`] along the row), TROI radius `radius`, the project's
/// robot defaults.
pub fn generate_scene(name: &str, count: usize, radius: f64, seed: u64) -> Scene {
    let mut rng = SceneBits(covertour::generate::Rng::new(mix(seed)));
    let field = Field::single(Point::new(0.0, 0.0), Point::new(1.0, 1.0));
    let targets = thomas_process(&mut rng, field, count)
        .into_iter()
        .map(|center| TargetRegion {
            center,
            radius,
            covariance: [[radius, 0.0], [0.0, radius]],
            label: None,
        })
        .collect();
    let delta = crate::scene::DEFAULT_DELTA;
    Scene {
        name: name.to_string(),
        field,
        robot: Robot {
            start: Point::new(-crate::scene::DEFAULT_END_OFFSET, 0.5),
            goal: Point::new(1.0 + crate::scene::DEFAULT_END_OFFSET, 0.5),
            reach_min: crate::scene::DEFAULT_REACH_MIN,
            reach_max: crate::scene::DEFAULT_REACH_MAX,
            observe: None,
            base_area: None,
        },
        planning: Planning {
            gamma: crate::scene::DEFAULT_GAMMA,
            delta,
            resolution: EXPERIMENT_RESOLUTION,
            refinement: Refinement::Levels,
            coverage_model: crate::coverage::CoverageModel::default(),
            levels: vec![delta],
            min_region_area: crate::scene::DEFAULT_MIN_REGION_AREA,
            max_raster_cells: crate::scene::DEFAULT_MAX_RASTER_CELLS,
        },
        camera: None,
        targets,
        obstacles: crate::obstacles::Obstacles::none(),
    }
}

/// `value` rounded to the millimetre (scene coordinates are written so).
pub fn round_mm(value: f64) -> f64 {
    (value * 1000.0).round() / 1000.0
}

/// The 50 scenes of the density sweep: `(file stem, density, scene)`.
pub fn density_scenes() -> Vec<(String, usize, Scene)> {
    let mut scenes = Vec::new();
    for (index, &count) in SCENES_PER_DENSITY.iter().enumerate() {
        let density = index + 1;
        for replicate in 0..count {
            let name = format!("density-{density}-{:02}", replicate + 1);
            let seed = (density * 100 + replicate) as u64;
            let scene = generate_scene(&name, density, DENSITY_SWEEP_RADIUS, seed);
            scenes.push((name, density, scene));
        }
    }
    scenes
}

/// The planners an experiment compares.
///
/// Written (serde, [`std::fmt::Display`], the CSV files) as `rhtp` and
/// `naive-capm`; ordered RHTP first, the order of the summaries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Planner {
    /// RHTP: the planner of this crate ([`crate::plan`]), replanning as
    /// [`crate::simulate::simulate_rhtp`] runs it.
    Rhtp,
    /// The paper's baseline, [`NaiveCapm`].
    NaiveCapm,
}

impl Planner {
    /// The name in the output files: `rhtp` or `naive-capm`.
    pub fn name(self) -> &'static str {
        match self {
            Planner::Rhtp => "rhtp",
            Planner::NaiveCapm => "naive-capm",
        }
    }

    /// The name in a figure's legend: `RHTP` or `Naive-CAPM`.
    pub fn legend(self) -> &'static str {
        match self {
            Planner::Rhtp => "RHTP",
            Planner::NaiveCapm => "Naive-CAPM",
        }
    }
}

impl std::fmt::Display for Planner {
    fn fmt(&self, formatter: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        formatter.write_str(self.name())
    }
}

/// How one planner's run on one draw ended.
///
/// Written (serde, [`std::fmt::Display`], the CSV files) in kebab case:
/// `ok`, `capped`, `infeasible`, `replan-infeasible`, `no-plan`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RunStatus {
    /// Every target was flamed.
    Ok,
    /// The run hit [`SimulationSettings::max_plans`] (reported, never
    /// silently cut).
    Capped,
    /// RHTP could not plan the scene at all.
    Infeasible,
    /// A replan during the run found no plan.
    ReplanInfeasible,
    /// A limit (the solver's time limit, the planning deadline) stopped
    /// the initial plan or a replan before it had any route: not a proof
    /// that the scene cannot be planned.
    NoPlan,
}

impl RunStatus {
    /// The status of a run whose initial plan (`replan` false) or a replan
    /// failed with `error`: [`RunStatus::NoPlan`] when a limit stopped it,
    /// else infeasible.
    pub fn of_plan_error(error: &PlanError, replan: bool) -> RunStatus {
        match error {
            PlanError::NoSolution { .. }
            | PlanError::TimeLimit { .. }
            | PlanError::Interrupted { .. } => RunStatus::NoPlan,
            _ if replan => RunStatus::ReplanInfeasible,
            _ => RunStatus::Infeasible,
        }
    }
}

impl RunStatus {
    /// The name in the output files.
    pub fn name(self) -> &'static str {
        match self {
            RunStatus::Ok => "ok",
            RunStatus::Capped => "capped",
            RunStatus::Infeasible => "infeasible",
            RunStatus::ReplanInfeasible => "replan-infeasible",
            RunStatus::NoPlan => "no-plan",
        }
    }
}

impl std::fmt::Display for RunStatus {
    fn fmt(&self, formatter: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        formatter.write_str(self.name())
    }
}

/// One planner's run on one draw.
#[derive(Debug, Clone, Serialize)]
pub struct RunRecord {
    /// Scene name.
    pub scene: String,
    /// Weeds per square metre.
    pub density: usize,
    /// TROI radius, metres.
    pub radius: f64,
    /// Partition refinement of RHTP.
    pub partition: Refinement,
    /// Sample index.
    pub sample: usize,
    /// The planner.
    pub planner: Planner,
    /// How the run ended.
    pub status: RunStatus,
    /// What the run measured (NaN metrics when it could not be made).
    pub outcome: Outcome,
}

/// A scene of an experiment with its sweep coordinates.
#[derive(Debug, Clone)]
pub struct ExperimentScene {
    /// The scene.
    pub scene: Scene,
    /// Its density.
    pub density: usize,
}

/// What every run of one scene shares: RHTP's plan of the scene with
/// nothing observed (the same for every draw) and Naive-CAPM's tables.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// RHTP's initial plan, or the status of its runs when there is none
    /// (infeasible, or stopped by a limit) with the planner's message. A
    /// scene without targets has no plan and needs none (the robot walks to
    /// the goal).
    pub initial: Result<Option<Plan>, (RunStatus, String)>,
    /// Naive-CAPM's precomputed expected costs.
    pub naive: NaiveCapm,
}

/// Prepares the scenes that `pairs` (`(scene index, sample index)`) use,
/// in parallel on the current rayon pool; the others are `None` (a shard
/// plans only the scenes of its own pairs).
pub fn prepare(
    scenes: &[ExperimentScene],
    pairs: &[(usize, usize)],
    settings: &SimulationSettings,
) -> Vec<Option<Prepared>> {
    prepare_reporting(scenes, pairs, settings, &|| {})
}

/// The number of scenes that [`prepare`] prepares for `pairs` (sorted by
/// scene, as [`experiment_pairs`] and its chunks are): one item each of
/// [`prepare_reporting`]'s progress.
pub fn scenes_of(pairs: &[(usize, usize)]) -> usize {
    let mut scenes: Vec<usize> = pairs.iter().map(|&(scene, _)| scene).collect();
    scenes.dedup();
    scenes.len()
}

/// [`prepare`], calling `progress` once per scene prepared.
pub fn prepare_reporting(
    scenes: &[ExperimentScene],
    pairs: &[(usize, usize)],
    settings: &SimulationSettings,
    progress: &(dyn Fn() + Sync),
) -> Vec<Option<Prepared>> {
    let mut used = vec![false; scenes.len()];
    for &(scene, _) in pairs {
        if let Some(slot) = used.get_mut(scene) {
            *slot = true;
        }
    }
    let naive_tables = NaiveTables::new();
    scenes
        .par_iter()
        .zip(used)
        .map(|(entry, used)| {
            used.then(|| {
                let prepared = Prepared {
                    initial: if entry.scene.targets.is_empty() {
                        Ok(None)
                    } else {
                        plan_scene(&entry.scene, &settings.solver)
                            .map(Some)
                            .map_err(|error| {
                                (RunStatus::of_plan_error(&error, false), error.to_string())
                            })
                    },
                    naive: NaiveCapm::with_tables(&entry.scene, &naive_tables),
                };
                progress();
                prepared
            })
        })
        .collect()
}

impl Prepared {
    /// Seconds of the initial plan a run of `planner` on this scene
    /// shares with the scene's other runs: RHTP's plan of the scene with
    /// nothing observed, made once by [`prepare`] (0 without one, and for
    /// Naive-CAPM, whose decisions are all in its runs).
    pub fn initial_seconds(&self, planner: Planner) -> f64 {
        match (&self.initial, planner) {
            (Ok(Some(plan)), Planner::Rhtp) => plan.times.total(),
            _ => 0.0,
        }
    }
}

/// The index of every scene by its name (the names of an experiment's
/// scenes are unique), to put a [`RunRecord`] back with its scene.
pub fn scene_indices(scenes: &[ExperimentScene]) -> std::collections::HashMap<&str, usize> {
    scenes
        .iter()
        .enumerate()
        .map(|(index, entry)| (entry.scene.name.as_str(), index))
        .collect()
}

/// The `(scene index, sample index)` pairs of an experiment on `scenes`
/// scenes with `samples` draws each, scene by scene: the order of the
/// records of [`run`], and the order a [`Shard`] cuts into chunks.
pub fn experiment_pairs(scenes: usize, samples: usize) -> Vec<(usize, usize)> {
    (0..scenes)
        .flat_map(|scene| (0..samples).map(move |sample| (scene, sample)))
        .collect()
}

/// Runs both planners on `samples` draws of every scene: [`run_shard`] of
/// [`Shard::WHOLE`].
pub fn run(
    scenes: &[ExperimentScene],
    samples: usize,
    seed: u64,
    settings: &SimulationSettings,
    progress: &(dyn Fn() + Sync),
) -> Vec<RunRecord> {
    run_shard(scenes, samples, seed, Shard::WHOLE, settings, progress)
}

/// Runs both planners on the `shard`'s contiguous chunk of the
/// [`experiment_pairs`] of `scenes` and `samples` ([`Shard::WHOLE`] for
/// all of them); only the scenes of those pairs are planned. `progress`
/// is called once per finished (scene, sample) pair. When the solver
/// settings carry an [`covertour::settings::Interrupt`] and it is raised, no
/// new pair starts and pairs finishing after it are dropped: the records
/// returned are complete runs only. The records of the shards `1..=N`, one
/// after another, are the records of the whole run.
pub fn run_shard(
    scenes: &[ExperimentScene],
    samples: usize,
    seed: u64,
    shard: Shard,
    settings: &SimulationSettings,
    progress: &(dyn Fn() + Sync),
) -> Vec<RunRecord> {
    run_shard_prepared(scenes, samples, seed, shard, settings, &|| {}, progress).0
}

/// [`run_shard`], with what [`prepare`] made for the shard's scenes (the
/// initial plans, whose time a caller may count with the runs:
/// [`Prepared::initial_seconds`]); `planned` is called once per scene
/// prepared ([`scenes_of`] the shard's pairs), before the pairs run.
pub fn run_shard_prepared(
    scenes: &[ExperimentScene],
    samples: usize,
    seed: u64,
    shard: Shard,
    settings: &SimulationSettings,
    planned: &(dyn Fn() + Sync),
    progress: &(dyn Fn() + Sync),
) -> (Vec<RunRecord>, Vec<Option<Prepared>>) {
    let pairs = experiment_pairs(scenes.len(), samples);
    let pairs = &pairs[shard.chunk(pairs.len())];
    let prepared = prepare_reporting(scenes, pairs, settings, planned);
    let (records, _) = run_pairs(scenes, &prepared, pairs, seed, settings, progress, None);
    (records, prepared)
}

/// The base poses of one planner's run of one scene on one draw, in order:
/// the start, every stop, the goal.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trail {
    /// The scene's index.
    pub scene: usize,
    /// The sample.
    pub sample: usize,
    /// The planner.
    pub planner: Planner,
    /// The poses.
    pub poses: Vec<Point>,
}

/// Runs both planners on the given `(scene index, sample index)` pairs, in
/// parallel on the current rayon pool, as [`run_shard`] does; `prepared` is
/// [`prepare`]'s answer for `scenes` and these pairs (a pair whose scene
/// was not prepared is skipped). The records come in the order of the
/// pairs (RHTP, then Naive-CAPM, for each), so that the caller's order
/// decides which pairs an interrupt leaves complete. With `traced`, the
/// [`Trail`]s of both planners' runs of that sample come too, for the
/// pairs that are kept, in their order.
pub fn run_pairs(
    scenes: &[ExperimentScene],
    prepared: &[Option<Prepared>],
    pairs: &[(usize, usize)],
    seed: u64,
    settings: &SimulationSettings,
    progress: &(dyn Fn() + Sync),
    traced: Option<usize>,
) -> (Vec<RunRecord>, Vec<Trail>) {
    let interrupted = || {
        settings
            .solver
            .interrupt
            .as_ref()
            .is_some_and(|interrupt| interrupt.is_raised())
    };
    pairs
        .par_iter()
        .filter_map(|&(index, sample)| {
            if interrupted() {
                return None;
            }
            let (entry, prepared) = (scenes.get(index)?, prepared.get(index)?.as_ref()?);
            let scene = &entry.scene;
            let truth = sample_mpois(scene, run_seed(seed, index, sample));
            let record =
                |planner: Planner, status: RunStatus, outcome: Option<&Outcome>| RunRecord {
                    scene: scene.name.clone(),
                    density: entry.density,
                    radius: scene
                        .targets
                        .first()
                        .map_or(f64::NAN, |target| target.radius),
                    partition: scene.planning.refinement,
                    sample,
                    planner,
                    status,
                    outcome: outcome
                        .cloned()
                        .unwrap_or_else(|| Outcome::missing(scene.targets.len())),
                };
            let trail = |planner: Planner, poses: Vec<Point>| Trail {
                scene: index,
                sample,
                planner,
                poses,
            };
            let (rhtp, rhtp_trail) = match &prepared.initial {
                Ok(initial) => {
                    match simulate_rhtp_traced(scene, &truth, initial.as_ref(), settings) {
                        Ok((outcome, poses)) => {
                            let status = if outcome.capped {
                                RunStatus::Capped
                            } else {
                                RunStatus::Ok
                            };
                            (
                                record(Planner::Rhtp, status, Some(&outcome)),
                                Some(trail(Planner::Rhtp, poses)),
                            )
                        }
                        Err(error) => (
                            record(Planner::Rhtp, RunStatus::of_plan_error(&error, true), None),
                            None,
                        ),
                    }
                }
                Err((status, _)) => (record(Planner::Rhtp, *status, None), None),
            };
            let (naive, naive_poses) = simulate_naive_traced(scene, &truth, &prepared.naive);
            progress();
            let trails: Vec<Trail> = if traced == Some(sample) {
                rhtp_trail
                    .into_iter()
                    .chain(std::iter::once(trail(Planner::NaiveCapm, naive_poses)))
                    .collect()
            } else {
                Vec::new()
            };
            // A pair that finished after an interrupt may hold a plan the
            // solver stopped early: it is left out, so every record kept is
            // a complete, regular run.
            (!interrupted()).then(|| {
                (
                    [
                        rhtp,
                        record(Planner::NaiveCapm, RunStatus::Ok, Some(&naive)),
                    ],
                    trails,
                )
            })
        })
        .collect::<Vec<_>>()
        .into_iter()
        .fold(
            (Vec::new(), Vec::new()),
            |(mut records, mut trails), (pair, pair_trails)| {
                records.extend(pair);
                trails.extend(pair_trails);
                (records, trails)
            },
        )
}

/// Mean and half-width of the 95% normal interval of one metric.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Estimate {
    /// Sample mean.
    pub mean: f64,
    /// `1.96 * sd / sqrt(n)`.
    pub half_width: f64,
}

fn estimate(values: &[f64]) -> Estimate {
    let count = values.len() as f64;
    if values.is_empty() {
        return Estimate {
            mean: f64::NAN,
            half_width: f64::NAN,
        };
    }
    let mean = values.iter().sum::<f64>() / count;
    let variance = if values.len() > 1 {
        values
            .iter()
            .map(|value| (value - mean).powi(2))
            .sum::<f64>()
            / (count - 1.0)
    } else {
        0.0
    };
    Estimate {
        mean,
        half_width: 1.96 * (variance / count).sqrt(),
    }
}

/// One point of a figure: a sweep value and a planner.
#[derive(Debug, Clone, Serialize)]
pub struct SummaryRow {
    /// The sweep value (density or radius).
    pub x: f64,
    /// The planner.
    pub planner: Planner,
    /// Runs that finished (status `ok`).
    pub runs: usize,
    /// Runs on scenes the planner could not plan, or capped.
    pub failed: usize,
    /// Path length.
    pub path_length: Estimate,
    /// Stops.
    pub stops: Estimate,
    /// Energy.
    pub energy: Estimate,
    /// Replans.
    pub replans: Estimate,
}

/// The sweep of an experiment: Fig. 5 (density), Fig. 6 (radius), or
/// the camera-view study of [`crate::view`].
///
/// Written (serde, [`std::fmt::Display`], the output files) as `density`,
/// `radius` or `view`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Sweep {
    /// Metrics against weed density.
    Density,
    /// Metrics against TROI radius.
    Radius,
    /// Energy and planning time per metre of row against the camera's view
    /// length, one line per density ([`crate::view`]).
    View,
}

impl Sweep {
    /// The name: the first column of `summary.csv`, the figure's file stem.
    pub fn name(self) -> &'static str {
        match self {
            Sweep::Density => "density",
            Sweep::Radius => "radius",
            Sweep::View => "view",
        }
    }

    /// The figure's x axis label.
    pub fn label(self) -> &'static str {
        match self {
            Sweep::Density => "weeds per square metre",
            Sweep::Radius => "TROI radius (m)",
            Sweep::View => "camera view length (m)",
        }
    }

    /// A record's sweep value, for [`summarise`]; `None` for the view
    /// study, whose records are cycles of fields and are summarised per
    /// metre of row by [`crate::view::summarise`].
    pub fn value(self) -> Option<fn(&RunRecord) -> f64> {
        match self {
            Sweep::Density => Some(|record| record.density as f64),
            Sweep::Radius => Some(|record| record.radius),
            Sweep::View => None,
        }
    }
}

impl std::fmt::Display for Sweep {
    fn fmt(&self, formatter: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        formatter.write_str(self.name())
    }
}

/// Groups the records by sweep value and planner.
pub fn summarise(records: &[RunRecord], sweep: fn(&RunRecord) -> f64) -> Vec<SummaryRow> {
    let mut keys: Vec<(f64, Planner)> = records
        .iter()
        .map(|record| (sweep(record), record.planner))
        .collect();
    keys.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    keys.dedup();
    keys.into_iter()
        .map(|(x, planner)| {
            let group: Vec<&RunRecord> = records
                .iter()
                .filter(|record| sweep(record) == x && record.planner == planner)
                .collect();
            let ok: Vec<&&RunRecord> = group
                .iter()
                .filter(|record| record.status == RunStatus::Ok)
                .collect();
            let metric = |value: fn(&RunRecord) -> f64| {
                estimate(&ok.iter().map(|record| value(record)).collect::<Vec<f64>>())
            };
            SummaryRow {
                x,
                planner,
                runs: ok.len(),
                failed: group.len() - ok.len(),
                path_length: metric(|record| record.outcome.path_length),
                stops: metric(|record| record.outcome.stops as f64),
                energy: metric(|record| record.outcome.energy),
                replans: metric(|record| record.outcome.replans as f64),
            }
        })
        .collect()
}

/// CSV text of a header and rows, written by the `csv` crate: a field
/// holding a comma, a quote or a line break is quoted (a quote doubled), so
/// every line reads back with as many fields as the header.
pub fn csv_text<Row, Field>(header: &[&str], rows: impl IntoIterator<Item = Row>) -> String
where
    Row: IntoIterator<Item = Field>,
    Field: AsRef<[u8]>,
{
    // Into memory: the writer's only failures are those of the sink, and a
    // Vec does not fail.
    let mut writer = csv::Writer::from_writer(Vec::new());
    writer
        .write_record(header)
        .expect("a CSV header is written into memory");
    for row in rows {
        writer
            .write_record(row)
            .expect("a CSV record is written into memory");
    }
    let bytes = writer.into_inner().expect("a CSV buffer in memory flushes");
    // Every field came in as UTF-8 text and the writer adds only ASCII.
    String::from_utf8(bytes).expect("CSV of UTF-8 fields is UTF-8")
}

/// The header of [`records_csv`].
pub const RECORDS_HEADER: [&str; 13] = [
    "scene",
    "density",
    "radius",
    "partition",
    "sample",
    "planner",
    "status",
    "path_length",
    "stops",
    "energy",
    "replans",
    "unflamed",
    "planning_seconds",
];

/// The CSV of every run (header and one line per record).
pub fn records_csv(records: &[RunRecord]) -> String {
    csv_text(
        &RECORDS_HEADER,
        records.iter().map(|record| {
            [
                record.scene.clone(),
                record.density.to_string(),
                record.radius.to_string(),
                record.partition.to_string(),
                record.sample.to_string(),
                record.planner.to_string(),
                record.status.to_string(),
                record.outcome.path_length.to_string(),
                record.outcome.stops.to_string(),
                record.outcome.energy.to_string(),
                record.outcome.replans.to_string(),
                record.outcome.unflamed.to_string(),
                record.outcome.planning_seconds.to_string(),
            ]
        }),
    )
}

/// The summary as CSV; the first column is named `sweep_name`.
pub fn summary_csv(rows: &[SummaryRow], sweep_name: &str) -> String {
    let header = [
        sweep_name,
        "planner",
        "runs",
        "failed",
        "path_length",
        "path_length_ci",
        "stops",
        "stops_ci",
        "energy",
        "energy_ci",
        "replans",
        "replans_ci",
    ];
    csv_text(
        &header,
        rows.iter().map(|row| {
            let mut fields = vec![
                row.x.to_string(),
                row.planner.to_string(),
                row.runs.to_string(),
                row.failed.to_string(),
            ];
            for estimate in [row.path_length, row.stops, row.energy, row.replans] {
                fields.push(format!("{:.6}", estimate.mean));
                fields.push(format!("{:.6}", estimate.half_width));
            }
            fields
        }),
    )
}

/// The summary as a markdown table.
pub fn summary_markdown(rows: &[SummaryRow], sweep_name: &str) -> String {
    let mut text = format!(
        "| {sweep_name} | planner | runs | failed | path length (m) | stops | energy | replans |\n|---:|---|---:|---:|---:|---:|---:|---:|\n"
    );
    let cell = |estimate: Estimate| {
        if estimate.mean.is_finite() {
            format!("{:.3} ± {:.3}", estimate.mean, estimate.half_width)
        } else {
            "n/a".to_string()
        }
    };
    for row in rows {
        text.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} |\n",
            row.x,
            row.planner,
            row.runs,
            row.failed,
            cell(row.path_length),
            cell(row.stops),
            cell(row.energy),
            cell(row.replans)
        ));
    }
    text
}

/// Draws the four metrics against the sweep value, one line per planner
/// with 95% error bars, as an SVG (in the manner of the paper's Fig. 5-6),
/// and failures as data: a fifth panel plots the share of failed runs per
/// point with its count, a point whose mean covers only the finished runs
/// (some failed) is drawn hollow, and a point where every run failed (no
/// mean) is a cross on the x axis. The legend, with each planner's total of
/// failed runs, has the sixth panel to itself, off the data.
///
/// # Errors
/// [`DrawError`] if the drawing backend fails (it writes into memory, so
/// this is not expected).
pub fn plot_svg(rows: &[SummaryRow], sweep_label: &str, title: &str) -> Result<String, DrawError> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let error = DrawError::new;
    const PLANNERS: [(Planner, RGBColor); 2] = [(Planner::Rhtp, BLUE), (Planner::NaiveCapm, RED)];
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1200, 760)).into_drawing_area();
        root.fill(&WHITE).map_err(error)?;
        let (top, body) = root.split_vertically(40);
        top.titled(title, ("sans-serif", 22)).map_err(error)?;
        let panels = body.split_evenly((2, 3));
        type Metric = fn(&SummaryRow) -> Estimate;
        let failed_share: Metric = |row| Estimate {
            mean: 100.0 * row.failed as f64 / (row.runs + row.failed).max(1) as f64,
            half_width: 0.0,
        };
        let metrics: [(&str, Metric); 5] = [
            ("path length (m)", |row| row.path_length),
            ("stops", |row| row.stops),
            ("energy, eq. (2)", |row| row.energy),
            ("replans", |row| row.replans),
            ("failed runs (%)", failed_share),
        ];
        let x_range = padded_range(rows.iter().map(|row| row.x), 0.08, 0.01);
        for (index, (panel, (label, metric))) in panels.iter().zip(metrics).enumerate() {
            let is_failures = index == 4;
            let low = rows
                .iter()
                .map(|row| metric(row).mean - metric(row).half_width)
                .filter(|value| value.is_finite())
                .fold(f64::INFINITY, f64::min);
            let high = if is_failures {
                110.0
            } else {
                rows.iter()
                    .map(|row| metric(row).mean + metric(row).half_width)
                    .filter(|value| value.is_finite())
                    .fold(0.0, f64::max)
                    * 1.1
                    + 1e-9
            };
            // Start at zero unless the values sit in a narrow band far from
            // it (path lengths), which would flatten them.
            let low = if !is_failures && low.is_finite() && low > 0.5 * high {
                0.95 * low
            } else {
                0.0
            };
            let mut chart = ChartBuilder::on(panel)
                .margin(12)
                .x_label_area_size(36)
                .y_label_area_size(52)
                .build_cartesian_2d(x_range.clone(), low..high)
                .map_err(error)?;
            chart
                .configure_mesh()
                .x_desc(sweep_label)
                .y_desc(label)
                .draw()
                .map_err(error)?;
            for (planner, colour) in PLANNERS {
                let mine: Vec<&SummaryRow> =
                    rows.iter().filter(|row| row.planner == planner).collect();
                let series: Vec<(f64, Estimate, bool)> = mine
                    .iter()
                    .filter(|row| metric(row).mean.is_finite())
                    .map(|row| (row.x, metric(row), row.failed == 0 || is_failures))
                    .collect();
                chart
                    .draw_series(LineSeries::new(
                        series.iter().map(|&(x, estimate, _)| (x, estimate.mean)),
                        colour.stroke_width(2),
                    ))
                    .map_err(error)?;
                if is_failures {
                    // The count beside each point that has failures.
                    for row in mine.iter().filter(|row| row.failed > 0) {
                        let share = metric(row).mean;
                        chart
                            .draw_series(std::iter::once(
                                EmptyElement::at((row.x, share))
                                    + Circle::new((0, 0), 4, colour.filled())
                                    + Text::new(
                                        format!("{}/{}", row.failed, row.runs + row.failed),
                                        (0, if planner == Planner::Rhtp { -8 } else { 8 }),
                                        ("sans-serif", 12).into_font().color(&colour).pos(
                                            Pos::new(
                                                HPos::Center,
                                                if planner == Planner::Rhtp {
                                                    VPos::Bottom
                                                } else {
                                                    VPos::Top
                                                },
                                            ),
                                        ),
                                    ),
                            ))
                            .map_err(error)?;
                    }
                    continue;
                }
                chart
                    .draw_series(series.iter().map(|&(x, estimate, _)| {
                        ErrorBar::new_vertical(
                            x,
                            estimate.mean - estimate.half_width,
                            estimate.mean,
                            estimate.mean + estimate.half_width,
                            colour.filled(),
                            6,
                        )
                    }))
                    .map_err(error)?;
                // Means of the finished runs only: hollow.
                chart
                    .draw_series(
                        series
                            .iter()
                            .filter(|point| !point.2)
                            .map(|&(x, estimate, _)| {
                                EmptyElement::at((x, estimate.mean))
                                    + Circle::new((0, 0), 5, WHITE.filled())
                                    + Circle::new((0, 0), 5, colour.stroke_width(2))
                            }),
                    )
                    .map_err(error)?;
                // Every run failed: a cross on the x axis.
                chart
                    .draw_series(
                        mine.iter()
                            .filter(|row| !metric(row).mean.is_finite() && row.failed > 0)
                            .map(|row| Cross::new((row.x, low), 6, colour.stroke_width(2))),
                    )
                    .map_err(error)?;
            }
        }
        draw_plot_legend(&panels[5], rows, &PLANNERS).map_err(error)?;
        root.present().map_err(error)?;
    }
    Ok(svg)
}

/// The x range of a figure over the finite `values`: from the least to the
/// greatest, widened on each side by `share` of the span (at least
/// `least`); no values (an experiment interrupted before its first complete
/// run) give empty panels over a unit range.
pub fn padded_range(
    values: impl Iterator<Item = f64>,
    share: f64,
    least: f64,
) -> std::ops::Range<f64> {
    let (low, high) = values
        .filter(|value| value.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(low, high), value| {
            (low.min(value), high.max(value))
        });
    let (low, high) = if low <= high { (low, high) } else { (0.0, 1.0) };
    let pad = ((high - low) * share).max(least);
    (low - pad)..(high + pad)
}

/// The legend rows of the marks of a point with failed runs (filled: all
/// finished; hollow: some failed; a cross: all failed), `step` pixels
/// apart from `y` down, at `left`; answers the `y` below them.
///
/// # Errors
/// The drawing backend's.
pub fn draw_marks_legend<Backend: DrawingBackend>(
    area: &DrawingArea<Backend, plotters::coord::Shift>,
    left: i32,
    mut y: i32,
    step: i32,
    font: &FontDesc<'_>,
) -> Result<i32, DrawingAreaErrorKind<Backend::ErrorType>> {
    let marks: [(&str, u8); 3] = [
        ("mean ± 95% interval, every run finished", 0),
        ("mean of the finished runs only (some failed)", 1),
        ("every run failed: no mean (on the x axis)", 2),
    ];
    for (text, mark) in marks {
        let center = (left + 15, y + 8);
        match mark {
            0 => area.draw(&Circle::new(center, 4, BLACK.filled()))?,
            1 => area.draw(&Circle::new(center, 5, BLACK.stroke_width(2)))?,
            _ => area.draw(&Cross::new(center, 6, BLACK.stroke_width(2)))?,
        }
        area.draw(&Text::new(text, (left + 40, y), font.clone()))?;
        y += step;
    }
    Ok(y)
}

/// The legend panel of [`plot_svg`]: planners with their failed runs, and
/// what the marks mean.
fn draw_plot_legend<Backend: DrawingBackend>(
    area: &DrawingArea<Backend, plotters::coord::Shift>,
    rows: &[SummaryRow],
    planners: &[(Planner, RGBColor)],
) -> Result<(), DrawingAreaErrorKind<Backend::ErrorType>> {
    let font = ("sans-serif", 16).into_font();
    let (left, mut y) = (28, 40);
    area.draw(&Text::new("legend", (left, 12), font.clone()))?;
    for &(planner, colour) in planners {
        let (failed, all) = rows
            .iter()
            .filter(|row| row.planner == planner)
            .fold((0, 0), |(failed, all), row| {
                (failed + row.failed, all + row.failed + row.runs)
            });
        area.draw(&PathElement::new(
            vec![(left, y + 8), (left + 30, y + 8)],
            colour.stroke_width(2),
        ))?;
        area.draw(&Text::new(
            format!("{}: {failed} of {all} runs failed", planner.legend()),
            (left + 40, y),
            font.clone(),
        ))?;
        y += 28;
    }
    y += 8;
    let y = draw_marks_legend(area, left, y, 28, &font)?;
    area.draw(&Text::new(
        "failed: the scene could not be planned, a replan found",
        (left, y + 8),
        ("sans-serif", 14).into_font(),
    ))?;
    area.draw(&Text::new(
        "no plan, or the run hit the plan cap",
        (left, y + 26),
        ("sans-serif", 14).into_font(),
    ))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plan_stopped_by_a_limit_is_no_plan_not_infeasible() {
        let stopped = PlanError::NoSolution {
            status: covertour::Status::TimeLimit,
            bound: 1.0,
            time_limit: Some(0.1),
        };
        assert_eq!(RunStatus::of_plan_error(&stopped, false), RunStatus::NoPlan);
        assert_eq!(RunStatus::of_plan_error(&stopped, true), RunStatus::NoPlan);
        let unreachable = PlanError::NoRegion {
            target: 0,
            refinement: Refinement::Levels,
        };
        assert_eq!(
            RunStatus::of_plan_error(&unreachable, false),
            RunStatus::Infeasible
        );
        assert_eq!(
            RunStatus::of_plan_error(&unreachable, true),
            RunStatus::ReplanInfeasible
        );
        assert_eq!(RunStatus::NoPlan.to_string(), "no-plan");
    }

    fn record(scene: &str, planner: Planner, status: RunStatus) -> RunRecord {
        RunRecord {
            scene: scene.to_string(),
            density: 3,
            radius: 0.2,
            partition: Refinement::Levels,
            sample: 7,
            planner,
            status,
            outcome: Outcome::missing(3),
        }
    }

    /// Reads CSV text back: the header and the records, each as strings.
    fn read(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
        let mut reader = csv::Reader::from_reader(text.as_bytes());
        let header = reader
            .headers()
            .unwrap()
            .iter()
            .map(str::to_string)
            .collect();
        let records = reader
            .records()
            .map(|record| record.unwrap().iter().map(str::to_string).collect())
            .collect();
        (header, records)
    }

    #[test]
    fn a_scene_name_with_a_comma_and_a_quote_keeps_the_columns() {
        let name = "row 3, \"east\" end";
        let records = [
            record(name, Planner::Rhtp, RunStatus::Infeasible),
            record("plain", Planner::NaiveCapm, RunStatus::Ok),
        ];
        let text = records_csv(&records);
        // Quoted, with the quote doubled, as RFC 4180 writes it.
        assert!(
            text.contains("\"row 3, \"\"east\"\" end\",3,0.2,levels,7,rhtp,infeasible,NaN,"),
            "{text}"
        );
        let (header, rows) = read(&text);
        assert_eq!(header, RECORDS_HEADER);
        assert_eq!(rows.len(), 2);
        for row in &rows {
            assert_eq!(row.len(), header.len(), "{row:?}");
        }
        assert_eq!(rows[0][0], name);
        assert_eq!(rows[1][0], "plain");
        assert_eq!(rows[1][5], "naive-capm");

        let summary = summarise(&records, |record| record.density as f64);
        let (header, rows) = read(&summary_csv(&summary, "weeds, per m2"));
        assert_eq!(header[0], "weeds, per m2");
        assert_eq!(rows.len(), 2);
        for row in &rows {
            assert_eq!(row.len(), header.len(), "{row:?}");
        }
        // The infeasible RHTP run is counted as failed, not as a run.
        assert_eq!(
            (rows[0][1].as_str(), &rows[0][2], &rows[0][3]),
            ("rhtp", &"0".to_string(), &"1".to_string())
        );
    }
}
