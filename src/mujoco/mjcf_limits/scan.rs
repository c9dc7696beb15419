//! The scan: what a model's text and its includes declare (bodies, degrees of freedom, geoms,
//! `<size>` allocations, height-field and texture sizes, include depth), counted against the
//! caps element by element, so that the first element past a cap is the one refused.

use std::path::Path;

use super::assets::check_assets;
use super::elements::{elements_lenient, elements_strict, Elem};
use super::error::{Declared, LimitError, Place};
use super::read::read_model_file;
use super::{
    MAX_BODIES, MAX_DOFS, MAX_GEOMS, MAX_GRID_SAMPLES, MAX_INCLUDE_DEPTH, MAX_MODEL_BYTES,
    MAX_NUSER, SIZE_CAPS,
};

/// What the scanned files declare so far.
#[derive(Default)]
struct Tally {
    bytes: u64,
    bodies: u64,
    dofs: u64,
    geoms: u64,
    meshdir: Option<String>,
    texturedir: Option<String>,
}

/// Checks `text` (the model file, or an XML string), and the files it includes, against the
/// caps. Relative include and asset paths are resolved from `dir`. The error becomes
/// [`MjError::Refused`](crate::mujoco::MjError::Refused).
pub(crate) fn check(text: &str, dir: &Path) -> Result<(), LimitError> {
    let mut tally = Tally::default();
    scan(text, None, dir, 0, &mut tally)
}

fn scan(
    text: &str,
    file: Option<&Path>,
    dir: &Path,
    depth: usize,
    tally: &mut Tally,
) -> Result<(), LimitError> {
    tally.bytes += text.len() as u64;
    if tally.bytes > MAX_MODEL_BYTES {
        return Err(LimitError::TotalTooLarge {
            cap: MAX_MODEL_BYTES,
        });
    }
    // Malformed XML is scanned leniently and then left to MuJoCo, whose message (with
    // tinyxml2's line number) is the one the user gets.
    let elements = elements_strict(text).unwrap_or_else(|_| elements_lenient(text));
    // Where an element is; its line is counted only for an error.
    let at = |e: &Elem| Place {
        file: file.map(Path::to_path_buf),
        line: text.as_bytes()[..e.pos.min(text.len())]
            .iter()
            .filter(|&&c| c == b'\n')
            .count()
            + 1,
        element: e.tag.clone(),
    };

    // A joint without a type is a hinge unless a default says otherwise: count it as the
    // largest type any default gives.
    let untyped_joint_dofs = elements
        .iter()
        .filter(|e| e.tag == "joint" && e.in_default)
        .filter_map(|e| e.attribute("type"))
        .map(joint_dofs)
        .max()
        .unwrap_or(1)
        .max(1);

    for e in &elements {
        let object = !e.in_default && !e.in_composite;
        match e.tag.as_str() {
            "compiler" => {
                if let Some(d) = e.attribute("meshdir") {
                    tally.meshdir = Some(d.to_owned());
                }
                if let Some(d) = e.attribute("texturedir") {
                    tally.texturedir = Some(d.to_owned());
                }
            }
            "body" if !e.in_default => tally.bodies += 1,
            "freejoint" if object => tally.dofs += 6,
            "joint" if object => {
                tally.dofs += e.attribute("type").map_or(untyped_joint_dofs, joint_dofs);
            }
            "geom" if object => tally.geoms += 1,
            "composite" => {
                let bodies = numbers(e, "count", &at)?
                    .iter()
                    .try_fold(1u64, |p, &c| p.checked_mul(c))
                    .unwrap_or(u64::MAX);
                tally.bodies = tally.bodies.saturating_add(bodies);
                tally.geoms = tally.geoms.saturating_add(bodies);
                tally.dofs = tally.dofs.saturating_add(bodies.saturating_mul(6));
            }
            "size" => {
                for (name, value) in &e.attrs {
                    let cap = SIZE_CAPS
                        .iter()
                        .find(|(n, _)| n == name)
                        .map(|(_, c)| *c)
                        .or_else(|| name.starts_with("nuser_").then_some(MAX_NUSER));
                    if let Some(cap) = cap {
                        if numbers(e, name, &at)?.iter().any(|&v| v > cap) {
                            return Err(LimitError::SizeAttribute {
                                at: at(e),
                                attribute: name.clone(),
                                value: value.clone(),
                                cap,
                            });
                        }
                    }
                }
            }
            "hfield" => {
                let rows = numbers(e, "nrow", &at)?.first().copied().unwrap_or(0);
                let cols = numbers(e, "ncol", &at)?.first().copied().unwrap_or(0);
                let samples = rows.max(1).saturating_mul(cols.max(1));
                if samples > MAX_GRID_SAMPLES {
                    return Err(LimitError::HfieldSamples {
                        at: at(e),
                        samples,
                        cap: MAX_GRID_SAMPLES,
                    });
                }
                check_assets(e, dir, tally.texturedir.as_deref(), &at)?;
            }
            "texture" => {
                let w = numbers(e, "width", &at)?.first().copied().unwrap_or(0);
                let h = numbers(e, "height", &at)?.first().copied().unwrap_or(0);
                let pixels = w.max(1).saturating_mul(h.max(1));
                if pixels > MAX_GRID_SAMPLES {
                    return Err(LimitError::TexturePixels {
                        at: at(e),
                        pixels,
                        cap: MAX_GRID_SAMPLES,
                    });
                }
                check_assets(e, dir, tally.texturedir.as_deref(), &at)?;
            }
            "mesh" | "skin" => check_assets(e, dir, tally.meshdir.as_deref(), &at)?,
            "include" => {
                let Some(name) = e.attribute("file") else {
                    continue;
                };
                if depth + 1 > MAX_INCLUDE_DEPTH {
                    return Err(LimitError::IncludeDepth {
                        at: at(e),
                        cap: MAX_INCLUDE_DEPTH,
                    });
                }
                let path = dir.join(name);
                // A missing file is left to MuJoCo, whose message names it.
                if std::fs::metadata(&path).is_err() {
                    continue;
                }
                let budget = MAX_MODEL_BYTES.saturating_sub(tally.bytes);
                let text = read_model_file(&path, budget).map_err(|error| LimitError::Include {
                    at: at(e),
                    error: Box::new(error),
                })?;
                scan(&text, Some(&path), dir, depth + 1, tally)?;
            }
            _ => {}
        }
        check_total(tally, || at(e))?;
    }
    Ok(())
}

fn joint_dofs(kind: &str) -> u64 {
    match kind.trim() {
        // MJCF's types, and URDF's (which mj_loadXML also reads).
        "free" | "floating" => 6,
        "ball" | "planar" => 3,
        _ => 1,
    }
}

/// Refuses a tally past a cap, at the element `at` gives.
fn check_total(t: &Tally, at: impl Fn() -> Place) -> Result<(), LimitError> {
    for (what, declared, cap) in [
        (Declared::Bodies, t.bodies, MAX_BODIES),
        (Declared::Dofs, t.dofs, MAX_DOFS),
        (Declared::Geoms, t.geoms, MAX_GEOMS),
    ] {
        if declared > cap {
            return Err(LimitError::TooMany {
                at: at(),
                what,
                declared,
                cap,
            });
        }
    }
    Ok(())
}

/// The whitespace-separated numbers of attribute `name`, as sizes (negative values, which
/// MuJoCo uses for "automatic", count as 0); an empty list if the attribute is absent.
fn numbers(e: &Elem, name: &str, at: &dyn Fn(&Elem) -> Place) -> Result<Vec<u64>, LimitError> {
    let Some(value) = e.attribute(name) else {
        return Ok(Vec::new());
    };
    value
        .split_whitespace()
        .map(|t| match t.parse::<f64>() {
            Ok(v) if v.is_nan() => Err(()),
            // Saturating: 1e30 is u64::MAX, which every cap refuses.
            Ok(v) => Ok(v.max(0.0).ceil() as u64),
            Err(_) => Err(()),
        })
        .collect::<Result<_, _>>()
        .map_err(|()| LimitError::NotNumbers {
            at: at(e),
            attribute: name.to_owned(),
            value: value.to_owned(),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refused(xml: &str) -> String {
        check(xml, Path::new(".")).unwrap_err().to_string()
    }

    #[test]
    fn counts_what_a_model_declares_and_names_the_line() {
        let ok =
            r#"<mujoco><worldbody><body><freejoint/><geom size="1"/></body></worldbody></mujoco>"#;
        assert_eq!(check(ok, Path::new(".")), Ok(()));
        let e = refused("<mujoco>\n<worldbody>\n<composite type=\"grid\" count=\"2000 2000 1\"/>\n</worldbody></mujoco>");
        assert!(e.contains("line 3") && e.contains("1000 bodies"), "{e}");
        let e = refused(r#"<mujoco><size nkey="100000000"/></mujoco>"#);
        assert!(e.contains("nkey") && e.contains("1000"), "{e}");
        let e = refused(r#"<mujoco><size nuser_geom="1001"/></mujoco>"#);
        assert!(e.contains("nuser_geom"), "{e}");
        assert_eq!(
            check(
                r#"<mujoco><size nuser_geom="-1"/></mujoco>"#,
                Path::new(".")
            ),
            Ok(())
        );
        let e = refused(
            r#"<mujoco><asset><hfield name="h" nrow="100000" ncol="100000"/></asset></mujoco>"#,
        );
        assert!(e.contains("samples"), "{e}");
        let e = refused(
            r#"<mujoco><asset><texture builtin="checker" width="1e30" height="2"/></asset></mujoco>"#,
        );
        assert!(e.contains("pixels"), "{e}");
        let e = refused(r#"<mujoco><size njmax="nan"/></mujoco>"#);
        assert!(e.contains("not a list of numbers"), "{e}");
    }

    #[test]
    fn a_refusal_carries_the_element_its_line_the_value_and_the_cap() {
        let xml = "<mujoco>\n<size nkey=\"100000000\"/>\n</mujoco>";
        let cap = SIZE_CAPS.iter().find(|(n, _)| *n == "nkey").unwrap().1;
        let e = check(xml, Path::new(".")).unwrap_err();
        let LimitError::SizeAttribute {
            at,
            attribute,
            value,
            cap: refused_cap,
        } = &e
        else {
            panic!("not a <size> refusal: {e:?}")
        };
        assert_eq!(
            (at.file.as_deref(), at.line, at.element.as_str()),
            (None, 2, "size")
        );
        assert_eq!(
            (attribute.as_str(), value.as_str(), *refused_cap),
            ("nkey", "100000000", cap)
        );
        let text = e.to_string();
        assert!(
            text.contains("line 2: <size>") && text.contains(&cap.to_string()),
            "{text}"
        );
    }

    #[test]
    fn defaults_and_composite_templates_are_not_counted_but_a_free_default_is() {
        let many_defaults: String = (0..2000)
            .map(|i| format!("<default class=\"c{i}\"><geom size=\"1\"/><joint/></default>"))
            .collect();
        let xml = format!("<mujoco><default>{many_defaults}</default></mujoco>");
        assert_eq!(check(&xml, Path::new(".")), Ok(()));
        let joints: String = (0..600).map(|_| "<body><joint/></body>").collect();
        let xml = format!("<mujoco><worldbody>{joints}</worldbody></mujoco>");
        assert_eq!(check(&xml, Path::new(".")), Ok(()));
        let xml = format!(
            "<mujoco><default><joint type=\"free\"/></default><worldbody>{joints}</worldbody></mujoco>"
        );
        assert!(refused(&xml).contains("degrees of freedom"));
    }

    #[test]
    fn malformed_xml_is_scanned_leniently_and_left_to_mujoco() {
        // Not well-formed (a mismatched end tag): MuJoCo gives the message, unless a cap is
        // passed, which the lenient scan still sees, entities decoded.
        let bad = "<mujoco>\n<worldbody>\n<body>\n</bodyx>\n</worldbody>\n</mujoco>";
        assert_eq!(check(bad, Path::new(".")), Ok(()));
        let bomb =
            "<mujoco><!-- <size nkey=\"1e9\"/> --><size nkey = '&#49;0000'/>\n<x></y></mujoco>";
        let e = refused(bomb);
        assert!(e.contains("line 1: <size>: nkey=\"10000\""), "{e}");
        let e = refused("<mujoco><worldbody><composite count=\"2000 2000 1\"></mujoco>");
        assert!(e.contains("bodies"), "{e}");
    }

    /// Bug (found by tests/fuzz_loaders.rs in this scanner): after an `=` with no name, the
    /// lenient scan stepped one byte into a multi-byte character and sliced the text there
    /// (a panic: "byte index is not a char boundary").
    #[test]
    fn lenient_scan_stepped_into_a_multibyte_character() {
        for xml in [
            "<mujoco =é>",
            "<mujoco a=é b='1'>",
            "<é=é/><size nkey='é'>",
            "<a b=\"é",
        ] {
            let _ = check(xml, Path::new("."));
            let _ = elements_lenient(xml);
        }
        assert!(refused("<x =é><size nkey=\"1e9\"/></y>").contains("nkey"));
    }

    #[test]
    fn a_device_as_an_asset_or_include_is_refused_or_left_alone() {
        let e = refused(r#"<mujoco><asset><mesh name="m" file="/dev/zero"/></asset></mujoco>"#);
        assert!(e.contains("not a regular file"), "{e}");
        let e = refused(r#"<mujoco><include file="/dev/zero"/></mujoco>"#);
        assert!(e.contains("not a regular file"), "{e}");
    }
}
