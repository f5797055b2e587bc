"""The examples (SB3 SAC, RLlib PPO, ONNX policies) run end to end, briefly (smoke)."""

import csv
import re
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import DEFAULT, REPO, target_dir

EXAMPLES = REPO / "python" / "examples"


def test_sb3_sac_learns_for_a_few_hundred_steps_and_writes_metrics(tmp_path):
    out = subprocess.run(
        [sys.executable, str(EXAMPLES / "sb3_sac.py"), "--config", DEFAULT, "--steps", "400",
         "--warmup-steps", "100", "--log-every", "100", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=600,
    )
    assert out.returncode == 0, out.stderr
    assert "hindsight" in out.stderr  # default.toml's HER is named as not carried over
    rows = list(csv.DictReader(open(tmp_path / "metrics.csv")))
    assert [int(r["step"]) for r in rows] == [100, 200, 300, 400]
    # 4 envs x 2 arms x 400 steps, every arm active (no round ends this early, 1 000-cycle rounds).
    assert int(rows[-1]["transitions_right"]) == 1600 and int(rows[-1]["transitions_left"]) == 1600
    # update_every = 2 in default.toml: one gradient step per model every 2 steps after warm-up.
    assert int(rows[-1]["updates"]) == 150


def test_rllib_ppo_runs_one_iteration_with_two_policies():
    out = subprocess.run(
        [sys.executable, str(EXAMPLES / "rllib_ppo.py"), "--config", DEFAULT, "--iterations", "1",
         "--batch", "400", "--minibatch", "100", "--max-steps", "100"],
        capture_output=True, text=True, timeout=600,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    line = [l for l in out.stdout.splitlines() if l.startswith("iteration 1:")]
    assert line, out.stdout
    assert "'left'" in line[0] and "'right'" in line[0]


def test_onnx_policy_runs_an_exported_bundle_in_the_python_env(tmp_path):
    export = target_dir() / "release" / "export"
    if not export.exists():
        pytest.fail(f"{export} missing: run `cargo test --release --workspace` first (README)")
    bundle = tmp_path / "bundle"
    out = subprocess.run(
        [str(export), "--checkpoint", str(REPO / "checkpoints" / "default-cpu"), "--out", str(bundle), "--onnx"],
        capture_output=True, text=True, timeout=300,
    )
    assert out.returncode == 0, out.stderr
    rounds = 20
    out = subprocess.run(
        [sys.executable, str(EXAMPLES / "onnx_policy.py"), str(bundle), "--rounds", str(rounds)],
        capture_output=True, text=True, timeout=300,
    )
    assert out.returncode == 0, out.stderr
    match = re.match(rf"{rounds} rounds: both reached (\d+\.\d+), right (\d+\.\d+), left (\d+\.\d+)\n",
                     out.stdout)
    assert match, out.stdout
    both, right, left = map(float, match.groups())
    # Table 5's tasks (eq. 25 at S = 1, final tolerances, the config's 1 000-cycle timeout): the
    # README gives 97.6 % success. With p = 0.976, 14 or fewer of 20 has probability 5.5e-6, so the
    # floor 0.75 (15 of 20) is stable; weights that do not work reach almost nothing.
    assert both >= 0.75, out.stdout
    assert min(right, left) >= both, out.stdout
