//! The safety layer of SPEC §5: what stands between an agent's action (or a planner's joint
//! target) and the joints, for both arms of one 8 ms cycle. [`SafetyLayer::resolve`] reads as
//! its stages, in order:
//!
//! 1. [`SafetyLayer::commanded_tool_pose`]: the clipped action as a desired tool pose and arm angle;
//! 2. [`SafetyLayer::ik_at_commanded_arm_angle`]: the analytic IK there (none: *reach*, hold);
//! 3. [`SafetyLayer::search_arm_angle`]: `env.arm_angle = "search"` tries the other arm angles;
//! 4. [`SafetyLayer::beyond_reach_limit`]: the wrist beyond R_lim (*reach*, hold);
//! 5. [`SafetyLayer::apply_joint_limits`]: a joint outside its limits (*joint limit*: hold or clamp);
//! 6. [`SafetyLayer::shorten_to_joint_step`]: a weighted joint step over the limit (*singularity*);
//! 7. [`SafetyLayer::resolve_self_collisions`]: both arms' poses checked together (*self-collision*:
//!    slide or hold).
//!
//! Joint targets (planners that command joints) enter at stage 4. The events of each stage are
//! collected in the arm's [`Events`]; a cycle with any event earns the event penalty.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::arm_state::{ArmState, index, wrap_angle};
use crate::collision::{CollisionHits, PairDistances};
use crate::config::{
    ARM_ANGLE_SEARCH_RAD, ARM_ANGLE_SEARCH_STEP_RAD, ArmAngleResolution, EnvConfig,
    JointLimitResponse, SelfCollisionResponse,
};
use crate::ik::PoseIk;
use crate::kinematics::ArmFk;
use crate::robot::{ArmModel, ArmSide, DualArmRobot};
use crate::task::arm_capsules;

/// One cycle's safety-layer interventions for one arm, by kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Events {
    /// A pair of capsules came closer than its Table 4 limit: the arm held or slid.
    pub self_collision: bool,
    /// The IK solution left a joint's limits: the arm held, or its joints were clamped.
    pub joint_limit: bool,
    /// No IK solution, or the wrist beyond r_lim: the arm held.
    pub reach: bool,
    /// A joint would have moved faster than the speed limit: the move was clamped.
    pub singularity: bool,
}

impl Events {
    /// Whether any event happened.
    pub fn any(&self) -> bool {
        self.self_collision || self.joint_limit || self.reach || self.singularity
    }

    /// Accumulates another cycle's events.
    pub fn merge(&mut self, other: &Events) {
        self.self_collision |= other.self_collision;
        self.joint_limit |= other.joint_limit;
        self.reach |= other.reach;
        self.singularity |= other.singularity;
    }

    const REACH: Self = Self {
        self_collision: false,
        joint_limit: false,
        reach: true,
        singularity: false,
    };
}

/// What one arm is asked to do this cycle.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Command {
    /// The arm has reached its target (or waits): it stays where it is, no event.
    Stay,
    /// An agent's action (Δp, Δq, Δφ), each value clipped to [−1, 1].
    Tool([f64; 8]),
    /// A joint target (rad), from a planner that commands joints.
    Joints([f64; 7]),
}

/// A proposed move of one arm, and the events that shaped it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Proposal {
    /// Joints to move to (the current ones where the arm holds).
    pub joints: [f64; 7],
    /// The arm moves; false: it holds (or stays).
    pub moves: bool,
    pub events: Events,
}

/// Both arms' moves for one cycle, with what stage 7 computed at the joints they move to: their
/// forward kinematics and pair distances (the kinematic mode moves there exactly and reuses them).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Resolution {
    pub proposals: [Proposal; 2],
    /// [right, left] at the proposals' joints.
    pub fk: [ArmFk; 2],
    pub distances: PairDistances,
}

/// The safety layer over one cycle: the robot, the env config and both arms as they are before
/// the cycle.
pub(crate) struct SafetyLayer<'a> {
    pub robot: &'a DualArmRobot,
    pub config: &'a EnvConfig,
    /// Table 4's pair limits (m), in the collision-index order.
    pub limits_m: &'a [f64; 15],
    /// [right, left], before the cycle.
    pub arms: &'a [ArmState; 2],
}

impl SafetyLayer<'_> {
    /// Both arms' moves for this cycle: each command through stages 1–6 on its own, then
    /// self-collision on the two results together.
    pub fn resolve(&self, commands: &[Command; 2]) -> Resolution {
        let mut proposals = ArmSide::BOTH.map(|side| match &commands[index(side)] {
            Command::Stay => self.hold(side, Events::default()),
            Command::Tool(action) => self.tool_proposal(side, action),
            Command::Joints(joints) => self.check_joints(side, *joints),
        });
        let (fk, distances) = self.resolve_self_collisions(&mut proposals);
        Resolution {
            proposals,
            fk,
            distances,
        }
    }

    fn arm(&self, side: ArmSide) -> &ArmModel {
        self.robot.arm(side)
    }

    fn current(&self, side: ArmSide) -> &ArmState {
        &self.arms[index(side)]
    }

    /// The arm stays at its current joints with `events`.
    fn hold(&self, side: ArmSide, events: Events) -> Proposal {
        Proposal {
            joints: self.current(side).joints,
            moves: false,
            events,
        }
    }

    /// Stages 1–6 for an agent's action.
    fn tool_proposal(&self, side: ArmSide, action: &[f64; 8]) -> Proposal {
        let (desired, arm_angle_rad) = self.commanded_tool_pose(side, action);
        // The pose's arm-angle-independent IK, once for the commanded angle and the search.
        let Ok(pose) = self.arm(side).ik_pose(&desired) else {
            return self.hold(side, Events::REACH);
        };
        let Some(mut solution) = self.ik_at_commanded_arm_angle(side, &pose, arm_angle_rad) else {
            return self.hold(side, Events::REACH);
        };
        if self.config.arm_angle == ArmAngleResolution::Search {
            solution = self.search_arm_angle(side, &pose, arm_angle_rad, solution);
        }
        self.check_joints(side, solution)
    }

    /// Stage 1: the action, clipped to [−1, 1], as the desired tool pose (position + Δp ·
    /// `action_pos_scale_m`; the quaternion + Δq · `action_quat_scale`, normalised) and arm angle
    /// (φ + Δφ · π · `action_arm_angle_scale`, wrapped).
    fn commanded_tool_pose(&self, side: ArmSide, action: &[f64; 8]) -> (Isometry3<f64>, f64) {
        let state = self.current(side);
        let c = self.config;
        let a = action.map(|v| v.clamp(-1.0, 1.0));
        let position = state.fk.tool.translation.vector
            + Vector3::new(a[0], a[1], a[2]) * c.action_pos_scale_m;
        let q = &state.quat;
        let raw = Quaternion::new(
            q[0] + a[3] * c.action_quat_scale,
            q[1] + a[4] * c.action_quat_scale,
            q[2] + a[5] * c.action_quat_scale,
            q[3] + a[6] * c.action_quat_scale,
        );
        let rotation = UnitQuaternion::from_quaternion(raw);
        let arm_angle = wrap_angle(
            state.arm_angle_rad + a[7] * std::f64::consts::PI * c.action_arm_angle_scale,
        );
        let desired = Isometry3::from_parts(Translation3::from(position), rotation);
        (desired, arm_angle)
    }

    /// Stage 2: the IK solution at the commanded arm angle nearest the current joints; `None`
    /// where the pose has none (a *reach* event).
    fn ik_at_commanded_arm_angle(
        &self,
        side: ArmSide,
        pose: &PoseIk,
        arm_angle_rad: f64,
    ) -> Option<[f64; 7]> {
        pose.solve(arm_angle_rad, &self.current(side).joints).ok()
    }

    /// Stage 3, `arm_angle = "search"`: where `solution` leaves the joint limits or the
    /// joint-step limit, the IK solution at the arm angle nearest `arm_angle_rad` (within
    /// ±[`ARM_ANGLE_SEARCH_RAD`], + before −) that respects both; else the nearest one inside the
    /// limits (to be shortened) if `solution` is not; else `solution`. The tool pose is the
    /// commanded one in every case, so a changed arm angle is no event.
    fn search_arm_angle(
        &self,
        side: ArmSide,
        pose: &PoseIk,
        arm_angle_rad: f64,
        solution: [f64; 7],
    ) -> [f64; 7] {
        let arm = self.arm(side);
        let current = &self.current(side).joints;
        let fits = |s: &[f64; 7]| arm.within_limits(s) && self.joint_step_ratio(current, s) <= 1.0;
        if fits(&solution) {
            return solution;
        }
        // Joint 4 (the elbow) depends only on the shoulder–wrist distance, the same at every arm
        // angle: past its limits no arm angle helps, and the search would cost 628 IK solves.
        const ELBOW: usize = 3;
        let limits = arm.limits();
        if !limits.continuous[ELBOW]
            && !(limits.lower_rad[ELBOW]..=limits.upper_rad[ELBOW]).contains(&solution[ELBOW])
        {
            return solution;
        }
        let steps = (ARM_ANGLE_SEARCH_RAD / ARM_ANGLE_SEARCH_STEP_RAD).round() as i32;
        let too_far = self.elbow_out_of_step(side, pose);
        let mut within_limits = None;
        for k in (1..=steps).flat_map(|k| [k, -k]) {
            let phi = wrap_angle(arm_angle_rad + f64::from(k) * ARM_ANGLE_SEARCH_STEP_RAD);
            // Once the nearest solution inside the limits is known, only a fit matters, and an
            // arm angle whose elbow point lies out of one step's reach cannot fit.
            if within_limits.is_some() && too_far(phi) {
                continue;
            }
            let Ok(s) = pose.solve(phi, current) else {
                continue;
            };
            if fits(&s) {
                return s;
            }
            if within_limits.is_none() && arm.within_limits(&s) {
                within_limits = Some(s);
            }
        }
        match within_limits {
            Some(s) if !arm.within_limits(&solution) => s,
            _ => solution,
        }
    }

    /// Whether the solution at an arm angle certainly exceeds the joint-step limit, from its
    /// elbow point alone: within the limit, joints 1–3 move the elbow point by at most
    /// [`ArmModel::elbow_travel_bound_m`] (a solve costs ~50 times this test, and a search that
    /// finds no fit solves at all 628 arm angles). The slack covers rounding and the loader's
    /// 1e-9 m tolerance on the shoulder axes meeting.
    fn elbow_out_of_step<'p>(&self, side: ArmSide, pose: &'p PoseIk) -> impl Fn(f64) -> bool + 'p {
        let arm = self.arm(side);
        let c = self.config;
        let steps: [f64; 3] =
            std::array::from_fn(|k| c.max_joint_step_rad() / c.joint_speed_weights[k]);
        let reach = arm.elbow_travel_bound_m(steps) * (1.0 + 1e-9) + 1e-7;
        let now = &self.current(side).fk;
        let elbow_now = now.elbow - now.shoulder;
        move |phi| (pose.elbow_offset(phi) - elbow_now).norm() > reach
    }

    /// Stages 4–6 on one arm's proposed joints: the reach limit, the joint limits, the joint
    /// step. Shared by tool actions (after the IK) and direct joint targets.
    fn check_joints(&self, side: ArmSide, solution: [f64; 7]) -> Proposal {
        if self.beyond_reach_limit(side, &solution) {
            return self.hold(side, Events::REACH);
        }
        let mut joints = solution;
        let mut events = Events::default();
        if !self.arm(side).within_limits(&joints) {
            events.joint_limit = true;
            if !self.apply_joint_limits(side, &mut joints) {
                return self.hold(side, events);
            }
        }
        events.singularity = self.shorten_to_joint_step(&self.current(side).joints, &mut joints);
        Proposal {
            joints,
            moves: true,
            events,
        }
    }

    /// Stage 4: whether the wrist at `joints` is farther from the shoulder than the reach limit
    /// (R_lim > 1); there the arm holds with a *reach* event.
    fn beyond_reach_limit(&self, side: ArmSide, joints: &[f64; 7]) -> bool {
        let arm = self.arm(side);
        let solved = arm.fk(joints);
        (solved.wrist - solved.shoulder).norm() > arm.reach_limit_m()
    }

    /// Stage 5, for joints outside their limits (a *joint limit* event): `env.joint_limit =
    /// "clamp"` sets each such joint to its limit and returns true (the arm moves); `"hold"`
    /// returns false (the arm holds).
    fn apply_joint_limits(&self, side: ArmSide, joints: &mut [f64; 7]) -> bool {
        match self.config.joint_limit {
            JointLimitResponse::Hold => false,
            JointLimitResponse::Clamp => {
                clamp_to_limits(self.arm(side), joints);
                true
            }
        }
    }

    /// The largest weighted joint step from `current` to `joints` over the per-cycle limit
    /// (above 1: the singularity clamp shortens it).
    fn joint_step_ratio(&self, current: &[f64; 7], joints: &[f64; 7]) -> f64 {
        let c = self.config;
        (0..7)
            .map(|k| c.joint_speed_weights[k] * (joints[k] - current[k]).abs())
            .fold(0.0, f64::max)
            / c.max_joint_step_rad()
    }

    /// Stage 6, the singularity clamp: where the largest weighted joint step exceeds the limit,
    /// the whole step from `current` is shortened, keeping its direction in joint space (as the
    /// authors' controller does). Returns whether it was shortened (a *singularity* event).
    fn shorten_to_joint_step(&self, current: &[f64; 7], joints: &mut [f64; 7]) -> bool {
        let ratio = self.joint_step_ratio(current, joints);
        if ratio > 1.0 {
            for (j, cur) in joints.iter_mut().zip(current) {
                *j = cur + (*j - cur) / ratio;
            }
        }
        ratio > 1.0
    }

    /// Stage 7, self-collision on the proposed configurations of both arms: every moving arm in
    /// a pair below its limit gets a *self-collision* event and slides
    /// (`env.self_collision = "slide"`, [`Self::slide`]) or holds. Holding one arm can expose a
    /// collision of the other with the held pose, so this repeats until no moving arm is in a
    /// colliding pair (each arm slides at most once and is held at most once: at most five passes).
    /// Returns the last pass's forward kinematics and distances, those of the final proposals.
    fn resolve_self_collisions(
        &self,
        proposals: &mut [Proposal; 2],
    ) -> ([ArmFk; 2], PairDistances) {
        let mut slid = [false; 2];
        loop {
            let fk_r = self.robot.right.fk(&proposals[0].joints);
            let fk_l = self.robot.left.fk(&proposals[1].joints);
            let d = self.distances(&fk_r, &fk_l);
            let hits = CollisionHits::from_distances(&d, self.limits_m, self.limits_m);
            let mut changed = false;
            for (i, hit) in [hits.right, hits.left].into_iter().enumerate() {
                if !(hit && proposals[i].moves) {
                    continue;
                }
                changed = true;
                let side = ArmSide::BOTH[i];
                let mut events = proposals[i].events;
                events.self_collision = true;
                let slide = (self.config.self_collision == SelfCollisionResponse::Slide
                    && !slid[i])
                    .then(|| self.slide(side, &proposals[i].joints))
                    .flatten();
                slid[i] = true;
                proposals[i] = match slide {
                    Some(joints) => Proposal {
                        joints,
                        moves: true,
                        events,
                    },
                    None => self.hold(side, events),
                };
            }
            if !changed {
                return ([fk_r, fk_l], d);
            }
        }
    }

    /// `env.self_collision = "slide"`: the proposed joint step of one arm minus its components
    /// that close a pair below its limit, linearised at the current joints against the other
    /// arm's current (collision-free) pose: for each pair that the step breaks, the step is
    /// projected onto d(θ) + ∇d·Δθ ≥ min(d(θ), limit + 2 mm), so it never pushes the arm away
    /// from a pose it holds. The result goes through the joint limits and the joint-step clamp
    /// again; `None` (hold) where the projected step still collides or is no move at all. Both
    /// arms slide against the other's pose before the cycle; [`Self::resolve_self_collisions`]
    /// holds an arm whose slid pose still meets the other's new one.
    fn slide(&self, side: ArmSide, proposed: &[f64; 7]) -> Option<[f64; 7]> {
        const MARGIN_M: f64 = 0.002;
        const H_RAD: f64 = 1e-6;
        let i = index(side);
        let arm = self.arm(side);
        let other_fk = self.arms[1 - i].fk;
        let pair_distances = |q: &[f64; 7]| {
            let fk = arm.fk(q);
            match side {
                ArmSide::Right => self.distances(&fk, &other_fk).for_right(),
                ArmSide::Left => self.distances(&other_fk, &fk).for_left(),
            }
        };
        let current = self.arms[i].joints;
        let d0 = pair_distances(&current);
        let d_proposed = pair_distances(proposed);
        let mut gradients = [[0.0; 7]; 15];
        for k in 0..7 {
            let mut q = current;
            q[k] += H_RAD;
            let d = pair_distances(&q);
            for (g, (dk, d0k)) in gradients.iter_mut().zip(d.iter().zip(&d0)) {
                g[k] = (dk - d0k) / H_RAD;
            }
        }
        let mut step: [f64; 7] = std::array::from_fn(|k| proposed[k] - current[k]);
        // A few sweeps over the broken pairs: projecting on one constraint can break another.
        for _ in 0..3 {
            for p in (0..15).filter(|&p| d_proposed[p] < self.limits_m[p]) {
                let g = &gradients[p];
                let gg: f64 = g.iter().map(|v| v * v).sum();
                let predicted = d0[p] + g.iter().zip(&step).map(|(a, b)| a * b).sum::<f64>();
                let shortfall = (self.limits_m[p] + MARGIN_M).min(d0[p]) - predicted;
                if shortfall > 0.0 && gg > 1e-12 {
                    for (s, gk) in step.iter_mut().zip(g) {
                        *s += shortfall / gg * gk;
                    }
                }
            }
        }
        let mut joints: [f64; 7] = std::array::from_fn(|k| current[k] + step[k]);
        clamp_to_limits(arm, &mut joints);
        self.shorten_to_joint_step(&current, &mut joints);
        let clear = pair_distances(&joints)
            .iter()
            .zip(self.limits_m)
            .all(|(d, lim)| d >= lim);
        let moves = joints.iter().zip(&current).any(|(a, b)| a != b);
        (clear && moves).then_some(joints)
    }

    /// The 15 pair distances (m) of both arms at the given poses, against each other and the body.
    fn distances(&self, right: &ArmFk, left: &ArmFk) -> PairDistances {
        pair_distances(self.robot, right, left)
    }
}

/// The 15 pair distances (m) of both arms at the given poses, against each other and the body.
pub(crate) fn pair_distances(robot: &DualArmRobot, right: &ArmFk, left: &ArmFk) -> PairDistances {
    PairDistances::compute(&robot.body, &arm_capsules(right), &arm_capsules(left))
}

/// Sets each joint outside its limits to the limit (continuous joints have none).
fn clamp_to_limits(arm: &ArmModel, joints: &mut [f64; 7]) {
    let l = arm.limits();
    for k in (0..7).filter(|&k| !l.continuous[k]) {
        joints[k] = joints[k].clamp(l.lower_rad[k], l.upper_rad[k]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use std::f64::consts::PI;
    use std::path::Path;

    /// The arm-angle search as first written: the IK solved at every arm angle, none skipped.
    fn search_solving_every_arm_angle(
        layer: &SafetyLayer,
        side: ArmSide,
        pose: &PoseIk,
        arm_angle_rad: f64,
        solution: [f64; 7],
    ) -> [f64; 7] {
        let arm = layer.arm(side);
        let current = &layer.current(side).joints;
        let fits = |s: &[f64; 7]| arm.within_limits(s) && layer.joint_step_ratio(current, s) <= 1.0;
        if fits(&solution) {
            return solution;
        }
        let limits = arm.limits();
        if !limits.continuous[3]
            && !(limits.lower_rad[3]..=limits.upper_rad[3]).contains(&solution[3])
        {
            return solution;
        }
        let steps = (ARM_ANGLE_SEARCH_RAD / ARM_ANGLE_SEARCH_STEP_RAD).round() as i32;
        let mut within_limits = None;
        for k in (1..=steps).flat_map(|k| [k, -k]) {
            let phi = wrap_angle(arm_angle_rad + f64::from(k) * ARM_ANGLE_SEARCH_STEP_RAD);
            let Ok(s) = pose.solve(phi, current) else {
                continue;
            };
            if fits(&s) {
                return s;
            }
            if within_limits.is_none() && arm.within_limits(&s) {
                within_limits = Some(s);
            }
        }
        match within_limits {
            Some(s) if !arm.within_limits(&solution) => s,
            _ => solution,
        }
    }

    /// With the elbow test the search returns what solving every arm angle returns, on random
    /// arms and commanded tool poses up to a few joint steps away (many with no arm angle that
    /// fits: there the test skips most of the turn), with default.toml's joint-step weights.
    #[test]
    fn the_elbow_test_skips_only_arm_angles_that_cannot_fit() {
        let robot = DualArmRobot::load(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/dual_arm.toml"),
        )
        .expect("shipped robot loads");
        let config = EnvConfig {
            max_joint_speed_rad_s: 41.25,
            joint_speed_weights: [1.0, 3.0, 1.0, 3.0, 1.0, 3.0, 1.0],
            ..EnvConfig::default()
        };
        let limits_m = config.collision_limits.as_array();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
        let (mut searched, mut no_fit) = (0, 0);
        for trial in 0..3_000 {
            let side = ArmSide::BOTH[trial % 2];
            let arm = robot.arm(side);
            let l = arm.limits();
            let joints: [f64; 7] =
                std::array::from_fn(|k| rng.random_range(l.lower_rad[k]..l.upper_rad[k]));
            let state = ArmState::new(arm, &joints, arm.fk(&joints).tool, &joints);
            let arms = [state, state];
            let layer = SafetyLayer {
                robot: &robot,
                config: &config,
                limits_m: &limits_m,
                arms: &arms,
            };
            let spread = [0.05, 0.2, 0.6][trial % 3];
            let moved: [f64; 7] =
                std::array::from_fn(|k| joints[k] + rng.random_range(-spread..spread));
            let Ok(pose) = arm.ik_pose(&arm.fk(&moved).tool) else {
                continue;
            };
            let phi = rng.random_range(-PI..PI);
            let Ok(solution) = pose.solve(phi, &joints) else {
                continue;
            };
            let expected = search_solving_every_arm_angle(&layer, side, &pose, phi, solution);
            assert_eq!(
                layer.search_arm_angle(side, &pose, phi, solution),
                expected,
                "{side:?} {joints:?} {moved:?} φ {phi}"
            );
            let fits =
                arm.within_limits(&expected) && layer.joint_step_ratio(&joints, &expected) <= 1.0;
            searched += usize::from(expected != solution || !fits);
            no_fit += usize::from(!fits);
        }
        assert!(
            searched > 2_000 && no_fit > 1_000,
            "{searched} searched, {no_fit} without a fit"
        );
    }
}
