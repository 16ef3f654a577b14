//! Reading and writing files: the only module that touches the file system.
//!
//! Outputs are written atomically: to a temporary file in the target directory, then renamed
//! into place, so that an interrupted run never leaves a partial file. A run with several
//! outputs writes them through [`staged::Staged`], which moves them into place together or
//! not at all. [`finite`] keeps NaN and infinity out of every output.

pub mod csv;
mod decimal;
pub mod files;
pub mod finite;
pub mod fuzz;
pub mod run_record;
pub mod staged;

use std::io::Write;
use std::path::Path;

use crate::error::{Error, Result};

/// Reads a whole file to bytes, with the path in the error.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|source| Error::Io {
        path: path.into(),
        source,
    })
}

/// Reads a whole UTF-8 text file (a byte-order mark is skipped). A byte that is not UTF-8 is
/// one [`Error::Parse`] naming the path and the 1-based line of the first bad byte.
pub fn read_text(path: &Path) -> Result<String> {
    let mut bytes = read_bytes(path)?;
    if bytes.starts_with(b"\xEF\xBB\xBF") {
        bytes.drain(..3);
    }
    // no copy when the bytes are valid
    String::from_utf8(bytes).or_else(|e| decode_utf8(path, e.as_bytes()))
}

/// Decodes UTF-8 bytes (skipping a byte-order mark); an invalid byte is an error with the
/// 1-based line and the byte, and the hint that Latin-1 logs need a mapping.
pub fn decode_utf8(path: &Path, bytes: &[u8]) -> Result<String> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    match std::str::from_utf8(bytes) {
        Ok(s) => Ok(s.to_string()),
        Err(e) => {
            let at = e.valid_up_to();
            let line = bytes[..at].iter().filter(|&&b| b == b'\n').count() + 1;
            Err(Error::Parse {
                path: path.into(),
                message: format!(
                    "line {line}: byte 0x{:02X} is not valid UTF-8: expected UTF-8 text (a Latin-1 \
                     telemetry log can be read with a mapping that sets encoding = \"latin-1\")",
                    bytes[at]
                ),
            })
        }
    }
}

/// Parses a TOML document into `T`. An empty document is an [`Error::EmptyFile`] that says
/// what was `expected`; a syntax error, an unknown key or a missing key is an
/// [`Error::Parse`] naming the line.
pub fn parse_toml<T: serde::de::DeserializeOwned>(
    path: &Path,
    text: &str,
    expected: &str,
) -> Result<T> {
    if text.trim().is_empty() {
        return Err(Error::EmptyFile {
            path: path.into(),
            expected: expected.into(),
        });
    }
    toml::from_str(text).map_err(|e| Error::Parse {
        path: path.into(),
        message: toml_message(&e, text),
    })
}

/// A one-line TOML error message with the line number of the offending key.
pub fn toml_message(e: &toml::de::Error, text: &str) -> String {
    toml_message_at(e.message(), e.span(), text)
}

/// [`toml_message`] from an error's message and byte span in `text`.
pub fn toml_message_at(message: &str, span: Option<std::ops::Range<usize>>, text: &str) -> String {
    let msg = message.trim().replace('\n', " ");
    match span {
        Some(span) => {
            let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
            format!("line {line}: {msg}")
        }
        None => msg,
    }
}

/// Writes `bytes` to `path` atomically (temporary file + rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.into(),
        source,
    })?;
    let file_name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{file_name}.tmp{}", std::process::id()));
    let io_err = |source| Error::Io {
        path: tmp.clone(),
        source,
    };
    {
        let mut f = std::fs::File::create(&tmp).map_err(io_err)?;
        f.write_all(bytes).map_err(io_err)?;
        f.sync_all().map_err(io_err)?;
    }
    std::fs::rename(&tmp, path).map_err(|source| Error::Io {
        path: path.into(),
        source,
    })
}
