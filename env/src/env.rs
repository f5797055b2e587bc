//! `DualArmEnv`: one dual-arm robot, both agents acting in the same 8 ms cycle, with the safety
//! layer of SPEC §5 between the actions and the joints.
//!
//! Per cycle and arm: action → desired tool pose and arm angle → IK → checks in order *reach*
//! (no IK solution, or R_lim > 1: hold), *joint limit* (solution outside the limits: hold, or
//! clamp the joints to their limits), *singularity* (a weighted joint step above the limit: the
//! whole step is shortened), then *self-collision*
//! on the clamped configurations of both arms (every arm with a moving link in a colliding pair
//! holds). A cycle with any event earns the event penalty instead of R_d. Events never end a round.
//! Planners that command joints go through [`DualArmEnv::step_joints`]: the same layer without
//! the IK.

use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::collision::{CollisionHits, PairDistances, collision_indices};
use crate::config::{
    ARM_ANGLE_SEARCH_RAD, ARM_ANGLE_SEARCH_STEP_RAD, ArmAngleResolution, EnvConfig,
    JointLimitResponse, Scenario, SelfCollisionResponse, SimMode,
};
use crate::curriculum::Curriculum;
use crate::hindsight::{HindsightGoal, ToolPose};
use crate::kinematics::ArmFk;
use crate::kinematics::PoseGeometry;
use crate::observation::{FULL_OBS_DIM, ObsInput, ObservationSpec};
use crate::reward::{DenseReward, dense_reward, quat_distance};
use crate::robot::{ArmModel, ArmSide, DualArmRobot};
use crate::task::{Task, TaskError, TaskSampler, arm_capsules};
use crate::world::{DynamicWorld, WorldError};

/// In `dynamic` mode, the largest |IK target − measured joint| one cycle may leave (rad), with
/// the default `DynamicsConfig`. Measured over 1000 cycles of uniformly random actions
/// (`tests/dynamic.rs`): max 0.0265 rad, mean 0.0075 rad. Random actions make the targets jump
/// by up to one singularity-clamp step (π·0.008 ≈ 0.025 rad) in any direction every cycle, which
/// asks for more acceleration than the 200 N·m motors give, so the worst error is about one such
/// step; this bound leaves a 1.5× margin over the measurement.
pub const DYNAMIC_TRACKING_BOUND_RAD: f64 = 0.04;

/// An observation vector; the first `ObservationSpec::dim()` entries are used.
pub type Observation = [f32; FULL_OBS_DIM];

/// One cycle's safety-layer interventions for one arm, by kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Events {
    /// A pair of capsules came closer than its Table 4 limit: the arm held.
    pub self_collision: bool,
    /// The IK solution left a joint's limits: the arm held.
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
}

/// What one arm got from one cycle.
#[derive(Clone, Copy, Debug)]
pub struct ArmStep {
    /// The observation after the cycle (the transition's s').
    pub observation: Observation,
    /// Reward of the cycle.
    pub reward: f32,
    /// Dense reward terms (reported even on event cycles).
    pub dense: DenseReward,
    /// Events of the cycle.
    pub events: Events,
    /// The arm reached its target within the current tolerances this cycle.
    pub terminated: bool,
    /// The round hit `max_steps` before the arm reached its target.
    pub truncated: bool,
    /// The arm acted this cycle; false while it waits, reached, for the other arm (no transition).
    pub active: bool,
    /// The arm acted but did not move: the safety layer held it (every step it tried was
    /// rejected), so its joint target is where it was.
    pub held: bool,
    /// Tool position error after the cycle (m).
    pub pos_error_m: f64,
    /// Tool orientation error after the cycle (quaternion distance).
    pub quat_error: f64,
    /// The 15 collision indices after the cycle.
    pub collision_indices: [f64; 15],
    /// The tool pose after the cycle, as observed (hindsight relabelling).
    pub tool: ToolPose,
    /// The arm's joints after the cycle (rad).
    pub joints_rad: [f64; 7],
}

/// What one cycle gave both arms.
#[derive(Clone, Copy, Debug)]
pub struct StepResult {
    /// Right arm.
    pub right: ArmStep,
    /// Left arm.
    pub left: ArmStep,
    /// The round is over (both reached, or truncated); call `reset` before the next step.
    pub round_ended: bool,
    /// The round ended with both arms at their targets.
    pub round_succeeded: bool,
    /// Cycles of the round so far, this one included.
    pub cycle_in_round: usize,
}

impl StepResult {
    /// The step of one arm.
    pub fn arm(&self, side: ArmSide) -> &ArmStep {
        match side {
            ArmSide::Right => &self.right,
            ArmSide::Left => &self.left,
        }
    }
}

/// Errors of the environment.
#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    /// The task sampler failed.
    #[error(transparent)]
    Task(#[from] TaskError),
    /// The rapier world could not be built or stepped.
    #[error(transparent)]
    World(#[from] WorldError),
    /// An action contained NaN or infinity.
    #[error("{side:?} arm action {action:?} is not finite")]
    NonFiniteAction {
        /// Which arm.
        side: ArmSide,
        /// The action as given.
        action: [f32; 8],
    },
    /// An action of one environment of a [`crate::vec_env::VecEnv`] step contained NaN or
    /// infinity (found before any environment stepped).
    #[error("environment {env}: {side:?} arm action {action:?} is not finite")]
    NonFiniteActionInEnv {
        /// Which environment.
        env: usize,
        /// Which arm.
        side: ArmSide,
        /// The action as given.
        action: [f32; 8],
    },
    /// A joint target contained NaN or infinity.
    #[error("{side:?} arm joint target {joints:?} is not finite")]
    NonFiniteJoints {
        /// Which arm.
        side: ArmSide,
        /// The joint targets as given (rad).
        joints: [f64; 7],
    },
    /// A target pose (or its θ_tar) contained NaN or infinity.
    #[error("{side:?} arm target is not finite")]
    NonFiniteTarget {
        /// Which arm.
        side: ArmSide,
    },
    /// The environment was stepped after its round ended without a reset.
    #[error("step after the round ended: call reset first")]
    RoundOver,
}

/// The state of one arm in a round.
#[derive(Clone, Copy, Debug)]
struct ArmState {
    joints: [f64; 7],
    fk: ArmFk,
    /// Tool quaternion [w, x, y, z] with its sign kept continuous from cycle to cycle.
    quat: [f64; 4],
    arm_angle_rad: f64,
    target_tool: Isometry3<f64>,
    target_quat: [f64; 4],
    /// IK joints at the target with φ = 0 (θ_tar).
    target_joints_phi0: [f64; 7],
    /// The task's target joints (θ_tar where none were drawn: deployment, old snapshots).
    target_joints: [f64; 7],
    reached: bool,
}

fn quat_array(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// `q` with its sign chosen to be continuous with `prev` (w ≥ 0 when there is no previous).
fn continuous_sign(q: [f64; 4], prev: Option<&[f64; 4]>) -> [f64; 4] {
    let d = match prev {
        Some(p) => q[0] * p[0] + q[1] * p[1] + q[2] * p[2] + q[3] * p[3],
        None => q[0],
    };
    if d < 0.0 { q.map(|c| -c) } else { q }
}

fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let w = (a + std::f64::consts::PI).rem_euclid(two_pi) - std::f64::consts::PI;
    if w <= -std::f64::consts::PI {
        w + two_pi
    } else {
        w
    }
}

impl ArmState {
    fn new(
        arm: &ArmModel,
        start: &[f64; 7],
        target_tool: Isometry3<f64>,
        target_joints: &[f64; 7],
    ) -> Self {
        let fk = arm.fk(start);
        let target_quat = continuous_sign(quat_array(&target_tool.rotation), None);
        // θ_tar: the φ = 0 solution nearest the drawn target joints.
        let target_joints_phi0 = target_joints_phi0(arm, &target_tool, target_joints);
        Self {
            joints: *start,
            fk,
            quat: continuous_sign(quat_array(&fk.tool.rotation), None),
            arm_angle_rad: arm.arm_angle(start),
            target_tool,
            target_quat,
            target_joints_phi0,
            target_joints: *target_joints,
            reached: false,
        }
    }

    fn set_joints(&mut self, arm: &ArmModel, joints: &[f64; 7]) {
        self.joints = *joints;
        self.fk = arm.fk(joints);
        self.quat = continuous_sign(quat_array(&self.fk.tool.rotation), Some(&self.quat));
        self.arm_angle_rad = arm.arm_angle(joints);
    }

    fn pos_error_m(&self) -> f64 {
        (self.target_tool.translation.vector - self.fk.tool.translation.vector).norm()
    }

    fn quat_error(&self) -> f64 {
        quat_distance(&self.quat, &self.target_quat)
    }

    /// Within the curriculum's tolerances of the target ("reached").
    fn within_tolerances(&self, curriculum: &Curriculum) -> bool {
        self.pos_error_m() < curriculum.pos_tolerance_m
            && self.quat_error() < curriculum.quat_tolerance
    }
}

/// θ_tar of Table 3: the IK joints at `target_tool` with arm angle φ = 0, the solution nearest
/// `near_rad`; where φ = 0 has no solution, `near_rad` stands in (documented in the observation
/// spec). Training passes the drawn target joints as `near_rad`; allocates nothing.
pub fn target_joints_phi0(
    arm: &ArmModel,
    target_tool: &Isometry3<f64>,
    near_rad: &[f64; 7],
) -> [f64; 7] {
    arm.ik(target_tool, 0.0, near_rad).unwrap_or(*near_rad)
}

/// One arm as measured on a robot, with its target: the input of
/// [`DualArmEnv::set_measured_state`] (deployment, where no task is drawn).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeasuredArm {
    /// Measured joints (rad).
    pub joints_rad: [f64; 7],
    /// Target tool pose (world frame).
    pub target_tool: Isometry3<f64>,
    /// θ_tar (rad), e.g. from [`target_joints_phi0`].
    pub target_joints_phi0: [f64; 7],
}

/// One arm's part of an [`EnvSnapshot`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmSnapshot {
    /// Joints (rad).
    pub joints: [f64; 7],
    /// Tool quaternion [w, x, y, z] with its continuous sign.
    pub quat: [f64; 4],
    /// Target tool position (m).
    pub target_position: [f64; 3],
    /// Target tool quaternion [w, x, y, z].
    pub target_quat: [f64; 4],
    /// θ_tar (rad).
    pub target_joints_phi0: [f64; 7],
    /// The task's target joints (rad); absent in snapshots written before it existed.
    #[serde(default)]
    pub target_joints: Option<[f64; 7]>,
    /// Reached in this round.
    pub reached: bool,
}

/// Everything needed to continue a `kinematic` environment exactly where it was (checkpoints).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnvSnapshot {
    /// Right, left.
    pub arms: [ArmSnapshot; 2],
    /// Cycles since the round started.
    pub cycle_in_round: usize,
    /// The round has ended and waits for a reset.
    pub round_over: bool,
    /// The task sampler's RNG.
    pub rng: ChaCha8Rng,
}

/// A proposed move of one arm after the reach, joint-limit and singularity checks.
#[derive(Clone, Copy, Debug)]
struct Proposal {
    joints: [f64; 7],
    moves: bool,
    events: Events,
}

/// Sets each joint outside its limits to the limit (continuous joints have none).
fn clamp_to_limits(arm: &ArmModel, joints: &mut [f64; 7]) {
    let l = arm.limits();
    for k in (0..7).filter(|&k| !l.continuous[k]) {
        joints[k] = joints[k].clamp(l.lower_rad[k], l.upper_rad[k]);
    }
}

/// One dual-arm environment.
pub struct DualArmEnv {
    robot: Arc<DualArmRobot>,
    config: EnvConfig,
    spec: ObservationSpec,
    /// Each arm's [`PoseGeometry`] ([right, left]).
    geometry: [PoseGeometry; 2],
    sampler: TaskSampler,
    limits_m: [f64; 15],
    rng: ChaCha8Rng,
    arms: [ArmState; 2],
    observations: [Observation; 2],
    cycle_in_round: usize,
    round_over: bool,
    /// Per arm: the last cycle's safety layer held it (not part of checkpoints: only planners
    /// wrapped for evaluation read it, between two cycles of one task).
    held: [bool; 2],
    world: Option<DynamicWorld>,
    tracking_error_rad: f64,
}

fn index(side: ArmSide) -> usize {
    match side {
        ArmSide::Right => 0,
        ArmSide::Left => 1,
    }
}

impl DualArmEnv {
    /// An environment with its own RNG seed; the first round is sampled at S = `range`.
    pub fn new(
        robot: Arc<DualArmRobot>,
        config: &EnvConfig,
        seed: u64,
        range: f64,
    ) -> Result<Self, EnvError> {
        let limits_m = config.collision_limits.as_array();
        let sampler = TaskSampler::new(config, config.scenario);
        let world = match config.mode {
            SimMode::Kinematic => None,
            SimMode::Dynamic => Some(DynamicWorld::new(&robot, &config.dynamics, config.cycle_s)?),
        };
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let task = sampler.sample(&robot, range, &mut rng)?;
        let arms = [
            ArmState::new(
                &robot.right,
                &task.right.start_joints,
                task.right.target_tool,
                &task.right.target_joints,
            ),
            ArmState::new(
                &robot.left,
                &task.left.start_joints,
                task.left.target_tool,
                &task.left.target_joints,
            ),
        ];
        let mut env = Self {
            spec: ObservationSpec::new(config.observation),
            geometry: [
                PoseGeometry::of(&robot.right),
                PoseGeometry::of(&robot.left),
            ],
            robot,
            config: config.clone(),
            sampler,
            limits_m,
            rng,
            arms,
            observations: [[0.0; FULL_OBS_DIM]; 2],
            cycle_in_round: 0,
            round_over: false,
            held: [false; 2],
            world,
            tracking_error_rad: 0.0,
        };
        env.start_round(task);
        Ok(env)
    }

    /// The robot.
    pub fn robot(&self) -> &Arc<DualArmRobot> {
        &self.robot
    }

    /// The observation layout.
    pub fn spec(&self) -> &ObservationSpec {
        &self.spec
    }

    /// The configuration.
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// The current observation of one arm (`spec().dim()` values).
    pub fn observation(&self, side: ArmSide) -> &[f32] {
        &self.observations[index(side)][..self.spec.dim()]
    }

    /// Current joints of one arm (rad).
    pub fn joints(&self, side: ArmSide) -> &[f64; 7] {
        &self.arms[index(side)].joints
    }

    /// Current forward kinematics of one arm.
    pub fn arm_fk(&self, side: ArmSide) -> &ArmFk {
        &self.arms[index(side)].fk
    }

    /// The tool quaternion [w, x, y, z] of one arm with the sign the action is added to (kept
    /// continuous from cycle to cycle).
    pub fn tool_quat(&self, side: ArmSide) -> [f64; 4] {
        self.arms[index(side)].quat
    }

    /// The target tool pose of one arm in this round.
    pub fn target_tool(&self, side: ArmSide) -> Isometry3<f64> {
        self.arms[index(side)].target_tool
    }

    /// The round's target joints of one arm (rad): drawn with the task in training and
    /// evaluation, the given `target_joints_rad` after [`Self::set_measured_state`].
    pub fn target_joints(&self, side: ArmSide) -> &[f64; 7] {
        &self.arms[index(side)].target_joints
    }

    /// θ_tar of one arm (rad): the IK joints at the target with φ = 0, as observed.
    pub fn target_joints_phi0(&self, side: ArmSide) -> &[f64; 7] {
        &self.arms[index(side)].target_joints_phi0
    }

    /// The tool pose of one arm as observed (position, quaternion with the observation's sign).
    pub fn tool_pose(&self, side: ArmSide) -> ToolPose {
        let s = &self.arms[index(side)];
        let p = s.fk.tool.translation.vector;
        ToolPose {
            position_m: [p.x, p.y, p.z],
            quat: s.quat,
        }
    }

    /// The round's own target of one arm as a hindsight goal: relabelling a transition with it
    /// gives the transition back.
    pub fn goal(&self, side: ArmSide) -> HindsightGoal {
        let s = &self.arms[index(side)];
        let p = s.target_tool.translation.vector;
        HindsightGoal {
            pose: ToolPose {
                position_m: [p.x, p.y, p.z],
                quat: s.target_quat,
            },
            target_joints_phi0: s.target_joints_phi0,
        }
    }

    /// Current arm angle φ of one arm (rad), as the next action adds to it.
    pub fn arm_angle_rad(&self, side: ArmSide) -> f64 {
        self.arms[index(side)].arm_angle_rad
    }

    /// Tool position error of one arm (m).
    pub fn pos_error_m(&self, side: ArmSide) -> f64 {
        self.arms[index(side)].pos_error_m()
    }

    /// Tool orientation error of one arm (quaternion distance).
    pub fn quat_error(&self, side: ArmSide) -> f64 {
        self.arms[index(side)].quat_error()
    }

    /// Whether the safety layer held the arm in the last cycle (`ArmStep::held`; false before the
    /// first cycle of a round).
    pub fn held(&self, side: ArmSide) -> bool {
        self.held[index(side)]
    }

    /// Whether the round has ended (both reached, or truncated).
    pub fn round_over(&self) -> bool {
        self.round_over
    }

    /// Whether an arm has reached its target in this round.
    pub fn reached(&self, side: ArmSide) -> bool {
        self.arms[index(side)].reached
    }

    /// In `dynamic` mode, the largest |IK target − measured joint| after the last cycle (rad);
    /// 0 in `kinematic` mode.
    pub fn tracking_error_rad(&self) -> f64 {
        self.tracking_error_rad
    }

    /// Cycles since the round started.
    pub fn cycle_in_round(&self) -> usize {
        self.cycle_in_round
    }

    /// The RNG state, for checkpoints.
    pub fn rng(&self) -> &ChaCha8Rng {
        &self.rng
    }

    /// Restores the RNG state from a checkpoint.
    pub fn set_rng(&mut self, rng: ChaCha8Rng) {
        self.rng = rng;
    }

    /// Starts a new round with a task sampled at S = `range`.
    pub fn reset(&mut self, range: f64) -> Result<(), EnvError> {
        let task = self.sampler.sample(&self.robot, range, &mut self.rng)?;
        self.start_round(task);
        Ok(())
    }

    /// Starts a new round with the given task (evaluation).
    pub fn start_round(&mut self, task: Task) {
        self.arms = [
            ArmState::new(
                &self.robot.right,
                &task.right.start_joints,
                task.right.target_tool,
                &task.right.target_joints,
            ),
            ArmState::new(
                &self.robot.left,
                &task.left.start_joints,
                task.left.target_tool,
                &task.left.target_joints,
            ),
        ];
        if let Some(world) = &mut self.world {
            world.set_joints(&task.right.start_joints, &task.left.start_joints);
        }
        self.cycle_in_round = 0;
        self.round_over = false;
        self.held = [false; 2];
        self.refresh_observations();
    }

    fn arm_model(&self, side: ArmSide) -> &ArmModel {
        self.robot.arm(side)
    }

    /// One clipped tool action → desired pose → IK → [`Self::check_joints`].
    fn propose_tool(&self, side: ArmSide, action: &[f64; 8]) -> Proposal {
        let arm = self.arm_model(side);
        let state = &self.arms[index(side)];
        let c = &self.config;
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

        let Ok(mut solution) = arm.ik(&desired, arm_angle, &state.joints) else {
            return Proposal {
                joints: state.joints,
                moves: false,
                events: Events {
                    reach: true,
                    ..Events::default()
                },
            };
        };
        if c.arm_angle == ArmAngleResolution::Search {
            solution = self.resolve_with_arm_angle(side, &desired, arm_angle, solution);
        }
        self.check_joints(side, solution)
    }

    /// `arm_angle = "search"`: where `solution` leaves the joint limits or the joint-step
    /// limit, the IK solution at the arm angle nearest `arm_angle_rad` (within
    /// ±[`ARM_ANGLE_SEARCH_RAD`], + before −) that respects both; else the nearest one inside the
    /// limits (to be shortened) if `solution` is not; else `solution`.
    fn resolve_with_arm_angle(
        &self,
        side: ArmSide,
        tool: &Isometry3<f64>,
        arm_angle_rad: f64,
        solution: [f64; 7],
    ) -> [f64; 7] {
        let arm = self.arm_model(side);
        let current = &self.arms[index(side)].joints;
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
        let mut within_limits = None;
        for k in (1..=steps).flat_map(|k| [k, -k]) {
            let phi = wrap_angle(arm_angle_rad + f64::from(k) * ARM_ANGLE_SEARCH_STEP_RAD);
            let Ok(s) = arm.ik(tool, phi, current) else {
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

    /// The safety layer on one arm's proposed joints: reach (R_lim > 1), joint limit (hold or
    /// clamp, `env.joint_limit`), then the singularity clamp. Shared by tool actions (after IK)
    /// and direct joint targets.
    fn check_joints(&self, side: ArmSide, solution: [f64; 7]) -> Proposal {
        let arm = self.arm_model(side);
        let state = &self.arms[index(side)];
        let hold = |events: Events| Proposal {
            joints: state.joints,
            moves: false,
            events,
        };
        let c = &self.config;
        let solved = arm.fk(&solution);
        if (solved.wrist - solved.shoulder).norm() > arm.reach_limit_m() {
            return hold(Events {
                reach: true,
                ..Events::default()
            });
        }
        let mut joints = solution;
        let mut events = Events::default();
        if !arm.within_limits(&joints) {
            events.joint_limit = true;
            match c.joint_limit {
                JointLimitResponse::Hold => return hold(events),
                JointLimitResponse::Clamp => clamp_to_limits(arm, &mut joints),
            }
        }
        events.singularity = self.shorten_to_joint_step(&state.joints, &mut joints);
        Proposal {
            joints,
            moves: true,
            events,
        }
    }

    /// `env.self_collision = "slide"`: the proposed joint step of one arm minus its components
    /// that close a pair below its limit, linearised at the current joints against the other
    /// arm's current (collision-free) pose: for each pair that the step breaks, the step is
    /// projected onto d(θ) + ∇d·Δθ ≥ min(d(θ), limit + 2 mm), so it never pushes the arm away
    /// from a pose it holds. The result goes through the joint limits and the joint-step clamp
    /// again; `None` (hold) where the projected step still collides or is no move at all. Both
    /// arms slide against the other's pose before the cycle; [`Self::apply`] holds an arm whose
    /// slid pose still meets the other's new one.
    fn slide(&self, side: ArmSide, proposed: &[f64; 7]) -> Option<[f64; 7]> {
        const MARGIN_M: f64 = 0.002;
        const H_RAD: f64 = 1e-6;
        let i = index(side);
        let arm = self.arm_model(side);
        let other_fk = self.arms[1 - i].fk;
        let pair_distances = |q: &[f64; 7]| {
            let fk = arm.fk(q);
            let d = match side {
                ArmSide::Right => self.distances(&fk, &other_fk),
                ArmSide::Left => self.distances(&other_fk, &fk),
            };
            match side {
                ArmSide::Right => d.for_right(),
                ArmSide::Left => d.for_left(),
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
            .zip(&self.limits_m)
            .all(|(d, lim)| d >= lim);
        let moves = joints.iter().zip(&current).any(|(a, b)| a != b);
        (clear && moves).then_some(joints)
    }

    /// The largest weighted joint step from `current` to `joints` over the per-cycle limit
    /// (above 1: the singularity clamp shortens it).
    fn joint_step_ratio(&self, current: &[f64; 7], joints: &[f64; 7]) -> f64 {
        let c = &self.config;
        (0..7)
            .map(|k| c.joint_speed_weights[k] * (joints[k] - current[k]).abs())
            .fold(0.0, f64::max)
            / c.max_joint_step_rad()
    }

    /// The singularity clamp: where the largest weighted joint step exceeds the limit, the
    /// whole step from `current` is shortened, keeping its direction in joint space (as the
    /// authors' controller does). Returns whether it was shortened.
    fn shorten_to_joint_step(&self, current: &[f64; 7], joints: &mut [f64; 7]) -> bool {
        let ratio = self.joint_step_ratio(current, joints);
        if ratio > 1.0 {
            for (j, cur) in joints.iter_mut().zip(current) {
                *j = cur + (*j - cur) / ratio;
            }
        }
        ratio > 1.0
    }

    fn distances(&self, right: &ArmFk, left: &ArmFk) -> PairDistances {
        PairDistances::compute(&self.robot.body, &arm_capsules(right), &arm_capsules(left))
    }

    /// Steps both arms one cycle with their actions (an arm that has reached ignores its action).
    pub fn step(
        &mut self,
        actions: &[[f32; 8]; 2],
        curriculum: &Curriculum,
    ) -> Result<StepResult, EnvError> {
        if self.round_over {
            return Err(EnvError::RoundOver);
        }
        for side in ArmSide::BOTH {
            let action = actions[index(side)];
            if action.iter().any(|v| !v.is_finite()) {
                return Err(EnvError::NonFiniteAction { side, action });
            }
        }
        self.apply(curriculum, |env, side| {
            env.propose_tool(side, &actions[index(side)].map(f64::from))
        })
    }

    /// Steps both arms one cycle to the given joint targets (rad), through the same safety layer,
    /// rewards and round accounting as [`Self::step`] minus the IK: reach (R_lim > 1), joint
    /// limits, the singularity clamp and self-collision. For planners that command joints
    /// (joint-space interpolation, RRT-Connect). An arm that has reached ignores its target.
    pub fn step_joints(
        &mut self,
        targets_rad: &[[f64; 7]; 2],
        curriculum: &Curriculum,
    ) -> Result<StepResult, EnvError> {
        if self.round_over {
            return Err(EnvError::RoundOver);
        }
        for side in ArmSide::BOTH {
            let joints = targets_rad[index(side)];
            if joints.iter().any(|v| !v.is_finite()) {
                return Err(EnvError::NonFiniteJoints { side, joints });
            }
        }
        self.apply(curriculum, |env, side| {
            env.check_joints(side, targets_rad[index(side)])
        })
    }

    /// One cycle from the active arms' proposals: self-collision, the move (or the rapier
    /// tracking), rewards, termination and the new observations.
    fn apply(
        &mut self,
        curriculum: &Curriculum,
        propose: impl Fn(&Self, ArmSide) -> Proposal,
    ) -> Result<StepResult, EnvError> {
        let active = [!self.arms[0].reached, !self.arms[1].reached];
        let mut proposals = [Proposal {
            joints: self.arms[0].joints,
            moves: false,
            events: Events::default(),
        }; 2];
        proposals[1].joints = self.arms[1].joints;
        for side in ArmSide::BOTH {
            let i = index(side);
            if active[i] {
                proposals[i] = propose(self, side);
            }
        }

        // Self-collision on the clamped configurations; holding one arm can expose a collision of
        // the other with the held pose, so repeat until no moving arm is in a colliding pair
        // (each arm slides at most once and is held at most once: at most five passes).
        let mut slid = [false; 2];
        loop {
            let fk_r = self.robot.right.fk(&proposals[0].joints);
            let fk_l = self.robot.left.fk(&proposals[1].joints);
            let d = self.distances(&fk_r, &fk_l);
            let hits = CollisionHits::from_distances(&d, &self.limits_m, &self.limits_m);
            let mut changed = false;
            for (i, hit) in [hits.right, hits.left].into_iter().enumerate() {
                if !(hit && proposals[i].moves) {
                    continue;
                }
                changed = true;
                let mut events = proposals[i].events;
                events.self_collision = true;
                let slide = (self.config.self_collision == SelfCollisionResponse::Slide
                    && !slid[i])
                    .then(|| self.slide(ArmSide::BOTH[i], &proposals[i].joints))
                    .flatten();
                slid[i] = true;
                proposals[i] = match slide {
                    Some(joints) => Proposal {
                        joints,
                        moves: true,
                        events,
                    },
                    None => Proposal {
                        joints: self.arms[i].joints,
                        moves: false,
                        events,
                    },
                };
            }
            if !changed {
                break;
            }
        }

        let previous_tool = [
            self.arms[0].fk.tool.translation.vector,
            self.arms[1].fk.tool.translation.vector,
        ];
        match &mut self.world {
            None => {
                for side in ArmSide::BOTH {
                    let i = index(side);
                    let arm = self.robot.arm(side);
                    self.arms[i].set_joints(arm, &proposals[i].joints);
                }
            }
            Some(world) => {
                let (measured_r, measured_l) =
                    world.track(&proposals[0].joints, &proposals[1].joints)?;
                self.tracking_error_rad = proposals[0]
                    .joints
                    .iter()
                    .zip(&measured_r)
                    .chain(proposals[1].joints.iter().zip(&measured_l))
                    .map(|(target, measured)| (target - measured).abs())
                    .fold(0.0, f64::max);
                let robot = Arc::clone(&self.robot);
                self.arms[0].set_joints(&robot.right, &measured_r);
                self.arms[1].set_joints(&robot.left, &measured_l);
            }
        }
        self.cycle_in_round += 1;

        let mut terminated = [false; 2];
        let mut dense = [DenseReward::default(); 2];
        let mut rewards = [0.0f32; 2];
        for i in 0..2 {
            let s = &self.arms[i];
            dense[i] = dense_reward(
                &previous_tool[i],
                &s.fk.tool.translation.vector,
                &s.target_tool.translation.vector,
                &s.quat,
                &s.target_quat,
                &self.config.reward,
            );
            rewards[i] = if proposals[i].events.any() {
                self.config.reward.event_penalty
            } else {
                dense[i].total
            } as f32;
            if active[i] && s.within_tolerances(curriculum) {
                terminated[i] = true;
            }
        }
        for (arm, t) in self.arms.iter_mut().zip(terminated) {
            arm.reached |= t;
        }
        let succeeded = self.arms[0].reached && self.arms[1].reached;
        let timed_out = !succeeded && self.cycle_in_round >= self.config.max_steps;
        self.round_over = succeeded || timed_out;
        let c_idx = self.refresh_observations();

        self.held = [0, 1].map(|i| active[i] && !proposals[i].moves);
        let arm_step = |i: usize| ArmStep {
            observation: self.observations[i],
            reward: rewards[i],
            dense: dense[i],
            events: proposals[i].events,
            terminated: terminated[i],
            truncated: timed_out && active[i] && !terminated[i],
            active: active[i],
            held: self.held[i],
            pos_error_m: self.arms[i].pos_error_m(),
            quat_error: self.arms[i].quat_error(),
            collision_indices: c_idx[i],
            tool: self.tool_pose(ArmSide::BOTH[i]),
            joints_rad: self.arms[i].joints,
        };
        Ok(StepResult {
            right: arm_step(0),
            left: arm_step(1),
            round_ended: self.round_over,
            round_succeeded: succeeded,
            cycle_in_round: self.cycle_in_round,
        })
    }

    /// Sets both arms to measured joints and given targets, as a deployed planner does every
    /// cycle, and starts a fresh round there: cycle counter 0, not over. An arm already within
    /// the `curriculum` tolerances of its target counts as reached, so that the next
    /// [`Self::step`] holds it exactly as training holds a reached arm; the flags are returned.
    /// Observations (and the collision indices) are recomputed from the measured joints.
    ///
    /// `keep_quat_sign`: choose each tool quaternion's sign continuous with the previous state's
    /// (as consecutive training cycles do); `false` starts with w ≥ 0 (as a new round does).
    /// In `dynamic` mode the bodies restart at rest at the measured joints. Allocates nothing.
    ///
    /// # Errors
    /// [`EnvError::NonFiniteJoints`] / [`EnvError::NonFiniteTarget`] for NaN or infinite input
    /// (the environment is left unchanged).
    pub fn set_measured_state(
        &mut self,
        arms: &[MeasuredArm; 2],
        keep_quat_sign: bool,
        curriculum: &Curriculum,
    ) -> Result<[bool; 2], EnvError> {
        for side in ArmSide::BOTH {
            let m = &arms[index(side)];
            if m.joints_rad.iter().any(|v| !v.is_finite()) {
                return Err(EnvError::NonFiniteJoints {
                    side,
                    joints: m.joints_rad,
                });
            }
            let t = &m.target_tool;
            let finite = t.translation.vector.iter().all(|v| v.is_finite())
                && t.rotation.coords.iter().all(|v| v.is_finite())
                && m.target_joints_phi0.iter().all(|v| v.is_finite());
            if !finite {
                return Err(EnvError::NonFiniteTarget { side });
            }
        }
        let mut reached = [false; 2];
        for side in ArmSide::BOTH {
            let i = index(side);
            let m = &arms[i];
            let arm = self.robot.arm(side);
            let s = &mut self.arms[i];
            let previous_quat = s.quat;
            s.joints = m.joints_rad;
            s.fk = arm.fk(&m.joints_rad);
            s.quat = continuous_sign(
                quat_array(&s.fk.tool.rotation),
                keep_quat_sign.then_some(&previous_quat),
            );
            s.arm_angle_rad = arm.arm_angle(&m.joints_rad);
            s.target_tool = m.target_tool;
            s.target_quat = continuous_sign(quat_array(&m.target_tool.rotation), None);
            s.target_joints_phi0 = m.target_joints_phi0;
            // No target joints are drawn in deployment: θ_tar stands in for them.
            s.target_joints = m.target_joints_phi0;
            s.reached = s.within_tolerances(curriculum);
            reached[i] = s.reached;
        }
        if let Some(world) = &mut self.world {
            world.set_joints(&arms[0].joints_rad, &arms[1].joints_rad);
        }
        self.cycle_in_round = 0;
        self.round_over = false;
        self.held = [false; 2];
        self.tracking_error_rad = 0.0;
        self.refresh_observations();
        Ok(reached)
    }

    /// Recomputes both observations; returns both arms' collision indices.
    fn refresh_observations(&mut self) -> [[f64; 15]; 2] {
        let d = self.distances(&self.arms[0].fk, &self.arms[1].fk);
        let per_arm = [d.for_right(), d.for_left()];
        let c = per_arm.map(|d| collision_indices(&d, &self.limits_m));
        for side in ArmSide::BOTH {
            let i = index(side);
            let arm = self.robot.arm(side);
            let s = &self.arms[i];
            let lim = arm.limits();
            let input = ObsInput {
                shoulder: arm.shoulder_point(),
                box_half_size_m: arm.upper_arm_length_m()
                    + arm.forearm_length_m()
                    + arm.end_link_length_m(),
                reach_limit_m: arm.reach_limit_m(),
                tool_position: Point3::from(s.fk.tool.translation.vector),
                tool_quat: s.quat,
                arm_angle_rad: s.arm_angle_rad,
                target_position: Point3::from(s.target_tool.translation.vector),
                target_quat: s.target_quat,
                collision_indices: &c[i],
                joints_rad: &s.joints,
                limits: lim,
                elbow: s.fk.elbow,
                wrist: s.fk.wrist,
                target_joints_rad: &s.target_joints_phi0,
                geometry: &self.geometry[i],
            };
            self.spec.write(&input, &mut self.observations[i]);
        }
        c
    }

    /// The state to continue from later ([`Self::restore`]).
    pub fn snapshot(&self) -> EnvSnapshot {
        let arm = |s: &ArmState| ArmSnapshot {
            joints: s.joints,
            quat: s.quat,
            target_position: s.target_tool.translation.vector.into(),
            target_quat: s.target_quat,
            target_joints_phi0: s.target_joints_phi0,
            target_joints: Some(s.target_joints),
            reached: s.reached,
        };
        EnvSnapshot {
            arms: [arm(&self.arms[0]), arm(&self.arms[1])],
            cycle_in_round: self.cycle_in_round,
            round_over: self.round_over,
            rng: self.rng.clone(),
        }
    }

    /// Continues from a snapshot (in `dynamic` mode the bodies restart at rest there).
    pub fn restore(&mut self, snapshot: &EnvSnapshot) {
        for side in ArmSide::BOTH {
            let i = index(side);
            let a = &snapshot.arms[i];
            let arm = self.robot.arm(side);
            let s = &mut self.arms[i];
            s.joints = a.joints;
            s.fk = arm.fk(&a.joints);
            s.quat = a.quat;
            s.arm_angle_rad = arm.arm_angle(&a.joints);
            let q = a.target_quat;
            s.target_tool = Isometry3::from_parts(
                Translation3::from(Vector3::from(a.target_position)),
                UnitQuaternion::new_unchecked(Quaternion::new(q[0], q[1], q[2], q[3])),
            );
            s.target_quat = a.target_quat;
            s.target_joints_phi0 = a.target_joints_phi0;
            s.target_joints = a.target_joints.unwrap_or(a.target_joints_phi0);
            s.reached = a.reached;
        }
        if let Some(world) = &mut self.world {
            world.set_joints(&snapshot.arms[0].joints, &snapshot.arms[1].joints);
        }
        self.cycle_in_round = snapshot.cycle_in_round;
        self.round_over = snapshot.round_over;
        self.rng = snapshot.rng.clone();
        self.refresh_observations();
    }

    /// The scenario this environment samples.
    pub fn scenario(&self) -> Scenario {
        self.config.scenario
    }
}
