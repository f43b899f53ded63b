"""Policy.load(run) -> act(obs): the C++ act_deterministic's numbers, single or
batched, and on whole episodes the actions `aerograd eval` takes."""
import json
import subprocess

import numpy as np
import pytest

import aerograd
from conftest import POLICY_REFERENCE, play_episode, run_tool


def observations(count, seed=5):
    """Observations of random-action episodes, with noise so every component varies."""
    env = aerograd.DroneEnv(seed=seed, noise=0.05, max_steps=100)
    rng = np.random.default_rng(seed)
    obs, _ = env.reset()
    out = [obs]
    while len(out) < count:
        obs, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 3))
        out.append(env.reset()[0] if terminated or truncated else obs)
    return np.stack(out)


def reference(run_dir, obs):
    """The library's act_deterministic (and DQN's greedy index) for each row."""
    text = "".join(" ".join(float(x).hex() for x in row) + "\n" for row in obs)
    r = subprocess.run([POLICY_REFERENCE, run_dir], input=text, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    rows = [line.split() for line in r.stdout.splitlines()]
    return np.array([int(row[0]) for row in rows]), np.array([[float.fromhex(v) for v in row[1:]] for row in rows])


@pytest.mark.parametrize("name", ["sac", "td3", "ppo", "dqn"])
def test_act_is_the_cpp_act_deterministic_bit_for_bit(runs, name):
    policy = aerograd.Policy.load(runs[name])
    assert policy.algo == name and policy.discrete == (name == "dqn")
    obs = observations(300)
    index, expected = reference(runs[name], obs)
    batched = policy.act(obs)
    assert batched.shape == (300, 3) and batched.dtype == np.float64
    assert np.array_equal(batched, expected)
    for k in range(0, 300, 37):
        single = policy.act(obs[k])
        assert single.shape == (3,) and np.array_equal(single, expected[k])
    assert np.array_equal(policy(obs[:5]), expected[:5])
    assert len(np.unique(expected, axis=0)) > 1  # the policy acts differently on different observations
    if name == "dqn":
        assert np.array_equal(policy.act_index(obs), index)
        assert policy.act_index(obs[3]) == index[3]
        assert all(np.array_equal(aerograd.discrete_action(int(i)), u) for i, u in zip(index, expected))
        assert list(policy.obs_scale) == [5, 5, 5, 1, 1, 1, 1, 5, 1, 1, 1, 1, 1, 1, 1, 1]


def env_kwargs(eval_env):
    """DroneEnv keyword arguments for an eval.json "eval_env"."""
    return dict(obstacles=eval_env["n_obstacles"], reward_mode=eval_env["reward_mode"], noise=eval_env["sensor_noise"],
                wind=eval_env["wind_sigma"], max_steps=eval_env["max_steps"],
                obstacle_radius=eval_env["obstacle_radius"], obstacle_speed=eval_env["obstacle_speed"],
                domain_randomisation=eval_env["domain_randomisation"])


@pytest.mark.parametrize("name", ["sac", "dqn"])
def test_episodes_are_those_of_aerograd_eval(runs, name, tmp_path):
    out = tmp_path / "eval"
    r = run_tool("eval", "--run", runs[name], "--out", out, "--episodes", 3, "--noise", 0.05, "--wind", 0.2,
                 "--quiet")
    assert r.returncode == 0, r.stderr
    result = json.loads((out / "eval.json").read_text())
    policy = aerograd.Policy.load(runs[name])
    assert result["eval_seed"] == policy.eval_seed
    env = aerograd.DroneEnv(seed=result["eval_seed"], **env_kwargs(result["eval_env"]))
    for episode in result["episodes"]:
        total, length, info, truncated = play_episode(env, policy)
        assert length == episode["length"]
        assert total == episode["return"]  # bit for bit
        assert info["success"] == episode["success"] and info["crash"] == episode["crash"]
        assert truncated == episode["truncated"]
