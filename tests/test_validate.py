"""The validation layer (quadawc.validate), and the non-finite values it now keeps out of every dataclass."""

import math

import numpy as np
import pytest

from quadawc import Gains, Sensor, Vehicle
from quadawc.validate import boolean, choice, integer, is_number, non_negative, number, numbers, positive, string, vector


class SpecError(ValueError):
    pass


def test_numbers_are_finite_numbers_and_never_booleans():
    assert number("x", 3) == 3.0 and isinstance(number("x", np.float32(2.5)), float)
    assert number("x", math.inf, finite=False) == math.inf
    for bad, message in ((True, "x: expected a number, got True"), ("1", "x: expected a number, got '1'"),
                         (math.nan, "x: expected a number, got nan"), (math.inf, "x: must be finite, got inf")):
        with pytest.raises(ValueError, match=message):
            number("x", bad)
    with pytest.raises(ValueError, match="x: must be > 0, got 0.0"):
        number("x", 0.0, minimum=0.0, strict=True)
    with pytest.raises(SpecError, match="x: must be >= 1, got 0.5"):
        number("x", 0.5, minimum=1.0, error=SpecError)


def test_positive_non_negative_integer_boolean_vector_choice():
    assert positive("m", 2) == 2.0 and non_negative("t", 0) == 0.0 and integer("n", np.int64(4), minimum=1) == 4
    for function, value in ((positive, 0.0), (positive, math.inf), (positive, -1.0), (positive, False),
                            (non_negative, -1e-300), (non_negative, math.inf), (non_negative, math.nan)):
        with pytest.raises(ValueError, match=r"v: must be a (positive number|number >= 0), got"):
            function("v", value)
    with pytest.raises(ValueError, match="n: expected an integer, got 2.0"):
        integer("n", 2.0)
    with pytest.raises(ValueError, match="n: must be an integer >= 1, got 0"):
        integer("n", 0, minimum=1)
    assert boolean("b", False) is False
    with pytest.raises(ValueError, match="b: expected true or false, got 1"):
        boolean("b", 1)
    assert vector("p", [1, 2.5, np.float64(3)], 3) == (1.0, 2.5, 3.0)
    for bad, message in (("abc", "p: expected 3 numbers, got 'abc'"), (5, "p: expected 3 numbers, got 5"),
                         ([1, 2], r"p: expected 3 numbers, got 2: \[1, 2\]"),
                         ([1, 2, math.inf], r"p: expected 3 finite numbers, got \[1, 2, inf\]"),
                         ([1, True, 3], r"p: expected 3 finite numbers")):
        with pytest.raises(ValueError, match=message):
            vector("p", bad, 3)
    assert choice("c", "box", ("box", "propeller")) == "box"
    with pytest.raises(ValueError, match="c: expected one of box, propeller, got 'boxes'"):
        choice("c", "boxes", ("box", "propeller"))


def test_is_number_numbers_and_string():
    assert is_number(1) and is_number(np.float32(2.5)) and is_number(math.inf) and not is_number(True)
    assert not is_number(np.bool_(True)) and not is_number("1")
    assert numbers("a", 2).shape == () and numbers("a", [[1, 2.5], [3, 4]]).tolist() == [[1.0, 2.5], [3.0, 4.0]]
    for bad in ([], [1, True], [1, math.inf], "1", [[1, 2], [3]], {"a": 1}):
        with pytest.raises(SpecError, match="a: expected a number or an array of numbers, got"):
            numbers("a", bad, error=SpecError)
    assert string("s", "x") == "x"
    with pytest.raises(ValueError, match="s: expected a string, got 3"):
        string("s", 3)


@pytest.mark.parametrize("build, message", [
    (lambda: Sensor(range_m=math.inf), "range_m: must be a positive number, got inf"),
    (lambda: Sensor(azimuth_resolution_deg=math.inf), "azimuth_resolution_deg: must be a positive number, got inf"),
    (lambda: Sensor(range_noise_std_m=math.inf), "range_noise_std_m: must be a number >= 0, got inf"),
    (lambda: Gains(k_A=math.inf), "k_A: must be a number >= 0, got inf"),
    (lambda: Vehicle(mass_kg=math.nan), "mass_kg: must be a positive number, got nan"),
    (lambda: Vehicle(inertia_kg_m2=(1e-3, 1e-3, math.inf)), "inertia_kg_m2: expected 3 finite numbers"),
])
def test_non_finite_values_are_refused_where_they_were_accepted(build, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        build()


def test_a_rate_limit_may_be_infinite_but_not_nan():
    assert Vehicle(max_propeller_acceleration_rad_s2=math.inf).max_propeller_acceleration_rad_s2 == math.inf
    with pytest.raises(ValueError, match="max_propeller_acceleration_rad_s2: expected a number, got nan"):
        Vehicle(max_propeller_acceleration_rad_s2=math.nan)
