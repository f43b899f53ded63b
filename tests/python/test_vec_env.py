"""VecEnv: n copies seeded seed + i, stepped without the GIL into arrays
allocated once, with auto-reset."""
import os
import subprocess
import threading
import time
import tracemalloc

import numpy as np
import pytest

import aerograd
from conftest import PYTHON, SOURCE_DIR


def test_copies_match_drone_envs_seeded_seed_plus_i_through_auto_resets():
    n = 3
    vec = aerograd.VecEnv(n, seed=100, noise=0.05, max_steps=25)
    solo = [aerograd.DroneEnv(seed=100 + i, noise=0.05, max_steps=25) for i in range(n)]
    obs = [env.reset()[0] for env in solo]
    assert np.array_equal(vec.observations, np.stack(obs))
    rng = np.random.default_rng(4)
    ended = 0
    for t in range(80):
        u = rng.uniform(-1, 1, size=(n, 3))
        v_obs, v_rew, v_term, v_trunc, v_info = vec.step(u)
        for i, env in enumerate(solo):
            o, r, term, trunc, info = env.step(u[i])
            assert v_rew[i] == r and v_term[i] == term and v_trunc[i] == trunc
            assert v_info["step"][i] == info["step"] and v_info["battery_used"][i] == info["battery_used"]
            assert v_info["r_progress"][i] == info["reward_terms"]["progress"]
            assert v_info["crash"][i] == info["crash"] and v_info["success"][i] == info["success"]
            assert v_info["_final_observation"][i] == (term or trunc)
            if term or trunc:
                assert np.array_equal(v_info["final_observation"][i], o)
                o, _ = env.reset()
                ended += 1
            else:
                assert not v_info["final_observation"][i].any()
            assert np.array_equal(v_obs[i], o)
    assert ended >= n * 3  # the auto-reset path ran


def test_step_returns_the_same_preallocated_arrays_every_time():
    vec = aerograd.VecEnv(8, seed=1)
    actions = np.zeros((8, 3))
    first = vec.step(actions)
    pointers = [a.__array_interface__["data"][0] for a in first[:4]]
    for _ in range(20):
        again = vec.step(actions)
        assert again is first
        assert all(x is y for x, y in zip(again[:4], first[:4]))
        assert again[4] is first[4] and again[4]["final_observation"] is first[4]["final_observation"]
    assert [a.__array_interface__["data"][0] for a in first[:4]] == pointers
    obs, rewards, terminated, truncated, _ = first
    assert obs.shape == (8, 16) and obs.dtype == np.float64
    assert rewards.shape == (8,) and terminated.dtype == np.bool_ and truncated.shape == (8,)
    assert vec.observation_space.shape == (8, 16) and vec.single_action_space.shape == (3,)


def test_a_step_allocates_no_arrays():
    n = 256
    vec = aerograd.VecEnv(n, seed=2, max_steps=20)  # auto-resets inside the measured steps
    actions = np.random.default_rng(1).uniform(-1, 1, size=(n, 3))
    vec.step(actions)
    tracemalloc.start()
    try:
        base, _ = tracemalloc.get_traced_memory()
        tracemalloc.reset_peak()
        for _ in range(100):
            vec.step(actions)
        current, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    # One (n, 16) float64 array would be 32 KB; what is left is the call's own few objects.
    assert peak - base < 2048, f"{peak - base} bytes traced during 100 steps"
    assert current - base < 1024


def test_the_gil_is_released_inside_a_batched_step():
    """With the GIL released, another Python thread runs while step() is
    inside C++. The main thread never gives the GIL up on its own here
    (switch interval 100 s), so with the GIL held the other thread could only
    run after step() returned."""
    vec = aerograd.VecEnv(4096, seed=3)
    actions = np.zeros((4096, 3))
    vec.step(actions)
    old = os.sys.getswitchinterval()
    os.sys.setswitchinterval(100.0)
    inside = 0
    try:
        for _ in range(20):
            go = threading.Event()
            seen = []
            thread = threading.Thread(target=lambda: (go.wait(), seen.append(time.perf_counter())))
            thread.start()
            time.sleep(0.01)  # the thread now waits on the event
            go.set()          # ... and then for the GIL
            t0 = time.perf_counter()
            vec.step(actions)
            t1 = time.perf_counter()
            thread.join()
            inside += t0 <= seen[0] <= t1
            if inside:
                break
    finally:
        os.sys.setswitchinterval(old)
    assert inside, "the other thread never ran during step(): the GIL is held"


def test_reset_with_a_seed_restarts_copy_i_from_seed_plus_i():
    vec = aerograd.VecEnv(3, seed=1)
    vec.step(np.ones((3, 3)))
    obs, info = vec.reset(seed=50)
    assert info == {}
    assert obs is vec.observations  # the preallocated array, filled in place
    for i in range(3):
        solo = aerograd.DroneEnv(seed=50 + i)
        assert np.array_equal(obs[i], solo.reset()[0])
        assert np.array_equal(vec.layout(i).start, solo.layout.start)


def test_the_benchmark_runs(tmp_path):
    bench = os.path.join(SOURCE_DIR, "bench", "python", "bench_vec_env.py")
    r = subprocess.run([PYTHON, bench, "--seconds", "0.05", "--sizes", "1,4"], capture_output=True, text=True,
                       env=os.environ, stdin=subprocess.DEVNULL)
    assert r.returncode == 0, r.stderr
    lines = [line for line in r.stdout.splitlines() if line.startswith("VecEnv.step")]
    assert len(lines) == 2 and "n=   4" in lines[1] and "M steps/s" in lines[1]
    assert "load average" in r.stdout
