"""Bad input raises a Python exception carrying the Rust message; the interpreter survives."""

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import dual_arm_env
from conftest import DEFAULT, REPO, target_dir


def test_wrong_action_shapes():
    env = dual_arm_env.parallel_env(DEFAULT)
    env.reset()
    with pytest.raises(ValueError, match=r"shape \(7,\), expected \(8,\)"):
        env.step({"right": np.zeros(7), "left": np.zeros(8)})
    with pytest.raises(KeyError, match="still acting"):
        env.step({"right": np.zeros(8)})
    with pytest.raises(KeyError, match="unknown agents"):
        env.step({"right": np.zeros(8), "left": np.zeros(8), "middle": np.zeros(8)})
    vec = dual_arm_env.VecEnv(2, DEFAULT)
    with pytest.raises(ValueError, match=r"shape \[2, 8\], expected \[2, 2, 8\]"):
        vec.step(np.zeros((2, 8), np.float32))
    with pytest.raises(ValueError, match=r"expected \[2, 2, 8\]"):
        vec.step(np.zeros((3, 2, 8), np.float32))


def test_nan_actions_name_the_arm():
    env = dual_arm_env.parallel_env(DEFAULT)
    env.reset()
    bad = np.zeros(8, np.float32)
    bad[2] = np.nan
    with pytest.raises(ValueError, match="Left arm action .* is not finite"):
        env.step({"right": np.zeros(8), "left": bad})
    vec = dual_arm_env.VecEnv(2, DEFAULT, max_steps=1)
    before = vec._env.observations()
    actions = np.zeros((2, 2, 8), np.float32)
    actions[1, 0, 0] = np.inf
    with pytest.raises(ValueError, match="environment 1: Right arm action .* is not finite"):
        vec.step(actions)
    # Nothing stepped: environment 0 is where it was and the next step runs (and resets).
    assert np.array_equal(vec._env.observations(), before)
    _, _, _, truncations, infos = vec.step(np.zeros((2, 2, 8), np.float32))
    assert truncations.all() and infos["round_ended"].all()


def _bad_config(tmp_path: Path, old: str, new: str) -> Path:
    # The role map is relative to the config's folder: keep it resolvable from tmp_path.
    text = Path(DEFAULT).read_text().replace('"../models/', f'"{REPO}/models/')
    assert old in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new))
    return path


def test_unknown_key_gives_trains_own_message(tmp_path):
    path = _bad_config(tmp_path, "max_steps = 1000", "max_stepz = 1000")
    with pytest.raises(dual_arm_env.ConfigError) as e:
        dual_arm_env.parallel_env(str(path))
    message = str(e.value)
    assert message.startswith(f"config {path}:") and "unknown field `max_stepz`" in message
    with pytest.raises(ValueError) as vec_error:  # ConfigError is a ValueError
        dual_arm_env.VecEnv(2, str(path))
    assert str(vec_error.value) == message
    with pytest.raises(dual_arm_env.ConfigError) as with_override:
        dual_arm_env.parallel_env(str(path), max_steps=50)
    assert str(with_override.value) == message  # the file is checked as written first
    # The same words as `train` prints (the binary `cargo test --release` built).
    train = target_dir() / "release" / "train"
    if not train.exists():
        pytest.fail(f"{train} missing: run `cargo test --release --workspace` first (README)")
    out = subprocess.run([str(train), "--config", str(path)], capture_output=True, text=True, timeout=60)
    assert out.returncode != 0
    assert message in out.stderr, out.stderr


def test_unknown_override_and_bad_values():
    with pytest.raises(dual_arm_env.ConfigError, match="unknown field `max_stepz`"):
        dual_arm_env.parallel_env(DEFAULT, max_stepz=3)
    with pytest.raises(dual_arm_env.ConfigError, match="unknown field `range_strat`"):
        dual_arm_env.parallel_env(DEFAULT, curriculum={"range_strat": 0.9})
    with pytest.raises(dual_arm_env.ConfigError, match=r"env.max_steps = 0"):
        dual_arm_env.parallel_env(DEFAULT, max_steps=0)
    with pytest.raises(dual_arm_env.ConfigError, match="not a TOML value"):
        dual_arm_env.parallel_env(DEFAULT, max_steps=None)
    with pytest.raises(dual_arm_env.ConfigError, match="keyword overrides of \\[env\\]"):
        dual_arm_env.parallel_env(DEFAULT, max_steps=-3)
    with pytest.raises(dual_arm_env.ConfigError, match="does not fit a 64-bit integer"):
        dual_arm_env.parallel_env(DEFAULT, max_steps=2**70)
    # NumPy scalars are numbers.
    assert dual_arm_env.parallel_env(DEFAULT, max_steps=np.int64(33)).max_steps == 33
    with pytest.raises(ValueError, match="num_envs"):
        dual_arm_env.VecEnv(0, DEFAULT)


def test_missing_files(tmp_path):
    with pytest.raises(dual_arm_env.ConfigError, match="config .*nowhere.toml"):
        dual_arm_env.parallel_env(str(tmp_path / "nowhere.toml"))
    path = _bad_config(tmp_path, "models/dual_arm.toml", "models/no_such_role_map.toml")
    with pytest.raises(dual_arm_env.ConfigError, match="robot.role_map") as e:
        dual_arm_env.VecEnv(2, str(path))
    assert "no_such_role_map.toml" in str(e.value)
    role_map = tmp_path / "role_map.toml"
    shutil.copy(REPO / "models" / "dual_arm.toml", role_map)
    text = role_map.read_text().splitlines()
    # A role map missing a key the robot needs: the message names it.
    role_map.write_text("\n".join(l for l in text if not l.startswith("urdf")))
    path = _bad_config(tmp_path, f'"{REPO}/models/dual_arm.toml"', f'"{role_map}"')
    with pytest.raises(dual_arm_env.ConfigError, match="urdf"):
        dual_arm_env.parallel_env(str(path))
