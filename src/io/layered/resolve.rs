//! Resolving [`Layers`] over a typed struct's defaults: each layer's keys checked against the
//! defaults (an unknown key names the nearest valid one, a wrong type both types), applied in
//! order, and the result deserialised, with a refused value blamed on where it was given.

use std::collections::BTreeMap;

use serde::de::DeserializeOwned;
use serde::Serialize;

use super::error::{ConfigError, Origin};
use super::keys::{compatible, get, kind, leaf_values, nearest, put};
use super::layers::{Layer, Layers};

impl Layers {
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
                    leaf_values(table, "", &mut given);
                    for (key, value) in given {
                        let origin = Origin::File {
                            path: path.clone(),
                            line: lines.get(&key).copied(),
                        };
                        let parts: Vec<&str> = key.split('.').collect();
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

#[cfg(test)]
mod tests {
    use std::path::{Path, PathBuf};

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
}
