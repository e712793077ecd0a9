//! Errors from loading map and traffic-preset files.

use std::path::{Path, PathBuf};

/// Why a map or traffic-preset file could not be loaded.
///
/// Every variant names the file; parse errors give line and column (1-based), semantic errors
/// give the field path (e.g. `segment[2].signal[0].stop_line_m`) and what is allowed there.
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The operating-system error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not valid TOML, or does not have the expected shape (unknown field, wrong type,
    /// unknown variant, missing field).
    #[error("{file}:{line}:{column}: {message}")]
    Parse {
        /// The file.
        file: PathBuf,
        /// 1-based line of the offending text.
        line: usize,
        /// 1-based column (in characters) of the offending text.
        column: usize,
        /// The parser's description, naming the key and, for unknown keys, the expected ones.
        message: String,
    },
    /// The file is larger than the loader accepts.
    #[error(
        "{file}: the file is {bytes} bytes, more than the limit of {limit_bytes} bytes ({what})"
    )]
    TooLarge {
        /// The file.
        file: PathBuf,
        /// Its size, bytes.
        bytes: u64,
        /// The limit, bytes.
        limit_bytes: u64,
        /// What the limit is for (e.g. "a map file").
        what: &'static str,
    },
    /// The file parses but a value is out of range or inconsistent.
    #[error("{file}: {field}: {problem}; allowed: {allowed}")]
    Invalid {
        /// The file.
        file: PathBuf,
        /// Path of the offending field, e.g. `segment[1].grade[3].s_m`.
        field: String,
        /// What is wrong with the value found.
        problem: String,
        /// What would be accepted.
        allowed: String,
    },
}

impl MapError {
    /// Builds a parse error from a `toml` error and the source text it came from.
    pub(crate) fn from_toml(file: PathBuf, text: &str, err: &toml::de::Error) -> Self {
        let (line, column) = match err.span() {
            Some(span) => line_column(text, span.start),
            None => (1, 1),
        };
        MapError::Parse {
            file,
            line,
            column,
            message: err.message().trim().to_string(),
        }
    }
}

/// Reads `path` as UTF-8 text, refusing a file larger than `limit_bytes` (checked before the
/// file is read, and again on what was read, as the file may grow in between).
pub fn read_limited(path: &Path, limit_bytes: u64, what: &'static str) -> Result<String, MapError> {
    let io = |source| MapError::Io {
        file: path.to_path_buf(),
        source,
    };
    let too_large = |bytes| MapError::TooLarge {
        file: path.to_path_buf(),
        bytes,
        limit_bytes,
        what,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let declared = file.metadata().map_err(io)?.len();
    if declared > limit_bytes {
        return Err(too_large(declared));
    }
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(&mut std::io::Read::take(file, limit_bytes + 1), &mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > limit_bytes {
        return Err(too_large(bytes.len() as u64));
    }
    String::from_utf8(bytes).map_err(|e| {
        io(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        ))
    })
}

/// 1-based (line, column) of byte offset `offset` in `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    (line, column)
}

/// Collects semantic errors for one file; the first one found is reported.
pub(crate) struct Checker<'a> {
    pub file: &'a std::path::Path,
}

impl Checker<'_> {
    pub fn invalid(
        &self,
        field: impl Into<String>,
        problem: impl Into<String>,
        allowed: impl Into<String>,
    ) -> MapError {
        MapError::Invalid {
            file: self.file.to_path_buf(),
            field: field.into(),
            problem: problem.into(),
            allowed: allowed.into(),
        }
    }

    /// `Ok` if `value` is finite and in `[lo, hi]`.
    pub fn range(
        &self,
        field: &str,
        value: f64,
        lo: f64,
        hi: f64,
        unit: &str,
    ) -> Result<(), MapError> {
        if value.is_finite() && value >= lo && value <= hi {
            Ok(())
        } else {
            Err(self.invalid(
                field,
                format!("value {value} is out of range"),
                format!("{lo} to {hi} {unit}"),
            ))
        }
    }

    /// `Ok` if `value` is finite and strictly positive and at most `hi`.
    pub fn positive(&self, field: &str, value: f64, hi: f64, unit: &str) -> Result<(), MapError> {
        if value.is_finite() && value > 0.0 && value <= hi {
            Ok(())
        } else {
            Err(self.invalid(
                field,
                format!("value {value} is not positive or too large"),
                format!("greater than 0 and at most {hi} {unit}"),
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::line_column;

    #[test]
    fn line_and_column_are_one_based() {
        let text = "a = 1\nbb = 2\n";
        assert_eq!(line_column(text, 0), (1, 1));
        assert_eq!(line_column(text, 6), (2, 1));
        assert_eq!(line_column(text, 9), (2, 4));
    }
}
