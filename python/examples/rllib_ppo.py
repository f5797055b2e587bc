"""RLlib PPO on the dual-arm environment: two policies (one per arm) under RLlib's multi-agent API.

This is the documented path to many machines: the same script runs on a Ray cluster
(`ray start --head` on one machine, `ray start --address=HEAD:6379` on the others, then
`--address auto` here) with `--env-runners N` rollout workers spread over the cluster, each
stepping its own copy of the Rust environment.

The env is `dual_arm_env.parallel_env` (PettingZoo) wrapped by RLlib's `ParallelPettingZooEnv`;
agent "right" maps to policy "right", "left" to "left". Network sizes and the learning rate come
from the TOML config's `[sac]` policy shape and `lr_policy`; PPO's own settings are RLlib's
defaults unless given here.

    python python/examples/rllib_ppo.py --config configs/default.toml --iterations 100
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import ray
from ray.rllib.algorithms.ppo import PPOConfig
from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv
from ray.tune.registry import register_env

import dual_arm_env

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib


def make_env(env_config):
    overrides = dict(env_config.get("overrides", {}))
    # A seed per rollout worker and sub-environment, so that they do not replay the same tasks.
    index = 1000 * getattr(env_config, "worker_index", 0) + getattr(env_config, "vector_index", 0)
    seed = int(env_config.get("seed", 0)) + index
    return ParallelPettingZooEnv(dual_arm_env.parallel_env(env_config["config"], seed=seed, **overrides))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--config", default="configs/default.toml")
    p.add_argument("--iterations", type=int, default=100, help="PPO training iterations")
    p.add_argument("--batch", type=int, default=4000, help="env steps (both agents) per iteration")
    p.add_argument("--minibatch", type=int, default=500)
    p.add_argument("--env-runners", type=int, default=0, help="rollout workers (0: in the driver)")
    p.add_argument("--max-steps", type=int, help="override env.max_steps (shorter rounds)")
    p.add_argument("--address", help="Ray cluster address (`auto` on a cluster node)")
    args = p.parse_args(argv)

    with open(args.config, "rb") as f:
        config = tomllib.load(f)
    sac = config.get("sac", {})
    shape = sac.get("policy", {"hidden_width": 256, "hidden_layers": 2})
    lr = float(sac.get("lr_policy", 3e-4))
    overrides = {} if args.max_steps is None else {"max_steps": args.max_steps}
    config_path = str(Path(args.config).resolve())

    ray.init(address=args.address, include_dashboard=False, log_to_driver=False, ignore_reinit_error=True)
    register_env("dual_arm_v0", make_env)
    algo_config = (
        PPOConfig()
        .environment("dual_arm_v0", env_config={"config": config_path, "seed": 0, "overrides": overrides})
        .multi_agent(
            policies={"right", "left"},
            policy_mapping_fn=lambda agent_id, *args, **kwargs: agent_id,
        )
        .env_runners(num_env_runners=args.env_runners)
        .training(
            lr=lr,
            train_batch_size_per_learner=args.batch,
            minibatch_size=args.minibatch,
            num_epochs=4,
        )
        .rl_module(model_config={"fcnet_hiddens": [shape["hidden_width"]] * shape["hidden_layers"]})
        .debugging(seed=0)
    )
    algo = algo_config.build_algo()
    for i in range(1, args.iterations + 1):
        result = algo.train()
        runners = result.get("env_runners", {})
        print(
            f"iteration {i}: env steps {runners.get('num_env_steps_sampled_lifetime', '?')}, "
            f"episodes {runners.get('num_episodes_lifetime', '?')}, "
            f"mean return per agent {runners.get('agent_episode_returns_mean', {})}"
        )
    algo.stop()
    ray.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
