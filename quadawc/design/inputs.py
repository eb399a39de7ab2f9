"""The gains a design is given, in canonical form, or a :class:`~quadawc.design.sdp.DesignError`.

A gain is accepted as a scalar, as the diagonal's entries, or as a matrix, and must be finite.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from quadawc.design.sdp import DesignError, InfeasibleDesignError

__all__ = ["finite", "gain_matrix", "awc_diagonal", "scalar"]


def finite(array: np.ndarray, name: str) -> np.ndarray:
    """``array`` if all its entries are finite; else :class:`DesignError` naming ``name``."""
    if not np.all(np.isfinite(array)):
        raise DesignError(f"{name}: must be finite, got {array.tolist()!r}")
    return array


def gain_matrix(value: Any, name: str) -> np.ndarray:
    """A 3 x 3 gain from a scalar (times I), 3 diagonal entries or a 3 x 3 matrix."""
    a = np.asarray(value, dtype=float)
    if a.ndim == 0:
        a = float(a) * np.eye(3)
    elif a.shape == (3,):
        a = np.diag(a)
    elif a.shape != (3, 3):
        raise DesignError(
            f"{name}: expected a scalar, 3 diagonal entries or a 3x3 matrix, got shape {a.shape}"
        )
    return finite(a, name)


def awc_diagonal(value: Any, name: str) -> np.ndarray:
    """The 3 diagonal entries of an AWC gain K_a = Y V^-1 (Y, V diagonal) from a scalar, 3 entries or a diagonal 3 x 3.

    A non-diagonal K_a is outside the family of LMI (20): :class:`InfeasibleDesignError`.
    """
    a = np.asarray(value, dtype=float)
    if a.shape == (3, 3):
        if np.max(np.abs(a - np.diag(np.diag(a)))) > 0.0:
            raise InfeasibleDesignError(
                f"{name}: the LMI gives K_a = Y V^-1 with Y, V diagonal; "
                "a non-diagonal K_a is outside its family"
            )
        a = np.diag(a)
    elif a.ndim == 0:
        a = np.full(3, float(a))
    elif a.shape != (3,):
        raise DesignError(
            f"{name}: expected a scalar, 3 diagonal entries or a diagonal 3x3 matrix, got shape {a.shape}"
        )
    return finite(a.copy(), name)


def scalar(value: Any, name: str) -> float:
    """A finite scalar gain as a float."""
    a = np.asarray(value, dtype=float)
    if a.size != 1:
        raise DesignError(f"{name}: expected a scalar, got shape {a.shape}")
    return float(finite(a.reshape(()), name))
