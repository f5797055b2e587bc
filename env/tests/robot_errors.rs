//! Malformed URDFs, role maps and configs give the typed error, naming the culprit.

use std::path::{Path, PathBuf};

use dual_arm_env::{DualArmRobot, RobotError};

fn shipped(name: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../models")
            .join(name),
    )
    .unwrap()
}

/// Writes a role map (and URDF) into a fresh temp folder; returns the role map path.
fn write_robot(case: &str, role_map: &str, urdf: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("dual-arm-env-errors-{}-{case}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("dual_arm.urdf"), urdf).unwrap();
    std::fs::write(dir.join("dual_arm.toml"), role_map).unwrap();
    dir.join("dual_arm.toml")
}

fn load_err(case: &str, role_map: &str, urdf: &str) -> (RobotError, String) {
    let err = DualArmRobot::load(&write_robot(case, role_map, urdf)).expect_err("must fail");
    let message = err.to_string();
    (err, message)
}

fn urdf_with(from: &str, to: &str) -> String {
    let text = shipped("dual_arm.urdf");
    assert!(text.contains(from), "fixture edit `{from}` applies");
    text.replacen(from, to, 1)
}

#[test]
fn shipped_files_load() {
    let (role_map, urdf) = (shipped("dual_arm.toml"), shipped("dual_arm.urdf"));
    DualArmRobot::load(&write_robot("ok", &role_map, &urdf)).unwrap();
}

#[test]
fn malformed_role_maps_name_the_key() {
    let urdf = shipped("dual_arm.urdf");
    let map = shipped("dual_arm.toml");
    let (e, m) = load_err("typo", &map.replace("body_link", "body_lnk"), &urdf);
    assert!(matches!(e, RobotError::Toml { .. }), "{e:?}");
    assert!(format!("{m} {:?}", e).contains("body_lnk"), "{e:?}");
    let (e, m) = load_err("six", &map.replace(", \"right_j7\"]", "]"), &urdf);
    assert!(
        matches!(e, RobotError::Field { .. }) && m.contains("arms.right.joints"),
        "{m}"
    );
    let (e, m) = load_err("syntax", "urdf = ", &urdf);
    assert!(
        matches!(e, RobotError::Toml { .. }) && m.contains("dual_arm.toml"),
        "{m}"
    );
}

#[test]
fn missing_links_and_joints_are_named() {
    let urdf = shipped("dual_arm.urdf");
    let map = shipped("dual_arm.toml");
    let (e, m) = load_err(
        "link",
        &map.replace("forearm = \"left_forearm\"", "forearm = \"left_elbow\""),
        &urdf,
    );
    assert!(matches!(e, RobotError::MissingLink { .. }), "{e:?}");
    assert!(
        m.contains("left_elbow") && m.contains("arms.left.links.forearm"),
        "{m}"
    );
    let (e, m) = load_err(
        "joint",
        &map.replace("\"right_j3\"", "\"right_j33\""),
        &urdf,
    );
    assert!(
        matches!(e, RobotError::MissingJoint { .. }) && m.contains("right_j33"),
        "{m}"
    );
    let (e, m) = load_err(
        "tool",
        &map.replace("\"left_tool\"", "\"left_gripper\""),
        &urdf,
    );
    assert!(
        matches!(e, RobotError::MissingLink { .. }) && m.contains("left_gripper"),
        "{m}"
    );
}

#[test]
fn malformed_urdfs_name_the_element() {
    let map = shipped("dual_arm.toml");
    let (e, m) = load_err("xml", &map, "<robot name=\"x\"><link name=\"a\"></robot>");
    assert!(
        matches!(e, RobotError::Urdf { .. }) && m.contains("dual_arm.urdf"),
        "{m}"
    );

    let (e, m) = load_err(
        "prismatic",
        &map,
        &urdf_with(
            "name=\"right_j2\" type=\"revolute\"",
            "name=\"right_j2\" type=\"prismatic\"",
        ),
    );
    assert!(
        matches!(e, RobotError::NotRevolute { .. }) && m.contains("right_j2"),
        "{m}"
    );

    let limit =
        "<limit lower=\"-2.2689280276\" upper=\"2.2689280276\" effort=\"40\" velocity=\"3.14\"/>";
    let (e, m) = load_err("limit", &map, &urdf_with(limit, ""));
    assert!(
        matches!(e, RobotError::MissingLimit { .. }) && m.contains("right_j6"),
        "{m}"
    );

    // Joint 3 off the shoulder point: axes 1–3 no longer meet.
    let j3 = "<child link=\"right_upper_arm\"/>\n    <origin xyz=\"0.0 0.0 0.0\"";
    let (e, m) = load_err(
        "shoulder",
        &map,
        &urdf_with(
            j3,
            "<child link=\"right_upper_arm\"/>\n    <origin xyz=\"0.0 0.01 0.0\"",
        ),
    );
    assert!(
        matches!(e, RobotError::NotSrs { .. })
            && m.contains("joints 1–3")
            && m.contains("right_j3"),
        "{m}"
    );

    // Joint 6 off the wrist point.
    let j6 = "<child link=\"left_wrist_2\"/>\n    <origin xyz=\"0.0 0.0 0.0\"";
    let (e, m) = load_err(
        "wrist",
        &map,
        &urdf_with(
            j6,
            "<child link=\"left_wrist_2\"/>\n    <origin xyz=\"0.02 0.0 0.0\"",
        ),
    );
    assert!(
        matches!(e, RobotError::NotSrs { .. }) && m.contains("joints 5–7") && m.contains("left"),
        "{m}"
    );

    // A role link without its collision cylinder.
    let forearm = "<geometry><cylinder radius=\"0.05\" length=\"0.27\"/></geometry>";
    let (e, m) = load_err(
        "collision",
        &map,
        &urdf_with(forearm, "<geometry><box size=\"0.1 0.1 0.27\"/></geometry>"),
    );
    assert!(
        matches!(e, RobotError::BadCollision { .. }) && m.contains("right_forearm"),
        "{m}"
    );
}

#[test]
fn default_config_names_the_shipped_robot() {
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/default.toml");
    let robot = DualArmRobot::from_config_file(&config).unwrap();
    assert!((robot.left.upper_arm_length_m() - 0.29).abs() < 1e-12);
}

#[test]
fn config_files_are_read_strictly_but_only_the_robot_table() {
    let dir = std::env::temp_dir().join(format!("dual-arm-env-config-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let role_map = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/dual_arm.toml");
    let write = |name: &str, text: String| {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    };
    let ok = write(
        "ok.toml",
        format!(
            "[robot]\nrole_map = {:?}\n\n[env]\nanything = 1\n",
            role_map
        ),
    );
    assert_eq!(
        DualArmRobot::from_config_file(&ok)
            .unwrap()
            .right
            .joint_names()[0],
        "right_j1"
    );

    let typo = write("typo.toml", format!("[robot]\nrolemap = {:?}\n", role_map));
    let m = DualArmRobot::from_config_file(&typo)
        .unwrap_err()
        .to_string();
    assert!(m.contains("typo.toml") && m.contains("rolemap"), "{m}");

    let missing = write("missing.toml", "[env]\nx = 1\n".into());
    let m = DualArmRobot::from_config_file(&missing)
        .unwrap_err()
        .to_string();
    assert!(m.contains("missing.toml") && m.contains("robot"), "{m}");

    let dangling = write(
        "dangling.toml",
        "[robot]\nrole_map = \"nowhere.toml\"\n".into(),
    );
    let e = DualArmRobot::from_config_file(&dangling).unwrap_err();
    assert!(matches!(e, RobotError::Config { .. }), "{e:?}");
    assert!(
        e.to_string().contains("dangling.toml") && e.to_string().contains("nowhere.toml"),
        "{e}"
    );
}
