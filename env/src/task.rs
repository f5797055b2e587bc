//! A task: start and target joints and the target tool pose for both arms, and what derives
//! from one (its seed, the capsules, whether a configuration pair collides). The samplers that
//! draw tasks are in [`crate::sampler`].

use nalgebra::{Isometry3, Matrix3, Rotation3, UnitQuaternion};
use rand::Rng;

use crate::collision::{ArmCapsules, CollisionHits, PairDistances};
use crate::kinematics::ArmFk;
use crate::robot::{ArmModel, DualArmRobot};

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
