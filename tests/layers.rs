//! The crate's floors (src/lib.rs): every module imports only from its own floor or the
//! floors below, the two halves of floor 3 (policy, control) do not import each other, nor
//! does robot import scene, and the teacher knows only what a person would. Inside a floor,
//! no two files import each other, directly or around a circle.
//!
//! The test reads every source file and resolves every path it uses — `crate::…`, and the
//! `super::…` and `self::…` paths that could climb out of their module — to the file that
//! defines it, then checks each import against the floors and looks for circles in the graph
//! of files. A `mod.rs` re-exporting its own children (`pub use child::Item`) is the
//! module's interface, not an import, and `mod` declarations are not imports either.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The floor of each top-level module.
const FLOORS: [(&str, u8); 12] = [
    ("mujoco", 1),
    ("io", 1),
    ("rng", 1),
    ("robot", 2),
    ("scene", 2),
    ("policy", 3),
    ("control", 3),
    ("teacher", 4),
    ("execution", 5),
    ("experiment", 6),
    ("app", 7),
    ("bin", 7),
];

/// Imports that are not allowed although they point down or sideways (from, to): the two
/// halves of floor 3 are independent, robot does not know scenes, and the simulated teacher
/// knows only what a person would: it is given an `Observation`, and never reads the policy
/// (goal, time belief, σ, β), the simulator or the robot's state (issue 15).
const INDEPENDENT: [(&str, &str); 7] = [
    ("policy", "control"),
    ("control", "policy"),
    ("robot", "scene"),
    ("teacher", "policy"),
    ("teacher", "mujoco"),
    ("teacher", "robot"),
    ("teacher", "scene"),
];

fn floor(module: &str) -> Option<u8> {
    FLOORS.iter().find(|(m, _)| *m == module).map(|(_, f)| *f)
}

/// One source file: its path below src/, the module it is, and its code without comments
/// and string literals, split into scopes: the file's own, and each inline `mod name { … }`
/// (e.g. `mod tests`), whose `super::` is the file's module, not its parent.
struct Source {
    rel: String,
    module: Vec<String>,
    is_mod: bool,
    scopes: Vec<(Vec<String>, String)>,
}

impl Source {
    fn new(rel: &str, text: &str) -> Source {
        let stem = rel.trim_end_matches(".rs");
        let mut module: Vec<String> = stem.split('/').map(str::to_owned).collect();
        let is_mod = module.last().is_some_and(|m| m == "mod") || stem == "lib";
        if is_mod {
            module.pop();
        }
        let mut scopes = Vec::new();
        split_scopes(&module, &strip(text), &mut scopes);
        Source {
            rel: rel.to_owned(),
            module,
            is_mod,
            scopes,
        }
    }
}

/// `code` of `module` without its inline modules, then each inline module as its own scope.
fn split_scopes(module: &[String], code: &str, out: &mut Vec<(Vec<String>, String)>) {
    let mut own = String::new();
    let mut rest = code;
    while let Some(i) = rest.find("mod ") {
        let (before, after) = rest.split_at(i);
        let name_len = after[4..]
            .find(|c: char| !is_ident(c))
            .unwrap_or(after.len() - 4);
        let name = &after[4..4 + name_len];
        let tail = after[4 + name_len..].trim_start();
        if before.ends_with(is_ident) || name.is_empty() || !tail.starts_with('{') {
            own.push_str(&rest[..i + 4]);
            rest = &rest[i + 4..];
            continue;
        }
        own.push_str(before);
        // The block's end: the brace that closes the one it opens with.
        let body = &tail[1..];
        let mut depth = 1;
        let mut end = body.len();
        for (k, c) in body.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => depth -= 1,
                _ => {}
            }
            if depth == 0 {
                end = k;
                break;
            }
        }
        let mut inner = module.to_vec();
        inner.push(name.to_owned());
        split_scopes(&inner, &body[..end], out);
        rest = &body[(end + 1).min(body.len())..];
    }
    own.push_str(rest);
    out.push((module.to_vec(), own));
}

/// The code without comments, string and character literals (their text is not code).
fn strip(text: &str) -> String {
    let b: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let next = b.get(i + 1).copied();
        match b[i] {
            '/' if next == Some('/') => {
                while i < b.len() && b[i] != '\n' {
                    i += 1;
                }
            }
            '/' if next == Some('*') => {
                i += 2;
                while i + 1 < b.len() && !(b[i] == '*' && b[i + 1] == '/') {
                    i += 1;
                }
                i += 2;
            }
            '"' => {
                i += 1;
                while i < b.len() && b[i] != '"' {
                    i += if b[i] == '\\' { 2 } else { 1 };
                }
                i += 1;
                out.push_str("\"\"");
            }
            // A character literal ('x', '\n'), not a lifetime ('a).
            '\'' if b.get(i + 2) == Some(&'\'')
                || (next == Some('\\') && b.get(i + 3) == Some(&'\'')) =>
            {
                i += if next == Some('\\') { 4 } else { 3 };
            }
            c => {
                out.push(c);
                i += 1;
            }
        }
    }
    out
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// The paths of `use` items, braces expanded: (is it `pub use`, segments).
fn use_paths(code: &str) -> Vec<(bool, Vec<String>)> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(i) = rest.find("use ") {
        let before = &rest[..i];
        let at_word = !before.ends_with(is_ident);
        let tail = &rest[i + 4..];
        let Some(end) = tail.find(';') else { break };
        if at_word {
            let line_start = before.rfind(['\n', ';', '{', '}']).map_or(0, |k| k + 1);
            let public = before[line_start..].trim_start().starts_with("pub");
            for p in expand(&[], &tail[..end]) {
                out.push((public, p));
            }
        }
        rest = &tail[end..];
    }
    out
}

fn expand(prefix: &[String], group: &str) -> Vec<Vec<String>> {
    let (mut parts, mut depth, mut cur) = (Vec::new(), 0, String::new());
    for c in group.chars() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            _ => {}
        }
        if c == ',' && depth == 0 {
            parts.push(std::mem::take(&mut cur));
        } else {
            cur.push(c);
        }
    }
    parts.push(cur);
    let mut out = Vec::new();
    for part in parts {
        let part = part.trim();
        if part.is_empty() {
            continue;
        }
        let segments = |s: &str| -> Vec<String> {
            s.split("::")
                .map(|x| x.split(" as ").next().unwrap_or("").trim().to_owned())
                .filter(|x| !x.is_empty())
                .collect()
        };
        let mut path = prefix.to_vec();
        match (part.find('{'), part.rfind('}')) {
            (Some(open), Some(close)) => {
                path.extend(segments(&part[..open]));
                out.extend(expand(&path, &part[open + 1..close]));
            }
            _ => {
                path.extend(segments(part));
                out.push(path);
            }
        }
    }
    out
}

/// `code` without its `use` items.
fn without_uses(code: &str) -> String {
    let mut out = String::with_capacity(code.len());
    let mut rest = code;
    while let Some(i) = rest.find("use ") {
        let at_word = !rest[..i].ends_with(is_ident);
        out.push_str(&rest[..i]);
        let tail = &rest[i..];
        match (at_word, tail.find(';')) {
            (true, Some(end)) => rest = &tail[end + 1..],
            _ => {
                out.push_str("use ");
                rest = &tail[4..];
            }
        }
    }
    out.push_str(rest);
    out
}

/// The `crate::`, `super::` and `self::` paths written in expressions and types.
fn inline_paths(code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for start in ["crate::", "super::", "self::"] {
        for (i, _) in code.match_indices(start) {
            if code[..i].ends_with(|c: char| is_ident(c) || c == '$' || c == ':') {
                continue;
            }
            let rest = &code[i..];
            let end = rest
                .find(|c: char| !(is_ident(c) || c == ':'))
                .unwrap_or(rest.len());
            out.push(
                rest[..end]
                    .split("::")
                    .filter(|s| !s.is_empty())
                    .map(str::to_owned)
                    .collect(),
            );
        }
    }
    out
}

/// The paths in expressions and types that start with the name of a child module, as
/// `input::Key` written in the parent (relative to the scope, as `resolve` takes them).
fn child_paths(code: &str, children: &[&str]) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for child in children {
        let start = format!("{child}::");
        for (i, _) in code.match_indices(&start) {
            if code[..i].ends_with(|c: char| is_ident(c) || c == ':') {
                continue;
            }
            let rest = &code[i..];
            let end = rest
                .find(|c: char| !(is_ident(c) || c == ':'))
                .unwrap_or(rest.len());
            out.push(
                rest[..end]
                    .split("::")
                    .filter(|s| !s.is_empty())
                    .map(str::to_owned)
                    .collect(),
            );
        }
    }
    out
}

/// The absolute module path of `path` written in `module` (None for an external crate or a
/// path that climbs above the crate root).
fn resolve(
    module: &[String],
    path: &[String],
    known: &BTreeSet<Vec<String>>,
) -> Option<Vec<String>> {
    let (first, rest) = path.split_first()?;
    let mut base: Vec<String> = match first.as_str() {
        "crate" => return Some(rest.to_vec()),
        "self" | "super" => module.to_vec(),
        // A plain `use child::X` names a child module, if there is one.
        _ => {
            let mut child = module.to_vec();
            child.push(first.clone());
            return known.contains(&child).then(|| [module, path].concat());
        }
    };
    let mut rest = path;
    while let Some((s, more)) = rest.split_first() {
        match s.as_str() {
            "super" => {
                base.pop()?;
            }
            "self" => {}
            _ => break,
        }
        rest = more;
    }
    base.extend(rest.iter().cloned());
    Some(base)
}

/// The file defining the longest module prefix of `path`.
fn file_of<'a>(path: &[String], files: &'a BTreeMap<Vec<String>, String>) -> Option<&'a String> {
    (1..=path.len()).rev().find_map(|n| files.get(&path[..n]))
}

/// What the check finds: imports that break a floor rule, and circles of files.
struct Findings {
    upward: Vec<String>,
    circles: Vec<Vec<String>>,
    /// For each import between two files, the first path that makes it.
    why: BTreeMap<(String, String), String>,
}

fn check(sources: &[Source]) -> Findings {
    let files: BTreeMap<Vec<String>, String> = sources
        .iter()
        .map(|s| (s.module.clone(), s.rel.clone()))
        .collect();
    let known: BTreeSet<Vec<String>> = files.keys().cloned().collect();
    let mut upward = Vec::new();
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut why = BTreeMap::new();
    for s in sources {
        let top = s.module.first().cloned().unwrap_or_default();
        let own = floor(&top);
        for (scope, code) in &s.scopes {
            let uses = use_paths(code).into_iter();
            // The paths of `use` items are taken above, with whether they are `pub`: the inline
            // scans read the code without them.
            let code = &without_uses(code);
            let children: Vec<&str> = known
                .iter()
                .filter(|m| m.len() == scope.len() + 1 && m.starts_with(scope))
                .map(|m| m[scope.len()].as_str())
                .collect();
            let inline = inline_paths(code)
                .into_iter()
                .chain(child_paths(code, &children))
                .map(|p| (false, p));
            for (public, path) in uses.chain(inline) {
                let Some(abs) = resolve(scope, &path, &known) else {
                    continue;
                };
                let Some(target_top) = abs.first() else {
                    continue;
                };
                if let (Some(own), Some(to)) = (own, floor(target_top)) {
                    if target_top != &top
                        && (to > own || INDEPENDENT.contains(&(top.as_str(), target_top.as_str())))
                    {
                        upward.push(format!(
                            "src/{}: {top} (floor {own}) uses {} (floor {to})",
                            s.rel,
                            abs.join("::")
                        ));
                    }
                }
                let Some(target) = file_of(&abs, &files) else {
                    continue;
                };
                let reexport = public && s.is_mod && abs.starts_with(&s.module);
                if target != &s.rel && !reexport {
                    edges
                        .entry(s.rel.clone())
                        .or_default()
                        .insert(target.clone());
                    why.entry((s.rel.clone(), target.clone()))
                        .or_insert_with(|| abs.join("::"));
                }
            }
        }
    }
    // A `use` line's path is also seen as an inline path: report it once.
    upward.sort();
    upward.dedup();
    Findings {
        upward,
        circles: circles(&edges),
        why,
    }
}

/// The strongly connected components of more than one file (Tarjan).
fn circles(edges: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    struct T<'a> {
        edges: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        out: Vec<Vec<String>>,
    }
    fn visit<'a>(t: &mut T<'a>, v: &'a str) {
        let n = t.index.len();
        t.index.insert(v, n);
        t.low.insert(v, n);
        t.stack.push(v);
        let edges = t.edges;
        for w in edges.get(v).into_iter().flatten() {
            if !t.index.contains_key(w.as_str()) {
                visit(t, w);
                let l = t.low[w.as_str()].min(t.low[v]);
                t.low.insert(v, l);
            } else if t.stack.contains(&w.as_str()) {
                let l = t.index[w.as_str()].min(t.low[v]);
                t.low.insert(v, l);
            }
        }
        if t.low[v] == t.index[v] {
            let mut comp = Vec::new();
            while let Some(w) = t.stack.pop() {
                comp.push(w.to_owned());
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort();
                t.out.push(comp);
            }
        }
    }
    let mut t = T {
        edges,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        out: Vec::new(),
    };
    for v in edges.keys() {
        if !t.index.contains_key(v.as_str()) {
            visit(&mut t, v);
        }
    }
    t.out
}

fn read_sources(src: &Path) -> Vec<Source> {
    fn walk(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    let mut paths = Vec::new();
    walk(src, &mut paths);
    paths.sort();
    paths
        .iter()
        .map(|p| {
            let rel = p
                .strip_prefix(src)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            Source::new(&rel, &std::fs::read_to_string(p).unwrap())
        })
        .collect()
}

#[test]
fn every_import_points_down_and_no_files_import_each_other() {
    let sources = read_sources(&common::repo_path("src"));
    assert!(sources.len() > 40, "found only {} files", sources.len());
    for s in &sources {
        let top = s.module.first().map_or("lib", String::as_str);
        assert!(
            top == "lib" || floor(top).is_some(),
            "{top} is on no floor: add it to FLOORS"
        );
    }
    let found = check(&sources);
    assert!(
        found.upward.is_empty(),
        "imports that point up:\n{}",
        found.upward.join("\n")
    );
    let circles: Vec<String> = found
        .circles
        .iter()
        .map(|c| {
            let inside: Vec<String> = found
                .why
                .iter()
                .filter(|((a, b), _)| c.contains(a) && c.contains(b))
                .map(|((a, b), path)| format!("    {a} → {b} ({path})"))
                .collect();
            format!("{}\n{}", c.join(" ↔ "), inside.join("\n"))
        })
        .collect();
    // The circles not yet untangled, each named by its files (issue 26 lists them): a new one,
    // or a known one that grew, fails; a known one that is gone must leave this list.
    let (known, new): (Vec<_>, Vec<_>) = found
        .circles
        .iter()
        .zip(&circles)
        .partition(|(c, _)| KNOWN_CIRCLES.contains(&c.join(" ↔ ").as_str()));
    let new: Vec<&String> = new.into_iter().map(|(_, text)| text).collect();
    assert!(
        new.is_empty(),
        "files that import each other:\n{}",
        new.iter()
            .map(|s| s.as_str())
            .collect::<Vec<_>>()
            .join("\n")
    );
    for k in KNOWN_CIRCLES {
        assert!(
            known.iter().any(|(c, _)| c.join(" ↔ ") == *k),
            "the known circle {k} is gone: remove it from KNOWN_CIRCLES"
        );
    }
}

/// Import circles that exist today and are to be removed, not added to (none since the dual-arm
/// studies' machinery and the LeRobot export were layered, issue 26).
const KNOWN_CIRCLES: &[&str] = &[];

fn planted(files: &[(&str, &str)]) -> Findings {
    let sources: Vec<Source> = files.iter().map(|(r, t)| Source::new(r, t)).collect();
    check(&sources)
}

#[test]
fn the_checker_sees_an_upward_import_a_climbing_super_and_a_circle() {
    // An upward `crate::` path, in a `use` group and in an expression.
    let f = planted(&[
        ("policy/mod.rs", "use crate::{io::csv, experiment::plot};"),
        (
            "io/csv.rs",
            "fn f() { let x = crate::app::run(); } // crate::experiment",
        ),
        ("experiment/plot.rs", ""),
        ("app/mod.rs", ""),
    ]);
    assert_eq!(f.upward.len(), 2, "{:?}", f.upward);
    assert!(f.upward[0].contains("io (floor 1) uses app::run (floor 7)"));
    assert!(f.upward[1].contains("policy (floor 3) uses experiment::plot (floor 6)"));
    // `super::policy` from the teacher's mod.rs climbs to the crate root and into the policy,
    // which the teacher must not read; `self::` inside a module stays there.
    let f = planted(&[
        (
            "teacher/mod.rs",
            "use super::policy::ArmPolicy;\nuse self::hand::Hand;",
        ),
        ("teacher/hand.rs", ""),
        ("policy/mod.rs", ""),
    ]);
    assert_eq!(f.upward.len(), 1, "{:?}", f.upward);
    assert!(f.upward[0].contains("teacher (floor 4) uses policy::ArmPolicy"));
    // A circle of three files of one floor, through `use`, `super::` and an inline path; a
    // string that merely mentions a path and a mod.rs re-exporting its child are not imports.
    let f = planted(&[
        (
            "experiment/a.rs",
            "use super::b::B; const S: &str = \"crate::experiment::z\";",
        ),
        (
            "experiment/b.rs",
            "fn f() -> crate::experiment::c::C { todo!() }",
        ),
        ("experiment/c.rs", "pub struct C(super::a::A);"),
        ("experiment/mod.rs", "mod a; mod b; mod c; pub use c::C;"),
        ("experiment/z.rs", "use super::a::A;"),
    ]);
    assert!(f.upward.is_empty(), "{:?}", f.upward);
    assert_eq!(
        f.circles,
        vec![vec![
            "experiment/a.rs",
            "experiment/b.rs",
            "experiment/c.rs"
        ]]
    );
    // `use super::*` in a file's inline test module is the file itself, not its parent.
    let f = planted(&[
        ("app/mod.rs", "mod input; fn f() -> input::Key { todo!() }"),
        (
            "app/input.rs",
            "pub struct Key; #[cfg(test)] mod tests { use super::*; }",
        ),
    ]);
    assert!(f.circles.is_empty(), "{:?}", f.circles);
    let f = planted(&[
        (
            "app/mod.rs",
            "mod input; pub struct App; fn f() -> input::Key { todo!() }",
        ),
        ("app/input.rs", "pub struct Key(super::App);"),
    ]);
    assert_eq!(f.circles, vec![vec!["app/input.rs", "app/mod.rs"]]);
    assert_eq!(
        expand(&[], "a::{b, c::{d as e, f}}, g"),
        vec![
            vec!["a", "b"],
            vec!["a", "c", "d"],
            vec!["a", "c", "f"],
            vec!["g"]
        ]
    );
}
