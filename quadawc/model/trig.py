"""Sine, cosine and arctangent as polynomials: the same bits for a flight alone and in SIMD lanes.

libm's ``sin``, ``cos`` and ``atan`` are calls that SIMD lanes (:mod:`quadawc._lanes`)
would have to make one lane at a time. The closed loop takes the attitude's sines and
cosines at every control step (:func:`quadawc.sim.stages.pose`) and two arctangents
(:func:`quadawc.control.laws.desired_attitude_trig`), so it computes them here, with
the same operations for a number and for lanes: the argument reduced by pi/4 in three
parts (Cody and Waite), and Cephes' minimax polynomials (S. L. Moshier, Cephes Math
Library, ``sin.c`` and ``atan.c``; their coefficients). Every branch is a
:func:`~quadawc._lanes.where`, so a lane computes what the scalar code computes, bit
for bit.

Accuracy (``tests/model/test_trig.py``, against the 64-bit-mantissa ``long double``
functions), for |x| below 2^30: sine and cosine within 2e-16 in absolute terms, and
within 1.6 units in the last place away from their zeros (within 1 for 99 % of the
arguments; libm rounds correctly); the arctangent within 1 unit in the last place.
Larger or non-finite arguments take libm's ``sin`` and ``cos``. Signed zeros and NaN as
libm gives them.
"""

from __future__ import annotations

import math

from quadawc._jit import inline_jit
from quadawc._lanes import WIDTH, all_lanes, floor, lane, where, with_lane

__all__ = ["sin_cos", "arctan"]

_FOPI = 1.27323954473516268615  # 4 / pi
# pi/4 in three parts whose products with an integer below 2^30 are exact (Cephes' DP1-DP3).
_DP1, _DP2, _DP3 = 7.85398125648498535156e-1, 3.77489470793079817668e-8, 2.69515142907905952645e-15
_REDUCED = 1.073741824e9  # 2^30: larger arguments lose the reduction's exactness
_S0, _S1, _S2, _S3, _S4, _S5 = (1.58962301576546568060e-10, -2.50507477628578072866e-8, 2.75573136213857245213e-6,
                                -1.98412698295895385996e-4, 8.33333333332211858878e-3, -1.66666666666666307295e-1)
_C0, _C1, _C2, _C3, _C4, _C5 = (-1.13585365213876817300e-11, 2.08757008419747316778e-9, -2.75573141792967388112e-7,
                                2.48015872888517045348e-5, -1.38888888888730564116e-3, 4.16666666666665929218e-2)
_T3P8 = 2.41421356237309504880  # tan(3 pi / 8)
_PIO2 = 1.57079632679489661923
_MOREBITS = 6.123233995736765886130e-17  # pi/2 - _PIO2
_P0, _P1, _P2, _P3, _P4 = (-8.750608600031904122785e-1, -1.615753718733365076637e1, -7.500855792314704667340e1,
                           -1.228866684490136173410e2, -6.485021904942025371773e1)
_Q0, _Q1, _Q2, _Q3, _Q4 = (2.485846490142306297962e1, 1.650270098316988542046e2, 4.328810604912902668951e2,
                           4.853903996359136964868e2, 1.945506571482613964425e2)


@inline_jit
def _polynomials(a, y):
    """The reduced argument's sine and cosine polynomials, for |x| = ``a`` and its even octant index ``y``."""
    z = ((a - y * _DP1) - y * _DP2) - y * _DP3  # in [-pi/4, pi/4]
    zz = z * z
    sine = z + z * (zz * (((((_S0 * zz + _S1) * zz + _S2) * zz + _S3) * zz + _S4) * zz + _S5))
    cosine = 1.0 - 0.5 * zz + zz * zz * (((((_C0 * zz + _C1) * zz + _C2) * zz + _C3) * zz + _C4) * zz + _C5)
    return sine, cosine


@inline_jit
def sin_cos(x):
    """(sin x, cos x), x in rad: a number, or lanes (see the module's docstring).

    Branch-free where it matters (every choice a select, the same for a number and for
    lanes), so that it inlines into the closed loop as plain arithmetic (a compiled call
    costs the scalar kernel 12-20 %); an argument out of the reduction's range
    (|x| >= 2^30, infinite, NaN) takes libm, lane by lane.
    """
    a = abs(x)
    y = floor(a * _FOPI)  # the octant's index, an integer held as a float
    j = y - 16.0 * floor(y * 0.0625)  # y mod 16, exactly
    odd = j - 2.0 * floor(j * 0.5)
    j = j + odd  # odd octants map to the next even one, whose reduced argument is negative
    y = y + odd
    j = j - 8.0 * floor(j * 0.125)  # 0, 2, 4 or 6
    sine, cosine = _polynomials(a, y)
    quarter = (j == 2.0) | (j == 6.0)  # the octants where sine and cosine swap
    flip = where(j > 3.0, -1.0, 1.0)
    sine, cosine = where(quarter, cosine, sine) * flip, where(quarter, sine, cosine) * flip
    cosine = where(quarter, -cosine, cosine)
    sine = where(x < 0.0, -sine, sine)
    sine = where(x == 0.0, x, sine)  # a signed zero as libm gives it
    reduced = a < _REDUCED
    if not all_lanes(reduced):
        for i in range(WIDTH):
            if not lane(reduced, i):
                sine = with_lane(sine, i, math.sin(lane(x, i)))
                cosine = with_lane(cosine, i, math.cos(lane(x, i)))
    return sine, cosine


@inline_jit
def _rational(reduced, base, extra):
    """base + atan(reduced), Cephes' rational function of the reduced argument."""
    z = reduced * reduced
    z = z * ((((_P0 * z + _P1) * z + _P2) * z + _P3) * z + _P4) / (
        ((((z + _Q0) * z + _Q1) * z + _Q2) * z + _Q3) * z + _Q4)
    return base + (reduced * z + reduced + extra)


@inline_jit
def arctan(x):
    """atan x in (-pi/2, pi/2), of a number or of lanes: Cephes' reduction and rational function.

    The three reductions are one division, whose numerator and denominator are selected:
    -1 / |x| above tan(3 pi / 8), |x| / 1 up to 0.66, (|x| - 1) / (|x| + 1) between.
    """
    a = abs(x)
    big = a > _T3P8
    small = a <= 0.66
    reduced = where(big, -1.0, where(small, a, a - 1.0)) / where(big, a, where(small, 1.0, a + 1.0))
    y = _rational(reduced, where(big, _PIO2, where(small, 0.0, 0.5 * _PIO2)),
                  where(big, _MOREBITS, where(small, 0.0, 0.5 * _MOREBITS)))
    return where(x == 0.0, x, where(x < 0.0, -y, y))
