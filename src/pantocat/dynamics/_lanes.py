"""Four float64 lanes as one SIMD register for the compiled kernels (Numba intrinsics).

Numba compiles with LLVM's loop vectorizer but not its SLP vectorizer (``NUMBA_SLP_VECTORIZE``
is off by default), so four independent scalar recurrences written side by side stay scalar:
the lockstep sweep of the four chains of the partitioned solve (``_kernels._four_chains_unit``)
issued 20 scalar multiply-adds and ~28 scalar loads and stores per four rows, and spilled its 20
rolling registers. :data:`lanes4` is a Numba type whose LLVM value is ``<4 x double>`` (one AVX2
``ymm`` register; SSE2 machines get two ``xmm``), with the few operations the sweep needs: load
and store four contiguous doubles, gather and scatter four scattered ones, and the sweep's row
``(b - f5 p5 - f4 p4) - (f3 p3 + f2 p2) - f1 p1`` lane by lane, emitted as the same ``contract``
IR the scalar code gives, so the backend fuses the same multiply-adds and each lane is
bit-identical to the scalar sweep (tested; issue 18, ``docs/performance.md``).

Indices are flat element indices into a C-contiguous float64 array; nothing is bounds-checked.
"""

from __future__ import annotations

from typing import Any

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic, models, register_model


class Lanes4(types.Type):
    """Four float64 values in one vector register (LLVM ``<4 x double>``)."""

    def __init__(self) -> None:
        super().__init__(name="Lanes4")


lanes4 = Lanes4()
_VECTOR = ir.VectorType(ir.DoubleType(), 4)
_CONTRACT = ("contract",)  # the flag Numba's fastmath={"contract"} puts on scalar operations


@register_model(Lanes4)
class _Lanes4Model(models.PrimitiveModel):
    def __init__(self, dmm: Any, fe_type: Any) -> None:
        super().__init__(dmm, fe_type, _VECTOR)


def _c_float64(array: Any) -> bool:
    return isinstance(array, types.Array) and array.dtype == types.float64 and array.layout == "C"


def _integers(*values: Any) -> bool:
    return all(isinstance(v, types.Integer) for v in values)


def _data(context: Any, builder: Any, array_type: Any, array: Any) -> Any:
    return cgutils.create_struct_proxy(array_type)(context, builder, value=array).data


def _lane(k: int) -> ir.Constant:
    return ir.Constant(ir.IntType(32), k)


@intrinsic
def _load4(typingctx: Any, a: Any, i: Any) -> Any:
    """``a.flat[i:i + 4]`` as one vector."""
    if not (_c_float64(a) and _integers(i)):
        return None

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        pointer = builder.gep(_data(context, builder, sig.args[0], args[0]), [args[1]])
        return builder.load(builder.bitcast(pointer, _VECTOR.as_pointer()), align=8)

    return lanes4(a, i), codegen


@intrinsic
def _store4(typingctx: Any, a: Any, i: Any, v: Any) -> Any:
    """``a.flat[i:i + 4] = v``."""
    if not (_c_float64(a) and _integers(i) and v == lanes4):
        return None

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        pointer = builder.gep(_data(context, builder, sig.args[0], args[0]), [args[1]])
        builder.store(args[2], builder.bitcast(pointer, _VECTOR.as_pointer()), align=8)
        return context.get_dummy_value()

    return types.none(a, i, v), codegen


@intrinsic
def _gather4(typingctx: Any, a: Any, i0: Any, i1: Any, i2: Any, i3: Any) -> Any:
    """``(a.flat[i0], a.flat[i1], a.flat[i2], a.flat[i3])`` as one vector."""
    if not (_c_float64(a) and _integers(i0, i1, i2, i3)):
        return None

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        base = _data(context, builder, sig.args[0], args[0])
        vector = ir.Constant(_VECTOR, ir.Undefined)
        for k, index in enumerate(args[1:]):
            vector = builder.insert_element(vector, builder.load(builder.gep(base, [index])),
                                            _lane(k))
        return vector

    return lanes4(a, i0, i1, i2, i3), codegen


@intrinsic
def _scatter4(typingctx: Any, a: Any, i0: Any, i1: Any, i2: Any, i3: Any, v: Any) -> Any:
    """``a.flat[i0], a.flat[i1], a.flat[i2], a.flat[i3] = v``."""
    if not (_c_float64(a) and _integers(i0, i1, i2, i3) and v == lanes4):
        return None

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        base = _data(context, builder, sig.args[0], args[0])
        for k, index in enumerate(args[1:5]):
            builder.store(builder.extract_element(args[5], _lane(k)), builder.gep(base, [index]))
        return context.get_dummy_value()

    return types.none(a, i0, i1, i2, i3, v), codegen


def _row(builder: Any, head: Any, terms: Any) -> Any:
    """(head - f5 p5 - f4 p4) - (f3 p3 + f2 p2) - f1 p1 (the scalar sweeps' expression)."""
    f5, p5, f4, p4, f3, p3, f2, p2, f1, p1 = terms

    def mul(x: Any, y: Any) -> Any:
        return builder.fmul(x, y, flags=_CONTRACT)

    s = builder.fsub(head, mul(f5, p5), flags=_CONTRACT)
    s = builder.fsub(s, mul(f4, p4), flags=_CONTRACT)
    s = builder.fsub(s, builder.fadd(mul(f3, p3), mul(f2, p2), flags=_CONTRACT), flags=_CONTRACT)
    return builder.fsub(s, mul(f1, p1), flags=_CONTRACT)


@intrinsic
def _row_forward(typingctx: Any, b: Any, f5: Any, p5: Any, f4: Any, p4: Any, f3: Any, p3: Any,
                f2: Any, p2: Any, f1: Any, p1: Any) -> Any:
    """``(b - f5 p5 - f4 p4) - (f3 p3 + f2 p2) - f1 p1`` lane by lane."""
    args = (b, f5, p5, f4, p4, f3, p3, f2, p2, f1, p1)
    if not all(a == lanes4 for a in args):
        return None

    def codegen(context: Any, builder: Any, sig: Any, values: Any) -> Any:
        return _row(builder, values[0], values[1:])

    return lanes4(*args), codegen


@intrinsic
def _row_backward(typingctx: Any, b: Any, d: Any, f5: Any, p5: Any, f4: Any, p4: Any, f3: Any,
                 p3: Any, f2: Any, p2: Any, f1: Any, p1: Any) -> Any:
    """``(b d - f5 p5 - f4 p4) - (f3 p3 + f2 p2) - f1 p1`` lane by lane."""
    args = (b, d, f5, p5, f4, p4, f3, p3, f2, p2, f1, p1)
    if not all(a == lanes4 for a in args):
        return None

    def codegen(context: Any, builder: Any, sig: Any, values: Any) -> Any:
        head = builder.fmul(values[0], values[1], flags=_CONTRACT)
        return _row(builder, head, values[2:])

    return lanes4(*args), codegen


# the intrinsics as the kernels call them (typingctx is Numba's): typed Any for mypy, which
# would otherwise read the typing functions' signatures
load4: Any = _load4
store4: Any = _store4
gather4: Any = _gather4
scatter4: Any = _scatter4
row_forward: Any = _row_forward
row_backward: Any = _row_backward

__all__ = ["gather4", "lanes4", "load4", "row_backward", "row_forward", "scatter4", "store4"]
