//! Paden–Kahan subproblems on a robot's own joint axes (Murray, Li, Sastry 1994, §3.3) and the
//! decomposition of a rotation over a spherical joint triple, as the SRS IK uses them.

use nalgebra::{Matrix3, Vector3};

/// Below this length a projection ⟂ an axis counts as zero: the angle about it is free.
// Small enough that treating a near-degenerate spot as degenerate moves the pose by < 1e-12.
const FREE_TOLERANCE: f64 = 1e-12;
/// Slack on γ² < 0 before PK2 reports "no solution" (rounding on reachable inputs).
const GAMMA_SQ_TOLERANCE: f64 = 1e-12;

/// An angle with its cosine and sine (kept to avoid recomputing trig).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Angle {
    pub rad: f64,
    pub cos: f64,
    pub sin: f64,
}

impl Angle {
    pub(crate) fn from_rad(rad: f64) -> Self {
        let (sin, cos) = rad.sin_cos();
        Angle { rad, cos, sin }
    }

    /// The angle of the vector (x, y); (x, y) must not be zero.
    fn from_atan2(y: f64, x: f64) -> Self {
        let r = x.hypot(y);
        Angle {
            rad: y.atan2(x),
            cos: x / r,
            sin: y / r,
        }
    }

    fn inverse(self) -> Self {
        Angle {
            rad: -self.rad,
            cos: self.cos,
            sin: -self.sin,
        }
    }
}

/// R(w, θ)·v by Rodrigues' formula, w a unit vector.
#[inline]
pub(crate) fn rotate(w: &Vector3<f64>, angle: Angle, v: &Vector3<f64>) -> Vector3<f64> {
    v * angle.cos + w.cross(v) * angle.sin + w * (w.dot(v) * (1.0 - angle.cos))
}

/// R(w, θ) as a matrix, w a unit vector.
pub(crate) fn rotation_matrix(w: &Vector3<f64>, angle: Angle) -> Matrix3<f64> {
    let k = w.cross_matrix();
    Matrix3::identity() + k * angle.sin + k * k * (1.0 - angle.cos)
}

/// PK1: the angle θ about the unit axis `w` (through the origin) with R(w, θ)·u′ ∥ v′, where ′ is
/// the part ⟂ `w`. `None` where either part is zero (θ is then free).
pub(crate) fn rotation_taking(
    w: &Vector3<f64>,
    u: &Vector3<f64>,
    v: &Vector3<f64>,
) -> Option<Angle> {
    let u_perp = u - w * w.dot(u);
    let v_perp = v - w * w.dot(v);
    if u_perp.norm() < FREE_TOLERANCE || v_perp.norm() < FREE_TOLERANCE {
        return None;
    }
    Some(Angle::from_atan2(
        w.dot(&u_perp.cross(&v_perp)),
        u_perp.dot(&v_perp),
    ))
}

/// The up-to-two solutions (θa, θb, θc) of R = R(wa, θa)·R(wb, θb)·R(wc, θc).
#[derive(Clone, Copy, Debug)]
pub(crate) struct SphericalSolutions {
    pub branches: [[f64; 3]; 2],
    pub count: usize,
    /// True at the degenerate spot (R·wc ∥ wa), where only the first joint's value was kept.
    pub degenerate: bool,
}

/// The spherical joint triple on unit axes `w` (wa ∦ wb, wb ∦ wc) could not produce `r`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct OrientationOutOfReach;

/// Decomposes the rotation `r` over the axes `w` (PK2 on wa, wb with the vector wc, then PK1 about
/// wc of `perp_c`, a unit vector ⟂ wc). Where R·wc ∥ wa only θa + θc is defined: θa = `near_a` is
/// kept and the other two are solved for.
pub(crate) fn decompose_spherical(
    w: [&Vector3<f64>; 3],
    perp_c: &Vector3<f64>,
    r: &Matrix3<f64>,
    near_a: f64,
) -> Result<SphericalSolutions, OrientationOutOfReach> {
    let [wa, wb, wc] = w;
    let u = wc;
    let v = r * wc;
    let r_perp_c = r * perp_c;
    // θc from what is left once θa and θb are known.
    let third = |a: Angle, b: Angle| -> f64 {
        let y = rotate(wb, b.inverse(), &rotate(wa, a.inverse(), &r_perp_c));
        rotation_taking(wc, perp_c, &y).map_or(0.0, |c| c.rad)
    };
    let mut solutions = SphericalSolutions {
        branches: [[0.0; 3]; 2],
        count: 0,
        degenerate: false,
    };
    let v_perp_a = v - wa * wa.dot(&v);
    if v_perp_a.norm() < FREE_TOLERANCE {
        let a = Angle::from_rad(near_a);
        let z = rotate(wa, a.inverse(), &v);
        let b = rotation_taking(wb, u, &z).unwrap_or(Angle::from_rad(0.0));
        solutions.branches[0] = [a.rad, b.rad, third(a, b)];
        solutions.count = 1;
        solutions.degenerate = true;
        return Ok(solutions);
    }
    // PK2 (|u| = 1): z = α·wa + β·wb ± γ·(wa × wb) = R(wb, θb)·u.
    let c = wa.dot(wb);
    let (wa_v, wb_u) = (wa.dot(&v), wb.dot(u));
    let alpha = (wa_v - c * wb_u) / (1.0 - c * c);
    let beta = (wb_u - c * wa_v) / (1.0 - c * c);
    let cross = wa.cross(wb);
    // |z ⟂ wa| = |v ⟂ wa| gives γ² = |v⊥|²/(1 − c²) − β², which keeps full precision near the
    // degenerate spot, where the textbook (1 − α² − β² − 2αβc)/|wa × wb|² cancels to zero.
    let gamma_sq = v_perp_a.norm_squared() / (1.0 - c * c) - beta * beta;
    if gamma_sq.is_nan() || gamma_sq < -GAMMA_SQ_TOLERANCE {
        return Err(OrientationOutOfReach);
    }
    let gamma = gamma_sq.max(0.0).sqrt();
    for (i, sign) in [1.0, -1.0].into_iter().enumerate() {
        let z = wa * alpha + wb * beta + cross * (sign * gamma);
        let b = rotation_taking(wb, u, &z).unwrap_or(Angle::from_rad(0.0));
        let a = rotation_taking(wa, &z, &v).unwrap_or(Angle::from_rad(near_a));
        solutions.branches[i] = [a.rad, b.rad, third(a, b)];
    }
    solutions.count = 2;
    Ok(solutions)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z).normalize()
    }

    #[test]
    fn pk1_recovers_a_known_rotation() {
        let w = unit(0.3, -0.4, 0.8);
        let u = Vector3::new(0.2, 0.7, -0.1);
        let v = rotate(&w, Angle::from_rad(1.234), &u);
        assert!((rotation_taking(&w, &u, &v).unwrap().rad - 1.234).abs() < 1e-12);
    }

    #[test]
    fn spherical_decomposition_reproduces_the_rotation_on_skewed_axes() {
        let w = [
            unit(0.1, 0.2, 1.0),
            unit(1.0, -0.3, 0.2),
            unit(0.2, 1.0, -0.4),
        ];
        let perp = w[2].cross(&Vector3::x()).normalize();
        let q = [0.7, -1.1, 2.5];
        let r = rotation_matrix(&w[0], Angle::from_rad(q[0]))
            * rotation_matrix(&w[1], Angle::from_rad(q[1]))
            * rotation_matrix(&w[2], Angle::from_rad(q[2]));
        let s = decompose_spherical([&w[0], &w[1], &w[2]], &perp, &r, 0.0).unwrap();
        assert_eq!(s.count, 2);
        let mut found = false;
        for b in &s.branches[..s.count] {
            let back = rotation_matrix(&w[0], Angle::from_rad(b[0]))
                * rotation_matrix(&w[1], Angle::from_rad(b[1]))
                * rotation_matrix(&w[2], Angle::from_rad(b[2]));
            assert!((back - r).norm() < 1e-12, "branch {b:?} misses");
            found |= b.iter().zip(&q).all(|(x, y)| (x - y).abs() < 1e-12);
        }
        assert!(found, "the generating angles are one of the branches");
    }
}
