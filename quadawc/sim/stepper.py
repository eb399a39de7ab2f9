"""The step-wise API: a flight advanced a number of control steps at a time.

:class:`Flight` holds one flight's kernel arguments, its :class:`~quadawc.sim.kernel.Workspace`
and what the loop carries from one step to the next (:func:`quadawc.sim.kernel.fly_steps`):
each :meth:`Flight.advance` runs the same compiled loop as :func:`quadawc.simulate` from
where the last call stopped. A flight advanced in pieces therefore equals the same flight
flown at once, bit for bit, whatever the pieces. Between two calls the destination, the
gains and the wind may be changed; each change acts from the next control step on.

>>> from quadawc.scenario.paper import paper
>>> flight = Flight(paper(3, duration_s=1.0))
>>> flight.advance(100)
False
>>> flight.step
100
"""

from __future__ import annotations

import dataclasses
from typing import Sequence

import numpy as np

from quadawc.control.gains import Gains
from quadawc.model.wind import encode_wind
from quadawc.scenario.scenario import Scenario
from quadawc.sim.kernel import (CARRY_FLOATS, CARRY_INTEGERS, C_ROWS, C_STEP, C_TERMINATION, F_DISTANCE, F_PATH, F_TIME,
                                finish_metrics, fly_schedule, new_workspace, start_metrics)
from quadawc.sim.layout import M_RESIDUAL, M_ROWS, N_METRICS, RUNNING, Termination
from quadawc.sim.pack import (check_log_budget, control_params, flies_quad_x, log_rows, log_width, pack, resolve_log,
                              vehicle_schedule)
from quadawc.sim.result import Result
from quadawc.sim.runner import warn_unsolved_loop
from quadawc.validate import integer, vector

__all__ = ["Flight"]


class Flight:
    """One flight of ``scenario``, advanced by :meth:`advance` a number of control steps at a time.

    Parameters
    ----------
    scenario : Scenario
    log : {None, "full", "summary"} or int, optional
        What to keep of the time series, as for :func:`quadawc.simulate`.

    Attributes
    ----------
    scenario : Scenario
        The scenario as it stands now: :meth:`set_destination`, :meth:`set_gains` and
        :meth:`set_wind` replace its fields.
    """

    def __init__(self, scenario: Scenario, *, log=None):
        if not isinstance(scenario, Scenario):
            raise TypeError(f"scenario: expected a Scenario, got {type(scenario).__name__}")
        log_every, logging = resolve_log(scenario, log)
        check_log_budget(scenario, log)
        self.scenario = scenario
        (initial, self._destination, self._vehicle, self._gains, self._guidance, self._directions, self._world,
         self._wind_table, self._wind_series, self._settings, self._strategy) = pack(scenario, log_every)
        self._schedule = vehicle_schedule(scenario)  # the vehicle through the flight (motor failures)
        self._warned = False
        self._log = np.full((log_rows(self._settings, logging), log_width(scenario)), np.nan)
        self._metrics = np.empty(N_METRICS)
        self._workspace = new_workspace(initial, self._directions.shape[1], self._settings.substeps,
                                        self._settings.seed, self._vehicle)
        self._integers = np.zeros(CARRY_INTEGERS, dtype=np.int64)
        self._integers[C_TERMINATION] = RUNNING
        self._floats = np.zeros(CARRY_FLOATS)
        start_metrics(self._metrics)

    # ------------------------------------------------------------------ stepping

    def advance(self, steps: int = 1) -> bool:
        """Fly ``steps`` more control steps, or until the flight ends; True once it has ended."""
        steps = integer("steps", steps, minimum=0)
        if self.done or steps == 0:
            return self.done
        from quadawc.sim import warmup  # as simulate does: the first flight of a family compiles it

        # The warm-up helper compiles the quad-X's kernel; other layouts compile their own here.
        first = flies_quad_x(self.scenario) and warmup.before_first_run(self._strategy)
        fly_schedule(self._workspace, self._integers, self._floats, self.step + steps, self._schedule,
                     self._destination, self._gains, self._guidance, self._directions, self._world, self._wind_table,
                     self._wind_series, self._settings, self._strategy, self._log, self._metrics)
        if first:
            warmup.after_first_run(self._strategy)
        return self.done

    @property
    def step(self) -> int:
        """Control steps flown."""
        return int(self._integers[C_STEP])

    @property
    def time_s(self) -> float:
        """Simulated time (s): the step count times the control step, or the time the flight ended at."""
        return float(self._floats[F_TIME]) if self.done else self.step * self._settings.control_step

    @property
    def done(self) -> bool:
        """Whether the flight has ended (arrived, collided, tipped over, diverged or timed out)."""
        return int(self._integers[C_TERMINATION]) != RUNNING

    @property
    def termination(self) -> Termination | None:
        """How the flight ended, or None while it flies."""
        return Termination(int(self._integers[C_TERMINATION])) if self.done else None

    @property
    def state(self) -> np.ndarray:
        """A copy of the 12 states (:mod:`quadawc.model.dynamics`: position and velocity in I, Z-Y-X Euler angles,
        body rates; SI units) at the current step."""
        return self._workspace.state.copy()

    @property
    def propeller_speeds_rad_s(self) -> np.ndarray:
        """The 4 propeller speeds of the last step flown (rad/s); before the first step, the hover
        speeds every flight starts with."""
        if self.step == 0:
            return self._workspace.motor_speeds.copy()
        return np.sqrt(self._workspace.squared[2])

    @property
    def path_length_m(self) -> float:
        """Length of the path flown so far (m)."""
        return float(self._floats[F_PATH])

    # ------------------------------------------------------------------ changes between calls

    def set_destination(self, destination_m: Sequence[float]) -> None:
        """Fly to ``destination_m`` (3 numbers, m, in I) from the next step on."""
        point = vector("destination_m", destination_m, 3)
        self._destination[:] = point
        self.scenario = dataclasses.replace(self.scenario, destination_m=point)

    def set_gains(self, gains: Gains) -> None:
        """Control with ``gains`` (the controller's and the AWC's) from the next step on."""
        if not isinstance(gains, Gains):
            raise TypeError(f"gains: expected a Gains, got {type(gains).__name__}")
        self.scenario = dataclasses.replace(self.scenario, gains=gains)
        self._gains = control_params(self.scenario)

    def set_wind(self, wind: Sequence) -> None:
        """Blow ``wind`` (wind models, :mod:`quadawc.model.wind`) from the next step on, in the flight's own time."""
        self.scenario = dataclasses.replace(self.scenario, wind=tuple(wind))  # the scenario checks the models
        self._wind_table, self._wind_series = encode_wind(self.scenario.wind, self.scenario.simulation.duration_s)

    # ------------------------------------------------------------------ results

    def metrics(self) -> dict:
        """The summary metrics so far (:data:`quadawc.METRICS`), in their units."""
        return self.result().metrics

    def result(self) -> Result:
        """The flight so far as a :class:`~quadawc.sim.result.Result` (``termination`` None while it
        flies); once :attr:`done`, what :func:`quadawc.simulate` gives for the scenario flown."""
        metrics = self._metrics.copy()  # the kernel's running extremes, put in their units on a copy
        # Once done, the distance the kernel measured at the last step; while flying, the distance now.
        distance = float(self._floats[F_DISTANCE]) if self.done else float(
            np.linalg.norm(self._workspace.state[0:3] - self._destination))
        finish_metrics(metrics, self._integers[C_TERMINATION], self.time_s, float(self._floats[F_PATH]), distance,
                       self._integers[C_ROWS], self._settings.control_step)
        data = self._log[:int(metrics[M_ROWS])].copy()
        if self.done and not self._warned:  # as simulate warns, once
            self._warned = True
            warn_unsolved_loop(self.scenario, metrics[M_RESIDUAL], stacklevel=3)
        return Result.from_kernel(self.scenario, metrics, data, running=not self.done)
