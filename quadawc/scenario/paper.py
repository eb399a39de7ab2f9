"""Ready-made scenarios, above all the paper's (Section 4)."""

from __future__ import annotations

from quadawc.scenario.scenario import Gains, Guidance, Scenario, Simulation, paper_case
from quadawc.model.sensor import Sensor
from quadawc.model.vehicle import Vehicle
from quadawc.model.wind import RectangularGust
from quadawc.model.world import Box, Cylinder, Sphere

__all__ = ["paper", "paper_obstacles", "PAPER_PATH_LENGTHS_M", "PAPER_LAYOUTS"]

#: Table 1 of the paper: distance travelled (m) per case.
PAPER_PATH_LENGTHS_M = {1: 6.5729, 2: 14.9379, 3: 7.9182}

#: Fraction of one propeller's maximum thrust k w_max^2 in the paper's gust.
PAPER_GUST_FRACTION = 0.6719


def paper_obstacles(layout: str = "default"):
    """Obstacle layouts for the paper's mission (start [-0.2, 2, 3], destination [4, 0, 1.1]).

    The paper shows its obstacles only in Figure 6, which the text does not describe.
    ``"default"`` was chosen from what the paper says, before any run: solids standing
    between start and destination, so that the straight line is blocked and the vehicle
    must go round them. The other layouts are equally plausible readings used for the
    sensitivity study (``quadawc paper --layouts``).
    """
    if layout not in PAPER_LAYOUTS:
        raise ValueError(f"layout: expected one of {', '.join(PAPER_LAYOUTS)}, got {layout!r}")
    return PAPER_LAYOUTS[layout]


# The straight line from start to destination, in the horizontal plane.
_START_XY = (-0.2, 2.0)
_GOAL_XY = (4.0, 0.0)


def _on_line(fraction: float, offset: float = 0.0) -> tuple[float, float]:
    """Point at ``fraction`` of the start-destination line (xy), moved ``offset`` m to its left."""
    dx, dy = _GOAL_XY[0] - _START_XY[0], _GOAL_XY[1] - _START_XY[1]
    length = (dx * dx + dy * dy) ** 0.5
    # Rounded to the micrometre so that the layout reads the same in a TOML file.
    return (
        round(_START_XY[0] + fraction * dx - offset * dy / length, 6),
        round(_START_XY[1] + fraction * dy + offset * dx / length, 6),
    )


# Pillars span z in [0, 5] m (k down): both the start's and the destination's heights.
_Z = (0.0, 5.0)
PAPER_LAYOUTS = {
    # Two pillars standing on the straight line at 2/5 and 3/5 of its length. Their
    # surfaces are more than the outer ellipsoid's largest semi-axis (1.65 m) from the start
    # and the destination, so that the potential field acts only in between.
    "default": (
        Cylinder(center_m=_on_line(0.4), radius_m=0.3, z_range_m=_Z),
        Cylinder(center_m=_on_line(0.6), radius_m=0.3, z_range_m=_Z),
    ),
    # One wider pillar at the middle of the line.
    "single-pillar": (Cylinder(center_m=_on_line(0.5), radius_m=0.45, z_range_m=_Z),),
    # A wall (box) across the middle of the line.
    "wall": (Box(center_m=(*_on_line(0.5), 2.0), size_m=(0.3, 1.4, 4.0)),),
    # Two pillars staggered either side of the line.
    "staggered": (
        Cylinder(center_m=_on_line(0.4, 0.35), radius_m=0.3, z_range_m=_Z),
        Cylinder(center_m=_on_line(0.6, -0.35), radius_m=0.3, z_range_m=_Z),
    ),
    # A sphere on the line and a pillar beside it.
    "sphere-and-pillar": (
        Sphere(center_m=(*_on_line(0.45), 2.2), radius_m=0.45),
        Cylinder(center_m=_on_line(0.6, 0.6), radius_m=0.3, z_range_m=_Z),
    ),
}


def paper(case: int = 3, *, layout: str = "default", duration_s: float = 15.0) -> Scenario:
    """The paper's scenario, Section 4, for Case 1 (no saturation), 2 (saturation, no AWC) or 3 (AWC).

    Vehicle, gains (K_omega = 0.8915 I, K_W = 0.9019, K_a = 7 I, K_A = 1, K_Gamma = 4 I,
    K_U = K_V = 2), guidance, start [-0.2, 2, 3] m, destination [4, 0, 1.1] m, the gust of
    0.6719 k w_max^2 (about 2.0 N) along +j from 1 s to 3 s, and 15 s are the paper's.
    The obstacles, the sensor and the numerical settings are quadawc's choices (see
    :func:`paper_obstacles` and the README).
    """
    chosen = paper_case(case)
    vehicle = Vehicle()
    gust = RectangularGust(
        magnitude_n=PAPER_GUST_FRACTION * vehicle.max_propeller_thrust_n,
        direction=(0.0, 1.0, 0.0),
        start_s=1.0,
        end_s=3.0,
    )
    return Scenario(
        name=f"paper-case{case}" + ("" if layout == "default" else f"-{layout}"),
        vehicle=vehicle,
        gains=Gains(),
        guidance=Guidance(),
        sensor=Sensor(),
        obstacles=paper_obstacles(layout),
        wind=(gust,),
        start_m=(-0.2, 2.0, 3.0),
        destination_m=(4.0, 0.0, 1.1),
        saturation=chosen.saturation,
        strategy=chosen.strategy,
        simulation=Simulation(duration_s=duration_s),
    )
