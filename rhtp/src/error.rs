//! Typed errors of the planner front end.

use std::path::PathBuf;

use covertour::error::display_number;

use crate::coverage::CoverageModel;
use crate::deadline::Stage;
use crate::refinement::Refinement;

/// A scene file that cannot be used.
///
/// Every variant names the file and, where there is one, the field and the
/// offending value, so that the one-line message is enough to fix the file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SceneError {
    /// The file could not be read.
    #[error("{file}: cannot read the scene: {source}")]
    Io {
        /// The scene file.
        file: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The text is not TOML of the scene schema (syntax errors, unknown or
    /// missing keys, wrong types). The message of the TOML reader gives the
    /// line, the column and the key.
    #[error("{file}: {message}")]
    Parse {
        /// The scene file.
        file: PathBuf,
        /// What the TOML reader said, with line and column.
        message: String,
    },
    /// A field holds a value outside its domain.
    #[error("{file}: {field} = {value}: expected {expected}")]
    InvalidValue {
        /// The scene file.
        file: PathBuf,
        /// The field, as a TOML path (`targets[2].radius`).
        field: String,
        /// The value as written.
        value: String,
        /// What the field must hold.
        expected: String,
    },
    /// A target that no admissible base position can reach with a positive
    /// probability (the paper's assumption a.2 does not hold).
    #[error(
        "{file}: targets[{target}] at {center:?} cannot be reached: no base position in \
         the base area {base_min:?}..{base_max:?} lies within reach of its region of interest"
    )]
    Unreachable {
        /// The scene file.
        file: PathBuf,
        /// Index of the target in `[[targets]]`.
        target: usize,
        /// Its centre.
        center: [f64; 2],
        /// Lower corner of the base area.
        base_min: [f64; 2],
        /// Upper corner of the base area.
        base_max: [f64; 2],
    },
    /// The observation annulus does not contain every manipulation annulus
    /// of the target's region of interest (the paper's eq. (6)).
    #[error(
        "{file}: robot.observe_min/observe_max = [{observe_min}, {observe_max}] violates eq. (6) \
         for targets[{target}] (radius {radius}): it must contain [{needed_min}, {needed_max}] \
         (reach annulus widened by the radius)"
    )]
    ObservationAnnulus {
        /// The scene file.
        file: PathBuf,
        /// The first target for which the containment fails.
        target: usize,
        /// Its radius.
        radius: f64,
        /// The given inner observation radius.
        observe_min: f64,
        /// The given outer observation radius.
        observe_max: f64,
        /// The largest inner radius that satisfies eq. (6).
        needed_min: f64,
        /// The smallest outer radius that satisfies eq. (6).
        needed_max: f64,
    },
    /// The raster over the targets' base task spaces would be larger than
    /// the memory budget `planning.max_raster_cells`.
    #[error(
        "{file}: planning.resolution = {shown} needs a raster of {cells} cells, more than \
         planning.max_raster_cells = {limit}: use a coarser resolution or raise the budget",
        shown = display_number(*resolution)
    )]
    RasterTooLarge {
        /// The scene file.
        file: PathBuf,
        /// The resolution asked for.
        resolution: f64,
        /// How many cells it would need.
        cells: u64,
        /// The budget.
        limit: u64,
    },
}

/// A scene that is valid but cannot be planned.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// Even with every region selected, a target's success probability stays
    /// below delta: no plan exists under this partition.
    #[error(
        "infeasible scene: target {target} reaches at best probability {best:.4} with every region \
         selected under planning.coverage_model = \"{model}\" ({counted}), below delta = {delta} \
         (partition: {refinement}); {hint}{model_hint}",
        counted = match model {
            CoverageModel::Pose => "each region counting its least cell probability",
            CoverageModel::RegionAverage => "each region counting its average",
        },
        hint = if *refinement == Refinement::Paper {
            "try the `levels` partition or a lower delta"
        } else {
            "try a lower delta (or finer planning.levels)"
        },
        model_hint = match model {
            CoverageModel::Pose => ", or planning.coverage_model = \"region-average\"",
            CoverageModel::RegionAverage => "",
        }
    )]
    Infeasible {
        /// The target.
        target: usize,
        /// `1 - prod_j (1 - c_ij)` over all regions, with the coefficients
        /// `c_ij` of the coverage model.
        best: f64,
        /// The threshold asked for.
        delta: f64,
        /// The partition refinement that was used.
        refinement: Refinement,
        /// The coverage model that was used.
        model: CoverageModel,
    },
    /// Under [`CoverageModel::Pose`] the joint success probability of a
    /// target at the chosen poses came out below delta: the plan broke the
    /// promise it was built to keep (a bug of this crate if it ever
    /// happens; reported, never a panic).
    #[error(
        "the plan does not keep its promise: target {target} has success probability \
         {at_poses:.6} at the chosen poses, below delta = {delta} (planning.coverage_model = \
         \"pose\")"
    )]
    PromiseBroken {
        /// The target.
        target: usize,
        /// `1 - prod (1 - p_i(pose))` over the stops.
        at_poses: f64,
        /// The threshold asked for.
        delta: f64,
    },
    /// A target has no base task space cell at all (every cell was outside
    /// the base area or dropped as a sliver).
    #[error("target {target} has no region left to be reached from (refinement: {refinement})")]
    NoRegion {
        /// The target.
        target: usize,
        /// The partition refinement that was used.
        refinement: Refinement,
    },
    /// Obstacles enclose a place the plan must reach: no obstacle-free
    /// path leads to it.
    #[error("obstacles enclose {what}: no obstacle-free path leads to it from the others (check the [[obstacles]] polygons)")]
    Enclosed {
        /// What they enclose.
        what: String,
    },
    /// The instance handed to the solver was rejected (a bug of this crate
    /// if it ever happens: every value it builds is checked).
    #[error("the planning instance is invalid: {0}")]
    Model(#[from] covertour::ModelError),
    /// The solver settings were rejected.
    #[error("invalid solver settings: {0}")]
    Settings(#[from] covertour::settings::SettingsError),
    /// The solver stopped at a limit without a plan.
    #[error(
        "the solver stopped ({status}{limit}) without finding a plan (lower bound {bound})",
        limit = time_limit
            .map(|seconds| format!(" within the time limit of {} s", display_number(seconds)))
            .unwrap_or_default(),
        bound = display_number(*bound)
    )]
    NoSolution {
        /// The solver's status.
        status: covertour::Status,
        /// The solver's lower bound on the plan's objective.
        bound: f64,
        /// The time limit of the whole request, seconds, if there was one.
        time_limit: Option<f64>,
    },
    /// The time limit of the request ran out before the solver could start.
    #[error(
        "the time limit of {shown} s ran out while building {stage}, before the solver ran: \
         no plan (raise the time limit, or use a coarser planning.resolution)",
        shown = display_number(*limit)
    )]
    TimeLimit {
        /// The stage that was running.
        stage: Stage,
        /// The limit, seconds.
        limit: f64,
    },
    /// The interrupt flag was raised before the solver could start.
    #[error("interrupted while building {stage}, before the solver ran: no plan")]
    Interrupted {
        /// The stage that was running.
        stage: Stage,
    },
    /// The raster of the request is larger than the scene's raster budget
    /// (the scene file check covers the scene's own raster; this one the
    /// raster of the beliefs actually planned for).
    #[error(
        "planning.resolution = {shown} needs a raster of {cells} cells, more than \
         planning.max_raster_cells = {limit}: use a coarser resolution or raise the budget",
        shown = display_number(*resolution)
    )]
    RasterTooLarge {
        /// The resolution.
        resolution: f64,
        /// Cells the raster would have.
        cells: u64,
        /// The budget.
        limit: u64,
    },
    /// The raster scan's distinct signatures (candidate regions, before
    /// slivers are dropped) need more memory than
    /// [`crate::partition::MAX_SIGNATURE_BYTES`].
    #[error(
        "the partition's candidate regions (distinct signatures of {targets} targets) need more \
         than {budget} bytes ({limit} of them, {bytes} bytes each on average) at \
         planning.resolution = {shown}: use a coarser planning.resolution or fewer targets",
        shown = display_number(*resolution)
    )]
    TooManySignatures {
        /// The memory budget, bytes ([`crate::partition::MAX_SIGNATURE_BYTES`]).
        budget: u64,
        /// Candidate regions counted when the budget ran out.
        limit: usize,
        /// Targets planned for.
        targets: usize,
        /// Bytes one candidate region cost on average.
        bytes: usize,
        /// The resolution.
        resolution: f64,
    },
    /// More regions are kept than the solver accepts nodes (less the start
    /// and the goal); refused before the distance matrix is allocated.
    #[error(
        "the partition has {regions} regions at planning.resolution = {shown_resolution} and \
         planning.min_region_area = {shown_area}, more than the solver's {limit} \
         (covertour::model::MAX_NODES less start and goal): raise planning.min_region_area or \
         use a coarser planning.resolution",
        shown_resolution = display_number(*resolution),
        shown_area = display_number(*min_region_area)
    )]
    TooManyRegions {
        /// Regions kept.
        regions: usize,
        /// The most regions an instance can hold.
        limit: usize,
        /// The resolution.
        resolution: f64,
        /// The sliver area.
        min_region_area: f64,
    },
}

/// Parameters of a generated field that cannot be used
/// ([`crate::field::generate_field`]).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FieldError {
    /// A parameter outside its domain.
    #[error("--{parameter} {shown}: expected {expected}", shown = display_number(*value))]
    InvalidParameter {
        /// The parameter's name on the command line (`length`, `width`,
        /// `density`).
        parameter: &'static str,
        /// The value given.
        value: f64,
        /// What it must be.
        expected: String,
    },
    /// The field would hold more weeds than a scene file may.
    #[error(
        "a field of {length} m x {width} m at {density} weeds per square metre holds about \
         {mean} weeds, more than the {limit} a scene file may hold",
        length = display_number(*length),
        width = display_number(*width),
        density = display_number(*density),
        mean = display_number(*mean)
    )]
    TooManyWeeds {
        /// Row length, metres.
        length: f64,
        /// Row width, metres.
        width: f64,
        /// Weeds per square metre.
        density: f64,
        /// The expected number of weeds.
        mean: f64,
        /// [`crate::field::MAX_FIELD_WEEDS`].
        limit: usize,
    },
}

/// Why the camera-view study ([`crate::view`]) cannot be set up.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ViewStudyError {
    /// A list of the sweep is empty or repeats a value.
    #[error("--{parameter} {value}: expected {expected}")]
    InvalidList {
        /// The option's name on the command line (`views`, `densities`).
        parameter: &'static str,
        /// The list given, comma-separated.
        value: String,
        /// What it must be.
        expected: String,
    },
    /// A row of the study cannot be generated (its length, say).
    #[error(transparent)]
    Field(#[from] FieldError),
    /// A row with one of the study's cameras is not a valid field scene (a
    /// view shorter than the reach annulus, say); the error names the view
    /// length and the density in place of a file.
    #[error(transparent)]
    Scene(#[from] SceneError),
}

/// A `--shard K/N` that cannot be used, or shard files that cannot be
/// merged ([`crate::shard`]).
///
/// Every variant names the option or the file and, where there is one, the
/// field and the offending value, in one line.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ShardError {
    /// `--shard` is not `K/N` with whole numbers `1 <= K <= N`.
    #[error(
        "--shard {value}: expected K/N with whole numbers 1 <= K <= N (K counts from 1, as \
         Slurm's --array=1-N and GNU parallel's {{#}} do)"
    )]
    Spec {
        /// The value given.
        value: String,
    },
    /// No shard file to merge.
    #[error("no shard files to merge")]
    NoShards,
    /// A shard file of another format (or version).
    #[error("{file}: format = \"{found}\": expected \"{expected}\"")]
    Format {
        /// The shard file.
        file: PathBuf,
        /// The format it names.
        found: String,
        /// [`crate::shard::SHARD_FORMAT`].
        expected: &'static str,
    },
    /// A shard file whose `shard` is not `1 <= K <= N`.
    #[error("{file}: shard = {index}/{count}: expected 1 <= K <= N")]
    BadShard {
        /// The shard file.
        file: PathBuf,
        /// Its `K`.
        index: usize,
        /// Its `N`.
        count: usize,
    },
    /// A shard file that disagrees with the first one on a parameter of
    /// the run (the kind of run, the shard count, the scene, the seed...).
    #[error(
        "{file}: {field} = {value}, but {first} has {field} = {expected}: the shards are not of \
         one run"
    )]
    Mismatch {
        /// The shard file.
        file: PathBuf,
        /// The field.
        field: &'static str,
        /// Its value in this file.
        value: String,
        /// The first shard file.
        first: PathBuf,
        /// Its value in the first file.
        expected: String,
    },
    /// Two shard files hold the same shard.
    #[error("{file}: shard = {index}/{count} again (also {other}): give every shard once")]
    Duplicate {
        /// The second file with the shard.
        file: PathBuf,
        /// The shard's `K`.
        index: usize,
        /// `N`.
        count: usize,
        /// The first file with the shard.
        other: PathBuf,
    },
    /// Shards of `1..=N` are missing.
    #[error(
        "{first}: shard {missing} of {count} missing: merge needs every shard K of 1..={count} \
         exactly once"
    )]
    Missing {
        /// The first shard file.
        first: PathBuf,
        /// The missing `K`s, comma-separated.
        missing: String,
        /// `N`.
        count: usize,
    },
    /// A run record outside the shard's pairs, or a second record of one
    /// pair and planner.
    #[error("{file}: {list}[{record}].{field} = {value}: expected {expected}")]
    Record {
        /// The shard file.
        file: PathBuf,
        /// The list of records (`runs`, `records`).
        list: &'static str,
        /// The record's index in it.
        record: usize,
        /// The field.
        field: &'static str,
        /// Its value.
        value: String,
        /// What it must be.
        expected: String,
    },
    /// The scene embedded in a field shard cannot be read.
    #[error(transparent)]
    Scene(#[from] SceneError),
}
