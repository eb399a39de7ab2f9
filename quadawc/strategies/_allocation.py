"""What the flight-stack allocators (:mod:`.px4`, :mod:`.betaflight`) share: their last step."""

from __future__ import annotations

from quadawc._jit import inline_jit
from quadawc.model.saturation import rotor_limit, wrench_from_squared_speeds

__all__ = ["UNCHANGED_TOLERANCE", "UNSATURATED_MARGIN", "well_inside", "finish_allocation"]

# Where an allocator's result and eq. (63) agree to this fraction of w_max^2 (rounding: the
# allocator changed nothing), eq. (63)'s value is returned bit for bit.
UNCHANGED_TOLERANCE = 1e-13
# Where every rotor's eq. (63) squared speed lies this fraction of w_max^2 inside its bounds
# (ten times UNCHANGED_TOLERANCE), an allocator that only desaturates has nothing to change:
# the quad-X's allocators then return eq. (63)'s value without building their mixes.
UNSATURATED_MARGIN = 10.0 * UNCHANGED_TOLERANCE


@inline_jit
def well_inside(squared, vehicle):
    """Whether the quad-X's four squared speeds all lie :data:`UNSATURATED_MARGIN` of w_max^2 inside [0, w_max^2]."""
    margin = UNSATURATED_MARGIN * vehicle.max_squared_speed
    for i in range(4):
        if not (margin <= squared[i] <= vehicle.max_squared_speed - margin):
            return False
    return True


@inline_jit
def finish_allocation(out_squared, plain, w2, wrench, vehicle, unallocated):
    """Return eq. (63)'s ``plain`` squared speeds exactly where the allocator changed nothing,
    and write the unallocated wrench (desired - achieved, N and N m) into ``unallocated``."""
    unchanged = True
    for i in range(out_squared.shape[0]):
        if not (0.0 <= plain[i] <= rotor_limit(vehicle, i) and abs(out_squared[i] - plain[i]) <= UNCHANGED_TOLERANCE * w2):
            unchanged = False
    if unchanged:
        for i in range(out_squared.shape[0]):
            out_squared[i] = plain[i]
    wrench_from_squared_speeds(out_squared, vehicle, unallocated)
    for c in range(4):
        unallocated[c] = wrench[c] - unallocated[c]
    return unallocated
