//! Overlap ratio of the two arms' reach volumes, measured by Monte-Carlo over joint space.
//!
//! Definition (also in `models/README.md`): draw `samples_per_arm` configurations per arm,
//! each joint uniform within its limits (seeded ChaCha8); the reach volume of an arm is the set
//! of cubic voxels of edge `voxel_m` (a grid with a corner at the world origin) that contain at
//! least one of its tool points. The overlap ratio is |V_right ∩ V_left| / |V_right ∪ V_left|.

use std::collections::HashSet;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{ArmModel, ArmSide, DualArmRobot};

/// Result of [`measure_reach_overlap`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReachOverlap {
    pub samples_per_arm: usize,
    pub voxel_m: f64,
    /// Occupied voxels of each arm and of both.
    pub right_voxels: usize,
    pub left_voxels: usize,
    pub common_voxels: usize,
}

impl ReachOverlap {
    /// |V_right ∩ V_left| / |V_right ∪ V_left|.
    pub fn ratio(&self) -> f64 {
        let union = self.right_voxels + self.left_voxels - self.common_voxels;
        if union == 0 {
            0.0
        } else {
            self.common_voxels as f64 / union as f64
        }
    }

    /// Share of one arm's reach volume the other arm also reaches: |∩| / mean(|V_right|, |V_left|).
    pub fn share_of_one_arm(&self) -> f64 {
        let mean = 0.5 * (self.right_voxels + self.left_voxels) as f64;
        if mean == 0.0 {
            0.0
        } else {
            self.common_voxels as f64 / mean
        }
    }

    /// Volume of one voxel (m³).
    pub fn voxel_volume_m3(&self) -> f64 {
        self.voxel_m.powi(3)
    }
}

/// Measures the reach-volume overlap (see the module doc). Same arguments, same result.
pub fn measure_reach_overlap(
    robot: &DualArmRobot,
    samples_per_arm: usize,
    voxel_m: f64,
    seed: u64,
) -> ReachOverlap {
    let voxels = |arm: &ArmModel, stream: u64| {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream);
        let limits = arm.limits();
        let mut set = HashSet::new();
        for _ in 0..samples_per_arm {
            let q: [f64; 7] = std::array::from_fn(|i| {
                rng.random_range(limits.lower_rad[i]..=limits.upper_rad[i])
            });
            let p = arm.fk(&q).tool.translation.vector;
            set.insert(p.map(|c| (c / voxel_m).floor() as i64));
        }
        set
    };
    // The same joint draws for both arms, so mirror-image arms get mirror-image samples.
    let right = voxels(robot.arm(ArmSide::Right), 0);
    let left = voxels(robot.arm(ArmSide::Left), 0);
    ReachOverlap {
        samples_per_arm,
        voxel_m,
        right_voxels: right.len(),
        left_voxels: left.len(),
        common_voxels: right.intersection(&left).count(),
    }
}
