"""The die's powder column as a scikit-fem mesh (regular or randomly distorted, quadrilaterals
or triangles)."""

from __future__ import annotations

import math

import numpy as np
import skfem

from .common import _count, _positive


def die_mesh(
    width: float,
    height: float,
    nx: int,
    ny: int,
    *,
    element: str = "quad",
    distortion: float = 0.0,
    seed: int = 0,
) -> skfem.Mesh:
    """The die's powder column [0, width] × [0, height] as a scikit-fem mesh.

    Parameters
    ----------
    width, height
        The column's size (m).
    nx, ny
        Elements across the width and along the height.
    element
        ``"quad"`` (bilinear quadrilaterals) or ``"tri"`` (each rectangle cut in two
        triangles).
    distortion
        Moves every node by a reproducible random amount of up to this fraction of the element
        size in each direction (nodes on an edge only along it; corners stay). 0 gives the
        regular grid; at most 0.3, which keeps every element convex.
    seed
        The seed of the distortion.

    Returns
    -------
    skfem.MeshQuad or skfem.MeshTri

    Raises
    ------
    ValueError
        Naming the argument, the value and what was expected.
    """
    width = _positive("width", width)
    height = _positive("height", height)
    nx = _count("nx", nx)
    ny = _count("ny", ny)
    if element not in ("quad", "tri"):
        raise ValueError(f'element = {element!r}: expected "quad" or "tri"')
    d = float(distortion)
    if not (math.isfinite(d) and 0.0 <= d <= 0.3):
        raise ValueError(f"distortion = {distortion!r}: expected a fraction in [0, 0.3]")
    xs = np.linspace(0.0, width, nx + 1)
    ys = np.linspace(0.0, height, ny + 1)
    cls = skfem.MeshQuad if element == "quad" else skfem.MeshTri
    mesh = cls.init_tensor(xs, ys)
    if d > 0.0:
        p = mesh.p.copy()
        rng = np.random.default_rng(seed)
        shift = rng.uniform(-d, d, size=p.shape) * np.array([[width / nx], [height / ny]])
        tol = 1e-9 * max(width, height)
        on_x = (np.abs(p[0]) < tol) | (np.abs(p[0] - width) < tol)
        on_y = (np.abs(p[1]) < tol) | (np.abs(p[1] - height) < tol)
        shift[0, on_x] = 0.0
        shift[1, on_y] = 0.0
        mesh = cls(p + shift, mesh.t)
    return mesh
