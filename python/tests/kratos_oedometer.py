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
