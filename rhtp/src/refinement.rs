//! The partition rule, a word of the scene file (`planning.partition`), of
//! the plans and of the errors alike; a module of its own so that the
//! modules that name it ([`crate::scene`], [`crate::partition`],
//! [`crate::error`], [`crate::plan`], [`crate::experiment`]) depend on it
//! and not on one another.

use serde::{Deserialize, Serialize};

/// How the base task space is partitioned (see [`crate::partition`]).
///
/// It is written (serde, [`std::fmt::Display`]) as its scene-file name,
/// `paper` or `levels`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Refinement {
    /// The paper's Def. 3 exactly: regions are the cells with one parent set
    /// of supports. Often infeasible: averaging over a whole support dilutes
    /// the high-probability ring below delta.
    Paper,
    /// Def. 3 with every region split further by the level sets
    /// `p_i >= level` for each level of `planning.levels` (default: delta).
    #[default]
    Levels,
}

impl Refinement {
    /// The name used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Refinement::Paper => "paper",
            Refinement::Levels => "levels",
        }
    }
}

impl std::fmt::Display for Refinement {
    fn fmt(&self, formatter: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        formatter.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    struct Planning {
        partition: Refinement,
    }

    #[test]
    fn written_as_its_scene_file_name() {
        for refinement in [Refinement::Paper, Refinement::Levels] {
            assert_eq!(refinement.to_string(), refinement.name());
            let text = toml::to_string(&Planning {
                partition: refinement,
            })
            .unwrap();
            assert_eq!(text.trim(), format!("partition = \"{refinement}\""));
        }
    }
}
