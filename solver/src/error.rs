//! Typed errors of the crate. Search outcomes (infeasible, limits) are not
//! errors: they are a [`crate::Status`] on the solution.

use thiserror::Error;

/// A number as an error message shows it: plainly (`0.5`, `-1.5`, `NaN`,
/// `inf`) unless that takes more than 24 characters, then in scientific
/// notation (`1e300`, not three hundred digits).
pub fn display_number(value: f64) -> String {
    let plain = value.to_string();
    if plain.len() <= 24 {
        plain
    } else {
        format!("{value:e}")
    }
}

/// Why a node sequence is not a legal route of an instance
/// ([`crate::Instance::check_route`]): the first problem found.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum RouteError {
    /// A node index past the last node.
    #[error("node {node} out of range")]
    NodeOutOfRange {
        /// The index.
        node: usize,
    },
    /// A node that appears twice.
    #[error("node {node} visited twice")]
    VisitedTwice {
        /// The node.
        node: usize,
    },
    /// A path that does not run from its start to its end.
    #[error("the path must run from {start} to {end}")]
    WrongEnds {
        /// The path's start.
        start: usize,
        /// The path's end.
        end: usize,
    },
    /// A depot tour that does not start at its depot.
    #[error("the tour must start at depot {depot}")]
    DepotNotFirst {
        /// The depot.
        depot: usize,
    },
    /// A free tour with no node.
    #[error("the tour is empty")]
    Empty,
    /// A required node (mandatory, a path end, the depot) that is missing.
    #[error("required node {node} is not visited")]
    RequiredMissing {
        /// The node.
        node: usize,
    },
    /// A target whose demand the visited nodes do not meet.
    #[error("target {target} is not covered")]
    NotCovered {
        /// The target.
        target: usize,
    },
}

/// Why a [`crate::Solver`] refused to start. Search outcomes are statuses,
/// never errors.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SolveError {
    /// A setting is out of range or names an unknown plugin.
    #[error(transparent)]
    Settings(#[from] crate::settings::SettingsError),
    /// The starting route is not a legal route of the instance.
    #[error("the starting route is not legal: {0}")]
    InvalidStart(#[from] RouteError),
    /// Two registered plugins of one kind share a name.
    #[error("two {kind} plugins are named {name:?}")]
    DuplicatePlugin {
        /// `"separator"` or `"heuristic"`.
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// A lazy instance's distance oracle gave a value against its contract
    /// ([`crate::model::DistanceOracle`]) during the solve, so its answer is
    /// not returned.
    #[error("the distance oracle broke its contract: {0}")]
    InvalidDistance(ModelError),
}

/// An instance that cannot be built: each variant names the offending item.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ModelError {
    /// The instance has no nodes.
    #[error("the instance has no nodes")]
    NoNodes,
    /// More nodes than [`crate::model::MAX_NODES`].
    #[error("the instance has {count} nodes, more than the supported {limit}")]
    TooManyNodes {
        /// Number of nodes asked for.
        count: usize,
        /// The limit.
        limit: usize,
    },
    /// The dense distance matrix of this many nodes needs more memory than
    /// the system has available (checked before it is allocated).
    #[error("the {count} nodes need a {bytes}-byte distance matrix, more than the {available} bytes available")]
    MatrixTooLarge {
        /// Number of nodes.
        count: usize,
        /// Bytes the matrix needs.
        bytes: u64,
        /// Bytes the system has available.
        available: u64,
    },
    /// A number that is NaN, infinite or out of its range.
    #[error("{field} = {shown} is invalid: expected {expected}", shown = display_number(*value))]
    InvalidNumber {
        /// The field, e.g. `nodes[3].cost`.
        field: String,
        /// The value found.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// A node index out of range.
    #[error("{field} refers to node {node}, but there are only {count} nodes (0..{count})")]
    NodeOutOfRange {
        /// The field holding the index.
        field: String,
        /// The index.
        node: usize,
        /// Number of nodes.
        count: usize,
    },
    /// A node listed twice in one target's cover.
    #[error("targets[{target}].cover lists node {node} twice")]
    DuplicateCover {
        /// The target.
        target: usize,
        /// The repeated node.
        node: usize,
    },
    /// An exactly-one target with an empty cover.
    #[error("targets[{target}] is exactly-one but its cover is empty")]
    EmptyExactlyOne {
        /// The target.
        target: usize,
    },
    /// A matrix of the wrong size.
    #[error("distance matrix {}has {found} entries, expected {expected}", match row { Some(r) => format!("row {r} "), None => String::new() })]
    MatrixShape {
        /// The row, or `None` for the number of rows.
        row: Option<usize>,
        /// Entries found.
        found: usize,
        /// Entries expected.
        expected: usize,
    },
    /// An explicit matrix that is not symmetric.
    #[error("distance matrix is not symmetric: [{row}][{column}] = {forward} but [{column}][{row}] = {backward}")]
    Asymmetric {
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        column: usize,
        /// `matrix[row][column]`.
        forward: f64,
        /// `matrix[column][row]`.
        backward: f64,
    },
    /// A coordinate distance rule with a node that has no position.
    #[error("nodes[{node}] has no x/y position, which the distance rule needs")]
    MissingPosition {
        /// The node.
        node: usize,
    },
    /// Costs, distances and travel weight so large that the objective of a
    /// route could overflow to infinity.
    #[error(
        "the objective can overflow: the costs sum to {} and travel_weight = {} times the largest distance {} over {edges} edges is not finite; rescale the costs, the distances or travel_weight",
        display_number(*total_cost), display_number(*travel_weight), display_number(*largest_distance)
    )]
    ObjectiveOverflow {
        /// Sum of all node costs.
        total_cost: f64,
        /// The travel weight.
        travel_weight: f64,
        /// The largest distance between two nodes.
        largest_distance: f64,
        /// The number of edges of the longest route (nodes + 1).
        edges: usize,
    },
    /// A target whose demand is not met even with every node selected.
    #[error("targets[{target}] demands probability {delta} but selecting every node reaches only {best}")]
    UncoverableTarget {
        /// The target.
        target: usize,
        /// Its delta.
        delta: f64,
        /// The probability with every node selected.
        best: f64,
    },
}

/// A file that cannot be read as text by [`crate::io::read_text_bounded`].
/// It does not name the file: each caller wraps it in its own error, which
/// does.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum TextReadError {
    /// The file could not be opened or read.
    #[error("{0}")]
    Io(#[source] std::io::Error),
    /// The file holds more bytes than the caller accepts.
    #[error("the file has {size} bytes, more than the accepted {limit}")]
    TooLarge {
        /// Its size in bytes (at least `limit + 1` when it grew while read).
        size: u64,
        /// The limit in bytes.
        limit: u64,
    },
    /// The bytes are not UTF-8.
    #[error("line {line}: the file is not UTF-8 text (invalid byte at offset {offset})")]
    NotUtf8 {
        /// 1-based line of the first invalid byte.
        line: usize,
        /// Byte offset of the first invalid byte.
        offset: usize,
    },
}

impl TextReadError {
    /// What is wrong, without the line of a [`TextReadError::NotUtf8`] (for
    /// a caller that shows the line in its own way, as `file:line:`).
    pub fn message_without_line(&self) -> String {
        match self {
            TextReadError::NotUtf8 { offset, .. } => {
                format!("the file is not UTF-8 text (invalid byte at offset {offset})")
            }
            other => other.to_string(),
        }
    }
}

/// `:line` for a known (non-zero) line, nothing otherwise.
fn line_suffix(line: usize) -> String {
    if line == 0 {
        String::new()
    } else {
        format!(":{line}")
    }
}

/// A file that cannot be read as an instance.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ReadError {
    /// The file could not be opened or read.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A syntax or content error at a known place (`file:line: message`,
    /// or `file: message` when the line is unknown).
    #[error("{file}{}: {message}", line_suffix(*line))]
    Syntax {
        /// The file.
        file: String,
        /// 1-based line number (0 when unknown).
        line: usize,
        /// What is wrong, naming the field and the value.
        message: String,
    },
    /// The file is larger than the reader accepts.
    #[error("{file}: the file has {size} bytes, more than the accepted {limit}")]
    TooLarge {
        /// The file.
        file: String,
        /// Its size in bytes.
        size: u64,
        /// The limit in bytes.
        limit: u64,
    },
    /// The format of the file could be recognised neither from its content
    /// nor from its extension.
    #[error(
        "{file}: unknown file format (expected covertour/1 JSON, TSPLIB .tsp or GTSPLIB .gtsp)"
    )]
    UnknownFormat {
        /// The file.
        file: String,
    },
    /// The file parsed but describes an invalid instance.
    #[error("{file}: {source}")]
    Model {
        /// The file.
        file: String,
        /// The validation error.
        #[source]
        source: ModelError,
    },
}
