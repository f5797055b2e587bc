//! `RobotWorld`: the robot in a rapier world (Z-up, gravity set explicitly) — one multibody
//! tree (torso root, two 7-joint chains) with the role capsules as colliders.
//!
//! Used two ways: in `dynamic` mode the joint motors track the IK joint targets each 8 ms
//! cycle, like the paper's Gazebo position controllers, and the measured joints feed the next
//! cycle; in any mode `set_joints` puts the bodies at given joints so that rapier/parry can be
//! queried (the env's hot path uses parry's segment query directly on our FK capsules, which is
//! the same geometry, much cheaper than a broad phase).
//!
//! Every collider is a sensor: they give mass and answer distance queries but exert no contact
//! forces, since the safety layer refuses colliding moves before they happen (as the paper's
//! controller does). Solid colliders made the simulation diverge within two physics steps:
//! neighbouring link capsules overlap at the joints by construction (and the upper arms touch
//! the torso capsule), and the resulting contact impulses inside one multibody blew the joint
//! values up to 1e150.

use nalgebra::{Isometry3, Rotation3, Unit, Vector3};
use rapier3d_f64::prelude::*;

use crate::config::DynamicsConfig;
use crate::robot::{ArmModel, DualArmRobot};

/// Standard gravity, −z (URDF is Z-up; rapier's own default is −y).
pub const GRAVITY_M_S2: f64 = -9.81;
/// Density of the link capsules, giving 12 kg of capsules per arm for the default robot (kg/m³).
pub const LINK_DENSITY_KG_M3: f64 = 1000.0;
/// Mass of a ball added at every link's joint so links without a capsule (between coincident
/// joints) have inertia (kg).
pub const LINK_JOINT_MASS_KG: f64 = 0.3;
/// Radius of that ball (m).
pub const LINK_JOINT_BALL_RADIUS_M: f64 = 0.04;

/// Errors of the rapier world.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WorldError {
    /// rapier refused a joint (it would close a loop).
    #[error("rapier refused the multibody joint {joint}")]
    JointRefused {
        /// The URDF joint name.
        joint: String,
    },
    /// The simulation produced a non-finite joint value.
    #[error("the dynamic simulation diverged: joint {joint} = {value}")]
    Diverged {
        /// The URDF joint name.
        joint: String,
        /// The value read back.
        value: f64,
    },
}

fn vec(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

fn pose(iso: &Isometry3<f64>) -> Pose {
    let q = iso.rotation;
    Pose::from_parts(
        vec(&iso.translation.vector),
        Rotation::from_xyzw(q.i, q.j, q.k, q.w),
    )
}

/// Rotation taking the x axis to `axis`, so that rapier's revolute `AngX` turns about it.
fn align_x_to(axis: &Unit<Vector3<f64>>) -> Isometry3<f64> {
    let rot = Rotation3::rotation_between(&Vector3::x(), axis).unwrap_or_else(|| {
        // axis = −x: a half turn about z.
        Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
    });
    Isometry3::from_parts(nalgebra::Translation3::identity(), rot.into())
}

/// One arm's handles in the world.
#[derive(Clone, Debug)]
struct ArmHandles {
    names: [String; 7],
    joints: [MultibodyJointHandle; 7],
    bodies: [RigidBodyHandle; 7],
    /// Colliders of the role capsules, in `LinkRole::ALL` order.
    capsules: [ColliderHandle; 4],
}

/// The robot as a rapier multibody.
pub struct RobotWorld {
    world: PhysicsWorld,
    arms: [ArmHandles; 2],
    body_collider: ColliderHandle,
    dynamics: DynamicsConfig,
    cycle_s: f64,
    targets: [[f64; 7]; 2],
    displacement: Vec<f64>,
}

/// The dynamic-mode world: see [`RobotWorld`].
pub type DynamicWorld = RobotWorld;

impl RobotWorld {
    /// Builds the world at zero joints.
    pub fn new(
        robot: &DualArmRobot,
        dynamics: &DynamicsConfig,
        cycle_s: f64,
    ) -> Result<Self, WorldError> {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, GRAVITY_M_S2);
        world.integration_parameters.dt = cycle_s / dynamics.substeps as f64;

        let torso = world.bodies.insert(RigidBodyBuilder::fixed().build());
        let b = &robot.body;
        let body_collider = world.colliders.insert_with_parent(
            ColliderBuilder::capsule_from_endpoints(vec(&b.a.coords), vec(&b.b.coords), b.radius_m)
                .sensor(true)
                .build(),
            torso,
            &mut world.bodies,
        );
        let right = Self::insert_arm(&mut world, torso, &robot.right, dynamics)?;
        let left = Self::insert_arm(&mut world, torso, &robot.left, dynamics)?;
        let mut w = Self {
            world,
            arms: [right, left],
            body_collider,
            dynamics: *dynamics,
            cycle_s,
            targets: [[0.0; 7]; 2],
            displacement: Vec::new(),
        };
        // The root becomes fixed only after a first forward kinematics (rapier detail).
        w.for_each_multibody(|mb, bodies| {
            mb.forward_kinematics(bodies, true);
        });
        if let Some((mb, _)) = w.world.multibody_joints.get(w.arms[0].joints[0]) {
            w.displacement = vec![0.0; mb.ndofs()];
        }
        if dynamics.gravity_compensation {
            w.compensate_gravity();
        }
        Ok(w)
    }

    fn insert_arm(
        world: &mut PhysicsWorld,
        torso: RigidBodyHandle,
        arm: &ArmModel,
        dynamics: &DynamicsConfig,
    ) -> Result<ArmHandles, WorldError> {
        let mut parent = torso;
        let mut frame = Isometry3::identity();
        let mut bodies = [torso; 7];
        let mut joints = Vec::with_capacity(7);
        // `k` walks seven parallel per-joint arrays (origins, axes, limits, names, bodies).
        #[allow(clippy::needless_range_loop)]
        for k in 0..7 {
            frame *= arm.joint_origins[k];
            let body = world.bodies.insert(
                RigidBodyBuilder::dynamic()
                    .pose(pose(&frame))
                    // A held arm must keep answering new motor targets.
                    .can_sleep(false)
                    .build(),
            );
            // A collider, not `additional_mass_properties`: rapier 0.36 left the latter at zero
            // mass for collider-less links, which made the multibody mass matrix singular.
            let ball_volume = 4.0 / 3.0 * std::f64::consts::PI * LINK_JOINT_BALL_RADIUS_M.powi(3);
            world.colliders.insert_with_parent(
                ColliderBuilder::ball(LINK_JOINT_BALL_RADIUS_M)
                    .density(LINK_JOINT_MASS_KG / ball_volume)
                    .sensor(true)
                    .build(),
                body,
                &mut world.bodies,
            );
            let align = align_x_to(&arm.local_axes[k]);
            // A continuous joint has no stop (a range no motion reaches stands in for none).
            let (lo, hi) = if arm.limits.continuous[k] {
                (-1e6, 1e6)
            } else {
                (arm.limits.lower_rad[k], arm.limits.upper_rad[k])
            };
            let joint = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                .local_frame1(pose(&(arm.joint_origins[k] * align)))
                .local_frame2(pose(&align))
                .limits(JointAxis::AngX, [lo, hi])
                .set_motor(
                    JointAxis::AngX,
                    0.0,
                    0.0,
                    dynamics.motor_stiffness,
                    dynamics.motor_damping,
                )
                // Gains in N·m/rad and N·m·s/rad, not rapier's default mass-scaled ones.
                .motor_model(JointAxis::AngX, MotorModel::ForceBased)
                .motor_max_force(JointAxis::AngX, dynamics.motor_max_torque)
                .build();
            let handle = world
                .multibody_joints
                .insert(parent, body, joint, true)
                .ok_or_else(|| WorldError::JointRefused {
                    joint: arm.joint_names[k].clone(),
                })?;
            joints.push(handle);
            bodies[k] = body;
            parent = body;
        }
        let mut capsules = Vec::with_capacity(4);
        for c in &arm.capsules {
            // Chain frame k (after joint k) is body k−1; frame 0 is the torso.
            let body = if c.frame == 0 {
                torso
            } else {
                bodies[c.frame - 1]
            };
            let collider = ColliderBuilder::capsule_from_endpoints(
                vec(&c.a.coords),
                vec(&c.b.coords),
                c.radius_m,
            )
            .density(LINK_DENSITY_KG_M3)
            .sensor(true)
            .build();
            capsules.push(
                world
                    .colliders
                    .insert_with_parent(collider, body, &mut world.bodies),
            );
        }
        Ok(ArmHandles {
            names: arm.joint_names.clone(),
            joints: joints.try_into().expect("seven joints"),
            bodies,
            capsules: capsules.try_into().expect("four capsules"),
        })
    }

    /// The controller's gravity feed-forward: a constant force −m·g at each link's centre of
    /// mass, which is the joint torque vector Jᵀ(−m·g) summed over the links, i.e. exactly the
    /// gravity torques of the current configuration (rapier keeps user forces between steps).
    /// Gravity itself stays on in the world.
    fn compensate_gravity(&mut self) {
        for arm in &self.arms {
            for &h in &arm.bodies {
                let body = &mut self.world.bodies[h];
                let mass_kg = body.mass();
                body.reset_forces(false);
                body.add_force(Vector::new(0.0, 0.0, -mass_kg * GRAVITY_M_S2), false);
            }
        }
    }

    fn for_each_multibody(&mut self, mut f: impl FnMut(&mut Multibody, &mut RigidBodySet)) {
        let handle = self.arms[0].joints[0];
        if let Some((mb, _)) = self.world.multibody_joints.get_mut(handle) {
            f(mb, &mut self.world.bodies);
        }
    }

    /// Joint values as the simulation holds them.
    pub fn joints(&self) -> Result<[[f64; 7]; 2], WorldError> {
        let mut out = [[0.0; 7]; 2];
        for (i, arm) in self.arms.iter().enumerate() {
            for (k, handle) in arm.joints.iter().enumerate() {
                let (mb, link_id) = self
                    .world
                    .multibody_joints
                    .get(*handle)
                    .expect("joint handle of this world");
                let value = mb
                    .link(link_id)
                    .expect("link of this multibody")
                    .joint()
                    .coords()[3];
                if !value.is_finite() {
                    return Err(WorldError::Diverged {
                        joint: arm.names[k].clone(),
                        value,
                    });
                }
                out[i][k] = value;
            }
        }
        Ok(out)
    }

    /// Puts both arms at the given joints at rest (motor targets there too).
    pub fn set_joints(&mut self, right: &[f64; 7], left: &[f64; 7]) {
        let current = self.joints().unwrap_or([[0.0; 7]; 2]);
        let targets = [*right, *left];
        let mut displacement = std::mem::take(&mut self.displacement);
        displacement.iter_mut().for_each(|d| *d = 0.0);
        for (i, arm) in self.arms.iter().enumerate() {
            for k in 0..7 {
                if let Some((mb, link_id)) = self.world.multibody_joints.get(arm.joints[k]) {
                    let dof = mb
                        .link(link_id)
                        .expect("link of this multibody")
                        .assembly_id();
                    displacement[dof] = targets[i][k] - current[i][k];
                }
            }
        }
        self.for_each_multibody(|mb, bodies| {
            mb.apply_displacements(&displacement);
            mb.generalized_velocity_mut().fill(0.0);
            mb.forward_kinematics(bodies, true);
            mb.update_rigid_bodies(bodies, true);
        });
        self.displacement = displacement;
        self.targets = targets;
        self.set_motor_targets(&targets, &[[0.0; 7]; 2]);
    }

    fn set_motor_targets(&mut self, positions: &[[f64; 7]; 2], velocities: &[[f64; 7]; 2]) {
        let d = self.dynamics;
        for (i, arm) in self.arms.iter().enumerate() {
            for k in 0..7 {
                if let Some((mb, link_id)) = self.world.multibody_joints.get_mut(arm.joints[k]) {
                    let link = mb.link_mut(link_id).expect("link of this multibody");
                    link.joint.data.set_motor(
                        JointAxis::AngX,
                        positions[i][k],
                        velocities[i][k],
                        d.motor_stiffness,
                        d.motor_damping,
                    );
                }
            }
        }
    }

    /// One control cycle in `dynamic` mode: the servo loop runs once per physics sub-step
    /// (`substeps` per cycle), its setpoint moving linearly from the last cycle's targets to the
    /// new ones with their constant velocity as feed-forward (how a joint servo interpolates a
    /// slower trajectory stream); returns the measured joints at the end of the cycle.
    pub fn track(
        &mut self,
        right: &[f64; 7],
        left: &[f64; 7],
    ) -> Result<([f64; 7], [f64; 7]), WorldError> {
        let targets = [*right, *left];
        let start = self.targets;
        let mut velocities = [[0.0; 7]; 2];
        for i in 0..2 {
            for k in 0..7 {
                velocities[i][k] = (targets[i][k] - start[i][k]) / self.cycle_s;
            }
        }
        let substeps = self.dynamics.substeps;
        let mut setpoints = start;
        for s in 0..substeps {
            // rapier's motor asks for velocity `target_vel + (target_pos − q)/dt`-like within
            // one sub-step, so the setpoint is the one at the sub-step's start: with the
            // feed-forward it lands on the next one (a later setpoint overshoots by v·dt).
            let f = s as f64 / substeps as f64;
            for i in 0..2 {
                for k in 0..7 {
                    setpoints[i][k] = start[i][k] + f * (targets[i][k] - start[i][k]);
                }
            }
            self.set_motor_targets(&setpoints, &velocities);
            self.world.step();
        }
        self.targets = targets;
        let measured = self.joints()?;
        Ok((measured[0], measured[1]))
    }

    /// The last joint targets given to the motors.
    pub fn targets(&self) -> &[[f64; 7]; 2] {
        &self.targets
    }

    /// Distance (m) between two role capsules' surfaces as rapier/parry computes it on the world's
    /// colliders; `None` names the torso. `role` indexes `LinkRole::ALL`.
    pub fn collider_distance_m(
        &self,
        first: Option<(usize, usize)>,
        second: Option<(usize, usize)>,
    ) -> f64 {
        let handle = |which: Option<(usize, usize)>| match which {
            None => self.body_collider,
            Some((arm, role)) => self.arms[arm].capsules[role],
        };
        // Collider poses from their parents' poses: `set_joints` moves the bodies, and rapier
        // only propagates body poses to colliders inside a physics step.
        let world_pose = |h: ColliderHandle| {
            let c = &self.world.colliders[h];
            let parent = c.parent().map(|b| *self.world.bodies[b].position());
            match (parent, c.position_wrt_parent()) {
                (Some(p), Some(rel)) => p * *rel,
                _ => *c.position(),
            }
        };
        let (h1, h2) = (handle(first), handle(second));
        let (c1, c2) = (&self.world.colliders[h1], &self.world.colliders[h2]);
        parry3d_f64::query::distance(&world_pose(h1), c1.shape(), &world_pose(h2), c2.shape())
            .map_or(f64::NAN, |d| d.distance)
    }

    /// A role capsule as rapier holds it: its core segment in the world frame and its radius;
    /// `None` names the torso.
    pub fn collider_capsule(&self, which: Option<(usize, usize)>) -> Option<crate::Capsule> {
        let h = match which {
            None => self.body_collider,
            Some((arm, role)) => self.arms[arm].capsules[role],
        };
        let c = &self.world.colliders[h];
        let capsule = c.shape().as_capsule()?;
        let pose = match (c.parent(), c.position_wrt_parent()) {
            (Some(b), Some(rel)) => *self.world.bodies[b].position() * *rel,
            _ => *c.position(),
        };
        let point = |v: Vector| {
            let w = pose * v;
            nalgebra::Point3::new(w.x, w.y, w.z)
        };
        Some(crate::Capsule {
            a: point(capsule.segment.a),
            b: point(capsule.segment.b),
            radius_m: capsule.radius,
        })
    }

    /// World pose of link body k (0-based joint index) of an arm (0 = right, 1 = left).
    pub fn link_pose(&self, arm: usize, k: usize) -> Isometry3<f64> {
        let p = self.world.bodies[self.arms[arm].bodies[k]].position();
        let t = p.translation;
        let r = p.rotation;
        Isometry3::from_parts(
            nalgebra::Translation3::new(t.x, t.y, t.z),
            nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                r.w, r.x, r.y, r.z,
            )),
        )
    }
}
