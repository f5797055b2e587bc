//! Every shipped config parses and validates; broken configs fail with the file and key named.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

use dual_arm_env::DualArmRobot;
use dual_arm_env::observation::ObservationSpec;
use dual_arm_sac::evaluate::Table8Row;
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
        seen >= 9,
        "default, all-inputs, paper, smoke and five ablations: saw {seen}"
    );
}

/// A resolved config as `dotted.key -> value` (tables flattened; arrays and scalars as values).
fn flatten(config: &TrainConfig) -> BTreeMap<String, toml::Value> {
    fn walk(prefix: &str, value: toml::Value, out: &mut BTreeMap<String, toml::Value>) {
        match value {
            toml::Value::Table(table) => {
                for (k, v) in table {
                    let key = if prefix.is_empty() {
                        k
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(&key, v, out);
                }
            }
            other => {
                out.insert(prefix.to_string(), other);
            }
        }
    }
    let mut out = BTreeMap::new();
    walk("", toml::Value::try_from(config).unwrap(), &mut out);
    out
}

/// The keys a config's `# changes: a, b` header names.
fn header_changes(text: &str, path: &Path) -> BTreeSet<String> {
    let line = text
        .lines()
        .take_while(|l| l.starts_with('#'))
        .find_map(|l| l.strip_prefix("# changes:"))
        .unwrap_or_else(|| panic!("{}: no `# changes:` line in its header", path.display()));
    line.split(',').map(|k| k.trim().to_string()).collect()
}

/// The file a config's `extends = "…"` line names, beside it.
fn base_of(text: &str, path: &Path) -> PathBuf {
    let name = text
        .lines()
        .find_map(|l| l.strip_prefix("extends = \""))
        .and_then(|rest| rest.strip_suffix('"'))
        .unwrap_or_else(|| panic!("{}: no `extends = \"…\"` line", path.display()));
    path.with_file_name(name)
}

/// The keys in which two resolved configs differ (sac.obs_dim follows from the observation
/// groups and is checked on its own).
fn differing_keys(a: &TrainConfig, b: &TrainConfig) -> BTreeSet<String> {
    let (a, b) = (flatten(a), flatten(b));
    let union: BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    union
        .into_iter()
        .filter(|k| k.as_str() != "sac.obs_dim" && a.get(*k) != b.get(*k))
        .cloned()
        .collect()
}

#[test]
fn every_config_differs_from_the_file_it_extends_in_exactly_the_keys_its_header_names() {
    let mut ablations = 0;
    for entry in std::fs::read_dir(root().join("configs")).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if !name.ends_with(".toml") || name == "default.toml" {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let base_path = base_of(&text, &path);
        let base = TrainConfig::load(&base_path).unwrap();
        let config = TrainConfig::load(&path).unwrap();
        assert_eq!(
            config.sac.obs_dim,
            ObservationSpec::new(config.env.observation).dim(),
            "{name}"
        );
        let differing = differing_keys(&config, &base);
        assert_eq!(
            differing,
            header_changes(&text, &path),
            "{name}: the keys that differ from {} (left) and those its header names (right)",
            base_path.display()
        );
        if name.starts_with("ablation-") {
            ablations += 1;
            assert!(
                base_path.ends_with("default.toml") && differing.len() == 1,
                "{name} is default.toml with one key changed: {differing:?}"
            );
        }
    }
    assert_eq!(ablations, 5, "Table 8's five ablations");
}

#[test]
fn the_ablations_switch_off_the_groups_table_8_names() {
    // Table 3's 55 inputs, default.toml's 51 without quat_rev (4), less J_info (13), R_lim (1)
    // or θ_tar (7); each ablation is its own Table 8 row.
    for (name, dim, row) in [
        ("no-jinfo", 38, Table8Row::NoJinfoNoQuatrev),
        ("no-rlim", 50, Table8Row::NoRlimNoQuatrev),
        ("no-thetatar", 44, Table8Row::NoThetatarNoQuatrev),
        ("with-quatrev", 55, Table8Row::All),
        ("no-constant", 51, Table8Row::NoConstantNoQuatrev),
    ] {
        let c = TrainConfig::load(&root().join(format!("configs/ablation-{name}.toml"))).unwrap();
        assert_eq!(c.sac.obs_dim, dim, "{name}");
        assert_eq!(Table8Row::of(&c.env), Ok(row), "{name}");
    }
    let default = TrainConfig::load(&root().join("configs/default.toml")).unwrap();
    assert_eq!(Table8Row::of(&default.env), Ok(Table8Row::NoQuatrev));
}

#[test]
fn extends_merges_tables_key_by_key_and_a_base_role_map_stays_the_base_s() {
    let dir = std::env::temp_dir().join(format!("dual-arm-sac-extends-{}", std::process::id()));
    let default = root().join("configs/default.toml");
    // In another folder: the base's relative role map must still name the base's robot.
    let child = write(
        &dir,
        "child.toml",
        &format!(
            "extends = \"{}\"\n[sac]\npolicy = {{ hidden_width = 64 }}\n[train]\nseed = 3\n",
            default.display()
        ),
    );
    let grandchild = write(
        &dir,
        "grandchild.toml",
        "extends = \"child.toml\"\n[env.observation]\nr_lim = false\n",
    );
    let base = TrainConfig::load(&default).unwrap();
    assert!(TrainConfig::load(&child).unwrap().env.observation.r_lim);
    let c = TrainConfig::load(&grandchild).unwrap();
    assert_eq!(c.robot.role_map, base.robot.role_map);
    assert_eq!(c.sac.policy.hidden_width, 64);
    assert_eq!(c.sac.policy.hidden_layers, base.sac.policy.hidden_layers);
    assert_eq!(c.train.seed, 3);
    assert!(!c.env.observation.r_lim);
    // default.toml's 51 inputs without R_lim's one.
    assert_eq!(c.sac.obs_dim, 50);
    assert_eq!(c.train.total_steps, base.train.total_steps);
    // A cycle is an error naming `extends`, not a stack overflow.
    let a = write(&dir, "a.toml", "extends = \"b.toml\"\n");
    write(&dir, "b.toml", "extends = \"a.toml\"\n");
    let e = TrainConfig::load(&a).unwrap_err().to_string();
    assert!(e.contains("extends") && e.contains("a cycle"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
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
    // smoke.toml written elsewhere, extending default.toml by its absolute path.
    let smoke = std::fs::read_to_string(root().join("configs/smoke.toml")).unwrap();
    let default = root().join("configs/default.toml");
    let smoke = smoke.replace(
        "extends = \"default.toml\"",
        &format!("extends = \"{}\"", default.display()),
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
            smoke.replace("[train]", "[train]\nupdate_every = 0"),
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
            format!("{smoke}\n[robot]\nrole_map = \"/nonexistent/robot.toml\"\n"),
            "role_map",
        ),
        (
            "obs-mismatch.toml",
            smoke.replace(
                "[sac]",
                "[env.observation]\nr_lim = false\n\n[sac]\nobs_dim = 55",
            ),
            "sac.obs_dim",
        ),
        (
            "moving-target-training.toml",
            smoke.replace(
                "max_steps = 60",
                "max_steps = 60\nscenario = \"moving-target\"",
            ),
            "env.scenario",
        ),
        (
            "pick-place-training.toml",
            smoke.replace(
                "max_steps = 60",
                "max_steps = 60\nscenario = \"pick-place\"",
            ),
            "env.scenario = \"pick-place\"",
        ),
        (
            "bad-pick-spacing.toml",
            format!("{smoke}\n[env.pick_place]\npick_spacing_m = 0\n"),
            "pick_place.pick_spacing_m",
        ),
        (
            "bad-moving-target-speed.toml",
            format!("{smoke}\n[env.moving_target]\nspeed_m_s = -0.1\n"),
            "moving_target.speed_m_s",
        ),
        (
            "extends-missing.toml",
            smoke.replace(&default.display().to_string(), "no-such-base.toml"),
            "no-such-base.toml",
        ),
        (
            "extends-not-a-string.toml",
            smoke.replace(&format!("\"{}\"", default.display()), "3"),
            "extends",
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
