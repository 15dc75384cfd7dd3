"""Die compaction as a finite-element problem, with the GMA law at every integration point.

A rectangular powder column (width × height, plane model) sits in a rigid die: the bottom on
rollers, a rigid punch pressing the top down by a prescribed displacement, and rigid side walls
that the powder cannot cross, with Coulomb friction (regularised), without friction, or
sticking. The problem is solved in the total Lagrangian form that matches the law (the
Green–St-Venant strain G in, the second Piola–Kirchhoff stress S and ∂S/∂G out) with
scikit-fem's bilinear quadrilaterals (or linear triangles) and Newton's method on the
consistent tangent, its geometric part included. Every integration point is one point of a
single :class:`gma.Batch`; each load step starts from the committed states, and a step that
does not converge (or whose batch reports failed points) is reverted and cut.

The entry point is :func:`die_compaction`; :func:`plot_force_displacement`,
:func:`plot_fields` and :meth:`DieCompactionResult.write_vtk` draw and write what it returns.
The method, its checks and its pictures are described in ``docs/fe.md``.

The package's modules, by concern: ``mesh`` (:func:`die_mesh`), ``assembly`` (kinematics and
weak forms), ``friction`` (the walls' Coulomb forces), ``solver`` (:func:`die_compaction`),
``result`` (:class:`DieCompactionResult`) and ``output`` (the pictures).

Units are SI; the plane model's stresses are N/m and its forces N (per unit of the plane's
thickness, the model's convention), and the equivalent 3D pressure divides by the
pseudo-thickness t = √(π r²), r = 25.7 mm (``docs/model.md`` §6).
"""

from .assembly import _Die as _Die
from .common import DEFAULT_N_THETA, PSEUDO_THICKNESS, WALLS, BatchLike
from .friction import _wall_terms as _wall_terms
from .friction import _Walls as _Walls
from .mesh import die_mesh
from .output import plot_fields, plot_force_displacement
from .result import DieCompactionResult
from .solver import ConvergenceError, die_compaction

__all__ = [
    "DEFAULT_N_THETA",
    "PSEUDO_THICKNESS",
    "WALLS",
    "BatchLike",
    "ConvergenceError",
    "DieCompactionResult",
    "die_compaction",
    "die_mesh",
    "plot_fields",
    "plot_force_displacement",
]
