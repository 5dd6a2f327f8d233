"""Where the humanoid's step functions are compiled: once, in place, when a world is first made.

Each module that owns a piece of the world step's arithmetic (``pid``, ``interaction``,
``perception``, ``step``) writes it as a plain function and names it in its ``COMPILED``;
:func:`compile_in_place` replaces those names in the module's namespace by their compiled form
(:func:`mirrorsim.compiled.njit`), so the Python step and the compiled recall loop
(``fused.py``) call the very same compiled objects, and a compiled function that calls another
module's finds it compiled. Until then they are plain Python (the same numbers, slower): loading
the plug-in, as every command does, stays free of numba.
"""

from __future__ import annotations

from collections.abc import Sequence


def compile_in_place(namespace: dict, names: Sequence[str], depends: Sequence[str] = ()) -> None:
    """Compile each function ``names`` names in ``namespace`` (a module's ``globals()``), in
    that order (a callee first), unless it is compiled already; ``depends``: the files of the
    other modules' compiled functions they call (:func:`mirrorsim.compiled.njit`)."""
    if all(hasattr(namespace[name], "py_func") for name in names):
        return
    from mirrorsim.compiled import njit

    for name in names:
        function = namespace[name]
        if not hasattr(function, "py_func"):  # (a numba dispatcher has it)
            namespace[name] = njit(depends=depends, nogil=True)(function)
