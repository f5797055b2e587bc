//! Do the critics see a better action than the policy's just before a self-collision? On
//! collision-prone (Table 7) tasks at the final tolerances, the deterministic policy of a run
//! checkpoint drives both arms; at each arm's first cycle of a contact (a self-collision event
//! after a cycle without one) and at the `LEAD` cycles before it, and at control states far from
//! any contact, the probe compares min(Q1, Q2) of the policy's action with that of `SAMPLES`
//! uniformly random actions: the share of random actions the critics prefer, and the best
//! random one's margin. If the critics preferred other actions before contacts more than
//! elsewhere, the actor would be failing to follow them; if not, the critics do not foresee it.
//!
//! ```sh
//! cargo run --release --example contact_probe -- RUN_DIR [ROUNDS]
//! ```

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::Context;
use dual_arm_env::config::{EnvConfig, Scenario};
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::DualArmEnv;
use dual_arm_env::{ArmSide, DualArmRobot};
use dual_arm_sac::sac::{CriticSnapshot, DualAgents};
use dual_arm_sac::train::TrainConfig;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Cycles before a contact that are probed.
const LEAD: usize = 8;
/// Random actions compared with the policy's at each probed state.
const SAMPLES: usize = 256;
/// A control state has no contact of its arm within this many cycles either side.
const CLEAR: usize = 30;

/// At one state: the share of random actions with a higher min Q than the policy's, and the
/// best random action's margin over it.
fn compare(
    critics: &CriticSnapshot,
    obs: &[f32],
    action: &[f32; 8],
    rng: &mut ChaCha8Rng,
) -> (f64, f64) {
    let mut rows = action.to_vec();
    rows.extend((0..SAMPLES * 8).map(|_| rng.random_range(-1.0f32..=1.0)));
    let q = critics.min_q(obs, &rows);
    let better = q[1..].iter().filter(|&&v| v > q[0]).count();
    let best = q[1..].iter().copied().fold(f32::NEG_INFINITY, f32::max);
    (better as f64 / SAMPLES as f64, f64::from(best - q[0]))
}

/// One arm's cycle: what it saw, what it did, whether it came into contact.
type Cycle = (Vec<f32>, [f32; 8], bool);

/// Mean and quartiles.
fn describe(v: &mut [f64]) -> String {
    if v.is_empty() {
        return "none".into();
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let mean = v.iter().sum::<f64>() / n as f64;
    format!(
        "mean {mean:.3}, quartiles {:.3} / {:.3} / {:.3} ({n} states)",
        v[n / 4],
        v[n / 2],
        v[3 * n / 4]
    )
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let run = PathBuf::from(
        args.get(1)
            .context("usage: contact_probe RUN_DIR [ROUNDS]")?,
    );
    let rounds: usize = args.get(2).map_or(Ok(300), |s| s.parse())?;
    let ck = run.join("checkpoint");
    let config = TrainConfig::load(&ck.join("config.toml"))?;
    let robot = Arc::new(DualArmRobot::load(&config.robot.role_map)?);
    let agents = DualAgents::load(&ck, &config.sac)
        .with_context(|| format!("{}: a run checkpoint with Q networks", ck.display()))?;
    let agents = [agents.right, agents.left];
    let critics = [agents[0].critics(), agents[1].critics()];
    let env_config = EnvConfig {
        scenario: Scenario::CollisionProne,
        ..config.env.clone()
    };
    let curriculum = Curriculum::final_values(env_config.curriculum);
    let mut env = DualArmEnv::new(robot, &env_config, 7, 1.0)?;
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    // Per lead (0 = the contact cycle's own state, k = k cycles before): shares and margins.
    let mut lead_share: Vec<Vec<f64>> = vec![Vec::new(); LEAD + 1];
    let mut lead_margin: Vec<Vec<f64>> = vec![Vec::new(); LEAD + 1];
    let (mut control_share, mut control_margin) = (Vec::new(), Vec::new());
    let mut contacts = 0;
    for _ in 0..rounds {
        env.reset(1.0)?;
        // Per arm: the round's cycles while it was active.
        let mut history: [Vec<Cycle>; 2] = [Vec::new(), Vec::new()];
        loop {
            let mut actions = [[0.0f32; 8]; 2];
            let mut obs: [Vec<f32>; 2] = [Vec::new(), Vec::new()];
            for (i, side) in ArmSide::BOTH.into_iter().enumerate() {
                obs[i] = env.observation(side).to_vec();
                actions[i].copy_from_slice(&agents[i].act(&obs[i], true, &mut rng));
            }
            let active = ArmSide::BOTH.map(|side| !env.reached(side));
            let r = env.step(&actions, &curriculum)?;
            for (i, side) in ArmSide::BOTH.into_iter().enumerate() {
                if active[i] {
                    let contact = r.arm(side).events.self_collision;
                    history[i].push((std::mem::take(&mut obs[i]), actions[i], contact));
                }
            }
            if r.round_ended {
                break;
            }
        }
        for (i, h) in history.iter().enumerate() {
            let contact_at: Vec<usize> = (0..h.len()).filter(|&t| h[t].2).collect();
            for t in 0..h.len() {
                if h[t].2 && (t == 0 || !h[t - 1].2) {
                    contacts += 1;
                    for k in 0..=LEAD.min(t) {
                        let (o, a, _) = &h[t - k];
                        let (share, margin) = compare(&critics[i], o, a, &mut rng);
                        lead_share[k].push(share);
                        lead_margin[k].push(margin);
                    }
                }
            }
            // Controls: every 25th cycle clear of contacts by CLEAR cycles either side.
            for t in (0..h.len()).step_by(25) {
                if contact_at.iter().all(|&c| c.abs_diff(t) > CLEAR) {
                    let (o, a, _) = &h[t];
                    let (share, margin) = compare(&critics[i], o, a, &mut rng);
                    control_share.push(share);
                    control_margin.push(margin);
                }
            }
        }
    }
    println!(
        "{rounds} collision-prone rounds, {contacts} contacts (an arm's first self-collision cycle)"
    );
    println!("share of {SAMPLES} random actions with a higher min Q than the policy's:");
    println!(
        "  control (no contact within {CLEAR} cycles): {}",
        describe(&mut control_share)
    );
    for k in (0..=LEAD).rev() {
        println!(
            "  {k} cycles before the contact: {}",
            describe(&mut lead_share[k])
        );
    }
    println!("best random action's min Q minus the policy's:");
    println!("  control: {}", describe(&mut control_margin));
    for k in (0..=LEAD).rev() {
        println!(
            "  {k} cycles before the contact: {}",
            describe(&mut lead_margin[k])
        );
    }
    Ok(())
}
