"""The one place where quadawc's numerical functions are compiled.

Every physics, control and guidance function of quadawc is written once, as plain
Python over NumPy arrays and floats, in the subset of Python that Numba compiles.
:func:`jit` compiles it with ``cache=True``; with the environment variable
``NUMBA_DISABLE_JIT=1`` Numba leaves the functions as they are, and the same code runs
as pure Python (the tests run both and compare them).

``error_model="numpy"`` makes a division by zero give ``inf``/``nan`` instead of raising,
so that a diverging flight ends with the termination ``diverged`` rather than an
exception from inside the kernel.

No fast-math flag is set, not even "contract" (fusing a multiply and an add into one
FMA): LLVM decides contraction per final function, after inlining, so the same source
rounded differently in different callers, in each copy of an unrolled loop, and in the
SIMD lanes of :mod:`quadawc.sim.lanes` against the flight alone. Without it every
operation rounds as written, in the source's order; NaN and infinity keep their meaning
(divergence is detected by them). So a flight gives the same bits in every compiled
caller: alone, in a batch, in pieces, in lanes. It differs from the pure-Python
execution by rounding only (libm, NumPy's reductions).

Compiling the kernel, Numba spends much of its time copying the IR of the functions it
inlines (``inline_jit``): it deep-copies each block of a callee on its own, and with each
block the callee's whole scope, all its variables. :func:`_copy_inlined_blocks_once`
makes those copies share one memo per callee, so that the scope and each variable are
copied once; the IR, and so the machine code, is the same (benchmarks/README.md has the
measurements).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

__all__ = ["jit", "inline_jit", "by_vehicle", "by_lanes", "CACHE_DIR", "SOURCE_DIGEST"]


def _source_digest() -> str:
    """16 hexadecimal digits of the SHA-256 of every source file of the package (names and contents)."""
    digest = hashlib.sha256()
    for path in sorted(Path(__file__).parent.rglob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _cache_dir(source_digest: str) -> Path:
    """A compile-cache folder keyed by the hash of quadawc's own source.

    Numba checks only the source file of the cached function itself; a kernel that
    inlines functions from other files would otherwise reuse stale machine code after
    those files change. Keying the folder on every source file of the package makes any
    change compile afresh. ``NUMBA_CACHE_DIR``, if set, is the parent folder.
    """
    base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "quadawc", "numba"
    )
    return Path(base) / f"quadawc-{source_digest}"


#: The hash of the source this process imported (:func:`_source_digest`), which keys :data:`CACHE_DIR`.
SOURCE_DIGEST = _source_digest()
CACHE_DIR = _cache_dir(SOURCE_DIGEST)
# Read by Numba when each cached function below is decorated.
numba.config.CACHE_DIR = str(CACHE_DIR)


def jit(function):
    """Compile ``function`` with Numba (cached on disk), or return it unchanged when JIT is off.

    Compiled code releases the GIL (``nogil=True``): batches run flights on Python threads.
    """
    return numba.njit(cache=True, error_model="numpy", nogil=True)(function)


def inline_jit(function):
    """Like :func:`jit`, inlined into its callers at Numba IR level.

    For the small functions of the hot loop (ray tests, mixer, kinematics): a call
    between compiled functions costs several nanoseconds, as much as the work itself, and
    an array that crosses a compiled call is reference counted at each call. Numba types
    and lowers such a function anew at each call site, which is most of the kernel's
    compile time. A pure function of scalars and tuples compiled with :func:`jit` instead
    is still inlined, by LLVM once the kernel is linked, into other machine code: the
    same rounding (no FMA contraction, :mod:`quadawc._jit`), but not always the same speed
    (benchmarks/README.md).
    """
    return numba.njit(cache=True, error_model="numpy", nogil=True, inline="always")(function)


def by_vehicle(quad, rotors, *, inline: bool = True):
    """One function with two bodies, chosen by the type of its argument ``vehicle``.

    ``quad`` (compiled with :func:`jit` or :func:`inline_jit`) runs for the paper's quad-X,
    :class:`quadawc.model.vehicle.VehicleParams`; ``rotors``, with the same parameter names,
    for any rotor layout, :class:`quadawc.model.vehicle.RotorParams` (a named tuple whose
    class has ``multirotor = True``). Compiled, the type picks the body when the caller is
    typed, so a quad-X flight compiles exactly the code it compiled before layouts existed,
    and an inlined body stays inlined; with the JIT off, the argument's class picks it at
    run time. ``inline=False`` compiles the chosen inlined body as a function of its own,
    which LLVM inlines: Numba's typed inlining of an overload costs compile time at every
    call site. Only where the body takes scalars and tuples: an array argument would be
    reference counted at each call.
    """
    import inspect

    from numba.extending import overload

    bodies = (getattr(quad, "py_func", quad), getattr(rotors, "py_func", rotors))
    names = list(inspect.signature(bodies[0]).parameters)
    if list(inspect.signature(bodies[1]).parameters) != names or "vehicle" not in names:
        raise TypeError(f"by_vehicle: {bodies[0].__name__} and {bodies[1].__name__} need the same parameters, "
                        "one of them 'vehicle'")
    arguments = ", ".join(names)
    namespace = {"_quad": quad, "_rotors": rotors, "_quad_py": bodies[0], "_rotors_py": bodies[1]}
    exec(f"def dispatch({arguments}):\n"  # noqa: S102 - fixed source built from a signature
         f"    return (_rotors if getattr(type(vehicle), 'multirotor', False) else _quad)({arguments})\n"
         f"def py_dispatch({arguments}):\n"
         f"    return (_rotors_py if getattr(type(vehicle), 'multirotor', False) else _quad_py)({arguments})\n"
         f"def call_quad({arguments}):\n    return _quad({arguments})\n"
         f"def call_rotors({arguments}):\n    return _rotors({arguments})\n", namespace)
    dispatch = namespace["dispatch"]
    for function in (dispatch, namespace["py_dispatch"]):
        function.__name__ = function.__qualname__ = bodies[0].__name__.lstrip("_").removesuffix("_quad")
        function.__module__ = bodies[0].__module__
        function.__doc__ = bodies[0].__doc__
    dispatch.py_func = namespace["py_dispatch"]  # plain Python, as a compiled function's py_func
    dispatch.quad, dispatch.rotors = quad, rotors  # the two bodies, e.g. to compile one ahead of need
    if numba.config.DISABLE_JIT:
        return dispatch

    def implementation(function, body):
        # An inlined body is inlined as it was (or, with inline=False, compiled on its own); a compiled one is called.
        inlined = getattr(function, "targetoptions", {}).get("inline") == "always"
        return body if inlined else namespace["call_quad" if function is quad else "call_rotors"]

    if not inline:
        def typing_never(*types_):
            instance = getattr(types_[names.index("vehicle")], "instance_class", None)
            return bodies[1] if getattr(instance, "multirotor", False) else bodies[0]

        namespace["_typing"] = typing_never
        exec(f"def typing({arguments}):\n    return _typing({arguments})\n", namespace)  # noqa: S102
        overload(dispatch, jit_options={"error_model": "numpy", "nogil": True},
                 inline="never")(namespace["typing"])
        return dispatch

    def typing(*types_):
        vehicle_type = types_[names.index("vehicle")]
        instance = getattr(vehicle_type, "instance_class", None)
        if getattr(instance, "multirotor", False):
            return implementation(rotors, bodies[1])
        return implementation(quad, bodies[0])

    namespace["_typing"] = typing
    exec(f"def typing({arguments}):\n    return _typing({arguments})\n", namespace)  # noqa: S102
    overload(dispatch, jit_options={"error_model": "numpy"}, inline="always")(
        namespace["typing"])
    return dispatch


def by_lanes(scalar, vector):
    """One function with two bodies: ``vector`` where an argument is SIMD lanes, else ``scalar``.

    Lanes (:mod:`quadawc._lanes`) hold four flights' values. A stage function written for
    numbers compiles for lanes as it is, except where it branches on its data: such a
    function gets a second body (``vector``) that computes, lane by lane, exactly what
    ``scalar`` computes, branch-free or with a scalar fall-back. The chosen body is
    compiled as a function of its own, which LLVM inlines: Numba's inlining of an
    overload's branches breaks its SSA pass (``NumbaIRAssumptionWarning``). So, as for
    :func:`by_vehicle` with ``inline=False``, only for functions of scalars and tuples.
    With the JIT off there are no lanes, and this is ``scalar``.
    """
    import inspect

    from numba.extending import overload

    bodies = (getattr(scalar, "py_func", scalar), getattr(vector, "py_func", vector))
    names = list(inspect.signature(bodies[0]).parameters)
    if list(inspect.signature(bodies[1]).parameters) != names:
        raise TypeError(f"by_lanes: {bodies[0].__name__} and {bodies[1].__name__} need the same parameters")
    if numba.config.DISABLE_JIT:
        return scalar
    arguments = ", ".join(names)
    namespace = {"_scalar": scalar}
    exec(f"def dispatch({arguments}):\n    return _scalar({arguments})\n", namespace)  # noqa: S102
    dispatch = namespace["dispatch"]
    dispatch.__name__ = dispatch.__qualname__ = bodies[0].__name__.lstrip("_").removesuffix("_scalar")
    dispatch.__module__ = bodies[0].__module__
    dispatch.__doc__ = bodies[0].__doc__
    dispatch.py_func = bodies[0]
    dispatch.scalar, dispatch.vector = scalar, vector

    def typing(*types_):
        from quadawc._lanes import LaneMask, Lanes

        return bodies[1] if any(isinstance(t, (Lanes, LaneMask)) for t in types_) else bodies[0]

    namespace["_typing"] = typing
    exec(f"def typing({arguments}):\n    return _typing({arguments})\n", namespace)  # noqa: S102
    overload(dispatch, jit_options={"error_model": "numpy", "nogil": True},
             inline="never")(namespace["typing"])
    return dispatch


def _copy_inlined_blocks_once() -> None:
    """Make Numba's inliner copy a callee's scope once per copy of its IR, not once per block.

    ``numba.core.inline_closurecall.InlineWorker.inline_ir`` copies a callee's IR with one
    ``copy.deepcopy`` per block; each copies, through the variables, the scope of the whole
    function anew (time quadratic in the callee's size, most of Numba's inlining time on
    the kernel). Here the copies of consecutive blocks of one scope share a memo: the scope
    and every variable are copied once, and the blocks of the copy share them, as the
    blocks of an IR fresh from Numba's frontend do. The statements are copied as before.
    Nothing changes where that module no longer reads ``copy.deepcopy`` (another Numba).
    """
    import copy
    import types

    try:
        from numba.core import inline_closurecall, ir
    except ImportError:  # pragma: no cover - a Numba without this layout
        return
    if getattr(inline_closurecall, "copy", None) is not copy:
        return
    last = {"scope": None, "memo": {}, "copied": set()}

    def deepcopy(value, memo=None):
        if memo is not None or not isinstance(value, ir.Block):
            return copy.deepcopy(value, memo)
        # A block of another scope, or one already copied: the next copy of an IR begins.
        if value.scope is not last["scope"] or id(value) in last["copied"]:
            last["scope"], last["memo"], last["copied"] = value.scope, {}, set()
        last["copied"].add(id(value))
        return copy.deepcopy(value, last["memo"])

    inline_closurecall.copy = types.SimpleNamespace(deepcopy=deepcopy)


_copy_inlined_blocks_once()
