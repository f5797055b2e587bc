//! The dense reward of eqs. 20–24 and the quaternion distance used for "reached".
//!
//! Quaternions here are `[w, x, y, z]` arrays, positions `Vector3<f64>` in metres.

use nalgebra::Vector3;

use crate::config::RewardConfig;

/// Below this length (m) a displacement has no direction: cos θ_v = 0 (SPEC §5).
pub const MIN_DIRECTION_LENGTH_M: f64 = 1e-9;

/// The terms of one cycle's dense reward.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DenseReward {
    /// R_pos = −‖p_tar − p‖ (eq. 21).
    pub r_pos: f64,
    /// R_ang = −(R_pos·cos θ_v + R_pos)/2 (eq. 22).
    pub r_ang: f64,
    /// R_quat = −(‖q − q_tar‖ + ‖q + q_tar‖ − 2) (eq. 24).
    pub r_quat: f64,
    /// R_d = R_pos + R_ang + R_quat (− 1 when the constant term is on) (eq. 20).
    pub total: f64,
}

fn quat_norm_diff(a: &[f64; 4], b: &[f64; 4], sign: f64) -> f64 {
    let mut s = 0.0;
    for i in 0..4 {
        let d = a[i] - sign * b[i];
        s += d * d;
    }
    s.sqrt()
}

/// Eq. 23: cosine of the angle between this cycle's displacement `p − p_prev` and the vector
/// to the target before the move `p_tar − p_prev`; 0 when either is shorter than 1e-9 m.
pub fn cos_theta_v(p_prev: &Vector3<f64>, p: &Vector3<f64>, p_tar: &Vector3<f64>) -> f64 {
    let moved = p - p_prev;
    let to_target = p_tar - p_prev;
    let (nm, nt) = (moved.norm(), to_target.norm());
    if nm < MIN_DIRECTION_LENGTH_M || nt < MIN_DIRECTION_LENGTH_M {
        0.0
    } else {
        (moved.dot(&to_target) / (nm * nt)).clamp(-1.0, 1.0)
    }
}

/// Eq. 24: R_quat, 0 at q = ±q_tar, −(2√2 − 2) for orthogonal quaternions.
pub fn orientation_reward(q: &[f64; 4], q_tar: &[f64; 4]) -> f64 {
    -(quat_norm_diff(q, q_tar, 1.0) + quat_norm_diff(q, q_tar, -1.0) - 2.0)
}

/// The distance between two orientations used by the "reached" test: min(‖q − q_tar‖, ‖q + q_tar‖),
/// since q and −q are the same orientation.
pub fn quat_distance(q: &[f64; 4], q_tar: &[f64; 4]) -> f64 {
    quat_norm_diff(q, q_tar, 1.0).min(quat_norm_diff(q, q_tar, -1.0))
}

/// Eqs. 20–24 for one arm after one cycle, with the constant −1 as `terms` says.
pub fn dense_reward(
    p_prev: &Vector3<f64>,
    p: &Vector3<f64>,
    p_tar: &Vector3<f64>,
    q: &[f64; 4],
    q_tar: &[f64; 4],
    terms: &RewardConfig,
) -> DenseReward {
    let r_pos = -(p_tar - p).norm();
    let r_ang = -(r_pos * cos_theta_v(p_prev, p, p_tar) + r_pos) / 2.0;
    let r_quat = orientation_reward(q, q_tar);
    let constant = if terms.constant_term { -1.0 } else { 0.0 };
    DenseReward {
        r_pos,
        r_ang,
        r_quat,
        total: r_pos + r_ang + r_quat + constant,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn terms(constant_term: bool) -> RewardConfig {
        RewardConfig {
            constant_term,
            ..RewardConfig::default()
        }
    }

    const ORTHO_VALUE: f64 = -(2.0 * std::f64::consts::SQRT_2 - 2.0);

    #[test]
    fn at_the_target_position_and_orientation_terms_vanish() {
        let p = Vector3::new(0.3, -0.2, 0.9);
        let q = [0.5, 0.5, -0.5, 0.5];
        let r = dense_reward(&p, &p, &p, &q, &q, &terms(true));
        assert_eq!(r.r_pos, 0.0);
        assert_eq!(r.r_quat, 0.0);
        assert_eq!(r.total, -1.0);
    }

    #[test]
    fn moving_straight_at_the_target_cancels_position_and_angle() {
        let prev = Vector3::new(0.0, 0.0, 0.0);
        let tar = Vector3::new(0.3, 0.4, 0.0);
        let p = prev + (tar - prev) * 0.01;
        let q = [1.0, 0.0, 0.0, 0.0];
        let r = dense_reward(&prev, &p, &tar, &q, &q, &terms(false));
        // cos θ_v = 1 ⇒ R_ang = −R_pos.
        assert!((r.r_pos + r.r_ang).abs() < 1e-15, "{r:?}");
        assert!((r.r_pos + 0.495).abs() < 1e-12);
    }

    #[test]
    fn moving_straight_away_gives_zero_angle_reward() {
        let prev = Vector3::new(0.1, 0.1, 0.1);
        let tar = Vector3::new(0.1, 0.1, 0.6);
        let p = Vector3::new(0.1, 0.1, 0.09);
        let r = dense_reward(
            &prev,
            &p,
            &tar,
            &[1.0, 0.0, 0.0, 0.0],
            &[1.0, 0.0, 0.0, 0.0],
            &terms(true),
        );
        assert!(r.r_ang.abs() < 1e-15, "{r:?}");
        assert!((r.r_pos + 0.51).abs() < 1e-12);
    }

    #[test]
    fn not_moving_gives_half_weight_angle_reward() {
        let p = Vector3::new(0.0, 0.0, 0.0);
        let tar = Vector3::new(0.0, 0.2, 0.0);
        let r = dense_reward(
            &p,
            &p,
            &tar,
            &[1.0, 0.0, 0.0, 0.0],
            &[1.0, 0.0, 0.0, 0.0],
            &terms(true),
        );
        assert!((r.r_ang - 0.1).abs() < 1e-15);
    }

    #[test]
    fn opposite_quaternion_is_the_same_orientation() {
        let q = [0.2, -0.4, 0.4, 0.8];
        let neg = q.map(|c| -c);
        assert!(orientation_reward(&q, &neg).abs() < 1e-15);
        assert!(quat_distance(&q, &neg) < 1e-15);
    }

    #[test]
    fn orthogonal_quaternions_give_the_extreme_orientation_reward() {
        let a = [1.0, 0.0, 0.0, 0.0];
        let b = [0.0, 0.0, 0.0, 1.0];
        assert!((orientation_reward(&a, &b) - ORTHO_VALUE).abs() < 1e-15);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let c = [h, h, 0.0, 0.0];
        let d = [0.0, 0.0, h, -h];
        assert!((orientation_reward(&c, &d) - ORTHO_VALUE).abs() < 1e-15);
    }
}
