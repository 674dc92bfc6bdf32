"""The tool path: primitives (lines, arcs, corner blends) in the 5-D pose space, and stretches.

A program becomes a sequence of *stretches*, each starting and ending at rest
(:mod:`~orthoglide_cam.path.builder`); the geometry of a stretch is a :class:`Path` of primitives
laid end to end along a parameter ``u`` [m] (:mod:`~orthoglide_cam.path.primitives`); at every
corner of a blended run, a quintic Hermite blend in all five coordinates, sized for the feed
(:mod:`~orthoglide_cam.path.blends`). See ``docs/planning.md``.
"""

from .blends import size_blends, tip_curvature
from .builder import PathBuilder, Stretch, StretchKind
from .moves import build_prims
from .primitives import ENGINES, Path, PrimKind, use_compiled

__all__ = ["PrimKind", "Path", "Stretch", "StretchKind", "PathBuilder", "build_prims", "size_blends", "tip_curvature",
           "ENGINES", "use_compiled"]
