//! One error type for the whole pipeline, with the exit code a stage returns.
//!
//! Bad input (config keys, values, input artifacts) is exit code 2, detected
//! numerical instability is exit code 3, Ctrl-C exit code 130, anything else (I/O failures of the
//! machine, internal errors) is exit code 1.

use std::fmt;
use std::path::PathBuf;

#[derive(Debug)]
pub enum Error {
    /// A config key has a value outside what the model allows.
    ConfigValue { key: String, value: String, allowed: String },
    /// The config could not be read or parsed (unknown key, wrong type, syntax).
    ConfigParse { source_name: String, message: String },
    /// An input artifact is missing, corrupt or has the wrong columns.
    Input { file: PathBuf, message: String },
    /// A command-line argument is wrong.
    Usage(String),
    /// A computation became unstable (NaN, blow-up); nothing was written.
    Numerical(String),
    /// Writing an artifact failed.
    Io { path: PathBuf, message: String },
    /// A model failed in a way that is not the user's input.
    Internal(String),
    /// The run directory is in use by another writer.
    Busy(String),
    /// Stopped by Ctrl-C (SIGINT) after writing a checkpoint.
    Interrupted(String),
}

pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::ConfigValue { .. } | Error::ConfigParse { .. } | Error::Input { .. } | Error::Usage(_) | Error::Busy(_) => 2,
            Error::Interrupted(_) => 130,
            Error::Numerical(_) => 3,
            Error::Io { .. } | Error::Internal(_) => 1,
        }
    }

    pub fn value(key: &str, value: impl fmt::Display, allowed: &str) -> Self {
        Error::ConfigValue { key: key.to_string(), value: value.to_string(), allowed: allowed.to_string() }
    }

    pub fn input(file: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Error::Input { file: file.into(), message: message.into() }
    }

    pub fn io(path: impl Into<PathBuf>, err: impl fmt::Display) -> Self {
        Error::Io { path: path.into(), message: err.to_string() }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::ConfigValue { key, value, allowed } => {
                write!(f, "config key `{key}` = {value} is not allowed: {allowed}")
            }
            Error::ConfigParse { source_name, message } => write!(f, "config {source_name}: {message}"),
            Error::Input { file, message } => write!(f, "input file {}: {message}", file.display()),
            Error::Usage(m) => write!(f, "usage: {m}"),
            Error::Numerical(m) => write!(f, "numerical instability: {m}"),
            Error::Io { path, message } => write!(f, "cannot write {}: {message}", path.display()),
            Error::Internal(m) => write!(f, "internal error: {m}"),
            Error::Busy(m) => write!(f, "{m}"),
            Error::Interrupted(m) => write!(f, "interrupted: {m}"),
        }
    }
}

impl std::error::Error for Error {}
