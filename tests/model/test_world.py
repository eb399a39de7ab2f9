import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadawc import Box, Cylinder, Sphere
from quadawc.model.world import encode_world, ray_distance, signed_distance, world_clearance


def cast(obstacle, origin, direction):
    d = np.asarray(direction, float)
    d = d / np.linalg.norm(d)
    return ray_distance(*map(float, origin), *d, encode_world([obstacle]))


def test_ray_casts_by_hand():
    assert cast(Sphere((5, 0, 0), 1.0), (0, 0, 0), (1, 0, 0)) == pytest.approx(4.0)
    assert cast(Sphere((5, 0, 0), 1.0), (0, 0, 0), (-1, 0, 0)) == math.inf
    assert cast(Sphere((5, 0.5, 0), 1.0), (0, 0, 0), (1, 0, 0)) == pytest.approx(5 - math.sqrt(0.75))
    assert cast(Box((3, 0, 0), (2, 2, 2)), (0, 0, 0), (1, 0, 0)) == pytest.approx(2.0)
    assert cast(Box((3, 0, 0), (2, 2, 2)), (0, 0, 0), (1, 0.25, 0)) == pytest.approx(2 * math.sqrt(1 + 1 / 16))
    assert cast(Box((3, 0, 0), (2, 2, 2)), (0, 0, 0), (0, 1, 0)) == math.inf
    cylinder = Cylinder((3, 0), 0.5, (-1.0, 1.0))
    assert cast(cylinder, (0, 0, 0), (1, 0, 0)) == pytest.approx(2.5)
    assert cast(cylinder, (0, 0, -1.0001), (1, 0, 0)) == math.inf  # passes above it
    assert cast(cylinder, (3, 0, -4), (0, 0, 1)) == pytest.approx(3.0)  # hits the top cap from above
    assert cast(cylinder, (3.3, 0, 5), (0, 0, -1)) == pytest.approx(4.0)  # the bottom cap


def test_signed_distances_by_hand():
    sphere = encode_world([Sphere((3, 4, 0), 1.0)])
    assert signed_distance(0.0, 0, 0, sphere, 0) == pytest.approx(4.0)
    assert signed_distance(3.0, 4, 0, sphere, 0) == pytest.approx(-1.0)
    box = encode_world([Box((0, 0, 0), (2, 4, 6))])
    assert signed_distance(3.0, 0, 0, box, 0) == pytest.approx(2.0)
    assert signed_distance(2.0, 3.0, 0, box, 0) == pytest.approx(math.sqrt(2))
    assert signed_distance(0.0, 0, 0, box, 0) == pytest.approx(-1.0)
    cylinder = encode_world([Cylinder((0, 0), 1.0, (0.0, 2.0))])
    assert signed_distance(3.0, 0, 1, cylinder, 0) == pytest.approx(2.0)
    assert signed_distance(0.0, 0, -0.5, cylinder, 0) == pytest.approx(0.5)
    assert signed_distance(0.5, 0, 1.0, cylinder, 0) == pytest.approx(-0.5)
    assert world_clearance(0.0, 0.0, 0.0, encode_world([])) == math.inf


def test_obstacle_validation_names_the_field():
    with pytest.raises(ValueError, match="radius_m"):
        Sphere((0, 0, 0), -1.0)
    with pytest.raises(ValueError, match="size_m"):
        Box((0, 0, 0), (1, 0, 1))
    with pytest.raises(ValueError, match="z_range_m"):
        Cylinder((0, 0), 1.0, (2.0, 1.0))
