"""When gymnasium is importable, DroneEnv is a gymnasium.Env with
gymnasium.spaces.Box spaces, registered as aerograd/DroneNav-v0. gymnasium is
not a Debian package: the registration is checked against a stand-in module
with gymnasium's names, and against gymnasium itself where it is installed."""
import os
import subprocess
import textwrap

import pytest

from conftest import PYTHON

STAND_IN = {
    "__init__.py": """
        registry = {}
        class Env:
            pass
        def register(id, entry_point, **kwargs):
            registry[id] = entry_point
        from . import spaces
    """,
    "spaces.py": """
        import numpy as np
        class Box:
            def __init__(self, low, high, shape, dtype):
                self.low, self.high, self.shape, self.dtype = low, high, shape, np.dtype(dtype)
    """,
}


def run_python(code, extra_path=None):
    env = dict(os.environ)
    if extra_path:
        env["PYTHONPATH"] = extra_path + os.pathsep + env.get("PYTHONPATH", "")
    return subprocess.run([PYTHON, "-c", textwrap.dedent(code)], capture_output=True, text=True, env=env)


def test_with_gymnasium_importable_drone_env_is_a_registered_gymnasium_env(tmp_path):
    package = tmp_path / "gymnasium"
    package.mkdir()
    for name, text in STAND_IN.items():
        (package / name).write_text(textwrap.dedent(text))
    r = run_python("""
        import gymnasium, aerograd
        assert issubclass(aerograd.DroneEnv, gymnasium.Env)
        assert gymnasium.registry[aerograd.ENV_ID] == "aerograd:DroneEnv", gymnasium.registry
        env = aerograd.DroneEnv(seed=1)
        assert isinstance(env.observation_space, gymnasium.spaces.Box)
        assert isinstance(env.action_space, gymnasium.spaces.Box)
        assert env.observation_space.shape == (16,) and env.action_space.shape == (3,)
        obs, info = env.reset(seed=3)
        print("ok", obs.shape)
    """, str(tmp_path))
    assert r.returncode == 0, r.stderr
    assert "ok (16,)" in r.stdout


def test_without_gymnasium_the_spaces_are_aerograds_own(tmp_path):
    # A gymnasium that cannot be imported, ahead of any installed one.
    (tmp_path / "gymnasium.py").write_text("raise ImportError('not installed')\n")
    r = run_python("""
        import aerograd
        assert aerograd.DroneEnv.__mro__[1] is object
        env = aerograd.DroneEnv(seed=1)
        assert type(env.observation_space) is aerograd.Box
        print("ok")
    """, str(tmp_path))
    assert r.returncode == 0, r.stderr
    assert "ok" in r.stdout


def test_gymnasiums_own_checker_passes_where_gymnasium_is_installed():
    gymnasium = pytest.importorskip("gymnasium")
    from gymnasium.utils.env_checker import check_env

    import aerograd
    check_env(gymnasium.make(aerograd.ENV_ID).unwrapped)
