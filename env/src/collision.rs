//! Link-pair distances (through parry) and the link-collision indices C_indx of eq. 15.
//!
//! The 21 distinct pairs: each arm's {upper arm, forearm, end} against the body and the other arm's
//! (fixed) shoulder link (2 × 3 × 2 = 12), and the 3 × 3 arm–arm pairs. Distances are between the
//! capsules' core segments, as Table 4's limits are.

use nalgebra::Point3;
use parry3d_f64::math::Vector;
use parry3d_f64::query::details::closest_points_segment_segment_with_locations_nD;
use parry3d_f64::shape::Segment;

use crate::Capsule;

/// The moving links of one arm, in C_indx row order: upper arm, forearm, end link.
pub const MOVING_LINKS: [&str; 3] = ["upper_arm", "forearm", "end_link"];
/// The other side's links, in C_indx column order.
pub const OTHER_LINKS: [&str; 5] = ["body", "shoulder", "upper_arm", "forearm", "end_link"];

/// The capsules of one arm that C_indx needs, in world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmCapsules {
    /// Shoulder link (fixed to the body).
    pub shoulder: Capsule,
    /// Upper arm, forearm, end link.
    pub moving: [Capsule; 3],
}

/// The 21 core-segment distances (m) of one dual-arm configuration.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairDistances {
    /// Right arm's moving link i against [body, left shoulder].
    pub right_static_m: [[f64; 2]; 3],
    /// Left arm's moving link i against [body, right shoulder].
    pub left_static_m: [[f64; 2]; 3],
    /// Right moving link i against left moving link j.
    pub arm_arm_m: [[f64; 3]; 3],
}

fn to_parry(p: &Point3<f64>) -> Vector {
    Vector::new(p.x, p.y, p.z)
}

/// Distance between two capsules' core segments (m), through parry's segment–segment query.
pub fn segment_distance_m(c1: &Capsule, c2: &Capsule) -> f64 {
    let s1 = Segment::new(to_parry(&c1.a), to_parry(&c1.b));
    let s2 = Segment::new(to_parry(&c2.a), to_parry(&c2.b));
    let (l1, l2) = closest_points_segment_segment_with_locations_nD((&s1.a, &s1.b), (&s2.a, &s2.b));
    (s1.point_at(&l1) - s2.point_at(&l2)).length()
}

impl PairDistances {
    /// All 21 distances of a configuration.
    pub fn compute(body: &Capsule, right: &ArmCapsules, left: &ArmCapsules) -> Self {
        let mut d = Self::default();
        for i in 0..3 {
            d.right_static_m[i] = [
                segment_distance_m(&right.moving[i], body),
                segment_distance_m(&right.moving[i], &left.shoulder),
            ];
            d.left_static_m[i] = [
                segment_distance_m(&left.moving[i], body),
                segment_distance_m(&left.moving[i], &right.shoulder),
            ];
            for j in 0..3 {
                d.arm_arm_m[i][j] = segment_distance_m(&right.moving[i], &left.moving[j]);
            }
        }
        d
    }

    /// The 15 distances of one arm in C_indx order (its moving link, then the other side's
    /// body, shoulder, upper arm, forearm, end).
    pub fn for_right(&self) -> [f64; 15] {
        let mut out = [0.0; 15];
        for i in 0..3 {
            out[5 * i] = self.right_static_m[i][0];
            out[5 * i + 1] = self.right_static_m[i][1];
            out[5 * i + 2..5 * i + 5].copy_from_slice(&self.arm_arm_m[i]);
        }
        out
    }

    /// As [`Self::for_right`], for the left arm (the arm–arm block transposed).
    pub fn for_left(&self) -> [f64; 15] {
        let mut out = [0.0; 15];
        for j in 0..3 {
            out[5 * j] = self.left_static_m[j][0];
            out[5 * j + 1] = self.left_static_m[j][1];
            for i in 0..3 {
                out[5 * j + 2 + i] = self.arm_arm_m[i][j];
            }
        }
        out
    }
}

/// Eq. 15: c_i = d_lim_i − d_curr_i + 1, clamped to [0, 2]. c_i > 1 is a collision.
pub fn collision_indices(distances_m: &[f64; 15], limits_m: &[f64; 15]) -> [f64; 15] {
    let mut c = [0.0; 15];
    for i in 0..15 {
        c[i] = (limits_m[i] - distances_m[i] + 1.0).clamp(0.0, 2.0);
    }
    c
}

/// Which arms have a link in a pair closer than its limit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CollisionHits {
    /// The right arm has a link in a colliding pair.
    pub right: bool,
    /// The left arm has a link in a colliding pair.
    pub left: bool,
}

impl CollisionHits {
    /// Arm–body and arm–shoulder pairs involve only the moving arm (the shoulder link never
    /// moves, so holding its arm would not help); arm–arm pairs involve both.
    pub fn from_distances(
        d: &PairDistances,
        right_limits_m: &[f64; 15],
        left_limits_m: &[f64; 15],
    ) -> Self {
        let mut hits = Self::default();
        for i in 0..3 {
            for k in 0..2 {
                hits.right |= d.right_static_m[i][k] < right_limits_m[5 * i + k];
                hits.left |= d.left_static_m[i][k] < left_limits_m[5 * i + k];
            }
            for j in 0..3 {
                // The same pair seen from each side; the limits tables may differ, so take either.
                let hit = d.arm_arm_m[i][j] < right_limits_m[5 * i + 2 + j]
                    || d.arm_arm_m[i][j] < left_limits_m[5 * j + 2 + i];
                hits.right |= hit;
                hits.left |= hit;
            }
        }
        hits
    }

    /// Whether any pair collides.
    pub fn any(&self) -> bool {
        self.right || self.left
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cap(a: [f64; 3], b: [f64; 3], r: f64) -> Capsule {
        Capsule {
            a: Point3::from(a),
            b: Point3::from(b),
            radius_m: r,
        }
    }

    #[test]
    fn parallel_segments_at_a_known_distance() {
        let c1 = cap([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.05);
        let c2 = cap([0.2, 0.3, 0.4], [0.8, 0.3, 0.4], 0.05);
        assert!((segment_distance_m(&c1, &c2) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn skew_segments_distance_between_interiors() {
        // x axis at z=0 and y axis shifted to z=0.15: closest points (0,0,0) and (0,0,0.15).
        let c1 = cap([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.05);
        let c2 = cap([0.0, -1.0, 0.15], [0.0, 1.0, 0.15], 0.05);
        assert!((segment_distance_m(&c1, &c2) - 0.15).abs() < 1e-15);
    }

    #[test]
    fn endpoint_to_endpoint_distance() {
        let c1 = cap([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.05);
        let c2 = cap([2.0, 1.0, 0.0], [3.0, 5.0, 0.0], 0.05);
        assert!((segment_distance_m(&c1, &c2) - 2f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn collision_index_of_capsules_at_a_known_distance() {
        let limits = [0.14; 15];
        let mut d = [1.0; 15];
        d[3] = 0.10; // closer than 0.14: c = 0.14 − 0.10 + 1 = 1.04 > 1.
        d[7] = 0.14; // exactly at the limit: c = 1.
        d[9] = 5.0; // far: clamped to 0.
        let c = collision_indices(&d, &limits);
        assert!((c[3] - 1.04).abs() < 1e-12);
        assert!((c[7] - 1.0).abs() < 1e-15);
        assert_eq!(c[9], 0.0);
        assert!((c[0] - 0.14).abs() < 1e-15);
    }

    #[test]
    fn left_view_transposes_the_arm_arm_block() {
        let mut d = PairDistances::default();
        d.arm_arm_m[0][2] = 0.7; // right upper arm vs left end link
        d.left_static_m[2] = [0.3, 0.4];
        let r = d.for_right();
        let l = d.for_left();
        assert_eq!(r[4], 0.7); // right row upper arm, column "end"
        assert_eq!(l[12], 0.7); // left row end link, column "upper arm"
        assert_eq!((l[10], l[11]), (0.3, 0.4));
    }
}
