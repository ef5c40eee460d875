//! The error type of the mocap readers and writers.

use std::fmt;
use std::path::PathBuf;

/// What went wrong while reading or writing motion-capture data.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MocapErrorKind {
    /// The file could not be read or written.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// The file holds nothing but white space and comments.
    #[error("the file is empty")]
    Empty,
    /// The file holds bytes that are not text (NUL bytes or invalid UTF-8).
    #[error("the file is not text (binary data)")]
    Binary,
    /// A line does not fit the format.
    #[error("{0}")]
    Syntax(String),
    /// A token that should be a number is not one.
    #[error("`{0}` is not a number")]
    NotANumber(String),
    /// A number is NaN or infinite where a finite value is required.
    #[error("`{0}` is not a finite number")]
    NonFinite(String),
    /// A bone name that the skeleton does not define.
    #[error("unknown bone `{0}`")]
    UnknownBone(String),
    /// A bone was defined twice.
    #[error("bone `{0}` is defined twice")]
    DuplicateBone(String),
    /// A bone line of an AMC frame has the wrong number of values.
    #[error("bone `{bone}` has {found} values, the skeleton gives it {expected} DOFs")]
    WrongValueCount {
        /// The bone.
        bone: String,
        /// How many DOFs the skeleton gives it.
        expected: usize,
        /// How many values the line holds.
        found: usize,
    },
    /// Frame numbers must run 1, 2, 3, … without gaps or repeats.
    #[error("expected frame number {expected}, found {found}")]
    FrameSequence {
        /// The number that should come next.
        expected: usize,
        /// The number found.
        found: String,
    },
    /// A frame does not list every bone with DOFs.
    #[error("frame {frame} does not give bone `{bone}` (truncated frame?)")]
    MissingBone {
        /// The frame number.
        frame: usize,
        /// The missing bone.
        bone: String,
    },
    /// A frame lists a bone twice.
    #[error("frame {frame} gives bone `{bone}` twice")]
    RepeatedBone {
        /// The frame number.
        frame: usize,
        /// The repeated bone.
        bone: String,
    },
    /// The `:hierarchy` names a bone that `:bonedata` does not define.
    #[error("the hierarchy names undefined bone `{0}`")]
    UndefinedInHierarchy(String),
    /// The `:hierarchy` is not a tree rooted at `root`.
    #[error("the hierarchy is not a tree: {0}")]
    HierarchyCycle(String),
    /// A bone is not connected to the root.
    #[error("bone `{0}` is not connected to the root by the hierarchy")]
    Disconnected(String),
    /// The data does not belong to this skeleton.
    #[error("does not match the skeleton: {0}")]
    SkeletonMismatch(String),
    /// The motion has no frames.
    #[error("the motion has no frames")]
    NoFrames,
}

/// An error of the mocap module: what went wrong, and where (file and 1-based line).
#[derive(Debug, thiserror::Error)]
pub struct MocapError {
    /// The file, when known.
    pub path: Option<PathBuf>,
    /// The 1-based line, when the error belongs to one.
    pub line: Option<usize>,
    /// What went wrong (its message is part of this error's own; it is not repeated as a
    /// source).
    pub kind: MocapErrorKind,
}

impl MocapError {
    /// An error at a line of an unnamed text.
    pub(crate) fn at(line: usize, kind: MocapErrorKind) -> Self {
        Self {
            path: None,
            line: Some(line),
            kind,
        }
    }

    /// An error that belongs to no particular line.
    pub(crate) fn whole(kind: MocapErrorKind) -> Self {
        Self {
            path: None,
            line: None,
            kind,
        }
    }

    /// Attaches the file name (keeping one that is already there).
    pub(crate) fn in_file(mut self, path: impl Into<PathBuf>) -> Self {
        if self.path.is_none() {
            self.path = Some(path.into());
        }
        self
    }
}

impl fmt::Display for MocapError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (&self.path, self.line) {
            (Some(p), Some(l)) => write!(f, "{}:{}: {}", p.display(), l, self.kind),
            (Some(p), None) => write!(f, "{}: {}", p.display(), self.kind),
            (None, Some(l)) => write!(f, "line {}: {}", l, self.kind),
            (None, None) => write!(f, "{}", self.kind),
        }
    }
}

/// Reads a file as text, rejecting binary data, with the path in any error.
pub(crate) fn read_text(path: &std::path::Path) -> Result<String, MocapError> {
    let bytes = std::fs::read(path).map_err(|e| MocapError::whole(e.into()).in_file(path))?;
    text_from_bytes(bytes).map_err(|e| e.in_file(path))
}

/// Turns bytes into text, rejecting NUL bytes and invalid UTF-8.
pub(crate) fn text_from_bytes(bytes: Vec<u8>) -> Result<String, MocapError> {
    if bytes.contains(&0) {
        return Err(MocapError::whole(MocapErrorKind::Binary));
    }
    String::from_utf8(bytes).map_err(|_| MocapError::whole(MocapErrorKind::Binary))
}

/// Parses a finite number; `line` is used for the error.
pub(crate) fn parse_finite(token: &str, line: usize) -> Result<f64, MocapError> {
    let v: f64 = token
        .parse()
        .map_err(|_| MocapError::at(line, MocapErrorKind::NotANumber(token.to_string())))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(MocapError::at(
            line,
            MocapErrorKind::NonFinite(token.to_string()),
        ))
    }
}
