"""The one place where the compiled closed loop picks a strategy's function (see :mod:`quadawc.strategies`).

Strategies come in two families, each compiled into its own specialisation of the closed
loop, so that a run compiles only the strategies its family holds:

* :class:`PaperFamily`: plain clipping, the paper's static AWC and the dynamic AWC (and
  the unsaturated Case 1);
* :class:`FlightStackFamily`: the PX4 and Betaflight allocators.

The family is a small named tuple passed to the kernel; its *type* selects the code at
compile time (:func:`allocate` is overloaded on it), its fields carry the strategy's code
and option. With the JIT off, :func:`allocate` dispatches on the type at run time, through
the same functions.
"""

from __future__ import annotations

from typing import NamedTuple

from numba import types
from numba.extending import overload

from .._jit import inline_jit, jit
from ..saturation import wrench_from_squared_speeds
from . import BETAFLIGHT, DYNAMIC, PAPER_STATIC, PX4
from ..awc import WORK_SIZE as _AWC_WORK_SIZE
from . import clip, dynamic, paper_static
from .betaflight import BETAFLIGHT_WORK_SIZE, betaflight_allocate
from .px4 import PX4_WORK_SIZE, px4_allocate

__all__ = ["allocate", "family", "PaperFamily", "FlightStackFamily", "WORK_SIZE"]

#: Size of the float scratch space :func:`allocate` needs.
WORK_SIZE = max(_AWC_WORK_SIZE, 8 + PX4_WORK_SIZE, 8 + BETAFLIGHT_WORK_SIZE)


class PaperFamily(NamedTuple):
    """Clip, paper-static (and its rate-aware variant) and dynamic: code and option of STRATEGIES."""

    code: int
    option: int


class FlightStackFamily(NamedTuple):
    """PX4 and Betaflight: code and option of STRATEGIES."""

    code: int
    option: int


def family(code: int, option: int) -> PaperFamily | FlightStackFamily:
    """The family marker the kernel takes for strategy ``code`` with ``option``."""
    if code in (PX4, BETAFLIGHT):
        return FlightStackFamily(code, option)
    return PaperFamily(code, option)


@inline_jit
def allocate_paper(code, option, nominal, vehicle, awc_gains, awc_loop, lower, upper, memory, dynamic_rates, tilt,
                   work, status, out_change, out_squared):
    """:func:`allocate` for :class:`PaperFamily`.

    Inlined into the kernel: a call would count references to its ten arrays at every
    step (atomic updates that cost more than clipping itself).
    """
    residual = 0.0
    if code == PAPER_STATIC:
        residual = paper_static.allocate(nominal, awc_gains, awc_loop, vehicle, lower, upper, work, status,
                                         out_change, out_squared)
        return residual
    if code == DYNAMIC:
        dynamic.allocate(nominal, memory, dynamic_rates, vehicle, tilt, out_change, out_squared)
        return residual
    clip.allocate(nominal, vehicle, out_squared)
    for i in range(4):
        out_change[i] = 0.0
    return residual


@jit
def allocate_flight_stack(code, option, nominal, vehicle, work, out_change, out_squared):
    """:func:`allocate` for :class:`FlightStackFamily`; they return squared speeds within the limits."""
    clip.allocate(nominal, vehicle, out_squared)
    plain = work[0:4]
    for i in range(4):
        plain[i] = out_squared[i]
    if code == PX4:
        px4_allocate(nominal, vehicle, option, work[8:], out_squared)
    elif code == BETAFLIGHT:
        betaflight_allocate(nominal, vehicle, option, work[8:], out_squared)
    # What the allocator changed, as a wrench; exactly zero where it changed nothing.
    same = True
    for i in range(4):
        if out_squared[i] != plain[i]:
            same = False
    commanded = work[4:8]
    wrench_from_squared_speeds(out_squared, vehicle, commanded)
    for i in range(4):
        out_change[i] = 0.0 if same else commanded[i] - nominal[i]
    return 0.0


def allocate(strategy, nominal, vehicle, awc_gains, awc_loop, lower, upper, memory, dynamic_rates, tilt, work,
             status, out_change, out_squared):
    """Apply the strategy of ``strategy`` (a :func:`family` marker) to the nominal wrench.

    Parameters
    ----------
    strategy : PaperFamily or FlightStackFamily
        The strategy's family, code and option (from :data:`quadawc.strategies.STRATEGIES`).
    nominal : ndarray, shape (4,)
        [T_beta + T_c, tau_beta + tau_c] (N, N m).
    vehicle : VehicleParams
    awc_gains, awc_loop : ndarray, shapes (4,) and (4, 4)
        [K_A, K_a] and :func:`quadawc.awc.loop_matrix` of them (paper-static).
    lower, upper : ndarray, shape (4,)
        Squared speeds the propellers can reach in this step ((rad/s)^2).
    memory : ndarray, shape (4,)
        The dynamic AWC's state x_aw, kept by the caller between steps.
    dynamic_rates : ndarray, shape (4,)
        Lambda of the dynamic AWC (1/s).
    tilt : float
        c_phi c_theta.
    work, status : ndarray
        Scratch space (float, :data:`WORK_SIZE`; int64, 8).
    out_change : ndarray, shape (4,)
        Receives commanded - nominal wrench (the AWC terms; for allocators, what they changed).
    out_squared : ndarray, shape (4,)
        Receives the commanded squared propeller speeds.

    Returns
    -------
    residual : float
        The static AWC's loop residual; 0 for the other strategies.
    """
    if isinstance(strategy, FlightStackFamily):
        return allocate_flight_stack(strategy.code, strategy.option, nominal, vehicle, work, out_change, out_squared)
    return allocate_paper(strategy.code, strategy.option, nominal, vehicle, awc_gains, awc_loop, lower, upper,
                          memory, dynamic_rates, tilt, work, status, out_change, out_squared)


@overload(allocate, jit_options={"error_model": "numpy"}, inline="always")
def _allocate_compiled(strategy, nominal, vehicle, awc_gains, awc_loop, lower, upper, memory, dynamic_rates, tilt,
                       work, status, out_change, out_squared):
    """Compiled :func:`allocate`: the family's type picks the function, so only it is compiled."""
    if not isinstance(strategy, types.BaseNamedTuple):
        return None
    if strategy.instance_class is FlightStackFamily:
        def stack(strategy, nominal, vehicle, awc_gains, awc_loop, lower, upper, memory, dynamic_rates, tilt, work,
                  status, out_change, out_squared):
            return allocate_flight_stack(strategy.code, strategy.option, nominal, vehicle, work, out_change,
                                         out_squared)
        return stack
    if strategy.instance_class is PaperFamily:
        def paper(strategy, nominal, vehicle, awc_gains, awc_loop, lower, upper, memory, dynamic_rates, tilt, work,
                  status, out_change, out_squared):
            return allocate_paper(strategy.code, strategy.option, nominal, vehicle, awc_gains, awc_loop, lower,
                                  upper, memory, dynamic_rates, tilt, work, status, out_change, out_squared)
        return paper
    return None
