"""Coupled vehicle-bridge time integration (thesis section 3.4).

Newmark's average-acceleration method (beta = 1/4, gamma = 1/2; Newmark 1959, thesis eqs.
3.103-3.104), unconditionally stable, so the time step is chosen for accuracy: a warning is
issued when ``dt`` exceeds 1/20 of the period of the highest mode the outputs must resolve
(the modal cut-off).

Two bridge representations share one formulation:

* ``method="modal"`` (default): modal superposition of the modes below the cut-off
  (``cutoff_hz``, default 3 x ``f_max_hz``), and at least one per girder line
  (:func:`modal_floor`);
* ``method="full"``: every free DOF, the effective stiffness factored once (banded Cholesky).

Wheel forces come from the tire deflection: road profile plus bridge displacement at the
contact point through the same interpolation as the load transfer (thesis eq. 3.105). Per step
the wheel forces are solved for directly (the bridge and vehicle blocks eliminated), and the
leaf springs' hysteresis and any loss of contact are iterated to a tolerance; the iterations
per step are reported. Time t = 0 is when the first axle crosses the first bearing line.
"""
from __future__ import annotations

import hashlib
import math
import time as _time
import warnings
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from . import kernels
from .assembly import Model
from .loads import point_operator
from .modal import modal_damping_ratios, rayleigh_coefficients, solve_modes
from .response import GirderGauge, midspan_points
from .units import IN
from .road import RoadTracks, road_for_run
from .vehicles import Vehicle

BETA, GAMMA = 0.25, 0.5


@dataclass
class Output:
    """Named response rows: each a linear map of the bridge's displacement vector."""

    names: list
    kinds: list           # "w" (displacement point) or "strain"
    rows: sp.csr_matrix   # (n_out, n_free)


@dataclass
class SimulationResult:
    """The time histories of one run of :func:`simulate` (SI units throughout).

    Parameters
    ----------
    time_s : numpy.ndarray
        The time axis (s), n_steps + 1 values; t = 0 when the front axle reaches the deck.
    front_axle_x_m : numpy.ndarray
        The front axle's x (m) at every step.
    disp, vel, acc : dict
        Output name -> history of the displacement (m), strain (-) or slope (rad), and of its
        first and second time derivatives.
    wheel_force_n : numpy.ndarray
        Wheel forces (N, compressive positive), (n_steps + 1, n_wheels).
    contact : numpy.ndarray
        Contact flags (bool), (n_steps + 1, n_wheels).
    body_z_m, body_a_m_s2 : numpy.ndarray
        The vehicle bodies' vertical displacement (m) and acceleration (m/s^2) at their
        centres of gravity, (n_steps + 1, n_bodies).
    iterations : numpy.ndarray
        Leaf-spring and contact iterations per step.
    dt_s : float
        The time step (s).
    method : str
        ``"modal"`` or ``"full"``.
    n_modes : int
        The modes kept (modal path) or the free DOFs (full path).
    cutoff_hz : float
        The modal cut-off (Hz).
    frequencies_hz : numpy.ndarray
        The kept modes' frequencies (Hz; empty on the full path).
    wall_s, kernel_s, operators_s, setup_s : float
        Wall times (s): the whole run, the coupled kernel, the per-step wheel operators (and
        their modal projection), the modes (or the damping modes and the factorisation).
    lost_contact : list of (int, float)
        (wheel, first time in s) of every lift-off.
    vehicle_dof : numpy.ndarray or None
        With ``record_vehicle``: (n_steps + 1, n_dof, 3), x, x', x''.
    modal_state : numpy.ndarray or None
        Modal path: (n_steps + 1, n_modes, 3), q, q', q''.
    """

    time_s: np.ndarray
    front_axle_x_m: np.ndarray
    disp: dict            # output name -> displacement history (m) or strain (-)
    vel: dict
    acc: dict
    wheel_force_n: np.ndarray      # (n_steps + 1, n_wheels), compressive positive
    contact: np.ndarray            # (n_steps + 1, n_wheels) bool
    body_z_m: np.ndarray           # (n_steps + 1, n_bodies)
    body_a_m_s2: np.ndarray
    iterations: np.ndarray         # per step
    dt_s: float
    method: str
    n_modes: int
    cutoff_hz: float
    frequencies_hz: np.ndarray
    wall_s: float
    kernel_s: float
    operators_s: float        # per-step wheel operators (and their modal projection)
    setup_s: float            # modes, or damping modes and the factorisation (full path)
    lost_contact: list = field(default_factory=list)   # (wheel, first time) of every lift-off
    vehicle_dof: np.ndarray | None = None              # (n_steps+1, n_dof, 3): x, x', x''
    modal_state: np.ndarray | None = None              # (n_steps+1, n_modes, 3): q, q', q''

    @property
    def steps(self) -> int:
        return len(self.time_s) - 1


def sensor_outputs(model: Model, sensors) -> Output:
    """Output rows for gauges, each a linear map of the free DOFs.

    A ``"disp"`` or ``"accel"`` gauge reads the vertical motion of the deck at (x, y) through
    the load-transfer operator (thesis eqs. 3.24-3.30; the result's ``disp`` / ``acc``
    entries), ``"strain"`` the bending strain of girder line ``girder`` at span position x,
    height z above its bottom face, ``(z_na - z) M / EI`` (thesis section 3.1.9), ``"tilt"``
    the girder's slope dw/dx at x (rad).

    Parameters
    ----------
    model : Model
        The assembled bridge.
    sensors : list of tuple
        ``(name, kind, girder, x_m, y_m, z_m)``: kind ``"disp"``, ``"accel"``, ``"strain"``
        or ``"tilt"``; ``girder`` 0-based; ``x_m`` measured along the span on the girder line
        (oblique mesh: add y tan(skew) for the deck coordinate), m.

    Returns
    -------
    Output
        The named rows (n_sensors x n_free).
    """
    g = model.grid
    f2f = model.full_to_free
    tan = math.tan(model.bridge.skew_rad)
    names, kinds, rows = [], [], []
    for name, kind, girder, x, y, z in sensors:
        r = np.zeros(model.n_free)
        if kind in ("disp", "accel"):
            d, c = point_operator(g, [x + y * tan], [y])
            ok = f2f[d[0]] >= 0
            np.add.at(r, f2f[d[0]][ok], c[0][ok])
            kinds.append("w")
        elif kind == "tilt":
            yk = g.y_m[girder]
            d, c, dc = point_operator(g, [x + yk * tan], [yk], derivative=True)
            ok = f2f[d[0]] >= 0
            np.add.at(r, f2f[d[0]][ok], dc[0][ok])
            kinds.append("tilt")
        elif kind == "strain":
            gauge = GirderGauge(model, girder, x)
            z_na = model.bridge.girders[girder].z_na_m
            if not (np.isfinite(z_na) or model.grid.downstand):
                raise ValueError(f"sensor {name}: girder line {girder + 1} has no z_na for strain")
            r = gauge.strain_vector(z)[model.free]
            kinds.append("strain")
        else:
            raise ValueError(f"sensor {name}: kind {kind!r} is not disp, accel, tilt or strain")
        names.append(name)
        rows.append(r)
    return Output(names, kinds, sp.csr_matrix(np.array(rows)))


def default_outputs(model: Model) -> Output:
    """Midspan deflection of every girder line and bottom-face strain where z_na is known.

    Parameters
    ----------
    model : Model
        The assembled bridge.

    Returns
    -------
    Output
        Rows ``mid_g1..`` (m) and ``strain_mid_g1..`` (-) on the free DOFs.
    """
    g = model.grid
    xm, ym = midspan_points(model)
    d, c = point_operator(g, xm, ym)
    names, kinds, rows = [], [], []
    f2f = model.full_to_free
    for k in range(g.n_girders):
        r = np.zeros(model.n_free)
        np.add.at(r, f2f[d[k]], np.where(f2f[d[k]] >= 0, c[k], 0.0))
        names.append(f"mid_g{k + 1}"); kinds.append("w"); rows.append(r)
    for k, gl in enumerate(model.bridge.girders):
        if np.isfinite(gl.z_na_m):
            gauge = GirderGauge(model, k, model.bridge.span_m / 2)
            r = gauge.strain_vector(0.0)[model.free]
            names.append(f"strain_mid_g{k + 1}"); kinds.append("strain"); rows.append(r)
    return Output(names, kinds, sp.csr_matrix(np.array(rows)))


def modal_floor(model: Model) -> int:
    """The fewest modes the default modal path keeps, whatever the cut-off: the larger of

    * the modes the damping model is anchored on (Rayleigh or Caughey: its highest anchor);
    * one mode per girder line. A grillage of n girder lines has its modes in families of n,
      one per transverse shape of the lines' deflections, for each number of longitudinal
      half-waves; the first family (one half-wave) carries nearly all of a wheel's
      deflection, the more so off the centre line. A member of it left above the cut-off
      keeps its static share through the mode-acceleration correction but not the free
      vibration each wheel sets going in it as it rolls onto the span (the load ramps up at
      v dphi/dx: an undamped oscillation of about v (pi / L) / omega of its static share,
      which no quasi-static correction holds). On a short, stiff span the first family
      reaches past 3 f_max: on the five-girder grid of ``benchmarks/modal_accuracy.py`` at
      f1 = 30 Hz (modes 30.0, 30.3, 32.1, 38.7 and 52.1 Hz, then 120-129 Hz) the fifth is
      above the 48 Hz default cut-off, and leaving it out put 0.29 % of the midspan peak
      into the deflection at 30 m/s (0.15 % at 15 m/s: proportional to v), 0.017 % with it
      (book chapter 3, 3.4 "Long, flexible spans: the modes left out").

    The count is the first family only when its n modes are the lowest n, which holds unless
    the deck's transverse stiffness is so low that the first family reaches the second's
    (above 4 f1 on a simply supported span).

    Parameters
    ----------
    model : Model
        The assembled bridge.

    Returns
    -------
    int
        The number of lowest modes kept at the least.
    """
    d = model.bridge.damping
    anchored = max(d.modes) if d.model in ("rayleigh", "caughey") else 1
    return max(anchored, model.grid.n_girders)


def modes_below(model: Model, cutoff_hz: float, n_modes: int | None = None):
    """The modes the modal path integrates: those up to the cut-off, and at least those the
    damping model is anchored on (the Rayleigh or Caughey modes; book chapter 3, sections
    3.1.6 "Damping" and 3.4 "Time stepping and its verification").

    Solved once per model and request (kept in ``model.cache``): runs on one model share them.
    Without ``n_modes`` the eigensolver is asked for a growing number of modes until the last
    lies above the cut-off (modal density grows about linearly with frequency).

    Parameters
    ----------
    model : Model
        The assembled bridge (:func:`grillage_lib.assembly.assemble`).
    cutoff_hz : float
        The modal cut-off (Hz): every mode at or below it is kept.
    n_modes : int, optional
        A fixed number of lowest modes instead of the cut-off.

    Returns
    -------
    Modes
        Frequencies (Hz, increasing) and mass-normalised shapes on the free DOFs
        (:class:`grillage_lib.modal.Modes`).
    """
    key = ("modes", float(cutoff_hz), n_modes)
    if key in model.cache:
        return model.cache[key]
    if n_modes is not None:
        modes = solve_modes(model, n_modes)
    else:
        n_min = min(modal_floor(model), model.n_free - 2)
        n = max(40, n_min)
        while True:
            modes = solve_modes(model, n)
            if modes.frequencies_hz[-1] > cutoff_hz or n >= model.n_free - 2:
                keep = max(n_min, int(np.sum(modes.frequencies_hz <= cutoff_hz)))
                modes = type(modes)(modes.frequencies_hz[:keep], modes.shapes[:, :keep])
                break
            # modal density grows about linearly with frequency: aim past the cut-off
            n = min(int(n * 1.3 * cutoff_hz / modes.frequencies_hz[-1]) + 8, model.n_free - 2)
    model.cache[key] = modes
    return modes


def _residual_static_response(model, outputs, phi_ext, omega, OP, dofs, coef, G):
    """Outputs of the truncated modes' static response to the wheel loads at every step:
    ``O (K^-1 - Phi W^-2 Phi^T) f(t)``, f = -sum_i b_i G_i (mode-acceleration correction)."""
    rows = outputs.rows.tocsr()
    key = ("static_flex", rows.shape, hashlib.sha1(rows.indptr.tobytes() + rows.indices.tobytes()
                                                   + rows.data.tobytes()).hexdigest())
    if key not in model.cache:
        col, row = _stiffness_band_factor(model)          # K^-1 O^T, the factor F_r uses too
        O_T = np.asarray(rows.T.todense())
        Zext = np.zeros((O_T.shape[0] + 1, O_T.shape[1]))
        z = np.zeros(O_T.shape[0])
        for j in range(O_T.shape[1]):
            kernels.banded_cholesky_solve(col, row, np.ascontiguousarray(O_T[:, j]), z)
            Zext[:-1, j] = z
        model.cache[key] = Zext
    Zext = model.cache[key]
    out_z = np.zeros((dofs.shape[0], Zext.shape[1]))
    out_q = np.zeros((dofs.shape[0], phi_ext.shape[1]))
    kernels.wheel_load_projections(dofs, coef, np.ascontiguousarray(G), Zext, phi_ext, out_z, out_q)
    return -out_z + out_q @ (OP / omega**2).T


def _stiffness_band_factor(model):
    """The banded Cholesky factor ``K = U^T U`` of the free-DOF stiffness in the layouts of
    :func:`kernels.band_factor_layouts`, factored once per model (``model.cache``): the
    static output correction and the residual flexibility share it."""
    if "K_band" not in model.cache:
        U = sla.cholesky_banded(_upper_band(model.K.tocoo()), lower=False)
        model.cache["K_band"] = kernels.band_factor_layouts(U)
    return model.cache["K_band"]


_GRAM_BLOCK = 32   # columns per product in the block Gram matrix (BLAS-3 size vs skipped zeros)


def _static_flexibility_block(model, T):
    """``K^-1`` on the rows and columns ``T`` (increasing free DOF numbers): ``X^T X`` with
    ``X = U^-T E_T`` one forward sweep of the banded Cholesky factor ``K = U^T U``
    (:func:`_stiffness_band_factor`) for all the unit vectors together
    (:func:`kernels.banded_forward_block`). Column b of X is zero above row ``T[b]`` (U^T is
    lower triangular), so the product is formed by blocks of columns from the first row any
    of them reaches, lower triangle only (about a third of the full product's flops when T
    spreads over the DOFs)."""
    col, row = _stiffness_band_factor(model)
    T = np.ascontiguousarray(T, dtype=np.int64)
    m = T.size
    X = np.zeros((col.shape[0], m))
    kernels.banded_forward_block(col, row, T, X)
    R = np.empty((m, m))
    for c0 in range(0, m, _GRAM_BLOCK):
        c1 = min(c0 + _GRAM_BLOCK, m)
        r0 = int(T[c0])
        B = X[r0:, c0:].T @ X[r0:, c0:c1]                  # rows c0.., columns c0..c1
        R[c0:, c0:c1] = B
        R[c0:c1, c0:] = B.T
    return R


def _residual_flexibility(model, phi, omega, X, Y, coef):
    """The truncated modes' wheel-to-wheel flexibility (m/N) at every step with a wheel on the
    deck: ``F_r(x) = L(x) (K^-1 - Phi Omega^-2 Phi^T) L(x)^T``, ``L(x)`` the deck operators of
    the wheels' contact points (deck coordinates ``X``, ``Y``: step x wheel, m; ``coef``
    their operators' coefficients, step x wheel x entry, unused here): the
    mode-acceleration method (Craig and Kurdila 2006, Fundamentals of Structural Dynamics)
    applied to the coupling.

    Exact at every step at the cost of a few flops per wheel pair
    (:func:`kernels.residual_flexibility_exact`): within an element a wheel's operator is a
    cubic in its position (Hermite cubics along the girder, the torsional rotation linear,
    thesis eqs. 3.24-3.30), found here from the operator at four points in each element, so
    the pair's flexibility is ``p(xi_i)^T Q p(xi_k)`` with a 4 x 4 ``Q`` per pair of elements.
    (Interpolating F_r between sampled positions instead is not accurate enough on a
    grillage: the torsional rotation's linear shape puts a kink in F_r at every node, and on
    the five-girder grid of ``benchmarks/modal_accuracy.py`` at 20 Hz the body acceleration
    was 1.5 % of its peak off the independent reference with 4 samples per element.)
    ``K^-1`` is needed only on the DOFs the wheels touch: a block from the banded factor of
    K (:func:`_static_flexibility_block`); the block less the kept modes' share is kept in
    ``model.cache`` by content (the DOFs and the modes), so runs on one model and lane (a
    sweep's speeds, vehicles) reuse it. Returns ``(first, F_r)``: the first step with a
    wheel on the deck and F_r from it to the last such step (steps x wheels x wheels; a
    wheel off the deck has none); F_r is empty when no wheel reaches the deck."""
    n1, nw = X.shape
    tan = math.tan(model.bridge.skew_rad)
    sn = np.asarray(model.grid.s_m, float)
    n_el = sn.size - 1
    S = X - Y * tan                                          # along the girder lines
    on = (S >= sn[0]) & (S <= sn[-1])                        # on the deck (the operator's rule)
    rows = np.flatnonzero(on.any(axis=1))
    if rows.size == 0:
        return 0, np.zeros((0, nw, nw))
    first, last = int(rows[0]), int(rows[-1])
    S = S[first:last + 1]
    e = np.clip(np.searchsorted(sn, S, side="right") - 1, 0, n_el - 1)
    xi = np.clip((S - sn[e]) / (sn[e + 1] - sn[e]), 0.0, 1.0)
    on = on[first:last + 1]
    elem = np.where(on, e, -1)
    # each wheel's operator in each element it visits, as a cubic in xi (exact from 4 points)
    yw = np.asarray(Y[first], float)
    xs = sn[:-1, None] + np.diff(sn)[:, None] * _XI_FIT[None, :]            # (element, 4)
    Xq = xs[None, :, :] + (yw * tan)[:, None, None]
    Yq = np.broadcast_to(yw[:, None, None], Xq.shape)
    d, c, _ = _free_operator(model, Xq.ravel(), Yq.ravel())
    ne = d.shape[1]
    d = d.reshape(nw, n_el, 4, ne)
    c = c.reshape(nw, n_el, 4, ne)
    A_cf = np.einsum("jp,wepk->wekj", _XI_FIT_INV, c)        # (wheel, element, entry, power)
    A_dof = d[:, :, 0, :]
    visited = np.zeros((nw, n_el), bool)
    visited[np.broadcast_to(np.arange(nw), elem.shape)[on], elem[on]] = True
    used = visited[:, :, None] & (np.abs(A_cf).max(axis=3) > 0.0) & (A_dof >= 0)
    touched = np.zeros(model.n_free, bool)
    touched[A_dof[used]] = True
    T = np.flatnonzero(touched)
    Fr = np.zeros((last - first + 1, nw, nw))
    if T.size == 0:
        return first, Fr
    pT = phi[T] / omega
    key = ("residual_flex", hashlib.sha1(T.tobytes() + pT.tobytes()).hexdigest())
    if key not in model.cache:
        model.cache[key] = np.ascontiguousarray(_static_flexibility_block(model, T) - pT @ pT.T)
    R = model.cache[key]
    where = np.full(model.n_free, -1, np.int64)              # free DOF -> row of R
    where[T] = np.arange(T.size)
    A_row = np.where(used, where[np.maximum(A_dof, 0)], -1)
    A_cf = np.ascontiguousarray(np.where(used[..., None], A_cf, 0.0))
    kernels.residual_flexibility_exact(np.ascontiguousarray(elem), np.ascontiguousarray(xi),
                                       np.ascontiguousarray(A_row), A_cf, R, Fr)
    return first, Fr


_XI_FIT = np.array([0.125, 0.375, 0.625, 0.875])   # points in an element: its operator's cubic
_XI_FIT_INV = np.linalg.inv(np.vander(_XI_FIT, 4, increasing=True))


def residual_wheel_flexibility(model, phi, omega, X, Y, coef):
    """The truncated modes' wheel-to-wheel flexibility at every step (m/N), as the coupling
    sees it (:func:`_residual_flexibility`): wheels at deck coordinates ``X``, ``Y`` (step x
    wheel, m) with operator coefficients ``coef`` (step x wheel x entry). Zero for a wheel off
    the span. Returns an array (n_steps + 1, n_wheels, n_wheels)."""
    first, F = _residual_flexibility(model, phi, omega, X, Y, coef)
    out = np.zeros((X.shape[0], X.shape[1], X.shape[1]))
    out[first:first + F.shape[0]] = F
    return out


def _free_operator(model, x, y):
    """Point operator and its x-derivative on free DOF numbers (fixed DOFs -> -1, coefficient 0)."""
    d, c, dc = point_operator(model.grid, x, y, derivative=True)
    f = model.full_to_free[d]
    fixed = f < 0
    c[fixed] = 0.0
    dc[fixed] = 0.0
    return f, c, dc


@dataclass(frozen=True)
class WheelPath:
    """The run's time axis and where every wheel is at every step (deck coordinates, m).

    ``t = dt (k - n0)``, k = 0..n_steps, so that t = 0 (first axle on the first bearing line)
    is a step; ``X``, ``Y`` (step x wheel) the contact points; ``dofs``, ``coef``, ``dcoef``
    (step x wheel x entry) their wheel-load operators on the free DOFs and the operators'
    x-derivatives (thesis eqs. 3.24-3.30; a fixed DOF is -1 with coefficient 0).
    """

    t: np.ndarray
    x_front: np.ndarray
    X: np.ndarray
    Y: np.ndarray
    dofs: np.ndarray
    coef: np.ndarray
    dcoef: np.ndarray

    @property
    def n_steps(self) -> int:
        return len(self.t) - 1


@dataclass(frozen=True)
class RoadAtWheels:
    """The road surface under every wheel at every step: elevation ``z`` (m), its rate
    ``v = dz/dx * dx/dt`` (m/s, ``dx/dt`` the speed signed by the direction) and its second rate ``a`` (m/s^2; zero: rigid contact runs only
    on a smooth road). Arrays step x wheel."""

    z: np.ndarray
    v: np.ndarray
    a: np.ndarray


@dataclass(frozen=True)
class VehicleMatrices:
    """The vehicle's side of the coupled Newmark step (thesis section 3.3, eqs. 3.103-3.104).

    ``M``, ``C`` (kg, N s/m) and ``Kv_hat_inv``, the inverse of the effective stiffness
    ``K_env + a0 M + a1 C`` with the leaf springs on their envelope slope; ``tire_B`` (wheel x
    DOF) the tires' map of the vehicle DOFs, ``leaf_B`` the leaf springs'; tire and leaf
    constants per wheel or spring (N/m, N s/m, N); ``rigid`` the wheels with rigid contact,
    ``nolift`` those that may not lose contact, ``rigid_mass`` the unsprung mass riding a rigid
    contact (kg); ``x0`` the static equilibrium on the road at the start (m); ``static_n`` the
    static wheel loads (N). A moving-force vehicle has no DOFs: empty matrices.
    """

    M: np.ndarray
    C: np.ndarray
    Kv_hat_inv: np.ndarray
    tire_B: np.ndarray
    leaf_B: np.ndarray
    tire_k: np.ndarray
    tire_c: np.ndarray
    rigid: np.ndarray
    nolift: np.ndarray
    rigid_mass: np.ndarray
    leaf_k: np.ndarray
    leaf_fc: np.ndarray
    leaf_beta: np.ndarray
    x0: np.ndarray
    static_n: np.ndarray

    @property
    def n_dof(self) -> int:
        return self.M.shape[0]


@dataclass(frozen=True)
class ModalBasis:
    """The kept modes as the modal kernel takes them: shapes ``phi`` (free DOF x mode), with a
    row of zeros appended for fixed DOFs (``phi_ext``), circular frequencies ``omega`` (rad/s)
    and modal damping ratios ``zeta`` (thesis section 3.1.6)."""

    phi: np.ndarray
    phi_ext: np.ndarray
    omega: np.ndarray
    zeta: np.ndarray


@dataclass(frozen=True)
class Crossing:
    """A crossing as both paths' kernels take it, the bridge apart: the wheels' path and the
    road under them, the vehicle's matrices, and the step's controls (the time step ``dt_s``,
    s; the speed, m/s; ``tol``, the per-step convergence of the leaf-spring and contact
    iteration relative to the leaf forces, and ``max_iter``, the most iterations per step)."""

    path: WheelPath
    road: RoadAtWheels
    vehicle: VehicleMatrices
    dt_s: float
    speed_m_s: float
    tol: float
    max_iter: int


@dataclass(frozen=True)
class FullOperators:
    """The full-DOF path's bridge operators: the banded Cholesky factor of the effective
    stiffness ``K_hat = (1 + a1 alpha_1) K + (a0 + a1 alpha_0) M`` in the kernel's layouts
    (``band_col``, ``band_row``), ``M`` in CSR with sorted indices, and the Rayleigh
    coefficients ``alpha_0`` (1/s), ``alpha_1`` (s) of ``C = alpha_0 M + alpha_1 K``."""

    band_col: np.ndarray
    band_row: np.ndarray
    M: sp.csr_matrix
    alpha_0: float
    alpha_1: float


@dataclass(frozen=True)
class CoupledRun:
    """What the coupled kernel returns: wheel forces (N, compressive positive), contact flags
    and iterations per step, the vehicle's DOF histories (step x DOF x (x, x', x'')), and on
    the modal path the modal state (step x mode x (q, q', q'')), on the full-DOF path the
    outputs' histories ``response`` = (U, V, A), each step x output; ``kernel_s`` its wall
    time."""

    wheel_force_n: np.ndarray
    contact: np.ndarray
    iterations: np.ndarray
    vehicle_dof: np.ndarray
    kernel_s: float
    modal_state: np.ndarray | None = None
    response: tuple | None = None


def check_run(model: Model, vehicle: Vehicle, speed_m_s: float, dt_s: float, method: str,
              road, cutoff_hz: float | None, f_max_hz: float, direction: int):
    """Check a run's settings and fix its modal cut-off.

    The time step is guarded against the cut-off: Newmark's average acceleration is stable
    at any step, so ``dt`` is limited for accuracy only, to 1/20 of the period of the highest
    mode the outputs must resolve (a warning beyond it; book chapter 3, "Time-step
    convergence").

    Parameters
    ----------
    model : Model
        The bridge model.
    vehicle : Vehicle
        The vehicle.
    speed_m_s : float
        The speed (m/s); must be positive.
    dt_s : float
        The time step (s); must be positive.
    method : str
        ``"modal"`` or ``"full"``.
    road : None, str, RoadTracks or path
        The road as :func:`simulate` takes it; ``"none"`` (any case) is a smooth road.
    cutoff_hz : float or None
        The modal cut-off (Hz), or None for 3 ``f_max_hz``.
    f_max_hz : float
        The highest frequency the outputs must resolve (Hz).
    direction : int
        +1 (toward +x) or -1.

    Returns
    -------
    road : None, RoadTracks, str or path
        ``road`` with ``"none"`` read as None (a smooth road).
    cutoff : float
        The modal cut-off (Hz).
    """
    if not speed_m_s > 0:
        raise ValueError(f"speed: expected a positive speed, got {speed_m_s}")
    if not dt_s > 0:
        raise ValueError(f"dt: expected a positive time step, got {dt_s}")
    if method not in ("modal", "full"):
        raise ValueError(f"method: expected 'modal' or 'full', got {method!r}")
    if isinstance(road, str) and road.strip().lower() == "none":
        road = None
    if road is not None and np.any(vehicle.rigid_contact):
        raise ValueError("a vehicle with rigid contact (no tire_k) can only run with "
                         "--roughness none: give its axles a tire_k")
    cutoff = 3.0 * f_max_hz if cutoff_hz is None else float(cutoff_hz)
    if dt_s > 1.0 / (20.0 * cutoff):
        warnings.warn(f"dt = {dt_s:g} s exceeds 1/(20 f) = {1 / (20 * cutoff):.3g} s of the "
                      f"highest mode to resolve ({cutoff:.3g} Hz): reduce dt or f_max_hz",
                      stacklevel=3)
    if direction not in (1, -1):
        raise ValueError(f"direction: expected +1 or -1, got {direction}")
    return road, cutoff


def wheel_path(model: Model, vehicle: Vehicle, speed_m_s: float, y_lane_m: float, dt_s: float,
               approach_m: float, free_vibration_s: float, direction: int) -> WheelPath:
    """The time axis and every wheel's contact point and load operator at every step.

    The front axle crosses the first bearing line (``direction=1``) or the far one
    (``direction=-1``) at t = 0; the run starts at least ``approach_m`` before it (rounded up
    to a whole step) and ends ``free_vibration_s`` after the last axle has left the deck
    (skew included). Heading -x, the vehicle's left (+y of the vehicle) is -y of the deck.
    The operators are those of the load transfer (thesis eqs. 3.24-3.30), so that the wheel
    forces and the bridge's displacement under the wheels are consistent (eq. 3.105).

    Parameters
    ----------
    model : Model
        The bridge model.
    vehicle : Vehicle
        The vehicle (its wheels' positions relative to the front axle).
    speed_m_s : float
        The speed (m/s).
    y_lane_m : float
        The y of the vehicle's centre line (m).
    dt_s : float
        The time step (s).
    approach_m : float
        The distance run before the front axle reaches the deck (m).
    free_vibration_s : float
        The time run after the last axle has left the deck (s).
    direction : int
        +1 (toward +x) or -1.

    Returns
    -------
    WheelPath
        Time axis, front-axle position, contact points and their operators.
    """
    b = model.bridge
    wx, wy = vehicle.wheel_x_m, y_lane_m + vehicle.wheel_y_m
    x_far = b.span_m + np.max(np.abs(wy)) * abs(math.tan(b.skew_rad)) if wy.size else b.span_m
    n0 = int(math.ceil(approach_m / (speed_m_s * dt_s) - 1e-9))
    t_end = (x_far + wx.max()) / speed_m_s + free_vibration_s
    n_steps = n0 + int(math.ceil(t_end / dt_s))
    t = dt_s * (np.arange(n_steps + 1) - n0)
    x_front, X, Y = wheel_positions(b, vehicle, speed_m_s, y_lane_m, direction, t)
    dofs, coef, dcoef = (a.reshape(n_steps + 1, vehicle.n_wheels, -1)
                         for a in _free_operator(model, X.ravel(), Y.ravel()))
    return WheelPath(t, x_front, X, Y, dofs, coef, dcoef)


def wheel_positions(bridge, vehicle: Vehicle, speed_m_s: float, y_lane_m: float,
                    direction: int, t: np.ndarray):
    """The front axle's position and every wheel's contact point (m) at times ``t`` (s), 0 when
    the front axle meets the first bearing line it crosses (:func:`wheel_path`'s convention):
    returns ``(x_front (n_t,), X (n_t, n_wheels), Y (n_t, n_wheels))``."""
    t = np.asarray(t, dtype=float)
    if direction == 1:
        x_front = speed_m_s * t
        X = x_front[:, None] - vehicle.wheel_x_m[None, :]
        wy = y_lane_m + vehicle.wheel_y_m
    else:
        x_front = bridge.span_m + y_lane_m * math.tan(bridge.skew_rad) - speed_m_s * t
        X = x_front[:, None] + vehicle.wheel_x_m[None, :]
        wy = y_lane_m - vehicle.wheel_y_m
    return x_front, X, np.broadcast_to(wy, X.shape)


def travel_velocity(path: WheelPath, speed_m_s: float) -> float:
    """The wheels' dx/dt (m/s): ``+speed`` on a +x run, ``-speed`` on a -x run (the front
    axle's own travel tells which). The road's rate under a wheel and the convective part of
    the contact point's deck velocity (``dx/dt`` times the deck's slope) both carry it."""
    return speed_m_s if path.x_front[-1] >= path.x_front[0] else -speed_m_s


def road_at_wheels(road, vehicle: Vehicle, path: WheelPath, speed_m_s: float,
                   seed: int) -> RoadAtWheels:
    """The road profile under every wheel at every step (thesis section 3.2).

    A class letter or a profile file becomes a two-track surface over the run's x range
    (:func:`grillage_lib.road.road_for_run`: ISO 8608, the tracks at the vehicle's gauge, 1.8 m
    for a single track); the left and right wheels follow their tracks. The rate is
    ``dz/dx * dx/dt``, ``dx/dt = +speed`` on a +x run and ``-speed`` on a -x run.

    Parameters
    ----------
    road : None, RoadTracks, str or path
        None (smooth), a :class:`~grillage_lib.road.RoadTracks`, an ISO 8608 class letter or a
        profile file.
    vehicle : Vehicle
        The vehicle (its wheels' sides).
    path : WheelPath
        The wheels' contact points.
    speed_m_s : float
        The speed (m/s).
    seed : int
        The random profile's seed.

    Returns
    -------
    RoadAtWheels
        Elevation (m), rate (m/s) and second rate (m/s^2, zero) at the wheels, step x wheel.
    """
    X = path.X
    if road is not None and not isinstance(road, RoadTracks):
        track = float(np.ptp(vehicle.wheel_y_m)) if vehicle.n_wheels > 1 and \
            np.ptp(vehicle.wheel_y_m) > 0 else 1.8
        road = road_for_run(road, seed=seed, x_min_m=float(X.min()) - 1.0,
                            x_max_m=float(X.max()) + 1.0, track_spacing_m=track)
    if road is not None:
        side = np.sign(vehicle.wheel_y_m)
        rz, rs = road.at(X.ravel(), np.broadcast_to(side, X.shape).ravel())
        road_z = rz.reshape(X.shape)
        road_v = (rs * travel_velocity(path, speed_m_s)).reshape(X.shape)
    else:
        road_z = np.zeros(X.shape)
        road_v = np.zeros(X.shape)
    return RoadAtWheels(road_z, road_v, np.zeros(X.shape))


def vehicle_matrices(vehicle: Vehicle, dt_s: float, road_z0: np.ndarray | None) -> VehicleMatrices:
    """The vehicle's matrices for the coupled Newmark step (thesis section 3.3).

    The effective stiffness ``K_env + a0 M + a1 C`` (Newmark's a0 = 1/(beta dt^2),
    a1 = gamma/(beta dt), eqs. 3.103-3.104) takes the leaf springs at their envelope slope
    ``leaf_k`` (their hysteresis is iterated per step in the kernel); the start is the static
    equilibrium on the road under the tires ``(K_env + B^T k_t B) x0 = B^T k_t r(0)``.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (a moving-force vehicle has no DOFs).
    dt_s : float
        The time step (s).
    road_z0 : numpy.ndarray or None
        The road under each wheel at the first step (m), or None on a smooth road.

    Returns
    -------
    VehicleMatrices
        The vehicle's operators, tire and leaf constants, and start.
    """
    nw = vehicle.n_wheels
    nv = vehicle.n_dof
    rigid = ~np.isfinite(vehicle.tire_k) if vehicle.is_dynamic else np.zeros(0, bool)
    a = kernels.newmark_constants(dt_s, BETA, GAMMA)
    if nv:
        Mv, Cv, Kv = (np.ascontiguousarray(m, dtype=float) for m in (vehicle.M, vehicle.C, vehicle.K))
        Lf = np.ascontiguousarray(vehicle.leaf_B, dtype=float).reshape(-1, nv)
        leaf_k = np.asarray(vehicle.leaf_k, float)
        K_env = Kv + Lf.T @ (leaf_k[:, None] * Lf)
        Kv_hat_inv = np.linalg.inv(K_env + a[0] * Mv + a[1] * Cv)
        Bt = np.ascontiguousarray(vehicle.tire_B, dtype=float)
        tk = np.where(rigid, 0.0, vehicle.tire_k).astype(float)
        tc = np.asarray(vehicle.tire_c, float)
        Kst = K_env + Bt.T @ (tk[:, None] * Bt)
        x0 = np.linalg.solve(Kst, Bt.T @ (tk * road_z0)) if road_z0 is not None else np.zeros(nv)
        leaf_fc, leaf_beta = np.asarray(vehicle.leaf_fc, float), np.asarray(vehicle.leaf_beta, float)
    else:
        Mv = Cv = Kv_hat_inv = np.zeros((0, 0))
        Bt = np.zeros((nw, 0)); Lf = np.zeros((0, 0))
        tk = tc = np.zeros(nw); leaf_k = leaf_fc = np.zeros(0); leaf_beta = np.ones(0)
        x0 = np.zeros(0)
        rigid = np.zeros(nw, bool)
    nolift = np.asarray(vehicle.rigid_contact, bool) if nv else np.zeros(nw, bool)
    m_rig = np.asarray(vehicle.wheel_rigid_mass_kg, float) if nv else np.zeros(nw)
    return VehicleMatrices(Mv, Cv, Kv_hat_inv, Bt, Lf, tk, tc, rigid, nolift, m_rig, leaf_k,
                           leaf_fc, leaf_beta, x0, np.asarray(vehicle.wheel_static_n, float))


def modal_basis(model: Model, modes) -> ModalBasis:
    """The kept modes and their damping ratios as the modal kernel takes them.

    Parameters
    ----------
    model : Model
        The bridge model (its damping model, thesis section 3.1.6).
    modes : Modes
        The kept modes (:func:`modes_below`).

    Returns
    -------
    ModalBasis
        Shapes (with the fixed DOFs' zero row), circular frequencies (rad/s), damping ratios.
    """
    phi = modes.shapes
    omega = modes.omega
    zeta = modal_damping_ratios(model.bridge.damping, omega)
    phi_ext = np.ascontiguousarray(np.vstack([phi, np.zeros((1, len(omega)))]))
    return ModalBasis(phi, phi_ext, omega, zeta)


def _coupling_histories(crossing: Crossing):
    """Zeroed histories the kernels fill: wheel forces (N), contact flags and iterations per
    step, and the vehicle's DOFs (step x DOF x (x, x', x''))."""
    n1, nw = crossing.path.X.shape
    return (np.zeros((n1, nw)), np.zeros((n1, nw), dtype=np.bool_), np.zeros(n1, dtype=np.int64),
            np.zeros((n1, crossing.vehicle.n_dof, 3)))


def modal_run(basis: ModalBasis, crossing: Crossing, Fr_first: int,
              Fr: np.ndarray) -> CoupledRun:
    """The coupled run in modal coordinates (:func:`kernels.coupled_modal`).

    Per step: Newmark's average acceleration on ``q'' + 2 zeta omega q' + omega^2 q = Phi^T f``
    and on the vehicle (eqs. 3.103-3.104), the wheel forces solved for directly from the tire
    deflections (road plus bridge displacement under the wheel, eq. 3.105) with the modes
    left out in series with the tires through their flexibility ``F_r`` (from step
    ``Fr_first``), the leaf springs' hysteresis and any loss of contact iterated to ``tol``.

    Parameters
    ----------
    basis : ModalBasis
        The kept modes.
    crossing : Crossing
        The wheels' path, the road, the vehicle and the step's controls.
    Fr_first : int
        The first step of ``Fr``.
    Fr : numpy.ndarray
        The residual wheel-to-wheel flexibility (m/N), step x wheel x wheel (empty: none).

    Returns
    -------
    CoupledRun
        Wheel forces, contact, iterations, vehicle and modal states.
    """
    c, path, road, veh = crossing, crossing.path, crossing.road, crossing.vehicle
    n1 = path.X.shape[0]
    F, contact, iters, x_hist = _coupling_histories(crossing)
    q_hist = np.zeros((n1, len(basis.omega), 3))
    t0 = _time.perf_counter()
    kernels.coupled_modal(basis.omega, basis.zeta, c.dt_s, BETA, GAMMA, basis.phi_ext,
                          path.dofs, path.coef, path.dcoef, road.z, road.v, road.a,
                          veh.static_n, veh.tire_k, veh.tire_c, veh.rigid, veh.nolift,
                          veh.rigid_mass, veh.M, veh.C, veh.Kv_hat_inv, veh.tire_B, veh.leaf_B,
                          veh.leaf_k, veh.leaf_fc, veh.leaf_beta, veh.x0,
                          travel_velocity(path, c.speed_m_s), c.tol,
                          c.max_iter, q_hist, x_hist, F, contact, iters, Fr_first, Fr)
    return CoupledRun(F, contact, iters, x_hist, _time.perf_counter() - t0, modal_state=q_hist)


def full_operators(model: Model, dt_s: float) -> FullOperators:
    """The full-DOF path's effective stiffness, factored once, and its damping.

    ``K_hat = K + a0 M + a1 C`` with Rayleigh damping ``C = alpha_0 M + alpha_1 K`` (both
    coefficients from the two anchor modes, or stiffness-proportional from the first mode;
    thesis section 3.1.6), a0, a1 Newmark's constants (eqs. 3.103-3.104); factored by banded
    Cholesky (LAPACK upper band storage).

    Parameters
    ----------
    model : Model
        The bridge model; its damping model must be ``rayleigh`` or ``stiffness`` (or zero).
    dt_s : float
        The time step (s).

    Returns
    -------
    FullOperators
        The band factor's layouts, M, and the Rayleigh coefficients.
    """
    K, M = model.K, model.M
    d = model.bridge.damping
    if d.model in ("modal", "caughey") and d.ratio > 0:
        raise ValueError(f"damping.model = {d.model!r} needs method='modal'; the full-DOF "
                         "path takes rayleigh or stiffness damping")
    if d.ratio == 0:
        a0d = a1d = 0.0
    else:
        m_need = max(d.modes) if d.model == "rayleigh" else 1
        w = solve_modes(model, m_need).omega
        if d.model == "rayleigh":
            a0d, a1d = rayleigh_coefficients(w[d.modes[0] - 1], w[d.modes[1] - 1],
                                             d.ratio, d.ratio)
        else:
            a0d, a1d = 0.0, 2 * d.ratio / w[0]
    a = kernels.newmark_constants(dt_s, BETA, GAMMA)
    Khat = ((1 + a[1] * a1d) * K + (a[0] + a[1] * a0d) * M).tocoo()   # K + a0 M + a1 C
    ab_col, ab_row = kernels.band_factor_layouts(sla.cholesky_banded(_upper_band(Khat),
                                                                     lower=False))
    Mc = M.tocsr()
    Mc.sort_indices()
    return FullOperators(ab_col, ab_row, Mc, a0d, a1d)


def full_run(ops: FullOperators, outputs: Output, crossing: Crossing) -> CoupledRun:
    """The coupled run on every free DOF (:func:`kernels.coupled_full`).

    Per step: Newmark's average acceleration on ``M u'' + C u' + K u = f`` (eqs.
    3.103-3.104) with the factored effective stiffness, the wheel forces solved for from the
    tire deflections (eq. 3.105), the leaf springs and contact iterated to ``tol``; the
    outputs' rows applied to u, u', u'' at every step.

    Parameters
    ----------
    ops : FullOperators
        The factored effective stiffness, M and damping.
    outputs : Output
        The response rows.
    crossing : Crossing
        The wheels' path, the road, the vehicle and the step's controls.

    Returns
    -------
    CoupledRun
        Wheel forces, contact, iterations, vehicle state and the outputs' histories.
    """
    c, path, road, veh = crossing, crossing.path, crossing.road, crossing.vehicle
    n1 = path.X.shape[0]
    O = outputs.rows.tocsr()
    F, contact, iters, x_hist = _coupling_histories(crossing)
    U = np.zeros((n1, O.shape[0])); V = np.zeros_like(U); A = np.zeros_like(U)
    t0 = _time.perf_counter()
    kernels.coupled_full(ops.band_col, ops.band_row, ops.M.indptr, ops.M.indices, ops.M.data,
                         ops.alpha_0, ops.alpha_1, c.dt_s, BETA, GAMMA, path.dofs, path.coef,
                         path.dcoef, road.z, road.v, road.a, veh.static_n, veh.tire_k,
                         veh.tire_c, veh.rigid, veh.nolift, veh.rigid_mass, veh.M, veh.C,
                         veh.Kv_hat_inv, veh.tire_B, veh.leaf_B, veh.leaf_k, veh.leaf_fc,
                         veh.leaf_beta, veh.x0, travel_velocity(path, c.speed_m_s), c.tol,
                         c.max_iter, O.indptr, O.indices, O.data, U, V, A, x_hist, F, contact,
                         iters)
    return CoupledRun(F, contact, iters, x_hist, _time.perf_counter() - t0, response=(U, V, A))


def run_outputs(vehicle: Vehicle, path: WheelPath, run: CoupledRun):
    """The run's wheel forces and contact as reported, the lift-offs, and the bodies' motion.

    A moving-force vehicle's wheel forces are its static loads, always in contact. A wheel
    has lost contact where its contact flag is off or its force is tensile; each wheel's first
    such time is reported (and warned of). The bodies' vertical motion at their centres of
    gravity is ``body_z_B`` applied to the vehicle's DOFs (thesis section 3.3).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    path : WheelPath
        The run's time axis.
    run : CoupledRun
        The kernel's result.

    Returns
    -------
    wheel_force_n : numpy.ndarray
        Wheel forces (N, compressive positive), step x wheel.
    contact : numpy.ndarray
        Contact flags, step x wheel.
    lost : list of (int, float)
        (wheel, first time in s) of every wheel that lost contact.
    body_z_m, body_a_m_s2 : numpy.ndarray
        The bodies' vertical displacement (m) and acceleration (m/s^2), step x body.
    """
    F, contact = run.wheel_force_n, run.contact
    if not vehicle.is_dynamic:
        F = np.array(np.broadcast_to(np.asarray(vehicle.wheel_static_n, float), F.shape))
        contact = np.ones(contact.shape, dtype=np.bool_)
    lost = []
    for i in range(vehicle.n_wheels):
        off = np.flatnonzero(~contact[:, i] | (F[:, i] < 0))
        if off.size:
            lost.append((i, float(path.t[off[0]])))
    if lost:
        warnings.warn(f"{len(lost)} wheel(s) lost contact, first at t = "
                      f"{min(l[1] for l in lost):.3f} s", stacklevel=3)
    x_hist = run.vehicle_dof
    if vehicle.n_dof and vehicle.body_z_B.size:
        body_z = x_hist[:, :, 0] @ vehicle.body_z_B.T
        body_a = x_hist[:, :, 2] @ vehicle.body_z_B.T
    else:
        body_z = body_a = np.zeros((path.n_steps + 1, 0))
    return F, contact, lost, body_z, body_a


def simulate(model: Model, vehicle: Vehicle, speed_m_s: float, *, lane_offset_m=None,
             road=None, seed: int = 1, dt_s: float = 0.001, approach_m: float = 100 * IN,
             free_vibration_s: float = 1.0, method: str = "modal", f_max_hz: float = 16.0,
             cutoff_hz: float | None = None, n_modes: int | None = None,
             outputs: Output | None = None, tol: float = 1e-6, max_iter: int = 50,
             record_vehicle: bool = False, direction: int = 1,
             static_correction: bool = True,
             residual_flexibility: bool = True) -> SimulationResult:
    """Run the vehicle across the bridge at constant speed and return the time histories.

    The run is done in named steps: :func:`check_run` (settings, cut-off, time-step guard),
    :func:`wheel_path` (time axis and the wheels' operators, eqs. 3.24-3.30),
    :func:`road_at_wheels` (section 3.2), :func:`vehicle_matrices` (section 3.3), together a
    :class:`Crossing`; then the
    modal path (:func:`modes_below`, :func:`modal_basis`, the residual flexibility,
    :func:`modal_run`, the outputs with their static correction) or the full-DOF path
    (:func:`full_operators`, :func:`full_run`); last :func:`run_outputs`. Newmark's average
    acceleration (eqs. 3.103-3.104) and the wheel forces from the tire deflections (eq. 3.105)
    are in the kernels (book chapter 3, section 3.4).

    ``f_max_hz`` is the highest frequency the outputs must resolve; the modal cut-off
    (``cutoff_hz``) defaults to 3 times it (at least one mode per girder line is kept:
    :func:`modal_floor`). Deflections and strains converge fast with the
    cut-off (mode-acceleration correction); raw accelerations do not, since a load moving
    across the grid's nodes excites high modes: on I-287 under HS20 forces at 60 mph the raw
    acceleration peak is 7.9 % off the full-DOF one at the default 48 Hz, 3.3 % at 100 Hz and
    0.4 % at 150 Hz, while accelerations low-passed at ``f_max_hz`` agree to 0.6 % at the
    default (``benchmarks/vs_opensees.py``). For raw peak accelerations give ``cutoff_hz``
    (and a ``dt_s`` the time-step guard accepts) or ``method="full"``. ``tol`` is the per-step
    convergence of the leaf-spring and contact iteration, relative to the leaf forces: 1e-6
    changes the body acceleration of the HS20 tractor-semitrailer over I-287 by 3e-6 of its
    peak against 1e-12 (benchmarks).

    The modes above the cut-off are not dropped on the modal path: they respond
    quasi-statically. ``static_correction`` adds their share to the displacement-type outputs
    (``O (K^-1 - Phi Omega^-2 Phi^T) f(t)``, mode-acceleration method) and
    ``residual_flexibility`` lets the wheels of a dynamic vehicle feel it in the interaction:
    the wheel-to-wheel flexibility of the modes left out (:func:`residual_wheel_flexibility`)
    joins the per-step wheel-force solve, in series with the tires. Without it a long,
    flexible span with few modes below the cut-off is too stiff under the wheels (2.2 % of the
    body acceleration on a 2 Hz beam line with 4 modes at 30 m/s, 0.03 % with it;
    ``benchmarks/modal_accuracy.py``).
    The two are separate: the coupling term changes the wheel forces only, the output
    correction maps the (corrected) forces to the outputs, so nothing is counted twice.
    It is chosen over a mode-count floor because a short wheelbase on a long span needs the
    flexibility of very high modes under each wheel (book chapter 3).

    Parameters
    ----------
    model : Model
        The assembled bridge (:func:`grillage_lib.assembly.assemble`).
    vehicle : Vehicle
        The vehicle (:func:`grillage_lib.files.vehicle_file.load_vehicle`, or a moving force or
        sprung mass of :mod:`grillage_lib.vehicles`).
    speed_m_s : float
        The constant speed (m/s), positive.
    lane_offset_m : float, optional
        The y of the vehicle's centre line (m); default midway between the deck edges.
    road : None, RoadTracks, str or path, optional
        The surface: None or ``"none"`` (smooth), a :class:`~grillage_lib.road.RoadTracks`, an
        ISO 8608 class letter ``"A"``..``"H"`` (a random two-track profile, reproducible from
        ``seed``, long enough for the whole run) or a measured profile file
        (:func:`grillage_lib.road.read_profile`, x in bridge coordinates).
    seed : int, optional
        The random road profile's seed.
    dt_s : float, optional
        The time step (s).
    approach_m : float, optional
        The distance run before the front axle reaches the deck (m; 100 in by default).
    free_vibration_s : float, optional
        The time run after the last axle has left the deck (s).
    method : {"modal", "full"}, optional
        Modal superposition below the cut-off, or every free DOF (banded Cholesky).
    f_max_hz : float, optional
        The highest frequency the outputs must resolve (Hz).
    cutoff_hz : float, optional
        The modal cut-off (Hz); default 3 ``f_max_hz``.
    n_modes : int, optional
        A fixed number of modes in place of the cut-off.
    outputs : Output, optional
        The response rows (:func:`sensor_outputs`); default :func:`default_outputs`.
    tol : float, optional
        The per-step convergence of the leaf-spring and contact iteration (relative).
    max_iter : int, optional
        The most iterations per step.
    record_vehicle : bool, optional
        Keep the vehicle's DOF histories in the result.
    direction : {1, -1}, optional
        Toward +x (t = 0 when the first axle crosses the first bearing line) or toward -x
        (t = 0 at the far bearing line).
    static_correction : bool, optional
        Add the modes left out to the displacement-type outputs (modal path).
    residual_flexibility : bool, optional
        Let the wheels feel the modes left out (modal path, dynamic vehicles).

    Returns
    -------
    SimulationResult
        The time axis, the outputs' displacement, velocity and acceleration histories, the
        wheel forces and contact, the bodies' motion, the iterations per step and the
        timings of the steps.
    """
    t_wall = _time.perf_counter()
    road, cutoff = check_run(model, vehicle, speed_m_s, dt_s, method, road, cutoff_hz,
                             f_max_hz, direction)
    y_lane = model.bridge.centre_y_m if lane_offset_m is None else float(lane_offset_m)
    t_ops = _time.perf_counter()
    path = wheel_path(model, vehicle, speed_m_s, y_lane, dt_s, approach_m, free_vibration_s,
                      direction)
    road_w = road_at_wheels(road, vehicle, path, speed_m_s, seed)
    veh = vehicle_matrices(vehicle, dt_s, road_w.z[0] if road is not None else None)
    crossing = Crossing(path, road_w, veh, dt_s, speed_m_s, tol, max_iter)
    outputs = outputs or default_outputs(model)
    operators_s = _time.perf_counter() - t_ops
    if method == "modal":
        t_modes = _time.perf_counter()
        modes = modes_below(model, cutoff, n_modes)
        setup_s = _time.perf_counter() - t_modes
        t_proj = _time.perf_counter()
        basis = modal_basis(model, modes)
        if residual_flexibility and veh.n_dof:
            Fr_first, Fr = _residual_flexibility(model, basis.phi, basis.omega, path.X, path.Y,
                                                 path.coef)
        else:
            Fr_first, Fr = 0, np.zeros((0, vehicle.n_wheels, vehicle.n_wheels))
        operators_s += _time.perf_counter() - t_proj
        run = modal_run(basis, crossing, Fr_first, Fr)
        OP = outputs.rows @ basis.phi                # (n_out, n_m)
        q = run.modal_state
        U, V, A = q[:, :, 0] @ OP.T, q[:, :, 1] @ OP.T, q[:, :, 2] @ OP.T
        if static_correction:
            U += _residual_static_response(model, outputs, basis.phi_ext, basis.omega, OP,
                                           path.dofs, path.coef, run.wheel_force_n)
        n_m, freqs = len(basis.omega), modes.frequencies_hz
    else:
        t_modes = _time.perf_counter()
        ops = full_operators(model, dt_s)
        setup_s = _time.perf_counter() - t_modes     # damping modes and the factorisation
        run = full_run(ops, outputs, crossing)
        U, V, A = run.response
        n_m, freqs = model.n_free, np.array([])
    F, contact, lost, body_z, body_a = run_outputs(vehicle, path, run)
    names = outputs.names
    return SimulationResult(
        time_s=path.t, front_axle_x_m=path.x_front, disp={n: U[:, i] for i, n in enumerate(names)},
        vel={n: V[:, i] for i, n in enumerate(names)}, acc={n: A[:, i] for i, n in enumerate(names)},
        wheel_force_n=F, contact=contact, body_z_m=body_z, body_a_m_s2=body_a,
        iterations=run.iterations, dt_s=dt_s, method=method, n_modes=n_m, cutoff_hz=cutoff,
        frequencies_hz=freqs, wall_s=_time.perf_counter() - t_wall, kernel_s=run.kernel_s,
        operators_s=operators_s, setup_s=setup_s, lost_contact=lost,
        vehicle_dof=run.vehicle_dof if record_vehicle else None, modal_state=run.modal_state)


def _upper_band(A: sp.coo_matrix) -> np.ndarray:
    """LAPACK upper band storage of a symmetric sparse matrix."""
    upper = A.row <= A.col
    r, c, v = A.row[upper], A.col[upper], A.data[upper]
    u = int((c - r).max()) if len(r) else 0
    ab = np.zeros((u + 1, A.shape[0]))
    np.add.at(ab, (u + r - c, c), v)
    return ab
