//! The project's own JSON format, `covertour/1`.
//!
//! ```json
//! {
//!   "format": "covertour/1",
//!   "name": "tiny",
//!   "route": "path",
//!   "start": 0,
//!   "end": 2,
//!   "travel_weight": 1.0,
//!   "nodes": [
//!     {"cost": 0.0, "x": 0.0, "y": 0.0},
//!     {"cost": 1.0, "x": 1.0, "y": 1.0, "label": "middle"},
//!     {"cost": 0.0, "x": 2.0, "y": 0.0, "mandatory": true}
//!   ],
//!   "distance": "euclidean",
//!   "targets": [{"delta": 0.7, "cover": [[1, 0.8]]}]
//! }
//! ```
//!
//! * `route` is `"path"` (both `start` and `end` required) or `"tour"`
//!   (`start`, and optionally an equal `end`, gives a depot; without `start`
//!   the tour is free).
//! * `distance` is `"euclidean"`, a TSPLIB rule (`"EUC_2D"`, `"CEIL_2D"`,
//!   `"ATT"`, `"GEO"`) or `{"matrix": [[...], ...]}` (full square matrix).
//! * A target has `delta` and `cover` (`[node, probability]` pairs); with
//!   `"exactly_one": true` it is a GTSP cluster and `delta` may be omitted
//!   (it is ignored if given).
//! * `name` is optional (defaults to the file stem), `targets` defaults to
//!   none, `mandatory` to false; every other field is required and unknown
//!   fields are errors.

use std::fmt;

use serde::de::{self, MapAccess, Visitor};
use serde::ser::SerializeMap;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::error::ReadError;
use crate::model::{
    Demand, DistanceSpec, Distances, Instance, Node, RouteKind, Target, TsplibRule,
};

/// The value of the `format` field of every `covertour/1` file.
pub const FORMAT_TAG: &str = "covertour/1";

/// The `distance` string of plain (unrounded) Euclidean distances.
const EUCLIDEAN: &str = "euclidean";

/// Top level of a `covertour/1` file.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonInstance {
    format: FormatTag,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    name: Option<String>,
    route: JsonRoute,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    start: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    end: Option<usize>,
    travel_weight: f64,
    nodes: Vec<JsonNode>,
    distance: JsonDistance,
    #[serde(default)]
    targets: Vec<JsonTarget>,
}

/// The `format` field; deserializing anything but [`FORMAT_TAG`] fails.
struct FormatTag;

/// The `route` field.
#[derive(Serialize, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
enum JsonRoute {
    Path,
    Tour,
}

/// One entry of `nodes`.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonNode {
    cost: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    x: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    y: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    label: Option<String>,
    #[serde(default, skip_serializing_if = "is_false")]
    mandatory: bool,
}

/// One entry of `targets`.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonTarget {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    delta: Option<f64>,
    cover: Vec<(usize, f64)>,
    #[serde(default, skip_serializing_if = "is_false")]
    exactly_one: bool,
}

/// The `distance` field: a rule name or `{"matrix": ...}`.
struct JsonDistance(Distances);

fn is_false(value: &bool) -> bool {
    !*value
}

impl Serialize for FormatTag {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(FORMAT_TAG)
    }
}

impl<'de> Deserialize<'de> for FormatTag {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let tag = String::deserialize(deserializer)?;
        if tag == FORMAT_TAG {
            Ok(FormatTag)
        } else {
            Err(de::Error::custom(format!(
                "`format` is {tag:?}, but this reader supports only {FORMAT_TAG:?}"
            )))
        }
    }
}

impl Serialize for JsonDistance {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match &self.0 {
            Distances::Euclidean => serializer.serialize_str(EUCLIDEAN),
            Distances::Tsplib(rule) => serializer.serialize_str(rule.keyword()),
            Distances::Matrix(rows) => {
                let mut map = serializer.serialize_map(Some(1))?;
                map.serialize_entry("matrix", rows)?;
                map.end()
            }
            Distances::RowMajor(values) => {
                // Square by construction: rows of the square root's length.
                let count = (values.len() as f64).sqrt().round() as usize;
                let rows: Vec<&[f64]> = values.chunks(count.max(1)).collect();
                let mut map = serializer.serialize_map(Some(1))?;
                map.serialize_entry("matrix", &rows)?;
                map.end()
            }
            // Never built here: an oracle's instance is written as its matrix.
            Distances::Lazy(_) => Err(serde::ser::Error::custom(
                "a distance oracle has no file form; write its matrix",
            )),
        }
    }
}

/// Visitor of the `distance` field.
struct DistanceVisitor;

impl<'de> Visitor<'de> for DistanceVisitor {
    type Value = JsonDistance;

    fn expecting(&self, formatter: &mut fmt::Formatter) -> fmt::Result {
        formatter.write_str(
            "`distance`: \"euclidean\", \"EUC_2D\", \"CEIL_2D\", \"ATT\", \"GEO\" or {\"matrix\": [[...]]}",
        )
    }

    fn visit_str<E: de::Error>(self, rule: &str) -> Result<JsonDistance, E> {
        if rule == EUCLIDEAN {
            return Ok(JsonDistance(Distances::Euclidean));
        }
        match TsplibRule::from_keyword(rule) {
            Some(rule) => Ok(JsonDistance(Distances::Tsplib(rule))),
            None => Err(E::custom(format!(
                "unknown `distance` rule {rule:?}: expected \"euclidean\", \"EUC_2D\", \"CEIL_2D\", \"ATT\", \"GEO\" or {{\"matrix\": [[...]]}}"
            ))),
        }
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<JsonDistance, A::Error> {
        let mut matrix: Option<Vec<Vec<f64>>> = None;
        while let Some(key) = map.next_key::<String>()? {
            if key != "matrix" {
                return Err(de::Error::unknown_field(&key, &["matrix"]));
            }
            if matrix.is_some() {
                return Err(de::Error::duplicate_field("matrix"));
            }
            matrix = Some(map.next_value()?);
        }
        matrix
            .map(|rows| JsonDistance(Distances::Matrix(rows)))
            .ok_or_else(|| de::Error::missing_field("matrix"))
    }
}

impl<'de> Deserialize<'de> for JsonDistance {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_any(DistanceVisitor)
    }
}

/// Reads a `covertour/1` instance from JSON text. `file` names the source in
/// error messages; it also gives the default name (its stem) when the file
/// has no `name`.
///
/// # Errors
/// [`ReadError::Syntax`] for malformed JSON, a wrong `format`, unknown or
/// missing fields and inconsistent route ends (with the line, and the field
/// near the error, when serde_json reports a position);
/// [`ReadError::Model`] when the content does not validate
/// (see [`Instance::new`]).
///
/// A leading UTF-8 byte order mark is ignored.
pub fn read_json_str(text: &str, file: &str) -> Result<Instance, ReadError> {
    let text = super::without_byte_order_mark(text);
    let parsed: JsonInstance =
        serde_json::from_str(text).map_err(|error| syntax_from_serde(&error, text, file))?;
    let route = route_of(parsed.route, parsed.start, parsed.end)
        .map_err(|message| syntax(file, 0, message))?;
    let nodes = nodes_of(parsed.nodes).map_err(|message| syntax(file, 0, message))?;
    let targets = targets_of(parsed.targets).map_err(|message| syntax(file, 0, message))?;
    let name = parsed.name.unwrap_or_else(|| file_stem(file));
    Instance::new(
        name,
        route,
        nodes,
        parsed.distance.0,
        parsed.travel_weight,
        targets,
    )
    .map_err(|source| ReadError::Model {
        file: file.to_string(),
        source,
    })
}

/// Writes an instance as pretty-printed `covertour/1` JSON. Reading the text
/// back with [`read_json_str`] gives an equal instance (same name, route,
/// nodes, travel weight, distance specification and values, targets).
pub fn to_json_string(instance: &Instance) -> String {
    let document = json_of(instance);
    // Every number of a validated instance is finite and every key a string,
    // so serialization cannot fail.
    serde_json::to_string_pretty(&document).expect("a validated instance always serializes")
}

fn json_of(instance: &Instance) -> JsonInstance {
    let (route, start, end) = match instance.route() {
        RouteKind::Path { start, end } => (JsonRoute::Path, Some(start), Some(end)),
        RouteKind::DepotTour { depot } => (JsonRoute::Tour, Some(depot), None),
        RouteKind::FreeTour => (JsonRoute::Tour, None, None),
    };
    JsonInstance {
        format: FormatTag,
        name: Some(instance.name().to_string()),
        route,
        start,
        end,
        travel_weight: instance.travel_weight(),
        nodes: instance.nodes().iter().map(json_node_of).collect(),
        distance: JsonDistance(distances_of(instance)),
        targets: instance.targets().iter().map(json_target_of).collect(),
    }
}

fn json_node_of(node: &Node) -> JsonNode {
    JsonNode {
        cost: node.cost,
        x: node.position.map(|position| position.0),
        y: node.position.map(|position| position.1),
        label: node.label.clone(),
        mandatory: node.mandatory,
    }
}

fn json_target_of(target: &Target) -> JsonTarget {
    let (delta, exactly_one) = match target.demand {
        Demand::Probability(delta) => (Some(delta), false),
        Demand::ExactlyOne => (None, true),
    };
    JsonTarget {
        delta,
        cover: target.cover.clone(),
        exactly_one,
    }
}

/// The distance specification of an instance, with the stored (symmetrised)
/// matrix for an explicit one.
fn distances_of(instance: &Instance) -> Distances {
    match instance.distance_spec() {
        DistanceSpec::Euclidean => Distances::Euclidean,
        DistanceSpec::Tsplib(rule) => Distances::Tsplib(*rule),
        DistanceSpec::Matrix | DistanceSpec::Oracle => {
            Distances::Matrix(instance.distance_matrix())
        }
    }
}

fn route_of(
    route: JsonRoute,
    start: Option<usize>,
    end: Option<usize>,
) -> Result<RouteKind, String> {
    match (route, start, end) {
        (JsonRoute::Path, Some(start), Some(end)) => Ok(RouteKind::Path { start, end }),
        (JsonRoute::Path, _, _) => Err("`route` \"path\" needs both `start` and `end`".into()),
        (JsonRoute::Tour, None, None) => Ok(RouteKind::FreeTour),
        (JsonRoute::Tour, None, Some(end)) => Err(format!(
            "`route` \"tour\" has `end` = {end} but no `start`; give the depot as `start`"
        )),
        (JsonRoute::Tour, Some(start), end) => match end {
            Some(end) if end != start => Err(format!(
                "`route` \"tour\" has `start` = {start} but `end` = {end}; a tour's end must equal its start"
            )),
            _ => Ok(RouteKind::DepotTour { depot: start }),
        },
    }
}

fn nodes_of(nodes: Vec<JsonNode>) -> Result<Vec<Node>, String> {
    nodes
        .into_iter()
        .enumerate()
        .map(|(index, node)| {
            let position = match (node.x, node.y) {
                (Some(x), Some(y)) => Some((x, y)),
                (None, None) => None,
                (Some(_), None) => return Err(format!("nodes[{index}] has `x` but no `y`")),
                (None, Some(_)) => return Err(format!("nodes[{index}] has `y` but no `x`")),
            };
            Ok(Node {
                cost: node.cost,
                position,
                label: node.label,
                mandatory: node.mandatory,
            })
        })
        .collect()
}

fn targets_of(targets: Vec<JsonTarget>) -> Result<Vec<Target>, String> {
    targets
        .into_iter()
        .enumerate()
        .map(|(index, target)| {
            let demand = match (target.exactly_one, target.delta) {
                (true, _) => Demand::ExactlyOne,
                (false, Some(delta)) => Demand::Probability(delta),
                (false, None) => {
                    return Err(format!(
                        "targets[{index}] has no `delta` (required unless `exactly_one` is true)"
                    ))
                }
            };
            Ok(Target {
                demand,
                cover: target.cover,
            })
        })
        .collect()
}

fn syntax(file: &str, line: usize, message: String) -> ReadError {
    ReadError::Syntax {
        file: file.to_string(),
        line,
        message,
    }
}

/// The file name without directories and extension.
fn file_stem(file: &str) -> String {
    std::path::Path::new(file)
        .file_stem()
        .map(|stem| stem.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Converts a serde_json error into [`ReadError::Syntax`], keeping its line
/// and naming the field whose key precedes the error position.
fn syntax_from_serde(error: &serde_json::Error, text: &str, file: &str) -> ReadError {
    let (line, column) = (error.line(), error.column());
    let full = error.to_string();
    let position = format!(" at line {line} column {column}");
    let message = full.strip_suffix(&position).unwrap_or(&full);
    let message = match field_before(text, line, column) {
        Some(field) if !message.contains(&format!("`{field}`")) => {
            format!("{message} (in field `{field}`, column {column})")
        }
        _ => format!("{message} (column {column})"),
    };
    syntax(file, line, message)
}

/// The last object key (a `"identifier":` pattern) before a 1-based
/// line/column position of the text, if any.
fn field_before(text: &str, line: usize, column: usize) -> Option<&str> {
    let line_start: usize = text
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum();
    let mut end = (line_start + column).min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let prefix = text.get(..end)?;
    let mut search = prefix;
    while let Some(colon) = search.rfind(':') {
        search = &search[..colon];
        let before = search.trim_end();
        if let Some(key) = before.strip_suffix('"').and_then(quoted_tail) {
            return Some(key);
        }
    }
    None
}

/// For text ending just before a closing quote, the identifier between the
/// opening quote and the end, if it is a plain identifier.
fn quoted_tail(text: &str) -> Option<&str> {
    let open = text.rfind('"')?;
    let key = &text[open + 1..];
    let plain = !key.is_empty()
        && key.len() <= 64
        && key
            .bytes()
            .all(|byte| byte.is_ascii_alphanumeric() || byte == b'_');
    plain.then_some(key)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TINY: &str = r#"{
  "format": "covertour/1",
  "name": "tiny",
  "route": "path",
  "start": 0,
  "end": 2,
  "travel_weight": 1.0,
  "nodes": [
    {"cost": 0.0, "x": 0.0, "y": 0.0},
    {"cost": 1.0, "x": 1.0, "y": 1.0, "label": "middle"},
    {"cost": 0.0, "x": 2.0, "y": 0.0, "mandatory": true}
  ],
  "distance": "euclidean",
  "targets": [{"delta": 0.7, "cover": [[1, 0.8]]}]
}"#;

    fn message_of(result: Result<Instance, ReadError>) -> String {
        match result {
            Ok(_) => panic!("expected an error"),
            Err(error) => error.to_string(),
        }
    }

    fn assert_same(first: &Instance, second: &Instance) {
        assert_eq!(first.name(), second.name());
        assert_eq!(first.route(), second.route());
        assert_eq!(first.nodes(), second.nodes());
        assert_eq!(first.travel_weight(), second.travel_weight());
        assert_eq!(first.distance_spec(), second.distance_spec());
        assert_eq!(first.targets(), second.targets());
        let count = first.node_count();
        for row in 0..count {
            for column in 0..count {
                assert_eq!(first.distance(row, column), second.distance(row, column));
            }
        }
    }

    #[test]
    fn reads_the_documented_example() {
        let instance = read_json_str(TINY, "tiny.json").unwrap();
        assert_eq!(instance.name(), "tiny");
        assert_eq!(instance.route(), RouteKind::Path { start: 0, end: 2 });
        assert_eq!(instance.node_count(), 3);
        assert!(instance.nodes()[2].mandatory);
        assert_eq!(instance.nodes()[1].label.as_deref(), Some("middle"));
        assert_eq!(instance.distance_spec(), &DistanceSpec::Euclidean);
        assert!((instance.distance(0, 1) - 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(instance.targets()[0].demand, Demand::Probability(0.7));
    }

    #[test]
    fn round_trips_every_distance_kind_and_route() {
        let variants = [
            TINY.to_string(),
            TINY.replace("\"euclidean\"", "\"ATT\""),
            TINY.replace(
                "\"euclidean\"",
                r#"{"matrix": [[0, 1.5, 2], [1.5, 0, 0.25], [2, 0.25, 0]]}"#,
            ),
            TINY.replace("\"path\"", "\"tour\"")
                .replace("\"end\": 2,", ""),
            TINY.replace("\"path\"", "\"tour\"")
                .replace("\"start\": 0,", "")
                .replace("\"end\": 2,", "")
                .replace(
                    r#"{"delta": 0.7, "cover": [[1, 0.8]]}"#,
                    r#"{"exactly_one": true, "cover": [[1, 1.0], [2, 1.0]]}"#,
                ),
        ];
        for text in variants {
            let first = read_json_str(&text, "variant.json").unwrap();
            let written = to_json_string(&first);
            let second = read_json_str(&written, "written.json").unwrap();
            assert_same(&first, &second);
        }
    }

    #[test]
    fn free_tour_and_depot_tour() {
        let free = TINY
            .replace("\"path\"", "\"tour\"")
            .replace("\"start\": 0,", "")
            .replace("\"end\": 2,", "");
        assert_eq!(
            read_json_str(&free, "f").unwrap().route(),
            RouteKind::FreeTour
        );
        let depot = TINY
            .replace("\"path\"", "\"tour\"")
            .replace("\"end\": 2,", "\"end\": 0,");
        assert_eq!(
            read_json_str(&depot, "d").unwrap().route(),
            RouteKind::DepotTour { depot: 0 }
        );
        let mismatched = TINY.replace("\"path\"", "\"tour\"");
        assert!(message_of(read_json_str(&mismatched, "m")).contains("`end` = 2"));
    }

    #[test]
    fn missing_name_defaults_to_file_stem() {
        let text = TINY.replace("\"name\": \"tiny\",", "");
        let instance = read_json_str(&text, "/some/dir/stem.json").unwrap();
        assert_eq!(instance.name(), "stem");
    }

    #[test]
    fn wrong_format_is_named() {
        let text = TINY.replace("covertour/1", "covertour/2");
        let message = message_of(read_json_str(&text, "f.json"));
        assert!(message.contains("covertour/2"), "{message}");
        assert!(message.contains("f.json:2:"), "{message}");
    }

    #[test]
    fn unknown_key_is_named() {
        let text = TINY.replace("\"cost\": 1.0,", "\"cost\": 1.0, \"colour\": 3,");
        let message = message_of(read_json_str(&text, "f.json"));
        assert!(message.contains("colour"), "{message}");
        assert!(message.contains("f.json:10:"), "{message}");
        let top = TINY.replace("\"name\"", "\"nmae\"");
        assert!(message_of(read_json_str(&top, "f")).contains("nmae"));
    }

    #[test]
    fn wrong_type_names_the_field() {
        let text = TINY.replace("\"travel_weight\": 1.0", "\"travel_weight\": \"heavy\"");
        let message = message_of(read_json_str(&text, "f.json"));
        assert!(message.contains("travel_weight"), "{message}");
        assert!(message.contains("f.json:7:"), "{message}");
    }

    #[test]
    fn invalid_values_are_named() {
        let cases = [
            (
                TINY.replace("\"cost\": 1.0", "\"cost\": -1.0"),
                "nodes[1].cost",
            ),
            (TINY.replace("[1, 0.8]", "[1, 1.5]"), "probability"),
            (
                TINY.replace("\"delta\": 0.7", "\"delta\": 0"),
                "targets[0].delta",
            ),
            (
                TINY.replace("\"delta\": 0.7, ", ""),
                "targets[0] has no `delta`",
            ),
            (
                TINY.replace(
                    "\"euclidean\"",
                    r#"{"matrix": [[0, 1, 2], [1, 0, 3], [2, 4, 0]]}"#,
                ),
                "not symmetric",
            ),
            (TINY.replace("\"euclidean\"", "\"MAN_2D\""), "MAN_2D"),
            (
                TINY.replace("\"y\": 1.0, ", ""),
                "nodes[1] has `x` but no `y`",
            ),
            (
                TINY.replace("\"end\": 2,", ""),
                "needs both `start` and `end`",
            ),
            (TINY.replace("\"end\": 2", "\"end\": 7"), "end"),
            (TINY.replace("\"path\"", "\"loop\""), "loop"),
        ];
        for (text, culprit) in cases {
            let message = message_of(read_json_str(&text, "f.json"));
            assert!(message.contains(culprit), "{culprit}: {message}");
        }
    }

    #[test]
    fn garbage_is_a_syntax_error() {
        for text in ["", "{", "[]", "{\"format\": 3}", "null", "{\"format\""] {
            assert!(matches!(
                read_json_str(text, "g"),
                Err(ReadError::Syntax { .. })
            ));
        }
    }
}
