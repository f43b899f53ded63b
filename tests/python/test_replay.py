"""A scenario replayed from Python gives `aerograd replay`'s trajectory bit for
bit: the same state, reward terms, observation and flags at every step."""
import csv
import json

import numpy as np
import pytest

import aerograd
from conftest import run_tool

SCENARIO = {
    "obstacles": [[0.0, 0.5, 0.0], [1.5, -1.0, 0.5], [-1.0, 1.5, -0.5]],
    "obstacle_velocities": [[0.3, 0.0, 0.0], [0.0, -0.2, 0.1], [0.0, 0.0, 0.0]],
    "start": [-3.0, 0.0, 0.0],
    "goal": [3.0, 0.2, 0.1],
    "config": {"sensor_noise": 0.05, "wind_sigma": 0.4, "max_steps": 150, "seed": 17, "reward_mode": "full"},
}


@pytest.fixture
def replayed(tmp_path):
    scenario = tmp_path / "arena.json"
    scenario.write_text(json.dumps(SCENARIO))
    rng = np.random.default_rng(9)
    actions = rng.uniform(-1.2, 1.2, size=(120, 3))  # some outside [-1, 1]: clipped by both
    actions_file = tmp_path / "actions.txt"
    actions_file.write_text("".join(f"{a[0]!r} {a[1]!r} {a[2]!r}\n" for a in actions))
    out = tmp_path / "steps.csv"
    r = run_tool("replay", "--scenario", scenario, "--actions", actions_file, "--out", out)
    assert r.returncode == 0, r.stderr
    with open(out) as f:
        rows = list(csv.DictReader(f))
    return scenario, actions, rows


def row_of(env, step, reward, info, obs, terminated, truncated):
    """What `aerograd replay` writes for a step, from the Python side."""
    row = {"step": step, "x": env.position[0], "y": env.position[1], "z": env.position[2],
           "vx": env.velocity[0], "vy": env.velocity[1], "vz": env.velocity[2], "battery": env.battery,
           "reward": reward, "r_step": info["reward_terms"]["step"], "r_progress": info["reward_terms"]["progress"],
           "r_energy": info["reward_terms"]["energy"], "r_terminal": info["reward_terms"]["terminal"]}
    row.update({f"obs{i}": obs[i] for i in range(16)})
    row.update({"terminated": int(terminated), "truncated": int(truncated), "success": int(info["success"]),
                "crash": int(info["crash"]), "out_of_bounds": int(info["out_of_bounds"]),
                "depleted": int(info["depleted"])})
    return row


def assert_same(csv_row, row, where):
    for key, value in row.items():
        expected = float(csv_row[key])  # written with 17 digits: read back exactly
        assert float(value) == expected, f"{where}: {key} = {value!r}, replay wrote {csv_row[key]}"


def python_rows(env, start, actions):
    obs, info = start
    rows = [row_of(env, 0, 0.0, info, obs, False, False)]
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        rows.append(row_of(env, info["step"], reward, info, obs, terminated, truncated))
        if terminated or truncated:
            break
    return rows


def test_the_same_scenario_and_actions_give_replays_trajectory_bit_for_bit(replayed):
    scenario_file, actions, csv_rows = replayed
    scenario = aerograd.load_scenario(scenario_file)
    assert scenario.seed == 17
    assert scenario.config["noise"] == 0.05 and scenario.config["max_steps"] == 150
    env = aerograd.DroneEnv.from_scenario(scenario)
    rows = python_rows(env, env.reset_to(scenario.layout), actions)
    assert len(rows) == len(csv_rows) > 10
    for k, (csv_row, row) in enumerate(zip(csv_rows, rows)):
        assert_same(csv_row, row, f"step {k}")
    # The moving obstacles moved; the initial arena is the scenario's.
    assert np.array_equal(env.initial_layout.obstacles, np.array(SCENARIO["obstacles"]))
    assert not np.array_equal(env.layout.obstacles, env.initial_layout.obstacles)


def test_reset_with_a_seed_and_a_layout_is_a_fresh_environment_on_that_arena(replayed):
    scenario_file, actions, csv_rows = replayed
    scenario = aerograd.load_scenario(scenario_file)
    env = aerograd.DroneEnv(seed=999, **scenario.config)
    env.reset()
    env.step([1, 1, 1])  # whatever happened before
    layout = aerograd.Layout(obstacles=SCENARIO["obstacles"], start=SCENARIO["start"], goal=SCENARIO["goal"],
                             obstacle_velocities=SCENARIO["obstacle_velocities"])
    rows = python_rows(env, env.reset(seed=scenario.seed, options={"layout": layout}), actions)
    assert len(rows) == len(csv_rows)
    for k, (csv_row, row) in enumerate(zip(csv_rows, rows)):
        assert_same(csv_row, row, f"step {k}")


def test_baseline_on_the_scenario_writes_the_same_columns(replayed, tmp_path):
    scenario_file, _, csv_rows = replayed
    out = tmp_path / "astar.csv"
    r = run_tool("baseline", "--scenario", scenario_file, "--out", out)
    assert r.returncode == 0, r.stderr
    with open(out) as f:
        reader = csv.DictReader(f)
        astar = list(reader)
    assert list(astar[0]) == list(csv_rows[0])
    assert astar[0]["x"] == csv_rows[0]["x"]  # the same start
