"""What a die-compaction run returns: the punch curve, the element fields, the solver's record,
and their VTK output."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import skfem


@dataclass
class DieCompactionResult:
    """What :func:`die_compaction` computed: the punch curve, the fields, the solver's record.

    Every per-step array has one value per converged (sub)step, in order; loading first, then
    unloading. Forces are those of the plane model (N; its stresses are N/m), compression
    positive.

    Attributes
    ----------
    geometry
        ``"plane"`` (the plane model's die; forces per unit thickness), ``"plane-strain"``
        (the same with the 3D material; forces per metre of thickness, stresses in Pa) or
        ``"axisymmetric"`` (the cylindrical die of radius ``width`` with the 3D material;
        forces in N over the whole section, stresses in Pa).
    punch_displacement
        The punch's displacement ū (m, compression positive).
    punch_force
        The punch's reaction P (N).
    punch_pressure_mpa
        The equivalent 3D pressure P / (width · t) in MPa, t the pseudo-thickness; in the
        cylindrical die P / (π width²), in plane strain P / width.
    bottom_force
        The die bottom's reaction (N).
    wall_force
        The force the side walls take by friction (N, both walls); P = bottom + wall.
    void_ratio
        (n_elements,) the element-averaged void ratio e = (1 + e₀) det F − 1 at the end of
        loading.
    void_ratio_final
        (n_elements,) the same after unloading (equal to ``void_ratio`` without unloading).
    newton
        Per step, the residual norms (N, Euclidean over the free dofs) of its Newton
        iterations in the last contact round, the predictor's first.
    iterations
        Per step, the Newton iterations (linear solves) of the step, every contact round.
    unloading
        Per step, whether it belongs to the unloading.
    wall_contact
        Per step, how many of the ``n_wall_nodes`` wall nodes touch the walls.
    step_time
        Per step, its wall-clock time (s), every attempt and cut included.
    peak
        The fields at the end of loading, per element (area averages of the integration
        points): ``"S"`` (ne, 3) N/m, ``"sigma_mpa"`` (ne, 3) = −S/t in MPa (in the cylindrical
        die (ne, 4) S_rr, S_zz, S_θθ, S_rz in Pa, and −S in MPa), ``"void_ratio"``,
        ``"D_eta_max"``/``"D_eta_mean"`` (largest and mean over the directions),
        ``"lambda_c_max"``/``"lambda_c_mean"`` (m), and ``"u"`` (n_nodes, 2) m.
    final
        The same at the end of the run.
    """

    geometry: str
    width: float
    height: float
    wall: str
    mu: float
    punch: str
    e0: float
    mesh: skfem.Mesh
    cell_type: str
    punch_displacement: np.ndarray
    punch_force: np.ndarray
    punch_pressure_mpa: np.ndarray
    bottom_force: np.ndarray
    wall_force: np.ndarray
    void_ratio: np.ndarray
    void_ratio_final: np.ndarray
    newton: list[np.ndarray]
    iterations: np.ndarray
    unloading: np.ndarray
    wall_contact: np.ndarray
    n_wall_nodes: int
    step_time: np.ndarray
    peak: dict[str, np.ndarray]
    final: dict[str, np.ndarray]
    cuts: int
    unloaded_to_zero: bool
    n_points: int
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def n_steps(self) -> int:
        """The number of converged steps."""
        return int(self.punch_displacement.size)

    @property
    def mean_iterations(self) -> float:
        """The mean number of Newton iterations per converged step."""
        return float(np.mean(self.iterations)) if self.iterations.size else 0.0

    def write_vtk(self, path: str | Path, state: str = "peak") -> Path:
        """Write the mesh with the fields of ``state`` (``"peak"`` or ``"final"``) for ParaView.

        Point data: ``displacement`` (m). Cell data: ``S`` (N/m, S11 S22 S12), ``sigma_mpa``
        (−S/t, MPa), ``void_ratio``, ``D_eta_max``, ``D_eta_mean``, ``lambda_c_max``,
        ``lambda_c_mean`` (m). The format follows the file name's extension (meshio).

        Returns
        -------
        pathlib.Path
            The path written.
        """
        import meshio

        if state not in ("peak", "final"):
            raise ValueError(f'state = {state!r}: expected "peak" or "final"')
        f = self.peak if state == "peak" else self.final
        points = np.column_stack([self.mesh.p.T, np.zeros(self.mesh.p.shape[1])])
        u = f["u"]
        cell_data = {k: [np.asarray(v)] for k, v in f.items() if k != "u" and np.ndim(v) in (1, 2)}
        out = meshio.Mesh(
            points,
            [(self.cell_type, self.mesh.t.T.astype(np.int64))],
            point_data={"displacement": np.column_stack([u, np.zeros(u.shape[0])])},
            cell_data=cell_data,
        )
        path = Path(path)
        out.write(path)
        return path
