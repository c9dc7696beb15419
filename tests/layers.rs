//! The crate's floors (src/lib.rs): every module imports only from its own floor or the
//! floors below, and the two halves of floor 3 (policy, control) do not import each other,
//! nor does robot import scene. This test reads every source file and fails on the first
//! `crate::` path that points up or sideways.

mod common;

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

fn sources(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The `crate::<module>` paths of a line of code (comments skipped).
fn crate_paths(line: &str) -> Vec<&str> {
    let code = line.split("//").next().unwrap_or("");
    code.match_indices("crate::")
        .filter(|(i, _)| {
            !code[..*i].ends_with(|c: char| c.is_alphanumeric() || c == '_' || c == '$')
        })
        .map(|(i, _)| {
            let rest = &code[i + "crate::".len()..];
            let end = rest
                .find(|c: char| !(c.is_ascii_lowercase() || c == '_'))
                .unwrap_or(rest.len());
            &rest[..end]
        })
        .collect()
}

#[test]
fn every_import_points_down() {
    let src = common::repo_path("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    files.sort();
    assert!(files.len() > 40, "found only {} files", files.len());
    let mut bad = Vec::new();
    for path in &files {
        let rel = path.strip_prefix(&src).unwrap();
        let top = rel.iter().next().unwrap().to_string_lossy();
        let top = top.trim_end_matches(".rs");
        if top == "lib" {
            continue;
        }
        let own = floor(top).unwrap_or_else(|| panic!("{top} is on no floor: add it to FLOORS"));
        for (n, line) in std::fs::read_to_string(path).unwrap().lines().enumerate() {
            for target in crate_paths(line) {
                let Some(to) = floor(target) else { continue };
                if to > own || INDEPENDENT.contains(&(top, target)) {
                    bad.push(format!(
                        "src/{}:{}: {top} (floor {own}) uses crate::{target} (floor {to})",
                        rel.display(),
                        n + 1
                    ));
                }
            }
        }
    }
    assert!(bad.is_empty(), "imports that point up:\n{}", bad.join("\n"));
}

#[test]
fn the_checker_sees_an_upward_import() {
    assert_eq!(crate_paths("use crate::experiment::plot;"), ["experiment"]);
    assert_eq!(
        crate_paths("let x = crate::io::csv::Fixed(1.0, 2); // crate::app"),
        ["io"]
    );
    assert_eq!(crate_paths("$crate::io::csv::Record"), Vec::<&str>::new());
    assert!(floor("experiment") > floor("execution"));
    assert_eq!(
        crate_paths("use crate::policy::ArmPolicy; // the teacher must not"),
        ["policy"]
    );
}
