//! `rrt-connect` (Kuffner & LaValle 2000, MoveIt's default planner): bidirectional RRT in the
//! 14-D joint space of both arms, with the environment's collision rule (Table 4 limits plus a
//! clearance margin) and the joint limits as the free space, every edge checked at a fixed joint
//! resolution, deterministic shortcutting, then replayed at the joint speed limit.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::joint_linear::SPEED_MARGIN;
use super::planner::{Command, Planner, sync_step};
use crate::env::DualArmEnv;
use crate::robot::{ArmSide, DualArmRobot};
use crate::task::{Task, hash_task, pair_in_collision};

/// Both arms' joints: right 0..7, left 7..14 (rad).
pub type Joints14 = [f64; 14];

/// RRT-Connect settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RrtConfig {
    /// Largest tree extension, Euclidean in the 14-D joint space (default: 0.3 rad).
    pub step_rad: f64,
    /// Largest joint change between two checked configurations along an edge (default:
    /// 0.005 rad): a point of an arm then moves at most ~1 cm between checks, finer than every
    /// Table 4 limit (≥ 0.10 m) and covered by the margin.
    pub edge_resolution_rad: f64,
    /// Added to every Table 4 limit while planning, so the replayed configurations (which lie
    /// between the checked ones) keep the real limits (default: 0.02 m). Dropped for a task whose
    /// start or goal is closer than that.
    pub clearance_margin_m: f64,
    /// Extensions of either tree before giving up (default: 3000).
    pub max_iterations: usize,
    /// Random shortcut attempts on the found path (default: 100).
    pub shortcut_tries: usize,
    /// Seed; each task's RNG derives from it and the task's joints (default: 0).
    pub seed: u64,
}

impl Default for RrtConfig {
    fn default() -> Self {
        Self {
            step_rad: 0.3,
            edge_resolution_rad: 0.005,
            clearance_margin_m: 0.02,
            max_iterations: 3000,
            shortcut_tries: 100,
            seed: 0,
        }
    }
}

/// A collision-free joint path from start to goal.
#[derive(Clone, Debug, PartialEq)]
pub struct RrtPath {
    /// Waypoints, start first, goal last; consecutive ones joined by checked straight edges.
    pub waypoints: Vec<Joints14>,
    /// Tree extensions used.
    pub iterations: usize,
    /// Clearance margin the path was checked with (m).
    pub margin_m: f64,
}

fn split(q: &Joints14) -> ([f64; 7], [f64; 7]) {
    let mut r = [0.0; 7];
    let mut l = [0.0; 7];
    r.copy_from_slice(&q[..7]);
    l.copy_from_slice(&q[7..]);
    (r, l)
}

fn join(r: &[f64; 7], l: &[f64; 7]) -> Joints14 {
    std::array::from_fn(|i| if i < 7 { r[i] } else { l[i - 7] })
}

fn dist2(a: &Joints14, b: &Joints14) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

fn linf(a: &Joints14, b: &Joints14) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn lerp(a: &Joints14, b: &Joints14, t: f64) -> Joints14 {
    std::array::from_fn(|i| a[i] + (b[i] - a[i]) * t)
}

/// The free-space test: both arms within their joint limits and no link pair closer than its
/// (inflated) limit.
struct FreeSpace<'a> {
    robot: &'a DualArmRobot,
    limits_m: [f64; 15],
    resolution_rad: f64,
}

impl FreeSpace<'_> {
    fn is_free(&self, q: &Joints14) -> bool {
        let (r, l) = split(q);
        self.robot.right.within_limits(&r)
            && self.robot.left.within_limits(&l)
            && !pair_in_collision(
                self.robot,
                &self.limits_m,
                &self.robot.right.fk(&r),
                &self.robot.left.fk(&l),
            )
    }

    /// Every configuration of the edge a → b at the resolution, `a` excluded.
    fn edge_free(&self, a: &Joints14, b: &Joints14) -> bool {
        let n = (linf(a, b) / self.resolution_rad).ceil().max(1.0) as usize;
        (1..=n).all(|k| self.is_free(&lerp(a, b, k as f64 / n as f64)))
    }
}

struct Tree {
    nodes: Vec<Joints14>,
    parent: Vec<usize>,
}

enum Extend {
    Trapped,
    Advanced,
    Reached,
}

impl Tree {
    fn new(root: Joints14) -> Self {
        Self {
            nodes: vec![root],
            parent: vec![0],
        }
    }

    fn nearest(&self, q: &Joints14) -> usize {
        let mut best = (0, f64::INFINITY);
        for (i, n) in self.nodes.iter().enumerate() {
            let d = dist2(n, q);
            if d < best.1 {
                best = (i, d);
            }
        }
        best.0
    }

    fn extend(&mut self, q: &Joints14, space: &FreeSpace, step: f64) -> Extend {
        let near = self.nearest(q);
        let from = self.nodes[near];
        let d = dist2(&from, q).sqrt();
        let (new, reached) = if d <= step {
            (*q, true)
        } else {
            (lerp(&from, q, step / d), false)
        };
        if !space.edge_free(&from, &new) {
            return Extend::Trapped;
        }
        self.nodes.push(new);
        self.parent.push(near);
        if reached {
            Extend::Reached
        } else {
            Extend::Advanced
        }
    }

    /// Root → node `i`.
    fn path_to(&self, mut i: usize) -> Vec<Joints14> {
        let mut path = vec![self.nodes[i]];
        while i != 0 {
            i = self.parent[i];
            path.push(self.nodes[i]);
        }
        path.reverse();
        path
    }
}

fn sample(robot: &DualArmRobot, rng: &mut ChaCha8Rng) -> Joints14 {
    let (lr, ll) = (robot.right.limits(), robot.left.limits());
    let r: [f64; 7] = std::array::from_fn(|i| rng.random_range(lr.lower_rad[i]..=lr.upper_rad[i]));
    let l: [f64; 7] = std::array::from_fn(|i| rng.random_range(ll.lower_rad[i]..=ll.upper_rad[i]));
    join(&r, &l)
}

/// Plans a path from `start` to `goal` (both arms), or `None` if none was found in
/// `config.max_iterations` extensions (or start / goal are not free at the real limits).
pub fn plan_rrt_connect(
    robot: &DualArmRobot,
    limits_m: &[f64; 15],
    start: &Joints14,
    goal: &Joints14,
    config: &RrtConfig,
    rng: &mut ChaCha8Rng,
) -> Option<RrtPath> {
    let mut space = FreeSpace {
        robot,
        limits_m: limits_m.map(|l| l + config.clearance_margin_m),
        resolution_rad: config.edge_resolution_rad,
    };
    let mut margin_m = config.clearance_margin_m;
    if !space.is_free(start) || !space.is_free(goal) {
        space.limits_m = *limits_m;
        margin_m = 0.0;
        if !space.is_free(start) || !space.is_free(goal) {
            return None;
        }
    }
    let mut waypoints = if space.edge_free(start, goal) {
        Some((vec![*start, *goal], 0))
    } else {
        connect_trees(&space, start, goal, config, rng)
    }?;
    shortcut(&space, &mut waypoints.0, config.shortcut_tries, rng);
    Some(RrtPath {
        waypoints: waypoints.0,
        iterations: waypoints.1,
        margin_m,
    })
}

fn connect_trees(
    space: &FreeSpace,
    start: &Joints14,
    goal: &Joints14,
    config: &RrtConfig,
    rng: &mut ChaCha8Rng,
) -> Option<(Vec<Joints14>, usize)> {
    // trees[0] grows from the start; `a` is the tree extended toward the sample this iteration.
    let mut trees = [Tree::new(*start), Tree::new(*goal)];
    let mut a = 0;
    for iteration in 1..=config.max_iterations {
        let q_rand = sample(space.robot, rng);
        if !matches!(
            trees[a].extend(&q_rand, space, config.step_rad),
            Extend::Trapped
        ) {
            let q_new = *trees[a].nodes.last().expect("just added");
            let b = 1 - a;
            let connected = loop {
                match trees[b].extend(&q_new, space, config.step_rad) {
                    Extend::Advanced => continue,
                    Extend::Reached => break true,
                    Extend::Trapped => break false,
                }
            };
            if connected {
                let from_a = trees[a].path_to(trees[a].nodes.len() - 1);
                let from_b = trees[b].path_to(trees[b].nodes.len() - 1);
                let (mut path, other) = if a == 0 {
                    (from_a, from_b)
                } else {
                    (from_b, from_a)
                };
                // Both halves end at q_new: drop one copy.
                path.pop();
                path.extend(other.into_iter().rev());
                return Some((path, iteration));
            }
        }
        a = 1 - a;
    }
    None
}

/// Random shortcutting with our own seeded RNG (`rrt::smooth_path` uses `thread_rng`).
fn shortcut(space: &FreeSpace, path: &mut Vec<Joints14>, tries: usize, rng: &mut ChaCha8Rng) {
    for _ in 0..tries {
        if path.len() < 3 {
            return;
        }
        let i = rng.random_range(0..path.len() - 2);
        let j = rng.random_range(i + 2..path.len());
        if space.edge_free(&path[i], &path[j]) {
            path.drain(i + 1..j);
        }
    }
}

/// The RRT-Connect planner: plans at the task's start, then follows the path, the fastest
/// joint just under the singularity speed.
#[derive(Clone, Debug, Default)]
pub struct RrtConnect {
    /// Planner settings.
    pub config: RrtConfig,
    path: Option<RrtPath>,
    next: usize,
    cursor: Joints14,
}

impl RrtConnect {
    /// A planner with these settings.
    pub fn new(config: RrtConfig) -> Self {
        Self {
            config,
            ..Self::default()
        }
    }

    /// The path of the current task, if one was found.
    pub fn path(&self) -> Option<&RrtPath> {
        self.path.as_ref()
    }
}

impl Planner for RrtConnect {
    fn name(&self) -> &str {
        "rrt-connect"
    }

    fn takes_turns(&self) -> bool {
        true
    }

    fn plan(&mut self, env: &DualArmEnv, task: &Task) -> bool {
        let mut rng = ChaCha8Rng::seed_from_u64(hash_task(self.config.seed, task));
        let start = join(&task.right.start_joints, &task.left.start_joints);
        let goal = join(&task.right.target_joints, &task.left.target_joints);
        let limits = env.config().collision_limits.as_array();
        self.path = plan_rrt_connect(env.robot(), &limits, &start, &goal, &self.config, &mut rng);
        self.next = 1;
        self.cursor = start;
        self.path.is_some()
    }

    fn command(&mut self, env: &DualArmEnv) -> Command {
        let max_step = SPEED_MARGIN * env.config().planner_joint_step_rad();
        let current = join(env.joints(ArmSide::Right), env.joints(ArmSide::Left));
        let Some(path) = &self.path else {
            let (r, l) = split(&current);
            return Command::Joints([r, l]);
        };
        // Lag of the moving arms behind the cursor (an arm that reached is held by the env).
        let lag = (0..14)
            .filter(|&i| !env.reached(if i < 7 { ArmSide::Right } else { ArmSide::Left }))
            .map(|i| (self.cursor[i] - current[i]).abs())
            .fold(0.0, f64::max);
        // Kinematic mode has no lag; in dynamic mode the measured joints trail a jumping
        // setpoint by about one step (`env/tests/dynamic.rs`), and after a hold the cursor waits.
        if lag <= 2.0 * max_step {
            // Advance the cursor by one cycle's L∞ budget along the waypoints.
            let mut budget = max_step;
            while budget > 0.0 && self.next < path.waypoints.len() {
                let w = path.waypoints[self.next];
                let d = linf(&self.cursor, &w);
                if d <= budget {
                    self.cursor = w;
                    budget -= d;
                    self.next += 1;
                } else {
                    self.cursor = lerp(&self.cursor, &w, budget / d);
                    budget = 0.0;
                }
            }
        }
        let (cr, cl) = split(&self.cursor);
        let (qr, ql) = split(&current);
        Command::Joints([sync_step(&qr, &cr, max_step), sync_step(&ql, &cl, max_step)])
    }
}
