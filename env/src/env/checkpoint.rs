//! The environment's state for checkpoints: [`EnvSnapshot`] out, and back in exactly, a moving
//! round's target path rebuilt from its task.

use super::{ArmSnapshot, DualArmEnv, EnvSnapshot, index};
use crate::robot::ArmSide;
use crate::task::{ArmTask, Task};

impl DualArmEnv {
    /// The state to continue from later ([`Self::restore`]).
    pub fn snapshot(&self) -> EnvSnapshot {
        EnvSnapshot {
            arms: self.arms.each_ref().map(ArmSnapshot::of),
            cycle_in_round: self.cycle_in_round,
            round_over: self.round_over,
            rng: self.rng.clone(),
            moving_task: self.target_path.as_ref().map(|_| {
                let (r, l) = (&self.round_task.right, &self.round_task.left);
                [
                    r.start_joints,
                    r.target_joints,
                    l.start_joints,
                    l.target_joints,
                ]
            }),
            pick_place: self.pick_place,
        }
    }

    /// Continues from a snapshot (in `dynamic` mode the bodies restart at rest there), a moving
    /// round's target path rebuilt from its task.
    pub fn restore(&mut self, snapshot: &EnvSnapshot) {
        self.target_path = None;
        if let Some([rs, rt, ls, lt]) = snapshot.moving_task {
            let arm = |arm: &crate::ArmModel, start, target| ArmTask {
                start_joints: start,
                target_joints: target,
                target_tool: arm.fk(&target).tool,
            };
            self.round_task = Task {
                right: arm(&self.robot.right, rs, rt),
                left: arm(&self.robot.left, ls, lt),
            };
            self.target_path = self.sampler.target_path(&self.robot, &self.round_task);
        }
        for side in ArmSide::BOTH {
            let i = index(side);
            snapshot.arms[i].restore_into(self.robot.arm(side), &mut self.arms[i]);
        }
        if let Some(world) = &mut self.world {
            world.set_joints(&snapshot.arms[0].joints, &snapshot.arms[1].joints);
        }
        self.pick_place = snapshot
            .pick_place
            .filter(|_| self.sampler.pick_place_cell().is_some());
        self.cycle_in_round = snapshot.cycle_in_round;
        self.round_over = snapshot.round_over;
        self.rng = snapshot.rng.clone();
        self.refresh_observations();
    }
}
