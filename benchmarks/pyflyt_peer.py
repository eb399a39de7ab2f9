"""Peer benchmark: time PyFlyt (jjshoots/PyFlyt, PyPI ``PyFlyt``) in-process.

PyFlyt is not a dependency of quadawc. ``pip install ".[peers]"`` brings PyFlyt 0.21.0;
PyFlyt 0.29.0, the newest, pins ``numpy<2`` while JAX (for crazyflow) needs ``numpy>=2``,
so it is added with ``pip install --no-deps PyFlyt==0.29.0`` (it runs on NumPy 2.4); see
``benchmarks/README.md``.

What is timed
-------------
``PyFlyt.core.Aviary`` (PyBullet in ``DIRECT`` mode, no rendering, no cameras) with N
``quadx`` drones (its Crazyflie 2.x model, ``cf2x``) spawned 1 m apart on a grid at 1 m
height, in flight mode 7 (position set points ``[x, y, yaw, z]``: cascaded PIDs,
position -> velocity -> attitude -> body rate -> motor commands), each sent 0.5 m over and
0.5 m up. Physics at PyFlyt's default 240 Hz (PyBullet's rigid-body solver, float64, with
contact detection against the floor and between bodies), control at 120 Hz. Each physics
step applies, per drone in Python: the motors' first-order lag (tau = 0.01 s) and noise,
thrust and torque ~ RPM^2 as forces on the four propeller links, body drag on the
airframe; then one ``stepSimulation`` for all drones, then reads back every drone's state.
PyFlyt has no batch kernel: N drones are N bodies in one PyBullet world, stepped in turn.

``Aviary.step()`` advances one control period (2 physics steps); vehicle-steps counted
here are physics steps, N x 2 per ``Aviary.step()``.
"""

from __future__ import annotations

import math
import time

PHYSICS_HZ = 240
CONTROL_HZ = 120

DESCRIPTION = ("PyBullet rigid body at 240 Hz (float64, contacts), first-order motor lag + noise, "
               "RPM^2 thrust/torque, body drag, cascaded PID position mode at 120 Hz, Python per drone")


def pyflyt_version() -> str:
    from importlib.metadata import version

    return f"PyFlyt {version('PyFlyt')}, pybullet {version('pybullet')}"


def _aviary(n: int):
    import contextlib
    import io

    import numpy as np
    from PyFlyt.core import Aviary

    side = math.ceil(math.sqrt(n))
    pos = np.array([[float(i % side), float(i // side), 1.0] for i in range(n)])
    with contextlib.redirect_stdout(io.StringIO()):  # Aviary prints terminal escapes
        env = Aviary(start_pos=pos, start_orn=np.zeros((n, 3)), drone_type="quadx", render=False, seed=0)
    env.set_mode(7)
    env.set_all_setpoints(np.column_stack([pos[:, 0] + 0.5, pos[:, 1], np.zeros(n), pos[:, 2] + 0.5]))
    return env


def time_pyflyt(n: int, sim_seconds: float = 0.5, repeats: int = 2) -> dict:
    """Best-of-``repeats`` physics vehicle-steps/s of ``Aviary.step()`` over ``sim_seconds``."""
    n = int(n)
    t0 = time.perf_counter()
    env = _aviary(n)
    build_s = time.perf_counter() - t0
    try:
        for _ in range(5):  # warm-up: PyFlyt's numba helpers compile on first use
            env.step()
        control_steps = max(1, round(sim_seconds * CONTROL_HZ))
        best = float("inf")
        for _ in range(max(1, int(repeats))):
            start_physics = env.physics_steps
            t0 = time.perf_counter()
            for _ in range(control_steps):
                env.step()
            best = min(best, time.perf_counter() - t0)
            physics_steps = env.physics_steps - start_physics
        state = env.state(0)
    finally:
        env.disconnect()
    return {
        "n": n, "wall_s": best, "build_s": build_s, "physics_steps": physics_steps,
        "vehicle_steps": n * physics_steps, "vehicle_steps_per_s": n * physics_steps / best,
        "rate_hz": PHYSICS_HZ, "final_pos_drone0": [round(float(v), 3) for v in state[3]],
    }


if __name__ == "__main__":
    print(pyflyt_version())
    for n in (1, 100):
        r = time_pyflyt(n)
        print(f"N={n:5d}: {r['vehicle_steps_per_s']:.3g} vehicle-steps/s (build {r['build_s']:.2f} s, "
              f"pos {r['final_pos_drone0']})")
