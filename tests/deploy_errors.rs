//! Bad input to the deployment side gives a typed error naming the file and field, never a
//! panic: a missing or corrupt bundle, an unknown manifest version, weights that do not fit the
//! manifest, a URDF other than the trained-with one, NaN joints, a non-unit target quaternion,
//! a missing checkpoint.

mod deploy_common;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use deploy_common::{scratch, shipped_bundle};
use dual_arm_sac::deploy::weights::to_safetensors;
use dual_arm_sac::deploy::{DeployError, ExportOptions, Planner, ToolTarget, export_checkpoint};
use dual_arm_sac::sac::LayerWeights;

fn load_err(bundle: &Path) -> (DeployError, String) {
    let err = match Planner::load(bundle) {
        Ok(_) => panic!("{} loaded", bundle.display()),
        Err(e) => e,
    };
    let text = err.to_string();
    (err, text)
}

fn edit_manifest(bundle: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let path = bundle.join("manifest.json");
    let mut value: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    edit(&mut value);
    std::fs::write(&path, serde_json::to_string_pretty(&value).unwrap()).unwrap();
}

fn bundle_for(name: &str) -> (PathBuf, PathBuf) {
    let dir = scratch(name);
    let bundle = shipped_bundle(&dir, false);
    (dir, bundle)
}

#[test]
fn a_missing_bundle_names_the_manifest_file() {
    let dir = scratch("missing");
    let (err, text) = load_err(&dir.join("nowhere"));
    assert!(matches!(err, DeployError::Io { .. }), "{text}");
    assert!(text.contains("nowhere/manifest.json"), "{text}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_corrupt_or_incomplete_manifest_names_the_file_and_field() {
    let (dir, bundle) = bundle_for("corrupt-manifest");
    let path = bundle.join("manifest.json");
    let text = std::fs::read_to_string(&path).unwrap();
    // Cut in the middle, and inside a multi-byte character (the manifest holds θ): both are
    // bad JSON that names the file, not an I/O error.
    let theta = text.find('θ').expect("the manifest holds a θ");
    for cut in [text.len() / 2, theta + 1] {
        std::fs::write(&path, &text.as_bytes()[..cut]).unwrap();
        let (err, msg) = load_err(&bundle);
        assert!(
            matches!(err, DeployError::Manifest { .. }),
            "cut at {cut}: {msg}"
        );
        assert!(
            msg.contains("manifest.json") && msg.contains("not valid JSON"),
            "cut at {cut}: {msg}"
        );
    }

    std::fs::write(&path, &text).unwrap();
    edit_manifest(&bundle, |v| {
        v["robot"].as_object_mut().unwrap().remove("urdf_sha256");
    });
    let (_, msg) = load_err(&bundle);
    assert!(
        msg.contains("`robot`") && msg.contains("urdf_sha256"),
        "{msg}"
    );

    std::fs::write(&path, &text).unwrap();
    edit_manifest(&bundle, |v| v["cycle_s"] = "fast".into());
    let (_, msg) = load_err(&bundle);
    assert!(msg.contains("`cycle_s`"), "{msg}");

    std::fs::write(&path, &text).unwrap();
    edit_manifest(&bundle, |v| {
        v["training_config"]["sac"]["gamma"] = 0.5.into()
    });
    let (_, msg) = load_err(&bundle);
    assert!(msg.contains("`training_config_sha256`"), "{msg}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_unknown_manifest_version_is_named() {
    let (dir, bundle) = bundle_for("version");
    edit_manifest(&bundle, |v| v["format_version"] = 2.into());
    let (err, msg) = load_err(&bundle);
    assert!(
        matches!(
            err,
            DeployError::UnsupportedVersion {
                found: 2,
                supported: 1,
                ..
            }
        ),
        "{msg}"
    );
    assert!(
        msg.contains("manifest.json") && msg.contains("`format_version` is 2"),
        "{msg}"
    );
    edit_manifest(&bundle, |v| v["format"] = "something-else".into());
    let (_, msg) = load_err(&bundle);
    assert!(msg.contains("`format`"), "{msg}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn weights_that_do_not_fit_the_manifest_name_the_file_and_tensor() {
    let (dir, bundle) = bundle_for("weights");
    let path = bundle.join("left.safetensors");
    let original = std::fs::read(&path).unwrap();
    // A 64-wide first layer where the manifest says 256.
    let layer = |d_input, d_output| LayerWeights {
        d_input,
        d_output,
        weight: vec![0.1; d_input * d_output],
        bias: vec![0.0; d_output],
    };
    let wrong = [layer(51, 64), layer(64, 256), layer(256, 16)];
    std::fs::write(
        &path,
        to_safetensors(&wrong, HashMap::new(), &path).unwrap(),
    )
    .unwrap();
    let (err, msg) = load_err(&bundle);
    assert!(matches!(err, DeployError::Weights { .. }), "{msg}");
    assert!(
        msg.contains("left.safetensors") && msg.contains("layers.0.weight"),
        "{msg}"
    );
    assert!(
        msg.contains("[51, 64]") && msg.contains("[51, 256]"),
        "{msg}"
    );

    // Truncated file.
    std::fs::write(&path, &original[..original.len() - 100]).unwrap();
    let (_, msg) = load_err(&bundle);
    assert!(
        msg.contains("left.safetensors") && msg.contains("not a safetensors file"),
        "{msg}"
    );

    // Same shapes, one value changed: the hash catches it.
    let mut modified = original.clone();
    let last = modified.len() - 2;
    modified[last] ^= 0x01;
    std::fs::write(&path, &modified).unwrap();
    let (err, msg) = load_err(&bundle);
    assert!(matches!(err, DeployError::HashMismatch { .. }), "{msg}");
    assert!(
        msg.contains("left.safetensors") && msg.contains("policy.left.weights_sha256"),
        "{msg}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_urdf_other_than_the_trained_with_one_is_refused() {
    let (dir, bundle) = bundle_for("urdf");
    let path = bundle.join("robot.urdf");
    // Longer forearms: still a valid robot, but not the one the policies learned.
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, text.replacen("0.27", "0.30", 1)).unwrap();
    let (err, msg) = load_err(&bundle);
    assert!(matches!(err, DeployError::HashMismatch { .. }), "{msg}");
    assert!(
        msg.contains("robot.urdf")
            && msg.contains("robot.urdf_sha256")
            && msg.contains("not the URDF the policies were trained with"),
        "{msg}"
    );
    std::fs::remove_file(&path).unwrap();
    let (err, msg) = load_err(&bundle);
    assert!(
        matches!(err, DeployError::Io { .. }) && msg.contains("robot.urdf"),
        "{msg}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn nan_joints_and_bad_targets_name_the_field_and_leave_the_planner_unchanged() {
    let (dir, bundle) = bundle_for("input");
    let mut planner = Planner::load(&bundle).unwrap();
    let mut fresh = Planner::load(&bundle).unwrap();
    let right = planner.robot().right.limits().middle_rad();
    let left = planner.robot().left.limits().middle_rad();
    let target_r = ToolTarget::from_isometry(
        &planner
            .robot()
            .right
            .fk(&[0.2, 0.3, 0.1, 1.0, 0.0, 0.3, 0.0])
            .tool,
    );
    let target_l = ToolTarget::from_isometry(
        &planner
            .robot()
            .left
            .fk(&[0.2, 0.3, 0.1, 1.0, 0.0, 0.3, 0.0])
            .tool,
    );
    let mut nan = left;
    nan[3] = f64::NAN;
    let err = planner
        .step(&right, &nan, &target_r, &target_l)
        .unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(
            err,
            DeployError::Input {
                field: "joints_left",
                index: 3,
                ..
            }
        ),
        "{msg}"
    );
    assert!(
        msg.contains("joints_left[3]") && msg.contains("NaN"),
        "{msg}"
    );

    let mut bad = target_r;
    bad.quat_wxyz = [1.0, 1.0, 0.0, 0.0];
    let msg = planner
        .step(&right, &left, &bad, &target_l)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("target_right.quat_wxyz") && msg.contains("unit quaternion"),
        "{msg}"
    );
    let mut bad = target_l;
    bad.position_m[1] = f64::INFINITY;
    let msg = planner
        .step(&right, &left, &target_r, &bad)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("target_left.position_m[1]"), "{msg}");
    let mut bad = target_l;
    bad.near_joints_rad = Some([f64::NAN; 7]);
    let msg = planner
        .step(&right, &left, &target_r, &bad)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("target_left.near_joints_rad[0]"), "{msg}");

    // The failed calls changed nothing: same output as a planner that never saw them.
    let a = planner.step(&right, &left, &target_r, &target_l).unwrap();
    let b = fresh.step(&right, &left, &target_r, &target_l).unwrap();
    assert_eq!(a, b);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn exporting_a_missing_checkpoint_names_it_and_writes_nothing() {
    let dir = scratch("no-checkpoint");
    let out = dir.join("bundle");
    let err = export_checkpoint(&dir.join("no-such-run"), &out, &ExportOptions::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("no-such-run"), "{err}");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        0,
        "nothing written"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The `export` binary refuses to replace a file that is not a bundle, saying why once.
#[test]
fn export_onto_a_plain_file_says_why_once() {
    let dir = scratch("export-onto-file");
    let file = dir.join("notes.md");
    std::fs::write(&file, "keep me").unwrap();
    let shipped = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("checkpoints/default-cpu");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_export"))
        .args([
            "--checkpoint".as_ref(),
            shipped.as_os_str(),
            "--out".as_ref(),
            file.as_os_str(),
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert_eq!(
        stderr.matches("refusing to replace it").count(),
        1,
        "{stderr}"
    );
    assert!(stderr.contains("notes.md"), "{stderr}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep me");
    std::fs::remove_dir_all(&dir).unwrap();
}
