"""quadawc.model.trig against the 64-bit-mantissa long double functions, and lanes against numbers."""

import math

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadawc.model.trig import arctan, sin_cos

LONG = np.longdouble
pytestmark = pytest.mark.skipif(np.finfo(LONG).nmant < 63, reason="needs an 80-bit long double as the reference")


@numba.njit(error_model="numpy")
def _compiled(x, out):
    for i in range(x.shape[0]):
        out[0, i], out[1, i] = sin_cos(x[i])
        out[2, i] = arctan(x[i])


def _ulps(value, reference):
    """|value - reference| in units in the last place of the double nearest the reference."""
    nearest = reference.astype(float)
    return np.abs(value.astype(LONG) - reference) / np.spacing(np.abs(nearest)).astype(LONG)


def _check(x):
    """sin and cos within 2e-16 absolute everywhere and 1.6 ulp away from their zeros; atan within 1 ulp."""
    out = np.empty((3, x.size))
    _compiled(x, out)
    wide = x.astype(LONG)
    for row, reference in ((0, np.sin(wide)), (1, np.cos(wide))):
        assert np.abs(out[row].astype(LONG) - reference).max() <= 2e-16, row
        away = np.abs(reference) >= 1e-9
        assert not away.any() or _ulps(out[row][away], reference[away]).max() <= 1.6, row
    assert _ulps(out[2], np.arctan(wide)).max() <= 1.0
    return out


def test_accurate_on_the_angles_a_flight_takes():
    rng = np.random.default_rng(0)
    x = np.concatenate([np.linspace(-2 * math.pi, 2 * math.pi, 200001), rng.uniform(-50, 50, 200000),
                        rng.normal(0, 1e-3, 10000), rng.uniform(-1e6, 1e6, 20000)])
    _check(x)


def test_accurate_at_the_reductions_seams():
    # The octants' edges k pi/4 and the arctangent's branch points, and the numbers next to them.
    seams = np.concatenate([np.arange(-64, 65) * (math.pi / 4), [0.66, 2.414213562373095, 1.0, -0.66, -2.4142135623730951]])
    x = np.concatenate([seams, np.nextafter(seams, np.inf), np.nextafter(seams, -np.inf)])
    _check(x)


@settings(max_examples=200, deadline=None)
@given(st.floats(min_value=-1e9, max_value=1e9, allow_nan=False))
def test_accurate(x):
    _check(np.array([x]))


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="pure Python's math.sin raises on infinity; compiled, it is NaN")
def test_large_and_special_arguments_as_libm():
    x = np.array([0.0, -0.0, 1.1e9, -3e15, 1e300, math.inf, -math.inf, math.nan, 5e-324, -1e-300])
    out = np.empty((3, x.size))
    _compiled(x, out)
    with np.errstate(invalid="ignore"):
        np.testing.assert_array_equal(out[0], np.sin(x))
        np.testing.assert_array_equal(out[1], np.cos(x))
    assert math.copysign(1.0, out[0, 1]) == -1.0 and math.copysign(1.0, out[2, 1]) == -1.0  # signed zeros kept
    assert out[2, 5] == math.pi / 2 and out[2, 6] == -math.pi / 2 and math.isnan(out[2, 7])


def test_the_pure_python_functions_are_the_compiled_ones():
    # With the JIT off (a process of its own), the same functions run as Python, on the same floats.
    import json
    import os
    import subprocess
    import sys

    values = [0.3, -2.0, 7.5, 1e-5, 3.0, -0.9, 2.5, 100.25]
    code = ("import json; from quadawc.model.trig import sin_cos, arctan; "
            f"print(json.dumps([[sin_cos(v)[0], sin_cos(v)[1], arctan(v)] for v in {values!r}]))")
    child = subprocess.run([sys.executable, "-c", code], env=dict(os.environ, NUMBA_DISABLE_JIT="1"),
                           capture_output=True, text=True, timeout=300, check=True)
    python = np.array(json.loads(child.stdout.strip().splitlines()[-1])).T
    out = np.empty((3, len(values)))
    _compiled(np.array(values), out)
    np.testing.assert_array_equal(out, python)
