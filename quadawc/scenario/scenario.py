"""Scenarios: everything that defines one flight, as frozen dataclasses (SI units).

A :class:`Scenario` holds the vehicle, the gains, the guidance, the sensor, the world,
the wind, the mission and the simulation settings. Variants are made with
:func:`dataclasses.replace`. The paper's scenario is :func:`quadawc.scenario.paper.paper`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Union

import numpy as np

from quadawc.control.awc import DEADZONES as _DEADZONES, LOOPS as _LOOPS, vehicle_box
from quadawc.control.gains import Gains
from quadawc.model.sensor import Sensor
from quadawc.validate import LIMITS, boolean, choice, integer, non_negative, number, positive, shown, vector, within
from quadawc.strategies import STRATEGIES as _STRATEGIES
from quadawc.model.vehicle import Vehicle
from quadawc.model.wind import ConstantWind, DrydenTurbulence, OneMinusCosineGust, RectangularGust
from quadawc.model.world import Box, Cylinder, Obstacle, Sphere, encode_world, signed_distance

#: The compiled function's plain-Python body: validating a scenario compiles nothing.
_signed_distance = getattr(signed_distance, "py_func", signed_distance)

__all__ = ["Gains", "Guidance", "Simulation", "Scenario", "MotorFailure", "STRATEGIES", "AWC_DEADZONES", "AWC_LOOPS", "WindModel",
           "PaperCase", "PAPER_CASES", "paper_case", "CONTROLLERS", "ControllerOptions"]

#: Saturation-handling strategies available to a run (with ``saturation=True``).
STRATEGIES = tuple(_STRATEGIES)
#: The AWC's deadzone models and loop treatments (``Scenario.awc_deadzone``, ``Scenario.awc_loop``).
AWC_DEADZONES = tuple(_DEADZONES)
AWC_LOOPS = tuple(_LOOPS)
#: The nominal controllers (``Scenario.controller``): the paper's laws (11)-(12) and (49), or
#: PX4's multicopter cascade (:mod:`quadawc.control.px4`, ``docs/px4_cascade.md``).
CONTROLLERS = ("paper", "px4")


@dataclass(frozen=True)
class PaperCase:
    """One of the paper's three cases (Section 4): what saturates, and what handles it."""

    number: int
    name: str
    saturation: bool  # whether the propellers saturate
    strategy: str  # the saturation handling (Case 1: the scenario's default, which nothing exercises)


#: The one table of the paper's cases, read by :func:`quadawc.scenario.paper.paper`, scenario
#: files' ``case`` key, sweep specs and :attr:`Scenario.case`.
PAPER_CASES = {
    1: PaperCase(1, "no saturation", False, "paper-static"),
    2: PaperCase(2, "saturation, no AWC", True, "clip"),
    3: PaperCase(3, "saturation with AWC", True, "paper-static"),
}


def paper_case(case) -> PaperCase:
    """The :class:`PaperCase` numbered ``case``; a ValueError names what was given otherwise."""
    if isinstance(case, bool) or not isinstance(case, (int, np.integer)) or case not in PAPER_CASES:
        raise ValueError(f"case: expected 1, 2 or 3, got {shown(case)}")
    return PAPER_CASES[case]

WindModel = Union[ConstantWind, RectangularGust, OneMinusCosineGust, DrydenTurbulence]
#: The wind models a scenario may hold (:mod:`quadawc.model.wind`).
WIND_MODELS = (ConstantWind, RectangularGust, OneMinusCosineGust, DrydenTurbulence)


@dataclass(frozen=True)
class Guidance:
    """Guidance parameters, eqs. (53)-(58); defaults are the paper's (Section 4).

    Parameters
    ----------
    inner_semi_axes_m, outer_semi_axes_m : 3 floats
        (a, b, c) of the ellipsoids E_i and E_o along b1, b2, b3 (m).
    desired_speed_m_s : float
        s_d (m/s).
    stopping_distance_m : float
        d_s (m).
    max_potential_m_s : float
        U_max (m/s).
    filter_poles : 4 floats
        Poles of the low-pass filter (57) (1/s), all -10 in the paper.
    rate_hz : float
        Rate at which the velocity command X_c is recomputed (Hz).
    """

    inner_semi_axes_m: tuple[float, float, float] = (0.85, 0.7, 0.35)
    outer_semi_axes_m: tuple[float, float, float] = (1.65, 1.15, 0.85)
    desired_speed_m_s: float = 2.9
    stopping_distance_m: float = 2.9
    max_potential_m_s: float = 5.8
    filter_poles: tuple[float, float, float, float] = (-10.0, -10.0, -10.0, -10.0)
    rate_hz: float = 100.0

    def __post_init__(self) -> None:
        inner = vector("inner_semi_axes_m", self.inner_semi_axes_m, 3)
        outer = vector("outer_semi_axes_m", self.outer_semi_axes_m, 3)
        for name, axes in (("inner_semi_axes_m", inner), ("outer_semi_axes_m", outer)):
            for v in axes:
                positive(name, v)
        if not all(o > i for o, i in zip(outer, inner)):
            raise ValueError(f"outer_semi_axes_m: each must exceed the inner one, got {list(outer)} vs {list(inner)}")
        object.__setattr__(self, "inner_semi_axes_m", inner)
        object.__setattr__(self, "outer_semi_axes_m", outer)
        for name in ("desired_speed_m_s", "stopping_distance_m", "max_potential_m_s", "rate_hz"):
            object.__setattr__(self, name, positive(name, getattr(self, name)))
        poles = vector("filter_poles", self.filter_poles, 4)
        if any(p >= 0 for p in poles):
            raise ValueError(f"filter_poles: must all be negative, got {list(poles)}")
        object.__setattr__(self, "filter_poles", poles)


@dataclass(frozen=True)
class Simulation:
    """Numerical settings of a run.

    Parameters
    ----------
    duration_s : float
        Longest simulated time (s); the run ends earlier on arrival, collision, tip-over
        or divergence.
    control_rate_hz : float
        Rate of the controller (Hz); the command is held between updates.
    integration_substeps : int
        RK4 steps per control period.
    goal_tolerance_m : float
        Distance to the destination that counts as arrival (m).
    log_every : int
        Keep every ``log_every``-th control step in the time series.
    """

    duration_s: float = 15.0
    control_rate_hz: float = 1000.0
    integration_substeps: int = 1
    goal_tolerance_m: float = 0.05
    log_every: int = 1

    def __post_init__(self) -> None:
        for name in ("duration_s", "control_rate_hz", "goal_tolerance_m"):
            object.__setattr__(self, name, positive(name, getattr(self, name)))
        for name in ("integration_substeps", "log_every"):
            object.__setattr__(self, name, integer(name, getattr(self, name), minimum=1))
        within("integration_substeps", self.integration_substeps, LIMITS.substeps, "RK4 steps per control step",
               "raise control_rate_hz instead")
        steps = self.duration_s * self.control_rate_hz * self.integration_substeps  # a float: 1e308 s may not overflow
        within("duration_s", steps, LIMITS.integration_steps,
               "integration steps (duration_s x control_rate_hz x integration_substeps)",
               "shorten the flight or lower control_rate_hz or integration_substeps")

    @property
    def control_step_s(self) -> float:
        """Control period h (s)."""
        return 1.0 / self.control_rate_hz

    def steps_per(self, rate_hz: float, name: str) -> int:
        """Control steps per period of a task that runs at ``rate_hz``; it must divide evenly."""
        ratio = self.control_rate_hz / rate_hz
        if not ratio <= 2**53:  # an update interval no step counter can hold
            raise ValueError(f"{name}: {rate_hz} Hz is too slow: one update every {ratio:.3g} control steps")
        steps = int(round(ratio))
        if steps < 1 or abs(ratio - steps) > 1e-9 * ratio:
            raise ValueError(
                f"{name}: {rate_hz} Hz does not divide the control rate {self.control_rate_hz} Hz evenly"
            )
        return steps


@dataclass(frozen=True)
class ControllerOptions:
    """Options of the nominal controller; the paper's controller has none and ignores them.

    Parameters
    ----------
    saturation_freeze : bool
        PX4's cascade: the rate integrators are frozen per axis and direction by the
        previous step's saturation flags (PX4's behaviour). False ignores the flags.
    velocity_anti_windup : bool
        PX4's cascade: the velocity integrator's vertical freeze and horizontal tracking
        anti-windup (PX4's behaviour). False integrates the plain error.
    """

    saturation_freeze: bool = True
    velocity_anti_windup: bool = True

    def __post_init__(self) -> None:
        boolean("saturation_freeze", self.saturation_freeze)
        boolean("velocity_anti_windup", self.velocity_anti_windup)


@dataclass(frozen=True)
class MotorFailure:
    """A rotor that fails, or is limited, from a moment of the flight on: a scenario event.

    Parameters
    ----------
    rotor : int
        Which rotor, 1 to N in the layout's numbering (:mod:`quadawc.model.rotors`).
    time_s : float
        From when (s); it takes effect at the first control step at or after it.
    speed_fraction : float
        The rotor's speed limit from then on, as a fraction of w_max: 0 (default) stops it,
        0.5 halves its speed (a quarter of its thrust). The plant clips the rotor to it;
        PX4's allocator leaves a stopped rotor out of its allocation (its failure handling)
        and bounds a limited one; the paper's laws and AWC do not know of it.
    """

    rotor: int
    time_s: float
    speed_fraction: float = 0.0

    def __post_init__(self) -> None:
        integer("rotor", self.rotor, minimum=1)
        object.__setattr__(self, "time_s", non_negative("time_s", self.time_s))
        fraction = number("speed_fraction", self.speed_fraction, minimum=0.0)
        if fraction > 1.0:
            raise ValueError(f"speed_fraction: expected a fraction of w_max in [0, 1], got {fraction!r}")
        object.__setattr__(self, "speed_fraction", float(fraction))


@dataclass(frozen=True)
class Scenario:
    """One flight: vehicle, control, guidance, sensing, world, wind and mission.

    Parameters
    ----------
    name : str
    vehicle : Vehicle
    gains : Gains
    guidance : Guidance
    sensor : Sensor
    obstacles : tuple of Sphere, Box, Cylinder
        Solids in I, unknown to the vehicle except through its sensor.
    wind : tuple of wind models
        Forces that add up (see :mod:`quadawc.model.wind`).
    start_m, destination_m : 3 floats
        Start (at rest, level) and destination in I (m, k down).
    ground_z_m : float or None
        Height of the ground plane z = ground_z_m in I (m, k down: the ground is below
        everything with a smaller z). The vehicle's sphere touching it ends the flight as
        ``collided``, and the clearance counts it as a solid; the sensor does not see it.
        None (the default): no ground, free space below. The paper's scenario has none: its
        flights of Cases 2 and 3 sink below the pillars' foot (z = 5 m) in the gust, and a
        ground there would end them (``collided`` at 2.6 s and 2.7 s).
    saturation : bool
        Whether the propellers saturate (False: the commanded wrench acts, Case 1).
    strategy : str
        Saturation handling when ``saturation``: "clip" (Case 2), "paper-static" (Case 3), or
        another of :data:`STRATEGIES`.
    awc_deadzone : {"box", "propeller"}
        What the static AWC takes as the saturation (``paper-static``, ``paper-static-rate``,
        ``dynamic``; see :mod:`quadawc.control.awc`): "box", fixed channel limits derived from w_max,
        T in [0, 4 k w_max^2], |tau_1|, |tau_2| <= 2 k l w_max^2, |tau_3| <= 2 b w_max^2, as
        the paper's theory (eqs. (1)-(2), (59)-(62), Figures 3-4) draws them; "propeller",
        the coupled deadzone of the per-propeller saturation (63)-(64), as Remark 4.2 reads.
        The vehicle is saturated per propeller either way. For ``dynamic`` it is the deadzone
        that drives the anti-windup model (the lost wrench through the propellers, or
        Dz_box of the command). Other strategies ignore it.
    awc_loop : {"exact", "delayed", "open"}
        How ``paper-static`` and ``paper-static-rate`` treat the algebraic loop
        u_A = -K Dz(u_nom + u_A): solved exactly (Remark 4.1), broken by a one-step memory
        (u_A of the previous control step inside Dz), or left open (u_A = -K Dz(u_nom)).
        Other strategies have no such loop and ignore it.
    awc_box_limits : 4 floats or None
        [T_max, tau1_max, tau2_max, tau3_max] (N, N m, N m, N m) of the box deadzone, in
        place of the ones derived from the vehicle: T in [0, T_max], |tau_i| <= tau_i_max.
        None (default): derived from the vehicle (and, for ``paper-static-rate``, narrowed
        each step to what the propellers can reach; a given box is used as it is).
    simulation : Simulation
    controller : {"paper", "px4"}
        The nominal controller: "paper" (default), the paper's laws, eqs. (11)-(12) with the
        desired attitude (49); "px4", PX4's position, attitude and rate cascade on the same
        velocity command (``docs/px4_cascade.md``). Either runs with every strategy.
    controller_options : ControllerOptions
        Switches of the controller's own anti-windup (PX4's integrator freezing).
    motor_failures : tuple of MotorFailure
        Rotors that fail or are limited during the flight, each from its own moment.
    """

    name: str = "scenario"
    vehicle: Vehicle = field(default_factory=Vehicle)
    gains: Gains = field(default_factory=Gains)
    guidance: Guidance = field(default_factory=Guidance)
    sensor: Sensor = field(default_factory=Sensor)
    obstacles: tuple[Obstacle, ...] = ()
    wind: tuple[WindModel, ...] = ()
    start_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    destination_m: tuple[float, float, float] = (1.0, 0.0, 0.0)
    ground_z_m: float | None = None
    saturation: bool = True
    strategy: str = "paper-static"
    awc_deadzone: str = "box"
    awc_loop: str = "exact"
    awc_box_limits: tuple[float, float, float, float] | None = None
    simulation: Simulation = field(default_factory=Simulation)
    controller: str = "paper"
    controller_options: ControllerOptions = field(default_factory=ControllerOptions)
    motor_failures: tuple[MotorFailure, ...] = ()

    def __post_init__(self) -> None:
        for part, cls in (("vehicle", Vehicle), ("gains", Gains), ("guidance", Guidance), ("sensor", Sensor),
                          ("simulation", Simulation), ("controller_options", ControllerOptions)):
            if not isinstance(getattr(self, part), cls):
                raise ValueError(f"{part}: expected a {cls.__name__}, got {shown(getattr(self, part))}")
        if not isinstance(self.name, str) or not 0 < len(self.name) <= 200 or not self.name.isprintable():
            raise ValueError(f"name: expected 1 to 200 printable characters, got {str(self.name)[:60]!r}"
                             + ("..." if len(str(self.name)) > 60 else ""))
        object.__setattr__(self, "start_m", vector("start_m", self.start_m, 3))
        object.__setattr__(self, "destination_m", vector("destination_m", self.destination_m, 3))
        if self.ground_z_m is not None:
            ground = number("ground_z_m", self.ground_z_m)
            object.__setattr__(self, "ground_z_m", ground)
            for name in ("start_m", "destination_m"):
                if getattr(self, name)[2] + self.vehicle.radius_m >= ground:
                    raise ValueError(f"{name}: z = {getattr(self, name)[2]} m is not above the ground at ground_z_m = "
                                     f"{ground} m by the vehicle radius {self.vehicle.radius_m} m (z points down)")
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        object.__setattr__(self, "wind", tuple(self.wind))
        for i, obstacle in enumerate(self.obstacles):
            if not isinstance(obstacle, (Sphere, Box, Cylinder)):
                raise ValueError(f"obstacles[{i}]: expected a Sphere, Box or Cylinder, got {shown(obstacle)}")
        for i, model in enumerate(self.wind):
            if not isinstance(model, WIND_MODELS):  # a string has an encode() too
                raise ValueError(f"wind[{i}]: expected a wind model, got {shown(model)}")
        boolean("saturation", self.saturation)
        choice("strategy", self.strategy, STRATEGIES)
        if not isinstance(self.motor_failures, (tuple, list)):
            raise ValueError(f"motor_failures: expected a sequence of MotorFailure, got {shown(self.motor_failures)}")
        object.__setattr__(self, "motor_failures", tuple(self.motor_failures))
        for i, failure in enumerate(self.motor_failures):
            if not isinstance(failure, MotorFailure):
                raise ValueError(f"motor_failures[{i}]: expected a MotorFailure, got {shown(failure)}")
            if failure.rotor > self.vehicle.rotors:
                raise ValueError(f"motor_failures[{i}].rotor: {failure.rotor} is not a rotor of the vehicle's "
                                 f"{self.vehicle.layout.name} layout (rotors 1 to {self.vehicle.rotors})")
        if self.strategy.startswith("betaflight") and (not self.vehicle.is_quad_x or self.motor_failures):
            raise ValueError(f"strategy: {self.strategy}'s mixer is ported for the quad-X with all its rotors only; "
                             f"use px4 for the {self.vehicle.layout.name} layout or a failed motor")
        choice("controller", self.controller, CONTROLLERS)
        choice("awc_deadzone", self.awc_deadzone, AWC_DEADZONES)
        choice("awc_loop", self.awc_loop, AWC_LOOPS)
        if self.awc_box_limits is not None:
            limits = vector("awc_box_limits", self.awc_box_limits, 4)
            if any(v <= 0 for v in limits):
                raise ValueError(f"awc_box_limits: must all be positive (T_max, tau1_max, tau2_max, tau3_max in N and "
                                 f"N m), got {list(limits)}")
            object.__setattr__(self, "awc_box_limits", limits)
        world = encode_world(self.obstacles)
        for name in ("start_m", "destination_m"):
            point = np.array(getattr(self, name))
            for i in range(world.shape[0]):
                with np.errstate(over="ignore", invalid="ignore"):  # a point near 1e300 m: inf or nan, not inside
                    clearance = _signed_distance(point[0], point[1], point[2], world, i)
                if clearance < self.vehicle.radius_m:
                    kind = type(self.obstacles[i]).__name__.lower()
                    raise ValueError(
                        f"{name}: {list(getattr(self, name))} lies inside obstacle {i} ({kind}) or within the vehicle "
                        f"radius {self.vehicle.radius_m} m of it"
                    )
        # Rates must divide the control rate: checked here so that a bad scenario fails early.
        self.simulation.steps_per(self.sensor.rate_hz, "sensor.rate_hz")
        self.simulation.steps_per(self.guidance.rate_hz, "guidance.rate_hz")
        for i, model in enumerate(self.wind):
            if hasattr(model, "sample_count"):  # a sampled model tabulates the whole flight
                within(f"wind[{i}]", model.sample_count(self.simulation.duration_s), LIMITS.wind_samples,
                       "samples (simulation.duration_s x sample_rate_hz)", "lower sample_rate_hz or the duration")

    def awc_box(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """(lower, upper) channel limits of the box deadzone, [T, tau1, tau2, tau3] (N, N m).

        ``awc_box_limits`` if given, else each channel's range over the propellers' box
        [0, w_max^2] (:func:`quadawc.control.awc.vehicle_box`).
        """
        if self.awc_box_limits is not None:
            t, r, p, y = self.awc_box_limits
            return (0.0, -r, -p, -y), (t, r, p, y)
        return vehicle_box(self.vehicle)

    @property
    def case(self) -> int | None:
        """The paper's case number this scenario corresponds to (1, 2, 3), or None."""
        if not self.saturation:
            return 1
        return next((c.number for c in PAPER_CASES.values() if c.saturation and c.strategy == self.strategy), None)
