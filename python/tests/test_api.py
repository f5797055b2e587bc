"""PettingZoo and Gymnasium contracts of the Python package."""

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

import dual_arm_env
from conftest import DEFAULT


def test_pettingzoo_parallel_api_test_passes():
    # Short rounds so that the test sees truncations and several resets.
    parallel_api_test(dual_arm_env.parallel_env(DEFAULT, seed=1, max_steps=40), num_cycles=400)


def test_spaces_hold_every_observation_of_10000_random_steps():
    env = dual_arm_env.parallel_env(DEFAULT, seed=2, max_steps=200)
    spaces = {a: env.observation_space(a) for a in env.possible_agents}
    # default.toml: Table 3's 55 values without quat_rev's 4.
    assert spaces["right"].shape == (51,) and spaces["right"].dtype == np.float32
    assert env.action_space("left") == dual_arm_env._action_space()
    obs, _ = env.reset()
    rng = np.random.default_rng(0)
    seen = 0
    for _ in range(10_000):
        for a, o in obs.items():
            assert spaces[a].contains(o), (a, o[~((o >= spaces[a].low) & (o <= spaces[a].high))])
            seen += 1
        if not env.agents:
            obs, _ = env.reset()
            continue
        actions = {a: rng.uniform(-1, 1, 8).astype(np.float32) for a in env.agents}
        obs, *_ = env.step(actions)
    assert seen >= 19_000
    vec = dual_arm_env.VecEnv(4, DEFAULT, seed=3, max_steps=200)
    space = vec.single_observation_space
    obs = vec.reset()
    for _ in range(2_500):
        obs, _, _, _, infos = vec.step(rng.uniform(-1, 1, (4, 2, 8)).astype(np.float32))
        assert space.contains(obs.reshape(-1, 51)[0]) and np.all((obs >= space.low) & (obs <= space.high))
        assert np.all((infos["final_observations"] >= space.low) & (infos["final_observations"] <= space.high))


def test_a_reached_agent_leaves_and_the_round_ends_when_both_have():
    # Tolerances wider than any start error: both arms reach in the first cycle.
    env = dual_arm_env.parallel_env(
        DEFAULT, seed=4, curriculum={"pos_tolerance_start_m": 5.0, "quat_tolerance_start": 3.0}
    )
    env.reset()
    assert env.curriculum()["rounds_completed"] == 0
    _, rewards, terminations, truncations, infos = env.step({a: np.zeros(8, np.float32) for a in env.agents})
    assert terminations == {"right": True, "left": True} and not any(truncations.values())
    assert env.agents == []
    assert env.curriculum()["rounds_completed"] == 1
    with pytest.raises(RuntimeError, match="reset"):
        env.step({})
    env.reset()
    assert env.agents == ["right", "left"]


def test_truncation_after_max_steps_and_infos():
    env = dual_arm_env.parallel_env(DEFAULT, seed=5, max_steps=7)
    env.reset()
    for k in range(7):
        assert env.agents == ["right", "left"]
        _, rewards, terminations, truncations, infos = env.step({a: np.zeros(8, np.float32) for a in env.agents})
        assert truncations == {"right": k == 6, "left": k == 6}
    assert env.agents == []
    info = infos["right"]
    assert set(dual_arm_env.EVENTS) <= set(info) and {"held", "pos_error_m", "quat_error", "curriculum"} <= set(info)
    assert info["curriculum"]["pos_tolerance_m"] == pytest.approx(0.08)
    # Still arms (zero action) keep their error to the target.
    env.reset(seed=5)
    e0 = env._env.errors()
    env.step({a: np.zeros(8, np.float32) for a in env.agents})
    assert np.allclose(env._env.errors(), e0, atol=1e-9)


def test_same_seed_same_rounds_and_reset_seed_restarts():
    def run(env, n=150):
        obs, _ = env.reset(seed=9)
        out = [np.concatenate([obs["right"], obs["left"]])]
        rng = np.random.default_rng(1)
        for _ in range(n):
            if not env.agents:
                break
            obs, r, *_ = env.step({a: rng.uniform(-1, 1, 8).astype(np.float32) for a in env.agents})
            out.append(np.concatenate([obs.get("right", np.zeros(51)), obs.get("left", np.zeros(51))]))
        return np.array(out)

    a = run(dual_arm_env.parallel_env(DEFAULT, seed=0))
    b = run(dual_arm_env.parallel_env(DEFAULT, seed=123))
    assert np.array_equal(a, b)
    assert len(a) > 100
    c = dual_arm_env.parallel_env(DEFAULT, seed=0)
    assert not np.array_equal(c.reset(seed=10)[0]["right"], a[0][:51])


def test_render_shows_both_arms_and_the_targets():
    env = dual_arm_env.parallel_env(DEFAULT, seed=6, render_mode="rgb_array")
    env.reset()
    img = env.render()
    assert img.shape == (256, 512, 3) and img.dtype == np.uint8
    flat = img.reshape(-1, 3).astype(int)
    # Arm colours: right blue-dominant, left orange (red-dominant), targets green.
    blue = np.sum((flat[:, 2] > flat[:, 0] + 60))
    orange = np.sum((flat[:, 0] > flat[:, 2] + 80) & (flat[:, 1] < flat[:, 0]))
    green = np.sum((flat[:, 1] > flat[:, 0] + 60) & (flat[:, 1] > flat[:, 2] + 60))
    assert blue > 100 and orange > 100 and green > 10
    # Both views hold something: each half differs from the background.
    assert (img[:, :256] != img[0, 1]).any() and (img[:, 257:] != img[0, 1]).any()
    assert dual_arm_env.parallel_env(DEFAULT).render() is None
    # The image follows the arms: after moving one arm, it changes.
    env.step({"right": np.ones(8, np.float32), "left": np.zeros(8, np.float32)})
    for _ in range(30):
        env.step({"right": np.ones(8, np.float32), "left": np.zeros(8, np.float32)})
    assert not np.array_equal(env.render(), img)


def test_pick_place_rounds_start_above_the_place_areas_and_run_to_their_time_limit():
    # scenario="pick-place" (env.pick_place): each tool starts 0.1 m above its place area at
    # y = ±0.40, its first pose 0.1 m above a pick at y = -0.15, 0 or 0.15, the same height.
    env = dual_arm_env.parallel_env(DEFAULT, seed=5, scenario="pick-place")
    distances = {"right": {0.25, 0.40, 0.55}, "left": {0.55, 0.40, 0.25}}
    firsts = set()
    for _ in range(3):
        _, infos = env.reset()
        errors = {a: infos[a]["pos_error_m"] for a in env.agents}
        assert all(min(abs(errors[a] - d) for d in distances[a]) < 1e-9 for a in errors), errors
        firsts.add((round(errors["right"], 2), round(errors["left"], 2)))
        # Different picks for the two arms: never the same distance pair (0.40, 0.40).
        assert (0.40, 0.40) not in firsts
        still = {a: np.zeros(8, dtype=np.float32) for a in env.agents}
        cycles = 0
        while env.agents:
            _, _, terminations, truncations, _ = env.step(still)
            cycles += 1
            assert not any(terminations.values())
        assert cycles == 1500 and all(truncations.values())


def test_moving_targets_start_on_the_tools_move_away_from_a_still_arm_and_end_the_round_on_time():
    # scenario="moving-target" (env.moving_target: 0.15 m/s for 3 s, then 2 s to settle).
    env = dual_arm_env.parallel_env(DEFAULT, seed=4, scenario="moving-target")
    v_dt = 0.15 * 0.008
    for _ in range(3):
        _, infos = env.reset()
        assert all(infos[a]["pos_error_m"] < 1e-9 for a in env.agents)
        still = {a: np.zeros(8, dtype=np.float32) for a in env.agents}
        cycles, errors = 0, []
        while env.agents:
            _, _, terminations, truncations, infos = env.step(still)
            cycles += 1
            if cycles <= 375:
                # On or near a target that is still moving: no arm may count as reached.
                assert not any(terminations.values())
                errors.append(max(i["pos_error_m"] for i in infos.values()))
                assert errors[-1] <= cycles * v_dt + 1e-9
        # The still arms are left behind and the round ends at its limit, 375 + 250 cycles.
        assert cycles == 625 and all(truncations.values())
        assert errors[-1] > 0.05
