"""Four float64 lanes in one register, for the numba kernels' mat-vec.

numba's loop vectoriser vectorises an inner loop over memory, not a set of
accumulators that live in registers across an outer loop (its SLP vectoriser
is off by default). A register-blocked mat-vec (aero.loads.mirror_matvec)
keeps several output rows' partial sums in registers while it streams the
matrix once; this module gives it that as a numba type whose LLVM value is a
``<4 x double>`` vector and four operations on it.

Each lane is computed exactly as the scalar code would: ``vmuladd`` is a
multiply and then an add, each rounded (no fused multiply-add, no
reassociation), so a sum accumulated lane by lane in a fixed order is bit for
bit the scalar sum in that order, whatever the alignment or the machine.
"""
from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic, models, register_model

LANES = 4
_VEC = ir.VectorType(ir.DoubleType(), LANES)


class Vec4Type(types.Type):
    """numba type of four float64 lanes (an LLVM <4 x double>)."""

    def __init__(self) -> None:
        super().__init__(name="Vec4")


vec4 = Vec4Type()


@register_model(Vec4Type)
class _Vec4Model(models.PrimitiveModel):
    def __init__(self, dmm: object, fe_type: types.Type) -> None:
        super().__init__(dmm, fe_type, _VEC)


@intrinsic
def vzero(typingctx: object) -> tuple:
    """Four zeros."""
    def codegen(context: object, builder: object, signature: object, args: list) -> object:
        return ir.Constant(_VEC, [0.0] * LANES)
    return vec4(), codegen


@intrinsic
def vload(typingctx: object, M: types.Array, j: types.Integer, k: types.Integer) -> tuple:
    """M[j, k:k + 4] of a C-contiguous 2-D float64 array M. No bounds check:
    the caller keeps 0 <= j < M.shape[0] and 0 <= k <= M.shape[1] - 4."""
    if not (isinstance(M, types.Array) and M.ndim == 2 and M.layout == "C" and M.dtype == types.float64):
        return None

    def codegen(context: object, builder: object, signature: object, args: list) -> object:
        ary = context.make_array(signature.args[0])(context, builder, args[0])
        ptr = cgutils.get_item_pointer2(context, builder, data=ary.data, shape=cgutils.unpack_tuple(builder, ary.shape),
                                        strides=cgutils.unpack_tuple(builder, ary.strides), layout="C",
                                        inds=[args[1], args[2]], wraparound=False, boundscheck=False)
        return builder.load(builder.bitcast(ptr, _VEC.as_pointer()), align=8)   # any alignment
    return vec4(M, j, k), codegen


@intrinsic
def vmuladd(typingctx: object, acc: Vec4Type, v: Vec4Type, x: types.Float) -> tuple:
    """acc + v * x lane by lane: a multiply, then an add, each rounded."""
    if not (isinstance(acc, Vec4Type) and isinstance(v, Vec4Type)):
        return None

    def codegen(context: object, builder: object, signature: object, args: list) -> object:
        splat = builder.insert_element(ir.Constant(_VEC, ir.Undefined), args[2], ir.Constant(ir.IntType(32), 0))
        splat = builder.shuffle_vector(splat, ir.Constant(_VEC, ir.Undefined),
                                       ir.Constant(ir.VectorType(ir.IntType(32), LANES), [0] * LANES))
        return builder.fadd(args[0], builder.fmul(args[1], splat))
    return vec4(vec4, vec4, types.float64), codegen


@intrinsic
def vlane(typingctx: object, v: Vec4Type, i: types.Integer) -> tuple:
    """Lane i (0 <= i < 4) of v."""
    if not isinstance(v, Vec4Type):
        return None

    def codegen(context: object, builder: object, signature: object, args: list) -> object:
        return builder.extract_element(args[0], args[1])
    return types.float64(vec4, i), codegen
