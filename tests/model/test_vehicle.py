import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadawc import Vehicle


def test_paper_hover_speed_and_max_thrust_by_hand(vehicle):
    # Section 4: hover needs 574.7 rad/s; 4 k w_max^2 = 4 * 7.5e-6 * 630^2 = 11.907 N.
    assert vehicle.hover_propeller_speed_rad_s == pytest.approx(math.sqrt(1.01 * 9.81 / (4 * 7.5e-6)))
    assert round(vehicle.hover_propeller_speed_rad_s, 1) == 574.7
    assert vehicle.max_thrust_n == pytest.approx(11.907)
    assert vehicle.max_propeller_thrust_n * 0.6719 == pytest.approx(2.0001, abs=1e-4)  # the paper's gust, N


def test_mixer_is_eq_7(vehicle):
    w2 = np.array([1.0e5, 2.0e5, 3.0e5, 4.0e5])
    k, l, b = 7.5e-6, 0.1185, 1.4e-7
    expected = [
        k * w2.sum(),
        k * l * (w2[0] - w2[1] - w2[2] + w2[3]),
        k * l * (w2[0] + w2[1] - w2[2] - w2[3]),
        b * (w2[0] - w2[1] + w2[2] - w2[3]),
    ]
    np.testing.assert_allclose(vehicle.mixer @ w2, expected, rtol=1e-14, atol=1e-14)


@given(st.lists(st.floats(-1e6, 1e6), min_size=4, max_size=4))
@settings(max_examples=200, deadline=None)
def test_mixer_round_trip(values):
    vehicle = Vehicle()
    q = np.array(values)
    np.testing.assert_allclose(vehicle.inverse_mixer @ (vehicle.mixer @ q), q, atol=1e-9 * (1 + np.abs(q).max()))
    np.testing.assert_allclose(vehicle.inverse_mixer @ vehicle.mixer, np.eye(4), atol=1e-12)


@pytest.mark.parametrize(
    "field", ["mass_kg", "arm_length_m", "thrust_coefficient", "drag_coefficient", "max_propeller_speed_rad_s",
              "gravity_m_s2", "radius_m"]
)
@pytest.mark.parametrize("value", [0.0, -1.0, float("nan")])
def test_non_positive_parameters_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        Vehicle(**{field: value})


def test_non_positive_inertia_names_the_field():
    with pytest.raises(ValueError, match="inertia_kg_m2"):
        Vehicle(inertia_kg_m2=(0.1, -0.1, 0.1))
    with pytest.raises(ValueError, match="inertia_kg_m2"):
        Vehicle(inertia_kg_m2=(0.1, 0.1))


def test_vehicle_is_frozen(vehicle):
    with pytest.raises(dataclasses.FrozenInstanceError):
        vehicle.mass_kg = 2.0  # type: ignore[misc]
    heavier = dataclasses.replace(vehicle, mass_kg=2.02)
    assert heavier.hover_propeller_speed_rad_s == pytest.approx(vehicle.hover_propeller_speed_rad_s * math.sqrt(2))
