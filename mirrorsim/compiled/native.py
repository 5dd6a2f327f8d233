"""C functions called by address from compiled (numba) loops: numpy's own BLAS, a physics step.

A compiled loop that stands in for Python code must give that code's numbers bit for bit. Sums
of products are where it could not: numpy hands ``W.dot(x)``, ``x.dot(x)`` and ``A @ v`` to its
BLAS (OpenBLAS's SIMD kernels, in their own order of summation), and a plain loop sums in another
order. So compiled loops here call *numpy's own* BLAS functions, found in the library numpy loaded
(:func:`numpy_blas`), with the arguments numpy passes them (:func:`dot`, :func:`matvec`): the same
kernels on the same numbers give the same bits. :func:`numpy_blas` checks that on random inputs
before anything uses it, and answers None where it cannot find or confirm them (another numpy
build); callers then keep their Python loop.

Functions are called through their address, passed to the compiled code as a plain integer
(``call_*``), not as ctypes objects baked into it: numba can then cache the compiled loop on disk
(an address differs from process to process, so a baked-in one cannot be cached).
"""

from __future__ import annotations

import ctypes
import functools
import glob
import os
from typing import NamedTuple

import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from mirrorsim.compiled import njit

_I64 = ir.IntType(64)
_I32 = ir.IntType(32)
_F64 = ir.DoubleType()

# CBLAS's enums
ROW_MAJOR, COL_MAJOR, NO_TRANS, TRANS = 101, 102, 111, 112


@intrinsic
def call_ddot(typingctx, fn, n, x, incx, y, incy):
    """``double fn(int64 n, double *x, int64 incx, double *y, int64 incy)`` (cblas_ddot)."""
    sig = types.float64(*[types.int64] * 6)

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(_F64, [_I64] * 5)
        ptr = builder.inttoptr(args[0], fnty.as_pointer())
        return builder.call(ptr, list(args[1:]))

    return sig, codegen


@intrinsic
def call_dgemv(typingctx, fn, order, trans, m, n, alpha, a, lda, x, incx, beta, y, incy):
    """``void fn(int order, int trans, int64 m, int64 n, double alpha, double *a, int64 lda,
    double *x, int64 incx, double beta, double *y, int64 incy)`` (cblas_dgemv)."""
    i64, f64 = types.int64, types.float64
    sig = types.void(i64, i64, i64, i64, i64, f64, i64, i64, i64, i64, f64, i64, i64)

    def codegen(context, builder, signature, args):
        kinds = [_I32, _I32, _I64, _I64, _F64, _I64, _I64, _I64, _I64, _F64, _I64, _I64]
        fnty = ir.FunctionType(ir.VoidType(), kinds)
        ptr = builder.inttoptr(args[0], fnty.as_pointer())
        values = [
            builder.trunc(v, _I32) if k is _I32 else v for v, k in zip(args[1:], kinds, strict=True)
        ]
        builder.call(ptr, values)
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def call_pp(typingctx, fn, a, b):
    """``void fn(void *a, void *b)`` (``mj_step1(m, d)``, ``mj_forward(m, d)``)."""
    sig = types.void(types.int64, types.int64, types.int64)

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.VoidType(), [_I64, _I64])
        builder.call(builder.inttoptr(args[0], fnty.as_pointer()), list(args[1:]))
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def call_ppd(typingctx, fn, a, b, c):
    """``void fn(void *a, void *b, double c)`` (``mju_quat2Vel(res, quat, dt)``)."""
    sig = types.void(types.int64, types.int64, types.int64, types.float64)

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.VoidType(), [_I64, _I64, _F64])
        builder.call(builder.inttoptr(args[0], fnty.as_pointer()), list(args[1:]))
        return context.get_dummy_value()

    return sig, codegen


class Blas(NamedTuple):
    """The addresses of numpy's ``cblas_ddot`` and ``cblas_dgemv`` (pass it to :func:`dot` and
    :func:`matvec`)."""

    ddot: int
    dgemv: int


@njit(nogil=True)
def dot(blas, x, y):  # pragma: no cover - compiled
    """``x.dot(y)`` (and ``x @ y``) of two contiguous float64 vectors, as numpy computes it."""
    return call_ddot(blas[0], x.shape[0], x.ctypes.data, 1, y.ctypes.data, 1)


@njit(nogil=True)
def matvec(blas, a, x, out):  # pragma: no cover - compiled
    """``out[:] = a.dot(x)`` (and ``a @ x``) of a C-contiguous ``(m, n)`` float64 matrix, as
    numpy computes it: one row is a ``dot``, more are one ``dgemv``."""
    m, n = a.shape
    if m == 1:
        out[0] = call_ddot(blas[0], n, a.ctypes.data, 1, x.ctypes.data, 1)
        return
    call_dgemv(
        blas[1], ROW_MAJOR, NO_TRANS, m, n, 1.0, a.ctypes.data, n, x.ctypes.data, 1, 0.0,
        out.ctypes.data, 1,
    )  # fmt: skip


def _library_paths() -> list[str]:
    """The BLAS libraries a numpy wheel ships beside itself: ``numpy.libs`` next to the package
    (Linux, Windows) or ``numpy/.dylibs`` (macOS)."""
    root = os.path.dirname(np.__file__)
    folders = (os.path.join(root, os.pardir, "numpy.libs"), os.path.join(root, ".dylibs"))
    found = [p for folder in folders for p in glob.glob(os.path.join(folder, "*openblas*"))]
    return sorted(set(found))


_SYMBOLS = (
    ("scipy_cblas_ddot64_", "scipy_cblas_dgemv64_"),
    ("cblas_ddot64_", "cblas_dgemv64_"),
    ("scipy_cblas_ddot", "scipy_cblas_dgemv"),
    ("cblas_ddot", "cblas_dgemv"),
)


@functools.cache
def numpy_blas() -> Blas | None:
    """numpy's own ``ddot`` and ``dgemv``, confirmed to give numpy's bits; None where they are
    not found, or a random check (matrices of 1 to 300 rows) tells them apart from numpy's
    ``dot`` (a numpy built on another BLAS), and where numba's JIT is off
    (``NUMBA_DISABLE_JIT=1``, its debugging switch: the intrinsics that call them cannot run as
    Python, so the compiled recall loops give way to the Python loop)."""
    from numba.core import config as numba_config

    if numba_config.DISABLE_JIT:
        return None
    for path in _library_paths():
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for ddot_name, dgemv_name in _SYMBOLS:
            try:
                ddot, dgemv = getattr(lib, ddot_name), getattr(lib, dgemv_name)
            except AttributeError:
                continue
            address = lambda f: ctypes.cast(f, ctypes.c_void_p).value  # noqa: E731
            blas = Blas(address(ddot), address(dgemv))
            if _agrees(blas):
                return blas
    return None


def _agrees(blas: Blas) -> bool:
    rng = np.random.default_rng(12345)
    for m in (1, 2, 3, 7, 45, 300):
        for n in (3, 34):
            a = rng.standard_normal((m, n))
            x = rng.standard_normal(n)
            out = np.empty(m)
            matvec(blas, a, x, out)
            if not np.array_equal(out, a.dot(x)) or dot(blas, x, x) != x.dot(x):
                return False
    return True
