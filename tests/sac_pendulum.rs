//! The learner solves an easy task with known SAC numbers: Pendulum-v1 (random policy about
//! −1 200; RL Baselines3 Zoo's SAC about −200 after 20 000 steps). Small networks keep it to
//! seconds; `cargo run --release --example pendulum` runs the full-size check.

use dual_arm_sac::sac::NetworkShape;
use dual_arm_sac::sac::pendulum::{evaluate, pendulum_config, train_pendulum};

#[test]
fn sac_swings_the_pendulum_up_within_4000_steps() {
    let config = pendulum_config(NetworkShape {
        hidden_width: 64,
        hidden_layers: 2,
    });
    let before = evaluate(
        &dual_arm_sac::sac::Agent::new(config.clone(), 0).unwrap(),
        10,
        99,
    );
    let agent = train_pendulum(config, 4_000, 0, 4_000, |_, _| {}).unwrap();
    let after = evaluate(&agent, 10, 99);
    assert!(
        before < -900.0,
        "an untrained policy does not swing up: {before}"
    );
    assert!(after > -300.0, "mean return {after} after 4 000 steps");
}
