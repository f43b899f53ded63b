"""Shared by the Python tests: where the built tool and helpers are (CTest
passes them in the environment, tests/python/CMakeLists.txt), and short
trained runs made with the tool."""
import os
import subprocess
import sys

import pytest

SOURCE_DIR = os.environ.get("AEROGRAD_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
AEROGRAD = os.environ.get("AEROGRAD_BINARY", "")
POLICY_REFERENCE = os.environ.get("AEROGRAD_POLICY_REFERENCE", "")
PYTHON = os.environ.get("AEROGRAD_PYTHON", sys.executable)


def run_tool(*args, cwd=None):
    """Runs the aerograd tool; returns the CompletedProcess (text)."""
    if not AEROGRAD:
        pytest.fail("AEROGRAD_BINARY is not set: run these tests through ctest")
    return subprocess.run([AEROGRAD, *map(str, args)], cwd=cwd, capture_output=True, text=True, stdin=subprocess.DEVNULL)


def train(out, algo, preset, *sets, steps=1000):
    """A short training run with updates (so the weights are not the initial ones)."""
    args = ["train", "--algo", algo, "--preset", preset, "--steps", steps, "--quiet", "--eval-every", 0,
            "--eval-episodes", 1, "--out", out]
    for s in sets:
        args += ["--set", s]
    r = run_tool(*args)
    assert r.returncode == 0, r.stderr
    return str(out)


# How each run is trained: tuned SAC, TD3 and PPO (SAC and TD3 scale the
# observation's goal terms), a dueling DQN with an observation scale.
RUNS = {
    "sac": ("sac", "tuned", "warmup=200"),
    "td3": ("td3", "tuned", "warmup=200"),
    "ppo": ("ppo", "tuned", "n_steps=256"),
    "dqn": ("dqn", "tuned", "warmup=200", "dueling=true", "obs_scale=[5,5,5,1,1,1,1,5,1,1,1,1,1,1,1,1]"),
}


def play_episode(env, policy):
    """One episode of `policy` from env.reset(): (return, length, last info, truncated)."""
    obs, _ = env.reset()
    total, length = 0.0, 0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy.act(obs))
        total += reward
        length += 1
        if terminated or truncated:
            return total, length, info, truncated


class Runs:
    """Trained runs by name, each trained the first time it is asked for."""

    def __init__(self, root):
        self.root, self.done = root, {}

    def __getitem__(self, name):
        if name not in self.done:
            self.done[name] = train(self.root / name, *RUNS[name])
        return self.done[name]


@pytest.fixture(scope="session")
def runs(tmp_path_factory):
    return Runs(tmp_path_factory.mktemp("runs"))
