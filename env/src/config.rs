//! `EnvConfig`: the `[env]` table of a config file — cycle, action scales, observation groups,
//! reward switches, Table 4 collision limits, curriculum schedule, round length, simulation mode.

use serde::{Deserialize, Serialize};

use crate::robot::DualArmRobot;

/// How the joints follow the IK solution each cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SimMode {
    /// The joints take the IK solution exactly each cycle (training default).
    #[default]
    Kinematic,
    /// A rapier multibody whose joint motors track the IK joint targets (like Gazebo's position
    /// controllers); the measured joints are what the next cycle starts from.
    Dynamic,
}

/// How `VecEnv` spreads its environments over threads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Parallelism {
    /// Rayon in `dynamic` mode, a plain loop in `kinematic` mode, where one step (≈ 4 µs) costs
    /// less than handing work to another thread (measured: README, speed table).
    #[default]
    Auto,
    /// Always one rayon task per environment.
    Always,
    /// Always a plain loop on the calling thread.
    Never,
}

/// What the safety layer does with a step whose IK solution leaves a joint's limits
/// (`env.joint_limit`); either way the cycle is a joint-limit event (−8).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum JointLimitResponse {
    /// The arm keeps its joints (SPEC §5's reading).
    #[default]
    Hold,
    /// Each joint outside its limits is set to the limit, the others move as the IK says, as a
    /// position controller saturates its commands: the arm slides along the limit instead of
    /// stopping. A held state does not change, so a deterministic policy held once stays held;
    /// measured closer to the paper's baseline rows too (README, calibration).
    Clamp,
}

/// How the safety layer uses the arm angle φ, the SRS arm's redundancy (`env.arm_angle`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ArmAngleResolution {
    /// The IK is solved at the commanded φ only (SPEC §5).
    #[default]
    Commanded,
    /// Where the IK solution at the commanded φ leaves a joint's limits or needs more than the
    /// joint-step limit, the IK is solved again at the other arm angles, nearest first (the
    /// whole turn), and the first solution that respects both is taken: the commanded tool pose
    /// with another φ, no event. Where none does, the nearest inside the limits (shortened: a
    /// singularity event), else the solution at the commanded φ (`env.joint_limit` applies).
    Search,
}

/// How far `arm_angle = "search"` looks from the commanded arm angle (rad), and its step. The
/// whole turn: against ±0.3 rad it removes 28 % of the shipped policy's joint-limit events
/// (Table 5: 12.8 → 9.2 % of tasks) and costs up to 628 IK solves (≈ 0.5 ms) on a cycle that no
/// arm angle resolves, except past joint 4's limits (skipped: no arm angle moves it);
/// docs/experiments.md, session 13.
pub const ARM_ANGLE_SEARCH_RAD: f64 = std::f64::consts::PI;
/// See [`ARM_ANGLE_SEARCH_RAD`].
pub const ARM_ANGLE_SEARCH_STEP_RAD: f64 = 0.01;

/// What the safety layer does with an arm whose step would bring one of its links closer than
/// its Table 4 limit (`env.self_collision`); either way the cycle is a self-collision event (−8).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SelfCollisionResponse {
    /// The arm keeps its joints (SPEC §5's reading).
    #[default]
    Hold,
    /// The joint step loses its components that would close the colliding pairs (projected on
    /// the pairs' distance gradients at the current joints, 2 mm short of the limits), so the arm
    /// slides along the obstacle as it slides along a joint limit with `joint_limit = "clamp"`;
    /// held only where the projected step still collides.
    Slide,
}

/// Which task sampler starts each round.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scenario {
    /// Eq. 25 with the curriculum's S (S = 1 in evaluation).
    #[default]
    Random,
    /// Random wrist positions from joints 1–4, one constant tool orientation (tool axis forward).
    FixedOrientation,
    /// Random tasks whose start and target tool points both lie in |y| ≤ `collision_prone_half_width_m`.
    CollisionProne,
    /// Beyond the paper: each arm starts on its target, which then moves along a smooth random
    /// path through eq. 25 configurations (`env.moving_target`) and stops
    /// ([`crate::moving_target`]).
    MovingTarget,
    /// Beyond the paper: the pick-and-place cell of the paper's Fig. 5 (`env.pick_place`), each
    /// arm given its pick and place poses one after another ([`crate::pick_place`]).
    PickPlace,
}

impl Scenario {
    /// The scenario's name as written in configs and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Scenario::Random => "random",
            Scenario::FixedOrientation => "fixed-orientation",
            Scenario::CollisionProne => "collision-prone",
            Scenario::MovingTarget => "moving-target",
            Scenario::PickPlace => "pick-place",
        }
    }
}

/// How T_vec's pos_vec scales the tool-to-target vector d = p_curr − p_tar
/// (`env.observation.pos_vec`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PosVecScale {
    /// d / (upper arm + forearm + end link), as S_curr's box (SPEC §5): a few centimetres from
    /// the target the input is ~0.01, too small for the networks to tell its direction.
    #[default]
    Box,
    /// d / (‖d‖ + 5 cm): the direction at full scale near the target (‖·‖ = 0.17 at 1 cm, 0.5 at
    /// 5 cm, 0.9 at 45 cm), still monotone in the distance.
    Softened,
}

/// The d of [`PosVecScale::Softened`] at which pos_vec has half its full length (m).
pub const POS_VEC_SOFTENING_M: f64 = 0.05;

/// How C_indx encodes a pair's gap g = d_curr − d_lim (`env.observation.c_indx_scale`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CIndxScale {
    /// Eq. 15: 1 − g, clamped to [0, 2]: 1 cm of gap moves the input by 0.01.
    #[default]
    Linear,
    /// 1 − g / (|g| + 5 cm) (eq. 15's index rewritten), in (0, 2), 1 at contact: 0.5 at 5 cm,
    /// 0.2 at 20 cm, so the last centimetres before a contact move it most.
    Softened,
}

/// The gap of [`CIndxScale::Softened`] at which the index is 0.5 (m).
pub const C_INDX_SOFTENING_M: f64 = 0.05;

/// How T_vec's quat_vec scales the first short-arc slerp step q1 − q_curr
/// (`env.observation.quat_vec`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum QuatVecScale {
    /// 5 · (q1 − q_curr) (SPEC §5): ‖·‖ ≈ 0.5 · quat distance, so 0.1 at the final orientation
    /// tolerance 0.2 and shrinking to nothing inside it.
    #[default]
    Step,
    /// (q1 − q_curr) / (‖q1 − q_curr‖ + 0.02): the direction at full scale near the target
    /// orientation (‖·‖ = 0.5 at quat distance 0.2, 0.33 at 0.1, 0.83 at 1.0), still monotone.
    Softened,
}

/// Which way quat_vec turns the tool (`env.observation.arc`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ArcChoice {
    /// Along the short arc; quat_rev along the long one (eqs. 12–13).
    #[default]
    Short,
    /// Not in the paper: as `short`, but the two swap where the straight tool path to the target
    /// along the short arc comes within 5° of joint 4's or joint 6's limits at every arm angle
    /// and the one along the long arc does not (`kinematics::PoseGeometry::margin_rad`,
    /// `observation::ARC_MARGIN_RAD`).
    Feasible,
}

/// The ‖q1 − q_curr‖ of [`QuatVecScale::Softened`] at which quat_vec has half its full length:
/// one tenth of the slerp arc, so a quat distance of about 0.2, the final orientation tolerance.
pub const QUAT_VEC_SOFTENING: f64 = 0.02;

/// Observation groups of Table 3 (each can be switched off for the Table 8 ablations) and the
/// scales of pos_vec and quat_vec.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObservationGroups {
    /// S_curr: tool position, quaternion, φ/π (8) (default: true).
    pub s_curr: bool,
    /// T_vec without quat_rev: pos_vec, quat_vec (7) (default: true).
    pub t_vec: bool,
    /// quat_rev, the long-arc slerp step (4); part of T_vec in Table 3 (default: true).
    pub quat_rev: bool,
    /// C_indx: the 15 link-collision indices (default: true).
    pub c_indx: bool,
    /// J_info: joint-limit indices, elbow and wrist points (13) (default: true).
    pub j_info: bool,
    /// R_lim: the working-reach index (1) (default: true).
    pub r_lim: bool,
    /// θ_tar: IK joints at the target with φ = 0 (7) (default: true).
    pub theta_tar: bool,
    /// pos_vec's scale: `box` or `softened` (default: box).
    pub pos_vec: PosVecScale,
    /// quat_vec's scale: `step` or `softened` (default: step).
    pub quat_vec: QuatVecScale,
    /// Which arc quat_vec follows: `short` or `feasible` (default: short).
    pub arc: ArcChoice,
    /// C_indx's encoding: `linear` (eq. 15) or `softened` (default: linear).
    pub c_indx_scale: CIndxScale,
}

impl Default for ObservationGroups {
    fn default() -> Self {
        Self {
            s_curr: true,
            t_vec: true,
            quat_rev: true,
            c_indx: true,
            j_info: true,
            r_lim: true,
            theta_tar: true,
            pos_vec: PosVecScale::Box,
            quat_vec: QuatVecScale::Step,
            arc: ArcChoice::Short,
            c_indx_scale: CIndxScale::Linear,
        }
    }
}

/// Reward switches and values (eqs. 20–24 and the sparse penalty).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardConfig {
    /// Keep the constant −1 of eq. 20 (default: true; off for the Table 8 ablation).
    pub constant_term: bool,
    /// Reward of a cycle with any event, replacing R_d (default: −8).
    pub event_penalty: f64,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self {
            constant_term: true,
            event_penalty: -8.0,
        }
    }
}

/// The progressive curriculum of §II-D-3, advanced once per completed round.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CurriculumConfig {
    /// Initial position tolerance (default: 0.08 m).
    pub pos_tolerance_start_m: f64,
    /// Final position tolerance (default: 0.01 m).
    pub pos_tolerance_final_m: f64,
    /// Initial quaternion-distance tolerance (default: 0.4).
    pub quat_tolerance_start: f64,
    /// Final quaternion-distance tolerance (default: 0.2).
    pub quat_tolerance_final: f64,
    /// Factor applied to both tolerances per completed round (default: 0.993).
    pub tolerance_decay: f64,
    /// Initial random range S of eq. 25 (default: 0.5).
    pub range_start: f64,
    /// Final S (default: 0.95).
    pub range_final: f64,
    /// Increment of S per completed round (default: 0.004).
    pub range_step: f64,
}

impl Default for CurriculumConfig {
    fn default() -> Self {
        Self {
            pos_tolerance_start_m: 0.08,
            pos_tolerance_final_m: 0.01,
            quat_tolerance_start: 0.4,
            quat_tolerance_final: 0.2,
            tolerance_decay: 0.993,
            range_start: 0.5,
            range_final: 0.95,
            range_step: 0.004,
        }
    }
}

/// Table 4: minimum distances (m) between this arm's {upper arm, forearm, end} (rows) and the
/// other side's {body, shoulder, upper arm, forearm, end} (columns).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CollisionLimits {
    /// Upper-arm row (default: [0.16, 0.16, 0.14, 0.14, 0.12]).
    pub upper_arm_m: [f64; 5],
    /// Forearm row (default: [0.16, 0.14, 0.14, 0.14, 0.12]).
    pub forearm_m: [f64; 5],
    /// End-link row (default: [0.14, 0.12, 0.12, 0.12, 0.10]).
    pub end_link_m: [f64; 5],
}

impl Default for CollisionLimits {
    fn default() -> Self {
        Self {
            upper_arm_m: [0.16, 0.16, 0.14, 0.14, 0.12],
            forearm_m: [0.16, 0.14, 0.14, 0.14, 0.12],
            end_link_m: [0.14, 0.12, 0.12, 0.12, 0.10],
        }
    }
}

impl CollisionLimits {
    /// The 15 limits in C_indx order (row-major: moving link, then the other side's link).
    pub fn as_array(&self) -> [f64; 15] {
        let mut out = [0.0; 15];
        out[0..5].copy_from_slice(&self.upper_arm_m);
        out[5..10].copy_from_slice(&self.forearm_m);
        out[10..15].copy_from_slice(&self.end_link_m);
        out
    }
}

/// The joint position controllers of `dynamic` mode: one PD servo per joint (rapier joint
/// motors, force-based, solved implicitly so the gains are stable at any sub-step), with
/// velocity feed-forward from the interpolated setpoint and model-based gravity feed-forward,
/// as on a stiff industrial position-controlled arm.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DynamicsConfig {
    /// Physics sub-steps per 8 ms cycle, also the servo ticks: 8 gives a 1 kHz servo rate
    /// (default: 8).
    pub substeps: usize,
    /// Position gain (N·m/rad) (default: 5000): a 10 N·m disturbance moves a joint by 2 mrad.
    pub motor_stiffness: f64,
    /// Velocity gain (N·m·s/rad) (default: 150): damping ratio ≈ 0.85 at the shoulder with the
    /// arm stretched out (~1.6 kg·m²; critical would be 2·√(5000·1.6) ≈ 180).
    pub motor_damping: f64,
    /// Motor torque limit (N·m) (default: 200), as on a 14 kg-payload-class arm's shoulder;
    /// holding the ~14 kg arm stretched out horizontally takes ~33 N·m.
    pub motor_max_torque: f64,
    /// Add each link's gravity torques as feed-forward, so the PD loop only corrects tracking
    /// errors (default: true).
    pub gravity_compensation: bool,
}

impl Default for DynamicsConfig {
    fn default() -> Self {
        Self {
            substeps: 8,
            motor_stiffness: 5000.0,
            motor_damping: 150.0,
            motor_max_torque: 200.0,
            gravity_compensation: true,
        }
    }
}

/// The `[env.moving_target]` table: how the `moving-target` scenario's targets move.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MovingTargetConfig {
    /// Largest speed of a target's position (default: 0.15 m/s).
    pub speed_m_s: f64,
    /// Largest rotation rate of a target's orientation (default: 0.5 rad/s).
    pub rate_rad_s: f64,
    /// How long the targets move before they stop (default: 3 s).
    pub duration_s: f64,
    /// How long after the stop both arms have to be within the tolerances (default: 2 s); the
    /// round's time limit is `duration_s + settle_s`.
    pub settle_s: f64,
    /// Share of the rounds of other scenarios (training) that are moving-target rounds instead
    /// (default: 0).
    pub share: f64,
}

impl Default for MovingTargetConfig {
    fn default() -> Self {
        Self {
            speed_m_s: 0.15,
            rate_rad_s: 0.5,
            duration_s: 3.0,
            settle_s: 2.0,
            share: 0.0,
        }
    }
}

impl MovingTargetConfig {
    /// Cycles the targets move (at least one).
    pub fn moving_cycles(&self, cycle_s: f64) -> usize {
        ((self.duration_s / cycle_s).round() as usize).max(1)
    }

    /// The round's time limit in cycles: moving plus settling.
    pub fn round_cycles(&self, cycle_s: f64) -> usize {
        self.moving_cycles(cycle_s) + ((self.settle_s / cycle_s).round() as usize).max(1)
    }
}

/// The `[env.pick_place]` table: the `pick-place` scenario's cell (the paper's Fig. 5), in the
/// robot's base frame, every pose with the tool pointing down.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PickPlaceConfig {
    /// The middle pick position b (m); a and c lie `pick_spacing_m` to its right (−y) and left
    /// (default: [0.32, 0, 0.76]).
    pub pick_center_m: [f64; 3],
    /// Spacing of the pick positions a, b, c (default: 0.15 m). The paper's two conditions
    /// (neighbouring picks at once, crossing picks not) hold from 0.14 m; at 0.14 m the
    /// side-by-side witnesses pass so close that joint-linear deadlocks in dynamic mode.
    pub pick_spacing_m: f64,
    /// Place area B of the left arm (m); area A of the right arm is its mirror image in y
    /// (default: [0.32, 0.40, 0.76]).
    pub place_left_m: [f64; 3],
    /// Height of the approach, lift and carry poses above the pick and place positions
    /// (default: 0.10 m).
    pub approach_height_m: f64,
    /// Time the tool stays at the pick (suction) and at the place (release) (default: 0.3 s).
    pub dwell_s: f64,
    /// The round's time limit (default: 12 s).
    pub time_limit_s: f64,
    /// Share of the rounds of other scenarios (training) that are pick-place rounds of this
    /// cell instead (default: 0); with `moving_target.share`, the two shares sum to at most 1.
    pub share: f64,
}

impl Default for PickPlaceConfig {
    fn default() -> Self {
        Self {
            pick_center_m: [0.32, 0.0, 0.76],
            pick_spacing_m: 0.15,
            place_left_m: [0.32, 0.40, 0.76],
            approach_height_m: 0.10,
            dwell_s: 0.3,
            time_limit_s: 12.0,
            share: 0.0,
        }
    }
}

impl PickPlaceConfig {
    /// Cycles of one dwell (at least one).
    pub fn dwell_cycles(&self, cycle_s: f64) -> usize {
        ((self.dwell_s / cycle_s).round() as usize).max(1)
    }

    /// The round's time limit in cycles.
    pub fn round_cycles(&self, cycle_s: f64) -> usize {
        ((self.time_limit_s / cycle_s).round() as usize).max(1)
    }
}

/// The `[env]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnvConfig {
    /// Control cycle (default: 0.008 s).
    pub cycle_s: f64,
    /// Tool displacement per unit action per cycle (default: 1/300 m).
    pub action_pos_scale_m: f64,
    /// Quaternion change per unit action per cycle (default: 1/100).
    pub action_quat_scale: f64,
    /// Arm-angle change per unit action per cycle, in units of π rad (default: 1/100).
    pub action_arm_angle_scale: f64,
    /// Joint speed above which the singularity clamp acts (default: π rad/s, the paper's text).
    pub max_joint_speed_rad_s: f64,
    /// Per-joint weights of the singularity clamp: where some joint's weighted step
    /// w_k·|Δθ_k| would exceed `max_joint_speed_rad_s · cycle_s`, the whole joint step is scaled
    /// down (its direction kept) until none does (default: [1; 7], the paper's text). The authors'
    /// code weights joints 2, 4 and 6 ×3 and allows 0.33 rad per cycle (41.25 rad/s).
    pub joint_speed_weights: [f64; 7],
    /// What a step that leaves a joint's limits does: `hold` or `clamp` (default: hold).
    pub joint_limit: JointLimitResponse,
    /// Whether the safety layer may change φ for a step's joint limits and joint speed:
    /// `commanded` or `search` (default: commanded).
    pub arm_angle: ArmAngleResolution,
    /// What a step into self-collision does: `hold` or `slide` (default: hold).
    pub self_collision: SelfCollisionResponse,
    /// Cycles after which a round is truncated for both arms (default: 1000).
    pub max_steps: usize,
    /// Half width of the collision-prone zone |y| ≤ w (default: 0.20 m).
    pub collision_prone_half_width_m: f64,
    /// Share of a `random` run's training rounds drawn from the collision-prone sampler instead
    /// (default: 0); with `moving_target.share` and `pick_place.share`, at most 1 in all.
    pub collision_prone_share: f64,
    /// The `moving-target` scenario's target paths.
    pub moving_target: MovingTargetConfig,
    /// The `pick-place` scenario's cell.
    pub pick_place: PickPlaceConfig,
    /// Per-joint [min, max] (degrees) from which eq. 25 draws start and target joints, for
    /// both arms, in place of the joint limits (default: none, the limits). The authors' code
    /// draws from narrower training ranges than its limits, with joint 3 fixed at 0.
    pub task_joint_ranges_deg: Option<[[f64; 2]; 7]>,
    /// Task sampler (default: random).
    pub scenario: Scenario,
    /// Kinematic or dynamic joints (default: kinematic).
    pub mode: SimMode,
    /// Parallel environments, each with its own seed and buffer (default: 4).
    pub num_envs: usize,
    /// Threads for the environments: auto, always or never (default: auto). Results are the same
    /// either way; only the speed differs.
    pub parallel: Parallelism,
    /// Observation groups switched on (default: all).
    pub observation: ObservationGroups,
    /// Reward switches (default: paper).
    pub reward: RewardConfig,
    /// Curriculum schedule (default: paper).
    pub curriculum: CurriculumConfig,
    /// Table 4 limits (default: paper).
    pub collision_limits: CollisionLimits,
    /// Motor gains for `dynamic` mode.
    pub dynamics: DynamicsConfig,
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self {
            cycle_s: 0.008,
            action_pos_scale_m: 1.0 / 300.0,
            action_quat_scale: 1.0 / 100.0,
            action_arm_angle_scale: 1.0 / 100.0,
            max_joint_speed_rad_s: std::f64::consts::PI,
            joint_speed_weights: [1.0; 7],
            joint_limit: JointLimitResponse::Hold,
            arm_angle: ArmAngleResolution::Commanded,
            self_collision: SelfCollisionResponse::Hold,
            max_steps: 1000,
            collision_prone_half_width_m: 0.20,
            collision_prone_share: 0.0,
            moving_target: MovingTargetConfig::default(),
            pick_place: PickPlaceConfig::default(),
            task_joint_ranges_deg: None,
            scenario: Scenario::Random,
            mode: SimMode::Kinematic,
            num_envs: 4,
            parallel: Parallelism::Auto,
            observation: ObservationGroups::default(),
            reward: RewardConfig::default(),
            curriculum: CurriculumConfig::default(),
            collision_limits: CollisionLimits::default(),
            dynamics: DynamicsConfig::default(),
        }
    }
}

/// A config value outside its allowed range: the key (dotted path under `env`) and the value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("env.{key} = {value}: {reason}")]
pub struct ConfigValueError {
    /// Dotted key, e.g. `curriculum.tolerance_decay`.
    pub key: String,
    /// The offending value as written.
    pub value: String,
    /// What the value must be.
    pub reason: &'static str,
}

fn check(
    ok: bool,
    key: &str,
    value: impl ToString,
    reason: &'static str,
) -> Result<(), ConfigValueError> {
    if ok {
        Ok(())
    } else {
        Err(ConfigValueError {
            key: key.to_string(),
            value: value.to_string(),
            reason,
        })
    }
}

fn positive(key: &str, v: f64) -> Result<(), ConfigValueError> {
    check(v.is_finite() && v > 0.0, key, v, "must be finite and > 0")
}

impl EnvConfig {
    /// `task_joint_ranges_deg` in radians.
    pub fn task_joint_ranges_rad(&self) -> Option<[[f64; 2]; 7]> {
        self.task_joint_ranges_deg
            .map(|r| r.map(|[lo, hi]| [lo.to_radians(), hi.to_radians()]))
    }

    /// The checks that need the robot: `task_joint_ranges_deg` inside each arm's joint limits
    /// (a continuous joint's range is one turn, ±180°).
    pub fn validate_for_robot(&self, robot: &DualArmRobot) -> Result<(), ConfigValueError> {
        let Some(ranges) = self.task_joint_ranges_rad() else {
            return Ok(());
        };
        for arm in [&robot.right, &robot.left] {
            let lim = arm.limits();
            // 1e-9 rad: degrees written with the limits' own rounding.
            let inside = (0..7).all(|i| {
                ranges[i][0] >= lim.lower_rad[i] - 1e-9 && ranges[i][1] <= lim.upper_rad[i] + 1e-9
            });
            check(
                inside,
                "task_joint_ranges_deg",
                format!("{:?}", self.task_joint_ranges_deg.unwrap_or_default()),
                "every [min, max] must lie inside the robot's joint limits (±180° for continuous joints)",
            )?;
        }
        Ok(())
    }

    /// Checks every range; the error names the key and value.
    pub fn validate(&self) -> Result<(), ConfigValueError> {
        positive("cycle_s", self.cycle_s)?;
        positive("action_pos_scale_m", self.action_pos_scale_m)?;
        positive("action_quat_scale", self.action_quat_scale)?;
        positive("action_arm_angle_scale", self.action_arm_angle_scale)?;
        positive("max_joint_speed_rad_s", self.max_joint_speed_rad_s)?;
        for w in self.joint_speed_weights {
            check(
                w.is_finite() && w > 0.0,
                "joint_speed_weights",
                format!("{:?}", self.joint_speed_weights),
                "every weight must be finite and > 0",
            )?;
        }
        check(
            self.max_steps >= 1,
            "max_steps",
            self.max_steps,
            "must be ≥ 1",
        )?;
        positive(
            "collision_prone_half_width_m",
            self.collision_prone_half_width_m,
        )?;
        let m = &self.moving_target;
        positive("moving_target.speed_m_s", m.speed_m_s)?;
        positive("moving_target.rate_rad_s", m.rate_rad_s)?;
        positive("moving_target.duration_s", m.duration_s)?;
        positive("moving_target.settle_s", m.settle_s)?;
        check(
            (0.0..=1.0).contains(&m.share),
            "moving_target.share",
            m.share,
            "must be in [0, 1]",
        )?;
        let p = &self.pick_place;
        for (key, v) in [
            ("pick_place.pick_center_m", &p.pick_center_m),
            ("pick_place.place_left_m", &p.place_left_m),
        ] {
            check(
                v.iter().all(|x| x.is_finite()),
                key,
                format!("{v:?}"),
                "must be finite",
            )?;
        }
        positive("pick_place.pick_spacing_m", p.pick_spacing_m)?;
        positive("pick_place.approach_height_m", p.approach_height_m)?;
        positive("pick_place.dwell_s", p.dwell_s)?;
        positive("pick_place.time_limit_s", p.time_limit_s)?;
        check(
            (0.0..=1.0).contains(&p.share) && p.share + m.share <= 1.0,
            "pick_place.share",
            p.share,
            "must be in [0, 1] and sum with moving_target.share to at most 1",
        )?;
        check(
            (0.0..=1.0).contains(&self.collision_prone_share)
                && self.collision_prone_share + p.share + m.share <= 1.0,
            "collision_prone_share",
            self.collision_prone_share,
            "must be in [0, 1] and sum with moving_target.share and pick_place.share to at most 1",
        )?;
        check(self.num_envs >= 1, "num_envs", self.num_envs, "must be ≥ 1")?;
        if let Some(ranges) = &self.task_joint_ranges_deg {
            check(
                ranges
                    .iter()
                    .all(|[lo, hi]| lo.is_finite() && hi.is_finite() && lo <= hi),
                "task_joint_ranges_deg",
                format!("{ranges:?}"),
                "every [min, max] must be finite with min ≤ max",
            )?;
        }
        check(
            self.reward.event_penalty.is_finite(),
            "reward.event_penalty",
            self.reward.event_penalty,
            "must be finite",
        )?;
        let c = &self.curriculum;
        positive("curriculum.pos_tolerance_start_m", c.pos_tolerance_start_m)?;
        positive("curriculum.pos_tolerance_final_m", c.pos_tolerance_final_m)?;
        check(
            c.pos_tolerance_final_m <= c.pos_tolerance_start_m,
            "curriculum.pos_tolerance_final_m",
            c.pos_tolerance_final_m,
            "must be ≤ pos_tolerance_start_m",
        )?;
        positive("curriculum.quat_tolerance_start", c.quat_tolerance_start)?;
        positive("curriculum.quat_tolerance_final", c.quat_tolerance_final)?;
        check(
            c.quat_tolerance_final <= c.quat_tolerance_start,
            "curriculum.quat_tolerance_final",
            c.quat_tolerance_final,
            "must be ≤ quat_tolerance_start",
        )?;
        check(
            c.tolerance_decay > 0.0 && c.tolerance_decay <= 1.0,
            "curriculum.tolerance_decay",
            c.tolerance_decay,
            "must be in (0, 1]",
        )?;
        check(
            c.range_start > 0.0 && c.range_start <= 1.0,
            "curriculum.range_start",
            c.range_start,
            "must be in (0, 1]",
        )?;
        check(
            c.range_final >= c.range_start && c.range_final <= 1.0,
            "curriculum.range_final",
            c.range_final,
            "must be in [range_start, 1]",
        )?;
        check(
            c.range_step.is_finite() && c.range_step >= 0.0,
            "curriculum.range_step",
            c.range_step,
            "must be ≥ 0",
        )?;
        for (name, row) in [
            ("upper_arm_m", &self.collision_limits.upper_arm_m),
            ("forearm_m", &self.collision_limits.forearm_m),
            ("end_link_m", &self.collision_limits.end_link_m),
        ] {
            for v in row {
                check(
                    v.is_finite() && *v >= 0.0,
                    &format!("collision_limits.{name}"),
                    format!("{row:?}"),
                    "every limit must be finite and ≥ 0",
                )?;
            }
        }
        let d = &self.dynamics;
        check(
            d.substeps >= 1,
            "dynamics.substeps",
            d.substeps,
            "must be ≥ 1",
        )?;
        positive("dynamics.motor_stiffness", d.motor_stiffness)?;
        check(
            d.motor_damping.is_finite() && d.motor_damping >= 0.0,
            "dynamics.motor_damping",
            d.motor_damping,
            "must be ≥ 0",
        )?;
        positive("dynamics.motor_max_torque", d.motor_max_torque)?;
        Ok(())
    }

    /// The largest weighted joint step per cycle before the singularity clamp acts (rad).
    pub fn max_joint_step_rad(&self) -> f64 {
        self.max_joint_speed_rad_s * self.cycle_s
    }

    /// The largest step per cycle of the joint-space planners' fastest joint (rad): the paper's
    /// π rad/s, or less where the singularity clamp is tighter for some joint, so that the
    /// baselines move at the same pace whichever clamp the environment uses and never trip it.
    pub fn planner_joint_step_rad(&self) -> f64 {
        let heaviest = self.joint_speed_weights.iter().copied().fold(0.0, f64::max);
        (std::f64::consts::PI * self.cycle_s).min(self.max_joint_step_rad() / heaviest)
    }
}
