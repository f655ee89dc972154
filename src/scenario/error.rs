//! Scenario errors: where a problem is (file, line, column, key) and what is allowed.

use std::fmt;

/// Where a problem is: a file (a path, "<built-in>" or "--set") and, when known, a 1-based line and column.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// The file label: a path, "<built-in>" or "--set".
    pub file: String,
    /// 1-based line and column, when known.
    pub line_col: Option<(usize, usize)>,
}

impl Location {
    /// A location with a known line and column.
    pub fn at(file: &str, line: usize, column: usize) -> Self {
        Location {
            file: file.to_string(),
            line_col: Some((line, column)),
        }
    }

    /// A location naming only the file.
    pub fn file(file: &str) -> Self {
        Location {
            file: file.to_string(),
            line_col: None,
        }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line_col {
            Some((line, col)) => write!(f, "{}:{line}:{col}", self.file),
            None => write!(f, "{}", self.file),
        }
    }
}

/// One problem with a scenario. Displays as `FILE:LINE:COL: KEY: MESSAGE`
/// (the line and column are left out when unknown, the key when there is none).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{at}: cannot read the file: {message}")]
    Io { at: Location, message: String },
    /// The text is not valid TOML; the message is toml's own.
    #[error("{at}: invalid TOML: {message}")]
    Syntax { at: Location, message: String },
    /// A key or table the schema does not have.
    #[error("{at}: {key}: {message}")]
    UnknownKey {
        at: Location,
        key: String,
        message: String,
        allowed: Vec<String>,
    },
    /// A value of the wrong TOML type.
    #[error("{at}: {key}: expected {expected}, got {got}")]
    WrongType {
        at: Location,
        key: String,
        expected: String,
        got: String,
    },
    /// A value of the right type outside the allowed range or set.
    #[error("{at}: {key}: expected {expected}, got {got}")]
    OutOfRange {
        at: Location,
        key: String,
        expected: String,
        got: String,
    },
    /// Any other rule: cross-field constraints, the world fit, methods and selectors.
    #[error("{at}: {key}: {message}")]
    Invalid {
        at: Location,
        key: String,
        message: String,
    },
}

impl ScenarioError {
    /// Where the problem is.
    pub fn location(&self) -> &Location {
        match self {
            ScenarioError::Io { at, .. }
            | ScenarioError::Syntax { at, .. }
            | ScenarioError::UnknownKey { at, .. }
            | ScenarioError::WrongType { at, .. }
            | ScenarioError::OutOfRange { at, .. }
            | ScenarioError::Invalid { at, .. } => at,
        }
    }

    /// The file label.
    pub fn file(&self) -> &str {
        &self.location().file
    }

    /// The 1-based line, when known.
    pub fn line(&self) -> Option<usize> {
        self.location().line_col.map(|(l, _)| l)
    }

    /// The 1-based column, when known.
    pub fn column(&self) -> Option<usize> {
        self.location().line_col.map(|(_, c)| c)
    }

    /// The dotted key, or "" for file-level problems (unreadable file, invalid TOML).
    pub fn key(&self) -> &str {
        match self {
            ScenarioError::Io { .. } | ScenarioError::Syntax { .. } => "",
            ScenarioError::UnknownKey { key, .. }
            | ScenarioError::WrongType { key, .. }
            | ScenarioError::OutOfRange { key, .. }
            | ScenarioError::Invalid { key, .. } => key,
        }
    }

    /// The message: everything after `FILE:LINE:COL: KEY: `.
    pub fn message(&self) -> String {
        match self {
            ScenarioError::Io { message, .. } => format!("cannot read the file: {message}"),
            ScenarioError::Syntax { message, .. } => format!("invalid TOML: {message}"),
            ScenarioError::UnknownKey { message, .. } | ScenarioError::Invalid { message, .. } => {
                message.clone()
            }
            ScenarioError::WrongType { expected, got, .. }
            | ScenarioError::OutOfRange { expected, got, .. } => {
                format!("expected {expected}, got {got}")
            }
        }
    }
}

/// All problems found in one scenario, in file order; displays one per line.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioErrors(pub Vec<ScenarioError>);

impl ScenarioErrors {
    /// The individual problems.
    pub fn errors(&self) -> &[ScenarioError] {
        &self.0
    }
}

impl fmt::Display for ScenarioErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, e) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{e}")?;
        }
        Ok(())
    }
}

impl std::error::Error for ScenarioErrors {}

impl From<ScenarioError> for ScenarioErrors {
    fn from(e: ScenarioError) -> Self {
        ScenarioErrors(vec![e])
    }
}
