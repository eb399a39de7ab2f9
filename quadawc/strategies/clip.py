"""``clip``: plain per-propeller clipping, the paper's Case 2 (no anti-windup).

The nominal wrench goes to the propellers unchanged; the actuator clips each squared
speed to what the propeller can do.
"""

from __future__ import annotations

from quadawc._jit import inline_jit
from quadawc.model.saturation import inverse_mixer

__all__ = ["allocate"]


@inline_jit
def allocate(nominal, vehicle):
    """Squared propeller speeds ((rad/s)^2) for the nominal wrench [T, tau] (N, N m), eq. (63); 4-tuples."""
    return inverse_mixer(nominal[0], nominal[1], nominal[2], nominal[3], vehicle)
