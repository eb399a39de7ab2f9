"""The one place where the compiled closed loop picks a strategy's function (see :mod:`quadawc.strategies`).

Strategies come in two families, each compiled into its own specialisation of the closed
loop, so that a run compiles only the strategies its family holds:

* :class:`PaperFamily`: plain clipping, the paper's static AWC and the dynamic AWC (and
  the unsaturated Case 1);
* :class:`FlightStackFamily`: the PX4 and Betaflight allocators.

The family is a small named tuple passed to the kernel; its *type* selects the code at
compile time (:func:`allocate` is overloaded on it), its fields carry the strategy's code
and variant. With the JIT off, :func:`allocate` dispatches on the type at run time, through
the same functions.

The closed loop (:mod:`quadawc.sim.stages`) reaches every strategy through four hooks and
names none of them:

* :func:`observe` — what the nominal controller sees of the vehicle (the dynamic AWC shifts it);
* :func:`reachable` — the squared speeds a command may ask for within the step;
* :func:`command` — the command the strategy makes of the nominal wrench;
* :func:`after_step` — the strategy's own state, advanced over the step.

The hooks are pure functions of 4-tuples, inlined into the kernel: no array crosses into a
strategy (an array bound in an inlined function is reference counted at every step).
"""

from __future__ import annotations

from typing import NamedTuple

from numba import types
from numba.extending import overload

from quadawc._jit import inline_jit, jit
from quadawc.control.awc import BOX_DEADZONE
from quadawc.model.actuators import reachable_squared_speeds
from quadawc.model.rotors import MAX_ROTORS
from quadawc.model.saturation import rotor_slots, rotor_tuple, speed_range, wrench_from_squared_speeds
from quadawc.strategies import BETAFLIGHT, CLIP, DYNAMIC, PAPER_STATIC, PX4
from quadawc.strategies import clip, dynamic, paper_static
from quadawc.strategies.betaflight import BETAFLIGHT_WORK_SIZE, betaflight_allocate
from quadawc.strategies.px4 import PX4_WORK_SIZE, px4_allocate

__all__ = ["allocate", "family", "PaperFamily", "FlightStackFamily", "WORK_SIZE", "observe", "reachable", "command",
           "after_step", "commands_nominal", "has_own_state"]

#: Size of the float scratch space :func:`allocate` needs (the flight-stack allocators' arrays):
#: two wrenches, two rows of per-rotor values, and the allocator's own.
_OWN = 8 + 2 * MAX_ROTORS
WORK_SIZE = _OWN + max(PX4_WORK_SIZE, BETAFLIGHT_WORK_SIZE)


class PaperFamily(NamedTuple):
    """Clip, paper-static (and its rate-aware variant) and dynamic: code and variant of STRATEGIES."""

    code: int
    variant: int


class FlightStackFamily(NamedTuple):
    """PX4 and Betaflight: code and variant of STRATEGIES."""

    code: int
    variant: int


def family(code: int, variant: int) -> PaperFamily | FlightStackFamily:
    """The family marker the kernel takes for strategy ``code`` with ``variant``."""
    if code in (PX4, BETAFLIGHT):
        return FlightStackFamily(code, variant)
    return PaperFamily(code, variant)


@inline_jit
def allocate_paper(code, variant, nominal, vehicle, awc_gains, awc_loop, lower, upper, x_aw, dynamic_rates, tilt,
                   guess, box_lower, box_upper, reading, previous):
    """:func:`allocate` for :class:`PaperFamily`.

    Inlined into the kernel, on tuples: arrays bound here would cost reference counting
    at every step (atomic updates that cost more than clipping itself).
    """
    if code == PAPER_STATIC:
        return paper_static.allocate(nominal, awc_gains, awc_loop, vehicle, lower, upper, box_lower, box_upper, reading,
                                     previous, guess)
    if code == DYNAMIC:
        change, squared = dynamic.allocate(nominal, x_aw, dynamic_rates, vehicle, tilt)
        return 0.0, change, squared, guess
    return 0.0, (0.0, 0.0, 0.0, 0.0), clip.allocate(nominal, vehicle), guess


@jit
def allocate_flight_stack(code, variant, nominal, vehicle, work):
    """:func:`allocate` for :class:`FlightStackFamily`; they return squared speeds within the limits.

    The ported allocators work on arrays: views of ``work``. Betaflight's mixer is flown on
    the quad-X only (:class:`quadawc.scenario.scenario.Scenario` refuses it on other layouts).
    """
    n = rotor_slots(vehicle)
    wrench, commanded, plain, squared = work[0:4], work[4:8], work[8:8 + n], work[8 + MAX_ROTORS:8 + MAX_ROTORS + n]
    for i in range(4):
        wrench[i] = nominal[i]
    wanted = clip.allocate(nominal, vehicle)
    for i in range(n):
        plain[i] = wanted[i]
        squared[i] = plain[i]
    if code == PX4:
        px4_allocate(wrench, vehicle, variant, work[_OWN:], squared)
    elif code == BETAFLIGHT and n == 4:
        betaflight_allocate(wrench, vehicle, variant, work[_OWN:], squared)
    # What the allocator changed, as a wrench; exactly zero where it changed nothing.
    same = True
    for i in range(n):
        if squared[i] != plain[i]:
            same = False
    wrench_from_squared_speeds(squared, vehicle, commanded)
    change = (0.0, 0.0, 0.0, 0.0)
    if not same:
        change = (commanded[0] - nominal[0], commanded[1] - nominal[1], commanded[2] - nominal[2],
                  commanded[3] - nominal[3])
    return 0.0, change, rotor_tuple(squared, vehicle), (0, 0, 0, 0)


def allocate(strategy, nominal, vehicle, awc_gains, awc_loop, lower, upper, x_aw, dynamic_rates, tilt, work,
             guess, box_lower, box_upper, reading, previous):
    """Apply the strategy of ``strategy`` (a :func:`family` marker) to the nominal wrench.

    Every vector is a tuple (no arrays cross into the strategies, which are inlined into
    the closed loop), except the scratch space ``work``.

    Parameters
    ----------
    strategy : PaperFamily or FlightStackFamily
        The strategy's family, code and variant (from :data:`quadawc.strategies.STRATEGIES`).
    nominal : 4-tuple of float
        [T_beta + T_c, tau_beta + tau_c] (N, N m).
    vehicle : VehicleParams
    awc_gains : 4-tuple of float
        [K_A, K_a] (paper-static).
    awc_loop : 4-tuple of 4-tuples of float
        :func:`quadawc.control.awc.loop_matrix` of them, row by row.
    lower, upper : 4-tuples of float
        Squared speeds the propellers can reach in this step ((rad/s)^2).
    x_aw : 4-tuple of float
        The dynamic AWC's state x_aw, kept by the caller between steps.
    dynamic_rates : 4 floats
        Lambda of the dynamic AWC (1/s).
    tilt : float
        c_phi c_theta.
    work : ndarray
        Float scratch space, :data:`WORK_SIZE`.
    guess : 4-tuple of int
        The static AWC's region of the last step (zeros: none).
    box_lower, box_upper : 4-tuples of float
        The channel limits of the static AWC's box deadzone (N, N m).
    reading : 3-tuple
        The static AWC's deadzone model, loop treatment (ints) and whether its box is that of
        ``[lower, upper]`` (:func:`quadawc.control.awc.static_awc`).
    previous : 4-tuple of float
        The last step's AWC term (the delayed loop's memory).

    Returns
    -------
    residual : float
        The static AWC's loop residual; 0 for the other strategies.
    change : 4-tuple of float
        Commanded - nominal wrench (the AWC terms; for allocators, what they changed).
    squared : 4-tuple of float
        The commanded squared propeller speeds.
    region : 4-tuple of int
        The static AWC's region, the next step's ``guess``; ``guess`` for the others.
    """
    if isinstance(strategy, FlightStackFamily):
        return allocate_flight_stack(strategy.code, strategy.variant, nominal, vehicle, work)
    return allocate_paper(strategy.code, strategy.variant, nominal, vehicle, awc_gains, awc_loop, lower, upper,
                          x_aw, dynamic_rates, tilt, guess, box_lower, box_upper, reading, previous)


@overload(allocate, jit_options={"error_model": "numpy"}, inline="always")
def _allocate_compiled(strategy, nominal, vehicle, awc_gains, awc_loop, lower, upper, x_aw, dynamic_rates, tilt,
                       work, guess, box_lower, box_upper, reading, previous):
    """Compiled :func:`allocate`: the family's type picks the function, so only it is compiled."""
    if not isinstance(strategy, types.BaseNamedTuple):
        return None
    if strategy.instance_class is FlightStackFamily:
        def stack(strategy, nominal, vehicle, awc_gains, awc_loop, lower, upper, x_aw, dynamic_rates, tilt, work,
                  guess, box_lower, box_upper, reading, previous):
            return allocate_flight_stack(strategy.code, strategy.variant, nominal, vehicle, work)
        return stack
    if strategy.instance_class is PaperFamily:
        def paper(strategy, nominal, vehicle, awc_gains, awc_loop, lower, upper, x_aw, dynamic_rates, tilt, work,
                  guess, box_lower, box_upper, reading, previous):
            return allocate_paper(strategy.code, strategy.variant, nominal, vehicle, awc_gains, awc_loop, lower,
                                  upper, x_aw, dynamic_rates, tilt, guess, box_lower, box_upper, reading, previous)
        return paper
    return None


@inline_jit
def observe(strategy, state, x_aw):
    """What the nominal controller sees of W (m/s) and omega (rad/s, a 3-tuple): (W, omega).

    The measured output y for every strategy but the dynamic AWC, whose controller sees
    y - x_aw (``x_aw``, a 4-tuple, :mod:`quadawc.strategies.dynamic`): the response it
    would have without saturation.
    """
    w, rates = state[5], (state[9], state[10], state[11])
    if strategy.code == DYNAMIC:
        return w - x_aw[0], (rates[0] - x_aw[1], rates[1] - x_aw[2], rates[2] - x_aw[3])
    return w, rates


@inline_jit
def reachable(strategy, motor_speeds, vehicle, step):
    """The squared speeds ((rad/s)^2) a command may ask for within this step: (lower, upper), 4-tuples.

    [0, w_max^2] (each rotor's limit) for every strategy but the rate-aware static AWC, whose
    deadzone is that of the speeds the propellers reach from ``motor_speeds`` (per-rotor
    values) within ``step`` (s).
    """
    if strategy.code == PAPER_STATIC and strategy.variant == 1:
        return reachable_squared_speeds(motor_speeds, vehicle, step)
    return speed_range(vehicle)


@inline_jit
def commands_nominal(strategy, saturation):
    """Whether :func:`command` commands the nominal wrench as it is: without saturation (Case 1), or clipping."""
    return not saturation or strategy.code == CLIP


@inline_jit
def has_own_state(strategy):
    """Whether the strategy has a state of its own that :func:`after_step` advances (the dynamic AWC's x_aw)."""
    return strategy.code == DYNAMIC


@inline_jit
def command(strategy, saturation, nominal, nominal_squared, vehicle, gains, lower, upper, x_aw, tilt, work, region,
            previous):
    """The strategy's command for the nominal wrench: (the AWC loop's residual, AWC terms, squared speeds, region).

    Every vector is a 4-tuple (an array live across the strategies' compiled calls would be
    reference counted at every step), but the flight stacks' scratch space ``work``:
    ``nominal`` (N, N m) and ``nominal_squared`` ((rad/s)^2, its inverse mixer (63)) are
    this step's, ``lower`` and ``upper`` the squared speeds a command may ask for
    (:func:`reachable`), ``x_aw`` the dynamic AWC's x_aw, ``previous`` the last step's
    AWC terms (the delayed loop's memory); ``tilt`` is c_phi c_theta, ``region`` the
    static AWC's last region. Without ``saturation`` (Case 1) the nominal wrench is
    commanded as it is; plain clipping commands it too (the propellers clip it). See
    :func:`allocate` for the others.
    """
    if commands_nominal(strategy, saturation):
        return 0.0, (0.0, 0.0, 0.0, 0.0), nominal_squared, region
    # The static AWC's reading; a rate-aware AWC derives its box from the reachable speeds.
    rate_aware = strategy.code == PAPER_STATIC and strategy.variant == 1
    reading = (gains.awc_deadzone, gains.awc_loop, rate_aware and not gains.awc_box_fixed)
    return allocate(strategy, nominal, vehicle, gains.awc_gains, gains.loop_gain, lower, upper, x_aw,
                    gains.dynamic_rates, tilt, work, region, gains.awc_box_lower, gains.awc_box_upper, reading,
                    previous)


@inline_jit
def after_step(strategy, x_aw, squared_cmd, squared, commanded, vehicle, gains, tilt, step):
    """The strategy's own state advanced over the control step ``step`` (s): the dynamic AWC's x_aw (a 4-tuple).

    ``x_aw`` is x_aw now; the vectors are this step's commanded and delivered squared
    speeds and commanded wrench, 4-tuples (:func:`quadawc.strategies.dynamic.lost_wrench`).
    """
    if has_own_state(strategy):
        lost = dynamic.lost_wrench(squared_cmd, squared, commanded, vehicle, gains.awc_box_lower, gains.awc_box_upper,
                                   gains.awc_deadzone == BOX_DEADZONE)
        return dynamic.update(x_aw, lost, gains.dynamic_rates, vehicle, tilt, step)
    return x_aw
