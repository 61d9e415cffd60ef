//! The camera-view study (`rhtp experiment view`): what a longer camera
//! view buys in energy per metre of row, and what it costs in planning.
//!
//! **Rows.** One generated row per density ([`crate::field::generate_field`]:
//! the Thomas process along the row, 1 m wide, [`ViewStudy::row_length`]
//! long), drawn from the seed [`row_seed`] of the experiment seed and the
//! density, so that every view length sees the same weeds.
//!
//! **Cameras.** For view length `V` the camera is [`camera`]: the view is
//! `V` long and holds the row across, and when the photo is taken the
//! base stands [`DEFAULT_END_OFFSET`] before the view's near edge (the
//! offset along the row is `0.5 + V / 2`), as with the default camera of a
//! field, which is this rule at `V = 1`. With the row's start at
//! `x = -0.5` the views are `[k V, (k + 1) V)` and the regenerative points
//! `x = -0.5 + k V`. Each (density, view length) pair is a field
//! ([`ViewField`]); it is validated as a scene file is, so a view shorter
//! than the reach annulus is the scene reader's one-line error, naming the
//! view length and the density in place of the file.
//!
//! **Runs.** The cycles of every field, one after another, are the scenes
//! of one experiment ([`crate::experiment::run_shard_prepared`]): a
//! (cycle, sample) pair is one pair of the runner, with RHTP and
//! Naive-CAPM on the same draw, its seed from the experiment seed, the
//! cycle's place in that list and the sample; results do not depend on the
//! number of threads, and a shard ([`crate::shard`]) is a contiguous chunk
//! of the pairs. RHTP's initial plan of a cycle is made once and shared by
//! the cycle's samples; its seconds are added to the planning seconds of
//! each RHTP record of the cycle, so that a record holds all the planning
//! of its run.
//!
//! **Summaries** ([`summarise`]): per density, view length and planner,
//! the long-run energy per metre of row and per target, stops per metre,
//! and planning seconds per metre and per cycle, each the renewal-reward
//! ratio estimator over the (cycle, sample) pairs that finished
//! ([`crate::field::ratio_estimate`]). A run that failed (no plan within
//! the limits, infeasible, capped) is left out of the means and counted;
//! a run one of whose plans a limit stopped (best stops, not proven
//! optimal) is kept in the means and counted apart.
//!
//! The study and its results: `papers/view-length.md`.
//!
//! # References
//! Y. Xie, K. Goldberg, D. Song, "Energy-efficient planning for repetitive
//! heterogeneous tasks" (Section III: the overhead photo from the row's
//! centre line as the regenerative point of the renewal process; Section V:
//! the 1 m x 1 m workspaces of its experiments).

use std::path::Path;

use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use crate::draw::DrawError;
use crate::error::ViewStudyError;
use crate::experiment::{
    csv_text, draw_marks_legend, experiment_pairs, padded_range, run_shard_prepared, scene_indices,
    scenes_of, Estimate, ExperimentScene, Planner, RunRecord, RunStatus,
};
use crate::field::{
    cycle_columns, cycles, generate_field, ratio_estimate, Cycle, FieldPattern, FieldSpec,
    CYCLE_COLUMNS, MAX_FIELD_LENGTH,
};
use crate::random::mix;
use crate::scene::{Camera, Scene, DEFAULT_END_OFFSET};
use crate::shard::Shard;
use crate::simulate::SimulationSettings;

/// Default view lengths, metres: from the shortest view the scene reader
/// accepts with the default reach (`robot.reach_max` = 0.65 m; the issue's
/// 0.5 m is shorter than the reach annulus) to 4 m.
pub const DEFAULT_VIEW_LENGTHS: [f64; 6] = [0.65, 1.0, 1.5, 2.0, 3.0, 4.0];

/// Default densities, weeds per square metre (those of the paper's Fig. 5).
pub const DEFAULT_DENSITIES: [usize; 7] = [1, 2, 3, 4, 5, 6, 7];

/// Default row length, metres: 12 m holds 3 views of 4 m and 18.5 of
/// 0.65 m, and keeps the default study within a few minutes on 2 cores.
pub const DEFAULT_ROW_LENGTH: f64 = 12.0;

/// Default draws of each row (`--samples` of `rhtp experiment view`).
pub const DEFAULT_SAMPLES: usize = 3;

/// Default solver time limit of each plan of the study, seconds
/// (`--time-limit`): a view of 4 m at 7 weeds per square metre holds some
/// 30 weeds, whose plan is not always proven within it (at 2 s some such
/// views had no plan at all); a plan it stops keeps its best stops and is
/// counted, a run it leaves without a plan fails and is counted.
pub const DEFAULT_PLAN_SECONDS: f64 = 5.0;

/// What the study sweeps (every field of a shard file's
/// [`crate::shard::ExperimentParameters`] of the view sweep).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViewStudy {
    /// Camera view lengths, metres. Default [`DEFAULT_VIEW_LENGTHS`].
    pub view_lengths: Vec<f64>,
    /// Weeds per square metre, one row each. Default [`DEFAULT_DENSITIES`].
    pub densities: Vec<usize>,
    /// Length of every row, metres. Default [`DEFAULT_ROW_LENGTH`].
    pub row_length: f64,
}

impl Default for ViewStudy {
    fn default() -> Self {
        ViewStudy {
            view_lengths: DEFAULT_VIEW_LENGTHS.to_vec(),
            densities: DEFAULT_DENSITIES.to_vec(),
            row_length: DEFAULT_ROW_LENGTH,
        }
    }
}

impl std::fmt::Display for ViewStudy {
    /// `views 0.65,1 densities 1,7 length 12`.
    fn fmt(&self, formatter: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            formatter,
            "views {} densities {} length {}",
            list(&self.view_lengths),
            list(&self.densities),
            self.row_length
        )
    }
}

/// `values` comma-separated.
fn list<Value: std::fmt::Display>(values: &[Value]) -> String {
    values
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join(",")
}

/// The camera of view length `view_length` and width `view_width`: the
/// base stands [`DEFAULT_END_OFFSET`] before the view's near edge, on the
/// row's centre line.
pub fn camera(view_length: f64, view_width: f64) -> Camera {
    Camera {
        view_length,
        view_width,
        offset: [DEFAULT_END_OFFSET + 0.5 * view_length, 0.0],
    }
}

/// The seed of the row of `density` weeds per square metre.
pub fn row_seed(seed: u64, density: usize) -> u64 {
    mix(seed ^ mix(density as u64))
}

/// One point of the study: a row under a camera.
#[derive(Debug, Clone)]
pub struct ViewField {
    /// Weeds per square metre.
    pub density: usize,
    /// The camera's view length, metres.
    pub view_length: f64,
    /// The field scene (the row with its camera).
    pub scene: Scene,
    /// Its cycles.
    pub cycles: Vec<Cycle>,
}

impl ViewStudy {
    /// The fields of the study, density by density, view length by view
    /// length; `adjust` applies the command line's partition rule and
    /// coverage model to each row before its cameras are set.
    ///
    /// # Errors
    /// [`ViewStudyError::InvalidList`] for an empty list or a value given
    /// twice, [`ViewStudyError::Field`] for a row that cannot be generated,
    /// [`ViewStudyError::Scene`] for a field the scene reader refuses (a
    /// view shorter than the reach annulus, or over the raster budget),
    /// named `experiment view --views V --densities D` in place of a file.
    pub fn fields(
        &self,
        seed: u64,
        adjust: &dyn Fn(Scene) -> Scene,
    ) -> Result<Vec<ViewField>, ViewStudyError> {
        let invalid = |parameter: &'static str, value: String, expected: &str| {
            Err(ViewStudyError::InvalidList {
                parameter,
                value,
                expected: expected.to_string(),
            })
        };
        if let Some(&bad) = self
            .view_lengths
            .iter()
            .find(|&&view| !(view > 0.0 && view <= MAX_FIELD_LENGTH))
        {
            return invalid(
                "views",
                list(&self.view_lengths),
                &format!(
                    "view lengths in (0, {MAX_FIELD_LENGTH}] metres, not {}",
                    covertour::error::display_number(bad)
                ),
            );
        }
        let mut views = self.view_lengths.clone();
        views.sort_by(f64::total_cmp);
        if views.is_empty() || views.windows(2).any(|pair| pair[0] == pair[1]) {
            return invalid(
                "views",
                list(&self.view_lengths),
                "one or more different view lengths in metres",
            );
        }
        let mut densities = self.densities.clone();
        densities.sort_unstable();
        if densities.is_empty() || densities.windows(2).any(|pair| pair[0] == pair[1]) {
            return invalid(
                "densities",
                list(&self.densities),
                "one or more different whole numbers of weeds per square metre",
            );
        }
        let mut fields = Vec::with_capacity(self.densities.len() * self.view_lengths.len());
        for &density in &self.densities {
            let row = adjust(generate_field(&FieldSpec {
                length: self.row_length,
                width: 1.0,
                density: density as f64,
                pattern: FieldPattern::Thomas,
                seed: row_seed(seed, density),
            })?);
            let view_width = row.camera.map_or(1.0, |camera| camera.view_width);
            for &view_length in &self.view_lengths {
                let mut scene = row.clone();
                scene.name = format!("view-d{density}-v{view_length}");
                scene.camera = Some(camera(view_length, view_width));
                // Read back as a scene file is, so that every check of the
                // reader holds (and names the point of the sweep).
                let origin = format!("experiment view --views {view_length} --densities {density}");
                let scene = Scene::from_toml(&scene.to_toml(), Path::new(&origin))?;
                fields.push(ViewField {
                    density,
                    view_length,
                    cycles: cycles(&scene),
                    scene,
                });
            }
        }
        Ok(fields)
    }
}

/// The cycles of every field as the scenes of one experiment, field by
/// field and cycle by cycle (the names, `view-dD-vV/cycle-K`, are unique).
pub fn experiment_scenes(fields: &[ViewField]) -> Vec<ExperimentScene> {
    fields
        .iter()
        .flat_map(|field| {
            field.cycles.iter().map(|cycle| ExperimentScene {
                scene: cycle.scene(&field.scene),
                density: field.density,
            })
        })
        .collect()
}

/// The items `progress` of [`run_shard`] counts for `shard`: the initial
/// plans of its cycles, then its (cycle, sample) pairs.
pub fn progress_items(fields: &[ViewField], samples: usize, shard: Shard) -> usize {
    let cycles = fields.iter().map(|field| field.cycles.len()).sum();
    let pairs = experiment_pairs(cycles, samples);
    let chunk = &pairs[shard.chunk(pairs.len())];
    scenes_of(chunk) + chunk.len()
}

/// Runs the `shard`'s chunk of the study's (cycle, sample) pairs
/// ([`Shard::WHOLE`] for all), on the current rayon pool, with the
/// experiment runner's interrupt handling; `progress` is called once per
/// initial plan of a cycle (all are made first, a view of a dense row can
/// take seconds) and once per finished pair ([`progress_items`] in all).
/// The RHTP records hold their cycle's initial plan time in their planning
/// seconds (see the module documentation).
pub fn run_shard(
    fields: &[ViewField],
    samples: usize,
    seed: u64,
    shard: Shard,
    settings: &SimulationSettings,
    progress: &(dyn Fn() + Sync),
) -> Vec<RunRecord> {
    let scenes = experiment_scenes(fields);
    let (mut records, prepared) =
        run_shard_prepared(&scenes, samples, seed, shard, settings, progress, progress);
    let by_name = scene_indices(&scenes);
    for record in &mut records {
        if let Some(Some(prepared)) = by_name
            .get(record.scene.as_str())
            .map(|&index| &prepared[index])
        {
            record.outcome.planning_seconds += prepared.initial_seconds(record.planner);
        }
    }
    records
}

/// Where each record belongs: (field index, cycle) by its scene's name,
/// `None` for a record of no field of the study.
fn placement(fields: &[ViewField], records: &[RunRecord]) -> Vec<Option<(usize, usize)>> {
    let scenes = experiment_scenes(fields);
    let places: Vec<(usize, usize)> = fields
        .iter()
        .enumerate()
        .flat_map(|(index, field)| (0..field.cycles.len()).map(move |cycle| (index, cycle)))
        .collect();
    let by_name = scene_indices(&scenes);
    records
        .iter()
        .map(|record| {
            by_name
                .get(record.scene.as_str())
                .map(|&index| places[index])
        })
        .collect()
}

/// One point of the figure: a density, a view length and a planner.
#[derive(Debug, Clone, Serialize)]
pub struct ViewRow {
    /// Weeds per square metre.
    pub density: usize,
    /// The camera's view length, metres.
    pub view_length: f64,
    /// The planner.
    pub planner: Planner,
    /// Cycles of one pass of the row.
    pub cycles: usize,
    /// Weeds of the row.
    pub targets: usize,
    /// (Cycle, sample) runs that finished (status `ok`).
    pub runs: usize,
    /// Runs that did not (no plan within the limits, infeasible, capped):
    /// left out of the means.
    pub failed: usize,
    /// Finished runs with a plan that a limit stopped (its best stops, not
    /// proven optimal): kept in the means.
    pub limited_runs: usize,
    /// Plans (initial plans and replans) that a limit stopped, over the
    /// finished runs.
    pub limited_plans: usize,
    /// Energy per metre of the same cycles without weeds: one move from
    /// each regenerative point to the next, `sum (1 + gamma |goal - start|)
    /// / sum row length` (about `1 / V + gamma`), the floor that the stop
    /// at every photo sets.
    pub walk_energy_per_metre: f64,
    /// Long-run energy of eq. (2) per metre of row.
    pub energy_per_metre: Estimate,
    /// Long-run energy per target.
    pub energy_per_target: Estimate,
    /// Long-run stops per metre of row.
    pub stops_per_metre: Estimate,
    /// Planning seconds per metre of row (RHTP: initial plans and replans;
    /// Naive-CAPM: its decisions).
    pub plan_seconds_per_metre: Estimate,
    /// Planning seconds per cycle.
    pub plan_seconds_per_cycle: Estimate,
}

/// The summary of the study's records (see the module documentation): one
/// row per field and planner, in the fields' order, RHTP first.
pub fn summarise(fields: &[ViewField], records: &[RunRecord]) -> Vec<ViewRow> {
    let places = placement(fields, records);
    let mut rows = Vec::with_capacity(2 * fields.len());
    for (index, field) in fields.iter().enumerate() {
        for planner in [Planner::Rhtp, Planner::NaiveCapm] {
            let mine: Vec<(&RunRecord, &Cycle)> = records
                .iter()
                .zip(&places)
                .filter_map(|(record, place)| {
                    let (field_index, cycle) = (*place)?;
                    (field_index == index && record.planner == planner)
                        .then(|| (record, &field.cycles[cycle]))
                })
                .collect();
            let ok: Vec<&(&RunRecord, &Cycle)> = mine
                .iter()
                .filter(|(record, _)| record.status == RunStatus::Ok)
                .collect();
            let ratio = |reward: fn(&RunRecord) -> f64, length: fn(&Cycle) -> f64| {
                ratio_estimate(
                    &ok.iter()
                        .map(|(record, cycle)| (reward(record), length(cycle)))
                        .collect::<Vec<_>>(),
                )
            };
            rows.push(ViewRow {
                density: field.density,
                view_length: field.view_length,
                planner,
                cycles: field.cycles.len(),
                targets: field.scene.targets.len(),
                runs: ok.len(),
                failed: mine.len() - ok.len(),
                limited_runs: ok
                    .iter()
                    .filter(|(record, _)| record.outcome.limited_plans > 0)
                    .count(),
                limited_plans: ok
                    .iter()
                    .map(|(record, _)| record.outcome.limited_plans)
                    .sum(),
                walk_energy_per_metre: field
                    .cycles
                    .iter()
                    .map(|cycle| {
                        1.0 + field.scene.planning.gamma * cycle.start.distance(cycle.goal)
                    })
                    .sum::<f64>()
                    / field
                        .cycles
                        .iter()
                        .map(|cycle| cycle.row_length)
                        .sum::<f64>(),
                energy_per_metre: ratio(|record| record.outcome.energy, |cycle| cycle.row_length),
                energy_per_target: ratio(
                    |record| record.outcome.energy,
                    |cycle| cycle.targets.len() as f64,
                ),
                stops_per_metre: ratio(
                    |record| record.outcome.stops as f64,
                    |cycle| cycle.row_length,
                ),
                plan_seconds_per_metre: ratio(
                    |record| record.outcome.planning_seconds,
                    |cycle| cycle.row_length,
                ),
                plan_seconds_per_cycle: ratio(|record| record.outcome.planning_seconds, |_| 1.0),
            });
        }
    }
    rows
}

/// Every run as CSV: one line per (density, view length, cycle, sample,
/// planner), in the records' order. Timing is the last column.
pub fn runs_csv(fields: &[ViewField], records: &[RunRecord]) -> String {
    let places = placement(fields, records);
    let header: Vec<&str> = [
        "density",
        "view_length",
        "cycle",
        "sample",
        "planner",
        "status",
    ]
    .into_iter()
    .chain(CYCLE_COLUMNS)
    .chain(["planning_seconds"])
    .collect();
    csv_text(
        &header,
        records.iter().zip(places).filter_map(|(record, place)| {
            let (field_index, cycle_index) = place?;
            let (field, cycle) = (
                &fields[field_index],
                &fields[field_index].cycles[cycle_index],
            );
            let key = [
                field.density.to_string(),
                field.view_length.to_string(),
                cycle_index.to_string(),
                record.sample.to_string(),
                record.planner.to_string(),
                record.status.to_string(),
            ];
            Some(
                key.into_iter()
                    .chain(cycle_columns(cycle, &record.outcome))
                    .chain([record.outcome.planning_seconds.to_string()])
                    .collect::<Vec<String>>(),
            )
        }),
    )
}

/// The summary as CSV, one line per row of [`summarise`]; the timing
/// columns (`plan_seconds_*`) come last.
pub fn summary_csv(rows: &[ViewRow]) -> String {
    csv_text(
        &[
            "density",
            "view_length",
            "planner",
            "cycles",
            "targets",
            "runs",
            "failed",
            "limited_runs",
            "limited_plans",
            "walk_energy_per_metre",
            "energy_per_metre",
            "energy_per_metre_ci",
            "energy_per_target",
            "energy_per_target_ci",
            "stops_per_metre",
            "stops_per_metre_ci",
            "plan_seconds_per_metre",
            "plan_seconds_per_metre_ci",
            "plan_seconds_per_cycle",
            "plan_seconds_per_cycle_ci",
        ],
        rows.iter().map(|row| {
            let mut fields = vec![
                row.density.to_string(),
                row.view_length.to_string(),
                row.planner.to_string(),
                row.cycles.to_string(),
                row.targets.to_string(),
                row.runs.to_string(),
                row.failed.to_string(),
                row.limited_runs.to_string(),
                row.limited_plans.to_string(),
                format!("{:.6}", row.walk_energy_per_metre),
            ];
            for estimate in [
                row.energy_per_metre,
                row.energy_per_target,
                row.stops_per_metre,
                row.plan_seconds_per_metre,
                row.plan_seconds_per_cycle,
            ] {
                fields.push(format!("{:.6}", estimate.mean));
                fields.push(format!("{:.6}", estimate.half_width));
            }
            fields
        }),
    )
}

/// `mean ± half-width` with `digits` decimals, `n/a` without a mean.
fn cell(estimate: Estimate, digits: usize) -> String {
    if !estimate.mean.is_finite() {
        "n/a".to_string()
    } else if estimate.half_width.is_finite() {
        format!(
            "{:.digits$} ± {:.digits$}",
            estimate.mean, estimate.half_width
        )
    } else {
        format!("{:.digits$}", estimate.mean)
    }
}

/// The summary as a markdown table, one line per density and view length
/// with both planners; the timing columns come last.
pub fn summary_markdown(rows: &[ViewRow]) -> String {
    let mut text = String::from(
        "| weeds/m² | view (m) | cycles | weeds | walk energy/m | RHTP energy/m | Naive-CAPM energy/m | RHTP/Naive | RHTP stops/m | RHTP runs failed | RHTP runs at a limit | RHTP plan s/m | RHTP plan s/cycle |\n|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for pair in rows.chunks(2) {
        let [rhtp, naive] = pair else { continue };
        text.push_str(&format!(
            "| {} | {} | {} | {} | {:.3} | {} | {} | {:.3} | {} | {} of {} | {} of {} | {} | {} |\n",
            rhtp.density,
            rhtp.view_length,
            rhtp.cycles,
            rhtp.targets,
            rhtp.walk_energy_per_metre,
            cell(rhtp.energy_per_metre, 3),
            cell(naive.energy_per_metre, 3),
            rhtp.energy_per_metre.mean / naive.energy_per_metre.mean,
            cell(rhtp.stops_per_metre, 3),
            rhtp.failed,
            rhtp.runs + rhtp.failed,
            rhtp.limited_runs,
            rhtp.runs + rhtp.failed,
            cell(rhtp.plan_seconds_per_metre, 4),
            cell(rhtp.plan_seconds_per_cycle, 4),
        ));
    }
    text
}

/// Line colours of the densities, in the order of the study's densities
/// (repeated beyond seven).
const DENSITY_COLOURS: [RGBColor; 7] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];

/// Draws the study as an SVG: RHTP's energy per metre against view length
/// (one line per density, 95% error bars, Naive-CAPM's dashed in the same
/// colour for reference), RHTP's planning seconds per metre on a
/// logarithmic axis, and the share of RHTP runs that failed or had a plan
/// stopped by a limit, with counts; a point whose mean leaves out failed
/// runs is hollow, a point where every run failed is a cross on the x
/// axis. The legend has the fourth panel to itself, off the data.
///
/// # Errors
/// [`DrawError`] if the drawing backend fails (it writes into memory, so
/// this is not expected).
pub fn plot_svg(rows: &[ViewRow], title: &str) -> Result<String, DrawError> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let error = DrawError::new;
    let mut densities: Vec<usize> = rows.iter().map(|row| row.density).collect();
    densities.dedup();
    let colour = |density: usize| {
        let place = densities.iter().position(|&d| d == density).unwrap_or(0);
        DENSITY_COLOURS[place % DENSITY_COLOURS.len()]
    };
    let of = |planner: Planner, density: usize| -> Vec<&ViewRow> {
        rows.iter()
            .filter(|row| row.planner == planner && row.density == density)
            .collect()
    };
    let x_range = padded_range(rows.iter().map(|row| row.view_length), 0.06, 0.05);
    let finite_top = |values: &mut dyn Iterator<Item = f64>| {
        values.filter(|value| value.is_finite()).fold(0.0, f64::max)
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1200, 900)).into_drawing_area();
        root.fill(&WHITE).map_err(error)?;
        let (top, body) = root.split_vertically(40);
        top.titled(title, ("sans-serif", 20)).map_err(error)?;
        let panels = body.split_evenly((2, 2));

        // Energy per metre: RHTP with error bars, Naive-CAPM dashed.
        let energy_top = finite_top(
            &mut rows
                .iter()
                .map(|row| row.energy_per_metre.mean + row.energy_per_metre.half_width.max(0.0)),
        ) * 1.08
            + 1e-9;
        let mut chart = ChartBuilder::on(&panels[0])
            .caption("energy of eq. (2) per metre of row", ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(x_range.clone(), 0.0..energy_top)
            .map_err(error)?;
        chart
            .configure_mesh()
            .x_desc(crate::experiment::Sweep::View.label())
            .y_desc("energy per metre")
            .draw()
            .map_err(error)?;
        for &density in &densities {
            let colour = colour(density);
            let rhtp: Vec<&ViewRow> = of(Planner::Rhtp, density);
            let naive: Vec<&ViewRow> = of(Planner::NaiveCapm, density);
            chart
                .draw_series(DashedLineSeries::new(
                    naive
                        .iter()
                        .filter(|row| row.energy_per_metre.mean.is_finite())
                        .map(|row| (row.view_length, row.energy_per_metre.mean)),
                    6,
                    4,
                    colour.stroke_width(1),
                ))
                .map_err(error)?;
            draw_estimates(&mut chart, &rhtp, |row| row.energy_per_metre, colour, 0.0)
                .map_err(error)?;
        }

        // Planning seconds per metre, logarithmic.
        let times: Vec<f64> = rows
            .iter()
            .filter(|row| row.planner == Planner::Rhtp)
            .map(|row| row.plan_seconds_per_metre.mean)
            .filter(|value| value.is_finite() && *value > 0.0)
            .collect();
        let time_low = times.iter().copied().fold(f64::INFINITY, f64::min);
        let time_high = times.iter().copied().fold(0.0, f64::max);
        // Whole decades, so that the axis has its powers of ten.
        let (time_low, time_high) = if time_low <= time_high {
            (
                10f64.powf(time_low.log10().floor()),
                10f64.powf((time_high.log10() + 1e-9).ceil()),
            )
        } else {
            (1e-3, 1.0)
        };
        let mut chart = ChartBuilder::on(&panels[1])
            .caption("RHTP planning seconds per metre of row", ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(x_range.clone(), (time_low..time_high).log_scale())
            .map_err(error)?;
        chart
            .configure_mesh()
            .x_desc(crate::experiment::Sweep::View.label())
            .y_desc("seconds per metre (log)")
            .y_label_formatter(&|value| format!("{value:e}"))
            .draw()
            .map_err(error)?;
        for &density in &densities {
            let colour = colour(density);
            // No point at zero seconds on a logarithmic axis.
            let rhtp: Vec<&ViewRow> = of(Planner::Rhtp, density)
                .into_iter()
                .filter(|row| {
                    row.plan_seconds_per_metre.mean.is_nan()
                        || row.plan_seconds_per_metre.mean > 0.0
                })
                .collect();
            draw_estimates(
                &mut chart,
                &rhtp,
                |row| row.plan_seconds_per_metre,
                colour,
                time_low,
            )
            .map_err(error)?;
        }

        // Runs that failed or had a plan at a limit, per cent.
        let mut chart = ChartBuilder::on(&panels[2])
            .caption(
                "RHTP runs failed or with a plan stopped by a limit",
                ("sans-serif", 16),
            )
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(x_range, 0.0..110.0)
            .map_err(error)?;
        chart
            .configure_mesh()
            .x_desc(crate::experiment::Sweep::View.label())
            .y_desc("runs (%)")
            .draw()
            .map_err(error)?;
        for &density in &densities {
            let colour = colour(density);
            let points: Vec<(f64, f64, usize, usize)> = of(Planner::Rhtp, density)
                .iter()
                .map(|row| {
                    let all = row.runs + row.failed;
                    let hit = row.failed + row.limited_runs;
                    (
                        row.view_length,
                        100.0 * hit as f64 / all.max(1) as f64,
                        hit,
                        all,
                    )
                })
                .collect();
            chart
                .draw_series(LineSeries::new(
                    points.iter().map(|&(x, share, _, _)| (x, share)),
                    colour.stroke_width(2),
                ))
                .map_err(error)?;
            chart
                .draw_series(points.iter().filter(|point| point.2 > 0).map(
                    |&(x, share, hit, all)| {
                        EmptyElement::at((x, share))
                            + Circle::new((0, 0), 3, colour.filled())
                            + Text::new(
                                format!("{hit}/{all}"),
                                (0, -6),
                                ("sans-serif", 11)
                                    .into_font()
                                    .color(&colour)
                                    .pos(Pos::new(HPos::Center, VPos::Bottom)),
                            )
                    },
                ))
                .map_err(error)?;
        }
        draw_legend(&panels[3], rows, &densities, &colour).map_err(error)?;
        root.present().map_err(error)?;
    }
    Ok(svg)
}

/// One density's RHTP line of estimates with 95% error bars: hollow where
/// failed runs are left out of the mean, a cross at `axis` where every run
/// failed.
fn draw_estimates<Backend: DrawingBackend, X, Y>(
    chart: &mut ChartContext<'_, Backend, Cartesian2d<X, Y>>,
    rows: &[&ViewRow],
    metric: fn(&ViewRow) -> Estimate,
    colour: RGBColor,
    axis: f64,
) -> Result<(), DrawingAreaErrorKind<Backend::ErrorType>>
where
    X: plotters::coord::ranged1d::Ranged<ValueType = f64>,
    Y: plotters::coord::ranged1d::Ranged<ValueType = f64>,
{
    let finished: Vec<&&ViewRow> = rows
        .iter()
        .filter(|row| metric(row).mean.is_finite())
        .collect();
    chart.draw_series(LineSeries::new(
        finished
            .iter()
            .map(|row| (row.view_length, metric(row).mean)),
        colour.stroke_width(2),
    ))?;
    chart.draw_series(finished.iter().map(|row| {
        let estimate = metric(row);
        let half = if estimate.half_width.is_finite() {
            estimate.half_width
        } else {
            0.0
        };
        // Keep the bar above a logarithmic axis' floor.
        let low = (estimate.mean - half).max(if axis > 0.0 { axis } else { f64::MIN });
        ErrorBar::new_vertical(
            row.view_length,
            low,
            estimate.mean,
            estimate.mean + half,
            colour.filled(),
            6,
        )
    }))?;
    chart.draw_series(finished.iter().filter(|row| row.failed > 0).map(|row| {
        EmptyElement::at((row.view_length, metric(row).mean))
            + Circle::new((0, 0), 5, WHITE.filled())
            + Circle::new((0, 0), 5, colour.stroke_width(2))
    }))?;
    chart.draw_series(
        rows.iter()
            .filter(|row| !metric(row).mean.is_finite() && row.failed > 0)
            .map(|row| Cross::new((row.view_length, axis), 6, colour.stroke_width(2))),
    )?;
    Ok(())
}

/// The legend panel of [`plot_svg`]: a colour per density with its row's
/// weeds, the planners' line styles, the marks and the counts of failed
/// and limited runs.
fn draw_legend<Backend: DrawingBackend>(
    area: &DrawingArea<Backend, plotters::coord::Shift>,
    rows: &[ViewRow],
    densities: &[usize],
    colour: &dyn Fn(usize) -> RGBColor,
) -> Result<(), DrawingAreaErrorKind<Backend::ErrorType>> {
    let font = ("sans-serif", 15).into_font();
    let (left, mut y) = (28, 24);
    area.draw(&Text::new("legend", (left, y), font.clone()))?;
    y += 26;
    for &density in densities {
        let targets = rows
            .iter()
            .find(|row| row.density == density)
            .map_or(0, |row| row.targets);
        area.draw(&PathElement::new(
            vec![(left, y + 8), (left + 30, y + 8)],
            colour(density).stroke_width(3),
        ))?;
        area.draw(&Text::new(
            format!("{density} weeds per square metre ({targets} weeds in the row)"),
            (left + 40, y),
            font.clone(),
        ))?;
        y += 22;
    }
    y += 6;
    area.draw(&PathElement::new(
        vec![(left, y + 8), (left + 30, y + 8)],
        BLACK.stroke_width(2),
    ))?;
    area.draw(&Text::new("RHTP", (left + 40, y), font.clone()))?;
    y += 22;
    for start in (left..left + 30).step_by(10) {
        area.draw(&PathElement::new(
            vec![(start, y + 8), (start + 6, y + 8)],
            BLACK.stroke_width(1),
        ))?;
    }
    area.draw(&Text::new(
        "Naive-CAPM (energy, for reference)",
        (left + 40, y),
        font.clone(),
    ))?;
    y += 28;
    y = draw_marks_legend(area, left, y, 22, &font)?;
    let rhtp = rows.iter().filter(|row| row.planner == Planner::Rhtp);
    let (failed, limited, all) = rhtp.fold((0, 0, 0), |(failed, limited, all), row| {
        (
            failed + row.failed,
            limited + row.limited_runs,
            all + row.runs + row.failed,
        )
    });
    y += 6;
    let small = ("sans-serif", 13).into_font();
    for line in [
        format!("RHTP: {failed} of {all} runs failed (no plan within the limits, infeasible"),
        "or capped; left out of the means), and".to_string(),
        format!("{limited} finished with a plan stopped by the time limit (kept: best"),
        "stops, not proven optimal); bottom left: both, per cent and k/n".to_string(),
    ] {
        area.draw(&Text::new(line, (left, y), small.clone()))?;
        y += 17;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_camera_is_this_rule_at_one_metre() {
        assert_eq!(camera(1.0, 1.0), Camera::default());
    }

    #[test]
    fn every_view_length_sees_the_same_row_and_tiles_it_from_its_start() {
        let study = ViewStudy {
            view_lengths: vec![0.65, 2.0],
            densities: vec![3],
            row_length: 4.0,
        };
        let fields = study.fields(1, &|scene| scene).unwrap();
        assert_eq!(fields.len(), 2);
        assert_eq!(fields[0].scene.targets, fields[1].scene.targets);
        for field in &fields {
            let view = field.view_length;
            assert!(field.cycles[0].view_min.x.abs() < 1e-9);
            assert_eq!(field.cycles.len(), (4.0 / view).ceil() as usize);
            let length: f64 = field.cycles.iter().map(|cycle| cycle.row_length).sum();
            assert!((length - 4.0).abs() < 1e-9, "{length}");
            // The base stands 0.5 m before each view's near edge.
            for cycle in &field.cycles[1..] {
                assert!((cycle.view_min.x - cycle.start.x - 0.5).abs() < 1e-9);
            }
        }
    }

    /// Rows without weeds: every cycle is a walk to the next regenerative
    /// point, so both planners' energy per metre is the walk floor, and
    /// nothing is planned.
    #[test]
    fn rows_without_weeds_cost_the_walk_floor() {
        let study = ViewStudy {
            view_lengths: vec![0.65, 2.0],
            densities: vec![0],
            row_length: 3.0,
        };
        let fields = study.fields(1, &|scene| scene).unwrap();
        let records = run_shard(
            &fields,
            2,
            1,
            Shard::WHOLE,
            &SimulationSettings::default(),
            &|| {},
        );
        // (5 + 2 cycles) x 2 samples x 2 planners.
        assert_eq!(records.len(), 28);
        let rows = summarise(&fields, &records);
        assert_eq!(rows.len(), 4);
        for row in &rows {
            let cycles = if row.view_length == 2.0 { 2 } else { 5 };
            assert_eq!((row.runs, row.failed, row.limited_runs), (2 * cycles, 0, 0));
            let floor = row.walk_energy_per_metre;
            assert!((row.energy_per_metre.mean - floor).abs() < 1e-12, "{row:?}");
            assert_eq!(row.stops_per_metre.mean, 0.0);
            assert!(row.energy_per_target.mean.is_nan());
        }
        // At 2 m: two moves of 2 m (from -0.5 to 1.5, then to the goal at
        // 3.5) over 3 m of row.
        assert_eq!(rows[2].view_length, 2.0);
        let floor = 2.0 * (1.0 + 1.12 * 2.0) / 3.0;
        assert!((rows[2].walk_energy_per_metre - floor).abs() < 1e-12);
    }

    #[test]
    fn a_bad_sweep_is_one_line_naming_the_option_and_the_value() {
        let bad = |study: ViewStudy, parts: &[&str]| {
            let message = study.fields(1, &|scene| scene).unwrap_err().to_string();
            assert!(!message.contains('\n'), "{message}");
            for part in parts {
                assert!(message.contains(part), "{part:?} missing from: {message}");
            }
        };
        let study = ViewStudy::default();
        bad(
            ViewStudy {
                view_lengths: vec![0.5, 1.0],
                ..study.clone()
            },
            &[
                "experiment view --views 0.5 --densities 1",
                "camera.view_length = 0.5",
                "robot.reach_max = 0.65",
            ],
        );
        bad(
            ViewStudy {
                view_lengths: vec![1.0, f64::NAN],
                ..study.clone()
            },
            &["--views 1,NaN", "not NaN"],
        );
        bad(
            ViewStudy {
                view_lengths: vec![1.0, 1.0],
                ..study.clone()
            },
            &["--views 1,1", "different"],
        );
        bad(
            ViewStudy {
                densities: vec![],
                ..study.clone()
            },
            &["--densities ", "one or more"],
        );
        bad(
            ViewStudy {
                row_length: -1.0,
                ..study
            },
            &["--length -1"],
        );
    }
}
