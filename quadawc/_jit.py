"""The one place where quadawc's numerical functions are compiled.

Every physics, control and guidance function of quadawc is written once, as plain
Python over NumPy arrays and floats, in the subset of Python that Numba compiles.
:func:`jit` compiles it with ``cache=True``; with the environment variable
``NUMBA_DISABLE_JIT=1`` Numba leaves the functions as they are, and the same code runs
as pure Python (the tests run both and compare them).

``error_model="numpy"`` makes a division by zero give ``inf``/``nan`` instead of raising,
so that a diverging flight ends with the termination ``diverged`` rather than an
exception from inside the kernel.

``fastmath={"contract"}`` lets the compiler fuse a multiply and an add into one FMA
instruction (one rounding instead of two). No other fast-math flag is set: NaN and
infinity keep their meaning (divergence is detected by them), and the order of operations
is the source's; with "arcp", "nsz" or "reassoc" the two strategy families' kernels would
round the same unsaturated flight differently, and every strategy would no longer
reproduce it bit for bit, as tests/test_strategies.py requires. Results differ from the
pure-Python execution, and between compiled callers of the same function, by rounding only.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

__all__ = ["jit", "inline_jit", "CACHE_DIR"]


def _cache_dir() -> Path:
    """A compile-cache folder keyed by the hash of quadawc's own source.

    Numba checks only the source file of the cached function itself; a kernel that
    inlines functions from other files would otherwise reuse stale machine code after
    those files change. Keying the folder on every source file of the package makes any
    change compile afresh. ``NUMBA_CACHE_DIR``, if set, is the parent folder.
    """
    digest = hashlib.sha256()
    for path in sorted(Path(__file__).parent.rglob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "quadawc", "numba"
    )
    return Path(base) / f"quadawc-{digest.hexdigest()[:16]}"


CACHE_DIR = _cache_dir()
# Read by Numba when each cached function below is decorated.
numba.config.CACHE_DIR = str(CACHE_DIR)


def jit(function):
    """Compile ``function`` with Numba (cached on disk), or return it unchanged when JIT is off.

    Compiled code releases the GIL (``nogil=True``): batches run flights on Python threads.
    """
    return numba.njit(cache=True, error_model="numpy", nogil=True, fastmath={"contract"})(function)


def inline_jit(function):
    """Like :func:`jit`, inlined into its callers at Numba IR level.

    For the small functions of the hot loop (ray tests, mixer, kinematics): a call
    between compiled functions costs several nanoseconds, as much as the work itself.
    """
    return numba.njit(cache=True, error_model="numpy", nogil=True, inline="always", fastmath={"contract"})(function)
