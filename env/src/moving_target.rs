//! The `moving-target` scenario's target paths (beyond the paper): each arm starts on its
//! target, which then moves along a smooth path for `env.moving_target.duration_s` and stops.
//!
//! The path is a uniform Catmull-Rom spline in the arm's joint space through the start joints,
//! the task's target joints and further eq. 25 draws, so every point of it is a reachable pose
//! inside the joint limits with a configuration to show for it (the witness joint-space planners
//! steer to). Each cycle the target advances along its spline as far as the position speed
//! (`speed_m_s`) and the rotation rate (`rate_rad_s`) allow; at the spline's end it stops early.
//! The path depends on the task alone (its RNG is seeded from the task's joints), so every
//! planner, run and thread count sees the same one. The targets' configurations may come
//! closer than the Table 4 limits on the way (a planner that follows them into collision meets
//! the safety layer; one that keeps clear lags its target there); the sampler keeps only tasks
//! whose targets stop where their configurations are free, so every round can end in success.

use nalgebra::Isometry3;

use crate::config::MovingTargetConfig;
use crate::robot::{ArmModel, DualArmRobot};
use crate::task::pair_in_collision;

/// Where one arm's target is after some cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TargetPoint {
    /// The target tool pose.
    pub tool: Isometry3<f64>,
    /// A configuration with that tool pose (inside the joint limits).
    pub joints: [f64; 7],
}

/// Both arms' targets on every cycle of the moving phase.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetPath {
    /// `points[k]` = [right, left] targets after k cycles, k = 0 ..= moving cycles.
    points: Vec<[TargetPoint; 2]>,
}

impl TargetPath {
    /// The path through both arms' joint-space `waypoints` ([right, left]; the first is where the
    /// targets start), moving as `config` allows every `cycle_s`.
    pub fn through(
        robot: &DualArmRobot,
        [right, left]: [&[[f64; 7]]; 2],
        config: &MovingTargetConfig,
        cycle_s: f64,
    ) -> Self {
        let n = config.moving_cycles(cycle_s);
        let step = (config.speed_m_s * cycle_s, config.rate_rad_s * cycle_s);
        let r = arm_points(&robot.right, right, n, step);
        let l = arm_points(&robot.left, left, n, step);
        let points = r.into_iter().zip(l).map(|(r, l)| [r, l]).collect();
        Self { points }
    }

    /// Whether the targets' configurations where they stop are closer than the Table 4 limits.
    pub fn stops_in_collision(&self, robot: &DualArmRobot, limits_m: &[f64; 15]) -> bool {
        let [r, l] = self.at(usize::MAX);
        pair_in_collision(
            robot,
            limits_m,
            &robot.right.fk(&r.joints),
            &robot.left.fk(&l.joints),
        )
    }

    /// The cycles the targets move.
    pub fn moving_cycles(&self) -> usize {
        self.points.len() - 1
    }

    /// Both targets after `cycle` cycles (the last point from the stop on).
    pub fn at(&self, cycle: usize) -> &[TargetPoint; 2] {
        &self.points[cycle.min(self.points.len() - 1)]
    }
}

/// One arm's target at the start and after each of `n` cycles.
fn arm_points(
    arm: &ArmModel,
    waypoints: &[[f64; 7]],
    n: usize,
    (max_move_m, max_turn_rad): (f64, f64),
) -> Vec<TargetPoint> {
    let end = (waypoints.len() - 1) as f64;
    let point = |s: f64| {
        let joints = spline(arm, waypoints, s);
        TargetPoint {
            tool: arm.fk(&joints).tool,
            joints,
        }
    };
    // How far a step from `a` to `b` goes, in units of the allowed step (1 = at a limit).
    let ratio = |a: &Isometry3<f64>, b: &Isometry3<f64>| {
        let moved = (b.translation.vector - a.translation.vector).norm() / max_move_m;
        let turned = (a.rotation.inverse() * b.rotation).angle() / max_turn_rad;
        moved.max(turned)
    };
    let mut s = 0.0;
    let mut ds = 1e-3;
    let mut out = vec![point(0.0)];
    for _ in 0..n {
        let here = out.last().expect("starts with one point").tool;
        if s >= end {
            out.push(point(end));
            continue;
        }
        // Secant steps on the parameter toward a step at the limit, then halving until it is
        // within it: the speed and the rate never exceed their maxima.
        let mut next = point((s + ds).min(end));
        for _ in 0..6 {
            let r = ratio(&here, &next.tool);
            if r <= 0.0 || (0.98..=1.0).contains(&r) || (s + ds >= end && r <= 1.0) {
                break;
            }
            ds = (ds * 0.995 / r).min(end - s);
            next = point(s + ds);
        }
        while ratio(&here, &next.tool) > 1.0 {
            ds *= 0.5;
            next = point(s + ds);
        }
        s = (s + ds).min(end);
        out.push(next);
    }
    out
}

/// The uniform Catmull-Rom spline through `w` at parameter `s` ∈ [0, len − 1] (the end points
/// doubled), clamped to the arm's joint limits.
fn spline(arm: &ArmModel, w: &[[f64; 7]], s: f64) -> [f64; 7] {
    let last = w.len() - 1;
    let i = (s.floor() as usize).min(last - 1);
    let t = s - i as f64;
    let p0 = &w[i.saturating_sub(1)];
    let (p1, p2) = (&w[i], &w[i + 1]);
    let p3 = &w[(i + 2).min(last)];
    let lim = arm.limits();
    std::array::from_fn(|k| {
        let v = 0.5
            * (2.0 * p1[k]
                + (p2[k] - p0[k]) * t
                + (2.0 * p0[k] - 5.0 * p1[k] + 4.0 * p2[k] - p3[k]) * t * t
                + (3.0 * p1[k] - p0[k] - 3.0 * p2[k] + p3[k]) * t * t * t);
        v.clamp(lim.lower_rad[k], lim.upper_rad[k])
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_spline_passes_through_its_waypoints_and_is_straight_on_a_line() {
        let models = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
        let robot = crate::robot::DualArmRobot::load(&models.join("dual_arm.toml")).unwrap();
        let arm = &robot.right;
        // Collinear waypoints, equally spaced: Catmull-Rom is the straight line at uniform speed.
        let w: Vec<[f64; 7]> = (0..4).map(|i| [0.1 * i as f64 + 0.2; 7]).collect();
        for (i, p) in w.iter().enumerate() {
            let q = super::spline(arm, &w, i as f64);
            assert!(q.iter().zip(p).all(|(a, b)| (a - b).abs() < 1e-12), "{q:?}");
        }
        let mid = super::spline(arm, &w, 1.5);
        for v in mid {
            assert!((v - 0.35).abs() < 1e-12, "{v}");
        }
    }
}
