//! `Planner`: the real-time API for a user's 125 Hz loop. Load a bundle once, then every cycle
//! give both arms' measured joints and targets and get both arms' next joint targets with the
//! status the environment reports.
//!
//! Each cycle runs the training code paths, not copies: a `DualArmEnv` (kinematic mode) is set
//! to the measured joints and targets ([`DualArmEnv::set_measured_state`]), which computes the
//! observations by FK and capsule distances; both policies act deterministically (tanh(mean),
//! [`NativePolicy`], no autodiff); [`DualArmEnv::step`] applies the actions through IK and the
//! safety layer (reach, joint limit, singularity clamp, self-collision). Nothing is allocated per
//! call after construction.
//!
//! θ_tar (the observation group of IK joints at the target with φ = 0) is in training the φ = 0
//! solution nearest the drawn target joints. At run time it is computed once per target (when
//! the target first appears or changes), nearest [`ToolTarget::near_joints_rad`] if given (e.g.
//! the configuration a task planner chose for the target), else nearest the measured joints of
//! that cycle.
//!
//! "Reached": an arm whose measured tool is within the manifest tolerances of its target is held
//! (its joint target is its measured joints; its policy does not run), as training holds a reached
//! arm; `ArmOutput::reached` says whether the arm is within tolerance after this cycle's move.
//!
//! Held escape ([`Planner::set_held_escape`], off by default): an arm that the safety layer held
//! in the last cycle (`ArmOutput::held`) acts uniformly at random with a probability instead of
//! repeating the policy's rejected action — the evaluation's `--held-escape`, draw for draw.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use dual_arm_env::config::{EnvConfig, SimMode};
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::{DualArmEnv, Events, MeasuredArm, target_joints_phi0};
use dual_arm_env::observation::{FULL_OBS_DIM, ObservationSpec};
use dual_arm_env::{ArmSide, DualArmRobot};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::DeployError;
use super::error::io;
use super::manifest::{ArmFiles, MANIFEST_FILE, Manifest, sha256_hex};
use super::native_policy::NativePolicy;
use super::weights::{from_safetensors, layer_shapes};
use crate::random_action::random_action_with_probability;
use crate::sac::PolicyNetwork;

/// A target tool pose of one arm (world frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ToolTarget {
    /// Tool point position (m).
    pub position_m: [f64; 3],
    /// Tool orientation as a unit quaternion [w, x, y, z] (norm within 1e-3 of 1; normalised).
    pub quat_wxyz: [f64; 4],
    /// Joints near which θ_tar is chosen (see the module doc); `None`: the measured joints when
    /// this target first appears.
    pub near_joints_rad: Option<[f64; 7]>,
}

impl ToolTarget {
    /// A target pose without a joint hint.
    pub fn new(position_m: [f64; 3], quat_wxyz: [f64; 4]) -> Self {
        Self {
            position_m,
            quat_wxyz,
            near_joints_rad: None,
        }
    }

    /// The target as an isometry (what the environment works with).
    pub fn from_isometry(pose: &Isometry3<f64>) -> Self {
        let q = pose.rotation;
        Self::new(pose.translation.vector.into(), [q.w, q.i, q.j, q.k])
    }
}

/// One arm's result of a cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmOutput {
    /// The joint targets to send to the arm's joint controllers this cycle (rad).
    pub joint_targets_rad: [f64; 7],
    /// The action applied: the policy's tanh(mean) (zeros when the arm was held as reached),
    /// or the held escape's random one.
    pub action: [f32; 8],
    /// The safety layer held the arm this cycle: every step it tried was rejected, its joint
    /// target is its measured joints.
    pub held: bool,
    /// The policy ran this cycle (the arm was not yet within tolerance).
    pub active: bool,
    /// Within the tolerances of the target after this cycle's move.
    pub reached: bool,
    /// The safety layer's interventions this cycle.
    pub events: Events,
    /// The 15 collision indices after the move (c_i > 1: closer than the Table 4 limit).
    pub collision_indices: [f64; 15],
    /// Tool position error after the move (m).
    pub pos_error_m: f64,
    /// Tool orientation error after the move (quaternion distance).
    pub quat_error: f64,
}

/// Both arms' results of a cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlannerOutput {
    /// Right arm.
    pub right: ArmOutput,
    /// Left arm.
    pub left: ArmOutput,
}

impl PlannerOutput {
    /// One arm's result.
    pub fn arm(&self, side: ArmSide) -> &ArmOutput {
        match side {
            ArmSide::Right => &self.right,
            ArmSide::Left => &self.left,
        }
    }
}

/// The cached target of one arm and its θ_tar.
#[derive(Clone, Copy, Debug)]
struct TargetCache {
    given: ToolTarget,
    pose: Isometry3<f64>,
    theta_tar: [f64; 7],
}

/// The learned dual-arm planner of a bundle.
pub struct Planner {
    manifest: Manifest,
    bundle: PathBuf,
    env: DualArmEnv,
    tolerances: Curriculum,
    policies: [NativePolicy; 2],
    targets: [Option<TargetCache>; 2],
    observations: [[f32; FULL_OBS_DIM]; 2],
    started: bool,
    /// Held escape: probability and its RNG.
    escape: Option<(f64, ChaCha8Rng)>,
    /// Per arm: held by the safety layer in the last cycle (not: held as reached).
    last_safety_held: [bool; 2],
}

fn check_file_hash(
    path: &Path,
    bytes: &[u8],
    expected: &str,
    field: &'static str,
    hint: &'static str,
) -> Result<(), DeployError> {
    let actual = sha256_hex(bytes);
    if actual != expected {
        return Err(DeployError::HashMismatch {
            path: path.to_path_buf(),
            field,
            expected: expected.to_string(),
            actual,
            hint,
        });
    }
    Ok(())
}

fn finite(field: &'static str, values: &[f64]) -> Result<(), DeployError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(DeployError::Input {
            field,
            index,
            value: values[index],
            reason: "must be finite",
        }),
        None => Ok(()),
    }
}

impl Planner {
    /// Loads a bundle written by `export`: manifest (format and version), the URDF and role map
    /// (checked against the manifest's hashes: a URDF other than the trained-with one is refused),
    /// both weight files (every tensor's shape checked against the manifest, then its hash).
    pub fn load(bundle: impl AsRef<Path>) -> Result<Self, DeployError> {
        let bundle = bundle.as_ref();
        let manifest_path = bundle.join(MANIFEST_FILE);
        let manifest = Manifest::read(&manifest_path)?;
        let manifest_err = |field: &str, message: String| DeployError::Manifest {
            path: manifest_path.clone(),
            field: field.to_string(),
            message,
        };

        let r = &manifest.robot;
        let urdf_path = bundle.join(&r.urdf);
        let urdf = std::fs::read(&urdf_path).map_err(io(&urdf_path))?;
        check_file_hash(
            &urdf_path,
            &urdf,
            &r.urdf_sha256,
            "robot.urdf_sha256",
            ": this is not the URDF the policies were trained with",
        )?;
        let role_map_path = bundle.join(&r.role_map);
        let role_map = std::fs::read(&role_map_path).map_err(io(&role_map_path))?;
        check_file_hash(
            &role_map_path,
            &role_map,
            &r.role_map_sha256,
            "robot.role_map_sha256",
            ": this is not the role map the policies were trained with",
        )?;
        let robot = DualArmRobot::load(&role_map_path).map_err(|e| DeployError::Robot {
            path: role_map_path.clone(),
            source: Box::new(e),
        })?;
        if robot.urdf_path.canonicalize().ok() != urdf_path.canonicalize().ok() {
            return Err(manifest_err(
                "robot.role_map",
                format!(
                    "the role map names {}, not the bundle's URDF {}",
                    robot.urdf_path.display(),
                    urdf_path.display()
                ),
            ));
        }
        if robot.name != r.name {
            return Err(manifest_err(
                "robot.name",
                format!("is {:?}, the URDF's robot is {:?}", r.name, robot.name),
            ));
        }

        let config = &manifest.training_config;
        let spec = ObservationSpec::new(config.env.observation);
        let o = &manifest.observation;
        if o.groups != spec.groups || o.dim != spec.dim() || o.slots != spec.slots {
            return Err(manifest_err(
                "observation",
                format!(
                    "layout ({} slots) differs from what this build computes for the training \
                     config's env.observation ({} slots): exported by another version?",
                    o.slots.len(),
                    spec.dim()
                ),
            ));
        }
        let sizes = PolicyNetwork::mlp_config(&config.sac).layer_sizes();
        if manifest.policy.layers != layer_shapes(&sizes) {
            return Err(manifest_err(
                "policy.layers",
                format!("do not match the training config's sac network shape {sizes:?}"),
            ));
        }
        if manifest.action.dim != 8 {
            return Err(manifest_err(
                "action.dim",
                format!("is {}, the environment takes 8", manifest.action.dim),
            ));
        }
        let load_policy = |files: &ArmFiles, field: &'static str| {
            let path = bundle.join(&files.weights);
            let bytes = std::fs::read(&path).map_err(io(&path))?;
            let layers = from_safetensors(&bytes, &manifest.policy.layers, &path)?;
            check_file_hash(
                &path,
                &bytes,
                &files.weights_sha256,
                field,
                ": corrupt or modified weights",
            )?;
            Ok::<_, DeployError>(NativePolicy::from_weights(
                &layers,
                manifest.policy.leaky_relu_slope,
            ))
        };
        let policies = [
            load_policy(&manifest.policy.right, "policy.right.weights_sha256")?,
            load_policy(&manifest.policy.left, "policy.left.weights_sha256")?,
        ];

        let t = manifest.tolerances;
        if !(t.pos_m.is_finite() && t.pos_m > 0.0 && t.quat.is_finite() && t.quat > 0.0) {
            return Err(manifest_err(
                "tolerances",
                format!("{t:?}: must be finite and > 0"),
            ));
        }
        let mut tolerances = Curriculum::final_values(config.env.curriculum);
        tolerances.pos_tolerance_m = t.pos_m;
        tolerances.quat_tolerance = t.quat;
        // No rounds in deployment: kinematic (the robot is the dynamics), never truncated.
        let env_config = EnvConfig {
            mode: SimMode::Kinematic,
            max_steps: usize::MAX,
            ..config.env.clone()
        };
        let env = DualArmEnv::new(
            Arc::new(robot),
            &env_config,
            0,
            config.env.curriculum.range_start,
        )?;
        Ok(Self {
            bundle: bundle.to_path_buf(),
            manifest,
            env,
            tolerances,
            policies,
            targets: [None; 2],
            observations: [[0.0; FULL_OBS_DIM]; 2],
            started: false,
            escape: None,
            last_safety_held: [false; 2],
        })
    }

    /// The bundle's manifest.
    pub fn manifest(&self) -> &Manifest {
        &self.manifest
    }

    /// The bundle directory.
    pub fn bundle(&self) -> &Path {
        &self.bundle
    }

    /// The robot.
    pub fn robot(&self) -> &DualArmRobot {
        self.env.robot()
    }

    /// The control cycle the policies were trained for (s).
    pub fn cycle_s(&self) -> f64 {
        self.manifest.cycle_s
    }

    /// The observation one arm's policy read in the last cycle.
    pub fn last_observation(&self, side: ArmSide) -> &[f32] {
        &self.observations[side as usize][..self.env.spec().dim()]
    }

    /// Forgets the cached targets and the quaternion sign history (call after the robot was
    /// moved by something else, e.g. at the start of a new motion).
    pub fn reset(&mut self) {
        self.targets = [None; 2];
        self.started = false;
        self.last_safety_held = [false; 2];
    }

    /// Held escape: from the next cycle on, an arm that the safety layer held in its last cycle
    /// acts uniformly at random with `probability` (0 switches it off), drawn from a ChaCha8
    /// stream seeded with `seed`. Every random action goes through the same safety layer, so it
    /// moves the arm only where a step is allowed (what it gains in evaluation: README, Results).
    ///
    /// # Errors
    /// [`DeployError::Input`] (field `held_escape`) unless `probability` is in [0, 1].
    pub fn set_held_escape(&mut self, probability: f64, seed: u64) -> Result<(), DeployError> {
        if !(0.0..=1.0).contains(&probability) {
            return Err(DeployError::Input {
                field: "held_escape",
                index: 0,
                value: probability,
                reason: "is a probability: must be in [0, 1]",
            });
        }
        self.escape = (probability > 0.0).then(|| (probability, ChaCha8Rng::seed_from_u64(seed)));
        Ok(())
    }

    fn validate(joints: [&[f64; 7]; 2], targets: [&ToolTarget; 2]) -> Result<(), DeployError> {
        finite("joints_right", joints[0])?;
        finite("joints_left", joints[1])?;
        let fields = [
            (
                "target_right.position_m",
                "target_right.quat_wxyz",
                "target_right.near_joints_rad",
            ),
            (
                "target_left.position_m",
                "target_left.quat_wxyz",
                "target_left.near_joints_rad",
            ),
        ];
        for (t, (pos, quat, near)) in targets.iter().zip(fields) {
            finite(pos, &t.position_m)?;
            finite(quat, &t.quat_wxyz)?;
            let norm = t.quat_wxyz.iter().map(|c| c * c).sum::<f64>().sqrt();
            if (norm - 1.0).abs() > 1e-3 {
                return Err(DeployError::Input {
                    field: quat,
                    index: 0,
                    value: norm,
                    reason: "is the quaternion's norm: must be a unit quaternion [w, x, y, z] \
                             (norm within 1e-3 of 1)",
                });
            }
            if let Some(n) = &t.near_joints_rad {
                finite(near, n)?;
            }
        }
        Ok(())
    }

    /// One control cycle: both arms' measured joints (rad, URDF joint order of the role map)
    /// and targets → both arms' next joint targets and status. Allocates nothing.
    ///
    /// # Errors
    /// [`DeployError::Input`] naming the field for NaN/infinite joints or targets or a
    /// non-unit quaternion; [`DeployError::NonFiniteAction`] if a policy outputs NaN. The planner
    /// is unchanged on error.
    pub fn step(
        &mut self,
        joints_right: &[f64; 7],
        joints_left: &[f64; 7],
        target_right: &ToolTarget,
        target_left: &ToolTarget,
    ) -> Result<PlannerOutput, DeployError> {
        let joints = [joints_right, joints_left];
        let targets = [target_right, target_left];
        Self::validate(joints, targets)?;
        let mut measured = [MeasuredArm {
            joints_rad: *joints_right,
            target_tool: Isometry3::identity(),
            target_joints_phi0: [0.0; 7],
        }; 2];
        let mut caches = self.targets;
        for (i, side) in ArmSide::BOTH.into_iter().enumerate() {
            let given = *targets[i];
            let cache = match caches[i] {
                Some(c) if c.given == given => c,
                _ => {
                    let [x, y, z] = given.position_m;
                    let [w, qx, qy, qz] = given.quat_wxyz;
                    let pose = Isometry3::from_parts(
                        Translation3::from(Vector3::new(x, y, z)),
                        UnitQuaternion::from_quaternion(Quaternion::new(w, qx, qy, qz)),
                    );
                    let arm = self.env.robot().arm(side);
                    let near = given.near_joints_rad.unwrap_or(*joints[i]);
                    let theta_tar = target_joints_phi0(arm, &pose, &near);
                    TargetCache {
                        given,
                        pose,
                        theta_tar,
                    }
                }
            };
            caches[i] = Some(cache);
            measured[i] = MeasuredArm {
                joints_rad: *joints[i],
                target_tool: cache.pose,
                target_joints_phi0: cache.theta_tar,
            };
        }
        // Arms already within tolerance are held as reached: their policy does not run.
        let reached_before =
            self.env
                .set_measured_state(&measured, self.started, &self.tolerances)?;
        let mut actions = [[0.0f32; 8]; 2];
        let dim = self.env.spec().dim();
        for (i, side) in ArmSide::BOTH.into_iter().enumerate() {
            self.observations[i][..dim].copy_from_slice(self.env.observation(side));
            if !reached_before[i] {
                self.policies[i].mean_action_into(&self.observations[i][..dim], &mut actions[i]);
                if actions[i].iter().any(|a| !a.is_finite()) {
                    return Err(DeployError::NonFiniteAction { side });
                }
            }
        }
        // Drawn from a copy, kept only if the cycle succeeds: the planner is unchanged on error.
        let mut escape = self.escape.clone();
        if let Some((probability, rng)) = &mut escape {
            for (i, action) in actions.iter_mut().enumerate() {
                // Only an arm the safety layer held last cycle escapes; one within tolerance
                // now is held as reached whatever its action.
                if self.last_safety_held[i] && !reached_before[i] {
                    random_action_with_probability(*probability, rng, action);
                }
            }
        }
        let result = self.env.step(&actions, &self.tolerances)?;
        self.targets = caches;
        self.started = true;
        self.escape = escape;
        self.last_safety_held = [result.right.held, result.left.held];
        let arm = |i: usize, side: ArmSide| {
            let s = result.arm(side);
            ArmOutput {
                joint_targets_rad: *self.env.joints(side),
                action: actions[i],
                held: s.held,
                active: s.active,
                reached: self.env.reached(side),
                events: s.events,
                collision_indices: s.collision_indices,
                pos_error_m: s.pos_error_m,
                quat_error: s.quat_error,
            }
        };
        Ok(PlannerOutput {
            right: arm(0, ArmSide::Right),
            left: arm(1, ArmSide::Left),
        })
    }
}
