//! `Capsule`: a segment swept by a sphere, the collision shape of every link role (SPEC §3).

use nalgebra::Point3;

/// A capsule in some frame: the core segment `a`–`b` and the radius.
///
/// URDF `<collision>` cylinders are read as capsules of the same radius and segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Capsule {
    /// One end of the core segment (m).
    pub a: Point3<f64>,
    /// The other end of the core segment (m).
    pub b: Point3<f64>,
    /// Radius (m).
    pub radius_m: f64,
}

impl Capsule {
    /// Length of the core segment (m).
    pub fn segment_length_m(&self) -> f64 {
        (self.b - self.a).norm()
    }
}
