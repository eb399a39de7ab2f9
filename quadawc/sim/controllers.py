"""The one place where the compiled closed loop picks its nominal controller: the paper's or PX4's cascade.

Controllers are compile-time specialisations of the kernel, as the strategy families are
(:mod:`quadawc.strategies.dispatch`): the controller's marker, a small named tuple in the
kernel's settings (:class:`quadawc.sim.pack.SimulationParams`), selects the code by its
*type* (:func:`replace_nominal` and :func:`saturation_feedback` are overloaded on it), so
that the paper controller's kernel compiles no PX4 code and is the loop it always was:

* :class:`PaperController`: the desired attitude (49) and body rates (33)
  (:func:`quadawc.sim.stages.reference`), then the nominal wrench (11)-(12)
  (:func:`quadawc.sim.stages.nominal_wrench`);
* :class:`Px4Controller`: PX4's position, attitude and rate cascade
  (:func:`quadawc.control.px4.cascade.px4_cascade_step`, ``docs/px4_cascade.md``) on the
  same velocity command, with its integrators and the previous step's saturation flags.

What the PX4 cascade is given (``docs/px4_cascade.md``, "In the closed loop"):

* setpoint: the guidance filter's (58) velocity X_d as PX4's velocity setpoint and its
  derivative X_d' as the acceleration feed-forward, position NaN (velocity control, as in
  PX4's velocity mode), yaw 0 (the paper's psi_d = 0, Remark 3.2), no yaw-rate feed-forward;
* state: the state as the strategy lets the controller see it
  (:func:`quadawc.strategies.dispatch.observe`: the dynamic AWC shifts W and omega);
* accelerations: one-step backward differences of the velocity and the body rates it
  sees, (v_k - v_{k-1}) / h, zero at the first step (PX4 low-passes both; not ported);
* saturation flags: from the previous step's unallocated wrench, nominal minus delivered
  (:func:`quadawc.control.px4.cascade.saturation_flags_from_unallocated`), for every
  strategy; none at the first step and without saturation (Case 1).

What the controller keeps from step to step lives in two arrays of the kernel's workspace
(:class:`quadawc.sim.kernel.Workspace`), :data:`CONTROLLER_FLOATS` floats (the integrators,
the last velocity and rates seen) and :data:`CONTROLLER_INTEGERS` integers (the saturation
flags), so that a resumed flight finds them; the paper controller leaves them at zero and
the loop carries nothing for it. Its log columns (:data:`quadawc.sim.layout.CONTROLLER_COLUMNS`)
are PX4's freeze flags and rate integrators, zero for the paper's controller.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from numba import types
from numba.extending import overload

from quadawc._jit import inline_jit
from quadawc.control.px4.cascade import (Px4Integrators, Px4Setpoint, px4_cascade_step,
                                         saturation_flags_from_unallocated)
from quadawc.control.px4.matrix import euler_from_quaternion
from quadawc.control.px4.params import Px4CascadeParams, Px4Parameters

__all__ = ["PaperController", "Px4Controller", "controller_marker", "replace_nominal", "saturation_feedback",
           "CONTROLLER_FLOATS", "CONTROLLER_INTEGERS"]

#: Floats the kernel carries for the controller: PX4's velocity and rate integrators (3 + 3), the
#: velocity (3) and body rates (3) the controller saw at the last step (for the differences).
CONTROLLER_FLOATS = 12
#: Integers it carries: the saturation flags of the last step, positive (3) and negative (3), 0 or 1.
CONTROLLER_INTEGERS = 6

_NOT_LOGGED = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


class PaperController(NamedTuple):
    """The paper's controller, eqs. (11)-(12) and (49); its gains are the kernel's ``gains``."""

    code: int  # 0; a field, so that Numba has a named tuple to type


class Px4Controller(NamedTuple):
    """PX4's cascade with its parameters scaled to the vehicle (:meth:`Px4Parameters.for_vehicle`)."""

    params: Px4CascadeParams


def controller_marker(scenario) -> PaperController | Px4Controller:
    """The controller marker the kernel takes for ``scenario`` (its ``controller`` and ``controller_options``)."""
    if scenario.controller == "px4":
        options = scenario.controller_options
        return Px4Controller(Px4Parameters().for_vehicle(scenario.vehicle, saturation_freeze=options.saturation_freeze,
                                                         velocity_anti_windup=options.velocity_anti_windup))
    return PaperController(0)


@inline_jit
def _control_px4(params, first, state, seen_w, seen_rates, filter_state, step, gamma_d, gamma_d_dot, omega_d,
                 omega_d_dot, tau_beta, tau_c, nominal, parts, memory, flags):
    """:func:`replace_nominal` for :class:`Px4Controller`: one step of PX4's cascade (see the module docstring)."""
    velocity = (state[3], state[4], seen_w)
    if first:
        acceleration = (0.0, 0.0, 0.0)
        angular_acceleration = (0.0, 0.0, 0.0)
    else:
        acceleration = ((velocity[0] - memory[6]) / step, (velocity[1] - memory[7]) / step,
                        (velocity[2] - memory[8]) / step)
        angular_acceleration = ((seen_rates[0] - memory[9]) / step, (seen_rates[1] - memory[10]) / step,
                                (seen_rates[2] - memory[11]) / step)
    seen = (state[0], state[1], state[2], velocity[0], velocity[1], velocity[2], state[6], state[7], state[8],
            seen_rates[0], seen_rates[1], seen_rates[2])
    setpoint = Px4Setpoint((math.nan, math.nan, math.nan),
                           (filter_state[0, 3], filter_state[1, 3], filter_state[2, 3]),
                           (filter_state[0, 2], filter_state[1, 2], filter_state[2, 2]), 0.0, math.nan)
    integrators = Px4Integrators((memory[0], memory[1], memory[2]), (memory[3], memory[4], memory[5]))
    positive = (flags[0] != 0, flags[1] != 0, flags[2] != 0)
    negative = (flags[3] != 0, flags[4] != 0, flags[5] != 0)
    thrust, torque, integrators, log = px4_cascade_step(seen, acceleration, angular_acceleration, setpoint,
                                                        integrators, params, positive, negative, step)
    # The wrench in the nominal parts' columns as T_beta and tau_beta; T_c and tau_c are the paper's.
    nominal[0] = thrust
    parts[0] = thrust
    parts[1] = 0.0
    attitude = euler_from_quaternion(log.attitude_setpoint)
    for i in range(3):
        nominal[1 + i] = torque[i]
        tau_beta[i] = torque[i]
        tau_c[i] = 0.0
        parts[2 + i] = torque[i]
        parts[5 + i] = 0.0
        gamma_d[i] = attitude[i]
        omega_d[i] = log.rate_setpoint[i]
        gamma_d_dot[i] = math.nan  # PX4 computes neither derivative
        omega_d_dot[i] = math.nan
    v, r = integrators.velocity, integrators.rate
    for i in range(3):
        memory[i], memory[3 + i], memory[6 + i], memory[9 + i] = v[i], r[i], velocity[i], seen_rates[i]
    frozen = log.rate_integrator_frozen
    logged = (1.0 if frozen[0] else 0.0, 1.0 if frozen[1] else 0.0, 1.0 if frozen[2] else 0.0,
              1.0 if log.vertical_integrator_frozen else 0.0, r[0], r[1], r[2])
    return logged


def replace_nominal(controller, first, state, seen_w, seen_rates, filter_state, step, gamma_d, gamma_d_dot, omega_d,
                    omega_d_dot, tau_beta, tau_c, nominal, parts, memory, flags):
    """PX4's nominal wrench in place of the paper's, for a :class:`Px4Controller`; nothing for the paper's.

    The kernel runs the paper's laws every step (:func:`quadawc.sim.stages.reference`,
    :func:`quadawc.sim.stages.nominal_wrench`), then this: so the paper controller's kernel is
    the loop it always was, plus a call that does nothing. PX4's cascade then
    overwrites the nominal wrench, its parts and the attitude reference it logs.

    Parameters
    ----------
    controller : PaperController or Px4Controller
    first : bool
        The flight's first step.
    state : ndarray, shape (12,)
    seen_w : float
        W as the controller sees it (:func:`quadawc.strategies.dispatch.observe`), m/s.
    seen_rates : 3-tuple of float
        omega as it sees it (rad/s).
    filter_state : ndarray, shape (3, 4)
        The guidance filter (58): column 3 X_d, column 2 X_d'.
    step : float
        The control step h (s).
    gamma_d, gamma_d_dot, omega_d, omega_d_dot : ndarray, shape (3,)
        The attitude reference (:func:`quadawc.sim.stages.reference`); PX4's cascade writes its
        attitude (as Z-Y-X angles) and rate setpoints, NaN derivatives.
    tau_beta, tau_c, nominal, parts : ndarray
        Receive the nominal wrench (4,) and its parts (:func:`quadawc.sim.stages.nominal_wrench`);
        PX4's wrench is logged as T_beta and tau_beta, with T_c and tau_c zero.
    memory : ndarray, shape (CONTROLLER_FLOATS,)
        What the controller keeps (see the module docstring): read, and written for the next step.
    flags : ndarray of int64, shape (CONTROLLER_INTEGERS,)
        The last step's saturation flags (:func:`saturation_feedback`).

    Returns
    -------
    logged : 7-tuple of float
        The controller's log columns (:data:`quadawc.sim.layout.CONTROLLER_COLUMNS`).
    """
    if isinstance(controller, Px4Controller):
        return _control_px4(controller.params, first, state, seen_w, seen_rates, filter_state, step, gamma_d,
                            gamma_d_dot, omega_d, omega_d_dot, tau_beta, tau_c, nominal, parts, memory, flags)
    return _NOT_LOGGED


def _marker_class(controller):
    if isinstance(controller, types.BaseNamedTuple):
        return controller.instance_class
    return None


@overload(replace_nominal, jit_options={"error_model": "numpy"}, inline="always")
def _control_compiled(controller, first, state, seen_w, seen_rates, filter_state, step, gamma_d, gamma_d_dot, omega_d,
                      omega_d_dot, tau_beta, tau_c, nominal, parts, memory, flags):
    """Compiled :func:`replace_nominal`: the marker's type picks the code, so the paper's compiles no PX4."""
    kind = _marker_class(controller)
    if kind is Px4Controller:
        def px4(controller, first, state, seen_w, seen_rates, filter_state, step, gamma_d, gamma_d_dot, omega_d,
                omega_d_dot, tau_beta, tau_c, nominal, parts, memory, flags):
            return _control_px4(controller.params, first, state, seen_w, seen_rates, filter_state, step, gamma_d,
                                gamma_d_dot, omega_d, omega_d_dot, tau_beta, tau_c, nominal, parts, memory, flags)
        return px4
    if kind is PaperController:
        def paper(controller, first, state, seen_w, seen_rates, filter_state, step, gamma_d, gamma_d_dot, omega_d,
                  omega_d_dot, tau_beta, tau_c, nominal, parts, memory, flags):
            return _NOT_LOGGED
        return paper
    return None


@inline_jit
def _feedback_px4(params, saturation, nominal, delivered, flags):
    if not saturation:  # Case 1: the nominal wrench acts as it is
        for i in range(6):
            flags[i] = 0
        return
    positive, negative = saturation_flags_from_unallocated(
        (nominal[0] - delivered[0], nominal[1] - delivered[1], nominal[2] - delivered[2],
         nominal[3] - delivered[3]), params)
    for i in range(3):
        flags[i] = 1 if positive[i] else 0
        flags[3 + i] = 1 if negative[i] else 0


def saturation_feedback(controller, saturation, nominal, delivered, flags):
    """Write into ``flags`` the saturation flags the controller reads at the next step: (positive x, y, z,
    negative x, y, z), 0 or 1.

    PX4's cascade: from this step's unallocated wrench, ``nominal - delivered`` (arrays of 4,
    N and N m), whatever the strategy; the paper's controller leaves ``flags`` (zeros).
    """
    if isinstance(controller, Px4Controller):
        _feedback_px4(controller.params, saturation, nominal, delivered, flags)


@overload(saturation_feedback, jit_options={"error_model": "numpy"}, inline="always")
def _saturation_feedback_compiled(controller, saturation, nominal, delivered, flags):
    """Compiled :func:`saturation_feedback`, picked by the marker's type."""
    kind = _marker_class(controller)
    if kind is Px4Controller:
        def px4(controller, saturation, nominal, delivered, flags):
            _feedback_px4(controller.params, saturation, nominal, delivered, flags)
        return px4
    if kind is PaperController:
        def paper(controller, saturation, nominal, delivered, flags):
            pass
        return paper
    return None
