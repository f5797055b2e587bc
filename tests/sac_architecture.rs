//! Table 1 network shapes and parameter counts, and the strict config file contract.

use burn::module::Module;
use dual_arm_sac::sac::{
    Agent, AlphaMode, Backend, ConfigError, NetworkShape, PolicyNetwork, SacConfig, SoftQNetwork,
    ValueNetwork,
};

#[test]
fn table1_parameter_counts_match_hand_computation() {
    // Policy 55 → 5 × 512 → 16 (8 means + 8 log-stds):
    //   55·512 + 512 = 28 672;  4 × (512·512 + 512) = 4 × 262 656 = 1 050 624;  512·16 + 16 = 8 208
    //   total 1 087 504.
    // Soft Q (55 + 8 = 63) → 3 × 512 → 1:
    //   63·512 + 512 = 32 768;  2 × 262 656 = 525 312;  512 + 1 = 513;  total 558 593.
    // Value 55 → 3 × 512 → 1:  28 672 + 525 312 + 513 = 554 497 (V̄ the same).
    // Trained per agent: 1 087 504 + 2 · 558 593 + 554 497 = 2 759 187.
    let config = SacConfig::paper();
    let agent = Agent::new(config.clone(), 7).unwrap();
    let nets = agent.networks();
    assert_eq!(nets.policy.num_params(), 1_087_504);
    assert_eq!(nets.q1.num_params(), 558_593);
    assert_eq!(nets.q2.num_params(), 558_593);
    assert_eq!(nets.v.num_params(), 554_497);
    assert_eq!(agent.target_value().num_params(), 554_497);
    let trained = nets.policy.num_params()
        + nets.q1.num_params()
        + nets.q2.num_params()
        + nets.v.num_params();
    assert_eq!(trained, 2_759_187);
    // The shape helper agrees with Burn's own count.
    assert_eq!(PolicyNetwork::mlp_config(&config).num_params(), 1_087_504);
    assert_eq!(SoftQNetwork::mlp_config(&config).num_params(), 558_593);
    assert_eq!(ValueNetwork::mlp_config(&config).num_params(), 554_497);
}

#[test]
fn paper_preset_is_table1() {
    let c = SacConfig::paper();
    let wide = |hidden_layers| NetworkShape {
        hidden_width: 512,
        hidden_layers,
    };
    assert_eq!((c.obs_dim, c.action_dim), (55, 8));
    assert_eq!((c.policy, c.q, c.v), (wide(5), wide(3), wide(3)));
    assert_eq!((c.lr_policy, c.lr_q, c.lr_v), (3e-4, 3e-4, 3e-4));
    assert_eq!((c.gamma, c.tau, c.replay_capacity), (0.99, 0.01, 1_000_000));
    assert_eq!(
        (c.alpha.mode, c.alpha.initial, c.alpha.target_entropy),
        (AlphaMode::Fixed, 0.2, -8.0)
    );
    assert_eq!(c.adam_epsilon, 1e-8);
    c.validate().unwrap();
    SacConfig::default().validate().unwrap();
}

#[test]
fn toml_round_trip_and_partial_files_use_defaults() {
    let paper = SacConfig::paper();
    let text = toml::to_string(&paper).unwrap();
    assert_eq!(
        SacConfig::from_toml_str(&text, "paper.toml").unwrap(),
        paper
    );
    let partial = SacConfig::from_toml_str(
        "batch_size = 64\nbackend = \"ndarray\"\n[alpha]\nmode = \"tuned\"\n",
        "p.toml",
    )
    .unwrap();
    assert_eq!(partial.batch_size, 64);
    assert_eq!(partial.backend, Backend::Ndarray);
    assert_eq!(partial.alpha.mode, AlphaMode::Tuned);
    assert_eq!(partial.alpha.target_entropy, -8.0);
    assert_eq!(partial.q, SacConfig::default().q);
}

#[test]
fn unknown_keys_and_bad_values_are_named() {
    match SacConfig::from_toml_str("bacth_size = 64\n", "my.toml") {
        Err(ConfigError::Parse { origin, message }) => {
            assert_eq!(origin, "my.toml");
            assert!(message.contains("bacth_size"), "{message}");
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
    match SacConfig::from_toml_str("[policy]\nhidden_width = 0\nhidden_layers = 5\n", "x.toml") {
        Err(ConfigError::Invalid { key, value, .. }) => {
            assert_eq!((key, value.as_str()), ("policy.hidden_width", "0"));
        }
        other => panic!("expected an invalid-value error, got {other:?}"),
    }
    type Spoil = fn(&mut SacConfig);
    let cases: [(&str, Spoil); 6] = [
        ("gamma", |c| c.gamma = 1.0),
        ("tau", |c| c.tau = 0.0),
        ("log_std_max", |c| c.log_std_max = c.log_std_min),
        ("lr_q", |c| c.lr_q = -1e-3),
        ("replay_capacity", |c| c.replay_capacity = 3),
        ("alpha.initial", |c| c.alpha.initial = 0.0),
    ];
    for (key, spoil) in cases {
        let mut c = SacConfig::default();
        spoil(&mut c);
        match c.validate() {
            Err(ConfigError::Invalid { key: k, .. }) => assert_eq!(k, key),
            other => panic!("{key}: expected invalid, got {other:?}"),
        }
    }
    assert!(matches!(
        SacConfig::from_toml_str("backend = \"cuda\"\n", "b.toml"),
        Err(ConfigError::Parse { .. })
    ));
}
