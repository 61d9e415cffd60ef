//! Error reporting shared by the `covertour` and `rhtp` binaries.

/// The error and its causes as one line: `a: b: c`, leaving out a cause
/// whose text the line already holds (library errors such as
/// `covertour::ReadError` already show their source), with any line break
/// of a message turned into a space.
pub fn one_line(error: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in error.chain() {
        let text = cause.to_string().replace(['\r', '\n'], " ");
        if line.contains(text.trim()) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(text.trim());
    }
    line
}
