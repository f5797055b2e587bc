//! Task samplers: start and target joints for both arms (eq. 25), seeded; pairs in collision
//! are rejected.
//!
//! Scenarios (SPEC §5, §8): `random` (eq. 25 with S), `fixed-orientation` (joints 1–4 from eq. 25 give
//! the wrist point, the tool orientation is one constant — the tool frame's z axis along world +x,
//! its x axis along world −z — solved by IK at the arm angle of the drawn joints; unreachable or
//! out-of-limit draws are rejected), `collision-prone` (eq. 25 draws whose start and target tool
//! points both lie in |y| ≤ w).

use std::sync::Arc;

use nalgebra::{Isometry3, Translation3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::config::{EnvConfig, MovingTargetConfig, Scenario};
use crate::moving_target::TargetPath;
use crate::pick_place::{CellError, PickPlaceCell};
use crate::robot::{ArmModel, DualArmRobot};
use crate::task::{
    ArmTask, Task, fixed_tool_rotation, hash_task, pair_in_collision, sample_joints,
    sample_joints_in,
};

/// Configurations drawn after a moving-target task's target: the default speed covers 0.45 m in
/// 3 s, about one segment, so the spline's end is seldom reached.
const EXTRA_WAYPOINTS: usize = 3;

/// Draws after which a sampler gives up (a robot whose workspace cannot satisfy the scenario).
pub const MAX_DRAWS: usize = 100_000;

/// The sampler could not draw a task.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TaskError {
    /// No draw met the scenario's conditions.
    #[error(
        "no valid {scenario} task found in {draws} draws (the robot's workspace cannot satisfy the scenario)"
    )]
    NotFound {
        /// Scenario name.
        scenario: &'static str,
        /// Draws tried.
        draws: usize,
    },
    /// A pick-place round was asked of a sampler built without the cell.
    #[error("no pick-place cell: the scenario is not pick-place and env.pick_place.share is 0")]
    NoCell,
    /// The pick-and-place cell cannot be built for this robot (names the pose and the arm).
    #[error(transparent)]
    Cell(#[from] CellError),
}

/// Samples tasks for one scenario. Built from an [`EnvConfig`] only ([`Self::new`]), so that the
/// pick-place cell it draws from is built once, with the sampler, and always matches its keys.
#[derive(Clone, Debug)]
pub struct TaskSampler {
    scenario: Scenario,
    /// Table 4 limits in C_indx order.
    limits_m: [f64; 15],
    /// Half width of the collision-prone zone (m).
    collision_prone_half_width_m: f64,
    /// Eq. 25's per-joint [min, max] (rad) where not the joint limits (`env.task_joint_ranges_deg`).
    joint_ranges_rad: Option<[[f64; 2]; 7]>,
    /// How `moving-target`'s targets move.
    moving_target: MovingTargetConfig,
    /// The control cycle (s), the moving targets' time step.
    cycle_s: f64,
    /// The `pick-place` cell (IK over every pose, so built once): `Some` in `pick-place` and
    /// where other scenarios' training draws a share of pick-place rounds (`pick_place.share`).
    cell: Option<Arc<PickPlaceCell>>,
}

impl TaskSampler {
    /// The sampler `env` describes, for `scenario`; in `pick-place`, or with a positive
    /// `pick_place.share`, with its cell (an error names `env.pick_place` and the pose where the
    /// cell does not fit the robot).
    pub fn new(
        robot: &DualArmRobot,
        env: &EnvConfig,
        scenario: Scenario,
    ) -> Result<Self, TaskError> {
        let limits_m = env.collision_limits.as_array();
        let cell = if scenario == Scenario::PickPlace || env.pick_place.share > 0.0 {
            Some(Arc::new(PickPlaceCell::new(
                robot,
                &env.pick_place,
                &limits_m,
                env.cycle_s,
            )?))
        } else {
            None
        };
        Ok(Self {
            scenario,
            limits_m,
            collision_prone_half_width_m: env.collision_prone_half_width_m,
            joint_ranges_rad: env.task_joint_ranges_rad(),
            moving_target: env.moving_target,
            cycle_s: env.cycle_s,
            cell,
        })
    }

    /// The scenario this sampler draws.
    pub fn scenario(&self) -> Scenario {
        self.scenario
    }

    /// The `pick-place` cell this sampler draws from (`None` in other scenarios unless
    /// `pick_place.share` > 0).
    pub fn pick_place_cell(&self) -> Option<&Arc<PickPlaceCell>> {
        self.cell.as_ref()
    }

    /// One arm's configuration for this scenario, or `None` if the draw is rejected.
    fn draw_configuration(
        &self,
        arm: &ArmModel,
        range: f64,
        rng: &mut impl Rng,
    ) -> Option<[f64; 7]> {
        let q = match &self.joint_ranges_rad {
            Some(ranges) => sample_joints_in(ranges, range, rng),
            None => sample_joints(arm, range, rng),
        };
        match self.scenario {
            // (pick-place draws no configurations: its poses are the cell's)
            Scenario::Random | Scenario::MovingTarget | Scenario::PickPlace => Some(q),
            Scenario::CollisionProne => {
                let y = arm.fk(&q).tool.translation.vector.y;
                (y.abs() <= self.collision_prone_half_width_m).then_some(q)
            }
            Scenario::FixedOrientation => {
                // Joints 1–4 place the wrist; the tool then takes the fixed orientation there.
                let fk = arm.fk(&q);
                let wrist_in_tool = fk.tool.inverse_transform_point(&fk.wrist);
                let rot = fixed_tool_rotation();
                let position = fk.wrist.coords - rot * wrist_in_tool.coords;
                let tool = Isometry3::from_parts(Translation3::from(position), rot);
                let solved = arm.ik(&tool, arm.arm_angle(&q), &q).ok()?;
                arm.within_limits(&solved).then_some(solved)
            }
        }
    }

    fn draw_arm(
        &self,
        arm: &ArmModel,
        range: f64,
        rng: &mut impl Rng,
    ) -> Result<[f64; 7], TaskError> {
        for _ in 0..MAX_DRAWS {
            if let Some(q) = self.draw_configuration(arm, range, rng) {
                return Ok(q);
            }
        }
        Err(self.error())
    }

    /// The moving targets of `task` ([`TargetPath`]): a spline through the start joints, the
    /// target joints and [`EXTRA_WAYPOINTS`] further eq. 25 draws, which depend on the task alone
    /// (`None` only where no waypoint could be drawn).
    pub fn target_path(&self, robot: &DualArmRobot, task: &Task) -> Option<TargetPath> {
        let mut rng = ChaCha8Rng::seed_from_u64(hash_task(0x4d4f_5649_4e47, task));
        // Waypoints from the full eq. 25 ranges, drawn as the random scenario draws them.
        let random = self.drawing(Scenario::Random);
        let mut right = vec![task.right.start_joints, task.right.target_joints];
        let mut left = vec![task.left.start_joints, task.left.target_joints];
        for _ in 0..EXTRA_WAYPOINTS {
            let (r, l) = random.draw_pair(robot, 1.0, &mut rng).ok()?;
            right.push(r);
            left.push(l);
        }
        Some(TargetPath::through(
            robot,
            [&right, &left],
            &self.moving_target,
            self.cycle_s,
        ))
    }

    fn error(&self) -> TaskError {
        TaskError::NotFound {
            scenario: self.scenario.name(),
            draws: MAX_DRAWS,
        }
    }

    /// A collision-free configuration pair.
    fn draw_pair(
        &self,
        robot: &DualArmRobot,
        range: f64,
        rng: &mut impl Rng,
    ) -> Result<([f64; 7], [f64; 7]), TaskError> {
        for _ in 0..MAX_DRAWS {
            let qr = self.draw_arm(&robot.right, range, rng)?;
            let ql = self.draw_arm(&robot.left, range, rng)?;
            if !pair_in_collision(
                robot,
                &self.limits_m,
                &robot.right.fk(&qr),
                &robot.left.fk(&ql),
            ) {
                return Ok((qr, ql));
            }
        }
        Err(self.error())
    }

    /// A task: a collision-free start pair and a collision-free target pair, S = `range`; for
    /// `moving-target`, one whose targets ([`TargetPath`]) stop where they are free of
    /// self-collision; for `pick-place`, a pair of picks of the cell ([`PickPlaceCell::sample`]).
    pub fn sample(
        &self,
        robot: &DualArmRobot,
        range: f64,
        rng: &mut impl Rng,
    ) -> Result<Task, TaskError> {
        match self.scenario {
            Scenario::PickPlace => return self.sample_pick_place(rng),
            Scenario::MovingTarget => {}
            _ => return self.sample_static(robot, range, rng),
        }
        for _ in 0..MAX_DRAWS {
            let task = self.sample_static(robot, range, rng)?;
            let path = self.target_path(robot, &task).ok_or_else(|| self.error())?;
            if !path.stops_in_collision(robot, &self.limits_m) {
                return Ok(task);
            }
        }
        Err(self.error())
    }

    /// This sampler's keys drawing `scenario` (without a pick-place cell).
    fn drawing(&self, scenario: Scenario) -> Self {
        Self {
            scenario,
            cell: None,
            ..self.clone()
        }
    }

    /// A `moving-target` task drawn with this sampler's keys whatever its scenario: the share of
    /// moving-target rounds in training (`env.moving_target.share`).
    pub fn sample_moving_target(
        &self,
        robot: &DualArmRobot,
        range: f64,
        rng: &mut impl Rng,
    ) -> Result<Task, TaskError> {
        self.drawing(Scenario::MovingTarget)
            .sample(robot, range, rng)
    }

    /// A `collision-prone` task drawn with this sampler's keys whatever its scenario: the share
    /// of collision-prone rounds in training (`env.collision_prone_share`).
    pub fn sample_collision_prone(
        &self,
        robot: &DualArmRobot,
        range: f64,
        rng: &mut impl Rng,
    ) -> Result<Task, TaskError> {
        self.drawing(Scenario::CollisionProne)
            .sample(robot, range, rng)
    }

    /// A `pick-place` round's task drawn from this sampler's cell whatever its scenario: the
    /// share of pick-place rounds in training (`env.pick_place.share`).
    ///
    /// # Errors
    /// [`TaskError::NoCell`] where the sampler has no cell (neither `pick-place` nor a share).
    pub fn sample_pick_place(&self, rng: &mut impl Rng) -> Result<Task, TaskError> {
        self.cell
            .as_ref()
            .map(|cell| cell.sample(rng))
            .ok_or(TaskError::NoCell)
    }

    fn sample_static(
        &self,
        robot: &DualArmRobot,
        range: f64,
        rng: &mut impl Rng,
    ) -> Result<Task, TaskError> {
        let (start_r, start_l) = self.draw_pair(robot, range, rng)?;
        let (target_r, target_l) = self.draw_pair(robot, range, rng)?;
        let arm_task = |arm: &ArmModel, start: [f64; 7], target: [f64; 7]| ArmTask {
            start_joints: start,
            target_joints: target,
            target_tool: arm.fk(&target).tool,
        };
        Ok(Task {
            right: arm_task(&robot.right, start_r, target_r),
            left: arm_task(&robot.left, start_l, target_l),
        })
    }
}
