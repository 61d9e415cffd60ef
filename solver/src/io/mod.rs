//! Reading and writing instance files: the project's own JSON format
//! ([`json`], `covertour/1`), TSPLIB `.tsp` and GTSPLIB `.gtsp`
//! ([`tsplib`]); and a compact MILP of an instance as LP or MPS text
//! ([`milp`], written only).
//!
//! [`read_instance_file`] recognises the format ([`detect_format`]) and
//! refuses files larger than [`MAX_FILE_BYTES`]. [`read_text_bounded`] and
//! [`write_atomically`] are the file helpers of every reader and writer of
//! the workspace (the `rhtp` scenes and experiment outputs too).

pub mod json;
pub mod milp;
pub mod tsplib;

use std::io::{Read, Write};
use std::path::Path;

use crate::error::{ReadError, TextReadError};
use crate::model::Instance;

pub use json::{read_json_str, to_json_string};
pub use tsplib::{read_gtsplib_str, read_tsplib_str};

/// Largest file [`read_instance_file`] accepts, in bytes (256 MiB).
pub const MAX_FILE_BYTES: u64 = 256 * 1024 * 1024;

/// The instance file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileFormat {
    /// The project's JSON format `covertour/1`.
    Json,
    /// A TSPLIB symmetric TSP file (`.tsp`).
    Tsplib,
    /// A GTSPLIB generalized TSP file (`.gtsp`).
    Gtsplib,
}

/// The text without a leading UTF-8 byte order mark (U+FEFF), which some
/// editors write at the start of a file. Every reader accepts one and
/// ignores it; it changes no line number.
pub(crate) fn without_byte_order_mark(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

/// What the content of a file says about its format, if anything.
fn format_from_content(text: &str) -> Option<FileFormat> {
    let text = without_byte_order_mark(text);
    if text.trim_start().starts_with('{') {
        return Some(FileFormat::Json);
    }
    let mut tsplib = false;
    for line in text.lines() {
        let line = line.trim();
        if !line.starts_with(|c: char| c.is_ascii_alphabetic()) {
            continue;
        }
        let (keyword, value) = match line.split_once(':') {
            Some((keyword, value)) => (keyword.trim(), value.trim()),
            None => (line, ""),
        };
        match (keyword, value) {
            ("GTSP_SETS" | "GTSP_SET_SECTION", _) | ("TYPE", "GTSP") => {
                return Some(FileFormat::Gtsplib)
            }
            ("TYPE", "TSP") | ("NODE_COORD_SECTION" | "EDGE_WEIGHT_SECTION", _) => tsplib = true,
            ("EOF", _) => break,
            _ => {}
        }
    }
    tsplib.then_some(FileFormat::Tsplib)
}

/// What the extension of a path says about its format (case-insensitive).
fn format_from_extension(path: &Path) -> Option<FileFormat> {
    let extension = path.extension()?.to_str()?.to_ascii_lowercase();
    match extension.as_str() {
        "json" => Some(FileFormat::Json),
        "tsp" => Some(FileFormat::Tsplib),
        "gtsp" => Some(FileFormat::Gtsplib),
        _ => None,
    }
}

/// Recognises the format of a file, by content first (a JSON object starting
/// with `{`; a `GTSP_SETS`, `GTSP_SET_SECTION` or `TYPE: GTSP` line for
/// GTSPLIB; `TYPE: TSP`, `NODE_COORD_SECTION` or `EDGE_WEIGHT_SECTION` for
/// TSPLIB), then by the extension `.json`, `.tsp` or `.gtsp`.
pub fn detect_format(path: &Path, text: &str) -> Option<FileFormat> {
    format_from_content(text).or_else(|| format_from_extension(path))
}

/// Reads an instance from text in the given format. `file_name` names the
/// source in error messages (and gives the default instance name).
///
/// # Errors
/// The [`ReadError`] of the format's reader.
pub fn read_instance_str(
    text: &str,
    file_name: &str,
    format: FileFormat,
) -> Result<Instance, ReadError> {
    match format {
        FileFormat::Json => read_json_str(text, file_name),
        FileFormat::Tsplib => read_tsplib_str(text, file_name),
        FileFormat::Gtsplib => read_gtsplib_str(text, file_name),
    }
}

/// Reads an instance file, recognising its format with [`detect_format`].
///
/// # Errors
/// [`ReadError::Io`] if the file cannot be read, [`ReadError::TooLarge`]
/// beyond [`MAX_FILE_BYTES`], [`ReadError::Syntax`] if it is not UTF-8 text
/// (with the line of the first bad byte), [`ReadError::UnknownFormat`] if
/// the format cannot be recognised, and otherwise the reader's errors.
pub fn read_instance_file(path: &Path) -> Result<Instance, ReadError> {
    let file_name = path.display().to_string();
    let text = read_text_capped(path, &file_name)?;
    let format = detect_format(path, &text).ok_or_else(|| ReadError::UnknownFormat {
        file: file_name.clone(),
    })?;
    read_instance_str(&text, &file_name, format)
}

/// Reads a whole file as UTF-8 text, refusing more than `limit` bytes: the
/// size is checked on the metadata before anything is read, and the read
/// itself stops after `limit + 1` bytes (a file that grows meanwhile, or a
/// device whose metadata says nothing, cannot make it allocate more).
///
/// # Errors
/// [`TextReadError::Io`] if the file cannot be opened or read,
/// [`TextReadError::TooLarge`] beyond `limit`, [`TextReadError::NotUtf8`]
/// with the line and offset of the first invalid byte.
pub fn read_text_bounded(path: &Path, limit: u64) -> Result<String, TextReadError> {
    let file = std::fs::File::open(path).map_err(TextReadError::Io)?;
    let size = file.metadata().map_err(TextReadError::Io)?.len();
    if size > limit {
        return Err(TextReadError::TooLarge { size, limit });
    }
    let mut bytes = Vec::with_capacity(usize::try_from(size).unwrap_or(0));
    file.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(TextReadError::Io)?;
    if bytes.len() as u64 > limit {
        return Err(TextReadError::TooLarge {
            size: bytes.len() as u64,
            limit,
        });
    }
    String::from_utf8(bytes).map_err(|error| {
        let offset = error.utf8_error().valid_up_to();
        let line = 1 + error.as_bytes()[..offset]
            .iter()
            .filter(|&&byte| byte == b'\n')
            .count();
        TextReadError::NotUtf8 { line, offset }
    })
}

/// Reads an instance file's text with [`read_text_bounded`] at
/// [`MAX_FILE_BYTES`], its errors as [`ReadError`]s naming the file.
fn read_text_capped(path: &Path, file_name: &str) -> Result<String, ReadError> {
    let file = || file_name.to_string();
    read_text_bounded(path, MAX_FILE_BYTES).map_err(|error| match error {
        TextReadError::Io(source) => ReadError::Io {
            file: file(),
            source,
        },
        TextReadError::TooLarge { size, limit } => ReadError::TooLarge {
            file: file(),
            size,
            limit,
        },
        TextReadError::NotUtf8 { line, .. } => ReadError::Syntax {
            file: file(),
            line,
            message: error.message_without_line(),
        },
    })
}

/// Writes an instance as pretty-printed `covertour/1` JSON
/// ([`to_json_string`]), with a final newline.
///
/// # Errors
/// [`ReadError::Io`] if the file cannot be written.
pub fn write_json_file(instance: &Instance, path: &Path) -> Result<(), ReadError> {
    let mut text = to_json_string(instance);
    text.push('\n');
    write_atomically(path, &text)
}

/// Writes text to a file atomically: into a temporary file beside it
/// (`.<name>.tmp-<pid>`, in the same directory so that the rename cannot
/// cross file systems), flushed to the disk (`fsync`), then renamed into
/// place. A reader never sees a half-written file, and a crash or a kill
/// leaves the old file or the new one, never a mixture.
///
/// # Errors
/// [`ReadError::Io`] naming the file if the temporary file cannot be
/// written, flushed or renamed (the temporary file is removed then).
pub fn write_atomically(path: &Path, text: &str) -> Result<(), ReadError> {
    let file_name = path
        .file_name()
        .map(|name| name.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    let temporary = path.with_file_name(format!(".{file_name}.tmp-{}", std::process::id()));
    let written = std::fs::File::create(&temporary)
        .and_then(|mut file| {
            file.write_all(text.as_bytes())?;
            file.sync_all()
        })
        .and_then(|()| std::fs::rename(&temporary, path));
    written.map_err(|source| {
        let _ = std::fs::remove_file(&temporary);
        ReadError::Io {
            file: path.display().to_string(),
            source,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detects_by_content_then_extension() {
        let path = Path::new("x.txt");
        assert_eq!(
            detect_format(path, "  {\"format\": 1}"),
            Some(FileFormat::Json)
        );
        assert_eq!(
            detect_format(path, "NAME: a\nTYPE: TSP\nDIMENSION: 3\n"),
            Some(FileFormat::Tsplib)
        );
        assert_eq!(
            detect_format(path, "NAME: a\nTYPE : GTSP\n"),
            Some(FileFormat::Gtsplib)
        );
        assert_eq!(
            detect_format(
                path,
                "DIMENSION: 3\nNODE_COORD_SECTION\n1 0 0\nGTSP_SET_SECTION:\n"
            ),
            Some(FileFormat::Gtsplib)
        );
        assert_eq!(
            detect_format(path, "DIMENSION: 3\nEDGE_WEIGHT_SECTION\n"),
            Some(FileFormat::Tsplib)
        );
        assert_eq!(detect_format(path, "hello"), None);
        assert_eq!(
            detect_format(Path::new("a.GTSP"), "hello"),
            Some(FileFormat::Gtsplib)
        );
        assert_eq!(
            detect_format(Path::new("a.tsp"), ""),
            Some(FileFormat::Tsplib)
        );
        assert_eq!(
            detect_format(Path::new("a.json"), ""),
            Some(FileFormat::Json)
        );
    }

    #[test]
    fn file_round_trip_and_errors() {
        let directory = std::env::temp_dir().join(format!("covertour-io-{}", std::process::id()));
        std::fs::create_dir_all(&directory).unwrap();
        let tsp = directory.join("three.tsp");
        std::fs::write(
            &tsp,
            "TYPE: TSP\nDIMENSION: 3\nEDGE_WEIGHT_TYPE: EUC_2D\nNODE_COORD_SECTION\n1 0 0\n2 3 4\n3 6 8\n",
        )
        .unwrap();
        let instance = read_instance_file(&tsp).unwrap();
        assert_eq!(instance.name(), "three");
        let json = directory.join("three.out");
        write_json_file(&instance, &json).unwrap();
        let again = read_instance_file(&json).unwrap();
        assert_eq!(again.nodes(), instance.nodes());
        assert_eq!(again.distance(0, 2), 10.0);

        let binary = directory.join("bad.tsp");
        std::fs::write(&binary, b"TYPE: TSP\n\xff\xfe").unwrap();
        match read_instance_file(&binary) {
            Err(ReadError::Syntax {
                line: 2, message, ..
            }) => assert!(message.contains("UTF-8")),
            other => panic!("unexpected {other:?}"),
        }
        let unknown = directory.join("what.txt");
        std::fs::write(&unknown, "hello").unwrap();
        assert!(matches!(
            read_instance_file(&unknown),
            Err(ReadError::UnknownFormat { .. })
        ));
        assert!(matches!(
            read_instance_file(&directory.join("absent.json")),
            Err(ReadError::Io { .. })
        ));
        std::fs::remove_dir_all(&directory).unwrap();
    }

    #[test]
    fn bounded_reads_and_atomic_writes() {
        let directory =
            std::env::temp_dir().join(format!("covertour-io-helpers-{}", std::process::id()));
        std::fs::create_dir_all(&directory).unwrap();
        let path = directory.join("text.txt");
        write_atomically(&path, "one\ntwo\n").unwrap();
        write_atomically(&path, "three\n").unwrap();
        assert_eq!(read_text_bounded(&path, 6).unwrap(), "three\n");
        let leftovers: Vec<String> = std::fs::read_dir(&directory)
            .unwrap()
            .map(|entry| entry.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(leftovers, ["text.txt"], "no temporary file is left");
        assert!(matches!(
            read_text_bounded(&path, 5),
            Err(TextReadError::TooLarge { size: 6, limit: 5 })
        ));
        std::fs::write(&path, b"a\nb\n\xffc").unwrap();
        let error = read_text_bounded(&path, 100).unwrap_err();
        assert!(matches!(
            error,
            TextReadError::NotUtf8 { line: 3, offset: 4 }
        ));
        assert_eq!(
            error.to_string(),
            "line 3: the file is not UTF-8 text (invalid byte at offset 4)"
        );
        assert!(matches!(
            read_text_bounded(&directory.join("absent"), 100),
            Err(TextReadError::Io(_))
        ));
        let unwritable = directory.join("absent-folder").join("out.txt");
        assert!(matches!(
            write_atomically(&unwritable, "x"),
            Err(ReadError::Io { .. })
        ));
        std::fs::remove_dir_all(&directory).unwrap();
    }

    mod never_panic {
        use super::*;
        use proptest::prelude::*;

        fn read_all(text: &str) {
            for format in [FileFormat::Json, FileFormat::Tsplib, FileFormat::Gtsplib] {
                let _ = read_instance_str(text, "fuzz", format);
            }
            let _ = detect_format(Path::new("fuzz.tsp"), text);
        }

        /// Lines built from TSPLIB/GTSPLIB keywords and number-like tokens.
        fn tsplib_like() -> impl Strategy<Value = String> {
            let keyword = prop_oneof![
                Just("NAME: x".to_string()),
                Just("TYPE: TSP".to_string()),
                Just("TYPE : GTSP".to_string()),
                (0u64..8).prop_map(|n| format!("DIMENSION: {n}")),
                Just("DIMENSION: 1000000000".to_string()),
                (0u64..5).prop_map(|n| format!("GTSP_SETS: {n}")),
                prop::sample::select(vec![
                    "EUC_2D", "CEIL_2D", "ATT", "GEO", "EXPLICIT", "MAN_2D"
                ])
                .prop_map(|rule| format!("EDGE_WEIGHT_TYPE: {rule}")),
                prop::sample::select(vec![
                    "FULL_MATRIX",
                    "UPPER_ROW",
                    "LOWER_ROW",
                    "UPPER_DIAG_ROW",
                    "LOWER_DIAG_ROW",
                    "FUNCTION"
                ])
                .prop_map(|format| format!("EDGE_WEIGHT_FORMAT: {format}")),
                Just("NODE_COORD_SECTION".to_string()),
                Just("EDGE_WEIGHT_SECTION".to_string()),
                Just("DISPLAY_DATA_SECTION".to_string()),
                Just("GTSP_SET_SECTION:".to_string()),
                Just("EOF".to_string()),
                "[-0-9 .eNaif]{0,24}",
                prop::collection::vec(-2i64..9, 0..8).prop_map(|numbers| numbers
                    .iter()
                    .map(i64::to_string)
                    .collect::<Vec<_>>()
                    .join(" ")),
            ];
            prop::collection::vec(keyword, 0..40).prop_map(|lines| lines.join("\n"))
        }

        /// JSON-ish text built from the covertour/1 vocabulary.
        fn json_like() -> impl Strategy<Value = String> {
            let piece = prop::sample::select(vec![
                "{",
                "}",
                "[",
                "]",
                ",",
                ":",
                "\"format\"",
                "\"covertour/1\"",
                "\"route\"",
                "\"path\"",
                "\"tour\"",
                "\"start\"",
                "\"end\"",
                "\"nodes\"",
                "\"cost\"",
                "\"x\"",
                "\"y\"",
                "\"distance\"",
                "\"matrix\"",
                "\"euclidean\"",
                "\"targets\"",
                "\"delta\"",
                "\"cover\"",
                "\"exactly_one\"",
                "true",
                "0",
                "1",
                "0.5",
                "-1",
                "1e400",
                "\"travel_weight\"",
                "\"é\"",
            ]);
            prop::collection::vec(piece, 0..60).prop_map(|pieces| pieces.concat())
        }

        proptest! {
            #![proptest_config(ProptestConfig::with_cases(256))]

            #[test]
            fn arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
                read_all(&String::from_utf8_lossy(&bytes));
            }

            #[test]
            fn arbitrary_strings(text in "\\PC{0,256}") {
                read_all(&text);
            }

            #[test]
            fn tsplib_like_text(text in tsplib_like()) {
                read_all(&text);
            }

            #[test]
            fn json_like_text(text in json_like()) {
                read_all(&text);
            }
        }
    }
}
