//! How a training run's policies and critics behave on training tasks at given tolerances — the
//! measurements behind the hindsight-relabelling default (docs/experiments.md): how often each
//! arm reaches, how much of the time it is held, whether its position action heads for the
//! target, whether its critics prefer heading for the target (min Q with the position part of the
//! action toward vs away from it) and which way their gradient points, and where unreached arms
//! end. It needs the run checkpoint with its Q networks.
//!
//! ```sh
//! cargo run --release --example policy_probe -- RUN_DIR [ROUNDS] [det|sampled] [POS_TOL_M QUAT_TOL S]
//! ```
//! Without tolerances the curriculum's start values (0.08 m, 0.4, S = 0.5) are used.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::Context;
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::DualArmEnv;
use dual_arm_env::{ArmSide, DualArmRobot};
use dual_arm_sac::sac::{CriticSnapshot, DualAgents};
use dual_arm_sac::train::TrainConfig;
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Every this many cycles the critics are probed.
const PROBE_EVERY: usize = 7;
/// Finite-difference step of the critics' action gradient.
const H: f32 = 0.1;

/// The critics at one state: Q(toward) − Q(away) with the position action a unit vector, and
/// the cosine between their position gradient at `action` and the direction to the target `u`.
fn critic_heading(
    critics: &CriticSnapshot,
    obs: &[f32],
    action: &[f32; 8],
    u: &Vector3<f64>,
) -> (f64, f64) {
    let mut rows = Vec::with_capacity(8);
    for sign in [1.0f32, -1.0] {
        let mut a = *action;
        for k in 0..3 {
            a[k] = sign * u[k] as f32;
        }
        rows.push(a);
    }
    for k in 0..3 {
        for sign in [1.0f32, -1.0] {
            let mut a = *action;
            a[k] += sign * H;
            rows.push(a);
        }
    }
    let rows: Vec<f32> = rows.iter().flatten().copied().collect();
    let q = critics.min_q(obs, &rows);
    let g = Vector3::new(q[2] - q[3], q[4] - q[5], q[6] - q[7]).map(f64::from);
    let cos = if g.norm() > 0.0 {
        g.dot(u) / g.norm()
    } else {
        0.0
    };
    (f64::from(q[0] - q[1]), cos)
}

fn quartiles(mut v: Vec<f64>) -> [f64; 3] {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    [v[n / 4], v[n / 2], v[3 * n / 4]]
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let run = PathBuf::from(
        args.get(1)
            .context("usage: policy_probe RUN_DIR [ROUNDS] [det|sampled] [POS_TOL_M QUAT_TOL S]")?,
    );
    let rounds: usize = args.get(2).map_or(Ok(50), |s| s.parse())?;
    let sampled = args.get(3).is_some_and(|s| s == "sampled");
    let ck = run.join("checkpoint");
    let config = TrainConfig::load(&ck.join("config.toml"))?;
    let robot = Arc::new(DualArmRobot::load(&config.robot.role_map)?);
    let agents = DualAgents::load(&ck, &config.sac)
        .with_context(|| format!("{}: a run checkpoint with Q networks", ck.display()))?;
    let agents = [agents.right, agents.left];
    let critics = [agents[0].critics(), agents[1].critics()];
    let mut curriculum = Curriculum::new(config.env.curriculum);
    if let (Some(p), Some(q), Some(s)) = (args.get(4), args.get(5), args.get(6)) {
        curriculum.pos_tolerance_m = p.parse()?;
        curriculum.quat_tolerance = q.parse()?;
        curriculum.range = s.parse()?;
    }
    let mut env = DualArmEnv::new(robot, &config.env, 99, curriculum.range)?;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut reached, mut held, mut cycles) = ([0usize; 2], [0usize; 2], 0usize);
    let (mut heading, mut free) = (0.0f64, 0usize);
    let (mut dq, mut dq_positive, mut grad_cos, mut probes) = (0.0f64, 0usize, 0.0f64, 0usize);
    let mut unreached: Vec<(f64, f64)> = Vec::new();
    for _ in 0..rounds {
        env.reset(curriculum.range)?;
        loop {
            let mut actions = [[0.0f32; 8]; 2];
            for (i, side) in ArmSide::BOTH.into_iter().enumerate() {
                let obs = env.observation(side);
                actions[i].copy_from_slice(&agents[i].act(obs, !sampled, &mut rng));
                let to = env.target_tool(side).translation.vector
                    - env.arm_fk(side).tool.translation.vector;
                let a = Vector3::new(actions[i][0], actions[i][1], actions[i][2]).map(f64::from);
                if env.reached(side) || env.held(side) || to.norm() < 1e-6 || a.norm() < 1e-6 {
                    continue;
                }
                let u = to / to.norm();
                heading += a.dot(&u) / a.norm();
                free += 1;
                if cycles.is_multiple_of(PROBE_EVERY) {
                    let (d, c) = critic_heading(&critics[i], obs, &actions[i], &u);
                    dq += d;
                    dq_positive += usize::from(d > 0.0);
                    grad_cos += c;
                    probes += 1;
                }
            }
            let r = env.step(&actions, &curriculum)?;
            cycles += 1;
            for (i, side) in ArmSide::BOTH.into_iter().enumerate() {
                held[i] += usize::from(r.arm(side).held);
            }
            if r.round_ended {
                for (i, side) in ArmSide::BOTH.into_iter().enumerate() {
                    if env.reached(side) {
                        reached[i] += 1;
                    } else {
                        unreached.push((env.pos_error_m(side), env.quat_error(side)));
                    }
                }
                break;
            }
        }
    }
    println!(
        "{rounds} rounds at {:.3} m / {:.2}, S {:.2}, {} actions",
        curriculum.pos_tolerance_m,
        curriculum.quat_tolerance,
        curriculum.range,
        if sampled { "sampled" } else { "deterministic" }
    );
    println!(
        "reached: right {:.1} %, left {:.1} %; held {:.1} / {:.1} % of cycles",
        100.0 * reached[0] as f64 / rounds as f64,
        100.0 * reached[1] as f64 / rounds as f64,
        100.0 * held[0] as f64 / cycles as f64,
        100.0 * held[1] as f64 / cycles as f64
    );
    let per = |v: f64, n: usize| v / n.max(1) as f64;
    println!(
        "free cycles: position action toward the target, mean cos {:.3}",
        per(heading, free)
    );
    println!(
        "critics over {probes} states: Q(toward) − Q(away) mean {:.3}, positive at {:.1} %; position gradient toward the target, mean cos {:.3}",
        per(dq, probes),
        100.0 * dq_positive as f64 / probes.max(1) as f64,
        per(grad_cos, probes)
    );
    if !unreached.is_empty() {
        let p = quartiles(unreached.iter().map(|u| u.0).collect());
        let q = quartiles(unreached.iter().map(|u| u.1).collect());
        println!(
            "{} unreached arms end p25/p50/p75 {:.3}/{:.3}/{:.3} m and {:.3}/{:.3}/{:.3} from their targets",
            unreached.len(),
            p[0],
            p[1],
            p[2],
            q[0],
            q[1],
            q[2]
        );
    }
    Ok(())
}
