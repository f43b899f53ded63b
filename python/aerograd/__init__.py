"""aerograd from Python: the energy-aware drone navigation environment of
docs/env-contract.md with the Gymnasium API, a vectorised form that steps without the GIL
into preallocated arrays, scenarios, and the deterministic policies of trained
runs (docs/python.md).

    import aerograd
    env = aerograd.DroneEnv(seed=42)
    obs, info = env.reset()
    obs, reward, terminated, truncated, info = env.step([1.0, 0.0, 0.0])

When gymnasium is importable, DroneEnv is a gymnasium.Env, its spaces are
gymnasium.spaces.Box, and it is registered as "aerograd/DroneNav-v0".
"""
import os as _os

import numpy as _np

from . import _core
from ._core import Layout, Scenario, discrete_action

OBS_DIM = _core.OBS_DIM
ACTION_DIM = _core.ACTION_DIM
NUM_DISCRETE_ACTIONS = _core.NUM_DISCRETE_ACTIONS
ENV_ID = "aerograd/DroneNav-v0"

__all__ = ["DroneEnv", "VecEnv", "Policy", "Layout", "Scenario", "load_scenario", "discrete_action", "Box",
           "OBS_DIM", "ACTION_DIM", "NUM_DISCRETE_ACTIONS", "ENV_ID"]


class Box:
    """A box of shape `shape` between `low` and `high` (what gymnasium.spaces.Box
    describes), used when gymnasium is not installed."""

    def __init__(self, low, high, shape, dtype):
        self.shape = tuple(shape)
        self.dtype = _np.dtype(dtype)
        self.low = _np.broadcast_to(_np.asarray(low, dtype=self.dtype), self.shape).copy()
        self.high = _np.broadcast_to(_np.asarray(high, dtype=self.dtype), self.shape).copy()

    def contains(self, x):
        x = _np.asarray(x)
        return (x.shape == self.shape and _np.can_cast(x.dtype, self.dtype)
                and bool(_np.all(x >= self.low)) and bool(_np.all(x <= self.high)))

    def sample(self, rng=None):
        rng = _np.random.default_rng() if rng is None else rng
        return rng.uniform(self.low, self.high).astype(self.dtype)

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


try:
    import gymnasium as _gym
except ImportError:
    _gym = None

_EnvBase = _gym.Env if _gym is not None else object
_Box = _gym.spaces.Box if _gym is not None else Box


def _observation_space():
    # Every component is clipped to [-1, 1] (docs/env-contract.md), noise or not.
    return _Box(low=-1.0, high=1.0, shape=(OBS_DIM,), dtype=_np.float64)


def _action_space():
    # u in [-1, 1]^3; the environment clips what lies outside.
    return _Box(low=-1.0, high=1.0, shape=(ACTION_DIM,), dtype=_np.float64)


_DEFAULTS = dict(obstacles=8, reward_mode="full", noise=0.0, wind=0.0, max_steps=400, obstacle_radius=0.6,
                 obstacle_speed=0.0, domain_randomisation=False)


class DroneEnv(_EnvBase):
    """The drone environment of docs/env-contract.md with the Gymnasium API.

    DroneEnv(seed=0, obstacles=8, reward_mode="full", noise=0.0, wind=0.0,
             max_steps=400, obstacle_radius=0.6, obstacle_speed=0.0,
             domain_randomisation=False)

    Observations are 16 float64 values in [-1, 1], actions u in [-1, 1]^3
    (clipped). info holds "termination" (None while the episode runs, else
    "success", "crash", "out_of_bounds", "depleted" or "truncated"), the four
    flags, "battery_used", "goal_distance", "battery_drain", "step" and
    "reward_terms" (step, progress, energy, terminal: they sum to the reward).
    A bad argument raises ValueError naming it.
    """

    metadata = {"render_modes": []}

    def __init__(self, seed=0, obstacles=8, reward_mode="full", noise=0.0, wind=0.0, max_steps=400,
                 obstacle_radius=0.6, obstacle_speed=0.0, domain_randomisation=False, render_mode=None):
        if render_mode is not None:
            raise ValueError(f"DroneEnv: render_mode = {render_mode!r}: no render modes (allowed: None)")
        self._kwargs = dict(obstacles=obstacles, reward_mode=reward_mode, noise=noise, wind=wind,
                            max_steps=max_steps, obstacle_radius=obstacle_radius, obstacle_speed=obstacle_speed,
                            domain_randomisation=domain_randomisation)
        self._env = _core.DroneEnv(seed=seed, **self._kwargs)
        self.render_mode = None
        self.observation_space = _observation_space()
        self.action_space = _action_space()

    @classmethod
    def from_scenario(cls, scenario):
        """An environment with the scenario's config and step seed; call
        reset_to(scenario.layout) to start its episode (what `aerograd replay`
        does)."""
        if isinstance(scenario, (str, _os.PathLike)):
            scenario = load_scenario(scenario)
        if not isinstance(scenario, Scenario):
            raise ValueError(f"DroneEnv.from_scenario: scenario = {scenario!r}: must be a Scenario or a path")
        return cls(seed=scenario.seed, **scenario.config)

    def reset(self, seed=None, options=None):
        """Starts an episode in a new arena; with a seed, both random streams
        restart from it. options={"layout": Layout} starts it in that arena
        instead (with a seed: as a new DroneEnv(seed) would, see reset_to)."""
        options = {} if options is None else options
        if not isinstance(options, dict):
            raise ValueError(f"DroneEnv.reset: options = {options!r}: must be a dict or None")
        unknown = sorted(set(options) - {"layout"})
        if unknown:
            raise ValueError(f"DroneEnv.reset: options key {unknown[0]!r}: unknown (allowed: 'layout')")
        if "layout" in options:
            if seed is not None:
                self._env = _core.DroneEnv(seed=seed, **self._kwargs)
            return self.reset_to(options["layout"])
        return self._env.reset(seed)

    def reset_to(self, layout):
        """Starts an episode in the given arena (a Layout), drawing nothing from
        the layout stream, with nominal physics (docs/environment.md)."""
        if not isinstance(layout, Layout):
            raise ValueError(f"DroneEnv.reset_to: layout = {layout!r}: must be an aerograd.Layout")
        return self._env.reset_to(layout)

    def step(self, action):
        """One 20 Hz step: (obs, reward, terminated, truncated, info)."""
        return self._env.step(action)

    def close(self):
        pass

    # The state, for plots and checks.
    position = property(lambda self: self._env.position, doc="position (m)")
    velocity = property(lambda self: self._env.velocity, doc="velocity (m/s)")
    battery = property(lambda self: self._env.battery, doc="battery (%)")
    steps = property(lambda self: self._env.steps, doc="steps in this episode")
    layout = property(lambda self: self._env.layout, doc="the current arena")
    initial_layout = property(lambda self: self._env.initial_layout, doc="the arena at the episode's start")
    episode_over = property(lambda self: self._env.episode_over)
    config = property(lambda self: self._env.config, doc="the keyword arguments (without seed)")


class VecEnv(_core.VecEnv):
    """n copies of DroneEnv, copy i seeded seed + i, stepped together without
    the GIL.

    VecEnv(n, seed=0, **DroneEnv keyword arguments)

    step(actions) takes an (n, 3) array (float64 and C-contiguous avoids a
    conversion) and returns (obs, rewards, terminated, truncated, info), the
    same arrays every call, filled in place: copy what must outlive the next
    step. A copy whose episode ended is reset at once: obs holds the new
    episode's first observation, info["final_observation"] the ended one's
    last (rows where info["_final_observation"] is True), and the other info
    arrays ("success", "crash", "out_of_bounds", "depleted", "battery_used",
    "goal_distance", "battery_drain", "step", "r_step", "r_progress",
    "r_energy", "r_terminal") describe the step just taken.
    """

    def __init__(self, n, seed=0, obstacles=8, reward_mode="full", noise=0.0, wind=0.0, max_steps=400,
                 obstacle_radius=0.6, obstacle_speed=0.0, domain_randomisation=False):
        super().__init__(n=n, seed=seed, obstacles=obstacles, reward_mode=reward_mode, noise=noise, wind=wind,
                         max_steps=max_steps, obstacle_radius=obstacle_radius, obstacle_speed=obstacle_speed,
                         domain_randomisation=domain_randomisation)
        self.single_observation_space = _observation_space()
        self.single_action_space = _action_space()
        self.observation_space = _Box(low=-1.0, high=1.0, shape=(self.num_envs, OBS_DIM), dtype=_np.float64)
        self.action_space = _Box(low=-1.0, high=1.0, shape=(self.num_envs, ACTION_DIM), dtype=_np.float64)


class Policy(_core.Policy):
    """The deterministic policy of a complete training run (SAC, TD3, PPO or DQN).

    policy = Policy.load("runs/sac_tuned_s42")
    u = policy.act(obs)          # (16,) -> (3,), or (k, 16) -> (k, 3)
    i = policy.act_index(obs)    # DQN: the greedy action's index

    act is the agent's act_deterministic, one row at a time, so its numbers are
    those `aerograd eval` acts on.
    """

    @classmethod
    def load(cls, run_dir):
        run_dir = _os.fspath(run_dir)
        return cls(run_dir)

    def __call__(self, obs):
        return self.act(obs)

    def __repr__(self):
        return f"Policy({self.algo}, preset {self.preset}, seed {self.seed}, {self.steps} steps, {self.run_dir!r})"


def load_scenario(path):
    """Reads a scenario JSON file (docs/environment.md): its layout, the
    environment's keyword arguments (config) and the step seed."""
    path = _os.fspath(path)
    if not _os.path.isfile(path):
        raise FileNotFoundError(f"load_scenario: {path}: no such file")
    return _core.load_scenario(path)


if _gym is not None:
    if ENV_ID not in _gym.registry:
        _gym.register(id=ENV_ID, entry_point="aerograd:DroneEnv")
