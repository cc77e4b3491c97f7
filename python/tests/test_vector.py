"""The vector environment: N copies stepped in Rust, as a Gymnasium vector env."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import uav


def test_matches_single_envs_step_for_step_with_next_step_autoreset():
    n = 5
    vec = uav.make_vec("uav/Pendulum-v1", n)
    singles = [uav.make("uav/Pendulum-v1") for _ in range(n)]
    obs, _ = vec.reset(seed=10)
    assert obs.shape == (n, 3) and obs.dtype == np.float32
    for i, env in enumerate(singles):
        o, _ = env.reset(seed=10 + i)
        np.testing.assert_array_equal(obs[i], o)
    rng = np.random.default_rng(0)
    ended = np.zeros(n, dtype=bool)
    resets_seen = 0
    for _ in range(450):
        actions = rng.uniform(-2, 2, size=(n, 1)).astype(np.float32)
        obs, rew, term, trunc, info = vec.step(actions)
        assert rew.dtype == np.float64 and term.dtype == trunc.dtype == np.bool_
        for i, env in enumerate(singles):
            if ended[i]:
                # NEXT_STEP: this call reset copy i (its stream continues, no new seed).
                o, _ = env.reset()
                np.testing.assert_array_equal(obs[i], o)
                assert rew[i] == 0.0 and not term[i] and not trunc[i]
                resets_seen += 1
            else:
                o, r, te, tr, _ = env.step(actions[i])
                np.testing.assert_array_equal(obs[i], o)
                assert rew[i] == r and term[i] == te and trunc[i] == tr
        ended = term | trunc
    assert resets_seen == 2 * n  # episodes of 200 steps: two ends in 450 steps


def test_returned_arrays_are_fresh_each_step():
    vec = uav.make_vec("uav/Pendulum-v1", 3, seed=0)
    first, _ = vec.reset(seed=0)
    kept = first.copy()
    second, *_ = vec.step(np.ones((3, 1), dtype=np.float32))
    np.testing.assert_array_equal(first, kept)
    assert not np.shares_memory(first, second)


def test_states_option_and_states():
    vec = uav.make_vec("uav/Pendulum-v1", 2, seed=0)
    states = np.array([[0.5, 0.1], [-1.0, 2.0]])
    vec.reset(options={"state": states})
    np.testing.assert_array_equal(vec.states(), states)
    with pytest.raises(uav.StateError):
        vec.reset(options={"state": np.zeros((2, 3))})


def test_is_a_gymnasium_vector_env():
    vec = gym.make_vec("uav/Pendulum-v1", num_envs=4, vectorization_mode="vector_entry_point")
    assert isinstance(vec, gym.vector.VectorEnv)
    assert vec.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    assert vec.single_action_space == gym.spaces.Box(-2.0, 2.0, (1,), np.float32)
    assert vec.action_space.shape == (4, 1)
    vec = gym.wrappers.vector.RecordEpisodeStatistics(vec)
    vec.reset(seed=1)
    done = 0
    for _ in range(200):
        _, _, term, trunc, info = vec.step(vec.action_space.sample())
        done += int(np.sum(term | trunc))
    assert done == 4
    assert np.all(info["_episode"]) and np.all(info["episode"]["l"] == 200)


def test_agrees_with_sync_vector_env_of_the_same_envs():
    n = 3
    ours = uav.make_vec("uav/Pendulum-v1", n)
    sync = gym.vector.SyncVectorEnv([lambda: uav.make("uav/Pendulum-v1") for _ in range(n)])
    a, _ = ours.reset(seed=4)
    b, _ = sync.reset(seed=4)
    np.testing.assert_array_equal(a, b)
    for _ in range(205):
        act = sync.action_space.sample()
        a, ra, ta, tra, _ = ours.step(act)
        b, rb, tb, trb, _ = sync.step(act)
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(ra, rb)
        np.testing.assert_array_equal(tra, trb)


def test_bad_shapes_are_action_errors():
    vec = uav.make_vec("uav/Pendulum-v1", 2)
    vec.reset(seed=0)
    with pytest.raises((uav.ActionError, ValueError)):
        vec.step(np.zeros((3, 1), dtype=np.float32))
    with pytest.raises(uav.ConfigError, match="num_envs"):
        uav.make_vec("uav/Pendulum-v1", 0)


@pytest.mark.parametrize("gym_id", [t.gym_id for t in uav.tasks()])
def test_every_task_vectorises_like_its_single_env(gym_id):
    n = 2
    vec = uav.make_vec(gym_id, n)
    singles = [uav.make(gym_id) for _ in range(n)]
    obs, _ = vec.reset(seed=20)
    for i, env in enumerate(singles):
        o, _ = env.reset(seed=20 + i)
        np.testing.assert_array_equal(obs[i], o)
    vec.single_action_space.seed(1)
    ended = np.zeros(n, dtype=bool)
    for _ in range(60):
        actions = np.stack([vec.single_action_space.sample() for _ in range(n)])
        obs, rew, term, trunc, info = vec.step(actions)
        single_infos = []
        for i, env in enumerate(singles):
            if ended[i]:
                o, single_info = env.reset()
                np.testing.assert_array_equal(obs[i], o)
            else:
                o, r, te, tr, single_info = env.step(actions[i])
                np.testing.assert_array_equal(obs[i], o)
                assert (rew[i], term[i], trunc[i]) == (r, te, tr)
            single_infos.append(single_info)
        # Gymnasium's vector info layout: a value array and a `_key` mask per key, set
        # exactly for the copies whose own info has the key.
        keys = {k for k in info if not k.startswith("_")}
        assert keys == {k for d in single_infos for k in d}
        for key in keys:
            for i, single_info in enumerate(single_infos):
                assert info[f"_{key}"][i] == (key in single_info), key
                if key in single_info:
                    # NaN where a metric is undefined (e.g. no steady phase yet).
                    assert np.array_equal(info[key][i], single_info[key], equal_nan=True), key
        ended = term | trunc


def test_same_step_autoreset_matches_gymnasiums_sync_vector_env():
    n = 3
    mode = gym.vector.AutoresetMode.SAME_STEP
    ours = uav.make_vec("uav/Pendulum-v1", n, autoreset_mode=mode)
    assert ours.metadata["autoreset_mode"] == mode
    sync = gym.vector.SyncVectorEnv([lambda: uav.make("uav/Pendulum-v1") for _ in range(n)], autoreset_mode=mode)
    a, _ = ours.reset(seed=9)
    b, _ = sync.reset(seed=9)
    np.testing.assert_array_equal(a, b)
    ends = 0
    for _ in range(420):
        act = sync.action_space.sample()
        a, ra, ta, tra, ia = ours.step(act)
        b, rb, tb, trb, ib = sync.step(act)
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(ra, rb)
        np.testing.assert_array_equal(tra, trb)
        assert ("final_obs" in ia) == ("final_obs" in ib)
        if "final_obs" in ia:
            ends += int(ia["_final_obs"].sum())
            np.testing.assert_array_equal(ia["_final_obs"], ib["_final_obs"])
            for i in np.flatnonzero(ib["_final_obs"]):
                np.testing.assert_array_equal(ia["final_obs"][i], ib["final_obs"][i])
    assert ends == 2 * n
