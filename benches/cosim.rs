//! Co-simulation throughput: one 1 kHz cycle of the dual-arm crate scene with the SIMPLe
//! policy (GGP at 30 Hz on a real recording), the impedance controller and mj_step, against
//! raw mj_step of exactly the same motion, both in the same run (target ≥ 0.98 of raw): timed
//! one after the other and, to cancel changes of load, alternating segment by segment.
//! `cargo bench --bench cosim -- none` runs the alternating comparison alone (a filter that
//! names no benchmark; `scripts/bench-cosim-ab` uses it).
//!
//! The same motion: a segment of the co-simulation is recorded once (qpos, qvel, the solver's
//! warm start and the controls before every step). `cosim_cycle` runs that segment again and
//! again from its first state (policies and rate limiters restored too, so it is the same
//! trajectory); `mj_step_replay` steps MuJoCo from each recorded state with its recorded
//! controls, so the physics does the same work (same contacts, same solver iterations) and
//! the difference is what the policy and the controller add. Restoring a state costs the raw
//! side a copy of 2 nv + nq + nu numbers per step (about 0.1 % of a step). The interleaved
//! comparison also steps the recorded states as `mj_step1` + `mj_step2` with nothing in
//! between (the cycle's split), which separates what the split costs MuJoCo from what the
//! cycle's own code costs.

mod common;

use std::time::{Duration, Instant};

use common::{quantile, Harness, Settings};
use simple_bimanual::control::{ArmCommand, Controller, CouplingParams, ImpedanceParams};
use simple_bimanual::execution::ArmPolicy;
use simple_bimanual::execution::Cycle;
use simple_bimanual::mujoco::{Data, Model};
use simple_bimanual::policy::{GgpParams, Recording};
use simple_bimanual::robot::Side;
use simple_bimanual::scene::SceneParams;

/// Cycles in the replayed segment (2 s of motion), after this many cycles of warm-up.
const SEGMENT: usize = 2000;
const WARM_UP: usize = 3000;
/// Rounds of the interleaved comparison, each the whole segment on both sides (about 10 s).
const ROUNDS: usize = 40;
/// The throughput the co-simulation must reach, as a fraction of raw mj_step (issue 14).
const TARGET: f64 = 0.98;

/// The co-simulation's state outside MuJoCo: policies, commands, the rate limiters and the
/// cycle counter.
#[derive(Clone)]
struct Cosim {
    policies: Vec<ArmPolicy>,
    commands: Vec<ArmCommand>,
    controller: Controller,
    step: usize,
}

/// Puts the co-simulation state `c` into `cycle`.
fn load(cycle: &mut Cycle, c: &Cosim) {
    for (i, cmd) in c.commands.iter().enumerate() {
        *cycle.command_mut(i) = *cmd;
    }
    *cycle.controller_mut() = c.controller.clone();
}

/// The physical state before a step and the controls it ran with.
struct Snapshot {
    time: f64,
    qpos: Vec<f64>,
    qvel: Vec<f64>,
    warmstart: Vec<f64>,
    ctrl: Vec<f64>,
}

fn restore(data: &mut Data, s: &Snapshot) {
    data.set_time(s.time);
    data.qpos_mut().copy_from_slice(&s.qpos);
    data.qvel_mut().copy_from_slice(&s.qvel);
    data.qacc_warmstart_mut().copy_from_slice(&s.warmstart);
    data.ctrl_mut().copy_from_slice(&s.ctrl);
}

fn step(cycle: &mut Cycle, c: &mut Cosim) {
    // The policy runs every 33rd cycle (30 Hz at 1 kHz).
    if c.step.is_multiple_of(33) {
        for (i, p) in c.policies.iter_mut().enumerate() {
            let out = p.update(&cycle.states()[i].pos);
            let cmd = cycle.command_mut(i);
            cmd.goal_pos = out.goal_world;
            cmd.goal_rot = out.goal_rot_world;
            cmd.beta = out.beta;
        }
    }
    cycle.step().unwrap();
    c.step += 1;
}

/// The co-simulation state of `cycle` and `c` now.
fn save(cycle: &Cycle, c: &Cosim) -> Cosim {
    Cosim {
        commands: cycle.commands().to_vec(),
        controller: cycle.controller().clone(),
        ..c.clone()
    }
}

fn main() {
    let mut h = Harness::new("cosim_vs_step");
    let model = Model::from_xml_str(&SceneParams::crate_scene().to_mjcf()).unwrap();
    // The authors' real recording, kept as a test fixture (tests/data/simple-recordings).
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/simple-recordings/dual_last.npz");
    let rec = Recording::read(&dir, 30.0, Side::Right)
        .expect("tests/data/simple-recordings/dual_last.npz");
    let controller = Controller::new(
        2,
        ImpedanceParams::default(),
        CouplingParams::default(),
        model.timestep(),
    );
    let mut cycle = Cycle::new(&model, &Side::BOTH, controller).unwrap();
    let policies: Vec<ArmPolicy> = Side::BOTH
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let p = cycle.plant().data.body_pos(cycle.arms()[i].base);
            let base = nalgebra::Isometry3::translation(p[0], p[1], p[2]);
            ArmPolicy::new(rec.arm(*s).unwrap().clone(), base, GgpParams::default()).unwrap()
        })
        .collect();
    let commands: Vec<ArmCommand> = cycle.commands().to_vec();
    let mut sim = Cosim {
        policies,
        commands,
        controller: cycle.controller().clone(),
        step: 0,
    };
    for _ in 0..WARM_UP {
        step(&mut cycle, &mut sim);
    }
    // The segment's start, and every state of it with its controls.
    let snapshot = |data: &Data| Snapshot {
        time: data.time(),
        qpos: data.qpos().to_vec(),
        qvel: data.qvel().to_vec(),
        warmstart: data.qacc_warmstart().to_vec(),
        ctrl: data.ctrl().to_vec(),
    };
    let start = (snapshot(&cycle.plant().data), save(&cycle, &sim));
    let mut segment = Vec::with_capacity(SEGMENT);
    for _ in 0..SEGMENT {
        let mut s = snapshot(&cycle.plant().data);
        step(&mut cycle, &mut sim);
        s.ctrl = cycle.plant().data.ctrl().to_vec();
        segment.push(s);
    }

    // The replay is the same motion: from the segment's start the co-simulation reaches the
    // same final state, and so does stepping the recorded states.
    let end = cycle.plant().data.qpos().to_vec();
    let rewind = |cycle: &mut Cycle| {
        restore(&mut cycle.plant_mut().data, &start.0);
        cycle.plant_mut().refresh().unwrap();
        load(cycle, &start.1);
        start.1.clone()
    };
    let mut again = rewind(&mut cycle);
    for _ in 0..SEGMENT {
        step(&mut cycle, &mut again);
    }
    let mut data = Data::new(&model).unwrap();
    restore(&mut data, &segment[SEGMENT - 1]);
    data.step().unwrap();
    for (name, q) in [
        ("co-simulation", cycle.plant().data.qpos()),
        ("replay", data.qpos()),
    ] {
        let diff = q
            .iter()
            .zip(&end)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            diff < 1e-9,
            "the {name} left the recorded segment by {diff}"
        );
    }

    let raw = h.custom("mj_step_replay", Settings::default(), |iters| {
        let t0 = Instant::now();
        for i in 0..iters as usize {
            restore(&mut data, &segment[i % SEGMENT]);
            data.step().unwrap();
        }
        t0.elapsed()
    });
    let cosim = h.custom("cosim_cycle", Settings::default(), |iters| {
        let mut total = Duration::ZERO;
        let mut left = iters as usize;
        while left > 0 {
            // Back to the segment's start (not timed).
            let mut s = rewind(&mut cycle);
            let n = left.min(SEGMENT);
            let t0 = Instant::now();
            for _ in 0..n {
                step(&mut cycle, &mut s);
            }
            total += t0.elapsed();
            left -= n;
        }
        total
    });
    if let (Some(raw), Some(cosim)) = (raw, cosim) {
        println!(
            "\nmedians one after the other: mj_step (same motion) {:.2} µs, co-simulation cycle \
             {:.2} µs → throughput {:.3} of raw (target ≥ {TARGET})",
            raw / 1e3,
            cosim / 1e3,
            raw / cosim
        );
    }

    // The two above are timed one after the other, seconds apart; on a machine shared with
    // other work a change of load in between moves their ratio by several per cent. Here they
    // alternate in blocks of BLOCK steps of the same stretch of motion, so both halves of a
    // pair see the same load, and each round of the whole segment gives one ratio (summed
    // times); the median over rounds is the figure to hold against the target. Only under
    // `cargo bench`, not in `cargo test --benches`.
    if !h.measuring() {
        return;
    }
    let mut rounds: Vec<Round> = Vec::with_capacity(ROUNDS);
    for _ in 0..ROUNDS {
        let mut round = Round::default();
        let mut s = rewind(&mut cycle);
        for block in segment.chunks(BLOCK) {
            let t0 = Instant::now();
            for snap in block {
                restore(&mut data, snap);
                data.step().unwrap();
            }
            let t1 = Instant::now();
            for snap in block {
                restore(&mut data, snap);
                data.step1().unwrap();
                data.step2().unwrap();
            }
            let t2 = Instant::now();
            for _ in 0..block.len() {
                step(&mut cycle, &mut s);
            }
            round.raw += (t1 - t0).as_secs_f64();
            round.split += (t2 - t1).as_secs_f64();
            round.cosim += t2.elapsed().as_secs_f64();
        }
        rounds.push(round);
    }
    let per_step = |t: f64| t / SEGMENT as f64 * 1e6;
    // One side's seconds per round (per_step is linear: the median of the per-step times is
    // per_step of the median).
    let side = |f: fn(&Round) -> f64| rounds.iter().map(f).collect::<Vec<f64>>();
    let ratios = side(|r| r.raw / r.cosim);
    // Where the loss is: the cycle steps MuJoCo in two halves (mj_step1, then the policy, the
    // state and the controller, then mj_step2) where the raw side calls mj_step; the third
    // side replays the same states through the two halves with the recorded controls and
    // nothing between them. raw / split is what splitting costs MuJoCo, split / cosim what the
    // cycle's own code costs (both as throughputs, 1 = free).
    let split = side(|r| r.raw / r.split);
    let ours = side(|r| r.split / r.cosim);
    println!(
        "\ninterleaved, {ROUNDS} rounds of {SEGMENT} steps in blocks of {BLOCK}: mj_step {:.2} µs, \
         co-simulation cycle {:.2} µs (medians) → throughput {:.3} of raw (median over rounds; \
         quartiles {:.3}–{:.3}; target ≥ {TARGET})",
        per_step(quantile(&side(|r| r.raw), 0.5)),
        per_step(quantile(&side(|r| r.cosim), 0.5)),
        quantile(&ratios, 0.5),
        quantile(&ratios, 0.25),
        quantile(&ratios, 0.75),
    );
    println!(
        "of which: mj_step1 + mj_step2 {:.2} µs, {:.3} of mj_step (median over rounds; quartiles \
         {:.3}–{:.3}); the cycle's throughput against the split step (what its own code costs: \
         policy, state, controller) {:.3} (quartiles {:.3}–{:.3})",
        per_step(quantile(&side(|r| r.split), 0.5)),
        quantile(&split, 0.5),
        quantile(&split, 0.25),
        quantile(&split, 0.75),
        quantile(&ours, 0.5),
        quantile(&ours, 0.25),
        quantile(&ours, 0.75),
    );
}

/// Steps per block of the interleaved comparison (about 10 ms of each kind).
const BLOCK: usize = 200;

/// One round of the interleaved comparison: seconds spent on each side (mj_step, mj_step1 +
/// mj_step2, the co-simulation cycle).
#[derive(Default)]
struct Round {
    raw: f64,
    split: f64,
    cosim: f64,
}
