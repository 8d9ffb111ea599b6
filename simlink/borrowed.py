"""Borrowed views: arrays in compiled code that cost no reference counting.

Every array in compiled code carries its owner, and every view, record field and argument
of it increments and decrements the owner's count with an atomic instruction; in the
controller step, the filter's frame and the plant's derivative these counts took more time
than the arithmetic. :func:`borrowed` gives the same array without an owner, for the
arrays a compiled call reads or writes many times and that outlive it.

Both processes' frame steps keep their state in record arrays (one record per flight,
one array to hand to compiled code); a record's array field is a nested array in compiled
code, and ``borrowed`` gives it back as a plain C-ordered array of the same memory, so the
kernels it is passed to see the one array type they were compiled for.

With ``NUMBA_DISABLE_JIT=1`` (the kernels run as the Python they are written in, their
readable reference) a borrowed view is the array itself.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numba
import numpy as np
import numpy.typing as npt
from numba.core import cgutils, types
from numba.extending import intrinsic

__all__ = ["bind", "borrowed"]

#: typed as the cores use it; compiled, it takes an array of any type and returns the same type
ArrayT = npt.NDArray[np.float64]


@intrinsic
def _borrow(typingctx, arr):  # type: ignore[no-untyped-def]  # numba's intrinsic protocol
    """The compiled body of :func:`borrowed`: the array's struct with no owner."""
    if not isinstance(arr, types.Array):
        return None
    # A record's nested array field is returned as a plain C-ordered array of its memory.
    result = types.Array(arr.dtype, arr.ndim, "C") if isinstance(arr, types.NestedArray) else arr

    def codegen(context, builder, sig, args):  # type: ignore[no-untyped-def]
        src = context.make_array(sig.args[0])(context, builder, value=args[0])
        dst = context.make_array(sig.return_type)(context, builder)
        dst.meminfo = cgutils.get_null_value(dst.meminfo.type)  # type: ignore[no-untyped-call]
        dst.parent = cgutils.get_null_value(dst.parent.type)  # type: ignore[no-untyped-call]
        dst.nitems = src.nitems
        dst.itemsize = src.itemsize
        dst.data = src.data
        dst.shape = src.shape
        dst.strides = src.strides
        return dst._getvalue()

    return result(arr), codegen


def _identity(a: ArrayT) -> ArrayT:
    """Without the JIT (``NUMBA_DISABLE_JIT=1``) a borrowed view is the array itself."""
    return a


def _borrowed(a: ArrayT) -> ArrayT:
    """A view of ``a`` that does not own it: it and its views cost no reference counting.

    It is valid only while ``a`` is alive, so the rule is strict: borrow only an argument
    of the compiled function that borrows (its caller holds it for the whole call), a
    field of a record such an argument holds, or a local array that the function uses
    again after its last use of the view (compiled code frees a local after its last use,
    or when its name is rebound), and never return a borrowed view or store it in anything
    that outlives the call. ``tests/autopilot/control/test_borrowed.py`` and
    ``tests/autopilot/estimation/test_ekf_borrowed.py`` check that the kernels which
    borrow return arrays that alias none of their inputs.

    Parameters
    ----------
    a : numpy.ndarray
        Any array (or a record's array field), held alive by the caller for as long as the
        view is used.

    Returns
    -------
    numpy.ndarray
        The same data, shape and strides, with no owner (a record field: as a plain
        C-ordered array).
    """
    return _borrow(a)  # type: ignore[call-arg]  # numba supplies the typing context


borrowed = _identity if numba.config.DISABLE_JIT else numba.njit(cache=True)(_borrowed)  # type: ignore[attr-defined]
borrowed.__doc__ = _borrowed.__doc__


def bind(kernel: Any, *args: Any) -> Callable[..., Any]:
    """A compiled kernel's entry for the types of ``args``, called without type dispatch.

    numba's dispatcher works out the type of every argument at every call; for record
    arrays that costs microseconds each (a frame step's records took longer to dispatch
    than to fly). A process that calls a kernel every frame with records of the same types
    binds it once: this compiles (or loads) the kernel for ``args`` and returns the entry
    point of that one specialisation. Call it only with arguments of exactly those types
    (the same dtypes, dimensions, layouts and read-only flags). Without the JIT
    (``NUMBA_DISABLE_JIT=1``) it is the Python function.

    Parameters
    ----------
    kernel : numba dispatcher
        An ``@numba.njit`` function.
    *args : object
        Arguments of the types it will be called with (it is called with them once).

    Returns
    -------
    callable
        The specialisation's entry point.
    """
    if numba.config.DISABLE_JIT:  # type: ignore[attr-defined]
        return kernel  # type: ignore[no-any-return]
    kernel(*args)
    types = tuple(numba.typeof(a) for a in args)  # type: ignore[no-untyped-call]
    for signature, result in kernel.overloads.items():
        if tuple(signature) == types:
            return result.entry_point  # type: ignore[no-any-return]
    raise TypeError(f"{kernel.__name__} has no specialisation for {types}")
