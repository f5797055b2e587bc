//! Forward kinematics of an SRS arm from its URDF joint tree: tool pose, shoulder / elbow /
//! wrist points and the role capsules, all in the world frame.

use nalgebra::{Isometry3, Point3};

use crate::Capsule;
use crate::robot::ArmModel;

/// Forward kinematics of one arm at one configuration (world frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmFk {
    /// Tool frame pose.
    pub tool: Isometry3<f64>,
    /// Shoulder point (fixed).
    pub shoulder: Point3<f64>,
    /// Elbow point: on the elbow axis, nearest the shoulder point.
    pub elbow: Point3<f64>,
    /// Wrist point (axes 5–7 meet here).
    pub wrist: Point3<f64>,
    pub shoulder_link: Capsule,
    pub upper_arm: Capsule,
    pub forearm: Capsule,
    pub end_link: Capsule,
}

impl ArmModel {
    /// Forward kinematics for any finite joints (limits are not checked). Allocates nothing.
    pub fn fk(&self, q: &[f64; 7]) -> ArmFk {
        let frames = self.frames(q);
        let capsule = |i: usize| {
            let c = &self.capsules[i];
            let frame = &frames[c.frame];
            Capsule {
                a: frame * c.a,
                b: frame * c.b,
                radius_m: c.radius_m,
            }
        };
        ArmFk {
            tool: frames[7] * self.tool_in_frame7,
            shoulder: self.srs.shoulder,
            elbow: frames[3] * self.elbow_in_frame3,
            wrist: frames[4] * self.wrist_in_frame4,
            shoulder_link: capsule(0),
            upper_arm: capsule(1),
            forearm: capsule(2),
            end_link: capsule(3),
        }
    }

    /// Elbow and wrist points only (joints 1–4 place them).
    pub(crate) fn elbow_wrist(&self, q: &[f64; 7]) -> (Point3<f64>, Point3<f64>) {
        let mut frame = Isometry3::identity();
        let mut elbow = Point3::origin();
        for (k, &q_k) in q.iter().enumerate().take(4) {
            frame = self.child_frame(&frame, k, q_k);
            if k == 2 {
                elbow = frame * self.elbow_in_frame3;
            }
        }
        (elbow, frame * self.wrist_in_frame4)
    }

    /// World poses of frames 0 (world) to 7 (after joint 7).
    fn frames(&self, q: &[f64; 7]) -> [Isometry3<f64>; 8] {
        let mut frames = [Isometry3::identity(); 8];
        for k in 0..7 {
            frames[k + 1] = self.child_frame(&frames[k], k, q[k]);
        }
        frames
    }

    /// Frame k+1 from frame k: the joint's fixed origin, then its rotation about its local axis.
    #[inline]
    fn child_frame(&self, parent: &Isometry3<f64>, k: usize, q_rad: f64) -> Isometry3<f64> {
        let mut frame = parent * self.joint_origins[k];
        frame.rotation *= self.joint_rotation(k, q_rad);
        frame
    }
}
