"""The side walls' friction: the regularised Coulomb force on the wall nodes in contact and
its rows of the tangent."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .assembly import _Die


@dataclass
class _Walls:
    """The state of the side walls during a step: contact, friction and slip reference."""

    kind: str
    mu: float
    closed: np.ndarray  # bool per wall node: in contact (no normal motion)
    stuck: np.ndarray  # bool per wall node: no slip either (sticking walls only)
    u_ref: np.ndarray  # the committed displacement (slip is measured from it)
    delta: float  # the slip regularisation length of this step (m)


def _wall_terms(
    die: _Die, walls: _Walls, u: np.ndarray, fint: np.ndarray, k: sp.csr_matrix | None
) -> tuple[np.ndarray, np.ndarray, sp.csr_matrix | None]:
    """The friction forces on the wall nodes of a Coulomb wall, added to the residual and
    tangent.

    A closed wall node's normal reaction is p = −side · f_int,x ≥ 0 (the wall pushes the powder
    inwards); the friction force on the powder is T = −μ p φ(s) with the slip s = u_y − u_y,ref
    of the step and φ(s) = s / √(s² + δ²), the regularised sign. It acts at every wall node
    in contact above the bottom, the top corners included (their y dof is the punch's: there
    r = f_int − T is the punch's reaction, so the punch pushes the corners' friction too).
    Returns the residual r = f_int − T (on the y dofs of those nodes), the friction forces T per
    wall node (0 where none acts) and the tangent ∂r/∂u (when k is given). μ = 0 takes the
    same path: T = 0, and its tangent rows are zero.
    """
    r = fint.copy()
    t_wall = np.zeros(die.wall.size)
    if walls.kind != "coulomb":
        return r, t_wall, k
    idx = die.rub[walls.closed[die.rub]]
    if idx.size == 0:
        return r, t_wall, k
    nodes = die.wall[idx]
    side = die.wall_side[idx]
    xd = die.xdof[nodes]
    yd = die.ydof[nodes]
    p = -side * fint[xd]
    s = u[yd] - walls.u_ref[yd]
    q = np.sqrt(s * s + walls.delta**2)
    phi = s / q
    dphi = walls.delta**2 / q**3
    t = -walls.mu * p * phi
    t_wall[idx] = t
    r[yd] -= t
    if k is None:
        return r, t_wall, None
    # ∂(−T)/∂u = μ φ ∂p/∂u + μ p φ' ∂s/∂u, with ∂p/∂u = −side · K[x row]
    k = k.tocsr()
    rows_x = k[xd]
    coef = sp.diags(walls.mu * phi * (-side))
    add = sp.csr_matrix((walls.mu * p * dphi, (yd, yd)), shape=k.shape)
    sel = sp.csr_matrix((np.ones(yd.size), (yd, np.arange(yd.size))), shape=(k.shape[0], yd.size))
    return r, t_wall, (k + sel @ (coef @ rows_x) + add).tocsr()
