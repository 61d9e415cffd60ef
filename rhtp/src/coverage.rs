//! The coverage model, a word of the scene file (`planning.coverage_model`),
//! of the plans and of the errors alike: which probability of a region the
//! plan counts on for a target, and so what the plan promises. A module of
//! its own, as [`crate::refinement`] is, so that the modules that name it
//! depend on it and not on one another.
//!
//! Under both models the plan meets `1 - prod_j (1 - c_ij) >= delta` for
//! every target `i` over its chosen regions `j`, with the region
//! coefficients `c_ij` of the model:
//!
//! - [`CoverageModel::Pose`] (the default): `c_ij` is the least `p_i` over
//!   the cell centres of region `Q_j`, a probability that every pose the
//!   pose search may pick in `Q_j` achieves. The promise therefore holds at
//!   the poses themselves: `1 - prod (1 - p_i(pose)) >= delta`.
//! - [`CoverageModel::RegionAverage`] (the paper's eq. (10)): `c_ij = P_ij`,
//!   the mean of `p_i` over the region. The promise holds for the averages;
//!   a pose on the region's edge can give less.

use serde::{Deserialize, Serialize};

use covertour::model::COVERAGE_TOLERANCE;

/// Which probability of a region the plan counts on (see the module
/// documentation).
///
/// It is written (serde, [`std::fmt::Display`]) as its scene-file name,
/// `pose` or `region-average`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum CoverageModel {
    /// The least cell probability of each region: every stop's pose meets
    /// delta for the targets the plan counts on it for.
    #[default]
    Pose,
    /// The region average `P_ij` of the paper's eq. (10).
    RegionAverage,
}

impl CoverageModel {
    /// Every model, the default first.
    pub const ALL: [CoverageModel; 2] = [CoverageModel::Pose, CoverageModel::RegionAverage];

    /// The name used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            CoverageModel::Pose => "pose",
            CoverageModel::RegionAverage => "region-average",
        }
    }

    /// The model of a name ([`CoverageModel::name`]), if it is one.
    pub fn from_name(name: &str) -> Option<CoverageModel> {
        CoverageModel::ALL
            .into_iter()
            .find(|model| model.name() == name)
    }
}

impl std::fmt::Display for CoverageModel {
    fn fmt(&self, formatter: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        formatter.write_str(self.name())
    }
}

/// `1 - prod (1 - p)`: the probability that at least one of independent
/// tries with these probabilities succeeds.
pub fn joint_success(probabilities: impl IntoIterator<Item = f64>) -> f64 {
    1.0 - probabilities
        .into_iter()
        .map(|probability| 1.0 - probability)
        .product::<f64>()
}

/// Relative slack of [`meets_delta`] on top of [`COVERAGE_TOLERANCE`]: the
/// rounding of covertour's sums of normalised coefficients, which its model
/// documents to stay below `1e-12` relative, so that a selection covertour
/// accepted is never refused here for summing in another order.
pub const ROUNDING_SLACK: f64 = 1e-12;

/// Whether tries with these probabilities reach `delta` together, by
/// covertour's definition of "covered": `-sum ln(1 - p)` at least
/// `-ln(1 - delta)` within the relative [`COVERAGE_TOLERANCE`] (and
/// [`ROUNDING_SLACK`]). It is what the solver guarantees of the
/// coefficients it was given, so a plan under [`CoverageModel::Pose`] meets
/// it at its poses.
pub fn meets_delta(probabilities: impl IntoIterator<Item = f64>, delta: f64) -> bool {
    let requirement = -(-delta).ln_1p();
    let total: f64 = probabilities
        .into_iter()
        .map(|probability| -(-probability).ln_1p())
        .sum();
    total >= (1.0 - COVERAGE_TOLERANCE - ROUNDING_SLACK) * requirement
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize, Deserialize)]
    struct Planning {
        coverage_model: CoverageModel,
    }

    #[test]
    fn written_as_its_scene_file_name() {
        for model in CoverageModel::ALL {
            assert_eq!(model.to_string(), model.name());
            assert_eq!(CoverageModel::from_name(model.name()), Some(model));
            let text = toml::to_string(&Planning {
                coverage_model: model,
            })
            .unwrap();
            assert_eq!(text.trim(), format!("coverage_model = \"{model}\""));
            let read: Planning = toml::from_str(&text).unwrap();
            assert_eq!(read.coverage_model, model);
        }
        assert_eq!(CoverageModel::from_name("average"), None);
    }

    #[test]
    fn meets_delta_is_covertours_definition() {
        // 0.5 and 0.4 give 0.7 exactly in exact arithmetic.
        assert!(meets_delta([0.5, 0.4], 0.7));
        assert!(!meets_delta([0.5, 0.39], 0.7));
        assert!(!meets_delta([0.699], 0.7));
        assert!(meets_delta([0.3, 1.0], 1.0));
        assert!(!meets_delta([0.999_999], 1.0));
        assert!(!meets_delta([], 0.1));
        assert!((joint_success([0.5, 0.4]) - 0.7).abs() < 1e-15);
    }
}
