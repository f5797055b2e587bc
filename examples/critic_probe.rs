//! How much the critics' Q depends on the action at held states (an arm that did not move in the
//! last cycle) against free states, along the deterministic policies' own runs on Table 5 tasks,
//! and how many actions would actually move a held arm. A diagnostic of a training run (it needs
//! the full run checkpoint with the Q networks, not the shipped policy-only one):
//!
//! ```sh
//! cargo run --release --example critic_probe -- RUN_DIR [TASKS]
//! ```
use std::path::PathBuf;
use std::sync::Arc;

use anyhow::Context;
use burn::prelude::*;
use dual_arm_env::config::Scenario;
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::DualArmEnv;
use dual_arm_env::planners::{Command, EpisodeOptions, Planner, run_episode, sample_tasks};
use dual_arm_env::task::{Task, TaskSampler};
use dual_arm_env::{ArmSide, DualArmRobot};
use dual_arm_sac::sac::Agent;
use dual_arm_sac::train::TrainConfig;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Uniform random actions Q is evaluated on at each probed state.
const N_ACT: usize = 64;
/// Uniform random actions tried on a scratch environment at each probed held state.
const N_TRY: usize = 16;
/// Every this many cycles a state is probed.
const EVERY: usize = 10;

struct Probe {
    agents: [Agent; 2],
    last: [[f64; 7]; 2],
    cycle: usize,
    rng: ChaCha8Rng,
    /// Per class (0 free, 1 held): count, and sums of the std of Q over actions, of its range
    /// and of Q(μ) − mean Q.
    stats: [[f64; 4]; 2],
    scratch: DualArmEnv,
    curriculum: Curriculum,
    /// Actions that moved a held arm, actions tried.
    escapes: [f64; 2],
}

impl Probe {
    fn q_spread(&mut self, arm: usize, obs: &[f32], mu: &[f32]) -> (f64, f64, f64) {
        let agent = &self.agents[arm];
        let d = obs.len();
        let mut o = Vec::with_capacity((N_ACT + 1) * d);
        let mut a = Vec::with_capacity((N_ACT + 1) * 8);
        for k in 0..=N_ACT {
            o.extend_from_slice(obs);
            if k == 0 {
                a.extend_from_slice(mu);
            } else {
                for _ in 0..8 {
                    a.push(self.rng.random_range(-1.0f32..=1.0));
                }
            }
        }
        let dev = agent.device();
        let ot = Tensor::<2>::from_data(TensorData::new(o, [N_ACT + 1, d]), dev);
        let at = Tensor::<2>::from_data(TensorData::new(a, [N_ACT + 1, 8]), dev);
        let nets = agent.networks();
        let q1 = nets.q1.forward(ot.clone(), at.clone());
        let q2 = nets.q2.forward(ot, at);
        let q: Vec<f32> = q1
            .min_pair(q2)
            .into_data()
            .try_to_vec::<f32>()
            .expect("f32 Q values");
        let rest = &q[1..];
        let mean = rest.iter().map(|v| *v as f64).sum::<f64>() / N_ACT as f64;
        let var = rest.iter().map(|v| (*v as f64 - mean).powi(2)).sum::<f64>() / N_ACT as f64;
        let (lo, hi) = rest.iter().fold((f64::MAX, f64::MIN), |(l, h), v| {
            (l.min(*v as f64), h.max(*v as f64))
        });
        (var.sqrt(), hi - lo, q[0] as f64 - mean)
    }
}

impl Planner for Probe {
    fn name(&self) -> &str {
        "probe"
    }
    fn plan(&mut self, env: &DualArmEnv, _task: &Task) -> bool {
        self.last = [*env.joints(ArmSide::Right), *env.joints(ArmSide::Left)];
        self.cycle = 0;
        true
    }
    fn command(&mut self, env: &DualArmEnv) -> Command {
        let mut out = [[0.0f32; 8]; 2];
        self.cycle += 1;
        for (i, side) in [ArmSide::Right, ArmSide::Left].into_iter().enumerate() {
            if env.reached(side) {
                continue;
            }
            let obs = env.observation(side).to_vec();
            let mu = self.agents[i].act(&obs, true, &mut self.rng);
            out[i].copy_from_slice(&mu);
            let held = *env.joints(side) == self.last[i] && self.cycle > 1;
            self.last[i] = *env.joints(side);
            if self.cycle.is_multiple_of(EVERY) {
                if held {
                    let other = 1 - i;
                    let other_side = [ArmSide::Right, ArmSide::Left][other];
                    let mu_other = if env.reached(other_side) {
                        vec![0.0; 8]
                    } else {
                        self.agents[other].act(env.observation(other_side), true, &mut self.rng)
                    };
                    let snap = env.snapshot();
                    for _ in 0..N_TRY {
                        let mut pair = [[0.0f32; 8]; 2];
                        for v in pair[i].iter_mut() {
                            *v = self.rng.random_range(-1.0f32..=1.0);
                        }
                        pair[other].copy_from_slice(&mu_other);
                        self.scratch.restore(&snap);
                        let before = *self.scratch.joints(side);
                        self.scratch
                            .step(&pair, &self.curriculum)
                            .expect("a restored round in progress steps");
                        self.escapes[1] += 1.0;
                        if *self.scratch.joints(side) != before {
                            self.escapes[0] += 1.0;
                        }
                    }
                }
                let (sd, range, adv) = self.q_spread(i, &obs, &mu);
                let s = &mut self.stats[usize::from(held)];
                s[0] += 1.0;
                s[1] += sd;
                s[2] += range;
                s[3] += adv;
            }
        }
        Command::Actions(out)
    }
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let Some(run) = args.next().map(PathBuf::from) else {
        eprintln!("usage: critic_probe RUN_DIR [TASKS]");
        std::process::exit(2);
    };
    let n_tasks: usize = args.next().and_then(|v| v.parse().ok()).unwrap_or(100);
    let ck = run.join("checkpoint");
    let config = TrainConfig::load(&ck.join("config.toml"))?;
    let robot = Arc::new(DualArmRobot::load(&config.robot.role_map)?);
    let env_cfg = config.env.clone();
    let sampler = TaskSampler {
        scenario: Scenario::Random,
        limits_m: env_cfg.collision_limits.as_array(),
        collision_prone_half_width_m: env_cfg.collision_prone_half_width_m,
    };
    let tasks = sample_tasks(&robot, &sampler, 1.0, n_tasks, 0)?;
    let curriculum = Curriculum::final_values(env_cfg.curriculum);
    let load = |s: &str| {
        Agent::load(ck.join(s), &config.sac)
            .with_context(|| format!("{}: a run checkpoint with Q networks", ck.join(s).display()))
    };
    let mut p = Probe {
        agents: [load("right")?, load("left")?],
        last: [[0.0; 7]; 2],
        cycle: 0,
        rng: ChaCha8Rng::seed_from_u64(3),
        stats: [[0.0; 4]; 2],
        scratch: DualArmEnv::new(Arc::clone(&robot), &env_cfg, 0, 1.0)?,
        curriculum,
        escapes: [0.0; 2],
    };
    let mut ok = 0;
    for (i, task) in tasks.iter().enumerate() {
        let mut env = DualArmEnv::new(Arc::clone(&robot), &env_cfg, 0, 1.0)?;
        let options = EpisodeOptions::default();
        ok += usize::from(run_episode(&mut env, task, i, &mut p, &curriculum, options)?.success);
    }
    println!("{ok} of {} reached", tasks.len());
    println!(
        "held states: {} of {} uniform actions move the arm",
        p.escapes[0], p.escapes[1]
    );
    for (c, name) in ["free", "held"].iter().enumerate() {
        let s = p.stats[c];
        let n = s[0].max(1.0);
        println!(
            "{name}: {} states; over {N_ACT} uniform actions: std of Q {:.3}, max-min {:.3}; Q(mu) - mean Q {:.3}",
            s[0],
            s[1] / n,
            s[2] / n,
            s[3] / n
        );
    }
    Ok(())
}
