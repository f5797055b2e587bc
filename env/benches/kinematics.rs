//! Criterion benches of the arm kinematics: `fk/arm` and `ik/solve`.
fn main() {}
