//! Agent checkpoints: save → load gives identical outputs and an identical next update; corrupt or
//! mismatched files are typed errors naming the file.

use std::fs;
use std::path::PathBuf;

use dual_arm_sac::sac::{
    Agent, AlphaMode, Backend, CheckpointError, NetworkShape, PolicyInference, SacConfig,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn tiny() -> SacConfig {
    let shape = NetworkShape {
        hidden_width: 24,
        hidden_layers: 2,
    };
    let mut c = SacConfig {
        obs_dim: 5,
        action_dim: 2,
        policy: shape,
        q: shape,
        v: shape,
        batch_size: 8,
        replay_capacity: 100,
        n_buffers: 1,
        backend: Backend::Flex,
        ..SacConfig::default()
    };
    c.alpha.mode = AlphaMode::Tuned;
    c
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dual-arm-sac-test-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn fill(agent: &mut Agent, rng: &mut ChaCha8Rng) {
    for _ in 0..50 {
        let o: Vec<f32> = (0..5).map(|_| rng.random_range(-1.0..1.0)).collect();
        let a: Vec<f32> = (0..2).map(|_| rng.random_range(-1.0..1.0)).collect();
        agent
            .replay_mut()
            .push(0, &o, &a, rng.random_range(-1.0..0.0), &o, false, false)
            .unwrap();
    }
}

#[test]
fn save_load_gives_identical_outputs_and_identical_next_update() {
    let dir = scratch("roundtrip");
    let ckpt = dir.join("agent");
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut agent = Agent::new(tiny(), 5).unwrap();
    fill(&mut agent, &mut rng);
    for _ in 0..3 {
        agent.update(&mut rng).unwrap();
    }
    agent.save(&ckpt).unwrap();
    agent.save(&ckpt).unwrap(); // overwriting an existing checkpoint works
    let leftovers: Vec<_> = fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        leftovers,
        vec![std::ffi::OsString::from("agent")],
        "no temp dirs left behind"
    );

    let mut loaded = Agent::load(&ckpt, &tiny()).unwrap();
    assert_eq!(loaded.weights(), agent.weights());
    assert_eq!(loaded.updates(), 3);
    assert_eq!(loaded.alpha(), agent.alpha());
    let obs = [0.2f32, -0.4, 0.1, 0.9, -0.3];
    let mut r1 = ChaCha8Rng::seed_from_u64(3);
    let mut r2 = r1.clone();
    assert_eq!(
        agent.act(&obs, false, &mut r1),
        loaded.act(&obs, false, &mut r2)
    );

    // Same replay contents and RNG: the next update is identical, Adam moments included
    // (a fresh Adam would take a different step).
    fill(&mut loaded, &mut ChaCha8Rng::seed_from_u64(1));
    let mut reference = Agent::load(&ckpt, &tiny()).unwrap();
    fill(&mut reference, &mut ChaCha8Rng::seed_from_u64(1));
    let mut fresh_adam = Agent::from_weights(tiny(), &agent.weights()).unwrap();
    fill(&mut fresh_adam, &mut ChaCha8Rng::seed_from_u64(1));
    let s1 = loaded.update(&mut ChaCha8Rng::seed_from_u64(42)).unwrap();
    let s2 = reference
        .update(&mut ChaCha8Rng::seed_from_u64(42))
        .unwrap();
    fresh_adam
        .update(&mut ChaCha8Rng::seed_from_u64(42))
        .unwrap();
    assert_eq!(s1, s2);
    assert_eq!(loaded.weights(), reference.weights());
    assert_ne!(fresh_adam.weights().policy, loaded.weights().policy);

    let inference = PolicyInference::load(&ckpt, &tiny()).unwrap();
    let mut a = [0.0; 2];
    let mut b = [0.0; 2];
    inference.mean_action_into(&obs, 1, &mut a);
    agent.policy_inference().mean_action_into(&obs, 1, &mut b);
    assert_eq!(a, b);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn another_architecture_is_refused_with_the_field_named() {
    let dir = scratch("arch");
    Agent::new(tiny(), 1).unwrap().save(&dir).unwrap();
    let mut wider = tiny();
    wider.q.hidden_width = 32;
    match Agent::load(&dir, &wider) {
        Err(CheckpointError::ArchitectureMismatch {
            field,
            checkpoint,
            config,
            ..
        }) => {
            assert_eq!(
                (field, checkpoint.as_str(), config.as_str()),
                ("q.hidden_width", "24", "32")
            );
        }
        other => panic!("expected an architecture mismatch, got {:?}", other.err()),
    }
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn corrupt_or_missing_files_are_errors_naming_the_file() {
    let dir = scratch("corrupt");
    Agent::new(tiny(), 1).unwrap().save(&dir).unwrap();
    let q1 = dir.join("q1.bpk");
    let bytes = fs::read(&q1).unwrap();
    fs::write(&q1, &bytes[..bytes.len() / 2]).unwrap();
    match Agent::load(&dir, &tiny()) {
        Err(CheckpointError::Record { path, .. }) => assert_eq!(path, q1),
        other => panic!("expected a record error, got {:?}", other.err()),
    }
    fs::write(&q1, b"not a burnpack file at all").unwrap();
    assert!(
        matches!(Agent::load(&dir, &tiny()), Err(CheckpointError::Record { path, .. }) if path == q1)
    );

    // A record of a different network in the right place (shapes disagree with the manifest).
    let other = scratch("corrupt-other");
    let mut wide = tiny();
    wide.q.hidden_width = 32;
    Agent::new(wide, 1).unwrap().save(&other).unwrap();
    fs::copy(other.join("q1.bpk"), &q1).unwrap();
    assert!(
        matches!(Agent::load(&dir, &tiny()), Err(CheckpointError::Record { path, .. }) if path == q1)
    );

    let manifest = dir.join("agent.json");
    fs::write(&manifest, "{ \"format\": 3 }").unwrap();
    assert!(
        matches!(Agent::load(&dir, &tiny()), Err(CheckpointError::Manifest { path, .. }) if path == manifest)
    );
    fs::remove_file(&manifest).unwrap();
    assert!(
        matches!(Agent::load(&dir, &tiny()), Err(CheckpointError::Io { path, .. }) if path == manifest)
    );
    fs::remove_dir_all(&dir).unwrap();
    fs::remove_dir_all(&other).unwrap();
}
