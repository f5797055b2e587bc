//! Task samplers: start and target joints for both arms (eq. 25), seeded; pairs in collision
//! are rejected.
//!
//! Scenarios (SPEC §5, §8): `random` (eq. 25 with S), `fixed-orientation` (joints 1–4 from eq. 25 give
//! the wrist point, the tool orientation is one constant — the tool frame's z axis along world +x,
//! its x axis along world −z — solved by IK at the arm angle of the drawn joints; unreachable or
//! out-of-limit draws are rejected), `collision-prone` (eq. 25 draws whose start and target tool
//! points both lie in |y| ≤ w).

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion};
use rand::Rng;

use crate::collision::{ArmCapsules, CollisionHits, PairDistances};
use crate::config::{EnvConfig, MovingTargetConfig, PickPlaceConfig, Scenario};
use crate::kinematics::ArmFk;
use crate::moving_target::TargetPath;
use crate::pick_place::PickPlaceCell;
use crate::robot::{ArmModel, DualArmRobot};

/// Draws after which a sampler gives up (a robot whose workspace cannot satisfy the scenario).
pub const MAX_DRAWS: usize = 100_000;

/// One arm's task.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmTask {
    /// Start joints (rad).
    pub start_joints: [f64; 7],
    /// Target joints (rad), the configuration the target pose came from.
    pub target_joints: [f64; 7],
    /// Target tool pose.
    pub target_tool: Isometry3<f64>,
}

/// A task for both arms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Task {
    /// Right arm.
    pub right: ArmTask,
    /// Left arm.
    pub left: ArmTask,
}

/// The sampler could not find a valid task.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "no valid {scenario} task found in {draws} draws (the robot's workspace cannot satisfy the scenario)"
)]
pub struct TaskError {
    /// Scenario name.
    pub scenario: &'static str,
    /// Draws tried.
    pub draws: usize,
}

/// The constant tool orientation of `fixed-orientation`: tool z along world +x (forward), tool x
/// along world −z.
pub fn fixed_tool_rotation() -> UnitQuaternion<f64> {
    let m = Matrix3::new(0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
}

/// Eq. 25: θ_i = ran_i·S·g_i + μ_i with ran_i ∈ [−0.5, 0.5], g_i the range and μ_i the middle.
pub fn sample_joints(arm: &ArmModel, range: f64, rng: &mut impl Rng) -> [f64; 7] {
    let lim = arm.limits();
    let ranges = std::array::from_fn(|i| [lim.lower_rad[i], lim.upper_rad[i]]);
    sample_joints_in(&ranges, range, rng)
}

/// Eq. 25 with g_i and μ_i from `ranges_rad` ([min, max] per joint) instead of the limits.
pub fn sample_joints_in(ranges_rad: &[[f64; 2]; 7], range: f64, rng: &mut impl Rng) -> [f64; 7] {
    std::array::from_fn(|i| {
        let [lo, hi] = ranges_rad[i];
        rng.random_range(-0.5..=0.5) * range * (hi - lo) + 0.5 * (hi + lo)
    })
}

/// A seed from `seed` and a task's joints, so that what derives from a task (its RRT-Connect
/// plan, its moving targets) is the same whatever order or thread it runs in.
pub fn hash_task(seed: u64, task: &Task) -> u64 {
    let mut h = seed;
    for arm in [&task.right, &task.left] {
        for v in arm.start_joints.iter().chain(&arm.target_joints) {
            h = crate::vec_env::env_seed(h ^ v.to_bits(), 0);
        }
    }
    h
}

/// The capsules C_indx needs from a forward-kinematics result.
pub fn arm_capsules(fk: &ArmFk) -> ArmCapsules {
    ArmCapsules {
        shoulder: fk.shoulder_link,
        moving: [fk.upper_arm, fk.forearm, fk.end_link],
    }
}

/// Whether a configuration pair has any link pair closer than its Table 4 limit.
pub fn pair_in_collision(
    robot: &DualArmRobot,
    limits_m: &[f64; 15],
    right: &ArmFk,
    left: &ArmFk,
) -> bool {
    let d = PairDistances::compute(&robot.body, &arm_capsules(right), &arm_capsules(left));
    CollisionHits::from_distances(&d, limits_m, limits_m).any()
}

/// Samples tasks for one scenario.
#[derive(Clone, Debug)]
pub struct TaskSampler {
    /// Scenario.
    pub scenario: Scenario,
    /// Table 4 limits in C_indx order.
    pub limits_m: [f64; 15],
    /// Half width of the collision-prone zone (m).
    pub collision_prone_half_width_m: f64,
    /// Eq. 25's per-joint [min, max] (rad) where not the joint limits (`env.task_joint_ranges_deg`).
    pub joint_ranges_rad: Option<[[f64; 2]; 7]>,
    /// How `moving-target`'s targets move.
    pub moving_target: MovingTargetConfig,
    /// The `pick-place` scenario's cell.
    pub pick_place: PickPlaceConfig,
    /// The control cycle (s), the moving targets' time step.
    pub cycle_s: f64,
}

impl TaskSampler {
    /// The sampler `env` describes, for `scenario`.
    pub fn new(env: &EnvConfig, scenario: Scenario) -> Self {
        Self {
            scenario,
            limits_m: env.collision_limits.as_array(),
            collision_prone_half_width_m: env.collision_prone_half_width_m,
            joint_ranges_rad: env.task_joint_ranges_rad(),
            moving_target: env.moving_target,
            pick_place: env.pick_place,
            cycle_s: env.cycle_s,
        }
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

    /// The `pick-place` cell this sampler draws from; callers drawing many tasks build it once.
    pub fn pick_place_cell(&self, robot: &DualArmRobot) -> Result<PickPlaceCell, TaskError> {
        PickPlaceCell::new(robot, &self.pick_place, &self.limits_m, self.cycle_s)
            .map_err(|_| self.error())
    }

    fn error(&self) -> TaskError {
        TaskError {
            scenario: self.scenario.name(),
            draws: MAX_DRAWS,
        }
    }

    /// A collision-free configuration pair.
    pub(crate) fn draw_pair(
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
            Scenario::MovingTarget => {}
            Scenario::PickPlace => return Ok(self.pick_place_cell(robot)?.sample(rng)),
            _ => return self.sample_static(robot, range, rng),
        }
        for _ in 0..MAX_DRAWS {
            let task = self.sample_static(robot, range, rng)?;
            let path = TargetPath::of_task(robot, self, &task).ok_or_else(|| self.error())?;
            if !path.stops_in_collision(robot, &self.limits_m) {
                return Ok(task);
            }
        }
        Err(self.error())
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
