"""Chipmunk's C functions called by address from compiled code: what the compiled recall loop
(``fused.py``) steps the arena's pymunk space with.

pymunk's ``Body`` properties and ``Space.step`` call chipmunk's C functions through cffi; the
compiled loop calls the very same functions (``cpBodyGetPosition``, ``cpBodyGetAngle``,
``cpBodySetVelocity``, ``cpBodySetAngularVelocity``, ``cpSpaceStep``) by their addresses, on the
same space, so the physics has one source. :func:`functions` checks them against pymunk's own
properties on a scratch space and answers None where the platform's C calling convention for
chipmunk's ``cpVect`` is not one checked here (the loop then stands aside).
"""

from __future__ import annotations

import functools
import math
import platform
import sys

import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from mirrorsim.compiled import njit

#: :func:`functions`' entries
GET_POSITION, GET_ANGLE, SET_VELOCITY, SET_ANGULAR_VELOCITY, SPACE_STEP = range(5)
_NAMES = ("cpBodyGetPosition", "cpBodyGetAngle", "cpBodySetVelocity",
          "cpBodySetAngularVelocity", "cpSpaceStep")  # fmt: skip

_I64 = ir.IntType(64)
_F64 = ir.DoubleType()


@intrinsic
def call_vect(typingctx, fn, p):
    """``cpVect fn(void *p)`` (``cpBodyGetPosition``): a struct of two doubles, returned in two
    registers (x86-64 SysV, AArch64: LLVM's ``{double, double}``)."""
    sig = types.UniTuple(types.float64, 2)(types.int64, types.int64)

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.LiteralStructType([_F64, _F64]), [_I64])
        out = builder.call(builder.inttoptr(args[0], fnty.as_pointer()), [args[1]])
        parts = [builder.extract_value(out, 0), builder.extract_value(out, 1)]
        return context.make_tuple(builder, signature.return_type, parts)

    return sig, codegen


@intrinsic
def call_d(typingctx, fn, p):
    """``double fn(void *p)`` (``cpBodyGetAngle``)."""
    sig = types.float64(types.int64, types.int64)

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(_F64, [_I64])
        return builder.call(builder.inttoptr(args[0], fnty.as_pointer()), [args[1]])

    return sig, codegen


@intrinsic
def call_pd(typingctx, fn, p, a):
    """``void fn(void *p, double a)`` (``cpBodySetAngularVelocity``, ``cpSpaceStep``)."""
    sig = types.void(types.int64, types.int64, types.float64)

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.VoidType(), [_I64, _F64])
        builder.call(builder.inttoptr(args[0], fnty.as_pointer()), [args[1], args[2]])
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def call_pv(typingctx, fn, p, a, b):
    """``void fn(void *p, cpVect v)`` (``cpBodySetVelocity``): the struct passed by value as its
    two doubles (x86-64 SysV, AArch64)."""
    sig = types.void(types.int64, types.int64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.VoidType(), [_I64, _F64, _F64])
        builder.call(builder.inttoptr(args[0], fnty.as_pointer()), list(args[1:]))
        return context.get_dummy_value()

    return sig, codegen


def address(cdata) -> int:
    """The address a cffi pointer holds."""
    from pymunk._chipmunk import ffi

    return int(ffi.cast("uintptr_t", cdata))


def handles(body, space) -> np.ndarray:
    """The chipmunk pointers of a pymunk body and space (pymunk keeps them as ``_body`` and
    ``_space``), as the compiled functions take them."""
    return np.array([address(body._body), address(space._space)], dtype=np.int64)


@functools.cache
def functions() -> np.ndarray | None:
    """The addresses of the functions :data:`GET_POSITION` ... :data:`SPACE_STEP`, checked
    against pymunk's own properties on a scratch space; None where the platform's calling
    convention is not one checked here."""
    if sys.platform not in ("linux", "darwin"):
        return None
    if platform.machine().lower() not in ("x86_64", "amd64", "arm64", "aarch64"):
        return None
    try:
        import pymunk
        from pymunk._chipmunk import ffi, lib

        fns = np.array([address(ffi.addressof(lib, n)) for n in _NAMES], dtype=np.int64)
    except (ImportError, AttributeError):
        return None
    space = pymunk.Space()
    body = pymunk.Body(1.0, math.inf)
    space.add(body, pymunk.Circle(body, 0.5))
    body.position, body.angle = (1.25, -3.5), 0.75
    got = _check(fns, handles(body, space), 0.125, -2.5, 0.375, 0.5)
    b = pymunk.Body(1.0, math.inf)
    s = pymunk.Space()
    s.add(b, pymunk.Circle(b, 0.5))
    b.position, b.angle = (1.25, -3.5), 0.75
    before = (*b.position, b.angle)
    b.velocity, b.angular_velocity = (0.125, -2.5), 0.375
    s.step(0.5)
    want = (*before, b.position.x, b.position.y, b.angle)
    return fns if tuple(got) == want and body.velocity == b.velocity else None


@njit()
def _check(fns, ptrs, vx, vy, w, dt):  # pragma: no cover - compiled
    x0, y0 = call_vect(fns[GET_POSITION], ptrs[0])
    a0 = call_d(fns[GET_ANGLE], ptrs[0])
    call_pv(fns[SET_VELOCITY], ptrs[0], vx, vy)
    call_pd(fns[SET_ANGULAR_VELOCITY], ptrs[0], w)
    call_pd(fns[SPACE_STEP], ptrs[1], dt)
    x1, y1 = call_vect(fns[GET_POSITION], ptrs[0])
    return x0, y0, a0, x1, y1, call_d(fns[GET_ANGLE], ptrs[0])
