"""Grid (grillage) element matrices: bending in the vertical plane plus St Venant torsion.

Degrees of freedom per node, in global axes (z up, right-handed):
``w`` (vertical displacement), ``rx`` (rotation about global x), ``ry`` (rotation about global y).
A member from node i to node j lies at angle ``alpha`` from the global x axis. In its local axes
(x' along the member, y' = z x x') the node's DOFs are ``w``, the twist ``t = rx'`` and the
slope ``phi = dw/dx' = -ry'``. The transformation (thesis eq. 3.11, Weaver and Gere 1990,
sec. 4.4) is, per node::

    [w, t, phi] = T [w, rx, ry],   T = [[1, 0, 0], [0, c, s], [0, s, -c]],   c, s = cos, sin(alpha)

Local stiffness (thesis eq. 3.8; Przemieniecki 1968, ch. 5), in the order
``[w1, t1, phi1, w2, t2, phi2]``: Euler-Bernoulli bending with ``EI`` and torsion with ``GJ``.
Consistent mass (thesis eq. 3.9): the Hermite beam mass ``m L / 420 [156, 22L, 54, -13L; ...]``
plus the torsional inertia ``I0 L / 6 [[2, 1], [1, 2]]`` (only where a polar mass is given).
Lumped mass (thesis eq. 3.10): ``m L / 2`` on each end's ``w`` and ``I0 L / 2`` on its twist.
"""
from __future__ import annotations

import numpy as np

W, RX, RY = 0, 1, 2   # DOF offsets within a node


def transformation(alpha):
    """6x6 transformation from global ``[w, rx, ry]`` x2 to local ``[w, t, phi]`` x2 (eq. 3.11).

    ``alpha`` may be an array of member angles (rad); the result then has shape (n, 6, 6).
    """
    alpha = np.asarray(alpha, dtype=float)
    c, s = np.cos(alpha), np.sin(alpha)
    T = np.zeros(alpha.shape + (6, 6))
    for o in (0, 3):
        T[..., o, o] = 1.0
        T[..., o + 1, o + 1] = c
        T[..., o + 1, o + 2] = s
        T[..., o + 2, o + 1] = s
        T[..., o + 2, o + 2] = -c
    return T


def local_stiffness(L, EI, GJ):
    """Local grid-element stiffness ``[w1, t1, phi1, w2, t2, phi2]`` (thesis eq. 3.8).

    Bending: ``EI / L^3 [[12, 6L, -12, 6L], [6L, 4L^2, -6L, 2L^2], ...]`` on ``(w, phi)``;
    torsion: ``GJ / L [[1, -1], [-1, 1]]`` on ``t``. Arrays broadcast to shape (n, 6, 6).
    """
    L, EI, GJ = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (L, EI, GJ)))
    k = np.zeros(L.shape + (6, 6))
    b = EI / L**3
    wp = [0, 2, 3, 5]                         # bending DOFs w1, phi1, w2, phi2
    kb = np.array([[12, 6, -12, 6], [6, 4, -6, 2], [-12, -6, 12, -6], [6, 2, -6, 4]], float)
    lp = np.array([0, 1, 0, 1])               # power of L in each row/col factor
    for a in range(4):
        for c in range(4):
            k[..., wp[a], wp[c]] = b * kb[a, c] * L ** (lp[a] + lp[c])
    t = GJ / L
    k[..., 1, 1] = k[..., 4, 4] = t
    k[..., 1, 4] = k[..., 4, 1] = -t
    return k


def local_mass(L, m, I0, lumped=False):
    """Local grid-element mass (thesis eqs. 3.9 consistent, 3.10 lumped).

    ``m`` mass per length (kg/m), ``I0`` torsional mass moment of inertia per length (kg m^2/m).
    """
    L, m, I0 = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (L, m, I0)))
    M = np.zeros(L.shape + (6, 6))
    if lumped:
        M[..., 0, 0] = M[..., 3, 3] = m * L / 2
        M[..., 1, 1] = M[..., 4, 4] = I0 * L / 2
        return M
    f = m * L / 420.0
    wp = [0, 2, 3, 5]
    mb = np.array([[156, 22, 54, -13], [22, 4, 13, -3], [54, 13, 156, -22],
                   [-13, -3, -22, 4]], float)
    lp = np.array([0, 1, 0, 1])
    for a in range(4):
        for c in range(4):
            M[..., wp[a], wp[c]] = f * mb[a, c] * L ** (lp[a] + lp[c])
    t = I0 * L / 6.0
    M[..., 1, 1] = M[..., 4, 4] = 2 * t
    M[..., 1, 4] = M[..., 4, 1] = t
    return M


def to_global(k_local, alpha):
    """``T^T k T`` for one or many members."""
    T = transformation(alpha)
    return np.einsum("...ji,...jk,...kl->...il", T, k_local, T)


def hermite(xi, L):
    """Hermite shape functions for ``w`` on ``(w1, phi1, w2, phi2)`` (thesis eq. 3.32)."""
    xi = np.asarray(xi, dtype=float)
    return np.stack([1 - 3 * xi**2 + 2 * xi**3,
                     L * (xi - 2 * xi**2 + xi**3),
                     3 * xi**2 - 2 * xi**3,
                     L * (-xi**2 + xi**3)], axis=-1)


def hermite_slope(xi, L):
    """d/dx of :func:`hermite` (1/m on w, dimensionless on phi)."""
    xi = np.asarray(xi, dtype=float)
    return np.stack([(-6 * xi + 6 * xi**2) / L,
                     1 - 4 * xi + 3 * xi**2,
                     (6 * xi - 6 * xi**2) / L,
                     -2 * xi + 3 * xi**2], axis=-1)


# ---- the downstand form: in-plane DOFs, eccentric girders and the deck's membrane --------
_GAUSS3 = (np.array([0.5 - 0.5 * np.sqrt(0.6), 0.5, 0.5 + 0.5 * np.sqrt(0.6)]),
           np.array([5.0, 8.0, 5.0]) / 18.0)


def _eccentric_rows(L, xi):
    """Generalised-strain rows at ``xi`` of an eccentric beam element, on the local
    ``[u1, u2, b, w1, phi1, w2, phi2]`` (``b`` the bubble mode ``4 xi (1 - xi)`` of ``u``):
    the deck-level axial strain ``u'`` and the curvature ``w''`` (1/m)."""
    eps = np.zeros(L.shape + (7,))
    kap = np.zeros(L.shape + (7,))
    eps[..., 0], eps[..., 1] = -1.0 / L, 1.0 / L
    eps[..., 2] = 4.0 * (1.0 - 2.0 * xi) / L
    kap[..., 3] = (-6.0 + 12.0 * xi) / L**2
    kap[..., 4] = (-4.0 + 6.0 * xi) / L
    kap[..., 5] = (6.0 - 12.0 * xi) / L**2
    kap[..., 6] = (-2.0 + 6.0 * xi) / L
    return eps, kap


def _eccentric_k7(L, EA, ES, ED):
    """The eccentric element's stiffness on ``[u1, u2, b, w1, phi1, w2, phi2]`` before the
    bubble ``b`` is condensed (3-point Gauss, exact for these fields)."""
    L, EA, ES, ED = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (L, EA, ES, ED)))
    k7 = np.zeros(L.shape + (7, 7))
    for xi, wt in zip(*_GAUSS3):
        e, c = _eccentric_rows(L, xi)
        k7 += wt * L[..., None, None] * (
            EA[..., None, None] * e[..., :, None] * e[..., None, :]
            + ES[..., None, None] * (e[..., :, None] * c[..., None, :]
                                     + c[..., :, None] * e[..., None, :])
            + ED[..., None, None] * c[..., :, None] * c[..., None, :])
    return k7


def eccentric_beam_stiffness(L, EA, ES, ED):
    """Axial and bending stiffness of a longitudinal member whose parts lie off the deck's
    mid-surface (Hambly 1991, ch. 5, the downstand grillage), on local ``[u1, w1, phi1, u2, w2,
    phi2]`` (``u`` along the member at deck level, ``phi = dw/dx``).

    A part ``j`` of axial rigidity ``EA_j`` and own flexural rigidity ``EI_j`` whose centroid
    is ``e_j`` below the deck has the strain ``u' + e_j w''`` at its centroid, so the strain
    energy per length is ``(EA u'^2 + 2 ES u' w'' + ED w''^2) / 2`` with ``EA = sum EA_j``,
    ``ES = sum EA_j e_j`` and ``ED = sum (EI_j + EA_j e_j^2)``: the composite section's
    rigidities about the deck level (``ED - ES^2 / EA`` is the transformed section's ``E I``).
    ``u`` is linear plus a quadratic bubble, condensed out, so that the axial strain can vary
    linearly along the element as the curvature does (without it the element locks under a
    varying moment); ``w`` is the Hermite cubic. Exact (3-point Gauss) for these fields.
    """
    k7 = _eccentric_k7(L, EA, ES, ED)
    keep = [0, 1, 3, 4, 5, 6]
    kb = k7[..., 2, 2]
    safe = np.where(kb > 0, kb, 1.0)
    cond = (k7[..., keep, :][..., :, keep]
            - np.where(kb > 0, 1.0, 0.0)[..., None, None]
            * k7[..., keep, 2][..., :, None] * k7[..., 2, keep][..., None, :]
            / safe[..., None, None])
    order = [0, 2, 3, 1, 4, 5]        # [u1, u2, w1, phi1, w2, phi2] -> [u1, w1, phi1, u2, w2, phi2]
    return cond[..., order, :][..., :, order]


def eccentric_strain_rows(L, EA, ES, xi):
    """The deck-level axial strain ``u'`` and the curvature ``w''`` at ``xi`` of
    :func:`eccentric_beam_stiffness`'s element, as rows on its local ``[u1, w1, phi1, u2, w2,
    phi2]`` (the bubble recovered from its condensation: ``b = -(k_bb)^-1 k_b. q``), so that the
    strain at depth ``d`` below the deck is ``(eps + d kap) @ q``."""
    L = np.asarray(L, dtype=float)
    k7 = _eccentric_k7(L, EA, ES, 0.0)[2]          # the bubble's row (ED does not enter it)
    e, c = _eccentric_rows(L[None], xi)
    e, c = e[0], c[0]
    keep = [0, 1, 3, 4, 5, 6]
    eps = e[keep] - (e[2] * k7[keep] / k7[2] if k7[2] > 0 else 0.0)
    order = [0, 2, 3, 1, 4, 5]
    return eps[order], c[keep][order]


def eccentric_mass(L, m, me, me2, lumped=False):
    """In-plane inertia of a longitudinal member with parts off the deck level, on local
    ``[u1, v1, w1, t1, phi1, u2, v2, w2, t2, phi2]`` (``t`` the twist ``rx``).

    A part of mass ``m_j`` per length, ``e_j`` below the deck, moves along the span with
    ``u + e_j w'`` and across with ``v + e_j t`` (for the member along global x): kinetic
    energy ``(m u'^2 + 2 me u' w'' + me2 w''^2) / 2`` with ``m = sum m_j``, ``me = sum m_j e_j``,
    ``me2 = sum m_j e_j^2`` (dots for time derivatives), and the same across with the twist.
    The vertical inertia is :func:`local_mass`'s. Consistent: ``u``, ``v`` and the twist linear,
    ``w`` Hermite; lumped: half the member at each end."""
    L, m, me, me2 = (float(v) for v in (L, m, me, me2))
    M = np.zeros((10, 10))
    if lumped:
        for o in (0, 5):
            blk = 0.5 * L * np.array([[m, me], [me, me2]])
            for a, ia in enumerate((o, o + 4)):         # along: u with phi (= w')
                for b, ib in enumerate((o, o + 4)):
                    M[ia, ib] += blk[a, b]
            for a, ia in enumerate((o + 1, o + 3)):     # across: v with the twist
                for b, ib in enumerate((o + 1, o + 3)):
                    M[ia, ib] += blk[a, b]
        return M
    xs, ws = np.polynomial.legendre.leggauss(4)
    for x_, wt in zip(0.5 * (xs + 1), 0.5 * ws):
        lin = np.array([1 - x_, x_])
        hp = hermite_slope(x_, L)                      # w' on (w1, phi1, w2, phi2)
        along = np.zeros(10); slope = np.zeros(10); across = np.zeros(10); twist = np.zeros(10)
        along[[0, 5]] = lin
        slope[[2, 4, 7, 9]] = hp
        across[[1, 6]] = lin
        twist[[3, 8]] = lin
        for a_, b_ in ((along, slope), (across, twist)):
            M += wt * L * (m * np.outer(a_, a_) + me * (np.outer(a_, b_) + np.outer(b_, a_))
                           + me2 * np.outer(b_, b_))
    return M


def membrane_stiffness(xy, E, nu, t):
    """In-plane (plane-stress) stiffness of a four-node deck panel with Wilson's incompatible
    modes (Wilson, Taylor, Doherty and Ghaboussi 1973; with Taylor, Beresford and Wilson's
    1976 centre-Jacobian correction, so that it passes the patch test), on ``[u1, v1, ..., u4,
    v4]``. ``xy`` (4, 2): the corners counter-clockwise (m); ``E`` (Pa), ``nu``, ``t`` (m).

    The incompatible modes ``1 - xi^2`` and ``1 - eta^2`` let the panel bend in its plane
    without the bilinear element's shear locking; they are condensed out."""
    xy = np.asarray(xy, dtype=float)
    D = E * t / (1 - nu**2) * np.array([[1, nu, 0], [nu, 1, 0], [0, 0, (1 - nu) / 2]])
    sx = np.array([-1, 1, 1, -1], float)
    sy = np.array([-1, -1, 1, 1], float)
    J0 = 0.25 * np.array([[sx @ xy[:, 0], sx @ xy[:, 1]],
                          [sy @ xy[:, 0], sy @ xy[:, 1]]])
    J0inv, det0 = np.linalg.inv(J0), np.linalg.det(J0)
    k = np.zeros((12, 12))
    g = 1 / np.sqrt(3)
    for xi in (-g, g):
        for eta in (-g, g):
            dN = 0.25 * np.array([sx * (1 + sy * eta), sy * (1 + sx * xi)])   # d/dxi, d/deta
            J = dN @ xy
            det = np.linalg.det(J)
            dxy = np.linalg.solve(J, dN)                 # d/dx, d/dy of the 4 shape functions
            dinc = (det0 / det) * (J0inv @ np.array([[-2 * xi, 0.0], [0.0, -2 * eta]]))
            B = np.zeros((3, 12))
            for a in range(4):
                B[0, 2 * a] = dxy[0, a]
                B[1, 2 * a + 1] = dxy[1, a]
                B[2, 2 * a], B[2, 2 * a + 1] = dxy[1, a], dxy[0, a]
            for a in range(2):
                B[0, 8 + 2 * a] = dinc[0, a]
                B[1, 9 + 2 * a] = dinc[1, a]
                B[2, 8 + 2 * a], B[2, 9 + 2 * a] = dinc[1, a], dinc[0, a]
            k += B.T @ D @ B * det
    kcc, kci, kii = k[:8, :8], k[:8, 8:], k[8:, 8:]
    return kcc - kci @ np.linalg.solve(kii, kci.T)
