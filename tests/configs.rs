//! Every shipped config parses and validates; broken configs fail with the file and key named.

use std::path::{Path, PathBuf};
use std::process::Command;

use dual_arm_env::DualArmRobot;
use dual_arm_sac::train::TrainConfig;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn every_file_in_configs_parses_validates_and_loads_its_robot() {
    let mut seen = 0;
    for entry in std::fs::read_dir(root().join("configs")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let config = TrainConfig::load(&path).unwrap_or_else(|e| panic!("{e}"));
        DualArmRobot::load(&config.robot.role_map)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        seen += 1;
    }
    assert!(
        seen >= 8,
        "default, paper, smoke and five ablations: saw {seen}"
    );
}

#[test]
fn the_ablation_configs_switch_exactly_one_thing_off() {
    let default = TrainConfig::load(&root().join("configs/default.toml")).unwrap();
    for (name, dim) in [
        ("no-jinfo", 42),
        ("no-rlim", 54),
        ("no-thetatar", 48),
        ("no-quatrev", 51),
        ("no-constant", 55),
    ] {
        let c = TrainConfig::load(&root().join(format!("configs/ablation-{name}.toml"))).unwrap();
        assert_eq!(c.sac.obs_dim, dim, "{name}");
        let mut normalised = c.clone();
        normalised.env.observation = default.env.observation;
        normalised.env.reward = default.env.reward;
        normalised.sac.obs_dim = default.sac.obs_dim;
        assert_eq!(
            normalised, default,
            "{name} differs from default.toml in more than its switch"
        );
        assert_ne!(c, default);
    }
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// Runs the train binary on a config and returns (exit code, stderr).
fn train_bin(config: &Path) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_train"))
        .arg("--config")
        .arg(config)
        .arg("--run-dir")
        .arg(config.with_extension("run"))
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn broken_configs_fail_naming_the_file_and_the_key() {
    let dir = std::env::temp_dir().join(format!("dual-arm-sac-configs-{}", std::process::id()));
    let smoke = std::fs::read_to_string(root().join("configs/smoke.toml")).unwrap();
    let role_map = root().join("models/dual_arm_iiwa.toml");
    let smoke = smoke.replace(
        "../models/dual_arm_iiwa.toml",
        &role_map.display().to_string(),
    );
    let cases = [
        (
            "unknown-key.toml",
            smoke.replace("max_steps = 60", "max_steps = 60\nmax_stepz = 3"),
            "max_stepz",
        ),
        (
            "wrong-type.toml",
            smoke.replace("batch_size = 32", "batch_size = \"32\""),
            "batch_size",
        ),
        (
            "out-of-range.toml",
            smoke.replace("update_every = 2", "update_every = 0"),
            "train.update_every",
        ),
        (
            "bad-tau.toml",
            smoke.replace("[sac]", "[sac]\ntau = 1.5"),
            "tau",
        ),
        (
            "bad-joint-speed-weights.toml",
            smoke.replace(
                "max_steps = 60",
                "max_steps = 60\njoint_speed_weights = [1.0, 3.0, 1.0, -3.0, 1.0, 3.0, 1.0]",
            ),
            "joint_speed_weights",
        ),
        (
            "bad-joint-limit.toml",
            smoke.replace("max_steps = 60", "max_steps = 60\njoint_limit = \"stop\""),
            "joint_limit",
        ),
        (
            "bad-self-collision.toml",
            smoke.replace(
                "max_steps = 60",
                "max_steps = 60\nself_collision = \"bounce\"",
            ),
            "self_collision",
        ),
        (
            "bad-hindsight.toml",
            smoke.replace("[train]", "[train]\nhindsight_relabels = -1"),
            "hindsight_relabels",
        ),
        (
            "retired-residual-key.toml",
            smoke.replace("max_steps = 60", "max_steps = 60\nresidual_scale = 0.01"),
            "residual_scale",
        ),
        (
            "missing-urdf.toml",
            smoke.replace(&role_map.display().to_string(), "/nonexistent/robot.toml"),
            "role_map",
        ),
        (
            "obs-mismatch.toml",
            smoke.replace("[sac]", "[env.observation]\nr_lim = false\n\n[sac]"),
            "sac.obs_dim",
        ),
    ];
    for (name, text, key) in cases {
        let path = write(&dir, name, &text);
        let (code, stderr) = train_bin(&path);
        assert_ne!(code, 0, "{name} must fail");
        assert!(
            stderr.contains(name),
            "{name}: the message names the file: {stderr}"
        );
        assert!(
            stderr.contains(key),
            "{name}: the message names `{key}`: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
        assert!(
            !path.with_extension("run").join("checkpoint").exists(),
            "{name}: no partial run left"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
