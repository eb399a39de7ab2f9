"""quadawc: guidance and control of quadrotors whose propellers saturate.

The public API: :class:`Vehicle` and its :func:`preset` s, :class:`Scenario` and its parts,
:func:`simulate` and :func:`simulate_batch`, :class:`Flight` (a flight step by step),
:class:`Result`, :class:`Termination`, and the ready-made :mod:`quadawc.scenarios` (the
module :mod:`quadawc.scenario.paper`).
"""

from quadawc.model import dynamics
from quadawc.scenario import paper as scenarios
from quadawc.scenario.scenario import Gains, Guidance, Scenario, Simulation
from quadawc.model.sensor import Sensor
from quadawc.sim.runner import simulate, simulate_batch
from quadawc.sim.stepper import Flight
from quadawc.sim.layout import COLUMNS, METRICS, Termination
from quadawc.sim.result import Result
from quadawc.model.vehicle import Vehicle
from quadawc.model.presets import preset
from quadawc.model.wind import ConstantWind, DrydenTurbulence, OneMinusCosineGust, RectangularGust
from quadawc.model.world import Box, Cylinder, Sphere

__version__ = "0.1.0"

__all__ = [
    "Vehicle",
    "preset",
    "Scenario",
    "Gains",
    "Guidance",
    "Simulation",
    "Sensor",
    "Sphere",
    "Box",
    "Cylinder",
    "ConstantWind",
    "RectangularGust",
    "OneMinusCosineGust",
    "DrydenTurbulence",
    "simulate",
    "simulate_batch",
    "Flight",
    "METRICS",
    "Result",
    "Termination",
    "COLUMNS",
    "dynamics",
    "scenarios",
]
