//! `render`: both arms' capsules as an image, a top view (x–y, seen from above) beside a front
//! view (y–z, seen from +x, looking along −x). Orthographic, painter's order by depth, flat colours with a rim
//! darkened by the distance to the core segment, so that overlapping links stay readable.

use dual_arm_env::env::DualArmEnv;
use dual_arm_env::{ArmSide, Capsule};
use numpy::ndarray::Array3;

const BACKGROUND: [u8; 3] = [245, 245, 240];
const BODY: [u8; 3] = [140, 140, 140];
const ARM: [[u8; 3]; 2] = [[40, 100, 200], [225, 120, 30]];
const TARGET: [u8; 3] = [30, 160, 60];

/// The two views: which world axes become (right, up) on the image and which one is depth
/// (toward the viewer).
const VIEWS: [([usize; 2], usize); 2] = [([1, 0], 2), ([1, 2], 0)];

/// Renders `env`'s current state as `(height, 2 · height, 3)` RGB.
pub fn render(env: &DualArmEnv, height: usize) -> Array3<u8> {
    let robot = env.robot();
    let mut capsules: Vec<(Capsule, [u8; 3])> = vec![(robot.body, BODY)];
    for (i, side) in ArmSide::BOTH.into_iter().enumerate() {
        let fk = env.arm_fk(side);
        for c in [fk.shoulder_link, fk.upper_arm, fk.forearm, fk.end_link] {
            capsules.push((c, ARM[i]));
        }
    }
    // A fixed frame for the robot, whatever its pose: the body's centre, and the farthest any
    // link can be from it (shoulder offset + every link's length and radius).
    let centre = nalgebra::center(&robot.body.a, &robot.body.b);
    let mut half = 0.0f64;
    for side in ArmSide::BOTH {
        let fk = env.arm_fk(side);
        let links = [fk.shoulder_link, fk.upper_arm, fk.forearm, fk.end_link];
        let reach: f64 = links.iter().map(|c| c.segment_length_m()).sum::<f64>()
            + links.iter().map(|c| c.radius_m).fold(0.0, f64::max);
        half = half.max((fk.shoulder - centre).norm() + reach);
    }
    half = half.max(robot.body.segment_length_m() / 2.0 + robot.body.radius_m) * 1.05;
    let scale = height as f64 / (2.0 * half);
    let width = 2 * height;
    let mut image = Array3::from_shape_fn((height, width, 3), |(_, _, c)| BACKGROUND[c]);
    for (v, (axes, depth)) in VIEWS.into_iter().enumerate() {
        let x0 = v * height;
        // Top view: +y to the left on the image (seen from above, x forward = up). Front view:
        // seen from +x, +y to the right.
        let flip = if v == 0 { -1.0 } else { 1.0 };
        let to_px = |p: &nalgebra::Point3<f64>| {
            let u = flip * (p[axes[0]] - centre[axes[0]]) * scale + height as f64 / 2.0;
            let w = -(p[axes[1]] - centre[axes[1]]) * scale + height as f64 / 2.0;
            (u, w)
        };
        let mut order: Vec<usize> = (0..capsules.len()).collect();
        // Farthest first: both viewers look down their depth axis from its + side (from +z above,
        // from +x in front), so the smallest depth is drawn first.
        order.sort_by(|&a, &b| {
            let da = capsules[a].0.a[depth] + capsules[a].0.b[depth];
            let db = capsules[b].0.a[depth] + capsules[b].0.b[depth];
            da.total_cmp(&db)
        });
        for k in order {
            let (c, colour) = capsules[k];
            let a = to_px(&c.a);
            let b = to_px(&c.b);
            fill_capsule(&mut image, x0, height, a, b, c.radius_m * scale, colour);
        }
        for side in ArmSide::BOTH {
            let t = env.target_tool(side).translation.vector;
            let p = to_px(&nalgebra::Point3::from(t));
            fill_cross(&mut image, x0, height, p, (0.02 * scale).max(3.0), TARGET);
        }
        if v == 1 {
            for y in 0..height {
                image[(y, x0, 0)] = 200;
                image[(y, x0, 1)] = 200;
                image[(y, x0, 2)] = 200;
            }
        }
    }
    image
}

fn put(image: &mut Array3<u8>, x0: usize, size: usize, u: i64, w: i64, colour: [u8; 3]) {
    if u < 0 || w < 0 || u as usize >= size || w as usize >= size {
        return;
    }
    for (c, v) in colour.into_iter().enumerate() {
        image[(w as usize, x0 + u as usize, c)] = v;
    }
}

/// Every pixel whose centre lies within `r` of the segment a–b (pixel coordinates).
fn fill_capsule(
    image: &mut Array3<u8>,
    x0: usize,
    size: usize,
    a: (f64, f64),
    b: (f64, f64),
    r: f64,
    colour: [u8; 3],
) {
    let r = r.max(1.0);
    let (lo_u, hi_u) = (a.0.min(b.0) - r, a.0.max(b.0) + r);
    let (lo_w, hi_w) = (a.1.min(b.1) - r, a.1.max(b.1) + r);
    let (du, dw) = (b.0 - a.0, b.1 - a.1);
    let len2 = du * du + dw * dw;
    for w in (lo_w.floor() as i64)..=(hi_w.ceil() as i64) {
        for u in (lo_u.floor() as i64)..=(hi_u.ceil() as i64) {
            let (pu, pw) = (u as f64 + 0.5, w as f64 + 0.5);
            let t = if len2 > 0.0 {
                (((pu - a.0) * du + (pw - a.1) * dw) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (eu, ew) = (pu - (a.0 + t * du), pw - (a.1 + t * dw));
            let d = (eu * eu + ew * ew).sqrt();
            if d <= r {
                // Darker toward the rim.
                let shade = 1.0 - 0.35 * (d / r).powi(2);
                let c = colour.map(|v| (f64::from(v) * shade) as u8);
                put(image, x0, size, u, w, c);
            }
        }
    }
}

fn fill_cross(
    image: &mut Array3<u8>,
    x0: usize,
    size: usize,
    p: (f64, f64),
    r: f64,
    colour: [u8; 3],
) {
    let (u, w) = (p.0 as i64, p.1 as i64);
    let r = r as i64;
    for k in -r..=r {
        for t in -1..=1 {
            put(image, x0, size, u + k, w + t, colour);
            put(image, x0, size, u + t, w + k, colour);
        }
    }
}
