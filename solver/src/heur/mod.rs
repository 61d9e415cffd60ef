//! TEMPORARY stub, replaced by the heuristics branch.
use crate::model::Instance;
/// stub
pub fn greedy_cover(_instance: &Instance) -> Option<Vec<usize>> { None }
/// stub
pub fn round_relaxation(_instance: &Instance, _phi: &[f64]) -> Option<Vec<usize>> { None }
/// stub
pub fn local_search(_instance: &Instance, route: Vec<usize>) -> Vec<usize> { route }
