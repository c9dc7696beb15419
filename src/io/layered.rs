//! Layered configuration: a typed struct's defaults, then configuration files (TOML, or a
//! `manifest.json` whose `config` is given back), then `--set key.path=VALUE` overrides, the
//! later winning. Every key and every type is checked against the defaults before anything
//! runs: an unknown key or a value of the wrong type is an error that names the key, where it
//! was given (the file and line, or the `--set`), and the nearest valid key.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::Serialize;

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

/// One layer: the values of a file, or one `--set`.
#[derive(Debug, Clone)]
enum Layer {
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
    layers: Vec<Layer>,
}

/// The type name of a TOML value, as errors say it.
fn kind(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "a string",
        toml::Value::Integer(_) => "an integer",
        toml::Value::Float(_) => "a number",
        toml::Value::Boolean(_) => "a boolean",
        toml::Value::Datetime(_) => "a date",
        toml::Value::Array(_) => "an array",
        toml::Value::Table(_) => "a table",
    }
}

/// Whether `given` may stand where `default` is (an integer where a float is, or the same
/// kind; arrays element by element against the default's first element).
fn compatible(default: &toml::Value, given: &toml::Value) -> bool {
    use toml::Value::{Array, Float, Integer};
    match (default, given) {
        (Float(_), Integer(_)) => true,
        (Array(d), Array(g)) => match d.first() {
            Some(first) if !first.is_table() => g.iter().all(|v| compatible(first, v)),
            _ => true,
        },
        (d, g) => std::mem::discriminant(d) == std::mem::discriminant(g),
    }
}

/// Every leaf key path of a table, dotted.
fn leaf_paths(table: &toml::Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in table {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) => leaf_paths(t, &path, out),
            _ => out.push(path),
        }
    }
}

/// Levenshtein distance of two strings, in characters.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb))
                .min(row[j] + 1)
                .min(row[j + 1] + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

/// The valid key nearest to `key`: the closest full path, or the closest last segment.
fn nearest(defaults: &toml::Table, key: &str) -> Option<String> {
    let mut all = Vec::new();
    leaf_paths(defaults, "", &mut all);
    let last = key.rsplit('.').next().unwrap_or(key);
    all.into_iter().min_by_key(|p| {
        let tail = p.rsplit('.').next().unwrap_or(p);
        edit_distance(p, key).min(edit_distance(tail, last) + 1)
    })
}

/// The value at a dotted path of a table.
fn get<'a>(table: &'a toml::Table, path: &[&str]) -> Option<&'a toml::Value> {
    let (first, rest) = path.split_first()?;
    let v = table.get(*first)?;
    if rest.is_empty() {
        Some(v)
    } else {
        get(v.as_table()?, rest)
    }
}

/// Sets the value at a dotted path, making tables on the way.
fn put(table: &mut toml::Table, path: &[&str], value: toml::Value) {
    let Some((first, rest)) = path.split_first() else {
        return;
    };
    if rest.is_empty() {
        table.insert((*first).to_owned(), value);
        return;
    }
    let entry = table
        .entry((*first).to_owned())
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if !entry.is_table() {
        *entry = toml::Value::Table(toml::Table::new());
    }
    if let toml::Value::Table(t) = entry {
        put(t, rest, value);
    }
}

/// The line (1-based) of every key path in a TOML document.
pub fn key_lines(text: &str, doc: &toml_edit::Document<&str>) -> BTreeMap<String, usize> {
    fn line_of(text: &str, offset: usize) -> usize {
        text[..offset.min(text.len())].matches('\n').count() + 1
    }
    fn walk(
        text: &str,
        table: &dyn toml_edit::TableLike,
        prefix: &str,
        out: &mut BTreeMap<String, usize>,
    ) {
        for (k, item) in table.iter() {
            let path = if prefix.is_empty() {
                k.to_owned()
            } else {
                format!("{prefix}.{k}")
            };
            if let Some(span) = table.key(k).and_then(|key| key.span()) {
                out.entry(path.clone()).or_insert(line_of(text, span.start));
            }
            if let Some(t) = item.as_table_like() {
                walk(text, t, &path, out);
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(text, doc.as_table(), "", &mut out);
    out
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

    /// `defaults` with every layer applied, checked key by key and type by type.
    pub fn resolve<T: Serialize + DeserializeOwned>(&self, defaults: &T) -> Result<T, ConfigError> {
        let base = toml::Table::try_from(defaults).map_err(|e| ConfigError::Invalid {
            origin: Origin::Set {
                arg: "(defaults)".to_owned(),
            },
            message: e.to_string(),
        })?;
        let mut merged = base.clone();
        // Where each key's value came from, for the error of the final check.
        let mut origins: BTreeMap<String, Origin> = BTreeMap::new();
        for layer in &self.layers {
            match layer {
                Layer::File { path, table, lines } => {
                    let mut given = Vec::new();
                    leaf_paths(table, "", &mut given);
                    for key in given {
                        let origin = Origin::File {
                            path: path.clone(),
                            line: lines.get(&key).copied(),
                        };
                        let parts: Vec<&str> = key.split('.').collect();
                        let value = get(table, &parts).cloned().expect("a leaf of the table");
                        self.check(&base, &key, &value, &origin)?;
                        put(&mut merged, &parts, value);
                        origins.insert(key, origin);
                    }
                }
                Layer::Value { origin, key, value } => {
                    let parts: Vec<&str> = key.split('.').collect();
                    self.check(&base, key, value, origin)?;
                    put(&mut merged, &parts, value.clone());
                    origins.insert(key.clone(), origin.clone());
                }
                Layer::Set { arg, key, value } => {
                    let origin = Origin::Set { arg: arg.clone() };
                    let parts: Vec<&str> = key.split('.').collect();
                    let default = get(&base, &parts).ok_or_else(|| ConfigError::UnknownKey {
                        key: key.clone(),
                        origin: origin.clone(),
                        nearest: nearest(&base, key),
                    })?;
                    let parsed = toml::from_str::<toml::Table>(&format!("v = {value}"))
                        .ok()
                        .and_then(|mut t| t.remove("v"));
                    let value = match (parsed, default) {
                        (Some(v), _) => v,
                        // A bare word for a string key: the word itself.
                        (None, toml::Value::String(_)) => toml::Value::String(value.clone()),
                        // A bare word where a number, flag or list belongs: the wrong type.
                        (None, default) => {
                            return Err(ConfigError::WrongType {
                                key: key.clone(),
                                origin,
                                expected: kind(default),
                                found: "a string",
                            })
                        }
                    };
                    self.check(&base, key, &value, &origin)?;
                    put(&mut merged, &parts, value);
                    origins.insert(key.clone(), origin);
                }
            }
        }
        toml::Value::Table(merged).try_into::<T>().map_err(|e| {
            let message = e.to_string();
            // Blame the key the message names, if a layer gave it.
            let origin = origins
                .iter()
                .rev()
                .find(|(k, _)| {
                    let last = k.rsplit('.').next().unwrap_or(k);
                    message.contains(&format!("`{k}`")) || message.contains(&format!("`{last}`"))
                })
                .map(|(_, o)| o.clone())
                .or_else(|| origins.values().last().cloned())
                .unwrap_or(Origin::Set {
                    arg: "(defaults)".to_owned(),
                });
            ConfigError::Invalid {
                origin,
                message: message.trim().replace('\n', " "),
            }
        })
    }

    /// Checks that `key` is a key of `base` and that `value` has its type.
    fn check(
        &self,
        base: &toml::Table,
        key: &str,
        value: &toml::Value,
        origin: &Origin,
    ) -> Result<(), ConfigError> {
        let parts: Vec<&str> = key.split('.').collect();
        let Some(default) = get(base, &parts) else {
            return Err(ConfigError::UnknownKey {
                key: key.to_owned(),
                origin: origin.clone(),
                nearest: nearest(base, key),
            });
        };
        if compatible(default, value) {
            Ok(())
        } else {
            Err(ConfigError::WrongType {
                key: key.to_owned(),
                origin: origin.clone(),
                expected: kind(default),
                found: kind(value),
            })
        }
    }
}

/// A configuration as TOML text, for `--print-config`.
pub fn to_toml<T: Serialize>(config: &T) -> String {
    toml::to_string(config).unwrap_or_else(|e| format!("# cannot print the configuration: {e}\n"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Inner {
        stiffness_n_per_m: f64,
        enabled: bool,
        kernel: String,
    }

    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Config {
        trials: usize,
        controller: Inner,
        sizes: [f64; 3],
    }

    fn defaults() -> Config {
        Config {
            trials: 5,
            controller: Inner {
                stiffness_n_per_m: 600.0,
                enabled: true,
                kernel: "neg-exp".into(),
            },
            sizes: [0.3, 0.4, 0.28],
        }
    }

    fn file(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("simple-layered-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn files_then_sets_later_wins() {
        let mut l = Layers::new();
        l.file(&file(
            "a.toml",
            "trials = 3\n[controller]\nstiffness_n_per_m = 400\n",
        ))
        .unwrap();
        l.set("controller.stiffness_n_per_m=800").unwrap();
        l.set("controller.kernel=sq-exp").unwrap();
        l.set("sizes=[1, 2, 3.5]").unwrap();
        let c = l.resolve(&defaults()).unwrap();
        assert_eq!(c.trials, 3);
        assert_eq!(c.controller.stiffness_n_per_m, 800.0);
        assert_eq!(c.controller.kernel, "sq-exp");
        assert!(c.controller.enabled);
        assert_eq!(c.sizes, [1.0, 2.0, 3.5]);
    }

    #[test]
    fn an_unknown_key_names_the_file_the_line_and_the_nearest_key() {
        let mut l = Layers::new();
        let p = file(
            "b.toml",
            "trials = 3\n\n[controller]\nstifness_n_per_m = 400\n",
        );
        l.file(&p).unwrap();
        let e = l.resolve(&defaults()).unwrap_err().to_string();
        assert!(e.contains("b.toml:4"), "{e}");
        assert!(e.contains("`controller.stifness_n_per_m`"), "{e}");
        assert!(e.contains("`controller.stiffness_n_per_m`"), "{e}");
        let mut l = Layers::new();
        l.set("trails=2").unwrap();
        let e = l.resolve(&defaults()).unwrap_err().to_string();
        assert!(
            e.contains("--set trails=2") && e.contains("`trials`"),
            "{e}"
        );
    }

    #[test]
    fn a_wrong_type_names_the_key_and_both_types() {
        let mut l = Layers::new();
        l.file(&file("c.toml", "[controller]\nenabled = \"yes\"\n"))
            .unwrap();
        let e = l.resolve(&defaults()).unwrap_err().to_string();
        assert!(
            e.contains("c.toml:2") && e.contains("a boolean") && e.contains("a string"),
            "{e}"
        );
        let mut l = Layers::new();
        l.set("trials=2.5").unwrap();
        assert!(matches!(
            l.resolve(&defaults()),
            Err(ConfigError::WrongType { .. })
        ));
        let mut l = Layers::new();
        l.set("sizes=[1, \"x\", 2]").unwrap();
        assert!(matches!(
            l.resolve(&defaults()),
            Err(ConfigError::WrongType { .. })
        ));
        // A negative count is the right TOML type but not a usize: the final check.
        let mut l = Layers::new();
        l.set("trials=-1").unwrap();
        let e = l.resolve(&defaults()).unwrap_err().to_string();
        assert!(e.contains("--set trials=-1"), "{e}");
    }

    #[test]
    fn a_manifest_gives_its_config_back_and_bad_input_is_an_error() {
        let c = Config {
            trials: 2,
            ..defaults()
        };
        let manifest = serde_json::json!({"experiment": "x", "config": c});
        let p = file("manifest.json", &manifest.to_string());
        let mut l = Layers::new();
        l.file(&p).unwrap();
        assert_eq!(l.resolve(&defaults()).unwrap(), c);
        let mut l = Layers::new();
        assert!(l.file(&file("bad.toml", "a = \n")).is_err());
        assert!(l.set("novalue").is_err());
        assert!(l.file(Path::new("/nonexistent.toml")).is_err());
        let p = file("m2.json", "{\"experiment\": \"x\"}");
        assert!(matches!(
            Layers::new().file(&p),
            Err(ConfigError::NoConfigInManifest { .. })
        ));
    }

    #[test]
    fn edit_distance_counts_single_character_edits() {
        assert_eq!(edit_distance("stiffness", "stifness"), 1);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
    }
}
