"""Global stiffness, mass and damping of the grillage, with supports (thesis 3.1.3-3.1.6).

Supports (the explicit form's, "Your own bridge file"): at both bearing lines of every girder the vertical displacement and
the rotation about the span axis (``rx``, end diaphragms) are zero; the bending rotation ``ry``
is free, or restrained by a rotational spring (``bearing_rot_stiffness_nm_rad``) at every girder
end. Fixed DOFs are removed; the matrices below are on the free DOFs.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from .bridge import Bridge
from .elements import (RX, RY, W, eccentric_beam_stiffness, eccentric_mass, local_mass,
                       local_stiffness, membrane_stiffness, to_global)
from .grid import GIRDER, Grid, build_grid

# along-span bearing restraint of the downstand form, x the stiffest member's EA / L: its own
# compliance is 1e-4 of one element's axial flexibility; a stiffer spring costs the eigen
# solve's accuracy (1e6: f1 to 4e-7 between two solves)
PENALTY = 1.0e4


def element_dofs(grid: Grid) -> np.ndarray:
    """(n_members, 6) global DOF numbers of each member's two nodes."""
    n = grid.mem_nodes
    return np.column_stack([3 * n[:, 0], 3 * n[:, 0] + 1, 3 * n[:, 0] + 2,
                            3 * n[:, 1], 3 * n[:, 1] + 1, 3 * n[:, 1] + 2])


def _assemble(grid: Grid, ke: np.ndarray) -> sp.csr_matrix:
    return _add_blocks((grid.n_dof, grid.n_dof), element_dofs(grid), ke)


@dataclass
class Model:
    """An assembled grillage: global matrices on all DOFs and on the free DOFs.

    ``K`` and ``M`` (properties) are the free-DOF blocks (N/m, kg, in the DOFs' units).

    Parameters
    ----------
    grid : Grid
        The mesh and its bridge.
    K_full, M_full : scipy.sparse.csr_matrix
        Stiffness and mass on every DOF.
    free, fixed : numpy.ndarray
        The free and the supported DOF numbers (ascending).
    cache : dict, optional
        Results solved once per model (modes, factorisations), by request.
    """

    grid: Grid
    K_full: sp.csr_matrix
    M_full: sp.csr_matrix
    free: np.ndarray        # free DOF numbers (ascending)
    fixed: np.ndarray
    cache: dict = field(default_factory=dict, repr=False, compare=False)   # modes, by request

    @property
    def bridge(self) -> Bridge:
        return self.grid.bridge

    @cached_property
    def K(self) -> sp.csc_matrix:
        return self.K_full[self.free][:, self.free].tocsc()

    @cached_property
    def M(self) -> sp.csc_matrix:
        return self.M_full[self.free][:, self.free].tocsc()

    @property
    def n_free(self) -> int:
        return len(self.free)

    @cached_property
    def full_to_free(self) -> np.ndarray:
        """Map a global DOF to its free index, -1 where fixed."""
        m = -np.ones(self.grid.n_dof, dtype=np.int64)
        m[self.free] = np.arange(len(self.free))
        return m

    def expand(self, u_free: np.ndarray) -> np.ndarray:
        """Free-DOF vector(s) (n_free, ...) to all DOFs (fixed ones zero)."""
        u = np.zeros((self.grid.n_dof,) + u_free.shape[1:])
        u[self.free] = u_free
        return u

    def reduce(self, f_full: np.ndarray) -> np.ndarray:
        return f_full[self.free]

    @cached_property
    def total_mass_kg(self) -> float:
        """Total translational mass (sum of the vertical-DOF mass under a unit heave)."""
        return heave_mass(self.grid, self.M_full)


def support_dofs(grid: Grid) -> np.ndarray:
    """Fixed DOFs: w and rx at both bearing lines of every girder line; in the downstand form
    also the deck's ``v`` there (bearings guided across)."""
    ng, ns = grid.n_girders, grid.n_sections
    ends = np.concatenate([np.arange(ng), (ns - 1) * ng + np.arange(ng)])
    fixed = [3 * ends + W, 3 * ends + RX]
    if grid.downstand:          # a single line has no in-plane system across: v held
        held = ends if ng > 1 else np.arange(grid.n_nodes)
        fixed.append(grid.u_dof(held) + 1)
    return np.sort(np.concatenate(fixed))


def _eccentric_map(grid: Grid):
    """Girder members of the downstand form: their global DOFs on local ``[u1, v1, w1, t1,
    phi1, u2, ...]`` and the signs (``phi = dw/dx = -ry`` along global x)."""
    mem = np.flatnonzero(grid.mem_kind == GIRDER)
    n = grid.mem_nodes[mem]
    cols = []
    for e in (0, 1):
        u = grid.u_dof(n[:, e])
        cols += [u, u + 1, 3 * n[:, e] + W, 3 * n[:, e] + RX, 3 * n[:, e] + RY]
    sign = np.array([1, 1, 1, 1, -1] * 2, float)
    return mem, np.column_stack(cols), sign


def _add_blocks(shape, dofs, blocks):
    """Sparse sum of element blocks ``blocks`` (n, k, k) at the global DOFs ``dofs`` (n, k)."""
    rows = np.repeat(dofs, dofs.shape[1], axis=1).ravel()
    cols = np.tile(dofs, (1, dofs.shape[1])).ravel()
    return sp.csr_matrix((blocks.reshape(-1), (rows, cols)), shape=shape)


def downstand_matrices(grid: Grid, lumped: bool):
    """The downstand form's additions to K and M (all DOFs): the girders' axial and eccentric
    bending stiffness with their in-plane inertia, and the deck's membrane panels."""
    n = grid.n_dof
    mem, dofs, sign = _eccentric_map(grid)
    k6 = eccentric_beam_stiffness(grid.mem_L[mem], grid.mem_EA[mem], grid.mem_ES[mem],
                                  grid.mem_EI[mem])
    sel = [0, 2, 4, 5, 7, 9]            # [u, w, phi] of both ends within the 10 local DOFs
    s6 = sign[sel]
    K = _add_blocks((n, n), dofs[:, sel], k6 * s6[:, None] * s6[None, :])
    me = np.array([eccentric_mass(grid.mem_L[j], grid.mem_m[j], grid.mem_me[j],
                                  grid.mem_me2[j], lumped=lumped) for j in mem])
    M = _add_blocks((n, n), dofs, me * sign[:, None] * sign[None, :])
    if len(grid.panel_nodes):
        pn = grid.panel_nodes
        kp = np.array([membrane_stiffness(grid.node_xy[p], 1.0, grid.panel_nu, 1.0) * et
                       for p, et in zip(pn, grid.panel_Et)])
        u = grid.u_dof(pn)
        pd = np.stack([u, u + 1], axis=-1).reshape(len(pn), 8)
        K = K + _add_blocks((n, n), pd, kp)
    return K.tocsr(), M.tocsr()


def bearing_restraint(grid: Grid) -> sp.csr_matrix:
    """The downstand form's along-span bearings, as stiff springs (``PENALTY``): each girder
    of ``bridge.sway_girders`` is held at its bottom face at the first bearing line, ``u - d ry
    = 0`` with ``d`` the bottom face's depth below the deck; with none given, the middle
    girder is held at the cross-section's neutral axis (``d = sum ES / sum EA``, the
    membrane's ``E t`` over the width between the outer girders included: the plane form's
    idealisation, in which the superstructure does not sway along the span). All other
    bearings slide."""
    b = grid.bridge
    ks = PENALTY * float(np.max(grid.mem_EA / grid.mem_L))
    rows, cols, vals = [], [], []
    held = b.sway_girders or (b.n_girders // 2,)
    first = [grid.girder_member(k, 0) for k in range(b.n_girders)]
    EA_deck = (b.membrane.E_pa * b.membrane.thickness_m * float(np.ptp(grid.y_m))
               if b.n_girders > 1 else 0.0)
    d_na = grid.mem_ES[first].sum() / (grid.mem_EA[first].sum() + EA_deck)
    for k in held:
        g = b.girders[k]
        d = g.steel_offset_m + g.steel_zc_m if b.sway_girders else d_na
        node = grid.node(0, k)
        pair = [int(grid.u_dof(node)), 3 * node + RY]
        blk = ks * np.array([[1.0, -d], [-d, d * d]])
        for a in range(2):
            for c in range(2):
                rows.append(pair[a]); cols.append(pair[c]); vals.append(blk[a, c])
    return sp.csr_matrix((vals, (rows, cols)), shape=(grid.n_dof, grid.n_dof))


def assemble(bridge_or_grid, mass: str | None = None) -> Model:
    """Assemble K and M (scipy.sparse) and apply the supports (thesis section 3.1, book
    chapter 3 "The slab-on-girder grillage").

    Parameters
    ----------
    bridge_or_grid : Bridge or Grid
        The bridge (meshed as its file says) or a mesh of it.
    mass : str, optional
        Overrides the bridge's mass model: ``"consistent"`` or ``"lumped"``.

    Returns
    -------
    Model
        The assembled grillage.
    """
    grid = bridge_or_grid if isinstance(bridge_or_grid, Grid) else build_grid(bridge_or_grid)
    b = grid.bridge
    lumped = (mass or b.mass_model) == "lumped"
    EI = grid.mem_EI
    if grid.downstand:          # the girders' bending is in downstand_matrices
        EI = np.where(grid.mem_kind == GIRDER, 0.0, EI)
    ke = to_global(local_stiffness(grid.mem_L, EI, grid.mem_GJ), grid.mem_alpha)
    me = to_global(local_mass(grid.mem_L, grid.mem_m, grid.mem_I0, lumped=lumped),
                   grid.mem_alpha)
    K = _assemble(grid, ke)
    M = _assemble(grid, me)
    if grid.downstand:
        dK, dM = downstand_matrices(grid, lumped)
        K = (K + dK + bearing_restraint(grid)).tocsr()
        M = (M + dM).tocsr()
    if b.bearing_rot_stiffness_nm_rad > 0:
        ng, ns = grid.n_girders, grid.n_sections
        ends = np.concatenate([np.arange(ng), (ns - 1) * ng + np.arange(ng)])
        d = np.zeros(grid.n_dof)
        d[3 * ends + RY] = b.bearing_rot_stiffness_nm_rad
        K = (K + sp.diags(d)).tocsr()
    if b.sway_girders and not grid.downstand:   # the downstand form has the sway itself
        M = (M + sp.diags(sway_inertia(grid, M))).tocsr()
    fixed = support_dofs(grid)
    free = np.setdiff1d(np.arange(grid.n_dof), fixed)
    return Model(grid=grid, K_full=K, M_full=M, free=free, fixed=fixed)


def sway_inertia(grid: Grid, M_full) -> np.ndarray:
    """The superstructure's sway along the span about bearings fixed at the girders' bottom
    face (diagonal, kg m^2 on the end rotations ``ry`` of ``bridge.sway_girders`` at the first
    bearing line).

    A girder held along the span at its bottom face, ``d`` below its neutral axis
    (``z_na_m``), makes the neutral axis, and with it the whole superstructure, translate along
    the span by ``u = d theta(0)`` when the end rotates by ``theta(0)``: kinetic energy
    ``M u'^2 / 2`` with ``M`` the total mass, a rotary inertia ``M d^2`` on that rotation. A
    plane grillage has no axial DOF to carry it otherwise. With ``n`` girders fixed, each gets
    ``M / n``: exact when they rotate alike, as in bending with every girder held. On a simply
    supported span the first frequency then drops by about ``1 - 1 / sqrt(1 + 2 (pi d / L)^2)``
    (Rayleigh's quotient on the sine mode; 0.84 % against 0.80 % on the five-girder test grid
    of ``tests/test_opensees.py``). With one girder held among several, the grillage lets that
    girder's end rotate less than its neighbours' (nothing in it ties the girders along the
    span, as a real deck's in-plane stiffness does), so the drop depends on the transverse
    stiffness: 0.34 % on that grid. On the independent-truth bridges, held at the middle
    girder, it moves the grillage's f1 from 4.2, 3.7 and 1.5 % above the shell-deck truth's
    to 1.2, 2.4 and 0.3 % (the truth has this inertia: ``benchmarks/truth_model_form.py``)."""
    b = grid.bridge
    m_total = heave_mass(grid, M_full)
    d = np.zeros(grid.n_dof)
    for k in b.sway_girders:
        z = b.girders[k].z_na_m
        if not (np.isfinite(z) and z > 0):
            raise ValueError(f"girder {b.girders[k].name}: the sway about its fixed bearing "
                             f"needs z_na (the neutral axis above the bottom face), got {z}")
        d[3 * grid.node(0, k) + RY] += m_total / len(b.sway_girders) * z ** 2
    return d


def heave_mass(grid: Grid, M_full) -> float:
    """Total translational mass (kg): the vertical-DOF mass under a unit heave."""
    e = np.zeros(grid.n_dof)
    e[W:3 * grid.n_nodes:3] = 1.0
    return float(e @ (M_full @ e))
