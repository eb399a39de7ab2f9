"""Peer benchmark: time crazyflow (utiasDSL/crazyflow, PyPI ``crazyflow==0.4.0``) in-process.

crazyflow is not a dependency of quadawc. Install it with a CPU JAX into the environment
that runs this file (``pip install ".[peers]"``, see ``benchmarks/README.md``).

What is timed
-------------
``crazyflow.sim.Sim(n_worlds=N, n_drones=1, ...)`` on the CPU, at its default 500 Hz and in
its default float32 (``jax_enable_x64`` off, as crazyflow ships). ``Sim.step(n)`` is one
``jax.jit``-compiled function that runs ``jax.lax.scan`` over ``n`` steps of its step
pipeline (control stages gated by their own rates, command clip, integration, floor clip,
step counter); nothing leaves the device between steps and MuJoCo/MJX is not touched
(crazyflow syncs MJX only for contacts or rendering). One call of ``Sim.step(STEPS)``
(1 s of flight) compiles, then ``repeats`` calls are timed, each ended with
``jax.block_until_ready``; vehicle-steps = N x STEPS.

Modes (``MODES``):

* ``fastest``: ``Dynamics.so_rpy`` (a fitted second-order roll/pitch/yaw response and
  collective thrust; no motors, no drag) with ``Control.attitude`` (the command, held at a
  constant climb, is committed at 500 Hz; no controller runs) and ``Integrator.euler``.
* ``so_rpy, state``: the same model with ``Control.state``: its Mellinger position
  controller (state -> attitude) at 100 Hz, flying to a set point 0.5 m away.
* ``faithful``: ``Dynamics.first_principles`` (Newton-Euler rigid body, quadratic RPM ->
  thrust and torque curves, first-order-with-quadratic-term rotor speed dynamics, linear
  body drag, propeller gyroscopic terms) with ``Control.state`` (Mellinger state -> attitude
  at 100 Hz, attitude -> force/torque -> rotor speeds at 500 Hz, the firmware's PWM clip)
  and ``Integrator.rk4`` (four evaluations of the dynamics a step).

No sensing (crazyflow's step has no ray casting), no wind, no metrics.
"""

from __future__ import annotations

import time

RATE_HZ = 500  # crazyflow's default Sim(freq=500)
STEPS = 500  # one simulated second per timed call

MODES = {
    "fastest": ("so_rpy", "attitude", "euler"),
    "so_rpy, state": ("so_rpy", "state", "euler"),
    "faithful": ("first_principles", "state", "rk4"),
}

DESCRIPTION = {
    "fastest": "so_rpy (fitted 2nd-order attitude response + thrust, no motors/drag), attitude command "
               "held, no controller, explicit Euler, 500 Hz, float32",
    "so_rpy, state": "so_rpy model with the Mellinger position controller at 100 Hz, Euler, 500 Hz, float32",
    "faithful": "first_principles (rigid body, RPM->thrust/torque curves, rotor-speed dynamics, body drag, "
                "gyroscopic terms) with Mellinger state->attitude (100 Hz), attitude->force/torque->RPM "
                "(500 Hz), RK4, 500 Hz, float32",
}


def crazyflow_version() -> str:
    from importlib.metadata import version

    return f"crazyflow {version('crazyflow')}, jax {version('jax')}, jaxlib {version('jaxlib')}"


def _sim(n: int, mode: str):
    import jax.numpy as jnp
    import numpy as np
    from crazyflow.control import Control
    from crazyflow.dynamics import Dynamics
    from crazyflow.sim import Sim
    from crazyflow.sim.integration import Integrator

    dynamics, control, integrator = MODES[mode]
    sim = Sim(n_worlds=n, n_drones=1, dynamics=Dynamics(dynamics), control=Control(control),
              integrator=Integrator(integrator), freq=RATE_HZ)
    dtype = sim.data.states.pos.dtype
    if control == "state":
        # [x, y, z, vx, vy, vz, ax, ay, az, qx, qy, qz, qw, wx, wy, wz]: hover 0.5 m over, 1 m up
        cmd = np.zeros((n, 1, 16))
        cmd[..., 0], cmd[..., 2], cmd[..., 12] = 0.5, 1.0, 1.0
        sim.state_control(jnp.asarray(cmd, dtype=dtype))
    else:
        # [roll, pitch, yaw, collective thrust]: a slow climb (so_rpy scales the thrust by ~0.95)
        mass = float(np.asarray(sim.data.params.mass).ravel()[0])
        cmd = np.zeros((n, 1, 4))
        cmd[..., 3] = 1.15 * mass * 9.81
        sim.attitude_control(jnp.asarray(cmd, dtype=dtype))
    return sim


def time_crazyflow(n: int, mode: str, repeats: int = 2, steps: int = STEPS) -> dict:
    """Best-of-``repeats`` vehicle-steps/s of ``Sim.step(steps)`` for ``n`` worlds, after JIT."""
    import jax
    import numpy as np

    sim = _sim(int(n), mode)
    t0 = time.perf_counter()
    sim.step(steps)  # trace, compile and run once
    jax.block_until_ready(sim.data)
    compile_s = time.perf_counter() - t0
    best = float("inf")
    for _ in range(max(1, int(repeats))):
        t0 = time.perf_counter()
        sim.step(steps)
        jax.block_until_ready(sim.data)
        best = min(best, time.perf_counter() - t0)
    pos = np.asarray(sim.data.states.pos[0, 0])
    return {
        "n": int(n), "mode": mode, "steps": steps, "wall_s": best, "compile_and_first_s": compile_s,
        "vehicle_steps": int(n) * steps, "vehicle_steps_per_s": int(n) * steps / best,
        "rate_hz": RATE_HZ, "dtype": str(sim.data.states.pos.dtype),
        "final_pos_world0": [round(float(v), 3) for v in pos],
    }


if __name__ == "__main__":
    print(crazyflow_version())
    for mode in MODES:
        for n in (1, 1000):
            r = time_crazyflow(n, mode)
            print(f"{mode:14s} N={n:5d}: {r['vehicle_steps_per_s']:.3g} vehicle-steps/s "
                  f"(compile+first {r['compile_and_first_s']:.1f} s, {r['dtype']}, pos {r['final_pos_world0']})")
