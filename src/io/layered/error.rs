//! What can be wrong in a configuration ([`ConfigError`]), and where a value was given
//! ([`Origin`]): a file and its line, or a `--set`.

use std::path::PathBuf;

/// Where a value was given.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Origin {
    /// In a file, at a line (1-based) when known.
    File {
        /// The file.
        path: PathBuf,
        /// The line of the key.
        line: Option<usize>,
    },
    /// On the command line.
    Set {
        /// The `--set` argument as given.
        arg: String,
    },
}

impl std::fmt::Display for Origin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Origin::File {
                path,
                line: Some(l),
            } => write!(f, "{}:{l}", path.display()),
            Origin::File { path, line: None } => write!(f, "{}", path.display()),
            Origin::Set { arg } => write!(f, "--set {arg}"),
        }
    }
}

/// Why a configuration could not be resolved.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// A file cannot be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A file is not valid TOML (or JSON).
    #[error("{path}: {message}")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// The parser's message, with the line and column.
        message: String,
    },
    /// A `--set` that is not `key.path=VALUE`.
    #[error(
        "--set {arg:?}: expected KEY.PATH=VALUE, e.g. controller.stiffness_linear_n_per_m=400"
    )]
    BadSet {
        /// The argument.
        arg: String,
    },
    /// A key the configuration does not have.
    #[error("{origin}: unknown key `{key}`{}", nearest.as_ref().map_or(String::new(), |n| format!("; the nearest valid key is `{n}`")))]
    UnknownKey {
        /// The dotted key path.
        key: String,
        /// Where it was given.
        origin: Origin,
        /// The valid key closest to it.
        nearest: Option<String>,
    },
    /// A value of the wrong type.
    #[error("{origin}: `{key}` must be {expected}, not {found}")]
    WrongType {
        /// The dotted key path.
        key: String,
        /// Where it was given.
        origin: Origin,
        /// The type the key takes.
        expected: &'static str,
        /// The type given.
        found: &'static str,
    },
    /// A value the typed configuration refuses (e.g. an unknown name for a choice).
    #[error("{origin}: {message}")]
    Invalid {
        /// Where the offending key was given, as far as known.
        origin: Origin,
        /// What the deserialiser said.
        message: String,
    },
    /// A manifest without a `config` object.
    #[error("{path}: a manifest given as --config must hold a `config` object")]
    NoConfigInManifest {
        /// The manifest.
        path: PathBuf,
    },
}
