//! [`Layers`]: the configuration layers in the order they were given (files, tables of a
//! sweep's spec, `--set` overrides, typed values); and a configuration printed as TOML.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::error::{ConfigError, Origin};
use super::keys::{key_lines, leaf_paths};

/// One layer: the values of a file, or one `--set`.
#[derive(Debug, Clone)]
pub(super) enum Layer {
    File {
        path: PathBuf,
        table: toml::Table,
        /// The line of every key path given in the file.
        lines: BTreeMap<String, usize>,
    },
    Set {
        arg: String,
        key: String,
        value: String,
    },
    Value {
        origin: Origin,
        key: String,
        value: toml::Value,
    },
}

/// Configuration layers, applied in order over a struct's defaults.
#[derive(Debug, Clone, Default)]
pub struct Layers {
    pub(super) layers: Vec<Layer>,
}

impl Layers {
    /// No layer: the defaults.
    pub fn new() -> Layers {
        Layers::default()
    }

    /// Whether no layer was added.
    pub fn is_empty(&self) -> bool {
        self.layers.is_empty()
    }

    /// Adds a configuration file: TOML, or a `manifest.json` of an earlier run (its
    /// `config` object), so that a manifest given back reproduces that run.
    pub fn file(&mut self, path: &Path) -> Result<(), ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            path: path.to_owned(),
            source,
        })?;
        let syntax = |message: String| ConfigError::Syntax {
            path: path.to_owned(),
            message,
        };
        let (table, lines) = if path.extension().is_some_and(|e| e == "json") {
            let json: serde_json::Value =
                serde_json::from_str(&text).map_err(|e| syntax(e.to_string()))?;
            let config = json
                .get("config")
                .filter(|c| c.is_object())
                .ok_or_else(|| ConfigError::NoConfigInManifest {
                    path: path.to_owned(),
                })?;
            let table = toml::Table::try_from(config).map_err(|e| syntax(e.to_string()))?;
            (table, BTreeMap::new())
        } else {
            let doc =
                toml_edit::Document::parse(text.as_str()).map_err(|e| syntax(e.to_string()))?;
            let table: toml::Table = toml::from_str(&text).map_err(|e| syntax(e.to_string()))?;
            (table, key_lines(&text, &doc))
        };
        self.layers.push(Layer::File {
            path: path.to_owned(),
            table,
            lines,
        });
        Ok(())
    }

    /// Adds an override `key.path=VALUE` (VALUE in TOML syntax; a bare word where the key
    /// takes a string).
    pub fn set(&mut self, arg: &str) -> Result<(), ConfigError> {
        let (key, value) = arg
            .split_once('=')
            .filter(|(k, _)| !k.trim().is_empty())
            .ok_or_else(|| ConfigError::BadSet {
                arg: arg.to_owned(),
            })?;
        self.layers.push(Layer::Set {
            arg: arg.to_owned(),
            key: key.trim().to_owned(),
            value: value.trim().to_owned(),
        });
        Ok(())
    }

    /// Adds a table of values (e.g. a section of a sweep's spec) given in `path`, with the
    /// line of each key path where known.
    pub fn table(&mut self, path: &Path, table: toml::Table, lines: BTreeMap<String, usize>) {
        self.layers.push(Layer::File {
            path: path.to_owned(),
            table,
            lines,
        });
    }

    /// Adds one typed value for `key` (dotted), given at `origin`.
    pub fn value(&mut self, key: &str, value: toml::Value, origin: Origin) {
        self.layers.push(Layer::Value {
            origin,
            key: key.to_owned(),
            value,
        });
    }

    /// The keys the layers set, dotted, in order (a key set twice appears twice).
    pub fn keys(&self) -> Vec<String> {
        let mut out = Vec::new();
        for layer in &self.layers {
            match layer {
                Layer::File { table, .. } => leaf_paths(table, "", &mut out),
                Layer::Set { key, .. } | Layer::Value { key, .. } => out.push(key.clone()),
            }
        }
        out
    }
}

/// A configuration as TOML text, for `--print-config`.
pub fn to_toml<T: Serialize>(config: &T) -> String {
    toml::to_string(config).unwrap_or_else(|e| format!("# cannot print the configuration: {e}\n"))
}
