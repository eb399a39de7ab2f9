"""PX4's multicopter controller cascade, ported from PX4/PX4-Autopilot (see ``docs/px4_cascade.md``).

* :mod:`.matrix` -- the quaternion and limit functions of PX4's matrix and math libraries;
* :mod:`.control_math` -- ``ControlMath``: thrust to attitude, tilt limit, ``constrainXY``;
* :mod:`.position` -- ``PositionControl``: position P, velocity PID, thrust limits, anti-windup;
* :mod:`.attitude` -- ``AttitudeControl``: quaternion P control with the yaw weight;
* :mod:`.rate` -- ``RateControl``: rate PID with the integrator frozen by the allocator's saturation;
* :mod:`.params` -- PX4's default parameters and their normalisation to a vehicle;
* :mod:`.cascade` -- :func:`~.cascade.px4_cascade_step`, one control step for the kernel.
"""

from quadawc.control.px4.cascade import (
    Px4CascadeLog,
    Px4Integrators,
    Px4Setpoint,
    initial_integrators,
    px4_cascade_step,
    saturation_flags_from_unallocated,
)
from quadawc.control.px4.params import (
    Px4CascadeParams,
    Px4Normalisation,
    Px4Parameters,
    px4_normalisation,
    px4_normalisation_from_vehicle,
)

__all__ = [
    "Px4CascadeLog",
    "Px4CascadeParams",
    "Px4Integrators",
    "Px4Normalisation",
    "Px4Parameters",
    "Px4Setpoint",
    "initial_integrators",
    "px4_cascade_step",
    "px4_normalisation",
    "px4_normalisation_from_vehicle",
    "saturation_flags_from_unallocated",
]
