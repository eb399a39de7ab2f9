"""SIMD lanes for Numba: the float64 values of :data:`WIDTH` flights in one vector register.

A :data:`lanes` value is an LLVM ``<4 x double>``: ``+``, ``-``, ``*``, ``/``, unary ``-``,
``abs``, ``math.sqrt``, ``min`` and ``max`` with lanes or numbers compile to one vector
instruction each, with the same IEEE rounding lane by lane as the scalar instruction (no
fast-math flag, as :func:`quadawc._jit.jit`: no FMA contraction). The stage functions of the closed loop are written once, for numbers; given
lanes and :class:`LaneView` arrays instead of numbers and arrays, Numba compiles the same
code for four flights at a time. That is why flights flown in lanes equal flights flown
alone, bit for bit.

What has no vector instruction is computed lane by lane with the scalar function, so that
it rounds as the scalar code does: ``math.sin``, ``cos``, ``atan``, ``atan2``, ``asin``,
``acos``, ``exp``, ``expm1``, ``log`` (libm calls). Comparisons give a :data:`lane_mask`;
:func:`where` selects by one. A Python ``if`` on lanes or on a mask is refused at compile
time: code that branches on data must say what each lane does (:func:`where`) or run lane
by lane (:func:`lane`, :func:`with_lane`).

Arrays of lanes are ordinary float64 arrays whose last axis holds the :data:`WIDTH` lanes
(shape ``(..., WIDTH)``, C-contiguous); :func:`view` makes the :class:`LaneView` of one
that indexes like the scalar array (``v[i]``, ``v[i, j]``, ``v.shape``).
"""

from __future__ import annotations

import math
import operator

import numpy as np
from llvmlite import ir
import numba
from numba import types
from numba.core import cgutils, typing
from numba.core.typeconv import Conversion
from numba.core.typing.templates import AbstractTemplate, infer_global, signature
from numba.extending import (intrinsic, lower_builtin, lower_cast, models, overload, overload_attribute,
                             register_model)

__all__ = ["WIDTH", "lanes", "lane_mask", "LaneView", "floor", "splat", "lane", "with_lane", "where", "any_lane",
           "all_lanes", "view", "load", "store", "from_scalars", "keep_alive"]

#: Flights per vector: four float64 fill a 256-bit AVX2 register.
WIDTH = 4

_FLAGS = ()  # no fast-math flag, as quadawc._jit.jit
_VECTOR = ir.VectorType(ir.DoubleType(), WIDTH)
_MASK = ir.VectorType(ir.IntType(1), WIDTH)
_I32 = ir.IntType(32)


class Lanes(types.Type):
    """The Numba type of :data:`WIDTH` float64 lanes."""

    def __init__(self):
        super().__init__(name=f"lanes{WIDTH}")

    def can_convert_from(self, typingctx, other):
        if isinstance(other, (types.Float, types.Integer, types.Boolean)):
            return Conversion.safe
        return None

    def unify(self, typingctx, other):
        if isinstance(other, (types.Float, types.Integer)):
            return self
        return None


class LaneMask(types.Type):
    """The Numba type of :data:`WIDTH` booleans, one per lane (a comparison of lanes)."""

    def __init__(self):
        super().__init__(name=f"lanemask{WIDTH}")

    def can_convert_from(self, typingctx, other):
        if isinstance(other, types.Boolean):
            return Conversion.safe
        return None

    def unify(self, typingctx, other):
        if isinstance(other, types.Boolean):
            return self
        return None


lanes = Lanes()
lane_mask = LaneMask()


@register_model(Lanes)
class _LanesModel(models.PrimitiveModel):
    def __init__(self, dmm, fe_type):
        super().__init__(dmm, fe_type, _VECTOR)


@register_model(LaneMask)
class _MaskModel(models.PrimitiveModel):
    def __init__(self, dmm, fe_type):
        super().__init__(dmm, fe_type, _MASK)


def _splat(builder, value, vector_type=_VECTOR):
    first = builder.insert_element(ir.Constant(vector_type, ir.Undefined), value, ir.Constant(_I32, 0))
    return builder.shuffle_vector(first, first, ir.Constant(ir.VectorType(_I32, WIDTH), [0] * WIDTH))


def _as_vector(context, builder, ty, value):
    if isinstance(ty, Lanes):
        return value
    return _splat(builder, context.cast(builder, value, ty, types.float64))


@lower_cast(types.Float, Lanes)
@lower_cast(types.Integer, Lanes)
@lower_cast(types.Boolean, Lanes)
def _number_to_lanes(context, builder, fromty, toty, value):
    return _as_vector(context, builder, fromty, value)


@lower_cast(types.Boolean, LaneMask)
def _bool_to_mask(context, builder, fromty, toty, value):
    return _splat(builder, value, _MASK)


def _is_operand(ty):
    return isinstance(ty, (Lanes, types.Float, types.Integer))


def _lanes_binary(function, result, combine):
    """Type and lower ``function(a, b)`` for lanes with lanes or numbers: ``combine(builder, a, b)`` of two vectors."""
    @infer_global(function)
    class _Typing(AbstractTemplate):
        def generic(self, args, kws):
            if len(args) == 2 and any(isinstance(a, Lanes) for a in args) and all(_is_operand(a) for a in args):
                return signature(result, *args)
            return None

    def lower(context, builder, sig, args):
        return combine(builder, _as_vector(context, builder, sig.args[0], args[0]),
                       _as_vector(context, builder, sig.args[1], args[1]))

    for operand_types in ((Lanes, Lanes), (types.Number, Lanes), (Lanes, types.Number)):
        lower_builtin(function, *operand_types)(lower)


def _binary(op, method):
    _lanes_binary(op, lanes, lambda builder, left, right: getattr(builder, method)(left, right, flags=_FLAGS))


for _op, _iop, _method in ((operator.add, operator.iadd, "fadd"), (operator.sub, operator.isub, "fsub"),
                           (operator.mul, operator.imul, "fmul"), (operator.truediv, operator.itruediv, "fdiv")):
    _binary(_op, _method)
    _binary(_iop, _method)


@infer_global(operator.pow)
class _PowerTyping(AbstractTemplate):
    def generic(self, args, kws):
        if len(args) == 2 and isinstance(args[0], Lanes) and isinstance(args[1], types.IntegerLiteral):
            return signature(lanes, *args)
        return None


@lower_builtin(operator.pow, Lanes, types.IntegerLiteral)
def _power(context, builder, sig, args):
    # x ** n for a constant n >= 0 as Numba's scalar static power: the same products, in the same order.
    exponent = sig.args[1].literal_value
    if exponent < 0:
        raise NotImplementedError("lanes ** a negative power")
    result, value = _splat(builder, ir.Constant(ir.DoubleType(), 1.0)), args[0]
    while exponent:
        if exponent & 1:
            result = builder.fmul(result, value, flags=_FLAGS)
        exponent >>= 1
        value = builder.fmul(value, value, flags=_FLAGS)
    return result


def _compare(op, predicate):
    if predicate == "!=":  # as Numba's scalar !=: true for NaN
        _lanes_binary(op, lane_mask, lambda builder, left, right: builder.fcmp_unordered(predicate, left, right))
    else:
        _lanes_binary(op, lane_mask, lambda builder, left, right: builder.fcmp_ordered(predicate, left, right))


for _op, _predicate in ((operator.lt, "<"), (operator.le, "<="), (operator.gt, ">"), (operator.ge, ">="),
                        (operator.eq, "=="), (operator.ne, "!=")):
    _compare(_op, _predicate)


def _mask_logic(op, method):
    @infer_global(op)
    class _Typing(AbstractTemplate):
        def generic(self, args, kws):
            if (len(args) == 2 and any(isinstance(a, LaneMask) for a in args)
                    and all(isinstance(a, (LaneMask, types.Boolean)) for a in args)):
                return signature(lane_mask, lane_mask, lane_mask)
            return None

    @lower_builtin(op, LaneMask, LaneMask)
    def lower(context, builder, sig, args):
        return getattr(builder, method)(args[0], args[1])


_mask_logic(operator.or_, "or_")
_mask_logic(operator.and_, "and_")


@infer_global(operator.invert)
class _InvertTyping(AbstractTemplate):
    def generic(self, args, kws):
        if len(args) == 1 and isinstance(args[0], LaneMask):
            return signature(lane_mask, lane_mask)
        return None


@lower_builtin(operator.invert, LaneMask)
def _invert(context, builder, sig, args):
    return builder.not_(args[0])


def _unary_typing(function, result=None):
    @infer_global(function)
    class _Typing(AbstractTemplate):
        def generic(self, args, kws):
            if len(args) == 1 and isinstance(args[0], Lanes):
                return signature(result or lanes, lanes)
            return None


_unary_typing(operator.neg)
_unary_typing(operator.pos)
_unary_typing(abs)
_unary_typing(math.sqrt)


@lower_builtin(operator.neg, Lanes)
def _neg(context, builder, sig, args):
    return builder.fneg(args[0], flags=_FLAGS)


@lower_builtin(operator.pos, Lanes)
def _pos(context, builder, sig, args):
    return args[0]


def _vector_intrinsic(name):
    def lower(context, builder, sig, args):
        function = cgutils.get_or_insert_function(builder.module, ir.FunctionType(_VECTOR, [_VECTOR]), name)
        return builder.call(function, args)
    return lower


lower_builtin(abs, Lanes)(_vector_intrinsic(f"llvm.fabs.v{WIDTH}f64"))
lower_builtin(math.sqrt, Lanes)(_vector_intrinsic(f"llvm.sqrt.v{WIDTH}f64"))


def _lane_by_lane(function, n_args, result=types.float64):
    """``function`` of lanes, computed lane by lane with its scalar implementation (libm)."""
    @infer_global(function)
    class _Typing(AbstractTemplate):
        def generic(self, args, kws):
            if (len(args) == n_args and any(isinstance(a, Lanes) for a in args)
                    and all(_is_operand(a) for a in args)):
                return signature(lane_mask if result is types.boolean else lanes, *args)
            return None

    scalar_sig = typing.signature(result, *([types.float64] * n_args))

    def lower(context, builder, sig, args):
        vectors = [_as_vector(context, builder, ty, value) for ty, value in zip(sig.args, args)]
        scalar = context.get_function(function, scalar_sig)
        out = ir.Constant(_MASK if result is types.boolean else _VECTOR, ir.Undefined)
        for i in range(WIDTH):
            index = ir.Constant(_I32, i)
            value = scalar(builder, [builder.extract_element(v, index) for v in vectors])
            out = builder.insert_element(out, value, index)
        return out

    for operand_types in ([(Lanes,)] if n_args == 1 else [(Lanes, Lanes), (types.Number, Lanes), (Lanes, types.Number)]):
        lower_builtin(function, *operand_types)(lower)


for _function in (math.sin, math.cos, math.tan, math.atan, math.asin, math.acos, math.exp, math.expm1, math.log):
    _lane_by_lane(_function, 1)
_lane_by_lane(math.atan2, 2)


def _classify(function):
    @infer_global(function)
    class _Typing(AbstractTemplate):
        def generic(self, args, kws):
            if len(args) == 1 and isinstance(args[0], Lanes):
                return signature(lane_mask, lanes)
            return None

    @lower_builtin(function, Lanes)
    def lower(context, builder, sig, args):
        value = args[0]
        if function is math.isnan:
            return builder.fcmp_unordered("uno", value, value)
        # x - x is 0 for a finite x, NaN for an infinite or NaN one.
        finite = builder.fcmp_ordered("==", builder.fsub(value, value), ir.Constant(_VECTOR, [0.0] * WIDTH))
        if function is math.isfinite:
            return finite
        return builder.and_(builder.not_(finite), builder.fcmp_ordered("ord", value, value))  # isinf


for _function in (math.isfinite, math.isnan, math.isinf):
    _classify(_function)


def _min_max(function, predicate):
    # Numba's scalar min(a, b) is select(b < a, b, a) and max(a, b) select(b > a, b, a): kept lane by lane.
    _lanes_binary(function, lanes, lambda builder, first, second: builder.select(
        builder.fcmp_ordered(predicate, second, first), second, first))


_min_max(min, "<")
_min_max(max, ">")


def _floor_python(x):
    """The largest integer not above ``x``, as a float (``np.floor``); lane by lane for lanes."""
    return float(math.floor(x)) if math.isfinite(x) else x


@intrinsic
def _floor_compiled(typingctx, x):
    if isinstance(x, Lanes):
        def vector(context, builder, sig, args):
            return _vector_intrinsic(f"llvm.floor.v{WIDTH}f64")(context, builder, sig, args)
        return signature(lanes, x), vector
    if not isinstance(x, (types.Float, types.Integer)):
        return None

    def scalar(context, builder, sig, args):
        value = context.cast(builder, args[0], sig.args[0], types.float64)
        function = cgutils.get_or_insert_function(builder.module, ir.FunctionType(ir.DoubleType(), [ir.DoubleType()]),
                                                  "llvm.floor.f64")
        return builder.call(function, [value])
    return signature(types.float64, x), scalar


@intrinsic
def splat(typingctx, value):
    """Lanes that all hold ``value``."""
    def codegen(context, builder, sig, args):
        return _as_vector(context, builder, sig.args[0], args[0])
    return signature(lanes, value), codegen


@intrinsic
def from_scalars(typingctx, a, b, c, d):
    """Lanes holding ``a``, ``b``, ``c``, ``d`` (lanes 0 to 3)."""
    def codegen(context, builder, sig, args):
        out = ir.Constant(_VECTOR, ir.Undefined)
        for i, (ty, value) in enumerate(zip(sig.args, args)):
            out = builder.insert_element(out, context.cast(builder, value, ty, types.float64), ir.Constant(_I32, i))
        return out
    return signature(lanes, a, b, c, d), codegen


# What follows is compiled as intrinsics, not overloads: typed at a call site in one step,
# with nothing to inline. The trigonometry (quadawc.model.trig) calls them dozens of times in
# every step; as inlined overloads they cost the kernels much of their compile time. With the
# JIT off they are the plain Python functions below (there are no lanes then).


def _lane_python(values, index):
    """Lane ``index`` of ``values`` (lanes or a mask); a number or a bool is its own every lane."""
    return values


@intrinsic
def _lane_compiled(typingctx, values, index):
    if isinstance(values, (Lanes, LaneMask)):
        result = types.boolean if isinstance(values, LaneMask) else types.float64

        def extract(context, builder, sig, args):
            return builder.extract_element(args[0], builder.trunc(args[1], _I32))
        return signature(result, values, index), extract
    if not isinstance(values, (types.Number, types.Boolean)):
        return None

    def same(context, builder, sig, args):
        return args[0]
    return signature(values, values, index), same


def _with_lane_python(values, index, value):
    """``values`` with lane ``index`` replaced by ``value``; for a number (every lane its own), ``value``."""
    return float(value)


@intrinsic
def _with_lane_compiled(typingctx, values, index, value):
    if isinstance(values, Lanes):
        def insert(context, builder, sig, args):
            element = context.cast(builder, args[2], sig.args[2], types.float64)
            return builder.insert_element(args[0], element, builder.trunc(args[1], _I32))
        return signature(lanes, values, index, value), insert
    if not (isinstance(values, types.Float) and isinstance(value, (types.Float, types.Integer))):
        return None

    def replace(context, builder, sig, args):
        return context.cast(builder, args[2], sig.args[2], types.float64)
    return signature(types.float64, values, index, value), replace


def _where_python(condition, if_true, if_false):
    """``if_true`` where ``condition`` holds, else ``if_false``: lane by lane for a mask, ``a if c else b`` for a bool.

    Compiled, always a select: both values are computed anyway (they are arguments).
    """
    return if_true if condition else if_false


@intrinsic
def _where_compiled(typingctx, condition, if_true, if_false):
    vector = isinstance(condition, LaneMask) or isinstance(if_true, Lanes) or isinstance(if_false, Lanes)
    if not isinstance(condition, (LaneMask, types.Boolean)):
        return None
    if vector:
        if not (_is_operand(if_true) and _is_operand(if_false)):
            return None

        def select_lanes(context, builder, sig, args):
            mask = args[0] if isinstance(sig.args[0], LaneMask) else _splat(builder, args[0], _MASK)
            return builder.select(mask, _as_vector(context, builder, sig.args[1], args[1]),
                                  _as_vector(context, builder, sig.args[2], args[2]))
        return signature(lanes, condition, if_true, if_false), select_lanes
    result = typingctx.unify_types(if_true, if_false)
    if result is None or not isinstance(result, (types.Number, types.Boolean)):
        return None

    def select(context, builder, sig, args):
        return builder.select(args[0], context.cast(builder, args[1], sig.args[1], result),
                              context.cast(builder, args[2], sig.args[2], result))
    return signature(result, condition, if_true, if_false), select


def _reduce(name, combine):
    @intrinsic
    def reduce(typingctx, mask):
        def codegen(context, builder, sig, args):
            if isinstance(sig.args[0], types.Boolean):
                return args[0]
            out = builder.extract_element(args[0], ir.Constant(_I32, 0))
            for i in range(1, WIDTH):
                out = getattr(builder, combine)(out, builder.extract_element(args[0], ir.Constant(_I32, i)))
            return out
        return signature(types.boolean, mask), codegen
    reduce.__name__ = name
    return reduce


def _any_lane_python(mask):
    """Whether any lane of a mask (or a bool) is true."""
    return bool(mask)


def _all_lanes_python(mask):
    """Whether every lane of a mask (or a bool) is true."""
    return bool(mask)


if numba.config.DISABLE_JIT:
    floor, lane, with_lane, where = _floor_python, _lane_python, _with_lane_python, _where_python
    any_lane, all_lanes = _any_lane_python, _all_lanes_python
else:
    floor, lane, with_lane, where = _floor_compiled, _lane_compiled, _with_lane_compiled, _where_compiled
    any_lane, all_lanes = _reduce("any_lane", "or_"), _reduce("all_lanes", "and_")
    for _compiled, _python in ((floor, _floor_python), (lane, _lane_python), (with_lane, _with_lane_python),
                               (where, _where_python), (any_lane, _any_lane_python),
                               (all_lanes, _all_lanes_python)):
        _compiled.__doc__ = _python.__doc__


# --- Arrays of lanes ---------------------------------------------------------------------------------------


class LaneView(types.Type):
    """The Numba type of one group's lanes of an array of shape (..., WIDTH), indexed like the scalar array.

    ``v[i]`` (``v[i, j]`` for ``ndim == 2``) loads the lanes of element i (i, j), ``v[i] = x``
    stores lanes or a number (every lane); ``v.shape`` is the array's shape without its lane
    axis. It holds a pointer into the array, not the array: the array must outlive it (the
    kernel's arrays live for the whole flight). No reference counting, no bounds checks.
    """

    def __init__(self, ndim):
        self.ndim = ndim
        super().__init__(name=f"LaneView({ndim})")


@register_model(LaneView)
class _LaneViewModel(models.StructModel):
    def __init__(self, dmm, fe_type):
        members = [("data", types.CPointer(types.float64)), ("shape", types.UniTuple(types.intp, fe_type.ndim))]
        super().__init__(dmm, fe_type, members)


@intrinsic
def view(typingctx, array):
    """The :class:`LaneView` of ``array`` (float64, C-contiguous, last axis of length :data:`WIDTH`)."""
    if not (isinstance(array, types.Array) and array.dtype == types.float64 and array.layout == "C"
            and array.ndim in (2, 3)):
        return None
    result = LaneView(array.ndim - 1)

    def codegen(context, builder, sig, args):
        ary = context.make_array(sig.args[0])(context, builder, args[0])
        out = cgutils.create_struct_proxy(result)(context, builder)
        out.data = ary.data
        shape = cgutils.unpack_tuple(builder, ary.shape)
        out.shape = context.make_tuple(builder, types.UniTuple(types.intp, result.ndim), shape[:-1])
        return out._getvalue()
    return signature(result, array), codegen


def _element_pointer(context, builder, view_type, view_value, index_type, index):
    """The pointer to the lanes of element ``index`` (an int, or a tuple of the view's ndim ints)."""
    if isinstance(index_type, types.BaseTuple):
        indices, index_types = cgutils.unpack_tuple(builder, index), index_type.types
    else:
        indices, index_types = [index], [index_type]
    indices = [context.cast(builder, i, t, types.intp) for i, t in zip(indices, index_types)]
    proxy = cgutils.create_struct_proxy(view_type)(context, builder, value=view_value)
    shape = cgutils.unpack_tuple(builder, proxy.shape)
    flat = indices[0]
    for extent, index in zip(shape[1:], indices[1:]):
        flat = builder.add(builder.mul(flat, extent), index)
    offset = builder.mul(flat, ir.Constant(flat.type, WIDTH))
    return builder.bitcast(builder.gep(proxy.data, [offset]), _VECTOR.as_pointer())


@intrinsic
def load(typingctx, lane_view, index):
    """The lanes of ``lane_view[index]`` (an int, or a tuple of ints of the view's ndim)."""
    def codegen(context, builder, sig, args):
        return builder.load(_element_pointer(context, builder, sig.args[0], args[0], sig.args[1], args[1]), align=8)
    return signature(lanes, lane_view, index), codegen


@intrinsic
def store(typingctx, lane_view, index, value):
    """``lane_view[index] = value`` (lanes, or a number for every lane)."""
    def codegen(context, builder, sig, args):
        pointer = _element_pointer(context, builder, sig.args[0], args[0], sig.args[1], args[1])
        builder.store(_as_vector(context, builder, sig.args[2], args[2]), pointer, align=8)
        return context.get_dummy_value()
    return signature(types.none, lane_view, index, value), codegen


@intrinsic
def _row(typingctx, lane_view, index):
    result = LaneView(1)

    def codegen(context, builder, sig, args):
        proxy = cgutils.create_struct_proxy(sig.args[0])(context, builder, value=args[0])
        shape = cgutils.unpack_tuple(builder, proxy.shape)
        row = context.cast(builder, args[1], sig.args[1], types.intp)
        out = cgutils.create_struct_proxy(result)(context, builder)
        out.data = builder.gep(proxy.data, [builder.mul(builder.mul(row, shape[1]), ir.Constant(row.type, WIDTH))])
        out.shape = context.make_tuple(builder, types.UniTuple(types.intp, 1), [shape[1]])
        return out._getvalue()
    return signature(result, lane_view, index), codegen


@overload(operator.getitem)
def _getitem(lane_view, index):
    if isinstance(lane_view, LaneView):
        if lane_view.ndim == 2 and isinstance(index, types.Integer):
            return lambda lane_view, index: _row(lane_view, index)  # a row, as a 2-D array's a[i]
        return lambda lane_view, index: load(lane_view, index)
    return None


@overload(operator.setitem)
def _setitem(lane_view, index, value):
    if isinstance(lane_view, LaneView):
        def impl(lane_view, index, value):
            store(lane_view, index, value)
        return impl
    return None


@intrinsic
def _view_shape(typingctx, lane_view):
    def codegen(context, builder, sig, args):
        return cgutils.create_struct_proxy(sig.args[0])(context, builder, value=args[0]).shape
    return signature(types.UniTuple(types.intp, lane_view.ndim), lane_view), codegen


@overload_attribute(LaneView, "shape", inline="always")
def _shape(lane_view):
    return lambda lane_view: _view_shape(lane_view)


@intrinsic
def keep_alive(typingctx, arrays):
    """Nothing, but a use of ``arrays`` (a tuple): call it after the last use of views of them.

    A :class:`LaneView` points into its array without holding it. Numba releases an array
    after the last use of its variable; an array used only through views would be freed
    while they still read and write it. Calling this at the end of the function keeps them.
    """
    def codegen(context, builder, sig, args):
        return context.get_dummy_value()
    return signature(types.none, arrays), codegen


def lane_array(*shape: int) -> np.ndarray:
    """A zeroed float64 array of ``shape`` plus the lane axis: what :func:`view` takes."""
    return np.zeros((*shape, WIDTH))
