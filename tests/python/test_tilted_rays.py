"""DroneEnv(tilted_rays=True): 24 observations whose first 16 are the
paper's, a pickle that steps on bit for bit, VecEnv's refusal, and a policy
trained with the tilted rays acting in Python as `aerograd eval` does."""
import json
import pickle

import numpy as np
import pytest

import aerograd
from conftest import play_episode, run_tool


def test_the_first_16_are_the_papers_and_the_space_has_24():
    with_rays = aerograd.DroneEnv(seed=4, tilted_rays=True)
    without = aerograd.DroneEnv(seed=4)
    assert with_rays.observation_space.shape == (24,) and without.observation_space.shape == (16,)
    assert with_rays.config["tilted_rays"] is True and "tilted_rays" not in without.config
    a, _ = with_rays.reset()
    b, _ = without.reset()
    assert a.shape == (24,) and np.array_equal(a[:16], b)
    rng = np.random.default_rng(3)
    tilted = [a[16:]]
    for _ in range(100):
        u = rng.uniform(-1, 1, 3)
        a, ra, ta, tra, _ = with_rays.step(u)
        b, rb, tb, trb, _ = without.step(u)
        assert np.array_equal(a[:16], b) and ra == rb and (ta, tra) == (tb, trb)
        assert with_rays.observation_space.contains(a)
        tilted.append(a[16:])
        if ta or tra:
            break
    assert len(np.unique(np.array(tilted), axis=0)) > 1  # the readings change as it flies


def test_a_pickle_steps_on_bit_for_bit_with_noise():
    env = aerograd.DroneEnv(seed=8, noise=0.05, tilted_rays=True)
    env.reset()
    rng = np.random.default_rng(1)
    for _ in range(20):
        env.step(rng.uniform(-1, 1, 3))
    copy = pickle.loads(pickle.dumps(env))
    for _ in range(30):
        u = rng.uniform(-1, 1, 3)
        a, b = env.step(u), copy.step(u)
        assert np.array_equal(a[0], b[0]) and a[1] == b[1]
        if a[2] or a[3]:
            break


def test_vec_env_refuses_them_naming_the_argument():
    with pytest.raises(ValueError, match="tilted_rays = True"):
        aerograd.VecEnv(2, tilted_rays=True)
    with pytest.raises(ValueError, match="tilted_rays"):
        aerograd.DroneEnv(tilted_rays="yes")


def test_a_policy_trained_with_them_acts_as_aerograd_eval(tmp_path):
    run = tmp_path / "run"
    r = run_tool("train", "--algo", "sac", "--preset", "tuned", "--tilted-rays", "--steps", 1000, "--quiet",
                 "--eval-every", 0, "--eval-episodes", 1, "--set", "warmup=200", "--out", run)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "eval"
    r = run_tool("eval", "--run", run, "--out", out, "--episodes", 2, "--noise", 0.05, "--quiet")
    assert r.returncode == 0, r.stderr
    result = json.loads((out / "eval.json").read_text())
    assert result["eval_env"]["tilted_rays"] is True  # eval keeps the run's sensors
    policy = aerograd.Policy.load(run)
    assert policy.obs_scale.shape == (24,)
    with pytest.raises(ValueError, match=r"\(24,\)"):
        policy.act(np.zeros(16))
    env = aerograd.DroneEnv(seed=result["eval_seed"], noise=0.05, tilted_rays=True)
    for episode in result["episodes"]:
        total, length, _, _ = play_episode(env, policy)
        assert length == episode["length"] and total == episode["return"]  # bit for bit
