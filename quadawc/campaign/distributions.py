"""Random axes: the distributions an axis may draw from, the checks of their parameters, and one draw.

A random axis over ``fields`` draws each value from its own seeded stream,
``numpy.random.default_rng([seed, 1, stream(fields), i])`` (``i`` the replicate or the run),
and an axis with ``samples`` draws its fixed values from
``numpy.random.default_rng([seed, 2, stream(fields)])``: an axis draws the same values
whatever the other axes are.
"""

from __future__ import annotations

import hashlib
import math
from typing import Any, Callable, Sequence

import numpy as np

from quadawc.campaign.paths import plain
from quadawc.campaign.spec import Axis, SweepError
from quadawc.validate import choice, integer, numbers, vector

__all__ = ["DISTRIBUTIONS", "check_distribution", "draw", "stream"]

#: Random distributions an axis may draw from, with their parameters.
DISTRIBUTIONS = {
    "uniform": ("low", "high"),
    "normal": ("mean", "std", "low", "high"),
    "choice": ("values", "weights"),
    "randint": ("low", "high"),
    "direction_xy": ("azimuth_deg",),
    "direction_3d": (),
}
_REQUIRED = {"uniform": ("low", "high"), "normal": ("mean", "std"), "choice": ("values",),
             "randint": ("low", "high"), "direction_xy": (), "direction_3d": ()}


def stream(fields: Sequence[str]) -> int:
    """The number of the random stream of an axis over ``fields``: a hash of their paths."""
    return int.from_bytes(hashlib.blake2b("|".join(fields).encode(), digest_size=4).digest(), "little")


# Each check takes the parameters and ``at(key)``, the parameter's name in messages.

def _same_shape(arrays: dict, at: Callable[[str], str]) -> None:
    """Refuse parameters (name -> array) of which two are vectors of different lengths (a number goes with any)."""
    shaped = {key: a.shape for key, a in arrays.items() if a.ndim}
    if len(set(shaped.values())) > 1:
        last = list(shaped)[-1]
        given = ", ".join(f"{key} has {'x'.join(map(str, shape))}" for key, shape in shaped.items())
        raise SweepError(f"{at(last)}: expected a number or as many values as the other parameters ({given})")


def _check_uniform(p: dict, at: Callable[[str], str]) -> None:
    low, high = numbers(at("low"), p["low"], error=SweepError), numbers(at("high"), p["high"], error=SweepError)
    _same_shape({"low": low, "high": high}, at)
    if np.any(low > high):
        raise SweepError(f"{at('high')}: must be >= low, got low={p['low']!r}, high={p['high']!r}")
    with np.errstate(over="ignore"):
        if not np.all(np.isfinite(high - low)):
            raise SweepError(f"{at('high')}: high - low must be a finite number, got low={p['low']!r}, "
                             f"high={p['high']!r}")


def _check_normal(p: dict, at: Callable[[str], str]) -> None:
    mean, std = numbers(at("mean"), p["mean"], error=SweepError), numbers(at("std"), p["std"], error=SweepError)
    if np.any(std < 0):
        raise SweepError(f"{at('std')}: must be >= 0, got {p['std']!r}")
    bounds = {key: numbers(at(key), p[key], error=SweepError) for key in ("low", "high") if key in p}
    _same_shape({"mean": mean, "std": std, **bounds}, at)
    if len(bounds) == 2 and np.any(bounds["low"] > bounds["high"]):
        raise SweepError(f"{at('high')}: must be >= low")


def _check_randint(p: dict, at: Callable[[str], str]) -> None:
    low, high = (integer(at(key), p[key], error=SweepError) for key in ("low", "high"))
    if low > high:
        raise SweepError(f"{at('high')}: must be >= low")


def _check_choice(p: dict, at: Callable[[str], str]) -> None:
    values = p["values"]
    if not isinstance(values, list) or not values:
        raise SweepError(f"{at('values')}: expected a non-empty array, got {values!r}")
    if "weights" in p:
        weights = vector(at("weights"), p["weights"], len(values), error=SweepError)
        if any(w < 0 for w in weights) or max(weights) <= 0:
            raise SweepError(f"{at('weights')}: expected {len(values)} numbers >= 0 with a positive sum, "
                             f"got {p['weights']!r}")


def _check_direction_xy(p: dict, at: Callable[[str], str]) -> None:
    if "azimuth_deg" in p:
        low, high = vector(at("azimuth_deg"), p["azimuth_deg"], 2, error=SweepError)
        if low > high:
            raise SweepError(f"{at('azimuth_deg')}: expected [low, high] in degrees, got {p['azimuth_deg']!r}")


_CHECKS = {"uniform": _check_uniform, "normal": _check_normal, "randint": _check_randint, "choice": _check_choice,
           "direction_xy": _check_direction_xy}


def check_distribution(name: Any, params: dict, where: str, source: str, n_fields: int) -> None:
    """Refuse an unknown distribution, a missing or invalid parameter, or several fields for one value.

    Parameters
    ----------
    name : str
        The axis's ``distribution``.
    params : dict
        The axis's distribution parameters.
    where, source : str
        The axis and the spec file, for messages.
    n_fields : int
        How many fields the axis varies together.

    Raises
    ------
    SweepError
        Naming the spec file, the axis and the parameter.
    """
    choice(f"{source}: {where}.distribution", name, DISTRIBUTIONS, error=SweepError)
    for key in _REQUIRED[name]:
        if key not in params:
            raise SweepError.at(source, where, f"distribution {name!r} needs {key!r}")
    if n_fields > 1 and name != "choice":
        raise SweepError.at(source, where, "several fields vary together only with values = [...] or distribution "
                                           "'choice'")
    check = _CHECKS.get(name)
    if check is not None:
        check(params, lambda key: f"{source}: {where}.{key}")


def draw(axis: Axis, rng: np.random.Generator) -> tuple[Any, dict]:
    """One value of a random axis, and extra columns (the azimuth of a direction)."""
    p = axis.parameters
    name = axis.distribution
    if name == "uniform":
        return plain(rng.uniform(np.asarray(p["low"], float), np.asarray(p["high"], float))), {}
    if name == "normal":
        mean, std = np.asarray(p["mean"], float), np.asarray(p["std"], float)
        low = np.asarray(p.get("low", -np.inf), float)
        high = np.asarray(p.get("high", np.inf), float)
        for _ in range(10_000):  # truncated normal by rejection
            value = rng.normal(mean, std)
            if np.all(value >= low) and np.all(value <= high):
                return plain(value), {}
        raise ValueError(f"{axis.where}: the normal distribution almost never falls within [low, high]")
    if name == "randint":
        return int(rng.integers(p["low"], p["high"], endpoint=True)), {}
    if name == "choice":
        weights = p.get("weights")
        probabilities = None
        if weights is not None:  # scaled by the largest first: weights of 1e308 have a sum of inf
            scaled = np.asarray(weights, float) / float(max(weights))
            probabilities = scaled / scaled.sum()
        return plain(p["values"][int(rng.choice(len(p["values"]), p=probabilities))]), {}
    if name == "direction_xy":
        low, high = p.get("azimuth_deg", (0.0, 360.0))
        azimuth = float(rng.uniform(low, high))
        angle = math.radians(azimuth)
        return (math.cos(angle), math.sin(angle), 0.0), {f"{axis.fields[0]}:azimuth_deg": azimuth}
    if name == "direction_3d":
        while True:
            v = rng.normal(size=3)
            norm = float(np.linalg.norm(v))
            if norm > 1e-12:
                return tuple(float(x) / norm for x in v), {}
    raise AssertionError(name)  # pragma: no cover
