"""Python replays the actions of a Rust `VecEnv` trajectory and must get bit-identical results.

The trajectory is written by the Rust test `env/tests/python_parity.rs` (part of `cargo test
--release --workspace`, which the README's test command runs first)."""

import json

import numpy as np
import pytest

import dual_arm_env
from conftest import target_dir


def load(name):
    path = target_dir() / "tmp" / name
    if not path.exists():
        pytest.fail(f"{path} missing: run `cargo test --release --workspace` first (README)")
    return json.loads(path.read_text())


def f32(x):
    return np.asarray(x, dtype=np.float32)


def same_bits(a, b):
    a, b = f32(a), f32(b)
    return a.shape == b.shape and np.array_equal(a.view(np.uint32), b.view(np.uint32))


def test_vec_env_replays_the_rust_trajectory_bit_for_bit():
    t = load("python_parity_vec.json")
    vec = dual_arm_env.VecEnv(
        t["num_envs"],
        t["config"],
        seed=t["seed"],
        max_steps=t["max_steps"],
        task_joint_ranges_deg=t["task_joint_ranges_deg"],
    )
    assert same_bits(vec.reset(), t["initial_observations"])
    ended = 0
    for k, s in enumerate(t["steps"]):
        obs, rewards, terminations, truncations, infos = vec.step(f32(s["actions"]))
        assert same_bits(obs, s["observations"]), k
        assert same_bits(infos["final_observations"], s["final_observations"]), k
        assert same_bits(rewards, s["rewards"]), k
        assert np.array_equal(terminations, s["terminated"]), k
        assert np.array_equal(truncations, s["truncated"]), k
        assert np.array_equal(infos["events"], s["events"]), k
        assert np.array_equal(infos["active"], s["active"]), k
        assert np.array_equal(infos["held"], s["held"]), k
        assert np.array_equal(infos["round_ended"], s["round_ended"]), k
        ended += int(np.sum(infos["round_ended"]))
    assert ended >= 3
    assert vec.curriculum()["rounds_completed"] == t["curriculum_rounds_completed"]


def test_parallel_env_replays_a_one_env_rust_trajectory_bit_for_bit():
    # One Rust environment with its own curriculum is what `parallel_env` is, round after round
    # (the Rust VecEnv resets an ended round where the Python user calls `reset()`).
    t = load("python_parity_single.json")
    env = dual_arm_env.parallel_env(
        t["config"],
        seed=t["seed"],
        max_steps=t["max_steps"],
        task_joint_ranges_deg=t["task_joint_ranges_deg"],
    )
    obs, _ = env.reset()
    assert same_bits([obs["right"], obs["left"]], t["initial_observations"][0])
    rounds = 0
    for k, s in enumerate(t["steps"]):
        acting = list(env.agents)
        actions = {a: f32(s["actions"][0][i]) for i, a in enumerate(env.possible_agents) if a in acting}
        obs, rewards, terminations, truncations, infos = env.step(actions)
        for i, a in enumerate(env.possible_agents):
            assert (a in acting) == s["active"][0][i], (k, a)
            if a in acting:
                assert same_bits(obs[a], s["final_observations"][0][i]), (k, a)
                assert same_bits(rewards[a], s["rewards"][0][i]), (k, a)
                assert terminations[a] == s["terminated"][0][i], (k, a)
                assert truncations[a] == s["truncated"][0][i], (k, a)
                assert [infos[a][e] for e in dual_arm_env.EVENTS] == s["events"][0][i], (k, a)
                assert infos[a]["held"] == s["held"][0][i], (k, a)
        assert (env.agents == []) == s["round_ended"][0], k
        if not env.agents:
            rounds += 1
            obs, _ = env.reset()
            assert same_bits([obs["right"], obs["left"]], s["observations"][0]), k
    assert rounds >= 2
    assert env.curriculum()["rounds_completed"] == t["curriculum_rounds_completed"]
