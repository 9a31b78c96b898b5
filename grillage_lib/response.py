"""Responses at points: deflection, girder bending moment and strain (thesis section 3.1.9).

* Deflection anywhere on the deck through the same interpolation as the wheel-load transfer
  (:func:`grillage_lib.loads.point_operator`), positive up.
* The sagging bending moment of a girder member at a point, from the member's end forces
  ``f = k_local T u`` (not from a shape function's second derivative): linear between the
  ends, ``M(0) = -f_phi1`` and ``M(L) = f_phi2``. At a node shared by two members the mean of
  the two ends is used (exact where no nodal moment acts).
* Strain at height ``z`` above the girder's bottom face ``(z_na - z) M / (E I)``, tension
  positive, so the bottom face is in tension under sagging (the book's conventions, README and "Your own bridge file").
"""
from __future__ import annotations

import numpy as np
import scipy.sparse.linalg as spla

from .assembly import Model, element_dofs
from .elements import eccentric_strain_rows, local_stiffness, transformation
from .loads import point_operator, wheel_load_vector


def static_solve(model: Model, f_full: np.ndarray) -> np.ndarray:
    """Displacements (all DOFs) under the global nodal load vector ``f_full`` (eq. 3.31)."""
    u_free = spla.spsolve(model.K, model.reduce(f_full))
    return model.expand(np.atleast_1d(u_free))


def static_wheels(model: Model, x, y, load_n) -> np.ndarray:
    """Displacements under downward wheel loads ``load_n`` (N) at deck points (x, y).

    Parameters
    ----------
    model : Model
        The assembled bridge.
    x, y : array_like
        The deck points (m).
    load_n : array_like
        The downward loads (N), one per point.

    Returns
    -------
    numpy.ndarray
        The static displacement vector ``K^-1 f`` on every DOF (m, rad).
    """
    return static_solve(model, wheel_load_vector(model.grid, x, y, load_n))


def deflection(model: Model, u: np.ndarray, x, y) -> np.ndarray:
    """Vertical displacement (m, up) at deck points (x, y) for displacement vector(s) ``u``.

    Read through the load-transfer operator (thesis eqs. 3.24-3.30).

    Parameters
    ----------
    model : Model
        The assembled bridge.
    u : numpy.ndarray
        Displacements on every DOF, (n_dof,) or (n_dof, n_steps).
    x, y : array_like
        The deck points (m).

    Returns
    -------
    numpy.ndarray
        (n_points,) or (n_points, n_steps), m.
    """
    d, c = point_operator(model.grid, x, y)
    if u.ndim == 1:
        return (c * u[d]).sum(axis=1)
    return np.einsum("pj,pjt->pt", c, u[d])


class GirderGauge:
    """Linear map from the displacement vector to a girder's sagging moment at span position s.

    ``moment(u)`` gives N m; ``strain(u, z)`` the strain at height ``z`` (m) above the bottom
    face. Built once, it applies to a whole time history ``u`` (n_dof, n_steps).

    Parameters
    ----------
    model : Model
        The assembled bridge.
    girder : int
        The girder line (0-based).
    s_m : float
        The position along the girder line (m).
    """

    def __init__(self, model: Model, girder: int, s_m: float):
        grid = model.grid
        sn = grid.s_m
        if not 0 <= s_m <= sn[-1] * (1 + 1e-12):
            raise ValueError(f"gauge position {s_m} m is off the span 0..{sn[-1]} m")
        self.girder = girder
        self.s_m = s_m
        g = grid.bridge.girders[girder]
        self.z_na_m = g.z_na_m
        dofs_all = element_dofs(grid)
        rows = []       # (member, weight_on_-f_phi1, weight_on_f_phi2)
        i = int(np.clip(np.searchsorted(sn, s_m, side="right") - 1, 0, len(sn) - 2))
        xi = (s_m - sn[i]) / (sn[i + 1] - sn[i])
        at_node = None
        tol = 1e-9
        if xi < tol:
            at_node = i
        elif xi > 1 - tol:
            at_node = i + 1
        if at_node is not None:
            j = at_node
            parts = []
            if j > 0:
                parts.append((grid.girder_member(girder, j - 1), 0.0, 1.0))
            if j < len(sn) - 1:
                parts.append((grid.girder_member(girder, j), 1.0, 0.0))
            rows = [(m, a / len(parts), b / len(parts)) for m, a, b in parts]
        else:
            rows = [(grid.girder_member(girder, i), 1 - xi, xi)]
        vec = np.zeros(grid.n_dof)
        EI = 0.0
        for m, w1, w2 in rows:
            k = local_stiffness(grid.mem_L[m], grid.mem_EI[m], grid.mem_GJ[m])
            T = transformation(grid.mem_alpha[m])
            kt = k @ T                       # local end forces = kt @ u_e
            row = -w1 * kt[2] + w2 * kt[5]
            np.add.at(vec, dofs_all[m], row)
            EI += (w1 + w2) * grid.mem_EI[m]
        self.vector = vec                     # M_sag = vector @ u
        self.EI = EI                          # EI at the gauge (mean of the members used)
        self._downstand = None
        if grid.downstand:
            # the deck-level axial strain and the curvature from the members' own fields
            # (elements.eccentric_strain_rows), on [u, w, ry] of both ends (phi = -ry)
            eps, kap = np.zeros(grid.n_dof), np.zeros(grid.n_dof)
            sign = np.array([1, 1, -1, 1, 1, -1], float)
            for m, w1, w2 in rows:
                wt = w1 + w2
                xi_m = xi if at_node is None else (1.0 if w2 > 0 else 0.0)
                e_r, k_r = eccentric_strain_rows(grid.mem_L[m], grid.mem_EA[m],
                                                 grid.mem_ES[m], xi_m)
                n0, n1 = grid.mem_nodes[m]
                d6 = [int(grid.u_dof(n0)), 3 * n0, 3 * n0 + 2,
                      int(grid.u_dof(n1)), 3 * n1, 3 * n1 + 2]
                np.add.at(eps, d6, wt * e_r * sign)
                np.add.at(kap, d6, wt * k_r * sign)
            self._downstand = (eps, kap, g.steel_offset_m + g.steel_zc_m)

    def moment(self, u: np.ndarray) -> np.ndarray:
        return self.vector @ u

    def strain_vector(self, z_m: float = 0.0) -> np.ndarray:
        """The row ``r`` (all DOFs) with ``strain = r @ u`` at height ``z_m`` above the girder's
        bottom face, tension positive.

        Plane form: ``(z_na - z) M / (E I)``. Downstand form: ``u' + d w''`` with ``d`` the
        depth of the point below the deck's mid-surface (the girder's bottom face is
        ``steel_offset + steel_zc`` below it), ``u'`` the deck-level axial strain and ``w''``
        the curvature of the girder member's own fields (mean of the two members at a node)."""
        if self._downstand is not None:
            eps, kap, d_bottom = self._downstand
            return eps + (d_bottom - z_m) * kap
        if not np.isfinite(self.z_na_m):
            raise ValueError(f"girder line {self.girder + 1} has no z_na: strain needs the "
                             "neutral-axis height (z_na) in the bridge file")
        return (self.z_na_m - z_m) * self.vector / self.EI

    def strain(self, u: np.ndarray, z_m: float = 0.0) -> np.ndarray:
        return self.strain_vector(z_m) @ u


def midspan_points(model: Model):
    """(x, y) of the midspan point of every girder line (on the oblique mesh's mid cross-section)."""
    b = model.bridge
    s = 0.5 * b.span_m
    y = model.grid.y_m
    return s + y * np.tan(b.skew_rad), y
