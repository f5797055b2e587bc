//! The `pick-place` scenario: the paper's pick-and-place experiment (its Fig. 5) in simulation.
//!
//! Three pick positions a, b, c in a row between the arms (a on the right, −y), place area A of
//! the right arm and B of the left. Each round draws a different position for each arm; each arm
//! then runs approach → descend → suction (dwell) → lift → carry → place → release (dwell),
//! every stage's pose a target given to the planner when the previous one is reached (the
//! environment holds a reached arm, as it always does). Both arms start above their place areas.
//!
//! Every pose has a witness configuration (for joint-space planners): the IK solution with the
//! elbow farthest out to the arm's own side, inside the joint limits, as an engineer would teach
//! a cell. Two picks *conflict* where the witnesses of the two arms at them (approach or pick
//! pose) are closer than the Table 4 limits: with the default spacing, exactly the picks that
//! make the arms reach across each other. The learned planner gets no rule for them (its own
//! avoidance has to make one arm wait); a planner that asks for turns ([`PickPlaceRound::new`])
//! has the left arm wait above its place area until the right arm has lifted and is carrying.

use std::f64::consts::{PI, TAU};

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::arm_state::index;
use crate::config::PickPlaceConfig;
use crate::moving_target::TargetPoint;
use crate::robot::{ArmModel, ArmSide, DualArmRobot};
use crate::task::{ArmTask, Task, pair_in_collision};

/// The pick positions' names, right (−y) to left.
pub const PICK_NAMES: [char; 3] = ['a', 'b', 'c'];

/// Arm angles tried for a witness (every 5°).
const ARM_ANGLE_STEPS: usize = 72;

/// Joint-limit margin of a witness (rad): a taught pose is not at a stop.
const LIMIT_MARGIN_RAD: f64 = 0.1;

/// One arm's stages in a round, in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Stage {
    /// Above the pick position.
    Approach,
    /// At the pick position.
    Descend,
    /// Held at the pick position (`dwell_s`).
    Suction,
    /// Back above the pick position.
    Lift,
    /// Above the place area.
    Carry,
    /// At the place area.
    Place,
    /// Held at the place area (`dwell_s`).
    Release,
    /// The arm's cycle is complete; it holds where it placed.
    Done,
}

impl Stage {
    fn next(self) -> Self {
        match self {
            Stage::Approach => Stage::Descend,
            Stage::Descend => Stage::Suction,
            Stage::Suction => Stage::Lift,
            Stage::Lift => Stage::Carry,
            Stage::Carry => Stage::Place,
            Stage::Place => Stage::Release,
            Stage::Release | Stage::Done => Stage::Done,
        }
    }

    /// Whether the arm holds still in this stage (a dwell, or done).
    pub fn holds(self) -> bool {
        matches!(self, Stage::Suction | Stage::Release | Stage::Done)
    }
}

/// The cell could not be built for this robot.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "env.pick_place: the {arm} arm cannot reach its {pose} pose {position_m:?} (m) tool down inside its joint limits"
)]
pub struct CellError {
    /// The arm.
    pub arm: ArmSide,
    /// The pose's name.
    pub pose: String,
    /// The tool position.
    pub position_m: [f64; 3],
}

/// The cell's poses with their witnesses, and which picks conflict.
#[derive(Clone, Debug, PartialEq)]
pub struct PickPlaceCell {
    /// `[arm][pick]` = (approach, pick).
    picks: [[[TargetPoint; 2]; 3]; 2],
    /// `[arm]` = (carry, place): above the place area (where the arm starts), and on it.
    places: [[TargetPoint; 2]; 2],
    /// `conflicts[r][l]`: the right arm at pick r and the left at pick l collide.
    conflicts: [[bool; 3]; 3],
    dwell_cycles: usize,
}

/// The tool pointing down: its z axis along world −z (a half turn about x).
pub fn tool_down() -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI)
}

impl PickPlaceCell {
    /// The cell `config` describes for `robot`, conflicts judged with the Table 4 `limits_m`.
    ///
    /// # Errors
    /// [`CellError`] for a pose an arm cannot reach tool down inside its joint limits.
    pub fn new(
        robot: &DualArmRobot,
        config: &PickPlaceConfig,
        limits_m: &[f64; 15],
        cycle_s: f64,
    ) -> Result<Self, CellError> {
        let c = Vector3::from(config.pick_center_m);
        let up = Vector3::z() * config.approach_height_m;
        let place_left = Vector3::from(config.place_left_m);
        let arm_poses = |side: ArmSide| -> Result<_, CellError> {
            let arm = robot.arm(side);
            let place = match side {
                ArmSide::Right => Vector3::new(place_left.x, -place_left.y, place_left.z),
                ArmSide::Left => place_left,
            };
            let carry = witness(arm, side, place + up, None, "carry")?;
            let places = [carry, witness(arm, side, place, Some(&carry), "place")?];
            let mut picks = [[carry; 2]; 3];
            for (k, name) in PICK_NAMES.iter().enumerate() {
                let p = c + Vector3::y() * (k as f64 - 1.0) * config.pick_spacing_m;
                let approach =
                    witness(arm, side, p + up, Some(&carry), &format!("approach {name}"))?;
                let pick = witness(arm, side, p, Some(&approach), &format!("pick {name}"))?;
                picks[k] = [approach, pick];
            }
            Ok((picks, places))
        };
        let (right_picks, right_places) = arm_poses(ArmSide::Right)?;
        let (left_picks, left_places) = arm_poses(ArmSide::Left)?;
        let (picks, places) = ([right_picks, left_picks], [right_places, left_places]);
        let conflicts = std::array::from_fn(|r| {
            std::array::from_fn(|l| {
                picks[0][r].iter().any(|a| {
                    picks[1][l].iter().any(|b| {
                        pair_in_collision(
                            robot,
                            limits_m,
                            &robot.right.fk(&a.joints),
                            &robot.left.fk(&b.joints),
                        )
                    })
                })
            })
        });
        Ok(Self {
            picks,
            places,
            conflicts,
            dwell_cycles: config.dwell_cycles(cycle_s),
        })
    }

    /// Whether the right arm at pick `right` and the left at pick `left` collide.
    pub fn conflicts(&self, right: usize, left: usize) -> bool {
        self.conflicts[right][left]
    }

    /// The pose of `stage` for `side` picking at `pick` (`None` for the dwells).
    pub fn pose(&self, side: ArmSide, pick: usize, stage: Stage) -> Option<&TargetPoint> {
        let i = index(side);
        match stage {
            Stage::Approach | Stage::Lift => Some(&self.picks[i][pick][0]),
            Stage::Descend => Some(&self.picks[i][pick][1]),
            Stage::Carry => Some(&self.places[i][0]),
            Stage::Place => Some(&self.places[i][1]),
            Stage::Suction | Stage::Release | Stage::Done => None,
        }
    }

    /// The poses `side` visits picking at `pick`, from its start on, in order.
    pub fn path(&self, side: ArmSide, pick: usize) -> Vec<TargetPoint> {
        let stages = [
            Stage::Approach,
            Stage::Descend,
            Stage::Lift,
            Stage::Carry,
            Stage::Place,
        ];
        std::iter::once(*self.start(side))
            .chain(
                stages
                    .iter()
                    .filter_map(|&s| self.pose(side, pick, s).copied()),
            )
            .collect()
    }

    /// Where `side` starts: above its place area.
    pub fn start(&self, side: ArmSide) -> &TargetPoint {
        &self.places[index(side)][0]
    }

    /// A round's task: a different pick for each arm (one of the six ordered pairs, uniformly),
    /// from the start poses to the approach poses.
    pub fn sample(&self, rng: &mut impl Rng) -> Task {
        let pair = rng.random_range(0..6);
        let right = pair / 2;
        let left = [1, 2, 0, 2, 0, 1][pair];
        self.task(right, left)
    }

    /// The task of the right arm picking at `right` and the left at `left`.
    pub fn task(&self, right: usize, left: usize) -> Task {
        let arm = |side: ArmSide, pick: usize| {
            let target = &self.picks[index(side)][pick][0];
            ArmTask {
                start_joints: self.start(side).joints,
                target_joints: target.joints,
                target_tool: target.tool,
            }
        };
        Task {
            right: arm(ArmSide::Right, right),
            left: arm(ArmSide::Left, left),
        }
    }

    /// Which picks a task of [`Self::task`] names (`None` for any other task).
    pub fn picks_of(&self, task: &Task) -> Option<[usize; 2]> {
        let find = |side: ArmSide, arm: &ArmTask| {
            (0..3).find(|&k| self.picks[index(side)][k][0].joints == arm.target_joints)
        };
        Some([
            find(ArmSide::Right, &task.right)?,
            find(ArmSide::Left, &task.left)?,
        ])
    }
}

/// The IK solution for the tool down at `position` with the elbow farthest out to `side`'s side,
/// at least [`LIMIT_MARGIN_RAD`] inside the joint limits (branches nearest `near`); where no
/// solution keeps that margin (an arm reaching across the row), the one farthest inside them.
fn witness(
    arm: &ArmModel,
    side: ArmSide,
    position: Vector3<f64>,
    near: Option<&TargetPoint>,
    pose: &str,
) -> Result<TargetPoint, CellError> {
    let tool = Isometry3::from_parts(Translation3::from(position), tool_down());
    let outward = match side {
        ArmSide::Right => -1.0,
        ArmSide::Left => 1.0,
    };
    let near = near.map_or([0.0; 7], |t| t.joints);
    let lim = arm.limits();
    let margin = |q: &[f64; 7]| {
        (0..7)
            .map(|k| (q[k] - lim.lower_rad[k]).min(lim.upper_rad[k] - q[k]))
            .fold(f64::INFINITY, f64::min)
    };
    // (keeps the margin, then elbow outward or else margin): larger is better.
    let mut best: Option<((bool, f64), TargetPoint)> = None;
    for s in 0..ARM_ANGLE_STEPS {
        let phi = -PI + s as f64 * TAU / ARM_ANGLE_STEPS as f64;
        let Ok(q) = arm.ik(&tool, phi, &near) else {
            continue;
        };
        let fk = arm.fk(&q);
        // The IK returns the nearest root where none is within the elbow's limits: keep exact
        // solutions only.
        let exact = (fk.tool.translation.vector - position).norm() < 1e-6
            && fk.tool.rotation.angle_to(&tool.rotation) < 1e-6;
        if !exact || !arm.within_limits(&q) {
            continue;
        }
        let m = margin(&q);
        let key = if m >= LIMIT_MARGIN_RAD {
            (true, outward * fk.elbow.y)
        } else {
            (false, m)
        };
        if best.as_ref().is_none_or(|(b, _)| key > *b) {
            best = Some((key, TargetPoint { tool, joints: q }));
        }
    }
    best.map(|(_, t)| t).ok_or_else(|| CellError {
        arm: side,
        pose: pose.to_string(),
        position_m: position.into(),
    })
}

/// One round's progress through the cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct PickPlaceRound {
    /// The picks [right, left] (0 = a, 1 = b, 2 = c).
    pub picks: [usize; 2],
    /// Each arm's stage.
    pub stage: [Stage; 2],
    /// Cycles left in a dwell.
    dwell_left: [usize; 2],
    /// An arm waiting above its place area for its turn (turn-taking planners only).
    pub waiting_turn: [bool; 2],
}

impl PickPlaceRound {
    /// A round of `picks`; with `take_turns`, where the picks conflict the left arm waits for
    /// its turn.
    pub fn new(cell: &PickPlaceCell, picks: [usize; 2], take_turns: bool) -> Self {
        let wait = take_turns && cell.conflicts(picks[0], picks[1]);
        Self {
            picks,
            stage: [Stage::Approach; 2],
            dwell_left: [0; 2],
            waiting_turn: [false, wait],
        }
    }

    /// Whether both arms are done.
    pub fn done(&self) -> bool {
        self.stage == [Stage::Done; 2]
    }

    /// One cycle's progress, given which arms are `reached` (within the tolerances of their
    /// current pose, or held there). Returns, per arm, the next target when it changes.
    pub fn advance(
        &mut self,
        cell: &PickPlaceCell,
        reached: [bool; 2],
    ) -> [Option<TargetPoint>; 2] {
        let mut next = [None; 2];
        for side in ArmSide::BOTH {
            let i = index(side);
            if self.waiting_turn[i] || !reached[i] {
                continue;
            }
            match self.stage[i] {
                Stage::Done => {}
                Stage::Suction | Stage::Release => {
                    self.dwell_left[i] = self.dwell_left[i].saturating_sub(1);
                    if self.dwell_left[i] == 0 {
                        self.stage[i] = self.stage[i].next();
                        next[i] = cell.pose(side, self.picks[i], self.stage[i]).copied();
                    }
                }
                pose => {
                    self.stage[i] = pose.next();
                    if self.stage[i].holds() {
                        self.dwell_left[i] = cell.dwell_cycles;
                    }
                    next[i] = cell.pose(side, self.picks[i], self.stage[i]).copied();
                }
            }
        }
        // The turn: once the other arm has lifted and is on its way to its place area.
        for (i, next) in next.iter_mut().enumerate() {
            if self.waiting_turn[i] && self.stage[1 - i] >= Stage::Carry {
                self.waiting_turn[i] = false;
                *next = cell
                    .pose(ArmSide::BOTH[i], self.picks[i], Stage::Approach)
                    .copied();
            }
        }
        next
    }
}
