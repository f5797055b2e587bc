//! `DualArmEnv`: one dual-arm robot, both agents acting in the same 8 ms cycle, with the safety
//! layer of SPEC §5 ([`crate::safety`]) between the actions and the joints. This module keeps the
//! round: reset, step, the move (or the rapier tracking), rewards, termination and observations.
//! Events never end a round; an event cycle earns the event penalty instead of R_d. Planners
//! that command joints use [`DualArmEnv::step_joints`]: the same layer without the IK.

use std::sync::Arc;

use nalgebra::Isometry3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub use crate::arm_state::target_joints_phi0;
use crate::arm_state::{ArmState, index};
use crate::collision::{PairDistances, collision_indices};
use crate::config::{EnvConfig, Scenario, SimMode};
use crate::curriculum::Curriculum;
pub use crate::error::EnvError;
use crate::hindsight::{HindsightGoal, ToolPose};
use crate::kinematics::{ArmFk, PoseGeometry};
use crate::moving_target::TargetPath;
use crate::observation::{FULL_OBS_DIM, ObservationSpec};
use crate::pick_place::PickPlaceRound;
use crate::reward::{DenseReward, dense_reward};
use crate::robot::{ArmSide, DualArmRobot};
pub use crate::safety::Events;
use crate::safety::{Command, Proposal, Resolution, SafetyLayer, pair_distances};
use crate::sampler::TaskSampler;
pub use crate::snapshot::{ArmSnapshot, EnvSnapshot, MeasuredArm};
pub use crate::step_result::{ArmStep, Observation, StepResult};
use crate::task::Task;
use crate::world::DynamicWorld;

mod checkpoint;
mod targets;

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
    /// The round's moving targets (`moving-target` scenario, or a `moving_target.share` round).
    target_path: Option<TargetPath>,
    /// The task the round started with.
    round_task: Task,
    /// The round's progress through the cell.
    pick_place: Option<PickPlaceRound>,
    /// Whether pick-place rounds give conflicting picks turns (planners that need the rule).
    take_turns: bool,
}

/// One cycle's rewards and termination, per arm.
struct Scores {
    dense: [DenseReward; 2],
    rewards: [f32; 2],
    terminated: [bool; 2],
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
        let sampler = TaskSampler::new(&robot, config, config.scenario)?;
        let world = match config.mode {
            SimMode::Kinematic => None,
            SimMode::Dynamic => Some(DynamicWorld::new(&robot, &config.dynamics, config.cycle_s)?),
        };
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let task = sampler.sample(&robot, range, &mut rng)?;
        let arms = ArmState::of_task(&robot, &task);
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
            target_path: None,
            round_task: task,
            pick_place: None,
            take_turns: false,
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

    /// One arm's tool quaternion [w, x, y, z], its sign kept continuous (the action adds to it).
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

    /// One arm's own target as a hindsight goal (relabelling with it gives the transition back).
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

    /// Starts a new round with a task sampled at S = `range`; with `moving_target.share`,
    /// `pick_place.share` or `collision_prone_share` > 0, those shares of the rounds are
    /// moving-target, pick-place or collision-prone rounds.
    pub fn reset(&mut self, range: f64) -> Result<(), EnvError> {
        let scenario = self.config.scenario;
        let moving_share = self.config.moving_target.share;
        let moving = scenario == Scenario::MovingTarget
            || (moving_share > 0.0 && self.rng.random_bool(moving_share));
        // Drawn among the rounds that are not moving, so that its share is of all rounds.
        let pick_share = self.config.pick_place.share;
        let pick_place = !moving
            && (scenario == Scenario::PickPlace
                || (pick_share > 0.0
                    && self
                        .rng
                        .random_bool((pick_share / (1.0 - moving_share)).min(1.0))));
        // Likewise among the random rounds that are neither, so that its share is of all rounds.
        let prone_share = self.config.collision_prone_share;
        let collision_prone = !moving
            && !pick_place
            && scenario == Scenario::Random
            && prone_share > 0.0
            && self
                .rng
                .random_bool((prone_share / (1.0 - moving_share - pick_share)).clamp(0.0, 1.0));
        let task = if moving && scenario != Scenario::MovingTarget {
            self.sampler
                .sample_moving_target(&self.robot, range, &mut self.rng)?
        } else if pick_place {
            self.sampler.sample_pick_place(&mut self.rng)?
        } else if collision_prone {
            self.sampler
                .sample_collision_prone(&self.robot, range, &mut self.rng)?
        } else {
            self.sampler.sample(&self.robot, range, &mut self.rng)?
        };
        self.begin_round(task, moving, pick_place);
        Ok(())
    }

    /// Starts a new round with the given task (evaluation). In the `moving-target` scenario each
    /// target starts at its arm's start pose and moves along the task's [`TargetPath`].
    pub fn start_round(&mut self, task: Task) {
        let scenario = self.config.scenario;
        self.begin_round(
            task,
            scenario == Scenario::MovingTarget,
            scenario == Scenario::PickPlace,
        );
    }

    fn begin_round(&mut self, task: Task, moving: bool, pick_place: bool) {
        self.arms = ArmState::of_task(&self.robot, &task);
        self.round_task = task;
        self.target_path = moving
            .then(|| self.sampler.target_path(&self.robot, &task))
            .flatten();
        if self.target_path.is_some() {
            // The target starts on the tool: its quaternion sign is the tool's.
            for arm in &mut self.arms {
                arm.target_quat = arm.quat;
            }
            self.move_targets(0);
        }
        self.pick_place = None;
        if pick_place {
            self.begin_pick_place(&task);
        }
        if let Some(world) = &mut self.world {
            world.set_joints(&task.right.start_joints, &task.left.start_joints);
        }
        self.cycle_in_round = 0;
        self.round_over = false;
        self.held = [false; 2];
        self.refresh_observations();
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
        self.apply(curriculum, actions.map(|a| Command::Tool(a.map(f64::from))))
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
        self.apply(curriculum, targets_rad.map(Command::Joints))
    }

    /// One cycle: the safety layer on the active arms' commands, the move, rewards and
    /// termination, the new observations.
    fn apply(
        &mut self,
        curriculum: &Curriculum,
        commands: [Command; 2],
    ) -> Result<StepResult, EnvError> {
        let active = [!self.arms[0].reached, !self.arms[1].reached];
        let commands = [0, 1].map(|i| {
            if active[i] {
                commands[i]
            } else {
                Command::Stay
            }
        });
        let resolution = self.safety_layer().resolve(&commands);
        let proposals = resolution.proposals;
        let previous_tool = self.arms.map(|a| a.fk.tool.translation.vector);
        let moved_exactly = self.move_arms(&resolution)?;
        self.cycle_in_round += 1;
        let mut scores = self.score(&proposals, &previous_tool, active, curriculum);
        // No arm reaches a target that is still moving; the targets move after the cycle's
        // scores (an arm is judged against the target it acted on).
        let moving = self
            .moving_cycles()
            .is_some_and(|n| self.cycle_in_round <= n);
        scores.terminated = scores.terminated.map(|t| t && !moving);
        for (arm, t) in self.arms.iter_mut().zip(scores.terminated) {
            arm.reached |= t;
        }
        self.move_targets(self.cycle_in_round);
        // In a pick-place round an arm terminates when its whole cycle is done.
        if let Some(done) = self.advance_pick_place() {
            scores.terminated = done;
        }
        let succeeded = self.arms[0].reached
            && self.arms[1].reached
            && self.pick_place.is_none_or(|r| r.done());
        let timed_out = !succeeded && self.cycle_in_round >= self.round_cycles();
        self.round_over = succeeded || timed_out;
        let distances = moved_exactly.then_some(resolution.distances);
        let collision_indices = self.write_observations(distances);
        self.held = [0, 1].map(|i| active[i] && !proposals[i].moves);
        let arm_step = |i: usize| ArmStep {
            observation: self.observations[i],
            reward: scores.rewards[i],
            dense: scores.dense[i],
            events: proposals[i].events,
            terminated: scores.terminated[i],
            truncated: timed_out && active[i] && !scores.terminated[i],
            active: active[i],
            held: self.held[i],
            pos_error_m: self.arms[i].pos_error_m(),
            quat_error: self.arms[i].quat_error(),
            collision_indices: collision_indices[i],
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

    /// The safety layer over the arms as they are now.
    fn safety_layer(&self) -> SafetyLayer<'_> {
        SafetyLayer {
            robot: &self.robot,
            config: &self.config,
            limits_m: &self.limits_m,
            arms: &self.arms,
        }
    }

    /// The arms to the safety layer's joints: set directly (`kinematic`: returns true, the arms
    /// are where `resolution` computed them), or tracked by the rapier bodies for one cycle and
    /// set to what they measure (`dynamic`: false).
    fn move_arms(&mut self, resolution: &Resolution) -> Result<bool, EnvError> {
        let proposals = &resolution.proposals;
        match &mut self.world {
            None => {
                for side in ArmSide::BOTH {
                    let i = index(side);
                    self.arms[i].set_joints_with_fk(
                        self.robot.arm(side),
                        &proposals[i].joints,
                        resolution.fk[i],
                    );
                }
                return Ok(true);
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
                self.arms[0].set_joints(&self.robot.right, &measured_r);
                self.arms[1].set_joints(&self.robot.left, &measured_l);
            }
        }
        Ok(false)
    }

    /// Each arm's reward (R_d, or the event penalty on a cycle with an event) and whether an
    /// active arm is now within the curriculum's tolerances (terminated).
    fn score(
        &self,
        proposals: &[Proposal; 2],
        previous_tool: &[nalgebra::Vector3<f64>; 2],
        active: [bool; 2],
        curriculum: &Curriculum,
    ) -> Scores {
        let mut scores = Scores {
            dense: [DenseReward::default(); 2],
            rewards: [0.0; 2],
            terminated: [false; 2],
        };
        for i in 0..2 {
            let s = &self.arms[i];
            scores.dense[i] = dense_reward(
                &previous_tool[i],
                &s.fk.tool.translation.vector,
                &s.target_tool.translation.vector,
                &s.quat,
                &s.target_quat,
                &self.config.reward,
            );
            scores.rewards[i] = if proposals[i].events.any() {
                self.config.reward.event_penalty
            } else {
                scores.dense[i].total
            } as f32;
            scores.terminated[i] = active[i] && s.within_tolerances(curriculum);
        }
        scores
    }

    /// Recomputes both observations; returns both arms' collision indices.
    fn refresh_observations(&mut self) -> [[f64; 15]; 2] {
        self.write_observations(None)
    }

    /// Both observations from the arms' pair distances (`None`: computed here); returns both
    /// arms' collision indices.
    fn write_observations(&mut self, distances: Option<PairDistances>) -> [[f64; 15]; 2] {
        let d = distances
            .unwrap_or_else(|| pair_distances(&self.robot, &self.arms[0].fk, &self.arms[1].fk));
        let per_arm = [d.for_right(), d.for_left()];
        let c = per_arm.map(|d| collision_indices(&d, &self.limits_m));
        for side in ArmSide::BOTH {
            let i = index(side);
            let input = self.arms[i].obs_input(self.robot.arm(side), &c[i], &self.geometry[i]);
            self.spec.write(&input, &mut self.observations[i]);
        }
        c
    }

    /// The scenario this environment samples.
    pub fn scenario(&self) -> Scenario {
        self.config.scenario
    }
}
