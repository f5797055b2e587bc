"""Steps per second of the Python faces, beside the Rust bench `vec_env/4/auto` (criterion,
`cargo bench -p dual-arm-env --bench vec_env`), on the same settings: the shipped robot,
kinematic mode, 250-cycle rounds, random actions, one thread; each path twice, with the env code
defaults and with `configs/default.toml`'s env (what ships).

    python python/bench/bench_env.py            # prints one line per path

A "step" is one 8 ms cycle of one dual-arm environment (both arms), as in the Rust numbers.
"""

from __future__ import annotations

import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import dual_arm_env

REPO = Path(__file__).resolve().parents[2]


def config_file(shipped: bool) -> str:
    # The Rust bench's EnvConfigs: code defaults (or default.toml's) but max_steps = 250.
    base = f'extends = "{REPO / "configs" / "default.toml"}"\n' if shipped else ""
    text = f'{base}[robot]\nrole_map = "{REPO / "models" / "dual_arm.toml"}"\n\n[env]\nmax_steps = 250\nnum_envs = 4\n'
    f = tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False)
    f.write(text)
    f.close()
    return f.name


def timed(step, n: int, repeats: int = 5) -> float:
    """Median seconds per call over `repeats` runs of `n` calls."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for i in range(n):
            step(i)
        times.append((time.perf_counter() - t0) / n)
    return statistics.median(times)


def main() -> int:
    for shipped in (False, True):
        print("default.toml's env:" if shipped else "env code defaults:")
        bench(config_file(shipped))
    return 0


def bench(path: str) -> None:
    rng = np.random.default_rng(4)
    try:
        vec = dual_arm_env.VecEnv(4, path, seed=4)
        batches = rng.uniform(-1, 1, (256, 4, 2, 8)).astype(np.float32)
        vec.step(batches[0])
        t = timed(lambda i: vec.step(batches[i & 255]), 20_000)
        print(f"VecEnv(4).step: {t * 1e6:.2f} µs per call, {4 / t:,.0f} steps/s")

        core = dual_arm_env._core.Env(path, 4, None)
        pairs = rng.uniform(-1, 1, (256, 2, 8)).astype(np.float32)

        def core_step(i):
            if core.step(pairs[i & 255])["round_ended"]:
                core.reset(None)

        t = timed(core_step, 20_000)
        print(f"_core.Env.step (dict of arrays): {t * 1e6:.2f} µs per call, {1 / t:,.0f} steps/s")

        env = dual_arm_env.parallel_env(path, seed=4)
        env.reset()
        dicts = [{"right": p[0], "left": p[1]} for p in pairs]

        def pz_step(i):
            if not env.agents:
                env.reset()
            env.step({a: dicts[i & 255][a] for a in env.agents})

        t = timed(pz_step, 20_000)
        print(f"parallel_env.step (PettingZoo dicts): {t * 1e6:.2f} µs per call, {1 / t:,.0f} steps/s")
    finally:
        os.unlink(path)


if __name__ == "__main__":
    sys.exit(main())
