"""aerograd from Python: the energy-aware drone navigation environment of
docs/env-contract.md with the Gymnasium 1.x API, a vectorised form that steps
without the GIL (Gymnasium 1.x's vector API), scenarios, and the deterministic
policies of trained runs (docs/python.md).

    import aerograd
    env = aerograd.DroneEnv(seed=42)
    obs, info = env.reset()
    obs, reward, terminated, truncated, info = env.step([1.0, 0.0, 0.0])

When gymnasium (1.x) is importable, DroneEnv is a gymnasium.Env, VecEnv a
gymnasium.vector.VectorEnv, the spaces are gymnasium.spaces.Box, and DroneEnv
is registered as "aerograd/DroneNav-v0". Without it, the same classes stand on
aerograd's own bases, which follow the same rules.
"""
import enum as _enum
import operator as _operator
import os as _os

import numpy as _np

from . import _core
from ._core import Layout, Scenario, discrete_action

__version__ = _core.__version__
OBS_DIM = _core.OBS_DIM
ACTION_DIM = _core.ACTION_DIM
NUM_DISCRETE_ACTIONS = _core.NUM_DISCRETE_ACTIONS
ENV_ID = "aerograd/DroneNav-v0"
GYMNASIUM_API = "1.2"  # the Gymnasium version whose API these classes follow (docs/python.md)

__all__ = ["DroneEnv", "VecEnv", "Policy", "Layout", "Scenario", "load_scenario", "discrete_action", "Box",
           "AutoresetMode", "OBS_DIM", "ACTION_DIM", "NUM_DISCRETE_ACTIONS", "ENV_ID", "__version__"]

try:
    import gymnasium as _gym
except ImportError:
    _gym = None


def _np_random(seed=None):
    """gymnasium.utils.seeding.np_random: a PCG64 generator from the seed's
    SeedSequence, and the seed it was made from (the entropy drawn when None)."""
    seed_seq = _np.random.SeedSequence(seed)
    return _np.random.Generator(_np.random.PCG64(seed_seq)), seed_seq.entropy


def _seed_argument(seed, who):
    """None, or the seed as a Python int; ValueError naming it otherwise."""
    if seed is None:
        return None
    try:
        if isinstance(seed, (bool, _np.bool_)):
            raise TypeError
        value = _operator.index(seed)
    except TypeError:
        raise ValueError(f"{who}: seed = {seed!r}: must be an integer in [0, 2**64)") from None
    if not 0 <= value < 2**64:
        raise ValueError(f"{who}: seed = {seed!r}: must be an integer in [0, 2**64)")
    return value


def _not_initialised(obj):
    name = type(obj).__name__
    return TypeError(f"{name}: this object was made with __new__ and never initialised; make it as {name}(...)")


class Box:
    """A box of shape `shape` between `low` and `high` with gymnasium.spaces.Box's
    interface (contains / `in`, seed, sample, np_random), used when gymnasium is
    not installed."""

    def __init__(self, low, high, shape, dtype, seed=None):
        self.shape = tuple(shape)
        self.dtype = _np.dtype(dtype)
        self.low = _np.broadcast_to(_np.asarray(low, dtype=self.dtype), self.shape).copy()
        self.high = _np.broadcast_to(_np.asarray(high, dtype=self.dtype), self.shape).copy()
        self._np_random = None
        if seed is not None:
            self.seed(seed)

    @property
    def np_random(self):
        if self._np_random is None:
            self.seed()
        return self._np_random

    def seed(self, seed=None):
        self._np_random, entropy = _np_random(_seed_argument(seed, "Box.seed"))
        return [entropy]

    def contains(self, x):
        if not isinstance(x, _np.ndarray):
            try:
                x = _np.asarray(x, dtype=self.dtype)
            except (ValueError, TypeError):
                return False
        return bool(_np.can_cast(x.dtype, self.dtype) and x.shape == self.shape
                    and _np.all(x >= self.low) and _np.all(x <= self.high))

    __contains__ = contains

    def sample(self, mask=None, probability=None):
        if mask is not None or probability is not None:
            raise ValueError(f"Box.sample: mask = {mask!r}, probability = {probability!r}: a Box takes neither")
        return self.np_random.uniform(self.low, self.high, size=self.shape).astype(self.dtype)

    def __eq__(self, other):
        return (isinstance(other, Box) and self.shape == other.shape and self.dtype == other.dtype
                and _np.array_equal(self.low, other.low) and _np.array_equal(self.high, other.high))

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


class _Seeded:
    """What gymnasium's Env and VectorEnv share, for when gymnasium is absent:
    np_random seeded by reset(seed=...) as they do, unwrapped, spec and the
    context manager."""

    spec = None
    render_mode = None
    _np_random = None
    _np_random_seed = None

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self._np_random, self._np_random_seed = _np_random(seed)

    @property
    def unwrapped(self):
        return self

    @property
    def np_random(self):
        if self._np_random is None:
            self._np_random, self._np_random_seed = _np_random()
        return self._np_random

    @np_random.setter
    def np_random(self, value):
        self._np_random, self._np_random_seed = value, -1

    @property
    def np_random_seed(self):
        if self._np_random_seed is None:
            self._np_random, self._np_random_seed = _np_random()
        return self._np_random_seed

    def __enter__(self):
        return self

    def __exit__(self, *args):
        self.close()
        return False


class _Env(_Seeded):
    """What gymnasium.Env gives an environment, for when gymnasium is absent:
    _Seeded's, metadata and close."""

    metadata = {"render_modes": []}

    def close(self):
        pass

    def __str__(self):
        return f"<{type(self).__name__} instance>" if self.spec is None else f"<{type(self).__name__}<{self.spec.id}>>"


class _VectorEnv(_Seeded):
    """What gymnasium.vector.VectorEnv gives a vector environment, for when
    gymnasium is absent: _Seeded's, metadata, closed and close()."""

    metadata = {}
    closed = False

    def close(self, **kwargs):
        if self.closed:
            return
        self.close_extras(**kwargs)
        self.closed = True

    def close_extras(self, **kwargs):
        pass


class _AutoresetMode(_enum.Enum):
    """gymnasium.vector.AutoresetMode, for when gymnasium 1.x is absent."""

    NEXT_STEP = "NextStep"
    SAME_STEP = "SameStep"
    DISABLED = "Disabled"


_gym_vector = getattr(_gym, "vector", None) if _gym is not None else None
AutoresetMode = getattr(_gym_vector, "AutoresetMode", None) or _AutoresetMode
_EnvBase = _gym.Env if _gym is not None else _Env
_VecBase = _gym_vector.VectorEnv if _gym_vector is not None and hasattr(_gym_vector, "AutoresetMode") \
    else _VectorEnv
_Box = _gym.spaces.Box if _gym is not None else Box


def _observation_space(size=None):
    # Every component is clipped to [-1, 1] (docs/env-contract.md), noise or not.
    return _Box(low=-1.0, high=1.0, shape=(OBS_DIM if size is None else size,), dtype=_np.float64)


def _action_space():
    # u in [-1, 1]^3; the environment clips what lies outside.
    return _Box(low=-1.0, high=1.0, shape=(ACTION_DIM,), dtype=_np.float64)


class DroneEnv(_EnvBase):
    """The drone environment of docs/env-contract.md with the Gymnasium API.

    DroneEnv(seed=0, obstacles=8, reward_mode="full", noise=0.0, wind=0.0,
             max_steps=400, obstacle_radius=0.6, obstacle_speed=0.0,
             domain_randomisation=False, tilted_rays=False)

    Observations are 16 float64 values in [-1, 1] (24 with tilted_rays=True:
    the readings of 8 more rays at +-45 degrees elevation appended, beyond the
    paper's sensors; docs/safety.md), actions u in [-1, 1]^3
    (clipped). info holds "termination" (None while the episode runs, else
    "success", "crash", "out_of_bounds", "depleted" or "truncated"), the four
    flags, "battery_used", "goal_distance", "battery_drain", "step" and
    "reward_terms" (step, progress, energy, terminal: they sum to the reward),
    and "cost", the step's safety cost (1.0 on a crash or out-of-bounds step,
    else 0.0; never part of the reward). reset(seed=s) seeds np_random as gymnasium.Env.reset does, and restarts the
    environment's own two streams from s. A bad argument raises ValueError
    naming it. Pickling keeps the whole state (the copy steps on bit for bit).
    """

    metadata = {"render_modes": []}

    def __init__(self, seed=0, obstacles=8, reward_mode="full", noise=0.0, wind=0.0, max_steps=400,
                 obstacle_radius=0.6, obstacle_speed=0.0, domain_randomisation=False, render_mode=None,
                 tilted_rays=False):
        if render_mode is not None:
            raise ValueError(f"DroneEnv: render_mode = {render_mode!r}: no render modes (allowed: None)")
        self._kwargs = dict(obstacles=obstacles, reward_mode=reward_mode, noise=noise, wind=wind,
                            max_steps=max_steps, obstacle_radius=obstacle_radius, obstacle_speed=obstacle_speed,
                            domain_randomisation=domain_randomisation)
        if tilted_rays is not False:  # only when given: the paper's sensors' kwargs stay as they were
            self._kwargs["tilted_rays"] = tilted_rays
        self._core_env = _core.DroneEnv(seed=seed, **self._kwargs)
        self._closed = False
        self.render_mode = None
        self.observation_space = _observation_space(24 if self._core_env.config.get("tilted_rays") else None)
        self.action_space = _action_space()

    @property
    def _env(self):
        env = self.__dict__.get("_core_env")
        if env is None:
            raise _not_initialised(self)
        if self.__dict__.get("_closed"):
            raise RuntimeError("DroneEnv: the environment is closed (close() was called); make a new one")
        return env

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
        """Starts an episode in a new arena; with a seed, np_random is seeded
        from it (as gymnasium.Env.reset does) and both of the environment's
        streams restart from it. options={"layout": Layout} starts it in that
        arena instead (with a seed: as a new DroneEnv(seed) would, see
        reset_to)."""
        env = self._env
        seed = _seed_argument(seed, "DroneEnv.reset")
        options = {} if options is None else options
        if not isinstance(options, dict):
            raise ValueError(f"DroneEnv.reset: options = {options!r}: must be a dict or None")
        unknown = sorted(map(repr, set(options) - {"layout"}))
        if unknown:
            raise ValueError(f"DroneEnv.reset: options key {unknown[0]}: unknown (allowed: 'layout')")
        if "layout" in options and not isinstance(options["layout"], Layout):
            raise ValueError(f"DroneEnv.reset: options['layout'] = {options['layout']!r}: must be an aerograd.Layout")
        super().reset(seed=seed)
        if "layout" in options:
            if seed is not None:
                env = self._core_env = _core.DroneEnv(seed=seed, **self._kwargs)
            return env.reset_to(options["layout"])
        return env.reset(seed)

    def reset_to(self, layout):
        """Starts an episode in the given arena (a Layout), drawing nothing from
        the layout stream, with nominal physics (docs/environment.md)."""
        env = self._env
        if not isinstance(layout, Layout):
            raise ValueError(f"DroneEnv.reset_to: layout = {layout!r}: must be an aerograd.Layout")
        return env.reset_to(layout)

    def step(self, action):
        """One 20 Hz step: (obs, reward, terminated, truncated, info)."""
        return self._env.step(action)

    def render(self):
        self._env  # not initialised: TypeError
        raise NotImplementedError("DroneEnv has no render modes (metadata['render_modes'] is empty)")

    def close(self):
        """After close(), reset and step raise RuntimeError; closing again is allowed."""
        if "_core_env" not in self.__dict__:
            raise _not_initialised(self)
        self._closed = True

    # The state, for plots and checks.
    position = property(lambda self: self._env.position, doc="position (m)")
    velocity = property(lambda self: self._env.velocity, doc="velocity (m/s)")
    battery = property(lambda self: self._env.battery, doc="battery (%)")
    steps = property(lambda self: self._env.steps, doc="steps in this episode")
    layout = property(lambda self: self._env.layout, doc="the current arena")
    initial_layout = property(lambda self: self._env.initial_layout, doc="the arena at the episode's start")
    episode_over = property(lambda self: self._env.episode_over)
    config = property(lambda self: self._env.config, doc="the keyword arguments (without seed)")


def _autoreset_mode(mode):
    """The AutoresetMode member that `mode` names (a member of gymnasium's or
    aerograd's enum, its value or its name), or ValueError."""
    value = mode.value if isinstance(mode, _enum.Enum) else mode
    for m in AutoresetMode:
        if isinstance(value, str) and value in (m.value, m.name, m.name.lower()):
            return m
    raise ValueError(f"VecEnv: autoreset_mode = {mode!r}: must be AutoresetMode.NEXT_STEP, SAME_STEP or DISABLED "
                     "(or 'NextStep', 'SameStep', 'Disabled')")


class VecEnv(_VecBase):
    """n copies of DroneEnv, copy i seeded seed + i, stepped together without
    the GIL, with Gymnasium 1.x's vector API.

    VecEnv(n, seed=0, **DroneEnv keyword arguments,
           autoreset_mode=AutoresetMode.NEXT_STEP, copy=True)

    step(actions) takes an (n, 3) array and returns (obs, rewards, terminated,
    truncated, info). autoreset_mode (also metadata["autoreset_mode"]):
    NEXT_STEP (Gymnasium 1.x's default): a copy whose episode ended is reset
    by the next step, which returns its first observation with reward 0 and
    no flags and does not use its action; SAME_STEP: it is reset at once, obs
    holds the new episode's first observation and info["final_obs"] /
    info["final_info"] the ended episode's last observation and info (rows
    where info["_final_obs"] is True; the keys are there only on steps where
    an episode ended); DISABLED: never reset by step (use
    reset(options={"reset_mask": mask})). info's arrays ("success", "crash",
    "out_of_bounds", "depleted", "battery_used", "goal_distance",
    "battery_drain", "step", "r_step", "r_progress", "r_energy", "r_terminal",
    "cost")
    each come with Gymnasium's "_key" mask. copy=True returns new arrays every
    step; copy=False returns the arrays allocated once, refilled in place by
    every step (no allocation).
    """

    def __init__(self, n, seed=0, obstacles=8, reward_mode="full", noise=0.0, wind=0.0, max_steps=400,
                 obstacle_radius=0.6, obstacle_speed=0.0, domain_randomisation=False,
                 autoreset_mode=AutoresetMode.NEXT_STEP, copy=True, tilted_rays=False):
        if tilted_rays is not False:
            raise ValueError(f"VecEnv: tilted_rays = {tilted_rays!r}: not supported (its batches hold the 16 "
                             "contract values; allowed: False); use DroneEnv(tilted_rays=True)")
        # The core checks every argument in order (n first) with its name.
        core_mode = autoreset_mode.value if isinstance(autoreset_mode, _enum.Enum) else autoreset_mode
        self._core_vec = _core.VecEnv(n=n, seed=seed, obstacles=obstacles, reward_mode=reward_mode, noise=noise,
                                      wind=wind, max_steps=max_steps, obstacle_radius=obstacle_radius,
                                      obstacle_speed=obstacle_speed, domain_randomisation=domain_randomisation,
                                      autoreset_mode=core_mode, copy=copy)
        mode = _autoreset_mode(autoreset_mode)
        self.num_envs = self._core_vec.num_envs
        self.metadata = {"render_modes": [], "autoreset_mode": mode}
        self.render_mode = None
        self.closed = False
        self.single_observation_space = _observation_space()
        self.single_action_space = _action_space()
        self.observation_space = _Box(low=-1.0, high=1.0, shape=(self.num_envs, OBS_DIM), dtype=_np.float64)
        self.action_space = _Box(low=-1.0, high=1.0, shape=(self.num_envs, ACTION_DIM), dtype=_np.float64)

    @property
    def _vec(self):
        vec = self.__dict__.get("_core_vec")
        if vec is None:
            raise _not_initialised(self)
        return vec

    def reset(self, *, seed=None, options=None):
        """Resets every copy (or those where options["reset_mask"] is True):
        seed None continues their streams, an int s restarts copy i from s + i,
        a list gives one seed (or None) per copy. Returns (obs, info)."""
        vec = self._vec
        result = vec.reset(seed, options)
        if isinstance(seed, int) and not isinstance(seed, bool):
            super().reset(seed=seed)  # the vector environment's own np_random, as VectorEnv.reset seeds it
        return result

    def step(self, actions):
        return self._vec.step(actions)

    def close_extras(self, **kwargs):
        self._vec.close()

    def close(self, **kwargs):
        """Releases the copies; step, reset and layout raise RuntimeError after
        it, closing again does nothing."""
        self._vec  # not initialised: TypeError
        super().close(**kwargs)

    def layout(self, i):
        """Copy i's current arena."""
        return self._vec.layout(i)

    @property
    def observations(self):
        """The observation array step and reset write into (copy=False's own)."""
        return self._vec.observations

    @property
    def copy(self):
        return self._vec.copy

    @property
    def autoreset_mode(self):
        return _autoreset_mode(self._vec.autoreset_mode)

    def __reduce_ex__(self, protocol):
        raise TypeError("cannot pickle VecEnv: its copies step in C++ into shared arrays; pickle the constructor's "
                        "arguments and make a new one")

    def __repr__(self):
        if "_core_vec" not in self.__dict__:
            return "VecEnv(<not initialised>)"
        return f"VecEnv(num_envs={self.num_envs}, autoreset_mode={self.metadata['autoreset_mode'].name})"


class Policy:
    """The deterministic policy of a complete training run (SAC, TD3, PPO or DQN).

    policy = Policy.load("runs/sac_tuned_s42")
    u = policy.act(obs)          # (16,) -> (3,), or (k, 16) -> (k, 3)
    i = policy.act_index(obs)    # DQN: the greedy action's index

    act is the agent's act_deterministic, one row at a time, so its numbers are
    those `aerograd eval` acts on.
    """

    def __init__(self, run_dir):
        self._core_policy = _core.Policy(run_dir)

    @classmethod
    def load(cls, run_dir):
        return cls(run_dir)

    @property
    def _policy(self):
        p = self.__dict__.get("_core_policy")
        if p is None:
            raise _not_initialised(self)
        return p

    def act(self, obs):
        return self._policy.act(obs)

    def act_index(self, obs):
        return self._policy.act_index(obs)

    def __call__(self, obs):
        return self._policy.act(obs)

    algo = property(lambda self: self._policy.algo)
    preset = property(lambda self: self._policy.preset)
    seed = property(lambda self: self._policy.seed)
    steps = property(lambda self: self._policy.steps)
    run_dir = property(lambda self: self._policy.run_dir)
    discrete = property(lambda self: self._policy.discrete)
    obs_scale = property(lambda self: self._policy.obs_scale)
    eval_seed = property(lambda self: self._policy.eval_seed)
    eval_config = property(lambda self: self._policy.eval_config)

    def __reduce_ex__(self, protocol):
        raise TypeError("cannot pickle Policy: it holds a run's networks; pickle its run_dir and load it again "
                        "with Policy.load")

    def __repr__(self):
        if "_core_policy" not in self.__dict__:
            return "Policy(<not initialised>)"
        return f"Policy({self.algo}, preset {self.preset}, seed {self.seed}, {self.steps} steps, {self.run_dir!r})"


def load_scenario(path):
    """Reads a scenario JSON file (docs/environment.md): its layout, the
    environment's keyword arguments (config) and the step seed."""
    if not isinstance(path, (str, _os.PathLike)):
        raise ValueError(f"load_scenario: path = {path!r}: must be a path (str or os.PathLike)")
    path = _os.fspath(path)
    if not _os.path.isfile(path):
        raise FileNotFoundError(f"load_scenario: {path}: no such file")
    return _core.load_scenario(path)


if _gym is not None:
    if ENV_ID not in _gym.registry:
        _gym.register(id=ENV_ID, entry_point="aerograd:DroneEnv")
