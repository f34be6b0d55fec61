//! RON text files: scenes, terrain descriptors and a scene's `game:` section all parse the same
//! way and report mistakes the same way — one error type, [`RonFileError`], that names the file
//! and the 1-based line (and column, for syntax), and the line helpers that checks made after
//! parsing use to point at the field they are about.
//!
//! ```
//! use engine::ron_file::{RonFileError, RonText};
//! use std::path::Path;
//!
//! #[derive(serde::Deserialize)]
//! struct Ship {
//!     speed: f32,
//! }
//!
//! let text = "// a ship\n(\n    speed: -3,\n)";
//! let file = RonText::new(Path::new("ship.ron"), text);
//! let ship: Ship = file.parse().expect("valid RON");
//! let err = file.invalid("speed", format!("speed must be positive, got {}", ship.speed));
//! assert_eq!(err.to_string(), "ship.ron:3: speed must be positive, got -3");
//! assert_eq!(err.line(), 3);
//! ```
use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};

/// A RON file that does not parse, or that parses but holds a value that makes no sense.
#[derive(Debug, thiserror::Error)]
pub enum RonFileError {
    /// RON syntax, a missing or unknown field, or a field of the wrong type.
    #[error("{}:{line}:{column}: {source}", path.display())]
    Syntax {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the parser said.
        #[source]
        source: ron::Error,
    },
    /// Parsed, but wrong: a value out of range, an unknown name, a name used twice.
    #[error("{}:{line}: {message}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// 1-based line of the field or entry concerned (best effort: its first mention).
        line: usize,
        /// What is wrong.
        message: String,
    },
}

impl RonFileError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            RonFileError::Syntax { path, .. } | RonFileError::Invalid { path, .. } => path,
        }
    }

    /// The 1-based line the error points at.
    pub fn line(&self) -> usize {
        match self {
            RonFileError::Syntax { line, .. } | RonFileError::Invalid { line, .. } => *line,
        }
    }
}

/// The text of one RON file with its path: parses it and makes errors that point into it.
#[derive(Debug, Clone, Copy)]
pub struct RonText<'a> {
    /// The file, as errors name it.
    pub path: &'a Path,
    /// Its whole text.
    pub text: &'a str,
}

impl<'a> RonText<'a> {
    /// The text of the file at `path`.
    pub fn new(path: &'a Path, text: &'a str) -> Self {
        Self { path, text }
    }

    /// Parses the text, with `Some(..)` implicit for optional fields (`far: 500` as well as
    /// `far: Some(500)`), as scene files are written.
    pub fn parse<T: DeserializeOwned>(&self) -> Result<T, RonFileError> {
        self.parse_with(
            ron::Options::default()
                .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME),
        )
    }

    /// Parses the text with the given options.
    pub fn parse_with<T: DeserializeOwned>(
        &self,
        options: ron::Options,
    ) -> Result<T, RonFileError> {
        options
            .from_str::<T>(self.text)
            .map_err(|e| RonFileError::Syntax {
                path: self.path.to_path_buf(),
                line: e.span.start.line.max(1),
                column: e.span.start.col.max(1),
                source: e.code,
            })
    }

    /// The 1-based line where `needle` first appears outside a `//` comment, or 1.
    pub fn line_of(&self, needle: &str) -> usize {
        line_of(self.text, needle)
    }

    /// An [`RonFileError::Invalid`] at the first mention of `needle`.
    pub fn invalid(&self, needle: &str, message: impl Into<String>) -> RonFileError {
        self.invalid_at(self.line_of(needle), message)
    }

    /// An [`RonFileError::Invalid`] at `line`.
    pub fn invalid_at(&self, line: usize, message: impl Into<String>) -> RonFileError {
        RonFileError::Invalid {
            path: self.path.to_path_buf(),
            line,
            message: message.into(),
        }
    }
}

/// The 1-based line where `needle` first appears in `text` outside a `//` comment, or 1.
pub fn line_of(text: &str, needle: &str) -> usize {
    line_of_from(text, 1, needle)
}

/// The 1-based line where `needle` first appears in `text` outside a `//` comment on line
/// `from` or after it; `from` when it does not appear there.
pub fn line_of_from(text: &str, from: usize, needle: &str) -> usize {
    let skip = from.max(1) - 1;
    text.lines()
        .skip(skip)
        .position(|line| {
            let code = line.find("//").map_or(line, |at| &line[..at]);
            code.contains(needle)
        })
        .map_or(from.max(1), |at| skip + at + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_of_skips_comments_and_falls_back_to_the_first_line() {
        let text =
            "// the size of the field\n(\n    size: 4096.0, // size\n    height_scale: 1,\n)";
        assert_eq!(
            line_of(text, "size"),
            3,
            "the commented mention on line 1 does not count"
        );
        assert_eq!(line_of(text, "height_scale"), 4);
        assert_eq!(line_of(text, "missing"), 1);
    }

    #[test]
    fn line_of_from_starts_at_the_given_line() {
        let text = "a: 1\nb: 2\na: 3\n";
        assert_eq!(line_of_from(text, 2, "a:"), 3);
        assert_eq!(line_of_from(text, 1, "a:"), 1);
        assert_eq!(line_of_from(text, 2, "zzz"), 2, "not found: the line given");
    }

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Probe {
        size: f32,
        far: Option<f32>,
    }

    #[test]
    fn syntax_errors_name_the_file_line_and_column() {
        let file = RonText::new(Path::new("dir/probe.ron"), "(\n  size: 1,\n  sise: 2,\n)");
        let err = file.parse::<Probe>().expect_err("an unknown field");
        assert!(
            matches!(err, RonFileError::Syntax { line: 3, .. }),
            "the misspelt field's line: {err:?}"
        );
        assert!(err.to_string().starts_with("dir/probe.ron:3:"), "{err}");
        assert_eq!(err.path(), Path::new("dir/probe.ron"));
    }

    #[test]
    fn optional_fields_take_a_bare_value() {
        let file = RonText::new(Path::new("p.ron"), "(size: 1, far: 500)");
        let probe: Probe = file.parse().expect("implicit Some");
        assert_eq!(probe.far, Some(500.0));
    }
}
