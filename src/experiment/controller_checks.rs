//! The controller checks (the bounds of paper §IV-C to §IV-E), each a short MuJoCo run of the dual-Panda scene:
//! speed and force bounds of the safety saturation (eq. 9, 14), teaching mode, stiffness
//! regulation (eq. 15), dual-arm coupling (eq. 16–17), and the joint torque and rate limits
//! counted over every control step of every check.

use std::path::Path;

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use super::output::{exact, f6, CsvTable};
use crate::control::stiffness::PAPER_DISPLACEMENT_LINEAR;
use crate::control::{
    regulation_factor, ArmCommand, Controller, CouplingCommand, CouplingParams, ImpedanceParams,
};
use crate::mujoco::{MjError, Model};
use crate::robot::{Robot, Vector7, ARM_DOF};
use crate::scene::{panda, Fixture, SceneParams, Side};

/// Parameters of the checks.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CheckParams {
    pub impedance: ImpedanceParams,
    pub coupling: CouplingParams,
    /// Rate of the time-series CSVs, Hz (the controller runs at 1 kHz).
    pub log_rate_hz: f64,
    /// Distance of the step goal in the speed check, m.
    pub step_distance_m: f64,
    /// Rotation of the goal in the angular speed check, rad.
    pub step_rotation_rad: f64,
    /// How far behind the wall surface the goal is in the force check, m.
    pub wall_goal_depth_m: f64,
    /// External force in the teaching check, N, and how long it pushes, s.
    pub teach_force_n: f64,
    pub teach_push_s: f64,
    /// σ_th of eq. 15: σ at distance λ for the negative exponential kernel, 1 − e⁻¹.
    pub sigma_threshold: f64,
    /// Static force and regulation factor of the compliance check.
    pub compliance_force_n: f64,
    pub compliance_beta: f64,
    /// Per-arm stiffness while the coupling check holds the arms, N/m. The follower moves by
    /// K_c / (K_arm + K_c) of the push; with the paper's K_arm = 600 N/m it would cover 57 % of a
    /// 5 cm push (2.1 cm relative error), so the check holds the arms softly, as SIMPLe does when
    /// a perturbation drives σ up.
    pub coupling_arm_stiffness_n_per_m: f64,
    /// How far the coupling check drags the left arm, m.
    pub coupling_push_m: f64,
}

impl Default for CheckParams {
    fn default() -> CheckParams {
        CheckParams {
            impedance: ImpedanceParams::default(),
            coupling: CouplingParams::default(),
            log_rate_hz: 100.0,
            step_distance_m: 0.4,
            step_rotation_rad: 1.0,
            wall_goal_depth_m: 0.3,
            teach_force_n: 10.0,
            teach_push_s: 0.3,
            sigma_threshold: 1.0 - (-1f64).exp(),
            compliance_force_n: 12.0,
            compliance_beta: 0.5,
            coupling_arm_stiffness_n_per_m: 100.0,
            coupling_push_m: 0.05,
        }
    }
}

/// One line of summary.csv.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CheckRow {
    pub name: String,
    pub measured: f64,
    pub bound: f64,
    pub unit: String,
    pub pass: bool,
}

impl CheckRow {
    fn at_most(name: &str, measured: f64, bound: f64, unit: &str) -> CheckRow {
        CheckRow {
            name: name.to_owned(),
            measured,
            bound,
            unit: unit.to_owned(),
            pass: measured <= bound,
        }
    }

    fn at_least(name: &str, measured: f64, bound: f64, unit: &str) -> CheckRow {
        CheckRow {
            pass: measured >= bound,
            ..CheckRow::at_most(name, measured, bound, unit)
        }
    }
}

/// One check: its time series and its summary rows.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CheckRun {
    pub name: String,
    pub series: CsvTable,
    pub rows: Vec<CheckRow>,
    /// Control steps (per arm) at which a torque or torque-rate limit was exceeded, and steps.
    pub torque_violations: usize,
    pub rate_violations: usize,
    pub steps: usize,
}

const SERIES_HEADER: [&str; 14] = [
    "t_s",
    "arm",
    "x_m",
    "y_m",
    "z_m",
    "goal_x_m",
    "goal_y_m",
    "goal_z_m",
    "speed_m_per_s",
    "angular_speed_rad_per_s",
    "stiffness_n_per_m",
    "ext_force_n",
    "contact_force_n",
    "max_abs_tau_nm",
];

/// A robot, its commands, logging and limit counting for one check.
struct Harness<'m> {
    robot: Robot<'m>,
    commands: Vec<ArmCommand>,
    coupling: Option<CouplingCommand>,
    series: CsvTable,
    log_every: usize,
    steps: usize,
    prev_tau: Vec<Option<Vector7>>,
    torque_violations: usize,
    rate_violations: usize,
    limits: crate::control::JointLimits,
    ext_force: Vec<f64>,
}

impl<'m> Harness<'m> {
    fn new(model: &'m Model, params: &CheckParams) -> Result<Harness<'m>, MjError> {
        let dt = model.timestep();
        let controller = Controller::new(2, params.impedance, params.coupling, dt);
        let robot = Robot::new(model, &Side::BOTH, controller).map_err(|e| match e {
            crate::robot::RobotError::Engine(e) => e,
            crate::robot::RobotError::MissingArmPart(p) => MjError::UnknownName {
                kind: p.kind,
                name: p.name,
            },
        })?;
        let commands = robot
            .states()
            .iter()
            .map(|s| ArmCommand::hold(s.pos, s.rot, Vector7::from(panda::Q_READY)))
            .collect();
        Ok(Harness {
            robot,
            commands,
            coupling: None,
            series: CsvTable::new(&SERIES_HEADER),
            log_every: ((1.0 / params.log_rate_hz) / dt).round().max(1.0) as usize,
            steps: 0,
            prev_tau: vec![None; 2],
            torque_violations: 0,
            rate_violations: 0,
            limits: params.impedance.joints,
            ext_force: vec![0.0; 2],
        })
    }

    fn time(&self) -> f64 {
        self.robot.data.time()
    }

    fn set_ee_force(&mut self, arm: usize, f: Vector3<f64>) {
        self.robot.set_ee_force(arm, f);
        self.ext_force[arm] = f.norm();
    }

    fn ee_contact_force(&self, i: usize) -> Vector3<f64> {
        self.robot.ee_contact_force(i)
    }

    /// Runs `duration` seconds of control cycles.
    fn run(&mut self, duration: f64) -> Result<(), MjError> {
        let n = (duration / self.robot.data.model().timestep()).round() as usize;
        for _ in 0..n {
            self.robot.step(&self.commands, self.coupling.as_ref())?;
            self.steps += 1;
            self.count_limits();
            if self.steps.is_multiple_of(self.log_every) {
                self.log();
            }
        }
        Ok(())
    }

    fn count_limits(&mut self) {
        let step = self.limits.torque_rate_max * self.robot.data.model().timestep();
        for (i, t) in self.robot.torques().iter().enumerate() {
            // 1e-9 Nm of slack for the round-off of the clamp itself.
            if (0..ARM_DOF).any(|j| t.tau[j].abs() > self.limits.torque_max[j] + 1e-9) {
                self.torque_violations += 1;
            }
            if let Some(prev) = self.prev_tau[i] {
                if (t.tau - prev).amax() > step + 1e-9 {
                    self.rate_violations += 1;
                }
            }
            self.prev_tau[i] = Some(t.tau);
        }
    }

    fn log(&mut self) {
        let t = self.time();
        for i in 0..2 {
            let s = &self.robot.states()[i];
            let tq = &self.robot.torques()[i];
            let goal = self.commands[i].goal_pos;
            let contact = self.ee_contact_force(i).norm();
            self.series.push(vec![
                f6(t),
                Side::BOTH[i].name().to_owned(),
                f6(s.pos.x),
                f6(s.pos.y),
                f6(s.pos.z),
                f6(goal.x),
                f6(goal.y),
                f6(goal.z),
                f6(s.twist.fixed_rows::<3>(0).norm()),
                f6(s.twist.fixed_rows::<3>(3).norm()),
                f6(tq.law.stiffness_linear.trace() / 3.0),
                f6(self.ext_force[i]),
                f6(contact),
                f6(tq.tau.amax()),
            ]);
        }
    }

    fn finish(self, name: &str, rows: Vec<CheckRow>) -> CheckRun {
        CheckRun {
            name: name.to_owned(),
            series: self.series,
            rows,
            torque_violations: self.torque_violations,
            rate_violations: self.rate_violations,
            steps: self.steps,
        }
    }
}

fn dual_panda() -> Result<Model, MjError> {
    Model::from_xml_str(&SceneParams::dual_panda().to_mjcf())
}

const RIGHT: usize = 1;

/// speed: a step of the goal 0.4 m away in free space; the peak TCP speed must stay within
/// [0.5, 1.1]·v_max. Then the same for a 1 rad rotation with the angular bounds.
pub fn speed(params: &CheckParams) -> Result<Vec<CheckRun>, MjError> {
    let model = dual_panda()?;
    let v_max = params.impedance.limits.linear.v_max;
    let w_max = params.impedance.limits.angular.v_max;

    let mut h = Harness::new(&model, params)?;
    h.run(0.1)?;
    let start = h.robot.states()[RIGHT].pos;
    // Forward and down, inside the workspace: |d| = step_distance.
    let dir = Vector3::new(0.5, 0.0, -(0.75f64).sqrt());
    let goal = start + dir * params.step_distance_m;
    h.commands[RIGHT].goal_pos = goal;
    let (mut peak, mut overshoot) = (0.0f64, 0.0f64);
    let n = (3.0 / model.timestep()) as usize;
    for _ in 0..n {
        h.run(model.timestep())?;
        let s = &h.robot.states()[RIGHT];
        peak = peak.max(s.twist.fixed_rows::<3>(0).norm());
        overshoot = overshoot.max((s.pos - goal).dot(&dir));
    }
    let err = (h.robot.states()[RIGHT].pos - h.commands[RIGHT].goal_pos).norm();
    let lin = h.finish(
        "speed_linear",
        vec![
            CheckRow::at_most("speed_linear_peak_max", peak, 1.1 * v_max, "m/s"),
            CheckRow::at_least("speed_linear_peak_min", peak, 0.5 * v_max, "m/s"),
            CheckRow::at_most("speed_linear_final_error", err, 0.005, "m"),
            // How far it runs past the goal: the damping design's signature. The paper's D = 2√K
            // is critical for 1 kg only, so the 3–4 kg arm overshoots; it must stay below Δx_max.
            CheckRow::at_most(
                "speed_linear_overshoot",
                overshoot,
                PAPER_DISPLACEMENT_LINEAR,
                "m",
            ),
        ],
    );

    let mut h = Harness::new(&model, params)?;
    h.run(0.1)?;
    let rot = h.robot.states()[RIGHT].rot;
    let turn = UnitQuaternion::from_scaled_axis(Vector3::z() * params.step_rotation_rad);
    h.commands[RIGHT].goal_rot = turn * rot;
    let mut peak = 0.0f64;
    let n = (6.0 / model.timestep()) as usize;
    for _ in 0..n {
        h.run(model.timestep())?;
        peak = peak.max(h.robot.states()[RIGHT].twist.fixed_rows::<3>(3).norm());
    }
    let err = h.robot.states()[RIGHT]
        .rot
        .angle_to(&h.commands[RIGHT].goal_rot);
    let ang = h.finish(
        "speed_angular",
        vec![
            CheckRow::at_most("speed_angular_peak_max", peak, 1.1 * w_max, "rad/s"),
            CheckRow::at_least("speed_angular_peak_min", peak, 0.5 * w_max, "rad/s"),
            CheckRow::at_most("speed_angular_final_error", err, 0.02, "rad"),
        ],
    );
    Ok(vec![lin, ang])
}

/// force: the right plate is pressed onto a rigid block with the goal 0.3 m behind its
/// surface; the steady contact force must stay ≤ 1.1·F_max.
pub fn force(params: &CheckParams) -> Result<CheckRun, MjError> {
    let mut scene = SceneParams::dual_panda();
    let base = scene.base_pos(Side::Right);
    // The TCP at the ready pose is at (0.307, 0, 0.540) in the arm frame, pointing down.
    let top = 0.40;
    scene.fixtures.push(Fixture {
        name: "wall".to_owned(),
        size: [0.25, 0.25, top],
        pos: [base[0] + 0.307, base[1], top / 2.0],
    });
    let model = Model::from_xml_str(&scene.to_mjcf())?;
    let mut h = Harness::new(&model, params)?;
    h.run(0.1)?;
    let start = h.robot.states()[RIGHT].pos;
    h.commands[RIGHT].goal_pos = Vector3::new(start.x, start.y, top - params.wall_goal_depth_m);
    h.run(2.5)?;
    // Average over the last 0.5 s: the steady state.
    let n = (0.5 / model.timestep()) as usize;
    let mut sum = 0.0;
    for _ in 0..n {
        h.run(model.timestep())?;
        sum += h.ee_contact_force(RIGHT).norm();
    }
    let steady = sum / n as f64;
    let f_max = params.impedance.limits.linear.f_max;
    Ok(h.finish(
        "force_wall",
        vec![
            CheckRow::at_most("force_wall_steady", steady, 1.1 * f_max, "N"),
            // The plate must actually be pressing (the contact is real).
            CheckRow::at_least("force_wall_contact", steady, 0.5 * f_max, "N"),
        ],
    ))
}

/// teach: in teaching mode a 10 N push moves the end-effector; with no force it holds still.
pub fn teach(params: &CheckParams) -> Result<CheckRun, MjError> {
    let model = dual_panda()?;
    let mut h = Harness::new(&model, params)?;
    h.run(0.1)?;
    // Still phase: 2 s without force; drift rate over the last second.
    h.commands[RIGHT] = ArmCommand::teaching(&h.robot.states()[RIGHT]);
    h.run(1.0)?;
    let p1 = h.robot.states()[RIGHT].pos;
    h.run(1.0)?;
    let drift = (h.robot.states()[RIGHT].pos - p1).norm() / 1.0;
    // Push phase.
    let before = h.robot.states()[RIGHT].pos;
    h.set_ee_force(RIGHT, Vector3::new(params.teach_force_n, 0.0, 0.0));
    h.run(params.teach_push_s)?;
    h.set_ee_force(RIGHT, Vector3::zeros());
    let moved = (h.robot.states()[RIGHT].pos - before).x;
    h.run(0.3)?;
    Ok(h.finish(
        "teach",
        vec![
            CheckRow::at_most("teach_still_drift", drift, 0.001, "m/s"),
            CheckRow::at_least("teach_push_moves", moved, 0.01, "m"),
        ],
    ))
}

/// regulation: eq. 15 at σ = σ_th leaves the saturated K, as σ → 1 it goes to 0; and in the
/// simulation a static force F displaces the regulated arm by F / K̂.
pub fn regulation(params: &CheckParams) -> Result<CheckRun, MjError> {
    let model = dual_panda()?;
    let mut h = Harness::new(&model, params)?;
    h.run(0.1)?;
    let th = params.sigma_threshold;
    let k_sat = params.impedance.limits.linear.max_stiffness().min(
        h.commands[RIGHT]
            .stiffness_linear
            .symmetric_eigenvalues()
            .max(),
    );
    let applied = |h: &Harness, sigma: f64| {
        let cmd = ArmCommand {
            beta: regulation_factor(sigma, th),
            ..h.commands[RIGHT]
        };
        crate::control::arm_torque(&h.robot.states()[RIGHT], &cmd, &params.impedance)
            .stiffness_linear
            .symmetric_eigenvalues()
            .max()
    };
    let at_th = applied(&h, th);
    let near_one = applied(&h, 1.0 - 1e-6);
    let at_one = applied(&h, 1.0);

    // Compliance: hold with β, push with a static force, compare the displacement to F/K̂.
    h.commands[RIGHT].beta = params.compliance_beta;
    h.run(0.5)?;
    let start = h.robot.states()[RIGHT].pos;
    h.set_ee_force(RIGHT, Vector3::new(0.0, 0.0, params.compliance_force_n));
    h.run(3.0)?;
    let moved = (h.robot.states()[RIGHT].pos - start).norm();
    let expected = params.compliance_force_n / (params.compliance_beta * k_sat);
    let rel = (moved - expected).abs() / expected;
    Ok(h.finish(
        "regulation",
        vec![
            CheckRow {
                pass: (at_th - k_sat).abs() <= 1e-9 * k_sat,
                ..CheckRow::at_most("regulation_at_threshold_stiffness", at_th, k_sat, "N/m")
            },
            CheckRow::at_most(
                "regulation_near_sigma_one_stiffness",
                near_one,
                1e-5 * k_sat,
                "N/m",
            ),
            CheckRow::at_most("regulation_at_sigma_one_stiffness", at_one, 0.0, "N/m"),
            // Joint friction (0.15–0.65 Nm) resists part of the push: allow 15 %.
            CheckRow::at_most("regulation_compliance_relative_error", rel, 0.15, "1"),
        ],
    ))
}

/// coupling: both arms hold a relative offset; the left one is dragged 5 cm by a hand. With
/// K_c the right one follows (relative error ≤ 1 cm in steady state); with K_c = 0 it stays.
pub fn coupling(params: &CheckParams) -> Result<Vec<CheckRun>, MjError> {
    let model = dual_panda()?;
    let mut runs = Vec::new();
    for (name, k_c) in [
        ("coupling_on", params.coupling.stiffness),
        ("coupling_off", 0.0),
    ] {
        let p = CheckParams {
            coupling: CouplingParams::with_stiffness(k_c),
            ..params.clone()
        };
        let mut h = Harness::new(&model, &p)?;
        for c in &mut h.commands {
            c.stiffness_linear = Matrix3::identity() * p.coupling_arm_stiffness_n_per_m;
        }
        let desired = h.commands[1].goal_pos - h.commands[0].goal_pos;
        h.coupling = Some(CouplingCommand {
            desired_rel: desired,
            beta: 1.0,
        });
        h.run(0.2)?;
        let start = [h.robot.states()[0].pos, h.robot.states()[1].pos];
        let target = start[0] + Vector3::new(p.coupling_push_m, 0.0, 0.0);
        // The hand: a stiff spring–damper to a point 5 cm ahead, bounded at 50 N as a person.
        let n = (4.0 / model.timestep()) as usize;
        for _ in 0..n {
            let s = &h.robot.states()[0];
            let pull = (target - s.pos) * 3000.0 - s.twist.fixed_rows::<3>(0) * 80.0;
            let pull = if pull.norm() > 50.0 {
                pull * (50.0 / pull.norm())
            } else {
                pull
            };
            h.set_ee_force(0, pull);
            h.run(model.timestep())?;
        }
        let l = h.robot.states()[0].pos;
        let r = h.robot.states()[1].pos;
        let pushed = (l - start[0]).norm();
        let rel_err = ((r - l) - desired).norm();
        let follower = (r - start[1]).norm();
        let rows = if k_c > 0.0 {
            vec![
                CheckRow::at_least(
                    "coupling_on_leader_pushed",
                    pushed,
                    0.9 * p.coupling_push_m,
                    "m",
                ),
                CheckRow::at_most("coupling_on_relative_error", rel_err, 0.01, "m"),
            ]
        } else {
            vec![
                CheckRow::at_least(
                    "coupling_off_leader_pushed",
                    pushed,
                    0.9 * p.coupling_push_m,
                    "m",
                ),
                CheckRow::at_most("coupling_off_follower_moved", follower, 0.005, "m"),
            ]
        };
        runs.push(h.finish(name, rows));
    }
    Ok(runs)
}

/// The checks as independent units of work, in summary order.
pub const UNITS: [&str; 5] = ["speed", "force", "teach", "regulation", "coupling"];

/// Runs unit `i` of [`UNITS`].
pub fn run_unit(params: &CheckParams, i: usize) -> Result<Vec<CheckRun>, MjError> {
    match i {
        0 => speed(params),
        1 => force(params).map(|r| vec![r]),
        2 => teach(params).map(|r| vec![r]),
        3 => regulation(params).map(|r| vec![r]),
        _ => coupling(params),
    }
}

/// The summary rows of some runs, with the limit rows counted over all of them.
pub fn rows_of(runs: &[CheckRun]) -> Vec<CheckRow> {
    let mut rows: Vec<CheckRow> = runs.iter().flat_map(|r| r.rows.clone()).collect();
    let torque: usize = runs.iter().map(|r| r.torque_violations).sum();
    let rate: usize = runs.iter().map(|r| r.rate_violations).sum();
    rows.push(CheckRow::at_most(
        "limit_torque_violations",
        torque as f64,
        0.0,
        "steps",
    ));
    rows.push(CheckRow::at_most(
        "limit_torque_rate_violations",
        rate as f64,
        0.0,
        "steps",
    ));
    rows
}

/// All checks, in summary order, with the limit rows counted over all of them.
pub fn run_all(params: &CheckParams) -> Result<(Vec<CheckRun>, Vec<CheckRow>), MjError> {
    let mut runs = Vec::new();
    for i in 0..UNITS.len() {
        runs.extend(run_unit(params, i)?);
    }
    let rows = rows_of(&runs);
    Ok((runs, rows))
}

/// The summary table.
pub fn summary_table(rows: &[CheckRow]) -> CsvTable {
    let mut t = CsvTable::new(&["name", "measured", "bound", "unit", "pass"]);
    for r in rows {
        t.push(vec![
            r.name.clone(),
            exact(r.measured),
            exact(r.bound),
            r.unit.clone(),
            r.pass.to_string(),
        ]);
    }
    t
}

/// Writes `<name>.csv` per check, `summary.csv` and `manifest.json` from finished runs.
pub fn write_runs(
    out: &Path,
    params: &CheckParams,
    runs: &[CheckRun],
) -> Result<Vec<CheckRow>, crate::Error> {
    std::fs::create_dir_all(out).map_err(|e| crate::Error::io(out, e))?;
    let rows = rows_of(runs);
    for run in runs {
        let path = out.join(format!("{}.csv", run.name));
        run.series
            .write(&path)
            .map_err(|e| crate::Error::io(&path, e))?;
    }
    let path = out.join("summary.csv");
    summary_table(&rows)
        .write(&path)
        .map_err(|e| crate::Error::io(&path, e))?;
    super::write_manifest(out, "controller_checks", params)
        .map_err(|e| crate::Error::io(out, e))?;
    Ok(rows)
}

/// Runs every check and writes `<name>.csv` per check, `summary.csv` and `manifest.json`.
pub fn write_all(out: &Path, params: &CheckParams) -> Result<Vec<CheckRow>, crate::Error> {
    let (runs, _) = run_all(params)?;
    write_runs(out, params, &runs)
}
