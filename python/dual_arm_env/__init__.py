"""The dual-arm SRS planning environment of dual-arm-sac, from Python.

Two faces over the Rust crate `dual-arm-env` (nothing is computed in Python):

- ``parallel_env(config, seed, **overrides)``: a PettingZoo ``ParallelEnv`` with agents
  ``"right"`` and ``"left"``, one round per episode.
- ``VecEnv(num_envs, config, seed, **overrides)``: ``num_envs`` environments stepped as one,
  NumPy arrays in and out, ended rounds reset automatically (the Rust ``VecEnv``).

The config is the same TOML file ``cargo run --release --bin train`` reads; ``overrides`` replace
keys of its ``[env]`` table (``max_steps=200``, ``curriculum={"range_start": 0.9}``) and go
through the same loader, so a bad key gives the same message as from ``train``.
"""

from __future__ import annotations

from typing import Any, Dict, Optional

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from ._core import ConfigError
from ._core import Env as _Env
from ._core import VecEnv as _VecEnv

__all__ = ["ConfigError", "DualArmParallelEnv", "VecEnv", "parallel_env", "AGENTS", "EVENTS"]

AGENTS = ("right", "left")
#: The four safety-layer events, in the order of the last axis of every ``events`` array.
EVENTS = ("self_collision", "joint_limit", "reach", "singularity")
#: Tool action: Δp (3), Δq (4), Δφ (1), each in [-1, 1] (scaled by the config's action scales).
ACTION_DIM = 8
DEFAULT_CONFIG = "configs/default.toml"


def _action_space() -> spaces.Box:
    return spaces.Box(-1.0, 1.0, shape=(ACTION_DIM,), dtype=np.float32)


def _observation_space(spec: Dict[str, Any]) -> spaces.Box:
    return spaces.Box(
        np.asarray(spec["low"], dtype=np.float32),
        np.asarray(spec["high"], dtype=np.float32),
        dtype=np.float32,
    )


class DualArmParallelEnv(ParallelEnv):
    """Both arms of one robot; each agent moves its tool every 8 ms cycle.

    An agent that reached its target (``terminations[agent]``) leaves ``agents`` and waits, its
    arm still, until the other arm reaches or the round hits ``max_steps`` (``truncations`` for
    every agent still acting); then ``agents`` is empty and ``reset`` starts the next round. The
    curriculum (tolerances, task range) advances after every round both arms reached, as in
    training.
    """

    metadata = {
        "name": "dual_arm_v0",
        "render_modes": ["rgb_array"],
        "render_fps": 125,
        "is_parallelizable": True,
    }

    def __init__(
        self,
        config: str = DEFAULT_CONFIG,
        seed: int = 0,
        render_mode: Optional[str] = None,
        **overrides: Any,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r}: supported are {self.metadata['render_modes']}")
        self._env = _Env(str(config), int(seed), overrides or None)
        self._seed = int(seed)
        self._started = False
        self.render_mode = render_mode
        self.possible_agents = list(AGENTS)
        self.agents: list = []
        self.max_steps = self._env.max_steps
        # One space object per agent, returned by every call (PettingZoo's convention).
        spec = self._env.spec()
        self.observation_spaces = {a: _observation_space(spec) for a in AGENTS}
        self.action_spaces = {a: _action_space() for a in AGENTS}

    def observation_space(self, agent: str) -> spaces.Box:
        self._check_agent(agent)
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        self._check_agent(agent)
        return self.action_spaces[agent]

    def _check_agent(self, agent: str) -> None:
        if agent not in AGENTS:
            raise KeyError(f"agent {agent!r}: the agents are {list(AGENTS)}")

    def reset(self, seed: Optional[int] = None, options: Optional[dict] = None):
        """Starts a round. A seed (or the first reset) starts the environment and its curriculum
        over; without one the next round follows the last, curriculum kept."""
        if seed is None and not self._started:
            seed = self._seed
        obs = self._env.reset(None if seed is None else int(seed))
        self._started = True
        self.agents = list(AGENTS)
        errors = self._env.errors()
        curriculum = self._env.curriculum()
        infos = {
            a: {"pos_error_m": float(errors[i, 0]), "quat_error": float(errors[i, 1]), "curriculum": curriculum}
            for i, a in enumerate(AGENTS)
        }
        return {a: obs[i] for i, a in enumerate(AGENTS)}, infos

    def step(self, actions: Dict[str, Any]):
        if not self.agents:
            raise RuntimeError("step after the round ended: call reset first")
        unknown = set(actions) - set(AGENTS)
        if unknown:
            raise KeyError(f"actions for unknown agents {sorted(unknown)}: the agents are {list(AGENTS)}")
        batch = np.zeros((2, ACTION_DIM), dtype=np.float32)
        for i, a in enumerate(AGENTS):
            if a in self.agents:
                if a not in actions:
                    raise KeyError(f"no action for agent {a!r}, which is still acting")
                act = np.asarray(actions[a], dtype=np.float32)
                if act.shape != (ACTION_DIM,):
                    raise ValueError(f"action of agent {a!r} has shape {act.shape}, expected ({ACTION_DIM},)")
                batch[i] = act
        r = self._env.step(batch)
        curriculum = self._env.curriculum()
        acting = list(self.agents)
        obs, rewards, terminations, truncations, infos = {}, {}, {}, {}, {}
        for i, a in enumerate(AGENTS):
            if a not in acting:
                continue
            obs[a] = r["observations"][i]
            rewards[a] = float(r["rewards"][i])
            terminations[a] = bool(r["terminated"][i])
            truncations[a] = bool(r["truncated"][i])
            infos[a] = {
                **{name: bool(r["events"][i, k]) for k, name in enumerate(EVENTS)},
                "held": bool(r["held"][i]),
                "pos_error_m": float(r["pos_error_m"][i]),
                "quat_error": float(r["quat_error"][i]),
                "curriculum": curriculum,
            }
        if r["round_ended"]:
            self.agents = []
        else:
            self.agents = [a for a in acting if not terminations[a]]
        return obs, rewards, terminations, truncations, infos

    def render(self):
        if self.render_mode is None:
            return None
        return self._env.render()

    def close(self) -> None:
        pass

    def curriculum(self) -> dict:
        """The curriculum's current values."""
        return self._env.curriculum()


def parallel_env(config: str = DEFAULT_CONFIG, seed: int = 0, render_mode: Optional[str] = None, **overrides: Any):
    """A PettingZoo ParallelEnv over the config's robot and environment."""
    return DualArmParallelEnv(config, seed, render_mode=render_mode, **overrides)


class VecEnv:
    """``num_envs`` environments stepped together (the Rust ``VecEnv``: one shared curriculum,
    ended rounds reset automatically, the GIL released while Rust steps).

    ``step(actions)`` takes ``(num_envs, 2, 8)`` float32 (index 0 = right, 1 = left) and returns
    ``(observations, rewards, terminations, truncations, infos)``: observations
    ``(num_envs, 2, obs_dim)`` (the next round's where a round ended), the rest ``(num_envs, 2)``;
    ``infos`` holds arrays: ``events`` ``(num_envs, 2, 4)`` in :data:`EVENTS` order,
    ``final_observations`` (each arm's s′, before any reset), ``active`` (the arm acted: a
    transition; false while it waits, reached — its reward is still computed then, so mask
    learning data with ``active``), ``held`` and ``round_ended`` ``(num_envs,)``.
    """

    def __init__(self, num_envs: int, config: str = DEFAULT_CONFIG, seed: int = 0, **overrides: Any) -> None:
        if int(num_envs) < 1:
            raise ValueError(f"num_envs = {num_envs}: must be at least 1")
        self._env = _VecEnv(int(num_envs), str(config), int(seed), overrides or None)
        self._seed = int(seed)
        self.num_envs = self._env.num_envs
        self.obs_dim = self._env.obs_dim
        spec = self._env.spec()
        self.single_observation_space = _observation_space(spec)
        self.single_action_space = _action_space()
        self.observation_names = list(spec["names"])

    def reset(self, seed: Optional[int] = None) -> np.ndarray:
        """Starts every environment and the curriculum over (from the constructor's seed by
        default); observations ``(num_envs, 2, obs_dim)``."""
        return self._env.reset(self._seed if seed is None else int(seed))

    def step(self, actions: np.ndarray):
        actions = np.asarray(actions)
        if actions.shape != (self.num_envs, 2, ACTION_DIM):
            raise ValueError(
                f"actions have shape {list(actions.shape)}, expected {[self.num_envs, 2, ACTION_DIM]} float32"
                " (index 0 = right, 1 = left; 8 = Δp 3, Δq 4, Δφ 1)"
            )
        obs, rewards, terminations, truncations, events, final_obs, active, held, ended = self._env.step(
            np.ascontiguousarray(actions, dtype=np.float32)
        )
        infos = {
            "events": events,
            "final_observations": final_obs,
            "active": active,
            "held": held,
            "round_ended": ended,
        }
        return obs, rewards, terminations, truncations, infos

    def curriculum(self) -> dict:
        return self._env.curriculum()
