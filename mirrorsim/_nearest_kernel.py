"""Re-export shim (older imports): the ``nearest`` control's search index now lives in
:mod:`mirrorsim.nearest.index`."""

from __future__ import annotations

from mirrorsim.nearest.index import AXES, CHUNK, Index, chunks, nearest

__all__ = ["AXES", "CHUNK", "Index", "chunks", "nearest"]
