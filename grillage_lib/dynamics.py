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
    """Output rows for gauges: ``sensors`` is a list of ``(name, kind, girder, x_m, y_m, z_m)``
    with kind ``"disp"`` or ``"accel"`` (vertical motion of the deck at (x, y): the result's
    ``disp`` / ``acc`` entries), ``"strain"`` (girder line ``girder`` (0-based) at span position
    x, height z above its bottom face) or ``"tilt"`` (the girder's slope dw/dx at x, rad).
    ``x_m`` is measured along the span on the girder line (oblique mesh: add y tan(skew) for
    the deck coordinate)."""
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
            if not np.isfinite(z_na):
                raise ValueError(f"sensor {name}: girder line {girder + 1} has no z_na for strain")
            r = gauge.vector[model.free] * (z_na - z) / gauge.EI
            kinds.append("strain")
        else:
            raise ValueError(f"sensor {name}: kind {kind!r} is not disp, accel, tilt or strain")
        names.append(name)
        rows.append(r)
    return Output(names, kinds, sp.csr_matrix(np.array(rows)))


def default_outputs(model: Model) -> Output:
    """Midspan deflection of every girder line and bottom-face strain where z_na is known."""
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
            r = gauge.vector[model.free] * gl.z_na_m / gauge.EI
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


def _modes_below(model: Model, cutoff_hz: float, n_modes: int | None):
    """The modes up to the cut-off, and at least :func:`modal_floor` of them (the damping
    model's anchors, one per girder line).

    Solved once per model and request (kept in ``model.cache``): runs on one model share them.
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


def simulate(model: Model, vehicle: Vehicle, speed_m_s: float, *, lane_offset_m=None,
             road=None, seed: int = 1, dt_s: float = 0.001, approach_m: float = 100 * IN,
             free_vibration_s: float = 1.0, method: str = "modal", f_max_hz: float = 16.0,
             cutoff_hz: float | None = None, n_modes: int | None = None,
             outputs: Output | None = None, tol: float = 1e-6, max_iter: int = 50,
             record_vehicle: bool = False, direction: int = 1,
             static_correction: bool = True,
             residual_flexibility: bool = True) -> SimulationResult:
    """Run the vehicle across the bridge at constant speed and return the time histories.

    ``speed_m_s`` > 0, toward +x (``direction=1``) or toward -x (``direction=-1``: t = 0 when
    the first axle crosses the far bearing line); ``lane_offset_m`` is the y of the vehicle's
    centre line
    (default midway between the deck edges). ``road`` is the surface: None (smooth), a
    :class:`~grillage_lib.road.RoadTracks`, an ISO 8608 class letter ``"A"``..``"H"`` (a random
    two-track profile, reproducible from ``seed``, long enough for the whole run) or a measured
    profile file (:func:`grillage_lib.road.read_profile`, x in bridge coordinates).
    ``f_max_hz`` is the highest frequency the outputs must resolve; the modal cut-off
    (``cutoff_hz``) defaults to 3 times it (at least one mode per girder line is kept:
    :func:`modal_floor`). Deflections and strains converge fast with the
    cut-off (mode-acceleration correction); raw accelerations do not, since a load moving
    across the grid's nodes excites high modes: on I-287 under HS20 forces at 60 mph the raw
    acceleration peak is 7.9 % off the full-DOF one at the default 48 Hz, 3.3 % at 100 Hz and
    0.4 % at 150 Hz, while accelerations low-passed at ``f_max_hz`` agree to 0.6 % at the
    default (``benchmarks/vs_opensees.py``). For raw peak accelerations give ``cutoff_hz``
    (and a ``dt_s`` the time-step guard accepts) or ``method="full"``. ``tol`` is the per-step convergence of the leaf-spring and
    contact iteration, relative to the leaf forces: 1e-6 changes the body acceleration of the
    HS20 tractor-semitrailer over I-287 by 3e-6 of its peak against 1e-12 (benchmarks).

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
    """
    t_wall = _time.perf_counter()
    b = model.bridge
    if not speed_m_s > 0:
        raise ValueError(f"speed: expected a positive speed, got {speed_m_s}")
    if not dt_s > 0:
        raise ValueError(f"dt: expected a positive time step, got {dt_s}")
    if method not in ("modal", "full"):
        raise ValueError(f"method: expected 'modal' or 'full', got {method!r}")
    y_lane = b.centre_y_m if lane_offset_m is None else float(lane_offset_m)
    rigid = ~np.isfinite(vehicle.tire_k) if vehicle.is_dynamic else np.zeros(0, bool)
    if isinstance(road, str) and road.strip().lower() == "none":
        road = None
    if road is not None and np.any(vehicle.rigid_contact):
        raise ValueError("a vehicle with rigid contact (no tire_k) can only run with "
                         "--roughness none: give its axles a tire_k")
    cutoff = 3.0 * f_max_hz if cutoff_hz is None else float(cutoff_hz)
    if dt_s > 1.0 / (20.0 * cutoff):
        warnings.warn(f"dt = {dt_s:g} s exceeds 1/(20 f) = {1 / (20 * cutoff):.3g} s of the "
                      f"highest mode to resolve ({cutoff:.3g} Hz): reduce dt or f_max_hz",
                      stacklevel=2)

    # --- time axis and wheel positions
    wx, wy = vehicle.wheel_x_m, y_lane + vehicle.wheel_y_m
    x_far = b.span_m + np.max(np.abs(wy)) * abs(math.tan(b.skew_rad)) if wy.size else b.span_m
    # the time grid holds t = 0 exactly (first axle on the first bearing line); the start lies
    # at least approach_m before it (rounded up to a whole step)
    n0 = int(math.ceil(approach_m / (speed_m_s * dt_s) - 1e-9))
    t_end = (x_far + wx.max()) / speed_m_s + free_vibration_s
    n_steps = n0 + int(math.ceil(t_end / dt_s))
    t = dt_s * (np.arange(n_steps + 1) - n0)
    if direction not in (1, -1):
        raise ValueError(f"direction: expected +1 or -1, got {direction}")
    nw = vehicle.n_wheels
    t_ops = _time.perf_counter()
    if direction == 1:
        x_front = speed_m_s * t
        X = x_front[:, None] - wx[None, :]
        Y = np.broadcast_to(wy, X.shape)
    else:                     # heading -x: the vehicle's left (+y of the vehicle) is -y here
        x_front = b.span_m + y_lane * math.tan(b.skew_rad) - speed_m_s * t
        X = x_front[:, None] + wx[None, :]
        wy = y_lane - vehicle.wheel_y_m
        Y = np.broadcast_to(wy, X.shape)
    dofs, coef, dcoef = (a.reshape(n_steps + 1, nw, -1)
                         for a in _free_operator(model, X.ravel(), Y.ravel()))

    # --- road at the wheels
    if road is not None and not isinstance(road, RoadTracks):
        track = float(np.ptp(vehicle.wheel_y_m)) if nw > 1 and np.ptp(vehicle.wheel_y_m) > 0 \
            else 1.8
        road = road_for_run(road, seed=seed, x_min_m=float(X.min()) - 1.0,
                            x_max_m=float(X.max()) + 1.0, track_spacing_m=track)
    if road is not None:
        side = np.sign(vehicle.wheel_y_m)
        rz, rs = road.at(X.ravel(), np.broadcast_to(side, X.shape).ravel())
        road_z = rz.reshape(X.shape)
        road_v = (rs * speed_m_s).reshape(X.shape)
    else:
        road_z = np.zeros(X.shape)
        road_v = np.zeros(X.shape)
    road_a = np.zeros(X.shape)       # rigid contact runs only on a smooth road

    # --- vehicle
    nv = vehicle.n_dof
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
        # static equilibrium on the road at the start
        Kst = K_env + Bt.T @ (tk[:, None] * Bt)
        x0 = np.linalg.solve(Kst, Bt.T @ (tk * road_z[0])) if road is not None else np.zeros(nv)
        leaf_fc, leaf_beta = np.asarray(vehicle.leaf_fc, float), np.asarray(vehicle.leaf_beta, float)
    else:
        Mv = Cv = Kv_hat_inv = np.zeros((0, 0))
        Bt = np.zeros((nw, 0)); Lf = np.zeros((0, 0))
        tk = tc = np.zeros(nw); leaf_k = leaf_fc = np.zeros(0); leaf_beta = np.ones(0)
        x0 = np.zeros(0)
        rigid = np.zeros(nw, bool)
    nolift = np.asarray(vehicle.rigid_contact, bool) if nv else np.zeros(nw, bool)
    m_rig = np.asarray(vehicle.wheel_rigid_mass_kg, float) if nv else np.zeros(nw)
    S = np.asarray(vehicle.wheel_static_n, float)

    outputs = outputs or default_outputs(model)
    F_hist = np.zeros((n_steps + 1, nw))
    contact = np.zeros((n_steps + 1, nw), dtype=np.bool_)
    iters = np.zeros(n_steps + 1, dtype=np.int64)
    x_hist = np.zeros((n_steps + 1, nv, 3))

    operators_s = _time.perf_counter() - t_ops
    if method == "modal":
        t_modes = _time.perf_counter()
        modes = _modes_below(model, cutoff, n_modes)
        modes_s = _time.perf_counter() - t_modes
        t_proj = _time.perf_counter()
        phi = modes.shapes                     # (n_free, n_m)
        omega = modes.omega
        zeta = modal_damping_ratios(b.damping, omega)
        nm = len(omega)
        phi_ext = np.ascontiguousarray(np.vstack([phi, np.zeros((1, nm))]))  # row -1: fixed DOF
        q_hist = np.zeros((n_steps + 1, nm, 3))
        if residual_flexibility and nv:
            Fr_first, Fr = _residual_flexibility(model, phi, omega, X, Y, coef)
        else:
            Fr_first, Fr = 0, np.zeros((0, nw, nw))
        operators_s += _time.perf_counter() - t_proj
        tk0 = _time.perf_counter()
        kernels.coupled_modal(omega, zeta, dt_s, BETA, GAMMA, phi_ext, dofs, coef, dcoef, road_z,
                              road_v, road_a, S, tk, tc, rigid, nolift, m_rig, Mv, Cv, Kv_hat_inv, Bt, Lf, leaf_k, leaf_fc, leaf_beta,
                              x0, speed_m_s, tol, max_iter, q_hist, x_hist, F_hist, contact,
                              iters, Fr_first, Fr)
        kernel_s = _time.perf_counter() - tk0
        OP = outputs.rows @ phi                # (n_out, n_m)
        U = q_hist[:, :, 0] @ OP.T
        V = q_hist[:, :, 1] @ OP.T
        A = q_hist[:, :, 2] @ OP.T
        if static_correction:
            U += _residual_static_response(model, outputs, phi_ext, omega, OP, dofs, coef, F_hist)
        freqs = modes.frequencies_hz
        modal_state = q_hist
    else:
        modal_state = None
        t_modes = _time.perf_counter()
        K, M = model.K, model.M
        d = b.damping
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
        Khat = ((1 + a[1] * a1d) * K + (a[0] + a[1] * a0d) * M).tocoo()   # K + a0 M + a1 C
        ab = _upper_band(Khat)
        ab_col, ab_row = kernels.band_factor_layouts(sla.cholesky_banded(ab, lower=False))
        Mc = M.tocsr()
        Mc.sort_indices()
        O = outputs.rows.tocsr()
        modes_s = _time.perf_counter() - t_modes       # damping modes and the factorisation
        U = np.zeros((n_steps + 1, O.shape[0])); V = np.zeros_like(U); A = np.zeros_like(U)
        tk0 = _time.perf_counter()
        kernels.coupled_full(ab_col, ab_row, Mc.indptr, Mc.indices, Mc.data, a0d, a1d, dt_s, BETA, GAMMA, dofs, coef, dcoef, road_z, road_v, road_a, S, tk, tc, rigid, nolift, m_rig, Mv, Cv, Kv_hat_inv, Bt, Lf, leaf_k,
                             leaf_fc, leaf_beta, x0, speed_m_s, tol, max_iter, O.indptr,
                             O.indices, O.data, U, V, A, x_hist, F_hist, contact, iters)
        kernel_s = _time.perf_counter() - tk0
        nm = model.n_free
        freqs = np.array([])

    names = outputs.names
    disp = {n: U[:, i] for i, n in enumerate(names)}
    vel = {n: V[:, i] for i, n in enumerate(names)}
    acc = {n: A[:, i] for i, n in enumerate(names)}
    if not vehicle.is_dynamic:
        F_hist[:] = S
        contact[:] = True
    lost = []
    for i in range(nw):
        off = np.flatnonzero(~contact[:, i] | (F_hist[:, i] < 0))
        if off.size:
            lost.append((i, float(t[off[0]])))
    if lost:
        warnings.warn(f"{len(lost)} wheel(s) lost contact, first at t = "
                      f"{min(l[1] for l in lost):.3f} s", stacklevel=2)
    if nv and vehicle.body_z_B.size:
        body_z = x_hist[:, :, 0] @ vehicle.body_z_B.T
        body_a = x_hist[:, :, 2] @ vehicle.body_z_B.T
    else:
        body_z = body_a = np.zeros((n_steps + 1, 0))
    return SimulationResult(
        time_s=t, front_axle_x_m=x_front, disp=disp, vel=vel, acc=acc, wheel_force_n=F_hist,
        contact=contact, body_z_m=body_z, body_a_m_s2=body_a, iterations=iters, dt_s=dt_s,
        method=method, n_modes=nm, cutoff_hz=cutoff, frequencies_hz=freqs,
        wall_s=_time.perf_counter() - t_wall, kernel_s=kernel_s, operators_s=operators_s,
        setup_s=modes_s, lost_contact=lost,
        vehicle_dof=x_hist if record_vehicle else None, modal_state=modal_state)


def _upper_band(A: sp.coo_matrix) -> np.ndarray:
    """LAPACK upper band storage of a symmetric sparse matrix."""
    upper = A.row <= A.col
    r, c, v = A.row[upper], A.col[upper], A.data[upper]
    u = int((c - r).max()) if len(r) else 0
    ab = np.zeros((u + 1, A.shape[0]))
    np.add.at(ab, (u + r - c, c), v)
    return ab
