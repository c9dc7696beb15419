//! Caps on what an MJCF file may declare, checked before MuJoCo 2.2.2 sees it.
//!
//! MuJoCo's compiler allocates what a model declares and its cost grows faster than the file:
//! measured here, a 200-byte `<composite count="2000 2000 1">` took over a minute and 23 GB,
//! a `<size nkey="100000000">` aborted the process under a 4 GB memory limit (a C++
//! `std::bad_alloc` cannot unwind through Rust), a `<hfield nrow="100000" ncol="100000">` took 24 s and 5.5 GB before failing,
//! and 5 000 free bodies (a 290 kB file) took 10 s. So the text is scanned first (with
//! `roxmltree`, following `<include>`s) and a model that declares more than the caps below is
//! refused with a message naming the element and its line. Our scenes are far below every cap
//! (the largest, `handover`, has 24 bodies with the world, 24 degrees of freedom and 27 geoms).

use std::path::{Path, PathBuf};

/// Largest MJCF file, and largest sum of a file and its includes, bytes (our scenes are about
/// 15 kB; meshes and textures live in their own files).
pub const MAX_MODEL_BYTES: u64 = 16 << 20;
/// Deepest chain of `<include>`s.
pub const MAX_INCLUDE_DEPTH: usize = 8;
/// Most XML nodes in one file (elements, attributes' text and comments).
pub const MAX_XML_NODES: u32 = 1_000_000;
/// Most bodies, those a `<composite>` makes included.
pub const MAX_BODIES: u64 = 1_000;
/// Most degrees of freedom (free joint 6, ball 3, hinge and slide 1; a composite's body 6).
pub const MAX_DOFS: u64 = 3_000;
/// Most geoms, those a `<composite>` makes included.
pub const MAX_GEOMS: u64 = 5_000;
/// Most samples of a height field (`nrow × ncol`) or pixels of a texture (`width × height`,
/// also those of a PNG file): 4096 × 4096.
pub const MAX_GRID_SAMPLES: u64 = 1 << 24;
/// Largest mesh, skin, height-field or texture file, bytes.
pub const MAX_ASSET_BYTES: u64 = 64 << 20;
/// Caps on the attributes of `<size>` that set allocation sizes. `njmax` is squared in
/// MuJoCo 2.2.2's `mjData` (`efc_AR`), so it is the tightest.
pub const SIZE_CAPS: [(&str, u64); 5] = [
    ("nkey", 1_000),
    ("nuserdata", 1 << 24),
    ("nstack", 1 << 27),
    ("njmax", 10_000),
    ("nconmax", 10_000),
];
/// Cap on every `<size nuser_*>` attribute (user parameters per object).
pub const MAX_NUSER: u64 = 1_000;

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
/// caps. Relative include and asset paths are resolved from `dir`. The error is the message
/// for [`super::MjError::Load`].
pub(crate) fn check(text: &str, dir: &Path) -> Result<(), String> {
    let mut tally = Tally::default();
    scan(text, None, dir, 0, &mut tally)
}

/// Reads a model file for [`check`], refusing one that is not a regular file, is larger than
/// [`MAX_MODEL_BYTES`] (checked before reading) or is not UTF-8.
pub(crate) fn read_model_file(path: &Path, budget: u64) -> Result<String, String> {
    let meta = std::fs::metadata(path).map_err(|e| format!("{}: {e}", path.display()))?;
    if !meta.is_file() {
        return Err(format!("{} is not a regular file", path.display()));
    }
    if meta.len() > budget {
        return Err(format!(
            "{} has {} bytes, more than the {MAX_MODEL_BYTES} a model (with its includes) may have",
            path.display(),
            meta.len()
        ));
    }
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    if bytes.len() as u64 > budget {
        return Err(format!("{} grew while being read", path.display()));
    }
    String::from_utf8(bytes).map_err(|e| {
        format!(
            "{} is not UTF-8 text (byte {})",
            path.display(),
            e.utf8_error().valid_up_to()
        )
    })
}

/// One element as the scan sees it.
struct Elem {
    tag: String,
    /// Attributes, entity references decoded.
    attrs: Vec<(String, String)>,
    /// Byte offset of its start tag (the line is counted from it only for a message).
    pos: usize,
    /// Inside a `<default>` (a default setting, not an object).
    in_default: bool,
    /// Inside a `<composite>` (a template of what the composite makes).
    in_composite: bool,
}

impl Elem {
    fn attribute(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }
}

/// The elements of a well-formed document, with their context.
fn elements_strict(text: &str) -> Result<Vec<Elem>, roxmltree::Error> {
    let options = roxmltree::ParsingOptions {
        allow_dtd: true,
        nodes_limit: MAX_XML_NODES,
    };
    let doc = roxmltree::Document::parse_with_options(text, options)?;
    let under =
        |node: roxmltree::Node, tag: &str| node.ancestors().skip(1).any(|a| a.has_tag_name(tag));
    Ok(doc
        .descendants()
        .filter(roxmltree::Node::is_element)
        .map(|n| Elem {
            tag: n.tag_name().name().to_owned(),
            attrs: n
                .attributes()
                .map(|a| (a.name().to_owned(), a.value().to_owned()))
                .collect(),
            pos: n.range().start,
            in_default: under(n, "default"),
            in_composite: under(n, "composite"),
        })
        .collect())
}

/// The start tags of a document that is not well-formed XML, for which MuJoCo (tinyxml2,
/// more lenient) must still give its own message: every `<name attr="value" ...>` outside
/// comments, CDATA and declarations, with tinyxml2's entity decoding. Without a tree every
/// element counts as an object, which over-counts only files MuJoCo will mostly refuse.
fn elements_lenient(text: &str) -> Vec<Elem> {
    // Byte offsets throughout: a mutated file can put any byte anywhere.
    let b = text.as_bytes();
    let find = |from: usize, pat: &[u8]| {
        b.get(from..)
            .and_then(|rest| rest.windows(pat.len()).position(|w| w == pat))
            .map(|p| from + p)
    };
    let skip_to = |from: usize, end: &[u8]| find(from, end).map_or(b.len(), |p| p + end.len());
    let lossy = |r: std::ops::Range<usize>| String::from_utf8_lossy(&b[r]).into_owned();
    let mut out = Vec::new();
    let mut i = 0;
    while let Some(start) = find(i, b"<") {
        let rest = &b[start..];
        if rest.starts_with(b"<!--") {
            i = skip_to(start, b"-->");
            continue;
        }
        if rest.starts_with(b"<![CDATA[") {
            i = skip_to(start, b"]]>");
            continue;
        }
        if rest.starts_with(b"<?") || rest.starts_with(b"<!") || rest.starts_with(b"</") {
            i = skip_to(start, b">");
            continue;
        }
        let mut j = start + 1;
        while j < b.len() && !b[j].is_ascii_whitespace() && !b"/><".contains(&b[j]) {
            j += 1;
        }
        let tag = lossy(start + 1..j);
        let mut attrs = Vec::new();
        while j < b.len() {
            if b[j].is_ascii_whitespace() || b[j] == b'/' {
                j += 1;
                continue;
            }
            if b[j] == b'>' || b[j] == b'<' {
                break;
            }
            let key_start = j;
            while j < b.len() && !b"= \t\r\n/><".contains(&b[j]) {
                j += 1;
            }
            let key = lossy(key_start..j);
            while j < b.len() && b[j].is_ascii_whitespace() {
                j += 1;
            }
            if j < b.len() && b[j] == b'=' {
                j += 1;
                while j < b.len() && b[j].is_ascii_whitespace() {
                    j += 1;
                }
                if j < b.len() && (b[j] == b'"' || b[j] == b'\'') {
                    let value_start = j + 1;
                    let value_end = find(value_start, &[b[j]]).unwrap_or(b.len());
                    attrs.push((key, decode_entities(&lossy(value_start..value_end))));
                    j = (value_end + 1).min(b.len());
                }
            } else if j == key_start {
                j += 1;
            }
        }
        out.push(Elem {
            tag,
            attrs,
            pos: start,
            in_default: false,
            in_composite: false,
        });
        i = j.max(start + 1);
    }
    out
}

/// Decodes XML's five named entities and numeric character references, as tinyxml2 does in
/// attribute values; anything else is kept as written.
fn decode_entities(value: &str) -> String {
    let mut out = String::with_capacity(value.len());
    let mut rest = value;
    while let Some(p) = rest.find('&') {
        out.push_str(&rest[..p]);
        rest = &rest[p..];
        let Some(end) = rest.find(';').filter(|&e| e <= 12) else {
            out.push('&');
            rest = &rest[1..];
            continue;
        };
        let name = &rest[1..end];
        let decoded = match name {
            "lt" => Some('<'),
            "gt" => Some('>'),
            "amp" => Some('&'),
            "quot" => Some('"'),
            "apos" => Some('\''),
            _ => name
                .strip_prefix("#x")
                .or_else(|| name.strip_prefix("#X"))
                .and_then(|h| u32::from_str_radix(h, 16).ok())
                .or_else(|| name.strip_prefix('#').and_then(|d| d.parse().ok()))
                .and_then(char::from_u32),
        };
        match decoded {
            Some(c) => {
                out.push(c);
                rest = &rest[end + 1..];
            }
            None => {
                out.push('&');
                rest = &rest[1..];
            }
        }
    }
    out.push_str(rest);
    out
}

fn scan(
    text: &str,
    file: Option<&Path>,
    dir: &Path,
    depth: usize,
    tally: &mut Tally,
) -> Result<(), String> {
    tally.bytes += text.len() as u64;
    if tally.bytes > MAX_MODEL_BYTES {
        return Err(format!(
            "the model and its includes have more than {MAX_MODEL_BYTES} bytes"
        ));
    }
    let here = file.map_or_else(String::new, |f| format!("{}: ", f.display()));
    // Malformed XML is scanned leniently and then left to MuJoCo, whose message (with
    // tinyxml2's line number) is the one the user gets.
    let elements = elements_strict(text).unwrap_or_else(|_| elements_lenient(text));
    let at = |e: &Elem| {
        let line = text.as_bytes()[..e.pos.min(text.len())]
            .iter()
            .filter(|&&c| c == b'\n')
            .count()
            + 1;
        format!("{here}line {line}: <{}>", e.tag)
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
                            return Err(format!(
                                "{}: {name}=\"{value}\" is more than {cap}",
                                at(e)
                            ));
                        }
                    }
                }
            }
            "hfield" => {
                let rows = numbers(e, "nrow", &at)?.first().copied().unwrap_or(0);
                let cols = numbers(e, "ncol", &at)?.first().copied().unwrap_or(0);
                let samples = rows.max(1).saturating_mul(cols.max(1));
                if samples > MAX_GRID_SAMPLES {
                    return Err(format!(
                        "{}: nrow × ncol = {samples} samples, more than {MAX_GRID_SAMPLES}",
                        at(e)
                    ));
                }
                check_assets(e, dir, tally.texturedir.as_deref(), &at)?;
            }
            "texture" => {
                let w = numbers(e, "width", &at)?.first().copied().unwrap_or(0);
                let h = numbers(e, "height", &at)?.first().copied().unwrap_or(0);
                let pixels = w.max(1).saturating_mul(h.max(1));
                if pixels > MAX_GRID_SAMPLES {
                    return Err(format!(
                        "{}: width × height = {pixels} pixels, more than {MAX_GRID_SAMPLES}",
                        at(e)
                    ));
                }
                check_assets(e, dir, tally.texturedir.as_deref(), &at)?;
            }
            "mesh" | "skin" => check_assets(e, dir, tally.meshdir.as_deref(), &at)?,
            "include" => {
                let Some(name) = e.attribute("file") else {
                    continue;
                };
                if depth + 1 > MAX_INCLUDE_DEPTH {
                    return Err(format!(
                        "{}: includes nest deeper than {MAX_INCLUDE_DEPTH}",
                        at(e)
                    ));
                }
                let path = dir.join(name);
                // A missing file is left to MuJoCo, whose message names it.
                if std::fs::metadata(&path).is_err() {
                    continue;
                }
                let budget = MAX_MODEL_BYTES.saturating_sub(tally.bytes);
                let text = read_model_file(&path, budget).map_err(|m| format!("{}: {m}", at(e)))?;
                scan(&text, Some(&path), dir, depth + 1, tally)?;
            }
            _ => {}
        }
        check_total(tally).map_err(|m| format!("{}: {m}", at(e)))?;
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

fn check_total(t: &Tally) -> Result<(), String> {
    for (what, n, cap) in [
        ("bodies", t.bodies, MAX_BODIES),
        ("degrees of freedom", t.dofs, MAX_DOFS),
        ("geoms", t.geoms, MAX_GEOMS),
    ] {
        if n > cap {
            return Err(format!(
                "the model declares more than {cap} {what} (MuJoCo's compile time and memory \
                 grow faster than that)"
            ));
        }
    }
    Ok(())
}

/// The whitespace-separated numbers of attribute `name`, as sizes (negative values, which
/// MuJoCo uses for "automatic", count as 0); an empty list if the attribute is absent.
fn numbers(e: &Elem, name: &str, at: &dyn Fn(&Elem) -> String) -> Result<Vec<u64>, String> {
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
        .map_err(|()| format!("{}: {name}=\"{value}\" is not a list of numbers", at(e)))
}

/// Checks the files an asset element names (`file`, and a texture's `fileright`, ...): each
/// found one must be a regular file of at most [`MAX_ASSET_BYTES`], and a PNG's header must
/// declare at most [`MAX_GRID_SAMPLES`] pixels (it is decoded whole). Files that are not found
/// are left to MuJoCo.
fn check_assets(
    e: &Elem,
    dir: &Path,
    asset_dir: Option<&str>,
    at: &dyn Fn(&Elem) -> String,
) -> Result<(), String> {
    for (key, value) in &e.attrs {
        if !key.starts_with("file") {
            continue;
        }
        let name = Path::new(value);
        let mut candidates: Vec<PathBuf> = Vec::new();
        if let Some(d) = asset_dir {
            candidates.push(dir.join(d).join(name));
        }
        candidates.push(dir.join(name));
        for path in candidates {
            let Ok(meta) = std::fs::metadata(&path) else {
                continue;
            };
            let refuse = |why: String| format!("{}: {}: {why}", at(e), path.display());
            if !meta.is_file() {
                return Err(refuse("not a regular file".to_owned()));
            }
            if meta.len() > MAX_ASSET_BYTES {
                return Err(refuse(format!(
                    "{} bytes, more than {MAX_ASSET_BYTES}",
                    meta.len()
                )));
            }
            let is_png = path
                .extension()
                .is_some_and(|x| x.eq_ignore_ascii_case("png"));
            if is_png {
                if let Some((w, h)) = png_size(&path) {
                    let pixels = u64::from(w) * u64::from(h);
                    if pixels > MAX_GRID_SAMPLES {
                        return Err(refuse(format!(
                            "a {w} × {h} image, more than {MAX_GRID_SAMPLES} pixels"
                        )));
                    }
                }
            }
        }
    }
    Ok(())
}

/// Width and height from a PNG's IHDR chunk (bytes 16–23, big-endian), if it has one.
fn png_size(path: &Path) -> Option<(u32, u32)> {
    use std::io::Read;
    let mut head = [0u8; 24];
    std::fs::File::open(path).ok()?.read_exact(&mut head).ok()?;
    if &head[..8] != b"\x89PNG\r\n\x1a\n" || &head[12..16] != b"IHDR" {
        return None;
    }
    let w = u32::from_be_bytes(head[16..20].try_into().ok()?);
    let h = u32::from_be_bytes(head[20..24].try_into().ok()?);
    Some((w, h))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refused(xml: &str) -> String {
        check(xml, Path::new(".")).unwrap_err()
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
        assert_eq!(decode_entities("a&lt;&#x41;&#66;&bogus;&"), "a<AB&bogus;&");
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
