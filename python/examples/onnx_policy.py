"""Runs an exported bundle's ONNX policies (onnxruntime) on the Python environment.

The bundle of `cargo run --release --bin export -- --checkpoint checkpoints/default-cpu --out
bundle --onnx` holds `right.onnx` / `left.onnx` (observation [batch, 51] → tanh(mean) [batch, 8],
the deterministic action) and the config it was trained with. This drives `parallel_env` rounds
with them on eq. 25's tasks (the training's collision-prone share off) at fixed tolerances and
task range (default: the final ones, 0.01 m / 0.2, S = 1), and reports each arm's reach rate
and, for the arms that did not reach, their final errors and whether they ended held (the
safety layer rejecting every step).

    python python/examples/onnx_policy.py bundle --rounds 200
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import onnxruntime as ort

import dual_arm_env


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("bundle", type=Path)
    p.add_argument("--rounds", type=int, default=200)
    p.add_argument("--seed", type=int, default=123)
    p.add_argument("--pos-tolerance-m", type=float, default=0.01)
    p.add_argument("--quat-tolerance", type=float, default=0.2)
    p.add_argument("--range", type=float, default=1.0, help="task range S of eq. 25")
    p.add_argument("--max-steps", type=int, help="round length (default: the bundle config's)")
    args = p.parse_args(argv)

    sessions = [ort.InferenceSession(str(args.bundle / f"{a}.onnx")) for a in dual_arm_env.AGENTS]
    inputs = [s.get_inputs()[0].name for s in sessions]
    fixed = {
        "pos_tolerance_start_m": args.pos_tolerance_m,
        "pos_tolerance_final_m": args.pos_tolerance_m,
        "quat_tolerance_start": args.quat_tolerance,
        "quat_tolerance_final": args.quat_tolerance,
        "range_start": args.range,
        "range_final": args.range,
    }
    # Table 5's draw: training's share of collision-prone rounds (default.toml's 0.25) off.
    overrides = {"curriculum": fixed, "collision_prone_share": 0.0}
    if args.max_steps is not None:
        overrides["max_steps"] = args.max_steps
    env = dual_arm_env.parallel_env(str(args.bundle / "config.toml"), seed=args.seed, **overrides)
    reached = np.zeros(2, dtype=int)
    failures = []  # (agent, pos error, quat error, held at the end)
    both = 0
    for _ in range(args.rounds):
        obs, _ = env.reset()
        done = dict.fromkeys(dual_arm_env.AGENTS, False)
        last = {}
        while env.agents:
            actions = {
                a: sessions[i].run(None, {inputs[i]: obs[a][None].astype(np.float32)})[0][0]
                for i, a in enumerate(dual_arm_env.AGENTS)
                if a in env.agents
            }
            obs, _, terminations, _, infos = env.step(actions)
            for a, info in infos.items():
                last[a] = info
                done[a] |= terminations[a]
        for i, a in enumerate(dual_arm_env.AGENTS):
            if done[a]:
                reached[i] += 1
            else:
                failures.append((a, last[a]["pos_error_m"], last[a]["quat_error"], last[a]["held"]))
        both += all(done.values())
    n = args.rounds
    print(f"{n} rounds: both reached {both / n:.3f}, right {reached[0] / n:.3f}, left {reached[1] / n:.3f}")
    if failures:
        pos = np.array([f[1] for f in failures])
        held = np.array([f[3] for f in failures])
        print(
            f"arms that did not reach: {len(failures)}; ended held {held.sum()}; final position error "
            f"median {np.median(pos):.3f} m, < 0.02 m: {(pos < 0.02).sum()}, > 0.15 m: {(pos > 0.15).sum()}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
