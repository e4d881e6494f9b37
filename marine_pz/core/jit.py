"""The compiler of the simulator's kernels and the scalar helpers they share.

Every hot path of the package (the ships' dynamics and outcomes, the COLREG classes, the collision grid, the
judge's per-step tracking) is a numba kernel over plain arrays: a loop over environments, ships and
points compiled to machine code, one call per step instead of a few hundred numpy calls on arrays of a few dozen
elements. :func:`kernel` compiles with ``cache=True``: the machine code is written next to the sources (or to
``NUMBA_CACHE_DIR``) the first time a kernel runs and loaded from there afterwards. numba checks a cached
kernel against its own source file only, while a kernel calls kernels of other files and other folders; so every
kernel's cache entry is stamped with the contents of every folder that holds kernels (:data:`KERNEL_FOLDERS`:
core, rules, perception, world), and an edit anywhere in them recompiles them all.

The helpers reproduce numpy's float64 arithmetic operation for operation (``np.deg2rad`` is a product with
π/180, ``np.mod`` has numpy's sign convention), so the kernels give the same bits as the array code they
replaced. No kernel uses fast-math: every sum and product is rounded as written.
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numba
import numpy as np

__all__ = ["DEG", "KERNEL_FOLDERS", "broadcast", "kernel", "kernel_sources", "mod360", "wrap180", "wrap180_array"]

KERNEL_FOLDERS = ("core", "rules", "perception", "world")
"""The folders of the package whose files hold kernels (or the constants they compile in)."""


def kernel_sources() -> list[Path]:
    """Every source file of :data:`KERNEL_FOLDERS`, in a fixed order: what the cache stamp digests."""
    package = Path(__file__).resolve().parents[1]
    return [path for folder in KERNEL_FOLDERS for path in sorted((package / folder).glob("*.py"))]


_SOURCES = hashlib.sha256(b"".join(path.read_bytes() for path in kernel_sources())).hexdigest()
"""The stamp of every kernel's cache entry: the sources of every folder that holds kernels."""

DEG = math.pi / 180.0
"""Degrees to radians: ``np.deg2rad(x)`` is ``x * DEG``."""


def kernel(func=None, *, inline: bool = False):
    """Compile ``func`` as a cached, GIL-free nopython kernel with numpy's division semantics (a division by
    zero gives inf or nan, as it does in numpy, instead of raising).

    ``inline=True`` inlines it into the kernels that call it (numba's IR inlining): for the per-observer and
    per-point kernels called in the inner loops, where a call would pass a dozen arrays, each a reference count
    taken and dropped.
    """
    if func is None:
        return lambda f: kernel(f, inline=inline)
    options = {"inline": "always"} if inline else {}
    dispatcher = numba.njit(cache=True, nogil=True, error_model="numpy", **options)(func)
    cache_file = getattr(getattr(dispatcher, "_cache", None), "_cache_file", None)
    if cache_file is not None and hasattr(cache_file, "_source_stamp"):  # numba's cache internals, where present
        cache_file._source_stamp = (cache_file._source_stamp, _SOURCES)
    return dispatcher


def broadcast(*arrays) -> list[np.ndarray]:
    """The arguments broadcast together, as C-contiguous arrays of their common shape (float64, unless integer or
    bool): the inputs of a kernel's loop over ``a.reshape(-1)``, a 0-d shape staying 0-d."""
    arrays = [np.asarray(a) for a in arrays]
    arrays = [a if a.dtype.kind in "iub" else a.astype(np.float64, copy=False) for a in arrays]
    shape = np.broadcast_shapes(*(a.shape for a in arrays))
    return [np.array(np.broadcast_to(a, shape), order="C") for a in arrays]


@kernel
def wrap180(angle: float) -> float:
    """An angle (deg) wrapped to (-180, 180]: ``180 - mod(180 - angle, 360)``, as :func:`wrap180_array`."""
    return 180.0 - mod360(180.0 - angle)


@kernel
def mod360(angle: float) -> float:
    """``np.mod(angle, 360)``, skipping the remainder for an angle already in (0, 360) (the same bits)."""
    return angle if 0.0 < angle < 360.0 else np.mod(angle, 360.0)


def wrap180_array(angle: np.ndarray) -> np.ndarray:
    """Angles (deg) wrapped to (-180, 180]: the array form of :func:`wrap180`, for the code outside the kernels."""
    return 180.0 - np.mod(180.0 - angle, 360.0)
