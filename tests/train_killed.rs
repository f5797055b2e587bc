//! `train` killed with SIGKILL at random moments — between checkpoints and inside checkpoint
//! writes — continues with `--resume` every time, and its metrics and rounds end up equal to an
//! uninterrupted run's, and so does the average policy it leaves: every write is durable and
//! whole, and resume continues exactly.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use dual_arm_sac::sac::PolicyInference;
use dual_arm_sac::train::TrainConfig;
use dual_arm_sac::train::metrics::{IntervalRow, read_metrics};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// At least this many kills, and at least this many of them inside a checkpoint write.
const KILLS: usize = 20;
const KILLS_IN_A_WRITE: usize = 3;
/// Past this many kills without enough inside writes the test fails.
const MAX_KILLS: usize = 120;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dual-arm-sac-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// smoke.toml with a checkpoint every 20 steps, so that a good share of the run is spent writing
/// checkpoints (and a kill lands inside one).
fn config(dir: &Path) -> PathBuf {
    let path = dir.join("killed.toml");
    let text = format!(
        "extends = \"{}\"\n[train]\ncheckpoint_every = 20\nlog_every = 10\n",
        root().join("configs/smoke.toml").display()
    );
    std::fs::write(&path, text).unwrap();
    path
}

fn start(config: &Path, run: &Path) -> Child {
    let mut command = Command::new(env!("CARGO_BIN_EXE_train"));
    // A checkpoint set aside by a kill between its two renames counts: resume puts it back.
    if run.join("checkpoint").exists() || has_siblings(run, ".checkpoint.old-") {
        command.arg("--resume").arg(run);
    } else {
        // Killed before its first checkpoint: a run starts again from scratch.
        let _ = std::fs::remove_dir_all(run);
        command
            .arg("--config")
            .arg(config)
            .arg("--run-dir")
            .arg(run);
    }
    command
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn has_siblings(dir: &Path, prefix: &str) -> bool {
    std::fs::read_dir(dir).is_ok_and(|entries| {
        entries
            .flatten()
            .any(|e| e.file_name().to_string_lossy().starts_with(prefix))
    })
}

/// The temporaries and set-aside versions a killed writer left in the run (hidden entries of
/// the run folder, its checkpoint and its policy snapshots).
fn leftovers(run: &Path) -> Vec<String> {
    let mut found = Vec::new();
    for folder in [
        run.to_path_buf(),
        run.join("checkpoint"),
        run.join("policies"),
    ] {
        for entry in std::fs::read_dir(&folder).into_iter().flatten().flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') {
                found.push(folder.join(name).display().to_string());
            }
        }
    }
    found
}

/// Whether the killed process left a half-written checkpoint or policy snapshot behind.
fn killed_inside_a_write(run: &Path) -> bool {
    leftovers(run)
        .iter()
        .any(|p| p.contains(".checkpoint.") || p.contains("/policies/."))
}

/// The columns that do not depend on the wall clock.
fn deterministic(rows: Vec<IntervalRow>) -> Vec<IntervalRow> {
    rows.into_iter()
        .map(|r| IntervalRow {
            wall_s: 0.0,
            env_steps_per_s: 0.0,
            updates_per_s: 0.0,
            ..r
        })
        .collect()
}

fn finish(child: Child) {
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A finished run's metrics and rounds equal the uninterrupted run's.
fn assert_same_as_whole(run: &Path, whole: &Path, kills: usize) {
    assert_eq!(
        deterministic(read_metrics(&run.join("metrics.csv")).unwrap()),
        deterministic(read_metrics(&whole.join("metrics.csv")).unwrap()),
        "metrics after {kills} kills and resumes"
    );
    assert_eq!(
        std::fs::read_to_string(run.join("evaluations.csv")).unwrap(),
        std::fs::read_to_string(whole.join("evaluations.csv")).unwrap(),
        "evaluations after {kills} kills and resumes"
    );
    assert_eq!(
        std::fs::read_to_string(run.join("rounds.csv")).unwrap(),
        std::fs::read_to_string(whole.join("rounds.csv")).unwrap(),
        "rounds after {kills} kills and resumes"
    );
    // The deployable policy (the average of the snapshots in its window) too, weight for weight
    // (the file's parameter ids differ by process): a kill between a checkpoint and its snapshot
    // must not drop the snapshot from the average.
    let config = TrainConfig::load(&whole.join("checkpoint/config.toml")).unwrap();
    for side in ["right", "left"] {
        let weights = |d: &Path| {
            PolicyInference::load(d.join("average/checkpoint").join(side), &config.sac)
                .unwrap()
                .policy()
                .mlp
                .to_weights()
        };
        assert!(
            weights(run) == weights(whole),
            "{side} average policy after {kills} kills and resumes"
        );
    }
    assert_eq!(
        leftovers(run),
        Vec::<String>::new(),
        "the last resume cleans up"
    );
}

#[test]
fn train_killed_at_random_moments_resumes_to_the_uninterrupted_run() {
    let dir = scratch("killed");
    let config = config(&dir);
    let whole = dir.join("whole");
    let started = Instant::now();
    finish(start(&config, &whole));
    let whole_s = started.elapsed().as_secs_f64();

    let run = dir.join("killed");
    let mut rng = ChaCha8Rng::seed_from_u64(27);
    let (mut kills, mut in_write, mut finished) = (0, 0, 0);
    while kills < KILLS || in_write < KILLS_IN_A_WRITE {
        assert!(
            kills < MAX_KILLS,
            "{kills} kills, only {in_write} inside a write"
        );
        let mut child = start(&config, &run);
        // Anywhere from the process start to the end of a whole run.
        let deadline =
            Instant::now() + Duration::from_secs_f64(rng.random_range(0.0..1.0) * whole_s);
        while Instant::now() < deadline && child.try_wait().unwrap().is_none() {
            std::thread::sleep(Duration::from_millis(2));
        }
        if child.try_wait().unwrap().is_some() {
            // It reached the end first: check it, and start a new series of kills.
            finish(child);
            assert_same_as_whole(&run, &whole, kills);
            finished += 1;
            std::fs::remove_dir_all(&run).unwrap();
            continue;
        }
        child.kill().unwrap(); // SIGKILL
        let _ = child.wait();
        kills += 1;
        in_write += usize::from(killed_inside_a_write(&run));
    }
    // The last series resumed to the end.
    finish(start(&config, &run));
    assert_same_as_whole(&run, &whole, kills);
    eprintln!(
        "{kills} kills ({in_write} inside a checkpoint write), {} runs resumed to the end \
         (a whole run {whole_s:.1} s)",
        finished + 1
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
