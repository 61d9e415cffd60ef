//! Readers of TSPLIB `.tsp` (symmetric TSP) and GTSPLIB `.gtsp` files.
//!
//! Supported: `EDGE_WEIGHT_TYPE` `EUC_2D`, `CEIL_2D`, `ATT`, `GEO` with a
//! `NODE_COORD_SECTION`, and `EXPLICIT` with `EDGE_WEIGHT_FORMAT`
//! `FULL_MATRIX`, `UPPER_ROW`, `LOWER_ROW`, `UPPER_DIAG_ROW`,
//! `LOWER_DIAG_ROW` (and their `_COL` twins, which list the same entries of a
//! symmetric matrix) with an `EDGE_WEIGHT_SECTION` whose numbers may span
//! lines arbitrarily. A `DISPLAY_DATA_SECTION` gives node positions to an
//! explicit instance. Keys may be written `KEY: value` or `KEY : value`;
//! `EOF` is optional. Unknown keywords and sections are errors. A leading
//! UTF-8 byte order mark is ignored and lines may end in CRLF.
//!
//! Every error is a [`ReadError::Syntax`] with the 1-based line and a message
//! naming the keyword and the value. `DIMENSION` is checked against
//! [`MAX_NODES`] before anything of that size is allocated; nothing else is
//! allocated beyond what the text itself contains.

use crate::error::ReadError;
use crate::model::{
    Demand, Distances, Instance, Node, RouteKind, Target, TsplibRule, MAX_NODES, SYMMETRY_TOLERANCE,
};

/// Reads a TSPLIB `.tsp` file (symmetric `TYPE: TSP`).
///
/// The instance is a plain TSP: route [`RouteKind::DepotTour`] at node 0,
/// every node mandatory, cost 0, travel weight 1, no targets, labels the
/// TSPLIB node ids. `file` names the source in error messages.
///
/// # Errors
/// [`ReadError::Syntax`] naming the line, keyword and value for any
/// malformed, inconsistent or unsupported content.
pub fn read_tsplib_str(text: &str, file: &str) -> Result<Instance, ReadError> {
    read_str(text, file, Dialect::Tsp)
}

/// Reads a GTSPLIB `.gtsp` file: the TSPLIB header plus `GTSP_SETS: m` and a
/// `GTSP_SET_SECTION` of lines `id v1 v2 ... -1` (1-based nodes).
///
/// The instance is a generalized TSP: route [`RouteKind::FreeTour`], no
/// mandatory node, cost 0, travel weight 1, one [`Demand::ExactlyOne`] target
/// per set (in set id order, members with probability 1). Every node must be
/// in exactly one set.
///
/// # Errors
/// [`ReadError::Syntax`] naming the line, keyword and value for any
/// malformed, inconsistent or unsupported content.
pub fn read_gtsplib_str(text: &str, file: &str) -> Result<Instance, ReadError> {
    read_str(text, file, Dialect::Gtsp)
}

/// Which of the two formats is being read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Dialect {
    Tsp,
    Gtsp,
}

/// The `EDGE_WEIGHT_TYPE`.
#[derive(Debug, Clone, Copy)]
enum WeightType {
    Rule(TsplibRule),
    Explicit,
}

/// The `EDGE_WEIGHT_FORMAT`, `_COL` variants mapped to their `_ROW` twins.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum WeightFormat {
    Function,
    FullMatrix,
    UpperRow,
    LowerRow,
    UpperDiagRow,
    LowerDiagRow,
}

impl WeightFormat {
    fn from_keyword(keyword: &str) -> Option<Self> {
        Some(match keyword {
            "FUNCTION" => WeightFormat::Function,
            "FULL_MATRIX" => WeightFormat::FullMatrix,
            "UPPER_ROW" | "LOWER_COL" => WeightFormat::UpperRow,
            "LOWER_ROW" | "UPPER_COL" => WeightFormat::LowerRow,
            "UPPER_DIAG_ROW" | "LOWER_DIAG_COL" => WeightFormat::UpperDiagRow,
            "LOWER_DIAG_ROW" | "UPPER_DIAG_COL" => WeightFormat::LowerDiagRow,
            _ => return None,
        })
    }

    /// Number of weights the format lists for `n` nodes (`n <= MAX_NODES`,
    /// so no overflow).
    fn weight_count(self, n: usize) -> usize {
        match self {
            WeightFormat::Function => 0,
            WeightFormat::FullMatrix => n * n,
            WeightFormat::UpperRow | WeightFormat::LowerRow => n * n.saturating_sub(1) / 2,
            WeightFormat::UpperDiagRow | WeightFormat::LowerDiagRow => n * (n + 1) / 2,
        }
    }

    /// The `(row, column)` of every listed weight, in file order.
    fn positions(self, n: usize) -> Box<dyn Iterator<Item = (usize, usize)>> {
        match self {
            WeightFormat::Function => Box::new(std::iter::empty()),
            WeightFormat::FullMatrix => {
                Box::new((0..n).flat_map(move |i| (0..n).map(move |j| (i, j))))
            }
            WeightFormat::UpperRow => {
                Box::new((0..n).flat_map(move |i| (i + 1..n).map(move |j| (i, j))))
            }
            WeightFormat::LowerRow => Box::new((0..n).flat_map(|i| (0..i).map(move |j| (i, j)))),
            WeightFormat::UpperDiagRow => {
                Box::new((0..n).flat_map(move |i| (i..n).map(move |j| (i, j))))
            }
            WeightFormat::LowerDiagRow => {
                Box::new((0..n).flat_map(|i| (0..=i).map(move |j| (i, j))))
            }
        }
    }
}

/// Everything read from a file, before it is turned into an instance.
#[derive(Default)]
struct Content {
    name: Option<String>,
    dimension: Option<usize>,
    weight_type: Option<WeightType>,
    weight_format: Option<(WeightFormat, String)>,
    gtsp_sets: Option<usize>,
    coordinates: Option<Vec<(f64, f64)>>,
    display: Option<Vec<(f64, f64)>>,
    /// The weights in file order and the line of `EDGE_WEIGHT_SECTION`.
    weights: Option<(Vec<f64>, usize)>,
    sets: Option<Vec<Vec<usize>>>,
}

/// A line-by-line reader that knows where it is.
struct Parser<'a> {
    file: &'a str,
    dialect: Dialect,
    lines: std::iter::Peekable<std::iter::Enumerate<std::str::Lines<'a>>>,
    /// 1-based number of the last line consumed (0 before the first).
    line: usize,
}

fn read_str(text: &str, file: &str, dialect: Dialect) -> Result<Instance, ReadError> {
    let text = super::without_byte_order_mark(text);
    if text.trim().is_empty() {
        return Err(ReadError::Syntax {
            file: file.to_string(),
            line: 1,
            message: "the file is empty (expected a TSPLIB header: NAME, TYPE, DIMENSION, ...)"
                .into(),
        });
    }
    let mut parser = Parser {
        file,
        dialect,
        lines: text.lines().enumerate().peekable(),
        line: 0,
    };
    let content = parser.parse()?;
    parser.build(content)
}

/// Splits `KEY: value`, `KEY : value` or `KEY value` into trimmed parts.
fn split_keyword(line: &str) -> (&str, &str) {
    match line.split_once(':') {
        Some((keyword, value)) => (keyword.trim(), value.trim()),
        None => match line.split_once(char::is_whitespace) {
            Some((keyword, value)) => (keyword, value.trim()),
            None => (line, ""),
        },
    }
}

/// Whether a line holds section data (starts like a number) rather than a
/// keyword.
fn is_data_line(line: &str) -> bool {
    line.trim_start()
        .bytes()
        .next()
        .is_some_and(|byte| byte.is_ascii_digit() || matches!(byte, b'-' | b'+' | b'.'))
}

/// Shortens a value for an error message.
fn shown(value: &str) -> String {
    const LIMIT: usize = 40;
    match value.char_indices().nth(LIMIT) {
        Some((cut, _)) => format!("{}...", &value[..cut]),
        None => value.to_string(),
    }
}

impl<'a> Parser<'a> {
    fn error(&self, line: usize, message: impl Into<String>) -> ReadError {
        ReadError::Syntax {
            file: self.file.to_string(),
            line,
            message: message.into(),
        }
    }

    fn next_line(&mut self) -> Option<&'a str> {
        let (index, line) = self.lines.next()?;
        self.line = index + 1;
        Some(line)
    }

    /// The next non-blank line if it holds data; a keyword line (or the end)
    /// is left unconsumed.
    fn next_data_line(&mut self) -> Option<&'a str> {
        while let Some(&(_, line)) = self.lines.peek() {
            if line.trim().is_empty() {
                self.next_line();
            } else if is_data_line(line) {
                return self.next_line();
            } else {
                return None;
            }
        }
        None
    }

    /// The 1-based number of the line where a section stopped: the keyword
    /// line after it, or the last line of the file.
    fn stop_line(&mut self) -> usize {
        match self.lines.peek() {
            Some(&(index, _)) => index + 1,
            None => self.line,
        }
    }

    fn parse(&mut self) -> Result<Content, ReadError> {
        let mut content = Content::default();
        while let Some(raw) = self.next_line() {
            let line = raw.trim();
            if line.is_empty() {
                continue;
            }
            if line == "EOF" {
                break;
            }
            let (keyword, value) = split_keyword(line);
            self.keyword(&mut content, keyword, value)?;
        }
        Ok(content)
    }

    fn keyword(
        &mut self,
        content: &mut Content,
        keyword: &str,
        value: &str,
    ) -> Result<(), ReadError> {
        let line = self.line;
        match keyword {
            "NAME" => once(self, &mut content.name, value.to_string(), keyword),
            "COMMENT" => Ok(()),
            "TYPE" => self.check_type(value),
            "DIMENSION" => {
                let dimension = self.parse_dimension(value)?;
                once(self, &mut content.dimension, dimension, keyword)
            }
            "EDGE_WEIGHT_TYPE" => {
                let weight_type = self.parse_weight_type(value)?;
                once(self, &mut content.weight_type, weight_type, keyword)
            }
            "EDGE_WEIGHT_FORMAT" => {
                let format = WeightFormat::from_keyword(value).ok_or_else(|| {
                    self.error(line, format!("EDGE_WEIGHT_FORMAT: {} is not supported (expected FULL_MATRIX, UPPER_ROW, LOWER_ROW, UPPER_DIAG_ROW, LOWER_DIAG_ROW or FUNCTION)", shown(value)))
                })?;
                once(self, &mut content.weight_format, (format, value.to_string()), keyword)
            }
            "NODE_COORD_TYPE" => self.expect_value(keyword, value, &["TWOD_COORDS"]),
            "DISPLAY_DATA_TYPE" => self.expect_value(
                keyword,
                value,
                &["COORD_DISPLAY", "TWOD_DISPLAY", "NO_DISPLAY"],
            ),
            "GTSP_SETS" => {
                self.gtsp_only(keyword)?;
                let sets = self.parse_set_count(value, content.dimension)?;
                once(self, &mut content.gtsp_sets, sets, keyword)
            }
            "NODE_COORD_SECTION" | "DISPLAY_DATA_SECTION" | "EDGE_WEIGHT_SECTION"
            | "GTSP_SET_SECTION" => self.section(content, keyword, value),
            _ if is_data_line(keyword) => Err(self.error(
                line,
                format!("unexpected data `{}` outside a section (too many entries in the section above?)", shown(keyword)),
            )),
            _ => Err(self.error(line, format!("unknown keyword `{}`", shown(keyword)))),
        }
    }

    fn section(
        &mut self,
        content: &mut Content,
        keyword: &str,
        value: &str,
    ) -> Result<(), ReadError> {
        let line = self.line;
        if !value.is_empty() {
            return Err(self.error(
                line,
                format!("unexpected `{}` after {keyword}", shown(value)),
            ));
        }
        let already_read = match keyword {
            "NODE_COORD_SECTION" => content.coordinates.is_some(),
            "DISPLAY_DATA_SECTION" => content.display.is_some(),
            "EDGE_WEIGHT_SECTION" => content.weights.is_some(),
            _ => content.sets.is_some(),
        };
        if already_read {
            return Err(self.error(line, format!("{keyword} is given twice")));
        }
        let dimension = content
            .dimension
            .ok_or_else(|| self.error(line, format!("{keyword} before DIMENSION")))?;
        match keyword {
            "NODE_COORD_SECTION" => {
                let coordinates = self.read_coordinates(keyword, dimension)?;
                once(self, &mut content.coordinates, coordinates, keyword)
            }
            "DISPLAY_DATA_SECTION" => {
                let display = self.read_coordinates(keyword, dimension)?;
                once(self, &mut content.display, display, keyword)
            }
            "EDGE_WEIGHT_SECTION" => {
                let (format, name) = content.weight_format.clone().ok_or_else(|| {
                    self.error(line, "EDGE_WEIGHT_SECTION before EDGE_WEIGHT_FORMAT")
                })?;
                let weights = self.read_weights(format, &name, dimension)?;
                once(self, &mut content.weights, (weights, line), keyword)
            }
            _ => {
                self.gtsp_only(keyword)?;
                let count = content
                    .gtsp_sets
                    .ok_or_else(|| self.error(line, "GTSP_SET_SECTION before GTSP_SETS"))?;
                let sets = self.read_sets(dimension, count)?;
                once(self, &mut content.sets, sets, keyword)
            }
        }
    }

    fn check_type(&self, value: &str) -> Result<(), ReadError> {
        let expected = match self.dialect {
            Dialect::Tsp => "TSP",
            Dialect::Gtsp => "GTSP",
        };
        if value == expected {
            Ok(())
        } else {
            Err(self.error(
                self.line,
                format!("TYPE: {} is not supported here (expected TYPE: {expected}; only symmetric problems are read)", shown(value)),
            ))
        }
    }

    fn expect_value(&self, keyword: &str, value: &str, allowed: &[&str]) -> Result<(), ReadError> {
        if allowed.contains(&value) {
            Ok(())
        } else {
            Err(self.error(
                self.line,
                format!(
                    "{keyword}: {} is not supported (expected {})",
                    shown(value),
                    allowed.join(" or ")
                ),
            ))
        }
    }

    fn gtsp_only(&self, keyword: &str) -> Result<(), ReadError> {
        match self.dialect {
            Dialect::Gtsp => Ok(()),
            Dialect::Tsp => Err(self.error(
                self.line,
                format!("{keyword} belongs to GTSPLIB; read the file as .gtsp"),
            )),
        }
    }

    fn parse_dimension(&self, value: &str) -> Result<usize, ReadError> {
        match value.parse::<u64>() {
            Ok(0) => Err(self.error(self.line, "DIMENSION: 0 is not positive")),
            Ok(dimension) if dimension > MAX_NODES as u64 => Err(self.error(
                self.line,
                format!("DIMENSION: {dimension} is more than the supported {MAX_NODES} nodes"),
            )),
            Ok(dimension) => Ok(dimension as usize),
            Err(_) => Err(self.error(
                self.line,
                format!(
                    "DIMENSION: {} is not a positive integer (at most {MAX_NODES})",
                    shown(value)
                ),
            )),
        }
    }

    fn parse_set_count(&self, value: &str, dimension: Option<usize>) -> Result<usize, ReadError> {
        let limit = dimension.unwrap_or(MAX_NODES);
        match value.parse::<u64>() {
            Ok(count) if count >= 1 && count <= limit as u64 => Ok(count as usize),
            _ => Err(self.error(
                self.line,
                format!("GTSP_SETS: {} is not an integer in 1..={limit} (sets are non-empty and disjoint, so at most DIMENSION)", shown(value)),
            )),
        }
    }

    fn parse_weight_type(&self, value: &str) -> Result<WeightType, ReadError> {
        if value == "EXPLICIT" {
            return Ok(WeightType::Explicit);
        }
        TsplibRule::from_keyword(value)
            .map(WeightType::Rule)
            .ok_or_else(|| {
                self.error(
                    self.line,
                    format!("EDGE_WEIGHT_TYPE: {} is not supported (expected EUC_2D, CEIL_2D, ATT, GEO or EXPLICIT)", shown(value)),
                )
            })
    }

    /// Parses a 1-based node id in `1..=dimension` into a 0-based index.
    fn node_id(&self, section: &str, token: &str, dimension: usize) -> Result<usize, ReadError> {
        match token.parse::<usize>() {
            Ok(id) if (1..=dimension).contains(&id) => Ok(id - 1),
            _ => Err(self.error(
                self.line,
                format!(
                    "{section}: node id `{}` is not in 1..={dimension} (DIMENSION)",
                    shown(token)
                ),
            )),
        }
    }

    fn coordinate(&self, section: &str, id: usize, token: &str) -> Result<f64, ReadError> {
        match token.parse::<f64>() {
            Ok(value) if value.is_finite() => Ok(value),
            _ => Err(self.error(
                self.line,
                format!(
                    "{section}: coordinate `{}` of node {id} is not a finite number",
                    shown(token)
                ),
            )),
        }
    }

    /// Reads `dimension` lines `id x y`, each id once.
    fn read_coordinates(
        &mut self,
        section: &str,
        dimension: usize,
    ) -> Result<Vec<(f64, f64)>, ReadError> {
        let mut positions: Vec<Option<(f64, f64)>> = vec![None; dimension];
        for read in 0..dimension {
            let Some(line) = self.next_data_line() else {
                let stop = self.stop_line();
                return Err(self.error(
                    stop,
                    format!("{section} ends after {read} nodes, but DIMENSION is {dimension}"),
                ));
            };
            let mut tokens = line.split_whitespace();
            let (Some(id), Some(x), Some(y), None) =
                (tokens.next(), tokens.next(), tokens.next(), tokens.next())
            else {
                return Err(self.error(
                    self.line,
                    format!("{section}: line `{}` is not `id x y`", shown(line.trim())),
                ));
            };
            let index = self.node_id(section, id, dimension)?;
            let position = (
                self.coordinate(section, index + 1, x)?,
                self.coordinate(section, index + 1, y)?,
            );
            match positions.get_mut(index) {
                Some(slot @ None) => *slot = Some(position),
                _ => {
                    return Err(self.error(
                        self.line,
                        format!("{section}: node {} is given twice", index + 1),
                    ))
                }
            }
        }
        self.reject_extra_data(section, &format!("DIMENSION: {dimension} nodes"))?;
        Ok(positions.into_iter().flatten().collect())
    }

    /// Errors if the next line still holds data of a section that is full.
    fn reject_extra_data(&mut self, section: &str, expected: &str) -> Result<(), ReadError> {
        match self.next_data_line() {
            Some(line) => Err(self.error(
                self.line,
                format!(
                    "{section} has more entries than {expected}: unexpected `{}`",
                    shown(line.trim())
                ),
            )),
            None => Ok(()),
        }
    }

    /// Reads exactly the number of weights the format lists, across lines.
    fn read_weights(
        &mut self,
        format: WeightFormat,
        format_name: &str,
        dimension: usize,
    ) -> Result<Vec<f64>, ReadError> {
        let section = "EDGE_WEIGHT_SECTION";
        if format == WeightFormat::Function {
            return Err(self.error(
                self.line,
                "EDGE_WEIGHT_SECTION with EDGE_WEIGHT_FORMAT: FUNCTION",
            ));
        }
        let count = format.weight_count(dimension);
        let expected =
            format!("{count} (EDGE_WEIGHT_FORMAT: {format_name}, DIMENSION: {dimension})");
        let mut weights = Vec::with_capacity(count.min(1 << 16));
        while weights.len() < count {
            let Some(line) = self.next_data_line() else {
                let stop = self.stop_line();
                return Err(self.error(
                    stop,
                    format!(
                        "{section} ends after {} weights, expected {expected}",
                        weights.len()
                    ),
                ));
            };
            for token in line.split_whitespace() {
                if weights.len() == count {
                    return Err(self.error(
                        self.line,
                        format!(
                            "{section} has more weights than {expected}: unexpected `{}`",
                            shown(token)
                        ),
                    ));
                }
                weights.push(self.weight(token)?);
            }
        }
        self.reject_extra_data(section, &expected)?;
        Ok(weights)
    }

    fn weight(&self, token: &str) -> Result<f64, ReadError> {
        match token.parse::<f64>() {
            Ok(value) if value.is_finite() && value >= 0.0 => Ok(value),
            _ => Err(self.error(
                self.line,
                format!(
                    "EDGE_WEIGHT_SECTION: weight `{}` is not a finite number >= 0",
                    shown(token)
                ),
            )),
        }
    }

    /// Reads the `GTSP_SET_SECTION`: `count` sets `id v1 ... -1` (may span
    /// lines), every node of `1..=dimension` in exactly one set. Returns the
    /// 0-based members of each set, in set id order.
    fn read_sets(&mut self, dimension: usize, count: usize) -> Result<Vec<Vec<usize>>, ReadError> {
        let section = "GTSP_SET_SECTION";
        let mut sets: Vec<Option<Vec<usize>>> = vec![None; count];
        let mut owner: Vec<Option<usize>> = vec![None; dimension];
        let mut open: Option<(usize, Vec<usize>)> = None;
        let mut read = 0;
        while let Some(line) = self.next_data_line() {
            for token in line.split_whitespace() {
                let Ok(value) = token.parse::<i64>() else {
                    return Err(self.error(
                        self.line,
                        format!("{section}: `{}` is not an integer", shown(token)),
                    ));
                };
                open = match open.take() {
                    None => Some(self.open_set(value, read, &sets)?),
                    Some((id, members)) if value == -1 => {
                        if members.is_empty() {
                            return Err(
                                self.error(self.line, format!("{section}: set {id} is empty"))
                            );
                        }
                        if let Some(slot) = sets.get_mut(id - 1) {
                            *slot = Some(members);
                        }
                        read += 1;
                        None
                    }
                    Some((id, mut members)) => {
                        members.push(self.member(id, value, dimension, &mut owner)?);
                        Some((id, members))
                    }
                };
            }
        }
        let stop = self.stop_line();
        if let Some((id, _)) = open {
            return Err(self.error(stop, format!("{section}: set {id} is not terminated by -1")));
        }
        if read != count {
            return Err(self.error(
                stop,
                format!("{section} has {read} sets, but GTSP_SETS is {count}"),
            ));
        }
        if let Some(node) = owner.iter().position(Option::is_none) {
            return Err(self.error(stop, format!("{section}: node {} is in no set", node + 1)));
        }
        Ok(sets.into_iter().flatten().collect())
    }

    /// Starts set `value` (1-based) after `read` complete sets.
    fn open_set(
        &self,
        value: i64,
        read: usize,
        sets: &[Option<Vec<usize>>],
    ) -> Result<(usize, Vec<usize>), ReadError> {
        let count = sets.len();
        if read == count {
            return Err(self.error(
                self.line,
                format!("GTSP_SET_SECTION has more sets than GTSP_SETS: {count} (set id {value})"),
            ));
        }
        match usize::try_from(value) {
            Ok(id) if (1..=count).contains(&id) => {
                if sets.get(id - 1).is_some_and(Option::is_some) {
                    Err(self.error(
                        self.line,
                        format!("GTSP_SET_SECTION: set {id} is given twice"),
                    ))
                } else {
                    Ok((id, Vec::new()))
                }
            }
            _ => Err(self.error(
                self.line,
                format!("GTSP_SET_SECTION: set id {value} is not in 1..={count} (GTSP_SETS)"),
            )),
        }
    }

    /// Checks member `value` (1-based) of set `id` and records its owner.
    fn member(
        &self,
        id: usize,
        value: i64,
        dimension: usize,
        owner: &mut [Option<usize>],
    ) -> Result<usize, ReadError> {
        let index = usize::try_from(value)
            .ok()
            .filter(|node| (1..=dimension).contains(node))
            .map(|node| node - 1);
        let Some((index, slot)) =
            index.and_then(|index| owner.get_mut(index).map(|slot| (index, slot)))
        else {
            return Err(self.error(
                self.line,
                format!("GTSP_SET_SECTION: set {id} lists node {value}, not in 1..={dimension} (DIMENSION)"),
            ));
        };
        match *slot {
            Some(other) if other == id => Err(self.error(
                self.line,
                format!("GTSP_SET_SECTION: node {value} is listed twice in set {id}"),
            )),
            Some(other) => Err(self.error(
                self.line,
                format!("GTSP_SET_SECTION: node {value} is in set {other} and in set {id}"),
            )),
            None => {
                *slot = Some(id);
                Ok(index)
            }
        }
    }

    /// Turns what was read into a validated instance.
    fn build(&mut self, content: Content) -> Result<Instance, ReadError> {
        let end = self.line;
        let dimension = content
            .dimension
            .ok_or_else(|| self.error(end, "DIMENSION is missing"))?;
        let weight_type = content
            .weight_type
            .ok_or_else(|| self.error(end, "EDGE_WEIGHT_TYPE is missing"))?;
        let distances = self.distances(&content, weight_type, dimension)?;
        let positions = content.coordinates.or(content.display);
        let mandatory = self.dialect == Dialect::Tsp;
        let nodes = (0..dimension)
            .map(|index| Node {
                cost: 0.0,
                position: positions.as_ref().and_then(|all| all.get(index).copied()),
                label: Some((index + 1).to_string()),
                mandatory,
            })
            .collect();
        let (route, targets) = match self.dialect {
            Dialect::Tsp => (RouteKind::DepotTour { depot: 0 }, Vec::new()),
            Dialect::Gtsp => {
                let sets = content
                    .sets
                    .ok_or_else(|| self.error(end, "GTSP_SET_SECTION is missing"))?;
                (
                    RouteKind::FreeTour,
                    sets.into_iter().map(cluster_target).collect(),
                )
            }
        };
        let name = content.name.unwrap_or_else(|| self.file_stem());
        Instance::new(name, route, nodes, distances, 1.0, targets).map_err(|source| {
            ReadError::Model {
                file: self.file.to_string(),
                source,
            }
        })
    }

    fn distances(
        &self,
        content: &Content,
        weight_type: WeightType,
        dimension: usize,
    ) -> Result<Distances, ReadError> {
        let end = self.line;
        match weight_type {
            WeightType::Rule(rule) => {
                if content.coordinates.is_none() {
                    return Err(self.error(
                        end,
                        format!(
                            "NODE_COORD_SECTION is missing (EDGE_WEIGHT_TYPE: {} needs it)",
                            rule.keyword()
                        ),
                    ));
                }
                if let Some((_, line)) = content.weights {
                    return Err(self.error(
                        line,
                        format!(
                            "EDGE_WEIGHT_SECTION with EDGE_WEIGHT_TYPE: {}",
                            rule.keyword()
                        ),
                    ));
                }
                Ok(Distances::Tsplib(rule))
            }
            WeightType::Explicit => {
                let Some((format, name)) = &content.weight_format else {
                    return Err(self.error(
                        end,
                        "EDGE_WEIGHT_FORMAT is missing (EDGE_WEIGHT_TYPE: EXPLICIT needs it)",
                    ));
                };
                let Some((weights, line)) = &content.weights else {
                    return Err(self.error(
                        end,
                        "EDGE_WEIGHT_SECTION is missing (EDGE_WEIGHT_TYPE: EXPLICIT needs it)",
                    ));
                };
                let rows = explicit_rows(*format, dimension, weights);
                self.check_symmetric(&rows, name, *line)?;
                Ok(Distances::Matrix(rows))
            }
        }
    }

    fn check_symmetric(
        &self,
        rows: &[Vec<f64>],
        format: &str,
        line: usize,
    ) -> Result<(), ReadError> {
        for (row, values) in rows.iter().enumerate() {
            for (column, &forward) in values.iter().enumerate().skip(row + 1) {
                let backward = rows
                    .get(column)
                    .and_then(|other| other.get(row))
                    .copied()
                    .unwrap_or(forward);
                let scale = forward.abs().max(backward.abs()).max(1.0);
                if (forward - backward).abs() > SYMMETRY_TOLERANCE * scale {
                    return Err(self.error(
                        line,
                        format!(
                            "EDGE_WEIGHT_SECTION ({format}) is not symmetric: weight ({}, {}) = {forward} but ({}, {}) = {backward}",
                            row + 1, column + 1, column + 1, row + 1
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    fn file_stem(&self) -> String {
        std::path::Path::new(self.file)
            .file_stem()
            .map(|stem| stem.to_string_lossy().into_owned())
            .unwrap_or_default()
    }
}

/// Sets a keyword's value, refusing a second one.
fn once<T>(
    parser: &Parser<'_>,
    slot: &mut Option<T>,
    value: T,
    keyword: &str,
) -> Result<(), ReadError> {
    if slot.is_some() {
        return Err(parser.error(parser.line, format!("{keyword} is given twice")));
    }
    *slot = Some(value);
    Ok(())
}

/// The full matrix of an explicit section (weights counted already).
/// Triangular formats are mirrored; a full matrix is kept as given.
fn explicit_rows(format: WeightFormat, dimension: usize, weights: &[f64]) -> Vec<Vec<f64>> {
    let mut rows = vec![vec![0.0; dimension]; dimension];
    let mirror = format != WeightFormat::FullMatrix;
    for ((row, column), &weight) in format.positions(dimension).zip(weights) {
        if let Some(slot) = rows.get_mut(row).and_then(|values| values.get_mut(column)) {
            *slot = weight;
        }
        if mirror {
            if let Some(slot) = rows.get_mut(column).and_then(|values| values.get_mut(row)) {
                *slot = weight;
            }
        }
    }
    rows
}

/// The exactly-one target of a GTSP set.
fn cluster_target(members: Vec<usize>) -> Target {
    Target {
        demand: Demand::ExactlyOne,
        cover: members.into_iter().map(|node| (node, 1.0)).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "NAME: small\nTYPE: TSP\nDIMENSION: 3\nEDGE_WEIGHT_TYPE: EUC_2D\nNODE_COORD_SECTION\n1 0 0\n2 3 4\n3 0 1.6\nEOF\n";

    const SMALL_GTSP: &str = "NAME : g\nTYPE : GTSP\nDIMENSION : 4\nGTSP_SETS : 2\nEDGE_WEIGHT_TYPE : EXPLICIT\nEDGE_WEIGHT_FORMAT : UPPER_ROW\nEDGE_WEIGHT_SECTION\n1 2\n3 4 5\n6\nGTSP_SET_SECTION:\n1 1 3 -1\n2 2\n 4 -1\n";

    fn error_of(result: Result<Instance, ReadError>) -> (usize, String) {
        match result {
            Ok(_) => panic!("expected an error"),
            Err(ReadError::Syntax { line, message, .. }) => (line, message),
            Err(other) => panic!("expected a syntax error, got {other}"),
        }
    }

    #[test]
    fn reads_coordinates() {
        let instance = read_tsplib_str(SMALL, "small.tsp").unwrap();
        assert_eq!(instance.name(), "small");
        assert_eq!(instance.node_count(), 3);
        assert_eq!(instance.route(), RouteKind::DepotTour { depot: 0 });
        assert_eq!(instance.distance(0, 1), 5.0);
        assert_eq!(instance.distance(0, 2), 2.0);
        assert!(instance
            .nodes()
            .iter()
            .all(|node| node.mandatory && node.cost == 0.0));
        assert_eq!(instance.nodes()[2].label.as_deref(), Some("3"));
        assert!(instance.targets().is_empty());
    }

    #[test]
    fn reads_every_explicit_format() {
        // The matrix d(i, j) = i + j + 1 for i != j (0-based), 4 nodes.
        let d = |i: usize, j: usize| if i == j { 0 } else { i + j + 1 };
        let listing = |format: WeightFormat| -> String {
            format
                .positions(4)
                .map(|(i, j)| d(i, j).to_string())
                .collect::<Vec<_>>()
                .join("\n ")
        };
        for name in [
            "FULL_MATRIX",
            "UPPER_ROW",
            "LOWER_ROW",
            "UPPER_DIAG_ROW",
            "LOWER_DIAG_ROW",
            "UPPER_COL",
        ] {
            let format = WeightFormat::from_keyword(name).unwrap();
            let text = format!(
                "TYPE: TSP\nDIMENSION: 4\nEDGE_WEIGHT_TYPE: EXPLICIT\nEDGE_WEIGHT_FORMAT: {name} \nEDGE_WEIGHT_SECTION\n{}\n",
                listing(format)
            );
            let instance = read_tsplib_str(&text, "x.tsp").unwrap();
            for i in 0..4 {
                for j in 0..4 {
                    assert_eq!(instance.distance(i, j), d(i, j) as f64, "{name} ({i},{j})");
                }
            }
        }
    }

    #[test]
    fn reads_gtsp() {
        let instance = read_gtsplib_str(SMALL_GTSP, "g.gtsp").unwrap();
        assert_eq!(instance.route(), RouteKind::FreeTour);
        assert_eq!(instance.targets().len(), 2);
        assert_eq!(instance.targets()[0].cover, vec![(0, 1.0), (2, 1.0)]);
        assert_eq!(instance.targets()[1].cover, vec![(1, 1.0), (3, 1.0)]);
        assert_eq!(instance.distance(0, 1), 1.0);
        assert_eq!(instance.distance(3, 2), 6.0);
        assert!(instance.nodes().iter().all(|node| !node.mandatory));
    }

    #[test]
    fn huge_dimension_is_refused_fast() {
        let text = "TYPE: TSP\nDIMENSION: 1000000000\nEDGE_WEIGHT_TYPE: EUC_2D\nNODE_COORD_SECTION\n1 0 0\n";
        let (line, message) = error_of(read_tsplib_str(text, "h.tsp"));
        assert_eq!(line, 2);
        assert!(message.contains("DIMENSION: 1000000000"), "{message}");
        let (_, message) = error_of(read_tsplib_str(
            &text.replace("1000000000", "99999999999999999999999"),
            "h",
        ));
        assert!(message.contains("DIMENSION"), "{message}");
    }

    #[test]
    fn hostile_inputs_name_the_culprit() {
        let cases: Vec<(String, usize, &str)> = vec![
            (
                SMALL.replace("3 0 1.6\n", ""),
                8,
                "NODE_COORD_SECTION ends after 2 nodes",
            ),
            (
                SMALL.replace("DIMENSION: 3\n", ""),
                4,
                "NODE_COORD_SECTION before DIMENSION",
            ),
            (
                SMALL.replace("2 3 4", "2 NaN 4"),
                7,
                "coordinate `NaN` of node 2",
            ),
            (SMALL.replace("2 3 4", "2 3 inf"), 7, "coordinate `inf`"),
            (
                SMALL.replace("EUC_2D", "MAN_2D"),
                4,
                "EDGE_WEIGHT_TYPE: MAN_2D",
            ),
            (SMALL.replace("2 3 4", "9 3 4"), 7, "node id `9`"),
            (SMALL.replace("2 3 4", "1 3 4"), 7, "node 1 is given twice"),
            (SMALL.replace("2 3 4", "2 3"), 7, "is not `id x y`"),
            (SMALL.replace("TYPE: TSP", "TYPE: ATSP"), 2, "TYPE: ATSP"),
            (
                SMALL.replace("EOF\n", "4 1 1\n"),
                9,
                "more entries than DIMENSION: 3",
            ),
            (
                SMALL.replace("NAME: small", "FROBNICATE: 1"),
                1,
                "unknown keyword `FROBNICATE`",
            ),
            (
                SMALL.replace("DIMENSION: 3", "DIMENSION: -3"),
                3,
                "DIMENSION: -3",
            ),
            (
                SMALL.replace("NAME: small\n", "NAME: small\nNAME: again\n"),
                2,
                "NAME is given twice",
            ),
            (
                SMALL_GTSP.replace("3 4 5\n", "3 4\n"),
                11,
                "EDGE_WEIGHT_SECTION ends after 5 weights, expected 6",
            ),
            (
                SMALL_GTSP.replace("\n6\n", "\n6 7\n"),
                10,
                "more weights than 6",
            ),
            (
                SMALL_GTSP.replace("\n6\n", "\n6\n7\n"),
                11,
                "more entries than 6",
            ),
            (SMALL_GTSP.replace("3 4 5", "3 -4 5"), 9, "weight `-4`"),
            (
                SMALL_GTSP.replace("1 1 3 -1", "1 1 7 -1"),
                12,
                "node 7, not in 1..=4",
            ),
            (
                SMALL_GTSP.replace("1 1 3 -1", "1 1 2 3 -1"),
                13,
                "node 2 is in set 1 and in set 2",
            ),
            (
                SMALL_GTSP.replace("1 1 3 -1", "1 1 -1"),
                14,
                "node 3 is in no set",
            ),
            (
                SMALL_GTSP.replace("1 1 3 -1", "1 1 1 3 -1"),
                12,
                "node 1 is listed twice in set 1",
            ),
            (
                SMALL_GTSP.replace("GTSP_SETS : 2", "GTSP_SETS : 3"),
                14,
                "has 2 sets, but GTSP_SETS is 3",
            ),
            (
                SMALL_GTSP.replace("GTSP_SETS : 2", "GTSP_SETS : 1"),
                13,
                "more sets than GTSP_SETS: 1",
            ),
            (
                SMALL_GTSP.replace(" 4 -1\n", " 4\n"),
                14,
                "set 2 is not terminated by -1",
            ),
            (
                SMALL_GTSP.replace("UPPER_ROW", "UPPER_ROWS"),
                6,
                "EDGE_WEIGHT_FORMAT: UPPER_ROWS",
            ),
            (
                SMALL_GTSP.replace("EDGE_WEIGHT_FORMAT : UPPER_ROW\n", ""),
                6,
                "EDGE_WEIGHT_SECTION before EDGE_WEIGHT_FORMAT",
            ),
        ];
        let mut mismatches = Vec::new();
        for (text, expected_line, culprit) in cases {
            let reader = if text.contains("GTSP") {
                read_gtsplib_str
            } else {
                read_tsplib_str
            };
            let (line, message) = error_of(reader(&text, "f"));
            if !message.contains(culprit) || line != expected_line {
                mismatches.push(format!(
                    "{culprit} (line {expected_line}): got line {line}: {message}"
                ));
            }
        }
        assert!(mismatches.is_empty(), "{}", mismatches.join("\n"));
    }

    #[test]
    fn asymmetric_full_matrix_is_refused() {
        let text = "TYPE: TSP\nDIMENSION: 2\nEDGE_WEIGHT_TYPE: EXPLICIT\nEDGE_WEIGHT_FORMAT: FULL_MATRIX\nEDGE_WEIGHT_SECTION\n0 1\n2 0\n";
        let (line, message) = error_of(read_tsplib_str(text, "a.tsp"));
        assert_eq!(line, 5);
        assert!(
            message.contains("not symmetric: weight (1, 2) = 1 but (2, 1) = 2"),
            "{message}"
        );
    }

    #[test]
    fn missing_pieces_are_named() {
        let (_, message) = error_of(read_tsplib_str("TYPE: TSP\nEOF\n", "m"));
        assert!(message.contains("DIMENSION is missing"), "{message}");
        let (_, message) = error_of(read_tsplib_str(
            "DIMENSION: 2\nEDGE_WEIGHT_TYPE: GEO\n",
            "m",
        ));
        assert!(
            message.contains("NODE_COORD_SECTION is missing"),
            "{message}"
        );
        let gtsp_keyword = SMALL.replace("NAME: small", "GTSP_SETS: 1");
        let (_, message) = error_of(read_tsplib_str(&gtsp_keyword, "m"));
        assert!(
            message.contains("GTSP_SETS belongs to GTSPLIB"),
            "{message}"
        );
        let no_sets = SMALL_GTSP
            .split("GTSP_SET_SECTION")
            .next()
            .unwrap_or_default();
        let (_, message) = error_of(read_gtsplib_str(no_sets, "m"));
        assert!(message.contains("GTSP_SET_SECTION is missing"), "{message}");
    }

    #[test]
    fn keyword_spellings_and_eof() {
        let text = "NAME:x \r\nTYPE : TSP  \r\nDIMENSION :2\r\nEDGE_WEIGHT_TYPE:CEIL_2D\r\nNODE_COORD_SECTION\r\n 1 0 0 \r\n\r\n2 0.5 0.5\r\n EOF \r\ngarbage after EOF\r\n";
        let instance = read_tsplib_str(text, "x").unwrap();
        assert_eq!(instance.name(), "x");
        assert_eq!(instance.distance(0, 1), 1.0);
    }
}
