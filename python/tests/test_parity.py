"""Python replays the actions of a Rust `VecEnv` trajectory and must get bit-identical results.

The trajectory is written by the Rust test `env/tests/python_parity.rs` (part of `cargo test
--release --workspace`, which the README's test command runs first). It carries a stamp of the
sources that made it; a stamp that is not the tree's means the file is stale and fails the test."""

import json

import numpy as np
import pytest

import dual_arm_env
from conftest import REPO, target_dir

# The list and the hash of `source_stamp` in env/tests/python_parity.rs.
STAMPED_DIRS = ["env/src"]
STAMPED_FILES = [
    "env/Cargo.toml",
    "env/tests/python_parity.rs",
    "Cargo.lock",
    "configs/default.toml",
    "models/dual_arm.toml",
    "models/dual_arm.urdf",
]


def source_stamp(repo=REPO):
    """FNV-1a (64 bit) over each file's relative path, a 0 byte, its bytes, a 0 byte, in path order."""
    files = [p for d in STAMPED_DIRS for p in (repo / d).rglob("*") if p.is_file()]
    files += [repo / f for f in STAMPED_FILES]
    h = 0xCBF29CE484222325
    for rel, path in sorted((p.relative_to(repo).as_posix(), p) for p in files):
        for chunk in (rel.encode(), b"\0", path.read_bytes(), b"\0"):
            for b in chunk:
                h = ((h ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return f"fnv1a64:{h:016x}"


def load(name):
    path = target_dir() / "tmp" / name
    if not path.exists():
        pytest.fail(f"{path} missing: run `cargo test --release --workspace` first (README)")
    t = json.loads(path.read_text())
    stamp, now = t.get("source_stamp"), source_stamp()
    if stamp != now:
        pytest.fail(f"{path} is stale (stamp {stamp}, sources {now}): rerun `cargo test --release "
                    "-p dual-arm-env --test python_parity` (README)")
    return t


def test_the_stamp_changes_with_any_stamped_byte(tmp_path):
    # A copy of the stamped files, then one byte of a source changed: the stamp must change.
    for rel in STAMPED_DIRS:
        for p in (REPO / rel).rglob("*"):
            if p.is_file():
                q = tmp_path / p.relative_to(REPO)
                q.parent.mkdir(parents=True, exist_ok=True)
                q.write_bytes(p.read_bytes())
    for rel in STAMPED_FILES:
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_bytes((REPO / rel).read_bytes())
    before = source_stamp(tmp_path)
    assert before == source_stamp()
    env_rs = tmp_path / "env" / "src" / "env" / "mod.rs"
    env_rs.write_bytes(env_rs.read_bytes() + b" ")
    assert source_stamp(tmp_path) != before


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
