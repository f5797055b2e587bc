//! Writes a `VecEnv` trajectory (actions and everything the environment returned) for the Python
//! package's parity test, `python/tests/test_parity.py`, which replays the actions through
//! `dual_arm_env.VecEnv` and requires bit-identical results. The file lands in Cargo's
//! `CARGO_TARGET_TMPDIR` (`<target>/tmp/python_parity_{vec,single}.json`), where the Python test looks.
//! Each file carries `source_stamp`, a hash of the sources that made it (`STAMPED_FILES`), which
//! the Python test recomputes from the tree and requires equal: a file left by an older `cargo
//! test` fails there instead of being compared with itself.

use std::path::Path;
use std::sync::Arc;

use dual_arm_env::config_file::ConfigFile;
use dual_arm_env::env::ArmStep;
use dual_arm_env::planners::{Command, Planner, WorkspaceLinear};
use dual_arm_env::vec_env::VecEnv;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};

const SEED: u64 = 11;
const MAX_STEPS: usize = 300;
const STEPS: usize = 700;
/// Eq. 25 over the joint limits (±180° for the continuous joints) instead of default.toml's
/// calibrated ranges, whose central poses left 700 cycles of these drivers without an event.
const TASK_JOINT_RANGES_DEG: [[f64; 2]; 7] = [
    [-180.0, 180.0],
    [-30.0, 210.0],
    [-180.0, 180.0],
    [5.0, 175.0],
    [-180.0, 180.0],
    [-130.0, 130.0],
    [-180.0, 180.0],
];

/// What decides the trajectories, relative to the repository: every file under these folders,
/// and these files. `python/tests/test_parity.py` hashes the same list.
const STAMPED_DIRS: [&str; 1] = ["env/src"];
const STAMPED_FILES: [&str; 6] = [
    "env/Cargo.toml",
    "env/tests/python_parity.rs",
    "Cargo.lock",
    "configs/default.toml",
    "models/dual_arm.toml",
    "models/dual_arm.urdf",
];

/// FNV-1a (64 bit) over each file's repository-relative path (with `/`), a 0 byte, its bytes
/// and a 0 byte, files in path order. A staleness check, not a security one: a hash that the
/// Python test can redo in a few lines without a dependency on either side.
fn source_stamp(repo: &Path) -> String {
    fn walk(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(&path, out);
            } else {
                out.push(path);
            }
        }
    }
    let mut files = Vec::new();
    for d in STAMPED_DIRS {
        walk(&repo.join(d), &mut files);
    }
    files.extend(STAMPED_FILES.iter().map(|f| repo.join(f)));
    let mut named: Vec<(String, std::path::PathBuf)> = files
        .into_iter()
        .map(|p| {
            let rel = p.strip_prefix(repo).unwrap().components();
            let rel: Vec<_> = rel.map(|c| c.as_os_str().to_str().unwrap()).collect();
            (rel.join("/"), p)
        })
        .collect();
    named.sort();
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            hash = (hash ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for (rel, path) in &named {
        eat(rel.as_bytes());
        eat(&[0]);
        eat(&std::fs::read(path).unwrap());
        eat(&[0]);
    }
    format!("fnv1a64:{hash:016x}")
}

/// How one environment of the trajectory acts.
#[derive(Clone, Copy)]
enum Driver {
    /// The workspace-linear line: reaches (terminations, waits, curriculum).
    Line,
    /// Uniform random actions: events and truncations.
    Random,
    /// The line through noise.
    NoisyLine,
}

/// Totals of what a trajectory exercised.
#[derive(Default)]
struct Counts {
    terminated: usize,
    truncated: usize,
    ended: usize,
    events: usize,
}

fn observations(v: &VecEnv) -> Value {
    let rows: Vec<Value> = v
        .envs()
        .iter()
        .map(|e| {
            json!([
                e.observation(dual_arm_env::ArmSide::Right),
                e.observation(dual_arm_env::ArmSide::Left)
            ])
        })
        .collect();
    Value::Array(rows)
}

fn events(a: &ArmStep) -> [bool; 4] {
    let e = a.events;
    [e.self_collision, e.joint_limit, e.reach, e.singularity]
}

/// Steps a `VecEnv` of `drivers.len()` environments and writes `<target>/tmp/<name>`.
fn write_trajectory(name: &str, drivers: &[Driver]) -> Counts {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/default.toml");
    let (mut file, robot) = ConfigFile::load(&path).unwrap();
    file.env.num_envs = drivers.len();
    file.env.max_steps = MAX_STEPS;
    file.env.task_joint_ranges_deg = Some(TASK_JOINT_RANGES_DEG);
    let robot = Arc::new(robot);
    let mut v = VecEnv::new(robot, &file.env, SEED).unwrap();
    let mut planner = WorkspaceLinear::default();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let initial = observations(&v);
    let dim = v.envs()[0].spec().dim();
    let mut steps = Vec::with_capacity(STEPS);
    let mut counts = Counts::default();
    for _ in 0..STEPS {
        let actions: Vec<[[f32; 8]; 2]> = v
            .envs()
            .iter()
            .enumerate()
            .map(|(i, e)| {
                let Command::Actions(line) = planner.command(e) else {
                    unreachable!("workspace-linear commands tool actions")
                };
                let noise = |a: [f32; 8], rng: &mut ChaCha8Rng, s: f32| {
                    a.map(|x| (x + s * rng.random_range(-1.0f32..=1.0)).clamp(-1.0, 1.0))
                };
                match drivers[i] {
                    Driver::Line => line,
                    Driver::Random => [
                        noise([0.0; 8], &mut rng, 1.0),
                        noise([0.0; 8], &mut rng, 1.0),
                    ],
                    Driver::NoisyLine => {
                        [noise(line[0], &mut rng, 0.5), noise(line[1], &mut rng, 0.5)]
                    }
                }
            })
            .collect();
        let results: Vec<_> = v
            .step(&actions)
            .unwrap()
            .iter()
            .flatten()
            .copied()
            .collect();
        let arm = |f: &dyn Fn(&ArmStep) -> Value| -> Value {
            Value::Array(
                results
                    .iter()
                    .map(|r| json!([f(&r.right), f(&r.left)]))
                    .collect(),
            )
        };
        for r in &results {
            for a in [&r.right, &r.left] {
                counts.terminated += usize::from(a.terminated);
                counts.truncated += usize::from(a.truncated);
                counts.events += usize::from(a.events.any());
            }
            counts.ended += usize::from(r.round_ended);
        }
        steps.push(json!({
            "actions": actions,
            "observations": observations(&v),
            "final_observations": arm(&|a| json!(&a.observation[..dim])),
            "rewards": arm(&|a| json!(a.reward)),
            "terminated": arm(&|a| json!(a.terminated)),
            "truncated": arm(&|a| json!(a.truncated)),
            "active": arm(&|a| json!(a.active)),
            "held": arm(&|a| json!(a.held)),
            "events": arm(&|a| json!(events(a))),
            "round_ended": results.iter().map(|r| r.round_ended).collect::<Vec<_>>(),
        }));
    }
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let out = json!({
        "source_stamp": source_stamp(&repo),
        "config": std::fs::canonicalize(&path).unwrap(),
        "seed": SEED,
        "num_envs": drivers.len(),
        "max_steps": MAX_STEPS,
        "task_joint_ranges_deg": TASK_JOINT_RANGES_DEG,
        "initial_observations": initial,
        "curriculum_rounds_completed": v.curriculum().rounds_completed,
        "steps": steps,
    });
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
    std::fs::create_dir_all(dir).unwrap();
    // Written whole, then renamed: a reader never sees half a file.
    let tmp = dir.join(format!("{name}.tmp"));
    std::fs::write(&tmp, serde_json::to_vec(&out).unwrap()).unwrap();
    std::fs::rename(&tmp, dir.join(name)).unwrap();
    counts
}

#[test]
fn write_vec_env_trajectories_for_the_python_parity_test() {
    // Both must exercise what the Python side has to get right.
    let c = write_trajectory(
        "python_parity_vec.json",
        &[Driver::Line, Driver::Random, Driver::NoisyLine],
    );
    assert!(c.terminated >= 2, "{} terminations", c.terminated);
    assert!(c.truncated >= 2, "{} truncations", c.truncated);
    assert!(c.ended >= 3, "{} round ends", c.ended);
    assert!(c.events >= 10, "{} arm-cycles with events", c.events);
    // One environment: its curriculum is the Python `parallel_env`'s, round after round.
    let c = write_trajectory("python_parity_single.json", &[Driver::NoisyLine]);
    assert!(c.terminated >= 2, "{} terminations", c.terminated);
    assert!(c.ended >= 2, "{} round ends", c.ended);
}
