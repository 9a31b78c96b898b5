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
from .elements import RX, RY, W, local_mass, local_stiffness, to_global
from .grid import Grid, build_grid


def element_dofs(grid: Grid) -> np.ndarray:
    """(n_members, 6) global DOF numbers of each member's two nodes."""
    n = grid.mem_nodes
    return np.column_stack([3 * n[:, 0], 3 * n[:, 0] + 1, 3 * n[:, 0] + 2,
                            3 * n[:, 1], 3 * n[:, 1] + 1, 3 * n[:, 1] + 2])


def _assemble(grid: Grid, ke: np.ndarray) -> sp.csr_matrix:
    dofs = element_dofs(grid)
    rows = np.repeat(dofs, 6, axis=1).ravel()
    cols = np.tile(dofs, (1, 6)).ravel()
    return sp.csr_matrix((ke.reshape(-1), (rows, cols)), shape=(grid.n_dof, grid.n_dof))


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

    def member_global_stiffness(self) -> np.ndarray:
        g = self.grid
        return to_global(local_stiffness(g.mem_L, g.mem_EI, g.mem_GJ), g.mem_alpha)


def support_dofs(grid: Grid) -> np.ndarray:
    """Fixed DOFs: w and rx at both bearing lines of every girder line."""
    ng, ns = grid.n_girders, grid.n_sections
    ends = np.concatenate([np.arange(ng), (ns - 1) * ng + np.arange(ng)])
    return np.sort(np.concatenate([3 * ends + W, 3 * ends + RX]))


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
    ke = to_global(local_stiffness(grid.mem_L, grid.mem_EI, grid.mem_GJ), grid.mem_alpha)
    me = to_global(local_mass(grid.mem_L, grid.mem_m, grid.mem_I0, lumped=lumped),
                   grid.mem_alpha)
    K = _assemble(grid, ke)
    M = _assemble(grid, me)
    if b.bearing_rot_stiffness_nm_rad > 0:
        ng, ns = grid.n_girders, grid.n_sections
        ends = np.concatenate([np.arange(ng), (ns - 1) * ng + np.arange(ng)])
        d = np.zeros(grid.n_dof)
        d[3 * ends + RY] = b.bearing_rot_stiffness_nm_rad
        K = (K + sp.diags(d)).tocsr()
    if b.sway_girders:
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
    e[W::3] = 1.0
    return float(e @ (M_full @ e))
