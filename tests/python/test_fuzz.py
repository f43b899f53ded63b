"""Every method of the module called with bad arguments drawn at random (wrong
types, shapes, dtypes, NaN and infinities, huge and negative sizes, objects
made without __init__, objects used after close): each call either succeeds
or raises ValueError, TypeError or RuntimeError (FileNotFoundError for a path),
never another exception and never a crash. A refused call changes nothing.
The calls run in a child interpreter so that a crash fails the test with the
case that caused it, instead of taking pytest down."""
import os
import subprocess
import textwrap

from conftest import PYTHON

CASES = 2500  # calls per child; about a second

FUZZER = r'''
import math, sys, traceback
import numpy as np
import aerograd

rng = np.random.default_rng(int(sys.argv[1]))
cases = int(sys.argv[2])
run_dir = sys.argv[3]

class Strange:
    pass

def bad_values():
    big = 10**30
    return [
        None, True, False, 0, -1, 1, 2, 3, 16, 27, 2**31, 2**63, 2**64, -2**63, big, -big, 0.5, -0.0, math.nan,
        math.inf, -math.inf, 1e308, 1 + 2j, "", "x", "full", "NextStep", b"\x00", [], [[]], [0, 0], [0, 0, 0],
        [0, 0, 0, 0], [[0, 0, 0]], [[0, 0, 0]] * 2, [math.nan, 0, 0], [True, False, True], [1, "a", 2], {}, {"a": 1},
        {"reset_mask": None}, {"layout": 3}, (), (1, 2, 3), set(), Strange(), object, np.float64(math.nan),
        np.int64(-5), np.uint64(2**64 - 1), np.bool_(True), np.zeros(0), np.zeros(3), np.zeros(16), np.zeros((1, 3)),
        np.zeros((2, 3)), np.zeros((4, 3)), np.zeros((3, 16)), np.zeros((2, 2, 3)), np.full(3, np.inf),
        np.full((2, 3), np.nan), np.zeros(3, dtype=bool), np.zeros(3, dtype=complex), np.zeros(3, dtype=object),
        np.array(["a", "b", "c"]), np.zeros(3, dtype=np.float16), np.zeros((2, 3), dtype=np.int8), np.zeros((3, 3))[:, ::2],
        np.zeros(()), np.zeros((100000, 3)), np.zeros((2, 3)).T, aerograd.Layout.__new__(aerograd.Layout),
        aerograd.Layout(obstacles=[], start=[-3, 0, 0], goal=[3, 0, 0]), [1] * 10**5,
    ]

VALUES = bad_values()

def pick():
    return VALUES[rng.integers(len(VALUES))]

def fresh():
    policy = aerograd.Policy.load(run_dir)
    env = aerograd.DroneEnv(seed=1)
    env.reset()
    vec = aerograd.VecEnv(2, seed=1, max_steps=5)
    same = aerograd.VecEnv(2, seed=1, max_steps=5, autoreset_mode="SameStep", copy=False)
    off = aerograd.VecEnv(2, seed=1, max_steps=5, autoreset_mode="Disabled")
    closed = aerograd.VecEnv(2, seed=1)
    closed.close()
    closed_env = aerograd.DroneEnv(seed=2)
    closed_env.close()
    core = aerograd._core
    objects = [env, vec, same, off, closed, closed_env, policy, aerograd.DroneEnv.__new__(aerograd.DroneEnv),
               aerograd.VecEnv.__new__(aerograd.VecEnv), aerograd.Policy.__new__(aerograd.Policy),
               core.DroneEnv.__new__(core.DroneEnv), core.VecEnv.__new__(core.VecEnv),
               core.Policy.__new__(core.Policy), core.Layout.__new__(core.Layout)]
    return objects

CALLS = {
    "step": 1, "reset": 2, "reset_to": 1, "layout": 1, "act": 1, "act_index": 1, "close": 0,
}
CONSTRUCTORS = [
    lambda a, b: aerograd.DroneEnv(**{str(rng.choice(["seed", "obstacles", "reward_mode", "noise", "wind",
        "max_steps", "obstacle_radius", "obstacle_speed", "domain_randomisation", "render_mode",
        "tilted_rays"])): a}),
    lambda a, b: aerograd.VecEnv(a if not isinstance(a, int) or a < 5000 else 2, **{str(rng.choice(["seed",
        "obstacles", "noise", "max_steps", "autoreset_mode", "copy"])): b}),
    lambda a, b: aerograd.Layout(obstacles=a, start=b, goal=[3, 0, 0]),
    lambda a, b: aerograd.discrete_action(a),
    lambda a, b: aerograd.load_scenario(a),
    lambda a, b: aerograd.Policy.load(a),
    lambda a, b: aerograd.DroneEnv.from_scenario(a),
]
ALLOWED = (ValueError, TypeError, RuntimeError, FileNotFoundError, NotImplementedError)

objects = fresh()
for case in range(cases):
    if case % 500 == 499:
        objects = fresh()
    a, b = pick(), pick()
    if rng.random() < 0.2:
        k = int(rng.integers(len(CONSTRUCTORS)))
        what = f"constructor {k}({a!r:.60}, {b!r:.60})"
        call = lambda: CONSTRUCTORS[k](a, b)
        target = None
    else:
        target = objects[int(rng.integers(len(objects)))]
        name = str(rng.choice(sorted(CALLS)))
        if not hasattr(type(target), name):
            continue
        args = [a, b][:CALLS[name]]
        kwargs = {}
        if name == "reset" and rng.random() < 0.5:
            kwargs = {"seed": a, "options": b}
            args = []
        what = f"{type(target).__module__}.{type(target).__name__}.{name}(*{args!r:.80}, **{kwargs!r:.80})"
        call = lambda: getattr(target, name)(*args, **kwargs)
    before = None
    if isinstance(target, aerograd.VecEnv) and "_core_vec" in target.__dict__ and not target.closed:
        before = target.observations.copy()
    try:
        call()
    except ALLOWED as e:
        if before is not None and isinstance(e, ValueError) and not np.array_equal(before, target.observations):
            print(f"case {case}: {what}: refused but changed the observations", flush=True)
            sys.exit(1)
        if not str(e):
            print(f"case {case}: {what}: {type(e).__name__} without a message", flush=True)
            sys.exit(1)
    except Exception as e:
        print(f"case {case}: {what}: raised {type(e).__name__}: {e}", flush=True)
        traceback.print_exc()
        sys.exit(1)
print("ok", cases)
'''


def test_random_bad_arguments_never_crash_and_raise_only_clear_errors(tmp_path, runs):
    script = tmp_path / "fuzz.py"
    script.write_text(FUZZER)
    for seed in (1, 2):
        r = subprocess.run([PYTHON, str(script), str(seed), str(CASES), runs["dqn"]], capture_output=True, text=True,
                           env=os.environ, stdin=subprocess.DEVNULL, timeout=300)
        assert r.returncode == 0, f"seed {seed}: exit {r.returncode} (negative: killed by a signal)\n" \
                                  f"{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
        assert f"ok {CASES}" in r.stdout
