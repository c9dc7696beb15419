//! Layered configuration: a typed struct's defaults, then configuration files (TOML, or a
//! `manifest.json` whose `config` is given back), then `--set key.path=VALUE` overrides, the
//! later winning. Every key and every type is checked against the defaults before anything
//! runs: an unknown key or a value of the wrong type is an error that names the key, where it
//! was given (the file and line, or the `--set`), and the nearest valid key.
//!
//! One job per file: `layers` collects the layers, `resolve` applies them over the defaults
//! and checks every key and type, `keys` reads and writes TOML tables by dotted key path, and
//! `error` says what was wrong and where ([`ConfigError`], [`Origin`]).

mod error;
mod keys;
mod layers;
mod resolve;

pub use error::{ConfigError, Origin};
pub use keys::key_lines;
pub use layers::{to_toml, Layers};
