//! Errors of the simulation library, each with the exit code the binary reports.

use std::fmt;
use std::path::PathBuf;

/// A problem in a scenario: where it is and what is allowed.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioError {
    /// The scenario's file (or `<built-in NAME>`); empty for a scenario changed from code
    /// (a parameter path set by a study, Python or the page).
    pub file: String,
    /// 1-based line, when it could be located.
    pub line: Option<usize>,
    /// Dotted field path, e.g. `controller.observer.k1` (empty for whole-file problems).
    pub field: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl ScenarioError {
    /// A problem with the whole file (no line, no field).
    pub fn whole_file(file: &str, message: &str) -> Self {
        Self {
            file: file.into(),
            line: None,
            field: String::new(),
            message: message.into(),
        }
    }

    /// A problem with the parameter at `path`, not tied to a file.
    pub fn at_path(path: &str, message: impl Into<String>) -> Self {
        Self {
            file: String::new(),
            line: None,
            field: path.into(),
            message: message.into(),
        }
    }
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut sep = "";
        if !self.file.is_empty() {
            write!(f, "{}", self.file)?;
            if let Some(l) = self.line {
                write!(f, ":{l}")?;
            }
            sep = ": ";
        }
        if self.field.is_empty() {
            write!(f, "{sep}{}", self.message)
        } else {
            write!(f, "{sep}{}: {}", self.field, self.message)
        }
    }
}

impl std::error::Error for ScenarioError {}

/// Any failure of a library call.
#[derive(Debug)]
pub enum Error {
    /// Bad input: a scenario that does not parse or breaks a range.
    Scenario(ScenarioError),
    /// Reading or writing a file failed.
    Io {
        /// The path involved.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A simulation could not be completed numerically.
    Numerical(String),
    /// The command was asked to stop (Ctrl-C, SIGTERM) and did.
    Interrupted,
    /// A fault of rsmc itself, not of the input or the disk: data of ours that did not
    /// serialise, a template that did not render, a writer thread that panicked.
    Internal {
        /// What was being made (a file name, "stdout").
        what: String,
        /// What went wrong.
        message: String,
    },
}

impl Error {
    /// The process exit code for this error (documented in the README): 2 bad input,
    /// 3 numerical failure, 4 I/O failure, 70 internal error (sysexits' EX_SOFTWARE),
    /// 130 interrupted.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Scenario(_) => 2,
            Error::Numerical(_) => 3,
            Error::Io { .. } => 4,
            Error::Internal { .. } => 70,
            Error::Interrupted => 130,
        }
    }

    /// A fault of rsmc's own while making `what`.
    pub fn internal(what: impl fmt::Display, message: impl fmt::Display) -> Self {
        Error::Internal {
            what: what.to_string(),
            message: message.to_string(),
        }
    }

    /// Wraps an I/O error with its path.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Scenario(e) => write!(f, "{e}"),
            Error::Io { path, source } => write!(f, "{}: {source}", path.display()),
            Error::Numerical(m) => write!(f, "numerical failure: {m}"),
            Error::Interrupted => write!(f, "interrupted"),
            Error::Internal { what, message } => {
                write!(f, "internal error (please report) making {what}: {message}")
            }
        }
    }
}

impl std::error::Error for Error {}

impl From<ScenarioError> for Error {
    fn from(e: ScenarioError) -> Self {
        Error::Scenario(e)
    }
}
