//! Where the arms' targets come from besides the task: the moving-target scenario's paths
//! ([`TargetPath`]), the pick-place cell's stages ([`PickPlaceRound`]), and a deployed planner's
//! measured state with its given targets.

use std::sync::Arc;

use super::{DualArmEnv, EnvError, MeasuredArm, index};
use crate::curriculum::Curriculum;
use crate::moving_target::TargetPath;
use crate::pick_place::{PickPlaceCell, PickPlaceRound, Stage};
use crate::robot::ArmSide;
use crate::task::Task;

impl DualArmEnv {
    /// With moving targets, how many cycles they move (`None`: static targets).
    pub fn moving_cycles(&self) -> Option<usize> {
        self.target_path.as_ref().map(TargetPath::moving_cycles)
    }

    /// The cycles after which a round is truncated: `max_steps`, or with moving targets their
    /// moving and settling time (`env.moving_target`).
    pub fn round_cycles(&self) -> usize {
        if self.pick_place.is_some() {
            return self.config.pick_place.round_cycles(self.config.cycle_s);
        }
        match &self.target_path {
            Some(_) => self.config.moving_target.round_cycles(self.config.cycle_s),
            None => self.config.max_steps,
        }
    }

    /// Both targets to where their path has them after `cycle` cycles (no-op for static ones).
    pub(super) fn move_targets(&mut self, cycle: usize) {
        let Some(path) = self
            .target_path
            .as_ref()
            .filter(|p| cycle <= p.moving_cycles())
        else {
            return;
        };
        let points = path.at(cycle);
        for side in ArmSide::BOTH {
            let (i, p) = (index(side), &points[index(side)]);
            self.arms[i].set_target(self.robot.arm(side), p.tool, &p.joints);
        }
    }

    /// The pick-place cell (`None` in other scenarios unless `pick_place.share` > 0).
    pub fn pick_place_cell(&self) -> Option<&Arc<PickPlaceCell>> {
        self.sampler.pick_place_cell()
    }

    /// The pick-place round's progress (`None` outside a pick-place round).
    pub fn pick_place_round(&self) -> Option<&PickPlaceRound> {
        self.pick_place.as_ref()
    }

    /// Whether pick-place rounds from the next one on give conflicting picks turns: the left
    /// arm waits above its place area until the right arm has lifted (the rule for planners
    /// without their own avoidance; default: no rule).
    pub fn set_take_turns(&mut self, take_turns: bool) {
        self.take_turns = take_turns;
    }

    /// A pick-place round for `task` where the sampler has a cell and the task is one of its
    /// pick pairs; an arm waiting for its turn holds at its start, reached.
    pub(super) fn begin_pick_place(&mut self, task: &Task) {
        self.pick_place = self.sampler.pick_place_cell().and_then(|cell| {
            let picks = cell.picks_of(task)?;
            Some(PickPlaceRound::new(cell, picks, self.take_turns))
        });
        let (Some(round), Some(cell)) = (&self.pick_place, self.sampler.pick_place_cell()) else {
            return;
        };
        for side in ArmSide::BOTH {
            let i = index(side);
            if round.waiting_turn[i] {
                let p = cell.start(side);
                self.arms[i].set_target(self.robot.arm(side), p.tool, &p.joints);
                self.arms[i].reached = true;
            }
        }
    }

    /// A pick-place round's stages after the cycle: reached poses give way to the next, dwells
    /// count down. Returns which arms completed their cycle in it (`None` outside pick-place).
    pub(super) fn advance_pick_place(&mut self) -> Option<[bool; 2]> {
        let (Some(round), Some(cell)) = (&mut self.pick_place, self.sampler.pick_place_cell())
        else {
            return None;
        };
        let before = round.stage;
        let next = round.advance(cell, [self.arms[0].reached, self.arms[1].reached]);
        for side in ArmSide::BOTH {
            let i = index(side);
            if let Some(p) = next[i] {
                self.arms[i].set_target(self.robot.arm(side), p.tool, &p.joints);
                self.arms[i].reached = false;
            }
        }
        Some([0, 1].map(|i| round.stage[i] == Stage::Done && before[i] != Stage::Done))
    }

    /// Sets both arms to measured joints and given targets, as a deployed planner does every
    /// cycle, and starts a fresh round there: cycle counter 0, not over. An arm already within
    /// the `curriculum` tolerances of its target counts as reached, so that the next
    /// [`Self::step`] holds it exactly as training holds a reached arm; the returned flags are
    /// these *reached* flags. Observations (and the collision indices) are recomputed from the
    /// measured joints.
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
            arms[index(side)].check_finite(side)?;
        }
        let mut reached = [false; 2];
        for side in ArmSide::BOTH {
            let i = index(side);
            let s = &mut self.arms[i];
            arms[i].apply_to(self.robot.arm(side), s, keep_quat_sign);
            s.reached = s.within_tolerances(curriculum);
            reached[i] = s.reached;
        }
        if let Some(world) = &mut self.world {
            world.set_joints(&arms[0].joints_rad, &arms[1].joints_rad);
        }
        // A deployed planner's targets are what it is given, nothing moves them.
        self.target_path = None;
        self.pick_place = None;
        self.cycle_in_round = 0;
        self.round_over = false;
        self.held = [false; 2];
        self.tracking_error_rad = 0.0;
        self.refresh_observations();
        Ok(reached)
    }
}
