//! How reachable the training task is for scripted controllers: per-arm reach share and event
//! rates of rounds at a fixed curriculum (default: the start values), for a controller that
//! heads straight at the target (workspace-linear: line + slerp, φ held), the same with φ
//! steered toward the target joints' arm angle, and uniform random actions.
//!
//! `cargo run --release -p dual-arm-env --example reach_oracle -- CONFIG [ROUNDS] [S]`

use std::path::Path;
use std::sync::Arc;

use dual_arm_env::config::EnvConfig;
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::DualArmEnv;
use dual_arm_env::planners::{Command, Planner, WorkspaceLinear};
use dual_arm_env::{ArmSide, DualArmRobot};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[derive(Clone, Copy, Debug)]
enum Controller {
    Straight,
    StraightPhi,
    Random,
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let path = Path::new(args.get(1).map_or("configs/default.toml", String::as_str));
    let rounds: usize = args.get(2).map_or(Ok(300), |s| s.parse())?;
    let text = std::fs::read_to_string(path)?;
    let value: toml::Value = toml::from_str(&text)?;
    let role_map = value["robot"]["role_map"]
        .as_str()
        .ok_or_else(|| anyhow::anyhow!("no robot.role_map"))?;
    let role_map = path.parent().unwrap_or(Path::new(".")).join(role_map);
    let env_cfg: EnvConfig = value
        .get("env")
        .cloned()
        .map_or(Ok(EnvConfig::default()), |v| v.try_into())?;
    let robot = Arc::new(DualArmRobot::load(&role_map)?);
    let mut curriculum = Curriculum::new(env_cfg.curriculum);
    if let Some(s) = args.get(3) {
        curriculum.range = s.parse()?;
    }
    println!(
        "config {} rounds {rounds} S {:.2} tol {:.3} m / {:.2}",
        path.display(),
        curriculum.range,
        curriculum.pos_tolerance_m,
        curriculum.quat_tolerance
    );
    for controller in [
        Controller::Straight,
        Controller::StraightPhi,
        Controller::Random,
    ] {
        let mut env = DualArmEnv::new(Arc::clone(&robot), &env_cfg, 7, curriculum.range)?;
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut reached = [0usize; 2];
        let mut both = 0usize;
        let mut ev = [0usize; 4]; // rounds with an event: collision, limit, reach, singularity
        let mut ev_cycles = [0usize; 4];
        let mut cycles = 0usize;
        // Joint-limit holds by the joint that left its limits (first violating joint) and by
        // which side: [joint][0 = below lower, 1 = above upper].
        let mut violations = [[0usize; 2]; 7];
        let mut planner = WorkspaceLinear {
            arm_angle: dual_arm_env::planners::ArmAnglePath::Held,
        };
        for _ in 0..rounds {
            env.reset(curriculum.range)?;
            let mut round_ev = [false; 4];
            loop {
                let mut actions = match planner.command(&env) {
                    Command::Actions(a) => a,
                    Command::Joints(_) => unreachable!(),
                };
                match controller {
                    Controller::Straight => {}
                    Controller::StraightPhi => {
                        for (i, side) in ArmSide::BOTH.into_iter().enumerate() {
                            let arm = env.robot().arm(side);
                            let target_phi = arm.arm_angle(env.target_joints(side));
                            let d = target_phi - env.arm_angle_rad(side);
                            let d = (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                                - std::f64::consts::PI;
                            let per = std::f64::consts::PI * env_cfg.action_arm_angle_scale;
                            actions[i][7] = (d / per).clamp(-1.0, 1.0) as f32 * 0.5;
                        }
                    }
                    Controller::Random => {
                        for a in actions.iter_mut().flatten() {
                            *a = rng.random_range(-1.0..=1.0);
                        }
                    }
                }
                let before: Vec<_> = ArmSide::BOTH
                    .into_iter()
                    .map(|side| {
                        (
                            *env.joints(side),
                            env.arm_fk(side).tool.translation.vector,
                            env.tool_quat(side),
                            env.arm_angle_rad(side),
                        )
                    })
                    .collect();
                let r = env.step(&actions, &curriculum)?;
                for (i, (side, arm_step)) in [(ArmSide::Right, &r.right), (ArmSide::Left, &r.left)]
                    .into_iter()
                    .enumerate()
                {
                    if !arm_step.events.joint_limit {
                        continue;
                    }
                    let (q, p, quat, phi) = before[i];
                    let a = actions[i].map(|v| f64::from(v).clamp(-1.0, 1.0));
                    let pos =
                        p + nalgebra::Vector3::new(a[0], a[1], a[2]) * env_cfg.action_pos_scale_m;
                    let raw = nalgebra::Quaternion::new(
                        quat[0] + a[3] * env_cfg.action_quat_scale,
                        quat[1] + a[4] * env_cfg.action_quat_scale,
                        quat[2] + a[5] * env_cfg.action_quat_scale,
                        quat[3] + a[6] * env_cfg.action_quat_scale,
                    );
                    let desired = nalgebra::Isometry3::from_parts(
                        nalgebra::Translation3::from(pos),
                        nalgebra::UnitQuaternion::from_quaternion(raw),
                    );
                    let phi = phi + a[7] * std::f64::consts::PI * env_cfg.action_arm_angle_scale;
                    let arm = env.robot().arm(side);
                    if let Ok(sol) = arm.ik(&desired, phi, &q) {
                        let l = arm.limits();
                        if let Some(k) =
                            (0..7).find(|&k| sol[k] < l.lower_rad[k] || sol[k] > l.upper_rad[k])
                        {
                            violations[k][usize::from(sol[k] > l.upper_rad[k])] += 1;
                        }
                    }
                }
                cycles += 1;
                for arm in [&r.right, &r.left] {
                    let e = arm.events;
                    for (k, on) in [e.self_collision, e.joint_limit, e.reach, e.singularity]
                        .into_iter()
                        .enumerate()
                    {
                        round_ev[k] |= on;
                        ev_cycles[k] += usize::from(on);
                    }
                }
                if r.round_ended {
                    for (i, side) in ArmSide::BOTH.into_iter().enumerate() {
                        reached[i] += usize::from(env.reached(side));
                    }
                    both += usize::from(r.round_succeeded);
                    break;
                }
            }
            for k in 0..4 {
                ev[k] += usize::from(round_ev[k]);
            }
        }
        println!("  joint-limit holds by joint (below, above): {violations:?}");
        let pct = |n: usize| 100.0 * n as f64 / rounds as f64;
        let per_cycle = |n: usize| 100.0 * n as f64 / (2 * cycles) as f64;
        println!(
            "{controller:?}: reached R {:.1} % L {:.1} % both {:.1} % | rounds with coll {:.1} lim {:.1} reach {:.1} sing {:.1} % | arm-cycles with coll {:.2} lim {:.2} reach {:.2} sing {:.2} %",
            pct(reached[0]),
            pct(reached[1]),
            pct(both),
            pct(ev[0]),
            pct(ev[1]),
            pct(ev[2]),
            pct(ev[3]),
            per_cycle(ev_cycles[0]),
            per_cycle(ev_cycles[1]),
            per_cycle(ev_cycles[2]),
            per_cycle(ev_cycles[3]),
        );
    }
    Ok(())
}
