//! `simple model ...`: inspect MJCF models.

use std::fmt::Write as _;
use std::path::Path;

use super::CliError;
use crate::mujoco::{MjError, Model, ObjKind};

/// The name prefixes that mark the two arms of a dual-arm scene.
pub const ARM_PREFIXES: [&str; 2] = ["left_", "right_"];

/// Loads a model, turning every load problem into bad input (exit code 2).
pub fn load(path: &Path) -> Result<Model, CliError> {
    Model::from_xml_file(path).map_err(|e| match e {
        MjError::VersionMismatch { .. } => CliError::failure(e.to_string()),
        other => CliError::bad_input(other.to_string()),
    })
}

/// Names of one kind that start with `prefix`, in id order.
fn prefixed<'a>(model: &'a Model, kind: ObjKind, prefix: &str) -> Vec<&'a str> {
    model
        .names(kind)
        .into_iter()
        .filter(|(_, n)| n.starts_with(prefix))
        .map(|(_, n)| n)
        .collect()
}

/// `simple model check FILE`: a one-screen summary of a model.
pub fn check(path: &Path) -> Result<String, CliError> {
    let model = load(path)?;
    let mut out = String::new();
    let w = &mut out;
    // Writing to a String cannot fail.
    let _ = writeln!(w, "model       {}", path.display());
    let _ = writeln!(
        w,
        "sizes       nq {}  nv {}  nu {}  nbody {}  njnt {}  ngeom {}  nsite {}  nkey {}",
        model.nq(),
        model.nv(),
        model.nu(),
        model.nbody(),
        model.njnt(),
        model.ngeom(),
        model.nsite(),
        model.nkey()
    );
    let _ = writeln!(w, "timestep    {} s", model.timestep());
    let _ = writeln!(w, "integrator  {}", model.integrator());
    let g = model.gravity();
    let _ = writeln!(w, "gravity     ({}, {}, {}) m/s^2", g[0], g[1], g[2]);
    let mut arms = 0;
    for prefix in ARM_PREFIXES {
        let joints = prefixed(&model, ObjKind::Joint, prefix);
        let actuators = prefixed(&model, ObjKind::Actuator, prefix);
        let sites = prefixed(&model, ObjKind::Site, prefix);
        if joints.is_empty() && actuators.is_empty() {
            continue;
        }
        arms += 1;
        let _ = writeln!(
            w,
            "arm {:<7} {} joints, {} actuators, sites: {}",
            prefix.trim_end_matches('_'),
            joints.len(),
            actuators.len(),
            if sites.is_empty() {
                "none".to_owned()
            } else {
                sites.join(", ")
            }
        );
    }
    if arms == 0 {
        let _ = writeln!(w, "arms        none (no joints named left_* or right_*)");
    }
    for warning in model.load_warnings() {
        let _ = writeln!(w, "warning     {warning}");
    }
    Ok(out)
}
