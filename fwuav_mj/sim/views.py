"""Views of the kernel's flat buffers as C-contiguous arrays, for numba.

``buf[a:b].reshape(shape)`` costs about 20 ns in numba (a call into its
reshape helper), and the kernel takes a dozen such views a step. c_view
builds the same view directly: the buffer's data from an offset, with the
shape given and C strides, no copy. Like numba.carray it does not own its
memory (no reference count): it lives only inside the kernel's call, while
the buffer it views is alive.
"""
from __future__ import annotations

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic


@intrinsic
def c_view(typingctx: object, buf: types.Array, start: types.Integer, shape: types.BaseTuple) -> tuple:
    """buf[start:start + prod(shape)].reshape(shape) of a 1-D C-contiguous
    buffer, as a C-contiguous array. No bounds check: the layout
    (fwuav_mj.sim.layout) puts every block inside its buffer."""
    if not (isinstance(buf, types.Array) and buf.ndim == 1 and buf.layout == "C"):
        return None
    if not (isinstance(shape, types.BaseTuple) and len(shape) > 0
            and all(isinstance(d, types.Integer) for d in shape)):
        return None
    nd = len(shape)
    view_type = types.Array(buf.dtype, nd, "C")

    def codegen(context: object, builder: object, signature: object, args: list) -> object:
        src = context.make_array(signature.args[0])(context, builder, args[0])
        data = builder.gep(src.data, [args[1]])
        dims = cgutils.unpack_tuple(builder, args[2], nd)
        itemsize = context.get_constant(types.intp, context.get_abi_sizeof(context.get_data_type(buf.dtype)))
        strides = [itemsize]
        for d in reversed(dims[1:]):
            strides.insert(0, builder.mul(strides[0], d))
        view = context.make_array(view_type)(context, builder)
        context.populate_array(view, data=data, shape=dims, strides=strides, itemsize=itemsize, meminfo=None)
        return view._getvalue()
    return view_type(buf, types.intp, types.UniTuple(types.intp, nd)), codegen
