//! `workspace-linear`: the paper's "trajectory planning method in workspace" — each tool moves on
//! the straight line to its target position while its orientation slerps to the target one, at
//! the action-speed limit; the env's IK runs every cycle. The arm angle is interpolated to the
//! target joints' (the calibrated default) or held at its start value (`workspace-linear-held`).

use std::f64::consts::{PI, TAU};

use nalgebra::Vector3;

use super::episode::rotation_angle_rad;
use super::planner::{Command, Planner};
use crate::env::DualArmEnv;
use crate::robot::ArmSide;
use crate::task::Task;

/// What the arm angle φ does on the way.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ArmAnglePath {
    /// φ moves from its start value to the target joints' φ in step with the line and the
    /// slerp (default): the path ends at the task's target joints. Measured closer to the
    /// paper's workspace rows than `Held` (README, calibration).
    #[default]
    Interpolated,
    /// φ keeps its start value (SPEC §8's literal reading).
    Held,
}

/// Straight line + slerp in the workspace, as tool actions.
#[derive(Clone, Debug, Default)]
pub struct WorkspaceLinear {
    /// What φ does on the way (default: interpolated).
    pub arm_angle: ArmAnglePath,
}

/// `q` moved a fraction `t` of the way to `target` on the short arc (both unit, [w, x, y, z]).
fn slerp(q: &[f64; 4], target: &[f64; 4], t: f64) -> [f64; 4] {
    let mut dot: f64 = q.iter().zip(target).map(|(a, b)| a * b).sum();
    let mut tgt = *target;
    if dot < 0.0 {
        tgt = tgt.map(|c| -c);
        dot = -dot;
    }
    let omega = dot.min(1.0).acos();
    let (wa, wb) = if omega < 1e-9 {
        (1.0 - t, t)
    } else {
        let s = omega.sin();
        (((1.0 - t) * omega).sin() / s, (t * omega).sin() / s)
    };
    let mut out: [f64; 4] = std::array::from_fn(|i| wa * q[i] + wb * tgt[i]);
    let norm = out.iter().map(|c| c * c).sum::<f64>().sqrt();
    out.iter_mut().for_each(|c| *c /= norm);
    out
}

impl WorkspaceLinear {
    /// One arm's action: the next point of the line and the slerp (and of φ), as many cycles
    /// left as the slower of the line and the slerp needs at full speed.
    fn arm_action(env: &DualArmEnv, side: ArmSide, arm_angle: ArmAnglePath) -> [f32; 8] {
        let c = env.config();
        let position = env.arm_fk(side).tool.translation.vector;
        let target = env.target_tool(side);
        let to_target: Vector3<f64> = target.translation.vector - position;
        let q = env.tool_quat(side);
        let r = target.rotation;
        let q_target = [r.w, r.i, r.j, r.k];
        // Rotation angle left, and the largest rotation per cycle whose quaternion chord keeps
        // every component of q' − q within one action unit.
        let angle_left = rotation_angle_rad(&q, &q_target);
        let max_rotation = 4.0 * (c.action_quat_scale / 2.0).asin();
        let cycles_left = (to_target.norm() / c.action_pos_scale_m)
            .ceil()
            .max((angle_left / max_rotation).ceil())
            .max(1.0);
        let step = to_target / cycles_left;
        let q_next = slerp(&q, &q_target, 1.0 / cycles_left);
        let mut a = [0.0f32; 8];
        for k in 0..3 {
            a[k] = (step[k] / c.action_pos_scale_m) as f32;
        }
        for k in 0..4 {
            a[3 + k] = ((q_next[k] - q[k]) / c.action_quat_scale) as f32;
        }
        if arm_angle == ArmAnglePath::Interpolated {
            let target = env.robot().arm(side).arm_angle(env.target_joints(side));
            let left = (target - env.arm_angle_rad(side) + PI).rem_euclid(TAU) - PI;
            a[7] = (left / cycles_left / (PI * c.action_arm_angle_scale)) as f32;
        }
        a.map(|v| v.clamp(-1.0, 1.0))
    }
}

impl Planner for WorkspaceLinear {
    fn name(&self) -> &str {
        match self.arm_angle {
            ArmAnglePath::Interpolated => "workspace-linear",
            ArmAnglePath::Held => "workspace-linear-held",
        }
    }

    fn takes_turns(&self) -> bool {
        true
    }

    fn plan(&mut self, _env: &DualArmEnv, _task: &Task) -> bool {
        true
    }

    fn command(&mut self, env: &DualArmEnv) -> Command {
        // Re-aimed from the current pose each cycle: after a hold the tool stays on its line.
        Command::Actions([
            Self::arm_action(env, ArmSide::Right, self.arm_angle),
            Self::arm_action(env, ArmSide::Left, self.arm_angle),
        ])
    }
}

#[cfg(test)]
mod tests {
    use super::slerp;

    #[test]
    fn slerp_halfway_about_z_is_half_the_angle() {
        // Identity to 90° about z: halfway is 45° about z, (cos 22.5°, 0, 0, sin 22.5°).
        let h = std::f64::consts::FRAC_PI_4 / 2.0;
        let target = [
            std::f64::consts::FRAC_PI_4.cos(),
            0.0,
            0.0,
            std::f64::consts::FRAC_PI_4.sin(),
        ];
        let mid = slerp(&[1.0, 0.0, 0.0, 0.0], &target, 0.5);
        assert!((mid[0] - h.cos()).abs() < 1e-12 && (mid[3] - h.sin()).abs() < 1e-12);
        // The antipodal sign of the target gives the same short-arc result.
        let neg = slerp(&[1.0, 0.0, 0.0, 0.0], &target.map(|c| -c), 0.5);
        assert!((neg[0] - mid[0]).abs() < 1e-12 && (neg[3] - mid[3]).abs() < 1e-12);
    }
}
