"""Stable-Baselines3 SAC on the dual-arm environment: an independent learner on the very same env.

One SB3 SAC model per arm, as the paper (one agent per arm, each with its own observation,
buffer and networks). A policy shared through SuperSuit would be parameter sharing, another
method; the arms are mirror images, not copies, so we keep them apart. Both models act on one
`dual_arm_env.VecEnv` in a loop of our own, because SB3 drives one agent per environment: each
arm's transitions go to its own SB3 replay buffer (none while it waits, reached), truncated rounds
are bootstrapped (`TimeLimit.truncated`), and each model takes `updates_per_round` gradient steps
every `update_every` vector steps after the warm-up — the schedule of `train`.

From the TOML config: network sizes, batch, learning rate, γ, τ, α (tuned toward the target
entropy or fixed), replay capacity, warm-up and update ratio. Keys the file leaves out take the
defaults of our Rust code (`src/sac/config.rs`, `src/train/config.rs`). Differences that remain:
SB3's SAC is the twin-Q SAC without a value network (ours keeps SAC v1's V network, as the paper),
one learning rate for everything (ours: per network, α at 3e-4), and no hindsight relabelling
(SB3's HER needs a goal-dict observation; `train.hindsight_relabels` is ignored, with a warning).

Writes `metrics.csv` in the output folder with the columns of `train`'s that it has the numbers
for (same names, same definitions: rates over the last `recent_rounds` rounds; an event counts if
either arm had it in the round) plus each arm's reach rate.

    python python/examples/sb3_sac.py --config configs/default.toml --steps 20000 --out runs/sb3
"""

from __future__ import annotations

import argparse
import collections
import csv
import functools
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import SAC
from stable_baselines3.common.logger import configure

import dual_arm_env

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

# Defaults of the Rust code for keys a config leaves out.
RUST_DEFAULTS = {
    "sac": {
        "policy": {"hidden_width": 256, "hidden_layers": 2},
        "q": {"hidden_width": 256, "hidden_layers": 2},
        "leaky_relu_slope": 0.2,
        "gamma": 0.99,
        "tau": 0.01,
        "lr_policy": 3e-4,
        "batch_size": 256,
        "replay_capacity": 1_000_000,
        "alpha": {"mode": "fixed", "initial": 0.2, "target_entropy": -8.0},
    },
    "train": {
        "seed": 0,
        "total_steps": 200_000,
        "warmup_steps": 2_000,
        "update_every": 8,
        "updates_per_round": 1,
        "log_every": 1_000,
        "recent_rounds": 100,
        "hindsight_relabels": 0,
    },
    "env": {"num_envs": 4},
}

COLUMNS = [
    "step", "transitions_right", "transitions_left", "rounds", "updates", "wall_s",
    "env_steps_per_s", "updates_per_s", "recent_rounds", "success_rate", "self_collision_rate",
    "joint_limit_rate", "reach_rate", "singularity_rate", "pos_tolerance_m", "quat_tolerance",
    "range_s", "right_reach_rate", "left_reach_rate",
]


def merged(defaults: dict, given: dict) -> dict:
    """`given` over `defaults`, table by table (a partial `policy = { hidden_width = 512 }` keeps
    the default `hidden_layers`)."""
    out = dict(defaults)
    for k, v in given.items():
        out[k] = merged(defaults[k], v) if isinstance(v, dict) and isinstance(defaults.get(k), dict) else v
    return out


def section(config: dict, name: str) -> dict:
    return merged(RUST_DEFAULTS[name], config.get(name, {}))


class SpacesOnly(gym.Env):
    """Gives SB3 the spaces of one arm; the loop below does the stepping."""

    def __init__(self, observation_space: gym.Space, action_space: gym.Space) -> None:
        self.observation_space = observation_space
        self.action_space = action_space

    def reset(self, *, seed=None, options=None):
        return self.observation_space.sample(), {}

    def step(self, action):
        raise RuntimeError("SpacesOnly is never stepped: sb3_sac.py drives the VecEnv itself")


def make_model(vec: dual_arm_env.VecEnv, sac: dict, seed: int) -> SAC:
    alpha = sac["alpha"]
    tuned = alpha.get("mode", "fixed") == "tuned"
    slope = float(sac["leaky_relu_slope"])
    model = SAC(
        "MlpPolicy",
        SpacesOnly(vec.single_observation_space, vec.single_action_space),
        learning_rate=float(sac["lr_policy"]),
        buffer_size=int(sac["replay_capacity"]),
        learning_starts=0,
        batch_size=int(sac["batch_size"]),
        tau=float(sac["tau"]),
        gamma=float(sac["gamma"]),
        ent_coef=f"auto_{alpha.get('initial', 0.2)}" if tuned else float(alpha.get("initial", 0.2)),
        target_entropy=float(alpha.get("target_entropy", -8.0)) if tuned else "auto",
        policy_kwargs=dict(
            net_arch=dict(
                pi=[sac["policy"]["hidden_width"]] * sac["policy"]["hidden_layers"],
                qf=[sac["q"]["hidden_width"]] * sac["q"]["hidden_layers"],
            ),
            activation_fn=functools.partial(torch.nn.LeakyReLU, negative_slope=slope),
        ),
        seed=seed,
        device="cpu",
    )
    model.set_logger(configure(None, []))
    return model


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--config", default="configs/default.toml")
    p.add_argument("--steps", type=int, help="vector steps (default: train.total_steps)")
    p.add_argument("--out", required=True, type=Path, help="output folder for metrics.csv")
    p.add_argument("--warmup-steps", type=int, help="random-action vector steps (default: train.warmup_steps)")
    p.add_argument("--log-every", type=int, help="vector steps between rows (default: train.log_every)")
    args = p.parse_args(argv)

    with open(args.config, "rb") as f:
        config = tomllib.load(f)
    sac, train, env_cfg = section(config, "sac"), section(config, "train"), section(config, "env")
    if train["hindsight_relabels"]:
        print(
            f"warning: {args.config} sets train.hindsight_relabels = {train['hindsight_relabels']}; "
            "SB3's SAC runs without hindsight relabelling here",
            file=sys.stderr,
        )
    seed = int(train["seed"])
    steps = int(args.steps or train["total_steps"])
    log_every = int(args.log_every or train["log_every"])
    if args.warmup_steps is not None:
        train["warmup_steps"] = args.warmup_steps
    torch.set_num_threads(1)
    vec = dual_arm_env.VecEnv(int(env_cfg["num_envs"]), args.config, seed=seed)
    models = [make_model(vec, sac, seed + i) for i in range(2)]
    n = vec.num_envs
    rng = np.random.default_rng(seed)
    args.out.mkdir(parents=True, exist_ok=True)
    out = open(args.out / "metrics.csv", "w", newline="")
    writer = csv.writer(out)
    writer.writerow(COLUMNS)

    recent = collections.deque(maxlen=int(train["recent_rounds"]))
    round_events = np.zeros((n, 2, 4), dtype=bool)
    round_reached = np.zeros((n, 2), dtype=bool)
    transitions = [0, 0]
    rounds = updates = 0
    start = last_t = time.perf_counter()
    last_step, last_updates = 0, 0
    obs = vec.reset()
    for step in range(1, steps + 1):
        if step <= train["warmup_steps"]:
            actions = rng.uniform(-1.0, 1.0, (n, 2, 8)).astype(np.float32)
        else:
            actions = np.stack([models[i].predict(obs[:, i], deterministic=False)[0] for i in range(2)], axis=1)
            actions = actions.astype(np.float32)
        next_obs, rewards, terminations, truncations, infos = vec.step(actions)
        for i, model in enumerate(models):
            for e in np.flatnonzero(infos["active"][:, i]):
                term, trunc = bool(terminations[e, i]), bool(truncations[e, i])
                model.replay_buffer.add(
                    obs[e, i][None],
                    infos["final_observations"][e, i][None],
                    actions[e, i][None],
                    rewards[e, i : i + 1],
                    np.array([term or trunc]),
                    [{"TimeLimit.truncated": trunc and not term}],
                )
                transitions[i] += 1
        round_events |= infos["events"]
        round_reached |= terminations
        for e in np.flatnonzero(infos["round_ended"]):
            recent.append((bool(round_reached[e].all()), round_events[e].any(axis=0).copy(), round_reached[e].copy()))
            rounds += 1
            round_events[e] = False
            round_reached[e] = False
        if step > train["warmup_steps"] and step % train["update_every"] == 0:
            for model in models:
                model.train(gradient_steps=int(train["updates_per_round"]), batch_size=int(sac["batch_size"]))
            updates += int(train["updates_per_round"])
        obs = next_obs
        if step % log_every == 0 or step == steps:
            now = time.perf_counter()
            dt = max(now - last_t, 1e-9)
            k = max(len(recent), 1)
            success = sum(r[0] for r in recent) / k
            ev = np.sum([r[1] for r in recent], axis=0) / k if recent else np.zeros(4)
            reach = np.sum([r[2] for r in recent], axis=0) / k if recent else np.zeros(2)
            c = vec.curriculum()
            writer.writerow([
                step, transitions[0], transitions[1], rounds, updates, f"{now - start:.3f}",
                f"{(step - last_step) * n / dt:.1f}", f"{(updates - last_updates) / dt:.2f}", len(recent),
                success, *ev.tolist(), c["pos_tolerance_m"], c["quat_tolerance"], c["range"], *reach.tolist(),
            ])
            out.flush()
            print(f"step {step}: rounds {rounds}, recent success {success:.3f}, reach R/L {reach[0]:.2f}/{reach[1]:.2f}")
            last_t, last_step, last_updates = now, step, updates
    out.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
