"""Bad arguments raise ValueError naming the argument (and nothing changes)."""
import math

import numpy as np
import pytest

import aerograd

BAD_ENV_ARGS = [
    ("seed", -1), ("seed", 2**64), ("seed", 1.5), ("seed", "7"),
    ("obstacles", 65), ("obstacles", -1), ("obstacles", 2.0), ("obstacles", True),
    ("reward_mode", "energy"), ("reward_mode", 3),
    ("noise", -0.1), ("noise", math.nan), ("noise", "a lot"),
    ("wind", -1.0), ("wind", math.inf),
    ("max_steps", 0), ("max_steps", 2**40),
    ("obstacle_radius", 0.0), ("obstacle_radius", 1.6),
    ("obstacle_speed", -0.5),
    ("domain_randomisation", 1),
]


@pytest.mark.parametrize("field,value", BAD_ENV_ARGS)
def test_drone_env_names_the_bad_argument(field, value):
    with pytest.raises(ValueError, match=rf"DroneEnv: {field} = "):
        aerograd.DroneEnv(**{field: value})


@pytest.mark.parametrize("field,value", [("n", 0), ("n", "4"), ("seed", -3), ("noise", -1.0), ("max_steps", 0)])
def test_vec_env_names_the_bad_argument(field, value):
    kwargs = {"n": 2, field: value}
    with pytest.raises(ValueError, match=rf"VecEnv: {field} = "):
        aerograd.VecEnv(**kwargs)


def test_bad_actions_name_the_action_and_change_nothing():
    env = aerograd.DroneEnv(seed=1)
    env.reset()
    for action in ([1.0, 2.0], [[0, 0, 0]], "up", [0.0, math.nan, 0.0], [math.inf, 0, 0]):
        with pytest.raises(ValueError, match="action"):
            env.step(action)
    assert env.steps == 0
    vec = aerograd.VecEnv(3, seed=1)
    before = vec.observations.copy()
    for actions in (np.zeros((2, 3)), np.zeros((3, 2)), np.zeros(9), "x"):
        with pytest.raises(ValueError, match=r"VecEnv.step: actions = .*\(n, 3\) = \(3, 3\)"):
            vec.step(actions)
    nan = np.zeros((3, 3))
    nan[2, 1] = math.nan
    with pytest.raises(ValueError, match=r"actions\(2, 1\)"):
        vec.step(nan)
    assert np.array_equal(vec.observations, before)


def test_reset_options_and_seed():
    env = aerograd.DroneEnv(seed=1)
    with pytest.raises(ValueError, match="options key 'layot'"):
        env.reset(options={"layot": None})
    with pytest.raises(ValueError, match="DroneEnv.reset: seed = -2"):
        env.reset(seed=-2)
    with pytest.raises(ValueError, match="layout = "):
        env.reset_to({"start": [0, 0, 0]})
    with pytest.raises(ValueError, match="render_mode"):
        aerograd.DroneEnv(render_mode="human")


def test_layouts_name_the_bad_field():
    ok = dict(obstacles=[[0, 0, 0]], start=[-3, 0, 0], goal=[3, 0, 0])
    for field, value in (("obstacles", [[0, 0]]), ("start", [1, 2]), ("goal", [0, math.nan, 0]),
                         ("obstacle_velocities", [[0, 0, 0], [1, 0, 0]])):
        with pytest.raises(ValueError, match=f"Layout: {field}"):
            aerograd.Layout(**{**ok, field: value})
    env = aerograd.DroneEnv(seed=1)
    with pytest.raises(ValueError, match="start"):  # inside an obstacle
        env.reset_to(aerograd.Layout(obstacles=[[-3, 0, 0]], start=[-3, 0.1, 0], goal=[3, 0, 0]))
    with pytest.raises(ValueError, match="Layout.goal"):  # outside the arena
        env.reset_to(aerograd.Layout(obstacles=[], start=[-3, 0, 0], goal=[6, 0, 0]))


def test_scenarios_name_the_file_and_field(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing.json"):
        aerograd.load_scenario(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text('{"obstacles": [], "start": [-3, 0, 0], "goal": [3, 0, 0], "gaol": [1, 1, 1]}')
    with pytest.raises(ValueError, match="bad.json.*gaol"):
        aerograd.load_scenario(bad)
    with pytest.raises(ValueError, match="scenario"):
        aerograd.DroneEnv.from_scenario(42)


def test_discrete_action_names_the_index():
    for index in (27, -1, 1.0):
        with pytest.raises(ValueError, match="index"):
            aerograd.discrete_action(index)


def test_policies_name_the_run_and_the_observation(tmp_path, runs):
    with pytest.raises(ValueError, match="nowhere"):
        aerograd.Policy.load(tmp_path / "nowhere")
    (tmp_path / "half").mkdir()
    with pytest.raises(ValueError, match="not a complete run"):
        aerograd.Policy.load(tmp_path / "half")
    sac = aerograd.Policy.load(runs["sac"])
    for obs in (np.zeros(15), np.zeros((2, 17)), np.zeros((2, 3, 16)), "obs"):
        with pytest.raises(ValueError, match=r"Policy.act: obs = .*\(16,\) or \(n, 16\)"):
            sac.act(obs)
    bad = np.zeros((3, 16))
    bad[1, 4] = math.nan
    with pytest.raises(ValueError, match=r"obs\[1, 4\] = nan"):
        sac.act(bad)
    with pytest.raises(ValueError, match="only a DQN"):
        sac.act_index(np.zeros(16))
