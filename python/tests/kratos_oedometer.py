"""An oedometer solved by Kratos Multiphysics with gma's UMAT (docs/umat.md, "Kratos"): a
unit cube of 2×2×2 hexahedra (StructuralMechanics' SmallDisplacementElement3D8N with
GeoMechanics' SmallStrainUMAT3DLaw) or a unit square of 2×2 quadrilaterals in plane strain
(GeoMechanics' UPwSmallStrainElement2D4N with SmallStrainUMAT2DPlaneStrainLaw, the water
pressure held at zero), rollers on the sides, fixed at the bottom, the top moved down and up;
Newton with the consistent tangent the UMAT returns. The material comes from the Kratos file
that `gma umat props --format kratos` writes, read by Kratos' own ReadMaterialsUtility."""

from __future__ import annotations

import time

import KratosMultiphysics as KM
import KratosMultiphysics.GeoMechanicsApplication as GEO
import KratosMultiphysics.StructuralMechanicsApplication  # registers its elements
import numpy as np

var = KM.KratosGlobals.GetVariable

#: The porous-medium data GeoMechanics' U-Pw element asks for. They are Kratos' and not gma's:
#: with the water pressure held at zero (CONSTANT_PW_FIELD) they do not enter the mechanics.
POROUS = {
    "DENSITY_SOLID": 2650.0,
    "DENSITY_WATER": 1000.0,
    "POROSITY": 0.3,
    "BULK_MODULUS_SOLID": 1e12,
    "BULK_MODULUS_FLUID": 2e9,
    "PERMEABILITY_XX": 1e-12,
    "PERMEABILITY_YY": 1e-12,
    "PERMEABILITY_XY": 0.0,
    "DYNAMIC_VISCOSITY": 1e-3,
    "BIOT_COEFFICIENT": 1.0,
    "RETENTION_LAW": "SaturatedLaw",
    "SATURATED_SATURATION": 1.0,
    "RESIDUAL_SATURATION": 0.0,
    "MINIMUM_RELATIVE_PERMEABILITY": 0.0,
    "GEO_DRAINAGE_TYPE": "CONSTANT_PW_FIELD",
    "THICKNESS": 1.0,
}


def run(material_file: str, dimension: int, strains: list[float], threads: int = 1) -> dict:
    """Solves the oedometer through the vertical strains `strains` (one per step, of the top
    displacement over the height), with Kratos on `threads` threads. Returns per step the
    Newton iterations and, per integration point, the strain and the stress in Kratos'
    order (3D: 11 22 33 12 23 13; plane strain: 11 22 33 12), with the run time."""
    KM.ParallelUtilities.SetNumThreads(threads)
    model = KM.Model()
    root = model.CreateModelPart("PorousDomain")
    root.SetBufferSize(2)
    root.ProcessInfo[KM.DOMAIN_SIZE] = dimension
    nodal = [KM.DISPLACEMENT, KM.REACTION, KM.VELOCITY, KM.ACCELERATION, KM.VOLUME_ACCELERATION]
    if dimension == 2:
        nodal += [var("WATER_PRESSURE"), KM.REACTION_WATER_PRESSURE, var("DT_WATER_PRESSURE")]
        nodal += [var("HYDRAULIC_DISCHARGE")]
    for v in nodal:
        root.AddNodalSolutionStepVariable(v)
    soil = root.CreateSubModelPart("Soil")
    n = 2
    ids: dict[tuple[int, ...], int] = {}
    cells = [(i, j, k) for k in range(n + 1) for j in range(n + 1) for i in range(n + 1)]
    for c in cells if dimension == 3 else [(i, j, 0) for j in range(n + 1) for i in range(n + 1)]:
        ids[c] = len(ids) + 1
        soil.CreateNewNode(ids[c], c[0] / n, c[1] / n, c[2] / n)
    with open(material_file) as f:
        KM.ReadMaterialsUtility(model).ReadMaterials(KM.Parameters(f.read()))
    prop = root.GetProperties()[1]
    if dimension == 2:
        for key, value in POROUS.items():
            prop.SetValue(var(key), value)
    eid = 0
    for k in range(n if dimension == 3 else 1):
        for j in range(n):
            for i in range(n):
                eid += 1
                quad = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)]
                if dimension == 3:
                    corners = [ids[(a, b, k)] for a, b in quad] + [
                        ids[(a, b, k + 1)] for a, b in quad
                    ]
                    soil.CreateNewElement("SmallDisplacementElement3D8N", eid, corners, prop)
                else:
                    corners = [ids[(a, b, 0)] for a, b in quad]
                    soil.CreateNewElement("UPwSmallStrainElement2D4N", eid, corners, prop)
    axes = [KM.DISPLACEMENT_X, KM.DISPLACEMENT_Y, KM.DISPLACEMENT_Z][:dimension]
    reactions = [KM.REACTION_X, KM.REACTION_Y, KM.REACTION_Z]
    for v, r in zip(axes, reactions, strict=False):
        KM.VariableUtils().AddDof(v, r, root)
    if dimension == 2:
        KM.VariableUtils().AddDof(var("WATER_PRESSURE"), KM.REACTION_WATER_PRESSURE, root)
    vertical = axes[-1]
    for node in root.Nodes:
        for v, x in zip(axes, [node.X0, node.Y0, node.Z0], strict=False):
            if x in (0.0, 1.0):
                node.Fix(v)
        if dimension == 2:
            node.Fix(var("WATER_PRESSURE"))
    scheme = (
        KM.ResidualBasedIncrementalUpdateStaticScheme()
        if dimension == 3
        else GEO.BackwardEulerQuasistaticUPwScheme()
    )
    strategy = KM.ResidualBasedNewtonRaphsonStrategy(
        root,
        scheme,
        KM.ResidualCriteria(1e-13, 1e-30),
        KM.ResidualBasedBlockBuilderAndSolver(KM.SkylineLUFactorizationSolver()),
        30,
        True,
        False,
        False,
    )
    strategy.SetEchoLevel(0)
    root.ProcessInfo[KM.DELTA_TIME] = 1.0
    strategy.Initialize()
    out: dict = {"iterations": [], "strain": [], "stress": []}
    start = time.perf_counter()
    for step, e in enumerate(strains, start=1):
        root.CloneTimeStep(float(step))
        root.ProcessInfo[KM.STEP] = step
        root.ProcessInfo[KM.DELTA_TIME] = 1.0
        for node in root.Nodes:
            if (node.Z0 if dimension == 3 else node.Y0) == 1.0:
                node.SetSolutionStepValue(vertical, e)
        strategy.InitializeSolutionStep()
        strategy.Predict()
        converged = strategy.SolveSolutionStep()
        strategy.FinalizeSolutionStep()
        assert converged, f"Kratos' Newton iteration did not converge at step {step}"
        out["iterations"].append(root.ProcessInfo[KM.NL_ITERATION_NUMBER])
        g, s = [], []
        for element in soil.Elements:
            info = root.ProcessInfo
            g += [
                list(v)
                for v in element.CalculateOnIntegrationPoints(KM.GREEN_LAGRANGE_STRAIN_VECTOR, info)
            ]
            s += [
                list(v) for v in element.CalculateOnIntegrationPoints(KM.CAUCHY_STRESS_VECTOR, info)
            ]
        out["strain"].append(np.array(g))
        out["stress"].append(np.array(s))
    out["seconds"] = time.perf_counter() - start
    return out


def sticking_die(
    material_file: str, width: float, height: float, nx: int, ny: int, strains: list[float]
) -> dict:
    """A die in plane strain whose walls hold the powder (no slip) and whose smooth punch
    moves the top down by ``strains`` × height, one step each, as ``gma.fe.die_compaction(...,
    wall="sticking", geometry="plane-strain")`` poses it: nx × ny × 1 hexahedra
    (SmallDisplacementElement3D8N with SmallStrainUMAT3DLaw) with every u_z = 0 (plane
    strain); the bottom on rollers (u_y = 0), the top at u_y = −ū; a wall node in contact
    holds u_x = 0 and, stuck, its vertical displacement of the step's start. The contact set
    is iterated as gma.fe does it: a stuck node the wall would pull slides, a sliding one the
    wall pulls leaves the wall, a node that crosses the wall comes back onto it. Returns per
    step the punch force per metre of thickness (N/m, −Σ of the top nodes' vertical
    reactions), the Newton iterations and the wall nodes in contact."""
    KM.ParallelUtilities.SetNumThreads(1)
    model = KM.Model()
    root = model.CreateModelPart("PorousDomain")
    root.SetBufferSize(2)
    root.ProcessInfo[KM.DOMAIN_SIZE] = 3
    for v in [KM.DISPLACEMENT, KM.REACTION, KM.VOLUME_ACCELERATION]:
        root.AddNodalSolutionStepVariable(v)
    soil = root.CreateSubModelPart("Soil")
    ids: dict[tuple[int, int, int], int] = {}
    for k in range(2):
        for j in range(ny + 1):
            for i in range(nx + 1):
                ids[(i, j, k)] = len(ids) + 1
                soil.CreateNewNode(ids[(i, j, k)], width * i / nx, height * j / ny, 1.0 * k)
    with open(material_file) as f:
        KM.ReadMaterialsUtility(model).ReadMaterials(KM.Parameters(f.read()))
    prop = root.GetProperties()[1]
    eid = 0
    for j in range(ny):
        for i in range(nx):
            eid += 1
            quad = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)]
            corners = [ids[(a, b, 0)] for a, b in quad] + [ids[(a, b, 1)] for a, b in quad]
            soil.CreateNewElement("SmallDisplacementElement3D8N", eid, corners, prop)
    axes = [KM.DISPLACEMENT_X, KM.DISPLACEMENT_Y, KM.DISPLACEMENT_Z]
    for v, r in zip(axes, [KM.REACTION_X, KM.REACTION_Y, KM.REACTION_Z], strict=True):
        KM.VariableUtils().AddDof(v, r, root)
    node = root.GetNode
    top = [node(ids[(i, ny, k)]) for i in range(nx + 1) for k in range(2)]
    for n in root.Nodes:
        n.Fix(KM.DISPLACEMENT_Z)
        if n.Y0 == 0.0 or n.Y0 == height:
            n.Fix(KM.DISPLACEMENT_Y)
    # The wall's nodes, a column (two layers of nodes) at a time, with the side's sign.
    walls = [(i, j, side) for j in range(ny + 1) for i, side in ((0, -1.0), (nx, 1.0))]
    pairs = [[node(ids[(i, j, k)]) for k in range(2)] for i, j, _ in walls]
    side = np.array([s for _, _, s in walls])
    interior = np.array([0 < j < ny for _, j, _ in walls])
    closed = np.ones(len(walls), dtype=bool)
    strategy = KM.ResidualBasedNewtonRaphsonStrategy(
        root,
        KM.ResidualBasedIncrementalUpdateStaticScheme(),
        KM.ResidualCriteria(1e-12, 1e-30),
        KM.ResidualBasedBlockBuilderAndSolver(KM.SkylineLUFactorizationSolver()),
        30,
        True,
        False,
        False,
    )
    strategy.SetEchoLevel(0)
    strategy.Initialize()
    out: dict = {"force": [], "iterations": [], "contact": []}
    for step, e in enumerate(strains, start=1):
        root.CloneTimeStep(float(step))
        root.ProcessInfo[KM.STEP] = step
        for n in top:
            n.SetSolutionStepValue(KM.DISPLACEMENT_Y, -e * height)
        committed_y = [p[0].GetSolutionStepValue(KM.DISPLACEMENT_Y, 1) for p in pairs]
        cl, st = closed.copy(), closed.copy()
        iterations = 0
        for _round in range(20):
            for c, pair in enumerate(pairs):
                for n in pair:
                    if cl[c]:
                        n.Fix(KM.DISPLACEMENT_X)
                    else:
                        n.Free(KM.DISPLACEMENT_X)
                    if interior[c]:
                        if cl[c] and st[c]:
                            n.Fix(KM.DISPLACEMENT_Y)
                            n.SetSolutionStepValue(KM.DISPLACEMENT_Y, committed_y[c])
                        else:
                            n.Free(KM.DISPLACEMENT_Y)
            if _round == 0:
                strategy.InitializeSolutionStep()
                strategy.Predict()
            converged = strategy.SolveSolutionStep()
            assert converged, f"Kratos' Newton iteration did not converge at step {step}"
            iterations += root.ProcessInfo[KM.NL_ITERATION_NUMBER]
            rx = np.array([sum(n.GetSolutionStepValue(KM.REACTION_X) for n in p) for p in pairs])
            ux = np.array([p[0].GetSolutionStepValue(KM.DISPLACEMENT_X) for p in pairs])
            scale = max(
                abs(n.GetSolutionStepValue(r))
                for n in root.Nodes
                for r in (KM.REACTION_X, KM.REACTION_Y)
            )
            pressure = -side * rx
            pulled = cl & (pressure < -1e-9 * scale)
            touch = ~cl & (-side * ux < -1e-12 * height)
            if not pulled.any() and not touch.any():
                break
            release = pulled & ~st
            st = st & ~pulled
            cl = (cl & ~release) | touch
            for c in np.flatnonzero(touch):
                for n in pairs[c]:
                    n.SetSolutionStepValue(KM.DISPLACEMENT_X, 0.0)
        else:
            raise AssertionError(f"the contact set does not settle at step {step}")
        strategy.FinalizeSolutionStep()
        closed = cl
        out["iterations"].append(iterations)
        out["contact"].append(int(cl.sum()))
        out["force"].append(-sum(n.GetSolutionStepValue(KM.REACTION_Y) for n in top))
    return out
