"""Numba kernels: the hot loops of the library, in one place.

Kernels take and return arrays (no Python objects inside) and are compiled with
``cache=True`` so compilation is paid once per machine, not once per process.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def leaf_spring_force(f_prev, d_prev, d_new, k_env, f_c, beta):
    """Leaf-spring force after a deflection step, Fancher et al. (1980) hysteresis (thesis 3.61).

    The force approaches the loading envelope ``k_env d + f_c`` while the deflection grows and
    the unloading envelope ``k_env d - f_c`` while it shrinks, exponentially in the deflection
    change::

        F_new = F_env(d_new) + (F_prev - F_env(d_prev)) exp(-|d_new - d_prev| / beta)

    Deflection ``d`` (m) is the spring's compression measured from static equilibrium, force
    (N) the increment over the static load, so the static state sits midway between the
    envelopes. ``f_c`` (N) is half the width of the friction band and ``beta`` (m) the
    deflection over which the force closes 1/e of its gap to the envelope.
    """
    dd = d_new - d_prev
    if dd == 0.0:
        return f_prev
    if dd > 0.0:
        env_prev = k_env * d_prev + f_c
        env_new = k_env * d_new + f_c
    else:
        env_prev = k_env * d_prev - f_c
        env_new = k_env * d_new - f_c
    f = env_new + (f_prev - env_prev) * math.exp(-abs(dd) / beta)
    # the force never leaves the band between the envelopes
    hi = k_env * d_new + f_c
    lo = k_env * d_new - f_c
    if f > hi:
        f = hi
    elif f < lo:
        f = lo
    return f


# ---- Newmark constants --------------------------------------------------------------------
@njit(cache=True)
def newmark_constants(dt, beta, gamma):
    """a0..a5 of Newmark's method in effective-stiffness form (Clough and Penzien, Table 15-?;
    Bathe 1996 Table 9.3): u'' = a0 (u1-u0) - a2 u0' - a3 u0'', u' = a1 (u1-u0) - a4 u0' - a5 u0''."""
    a0 = 1.0 / (beta * dt * dt)
    a1 = gamma / (beta * dt)
    a2 = 1.0 / (beta * dt)
    a3 = 1.0 / (2.0 * beta) - 1.0
    a4 = gamma / beta - 1.0
    a5 = dt * (gamma / (2.0 * beta) - 1.0)
    return a0, a1, a2, a3, a4, a5


@njit(cache=True)
def newmark_update(u, v, a, u_new, a0, a2, a3, dt, gamma):
    """Advance displacement, velocity and acceleration in place to the solved ``u_new``
    (Newmark: a1 = a0 (u1 - u0) - a2 v0 - a3 a0, v1 = v0 + dt ((1 - gamma) a0 + gamma a1))."""
    for k in range(u.shape[0]):
        acc = a0 * (u_new[k] - u[k]) - a2 * v[k] - a3 * a[k]
        v[k] = v[k] + dt * ((1.0 - gamma) * a[k] + gamma * acc)
        a[k] = acc
        u[k] = u_new[k]


@njit(cache=True)
def _update_contacts(active, rigid, nolift, F, gq, Bt, x_new, S, kap, rho, e):
    """Lift-off where a contact force came out tensile; re-contact where the surface (bridge part
    ``gq``, scaled by 1/kappa, plus road ``rho`` and damper ``e`` terms) presses the wheel again.
    Returns whether the contact set changed."""
    changed = False
    for i in range(F.shape[0]):
        if rigid[i] or nolift[i]:
            continue
        if active[i] and F[i] < 0.0:
            active[i] = False
            changed = True
        elif not active[i]:
            s = gq[i]
            for c in range(Bt.shape[1]):
                s -= Bt[i, c] * x_new[c]
            if S[i] + kap[i] * (rho[i] + e[i] + s) > 0.0:
                active[i] = True
                changed = True
    return changed


@njit(cache=True)
def _commit_leaves(Lf, x, f_new, f_leaf, d_leaf):
    """Store the leaf springs' converged forces and deflections (``Lf @ x``) for the next step."""
    for j in range(Lf.shape[0]):
        d = 0.0
        for c in range(Lf.shape[1]):
            d += Lf[j, c] * x[c]
        f_leaf[j] = f_new[j]
        d_leaf[j] = d


@njit(cache=True)
def _solve_small(A, b):
    """Gaussian elimination with partial pivoting for a small dense system (in place copies)."""
    n = b.shape[0]
    M = A.copy()
    x = b.copy()
    for k in range(n):
        p = k
        big = abs(M[k, k])
        for i in range(k + 1, n):
            if abs(M[i, k]) > big:
                big = abs(M[i, k])
                p = i
        if p != k:
            for j in range(n):
                t = M[k, j]; M[k, j] = M[p, j]; M[p, j] = t
            t = x[k]; x[k] = x[p]; x[p] = t
        piv = M[k, k]
        for i in range(k + 1, n):
            f = M[i, k] / piv
            if f != 0.0:
                for j in range(k, n):
                    M[i, j] -= f * M[k, j]
                x[i] -= f * x[k]
    for k in range(n - 1, -1, -1):
        s = x[k]
        for j in range(k + 1, n):
            s -= M[k, j] * x[j]
        x[k] = s / M[k, k]
    return x


@njit(cache=True)
def _vehicle_step_terms(nv, xv, xvd, xvdd, Mv, Cv, a0, a1, a2, a3, a4, a5):
    """r_v0 = Mv (a0 x + a2 x' + a3 x'') + Cv (a1 x + a4 x' + a5 x'') and h_x (known velocity part)."""
    rv = np.zeros(nv)
    hx = np.empty(nv)
    for i in range(nv):
        hx[i] = -a1 * xv[i] - a4 * xvd[i] - a5 * xvdd[i]
    for i in range(nv):
        s = 0.0
        for j in range(nv):
            s += Mv[i, j] * (a0 * xv[j] + a2 * xvd[j] + a3 * xvdd[j]) \
                + Cv[i, j] * (a1 * xv[j] + a4 * xvd[j] + a5 * xvdd[j])
        rv[i] = s
    return rv, hx


@njit(cache=True)
def _lu_factor(A, piv):
    """In-place LU factorisation with partial pivoting of a small dense matrix."""
    n = A.shape[0]
    for k in range(n):
        p = k
        big = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                big = abs(A[i, k])
                p = i
        piv[k] = p
        if p != k:
            for j in range(n):
                t = A[k, j]; A[k, j] = A[p, j]; A[p, j] = t
        for i in range(k + 1, n):
            A[i, k] /= A[k, k]
            f = A[i, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= f * A[k, j]


@njit(cache=True)
def _lu_solve(LU, piv, b, x):
    """Solve with a factorisation from :func:`_lu_factor` (``x`` may alias nothing)."""
    n = LU.shape[0]
    for i in range(n):
        x[i] = b[i]
    for k in range(n):
        p = piv[k]
        if p != k:
            t = x[k]; x[k] = x[p]; x[p] = t
    for i in range(n):
        s = x[i]
        for j in range(i):
            s -= LU[i, j] * x[j]
        x[i] = s
    for i in range(n - 1, -1, -1):
        s = x[i]
        for j in range(i + 1, n):
            s -= LU[i, j] * x[j]
        x[i] = s / LU[i, i]


@njit(cache=True)
def _wheel_forces(nw, nv, nl, active, inv_k, rho, e, S, GDP, GDr, BKB, Bt, Lf, Kv_hat_inv, KB,
                  rv, corr, f_leaf, d_leaf, leaf_k, leaf_fc, leaf_beta, A, bvec, rvc, Kr, x_new,
                  f_try, F):
    """One pass of the per-step fixed point (see :func:`coupled_modal`): solve the n_wheels
    system for the contact forces ``F`` with the current active set and leaf corrections, the
    bridge entering through ``GDP`` (g_i . bridge response to wheel k) and ``GDr`` (g_i . response
    to the known load); update the vehicle ``x_new`` and the leaf corrections ``corr``. Returns
    the largest change of a correction relative to the leaf forces."""
    for c in range(nv):
        s = 0.0
        for j in range(nl):
            s += Lf[j, c] * corr[j]
        for i in range(nw):
            s += Bt[i, c] * S[i]
        rvc[c] = rv[c] - s
    for c in range(nv):
        s = 0.0
        for k in range(nv):
            s += Kv_hat_inv[c, k] * rvc[k]
        Kr[c] = s
    for i in range(nw):
        for k in range(nw):
            A[i, k] = 0.0
        if active[i]:
            for k in range(nw):
                if active[k]:
                    A[i, k] = GDP[i, k] + BKB[i, k]
            A[i, i] += inv_k[i]
            s = 0.0
            for c in range(nv):
                s += Bt[i, c] * Kr[c]
            bvec[i] = inv_k[i] * S[i] + rho[i] + e[i] + GDr[i] - s
        else:
            A[i, i] = 1.0
            bvec[i] = 0.0
    sol = _solve_small(A, bvec)
    for i in range(nw):
        F[i] = sol[i] if active[i] else 0.0
    for c in range(nv):
        s = Kr[c]
        for i in range(nw):
            s += KB[c, i] * F[i]
        x_new[c] = s
    change = 0.0
    scale = 1e-30
    for j in range(nl):
        d = 0.0
        for c in range(nv):
            d += Lf[j, c] * x_new[c]
        f_try[j] = leaf_spring_force(f_leaf[j], d_leaf[j], d, leaf_k[j], leaf_fc[j], leaf_beta[j])
        nc = f_try[j] - leaf_k[j] * d
        change = max(change, abs(nc - corr[j]))
        scale = max(scale, abs(f_try[j]), leaf_fc[j])
        corr[j] = nc
    return change / scale


@njit(cache=True)
def coupled_modal(omega, zeta, dt, beta, gamma, phi, b_dof, b_cf, b_dcf, road, road_v, road_a, S,
                  tire_k, tire_c, rigid, nolift, m_rig, Mv, Cv, Kv_hat_inv, Bt, Lf, leaf_k,
                  leaf_fc, leaf_beta, x0, speed, tol, max_iter, q_hist, x_hist, F_hist, contact,
                  iters, Fr_first, Fr):
    """Vehicle-bridge interaction by modal superposition and Newmark, solved directly per step.

    Bridge (modal, mass-normalised): ``q'' + 2 zeta w q' + w^2 q = -sum_i psi_i G_i`` with psi_i
    the mode shapes ``phi`` (n_free + 1, n_modes; last row zero for fixed DOFs) interpolated at
    wheel i's contact point by the operator ``b_dof/b_cf`` (step, wheel, 12 entries) and psix_i
    their x-derivative (``b_dcf``, the convective part of the contact point's velocity, times
    ``speed``, the wheels' signed dx/dt: negative on a -x run).
    Vehicle: ``Mv x'' + Cv x' + Kv x = sum_i Bt_i^T (F_i - S_i) - sum_j Lf_j^T F_leaf_j``.
    Contact force (compressive positive) ``F_i = S_i + k_i (r_i - Bt_i x) + c_i (r_i' - Bt_i x')``,
    ``r_i = road + psi_i q``. The bridge receives ``G_i = F_i + m_rig_i r_i''``: an unsprung mass
    riding the surface (rigid contact) adds its inertia, ``r_i'' = psi_i q'' + road_a`` (the
    bridge's convective terms neglected), taken implicitly through the modal effective stiffness
    ``D + a0 sum m_i psi_i psi_i^T``.

    Per step the contact forces are the unknowns of an n_wheels system (the modal block and the
    vehicle's constant effective stiffness ``Kv_hat_inv`` eliminated); the leaf springs'
    hysteresis and loss of contact are resolved by fixed-point iteration on the leaf correction
    and the active set, to ``tol``; ``iters[n]`` counts the iterations. A ``rigid`` wheel (tire
    stiffness infinite) is a constraint; a ``nolift`` wheel never leaves the surface.
    Histories go into the given arrays (index 0 is the initial state).

    Residual flexibility (``Fr``, (step - ``Fr_first``, wheel, wheel), from the first step
    with a wheel on the deck to the last; an empty first axis for none): the modes left out
    respond quasi-statically, so the contact points move by ``w_r = -Fr G`` besides
    ``psi q``, ``Fr = L (K^-1 - Phi W^-2 Phi^T) L^T`` the wheel-to-wheel flexibility of the
    truncated modes (mode-acceleration method; Craig and Kurdila 2006, Fundamentals of
    Structural Dynamics; :func:`residual_flexibility_exact`). ``w_r`` enters the contact law
    exactly as the kept modes' share does (the n_wheels system gains ``+Fr`` on its bridge
    block, in series with the tire), and its rate in the tire damper is its Newmark velocity
    as a per-wheel history. A riding mass's inertia sees the kept modes' acceleration only.
    ``Fr`` is constant within a step: it is taken once per step, before the fixed point, and
    a step with no wheel on the deck skips it.
    """
    n_steps = b_dof.shape[0] - 1
    nw = b_dof.shape[1]
    ne = b_dof.shape[2]
    nm = omega.shape[0]
    use_res = Fr.shape[0] > 0
    nv = Mv.shape[0]
    nl = Lf.shape[0]
    a0, a1, a2, a3, a4, a5 = newmark_constants(dt, beta, gamma)
    D = np.empty(nm)
    for j in range(nm):
        D[j] = omega[j] ** 2 + a0 + a1 * 2.0 * zeta[j] * omega[j]
    q = np.zeros(nm); qd = np.zeros(nm); qdd = np.zeros(nm)
    xv = x0.copy(); xvd = np.zeros(nv); xvdd = np.zeros(nv)
    KB = Kv_hat_inv @ Bt.T if nv > 0 else np.zeros((0, nw))
    BKB = Bt @ KB if nv > 0 else np.zeros((nw, nw))
    f_leaf = np.zeros(nl); d_leaf = np.zeros(nl)
    _commit_leaves(Lf, xv, leaf_k * (Lf @ xv) if nl > 0 else np.zeros(0), f_leaf, d_leaf)
    corr = np.zeros(nl)
    active = np.ones(nw, dtype=np.bool_)
    any_mass = False
    for i in range(nw):
        F_hist[0, i] = S[i]
        contact[0, i] = True
        if m_rig[i] != 0.0:
            any_mass = True
    for c in range(nv):
        x_hist[0, c, 0] = xv[c]
    iters[0] = 0
    F = S.copy()
    G = S.copy()
    # work arrays, allocated once
    rb = np.empty(nm); hq = np.empty(nm); hh = np.empty(nm); q_new = np.empty(nm)
    psi_n = np.zeros((nw, nm)); psix_n = np.zeros((nw, nm))
    kap = np.zeros(nw); inv_k = np.zeros(nw); rho = np.zeros(nw); e = np.zeros(nw)
    cm = np.zeros(nw)
    gt = np.zeros((nw, nm)); X = np.zeros((nw, nm)); Xr = np.zeros(nm)
    GDP = np.zeros((nw, nw)); GDr = np.zeros(nw)
    Dt = np.zeros((nm, nm)); piv = np.zeros(nm, dtype=np.int64)
    A = np.zeros((nw, nw)); bvec = np.zeros(nw); gq = np.zeros(nw)
    rvc = np.zeros(nv); Kr = np.zeros(nv); x_new = np.zeros(nv); f_try = np.zeros(nl)
    # residual (quasi-static) contact displacement per wheel, its Newmark rate, and the wheel
    # loads as a linear map of the contact forces, G = g0 + H F (riding masses)
    wr = np.zeros(nw); wrd = np.zeros(nw); wrdd = np.zeros(nw); wr_new = np.zeros(nw)
    g0 = np.zeros(nw); H = np.zeros((nw, nw)); FH = np.zeros((nw, nw))
    Frn = np.zeros((nw, nw)); Fg0 = np.zeros(nw)
    # a step with no wheel on the deck (the approach, the free vibration after the crossing)
    # has every mode shape at the wheels zero: the bridge's modes are free and the vehicle
    # rides the road. Its wheel-by-mode products are then all zero and are skipped (their
    # arrays zeroed once on leaving the deck); every remaining operation is the general
    # step's, in its order, so the histories are the same to the last bit.
    was_on = True
    for n in range(1, n_steps + 1):
        # (a step inside the residual flexibility's window takes the general path as well)
        on = use_res and 0 <= n - Fr_first < Fr.shape[0]
        for i in range(nw):
            for p in range(ne):
                if b_cf[n, i, p] != 0.0 or b_dcf[n, i, p] != 0.0:
                    on = True
        if on:
            # (gt, X and GDP are assigned whole below on a step with a wheel on the deck)
            for i in range(nw):
                for j in range(nm):
                    psi_n[i, j] = 0.0
                    psix_n[i, j] = 0.0
            for i in range(nw):
                for p in range(ne):
                    d = b_dof[n, i, p]
                    c = b_cf[n, i, p]
                    dc = b_dcf[n, i, p]
                    if c != 0.0 or dc != 0.0:
                        for j in range(nm):
                            psi_n[i, j] += c * phi[d, j]
                            psix_n[i, j] += dc * phi[d, j]
        elif was_on:
            # leaving the deck: the wheel-by-mode arrays are zero from here on
            for i in range(nw):
                for j in range(nm):
                    psi_n[i, j] = 0.0
                    psix_n[i, j] = 0.0
                    gt[i, j] = 0.0
                    X[i, j] = 0.0
                for k in range(nw):
                    GDP[i, k] = 0.0
        was_on = on
        for j in range(nm):
            rb[j] = a0 * q[j] + a2 * qd[j] + a3 * qdd[j] \
                + 2.0 * zeta[j] * omega[j] * (a1 * q[j] + a4 * qd[j] + a5 * qdd[j])
            hq[j] = -a1 * q[j] - a4 * qd[j] - a5 * qdd[j]
            hh[j] = -a0 * q[j] - a2 * qd[j] - a3 * qdd[j]
        if nv == 0:
            for j in range(nm):
                s = rb[j]
                for i in range(nw):
                    s -= psi_n[i, j] * S[i]
                q_new[j] = s / D[j]
            iters[n] = 1
        else:
            rv, hx = _vehicle_step_terms(nv, xv, xvd, xvdd, Mv, Cv, a0, a1, a2, a3, a4, a5)
            for i in range(nw):
                if rigid[i]:
                    inv_k[i] = 0.0
                    rho[i] = road[n, i]
                    e[i] = 0.0
                    if on:
                        for j in range(nm):
                            gt[i, j] = psi_n[i, j]
                else:
                    kap[i] = tire_k[i] + a1 * tire_c[i]
                    inv_k[i] = 1.0 / kap[i]
                    s = 0.0
                    for j in range(nm):
                        s += psi_n[i, j] * hq[j]
                    for c in range(nv):
                        s -= Bt[i, c] * hx[c]
                    e[i] = tire_c[i] * s * inv_k[i]
                    rho[i] = (tire_k[i] * road[n, i] + tire_c[i] * road_v[n, i]) * inv_k[i]
                    if on:
                        for j in range(nm):
                            gt[i, j] = psi_n[i, j] + tire_c[i] * speed * psix_n[i, j] * inv_k[i]
                # riding mass: known part of its acceleration, c_i = psi_i hh + road_a
                s = 0.0
                if m_rig[i] != 0.0:
                    for j in range(nm):
                        s += psi_n[i, j] * hh[j]
                    s += road_a[n, i]
                cm[i] = s
            # X_r = Dt^-1 (r_b0 - sum m_i c_i psi_i), X_k = Dt^-1 psi_k
            for j in range(nm):
                s = rb[j]
                for i in range(nw):
                    s -= psi_n[i, j] * m_rig[i] * cm[i]
                Xr[j] = s
            if not on:
                # Dt = diag(D), X = 0, and gt = 0: GDr = GDP = 0
                for j in range(nm):
                    Xr[j] /= D[j]
                for i in range(nw):
                    GDr[i] = 0.0
            elif any_mass:
                for j in range(nm):
                    for k in range(nm):
                        s = D[j] if j == k else 0.0
                        for i in range(nw):
                            s += a0 * m_rig[i] * psi_n[i, j] * psi_n[i, k]
                        Dt[j, k] = s
                _lu_factor(Dt, piv)
                _lu_solve(Dt, piv, Xr.copy(), Xr)
                for k in range(nw):
                    _lu_solve(Dt, piv, psi_n[k].copy(), X[k])
            else:
                for j in range(nm):
                    Xr[j] /= D[j]
                    for k in range(nw):
                        X[k, j] = psi_n[k, j] / D[j]
            if on:
                for i in range(nw):
                    s = 0.0
                    for j in range(nm):
                        s += gt[i, j] * Xr[j]
                    GDr[i] = s
                    for k in range(nw):
                        s = 0.0
                        for j in range(nm):
                            s += gt[i, j] * X[k, j]
                        GDP[i, k] = s
            res_now = False
            if use_res:
                r = n - Fr_first
                if 0 <= r < Fr.shape[0]:
                    for i in range(nw):
                        for k in range(nw):
                            Frn[i, k] = Fr[r, i, k]
                    res_now = True
                for i in range(nw):
                    # the rate of w_r in the damper: Newmark velocity, a1 w_r_new + known part
                    if not rigid[i]:
                        e[i] += tire_c[i] * (-a1 * wr[i] - a4 * wrd[i] - a5 * wrdd[i]) * inv_k[i]
            if res_now:
                if any_mass:
                    # G = g0 + H F: a riding mass adds m (a0 psi.q_new + c), q_new = Xr - X^T F
                    for k in range(nw):
                        for l in range(nw):
                            H[k, l] = 1.0 if k == l else 0.0
                        g0[k] = 0.0
                        if m_rig[k] != 0.0:
                            s = 0.0
                            for j in range(nm):
                                s += psi_n[k, j] * Xr[j]
                            g0[k] = m_rig[k] * (a0 * s + cm[k])
                            for l in range(nw):
                                s = 0.0
                                for j in range(nm):
                                    s += psi_n[k, j] * X[l, j]
                                H[k, l] -= a0 * m_rig[k] * s
                    for i in range(nw):
                        for l in range(nw):
                            s = 0.0
                            for k in range(nw):
                                s += Frn[i, k] * H[k, l]
                            FH[i, l] = s
                else:                                   # G = F: H = I, g0 = 0
                    for i in range(nw):
                        g0[i] = 0.0
                        for l in range(nw):
                            FH[i, l] = Frn[i, l]
                # w_r = -Fr G = -Fr g0 - (Fr H) F joins the kept modes' -GDP F + GDr
                for i in range(nw):
                    s = 0.0
                    for k in range(nw):
                        s += Frn[i, k] * g0[k]
                    Fg0[i] = s
                    GDr[i] -= s
                    for l in range(nw):
                        GDP[i, l] += FH[i, l]
            it = 0
            while True:
                it += 1
                rel = _wheel_forces(nw, nv, nl, active, inv_k, rho, e, S, GDP, GDr, BKB, Bt, Lf,
                                    Kv_hat_inv, KB, rv, corr, f_leaf, d_leaf, leaf_k, leaf_fc,
                                    leaf_beta, A, bvec, rvc, Kr, x_new, f_try, F)
                for j in range(nm):
                    s = Xr[j]
                    if on:
                        for i in range(nw):
                            s -= X[i, j] * F[i]
                    q_new[j] = s
                for i in range(nw):
                    s = 0.0
                    if on:
                        for j in range(nm):
                            s += gt[i, j] * q_new[j]
                    if res_now:
                        s -= Fg0[i]
                        for k in range(nw):
                            s -= FH[i, k] * F[k]
                    gq[i] = s
                changed = _update_contacts(active, rigid, nolift, F, gq, Bt, x_new, S, kap, rho, e)
                if (rel <= tol and not changed) or it >= max_iter:
                    break
            iters[n] = it
            _commit_leaves(Lf, x_new, f_try, f_leaf, d_leaf)
            newmark_update(xv, xvd, xvdd, x_new, a0, a2, a3, dt, gamma)
            for c in range(nv):
                x_hist[n, c, 0] = xv[c]; x_hist[n, c, 1] = xvd[c]; x_hist[n, c, 2] = xvdd[c]
            for i in range(nw):
                s = 0.0
                if m_rig[i] != 0.0:
                    for j in range(nm):
                        s += psi_n[i, j] * q_new[j]
                    s = m_rig[i] * (a0 * s + cm[i])
                G[i] = F[i] + s
            if use_res:
                for i in range(nw):
                    s = 0.0
                    if res_now:
                        for k in range(nw):
                            s -= Frn[i, k] * G[k]
                    wr_new[i] = s
                newmark_update(wr, wrd, wrdd, wr_new, a0, a2, a3, dt, gamma)
        newmark_update(q, qd, qdd, q_new, a0, a2, a3, dt, gamma)
        for j in range(nm):
            q_hist[n, j, 0] = q[j]; q_hist[n, j, 1] = qd[j]; q_hist[n, j, 2] = qdd[j]
        for i in range(nw):
            F_hist[n, i] = G[i]
            contact[n, i] = active[i]
    return 0


# ---- banded Cholesky solve and sparse products (full-DOF path) ------------------------------
def band_factor_layouts(ab_upper_factor):
    """Two copies of a banded Cholesky factor U (LAPACK upper band storage, as returned by
    ``scipy.linalg.cholesky_banded``) laid out for :func:`banded_cholesky_solve`: by columns,
    ``col[j, k] = U[j - u + k, j]``, and by rows, ``row[i, k] = U[i, i + k]`` (k = 0..u), so
    both sweeps read memory contiguously."""
    u = ab_upper_factor.shape[0] - 1
    n = ab_upper_factor.shape[1]
    col = np.ascontiguousarray(ab_upper_factor.T)
    row = np.zeros((n, u + 1))
    for k in range(u + 1):
        # U[i, i + k] sits at ab[u - k, i + k]
        row[: n - k, k] = ab_upper_factor[u - k, k:]
    return col, row


@njit(cache=True)
def banded_cholesky_solve(col, row, b, out):
    """Solve ``U^T U x = b`` for a banded Cholesky factor U in the two layouts of
    :func:`band_factor_layouts`; the result goes to ``out``. Both sweeps are written as
    contiguous axpy updates (no loop-carried reduction), which the compiler vectorises."""
    u = col.shape[1] - 1
    n = b.shape[0]
    for i in range(n):
        out[i] = b[i]
    for j in range(n):                     # U^T y = b: y_j, then eliminate it below
        yj = out[j] / row[j, 0]
        out[j] = yj
        kmax = u if j + u < n else n - 1 - j
        for k in range(1, kmax + 1):
            out[j + k] -= row[j, k] * yj
    for i in range(n - 1, -1, -1):         # U x = y: x_i, then eliminate it above
        xi = out[i] / col[i, u]
        out[i] = xi
        kmax = u if i - u >= 0 else i
        for k in range(1, kmax + 1):
            out[i - k] -= col[i, u - k] * xi


@njit(cache=True)
def csr_matvec(indptr, indices, data, x, out):
    """out = A @ x for A in CSR form."""
    n = indptr.shape[0] - 1
    for i in range(n):
        s = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            s += data[p] * x[indices[p]]
        out[i] = s


@njit(cache=True)
def coupled_full(ab, ab_row, M_ip, M_ix, M_d, ray_a, ray_b, dt, beta, gamma, b_dof, b_cf, b_dcf,
                 road, road_v, road_a, S, tire_k, tire_c, rigid, nolift, m_rig, Mv, Cv, Kv_hat_inv, Bt, Lf,
                 leaf_k, leaf_fc, leaf_beta, x0, speed, tol, max_iter, O_ip, O_ix, O_d,
                 out_u, out_v, out_a, x_hist, F_hist, contact, iters):
    """Vehicle-bridge interaction on every free DOF of the grillage (Newmark, factor once).

    The bridge's effective stiffness ``K + a0 M + a1 C`` is factored once (``ab``, banded
    Cholesky in the two layouts of :func:`band_factor_layouts`), M is CSR and the damping is
    Rayleigh, ``C = ray_a M + ray_b K``. Then ``Khat = c1 K + c2 M`` with ``c1 = 1 + a1 ray_b``,
    ``c2 = a0 + a1 ray_a``, and the Newmark right-hand side
    ``M (a0 u + a2 v + a3 a) + C x2`` (``x2 = a1 u + a4 v + a5 a``) needs no product with K:
    ``Khat^-1 [M (a0 u + a2 v + a3 a + ray_a x2 - ray_b c2 / c1 x2)] + ray_b / c1 x2``. Wheel i's contact point is the sparse vector ``b_dof/b_cf`` (step, wheel, entry)
    and its x-derivative ``b_dcf``; a dof of -1 is a fixed DOF (skipped). The wheel forces
    are solved per step exactly as in :func:`coupled_modal` (riding masses and ``nolift``
    included), with the bridge block eliminated by one banded solve per wheel. Outputs ``O`` (CSR rows over the free DOFs) of the
    displacement, velocity and acceleration are stored per step.
    """
    n_steps = b_dof.shape[0] - 1
    nw = b_dof.shape[1]
    nb = b_dof.shape[2]
    nf = ab.shape[0]
    nv = Mv.shape[0]
    nl = Lf.shape[0]
    n_out = O_ip.shape[0] - 1
    a0, a1, a2, a3, a4, a5 = newmark_constants(dt, beta, gamma)
    c1 = 1.0 + a1 * ray_b
    c2 = a0 + a1 * ray_a
    shift = ray_b / c1
    u = np.zeros(nf); v = np.zeros(nf); a = np.zeros(nf)
    tmp1 = np.empty(nf); tmp2 = np.empty(nf); rb = np.empty(nf); ub = np.empty(nf)
    u_new = np.empty(nf)
    Y = np.zeros((nw, nf))
    xv = x0.copy(); xvd = np.zeros(nv); xvdd = np.zeros(nv)
    KB = Kv_hat_inv @ Bt.T if nv > 0 else np.zeros((0, nw))
    BKB = Bt @ KB if nv > 0 else np.zeros((nw, nw))
    f_leaf = np.zeros(nl); d_leaf = np.zeros(nl)
    _commit_leaves(Lf, xv, leaf_k * (Lf @ xv) if nl > 0 else np.zeros(0), f_leaf, d_leaf)
    corr = np.zeros(nl)
    active = np.ones(nw, dtype=np.bool_)
    F = S.copy()
    G = S.copy()
    any_mass = False
    for i in range(nw):
        if m_rig[i] != 0.0:
            any_mass = True
    kap = np.zeros(nw); inv_k = np.zeros(nw); rho = np.zeros(nw); e = np.zeros(nw)
    cks = np.zeros(nw); cm = np.zeros(nw)
    GDP = np.zeros((nw, nw)); GDr = np.zeros(nw)
    Wm = np.zeros((nw, nw)); pivw = np.zeros(nw, dtype=np.int64)
    wv = np.zeros(nw); wz = np.zeros(nw); Yc = np.zeros((nw, nf))
    A = np.zeros((nw, nw)); bvec = np.zeros(nw); gq = np.zeros(nw)
    rvc = np.zeros(nv); Kr = np.zeros(nv); x_new = np.zeros(nv); f_try = np.zeros(nl)
    for i in range(nw):
        F_hist[0, i] = S[i]
        contact[0, i] = True
    for c in range(nv):
        x_hist[0, c, 0] = xv[c]; x_hist[0, c, 1] = 0.0; x_hist[0, c, 2] = 0.0
    for r in range(n_out):
        out_u[0, r] = 0.0; out_v[0, r] = 0.0; out_a[0, r] = 0.0
    iters[0] = 0
    for n in range(1, n_steps + 1):
        # Khat^-1 r_b0 = Khat^-1 (M y) + shift * x2 (see the docstring)
        for k in range(nf):
            x2 = a1 * u[k] + a4 * v[k] + a5 * a[k]
            tmp2[k] = x2
            tmp1[k] = a0 * u[k] + a2 * v[k] + a3 * a[k] + (ray_a - ray_b * c2 / c1) * x2
        csr_matvec(M_ip, M_ix, M_d, tmp1, rb)
        if nv == 0:
            for i in range(nw):
                for p in range(nb):
                    d = b_dof[n, i, p]
                    if d >= 0:
                        rb[d] -= b_cf[n, i, p] * S[i]
            banded_cholesky_solve(ab, ab_row, rb, u_new)
            for k in range(nf):
                u_new[k] += shift * tmp2[k]
            iters[n] = 1
        else:
            banded_cholesky_solve(ab, ab_row, rb, ub)
            for k in range(nf):
                ub[k] += shift * tmp2[k]
            rv, hx = _vehicle_step_terms(nv, xv, xvd, xvdd, Mv, Cv, a0, a1, a2, a3, a4, a5)
            # bridge responses to unit wheel loads, Y_i = Khat^-1 b_i
            for i in range(nw):
                for k in range(nf):
                    tmp1[k] = 0.0
                touches = False
                for p in range(nb):
                    d = b_dof[n, i, p]
                    if d >= 0 and b_cf[n, i, p] != 0.0:
                        tmp1[d] += b_cf[n, i, p]
                        touches = True
                if touches:
                    banded_cholesky_solve(ab, ab_row, tmp1, Y[i])
                else:
                    for k in range(nf):
                        Y[i, k] = 0.0
            for i in range(nw):
                cks[i] = 0.0
                if rigid[i]:
                    inv_k[i] = 0.0
                    rho[i] = road[n, i]
                    e[i] = 0.0
                else:
                    kap[i] = tire_k[i] + a1 * tire_c[i]
                    inv_k[i] = 1.0 / kap[i]
                    cks[i] = tire_c[i] * speed * inv_k[i]
                    s = 0.0
                    for p in range(nb):
                        d = b_dof[n, i, p]
                        if d >= 0:
                            s += b_cf[n, i, p] * (-a1 * u[d] - a4 * v[d] - a5 * a[d])
                    for c in range(nv):
                        s -= Bt[i, c] * hx[c]
                    e[i] = tire_c[i] * s * inv_k[i]
                    rho[i] = (tire_k[i] * road[n, i] + tire_c[i] * road_v[n, i]) * inv_k[i]
                s = 0.0
                if m_rig[i] != 0.0:
                    for p in range(nb):
                        d = b_dof[n, i, p]
                        if d >= 0:
                            s += b_cf[n, i, p] * (-a0 * u[d] - a2 * v[d] - a3 * a[d])
                    s += road_a[n, i]
                cm[i] = s
            # known load of the riding masses, then their inertia by Woodbury:
            # (Khat + a0 sum m b b^T)^-1 z = z~ - Y_R W^-1 (b_R . z~), W = diag(1/(a0 m)) + b_R . Y_R
            for k in range(nf):
                s = ub[k]
                for i in range(nw):
                    if m_rig[i] != 0.0:
                        s -= m_rig[i] * cm[i] * Y[i, k]
                ub[k] = s
            if any_mass:
                for i in range(nw):
                    for j in range(nw):
                        s = 0.0
                        if m_rig[i] != 0.0 and m_rig[j] != 0.0:
                            for p in range(nb):
                                d = b_dof[n, i, p]
                                if d >= 0:
                                    s += b_cf[n, i, p] * Y[j, d]
                        Wm[i, j] = s
                    if m_rig[i] != 0.0:
                        Wm[i, i] += 1.0 / (a0 * m_rig[i])
                    else:
                        Wm[i, i] = 1.0
                _lu_factor(Wm, pivw)
                for col in range(nw + 1):
                    for i in range(nw):
                        s = 0.0
                        if m_rig[i] != 0.0:
                            for p in range(nb):
                                d = b_dof[n, i, p]
                                if d >= 0:
                                    s += b_cf[n, i, p] * (ub[d] if col == nw else Y[col, d])
                        wv[i] = s
                    _lu_solve(Wm, pivw, wv, wz)
                    for k in range(nf):
                        s = 0.0
                        for i in range(nw):
                            if m_rig[i] != 0.0:
                                s += Y[i, k] * wz[i]
                        tmp1[k] = s
                    if col == nw:
                        for k in range(nf):
                            ub[k] -= tmp1[k]
                    else:
                        for k in range(nf):
                            Yc[col, k] = Y[col, k] - tmp1[k]
                for i in range(nw):
                    for k in range(nf):
                        Y[i, k] = Yc[i, k]
            for i in range(nw):
                s = 0.0
                for p in range(nb):
                    d = b_dof[n, i, p]
                    if d >= 0:
                        s += (b_cf[n, i, p] + cks[i] * b_dcf[n, i, p]) * ub[d]
                GDr[i] = s
                for kw in range(nw):
                    s = 0.0
                    for p in range(nb):
                        d = b_dof[n, i, p]
                        if d >= 0:
                            s += (b_cf[n, i, p] + cks[i] * b_dcf[n, i, p]) * Y[kw, d]
                    GDP[i, kw] = s
            it = 0
            while True:
                it += 1
                rel = _wheel_forces(nw, nv, nl, active, inv_k, rho, e, S, GDP, GDr, BKB, Bt, Lf,
                                    Kv_hat_inv, KB, rv, corr, f_leaf, d_leaf, leaf_k, leaf_fc,
                                    leaf_beta, A, bvec, rvc, Kr, x_new, f_try, F)
                for k in range(nf):
                    s = ub[k]
                    for i in range(nw):
                        s -= Y[i, k] * F[i]
                    u_new[k] = s
                for i in range(nw):
                    s = 0.0
                    for p in range(nb):
                        d = b_dof[n, i, p]
                        if d >= 0:
                            s += (b_cf[n, i, p] + cks[i] * b_dcf[n, i, p]) * u_new[d]
                    gq[i] = s
                changed = _update_contacts(active, rigid, nolift, F, gq, Bt, x_new, S, kap, rho, e)
                if (rel <= tol and not changed) or it >= max_iter:
                    break
            iters[n] = it
            _commit_leaves(Lf, x_new, f_try, f_leaf, d_leaf)
            newmark_update(xv, xvd, xvdd, x_new, a0, a2, a3, dt, gamma)
            for c in range(nv):
                x_hist[n, c, 0] = xv[c]; x_hist[n, c, 1] = xvd[c]; x_hist[n, c, 2] = xvdd[c]
            for i in range(nw):
                s = 0.0
                if m_rig[i] != 0.0:
                    for p in range(nb):
                        d = b_dof[n, i, p]
                        if d >= 0:
                            s += b_cf[n, i, p] * u_new[d]
                    s = m_rig[i] * (a0 * s + cm[i])
                G[i] = F[i] + s
        newmark_update(u, v, a, u_new, a0, a2, a3, dt, gamma)
        for r in range(n_out):
            su = 0.0; sv = 0.0; sa = 0.0
            for p in range(O_ip[r], O_ip[r + 1]):
                su += O_d[p] * u[O_ix[p]]
                sv += O_d[p] * v[O_ix[p]]
                sa += O_d[p] * a[O_ix[p]]
            out_u[n, r] = su; out_v[n, r] = sv; out_a[n, r] = sa
        for i in range(nw):
            F_hist[n, i] = G[i]
            contact[n, i] = active[i]
    return 0


# ---- deck point interpolation (wheel-load transfer and its transpose) -----------------------
@njit(cache=True)
def deck_point_operator(sn, yl, tan, cos, sin, span, x, y, dofs, coef, dcoef):
    """Interpolation of the deck's vertical displacement at points (x, y); see
    :mod:`grillage_lib.loads` for the mechanics. Fills ``dofs`` (n, 12) with global DOF numbers,
    ``coef`` with w(x, y) = sum coef u[dofs] and ``dcoef`` with its x-derivative (at fixed y).
    Points off the span get zero coefficients (and DOF 0)."""
    n = x.shape[0]
    ng = yl.shape[0]
    ns = sn.shape[0]
    cw = np.empty(6); cdx = np.empty(6); crx = np.empty(6)
    dcdx = np.empty(6)
    for p in range(n):
        for j in range(12):
            dofs[p, j] = 0
            coef[p, j] = 0.0
            dcoef[p, j] = 0.0
        s = x[p] - y[p] * tan
        if s < 0.0 or s > span:
            continue
        yy = y[p]
        if ng == 1:
            k0 = 0
        else:
            k0 = 0
            while k0 < ng - 2 and yy >= yl[k0 + 1]:
                k0 += 1
        # element along the span (binary search)
        lo = 0
        hi = ns - 1
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if s >= sn[mid]:
                lo = mid
            else:
                hi = mid
        i = lo
        L = sn[i + 1] - sn[i]
        xi = (s - sn[i]) / L
        if xi < 0.0:
            xi = 0.0
        elif xi > 1.0:
            xi = 1.0
        H0 = 1 - 3 * xi**2 + 2 * xi**3
        H1 = L * (xi - 2 * xi**2 + xi**3)
        H2 = 3 * xi**2 - 2 * xi**3
        H3 = L * (-xi**2 + xi**3)
        S0 = (-6 * xi + 6 * xi**2) / L
        S1 = 1 - 4 * xi + 3 * xi**2
        S2 = (6 * xi - 6 * xi**2) / L
        S3 = -2 * xi + 3 * xi**2
        C0 = (-6 + 12 * xi) / L**2
        C1 = (-4 + 6 * xi) / L
        C2 = (6 - 12 * xi) / L**2
        C3 = (-2 + 6 * xi) / L
        # coefficients on [w_a, rx_a, ry_a, w_b, rx_b, ry_b]; phi = dw/dx = -ry
        cw[0] = H0; cw[1] = 0.0; cw[2] = -H1; cw[3] = H2; cw[4] = 0.0; cw[5] = -H3
        cdx[0] = S0; cdx[1] = 0.0; cdx[2] = -S1; cdx[3] = S2; cdx[4] = 0.0; cdx[5] = -S3
        crx[0] = 0.0; crx[1] = 1 - xi; crx[2] = 0.0; crx[3] = 0.0; crx[4] = xi; crx[5] = 0.0
        dcdx[0] = C0; dcdx[1] = 0.0; dcdx[2] = -C1; dcdx[3] = C2; dcdx[4] = 0.0; dcdx[5] = -C3
        for slot in range(2):
            if ng == 1:
                k = 0
                if slot == 0:
                    Ta = 1.0
                    Tb = (yy - yl[0]) / cos
                else:
                    Ta = 0.0
                    Tb = 0.0
            else:
                k = k0 + slot
                dy = yl[k0 + 1] - yl[k0]
                eta = (yy - yl[k0]) / dy
                ell = dy / cos
                if eta < 0.0:          # left overhang: rigid cantilever from line k0
                    if slot == 0:
                        Ta = 1.0
                        Tb = (yy - yl[k0]) / cos
                    else:
                        Ta = 0.0
                        Tb = 0.0
                elif eta > 1.0:        # right overhang from line k0 + 1
                    if slot == 1:
                        Ta = 1.0
                        Tb = (yy - yl[k0 + 1]) / cos
                    else:
                        Ta = 0.0
                        Tb = 0.0
                elif slot == 0:
                    Ta = 1 - 3 * eta**2 + 2 * eta**3
                    Tb = ell * (eta - 2 * eta**2 + eta**3)
                else:
                    Ta = 3 * eta**2 - 2 * eta**3
                    Tb = ell * (-eta**2 + eta**3)
            na = i * ng + k
            nb = (i + 1) * ng + k
            o = 6 * slot
            dofs[p, o + 0] = 3 * na; dofs[p, o + 1] = 3 * na + 1; dofs[p, o + 2] = 3 * na + 2
            dofs[p, o + 3] = 3 * nb; dofs[p, o + 4] = 3 * nb + 1; dofs[p, o + 5] = 3 * nb + 2
            for j in range(6):
                cg = sin * cdx[j] + cos * crx[j]
                dcrx = 0.0
                if j == 1:
                    dcrx = -1.0 / L
                elif j == 4:
                    dcrx = 1.0 / L
                dcg = sin * dcdx[j] + cos * dcrx
                coef[p, o + j] = Ta * cw[j] + Tb * cg
                dcoef[p, o + j] = Ta * cdx[j] + Tb * dcg


@njit(cache=True)
def wheel_load_projections(dofs, coef, G, Z, phi, out_z, out_q):
    """For wheel loads ``G`` (step, wheel; downward positive) acting through the deck operator
    ``dofs/coef`` (step, wheel, entry; a row index of ``Z``/``phi``): accumulate, per step,
    ``out_z[n] = sum G c Z[d]`` (rows of a static flexibility, e.g. K^-1 O^T) and
    ``out_q[n] = sum G c phi[d]`` (the modal load); row -1 / last row is a zero row."""
    n_steps, nw, ne = dofs.shape
    nz = Z.shape[1]
    nm = phi.shape[1]
    for n in range(n_steps):
        for i in range(nw):
            g = G[n, i]
            if g == 0.0:
                continue
            for e in range(ne):
                w = g * coef[n, i, e]
                if w == 0.0:
                    continue
                d = dofs[n, i, e]
                for r in range(nz):
                    out_z[n, r] += w * Z[d, r]
                for j in range(nm):
                    out_q[n, j] += w * phi[d, j]


@njit(cache=True)
def residual_flexibility_exact(elem, xi, A_dof, A_cf, R, out):
    """The wheel-to-wheel flexibility ``out[n, i, k] = l_i^T R l_k`` at every step n, exact:
    within an element a wheel's deck operator is a cubic in its position there,
    ``l_i = A_i p(xi_i)``, ``p(xi) = (1, xi, xi^2, xi^3)`` (Hermite cubics along the girder,
    the torsional rotation linear, both times the strip's fixed weights across), so
    ``l_i^T R l_k = p(xi_i)^T Q_ik p(xi_k)`` with ``Q_ik = A_i^T R A_k`` (4 x 4), formed again
    only when wheel i or k enters another element. ``elem`` (step, wheel): the element under
    the wheel (-1: off the deck), ``xi`` its position in it (0..1); ``A_dof`` (wheel, element,
    entry): rows of ``R`` (-1: none), ``A_cf`` (wheel, element, entry, power) the cubic's
    coefficients."""
    n1, nw = elem.shape
    ne = A_dof.shape[2]
    Q = np.zeros((nw, nw, 4, 4))
    ei = np.full((nw, nw), -2, dtype=np.int64)
    ek = np.full((nw, nw), -2, dtype=np.int64)
    RA = np.zeros((ne, 4))
    P = np.zeros((nw, 4))
    for n in range(n1):
        for i in range(nw):
            x = xi[n, i]
            P[i, 0] = 1.0; P[i, 1] = x; P[i, 2] = x * x; P[i, 3] = x * x * x
        for i in range(nw):
            a = elem[n, i]
            for k in range(i, nw):
                b = elem[n, k]
                if a < 0 or b < 0:
                    out[n, i, k] = 0.0
                    out[n, k, i] = 0.0
                    continue
                if ei[i, k] != a or ek[i, k] != b:
                    ei[i, k] = a
                    ek[i, k] = b
                    # RA = R[dofs_i, dofs_k] A_k, then Q = A_i^T RA
                    for p in range(ne):
                        for c in range(4):
                            RA[p, c] = 0.0
                        dp = A_dof[i, a, p]
                        if dp < 0:
                            continue
                        for r in range(ne):
                            dr = A_dof[k, b, r]
                            if dr < 0:
                                continue
                            v = R[dp, dr]
                            for c in range(4):
                                RA[p, c] += v * A_cf[k, b, r, c]
                    for c1 in range(4):
                        for c2 in range(4):
                            s = 0.0
                            for p in range(ne):
                                s += A_cf[i, a, p, c1] * RA[p, c2]
                            Q[i, k, c1, c2] = s
                s = 0.0
                for c1 in range(4):
                    t = 0.0
                    for c2 in range(4):
                        t += Q[i, k, c1, c2] * P[k, c2]
                    s += P[i, c1] * t
                out[n, i, k] = s
                out[n, k, i] = s


@njit(cache=True)
def banded_forward_block(col, row, T, X):
    """``X = U^-T E_T`` for ``K = U^T U``, U a banded Cholesky factor in the layouts of
    :func:`band_factor_layouts` and ``E_T`` the unit vectors on the rows ``T`` (increasing),
    so that ``(K^-1)[T, T] = X^T X``. The right-hand sides are innermost (contiguous,
    vectorised; the factor read once) and column b is zero above row T[b] (U^T is lower
    triangular): row j updates only the columns with T[b] <= j. ``X`` (n, len(T)) zero on
    entry."""
    u = col.shape[1] - 1
    n = col.shape[0]
    m = T.shape[0]
    for b in range(m):
        X[T[b], b] = 1.0
    nb = 0                                    # columns with T[b] <= j
    for j in range(n):                        # U^T X = E
        while nb < m and T[nb] <= j:
            nb += 1
        r0 = 1.0 / row[j, 0]
        for b in range(nb):
            X[j, b] *= r0
        kmax = u if j + u < n else n - 1 - j
        for k in range(1, kmax + 1):
            f = row[j, k]
            for b in range(nb):
                X[j + k, b] -= f * X[j, b]




@njit(cache=True)
def wheel_static_correction(f, c, P, G, out):
    """The truncated modes' quasi-static share of every output (mode-acceleration method):
    ``out[t, :] += sum_{w, e} -(P[t, w] c[t, w, e]) G[f[t, w, e], :]``, i.e. ``A(t) G`` with
    ``A(t)`` the nodal loads of the wheel forces ``P`` (N, up positive on ``c``) through the
    deck point operators (free DOF numbers ``f``, -1 for a fixed DOF, skipped) and ``G``
    (n_free, n_out) the residual flexibility ``K^-1 O^T - Phi Omega^-2 Phi^T O^T``. The sum
    runs in the order of a CSR product of the same rows (wheel, then entry), so the result
    equals scipy's ``csr_matrix @ G`` bit for bit."""
    n_t, n_w, ne = f.shape
    n_o = G.shape[1]
    for t in range(n_t):
        for w in range(n_w):
            p = P[t, w]
            for e in range(ne):
                j = f[t, w, e]
                if j < 0:
                    continue
                a = -(p * c[t, w, e])
                for o in range(n_o):
                    out[t, o] += a * G[j, o]


@njit(cache=True)
def sample_rows(P, dP, t_rel, tau0, dt, outP, outdP):
    """Linear interpolation of a response history ``P`` and its derivative ``dP`` (n_tau,
    n_out), sampled every ``dt`` from ``tau0``, at the times ``t_rel``: zero before ``tau0``,
    the last value after the end (the index clipped to the last interval, the weight to
    [0, 1]); the arithmetic of ``P[i] (1 - w) + P[i + 1] w`` term by term."""
    n = t_rel.shape[0]
    m = P.shape[0]
    n_o = P.shape[1]
    for k in range(n):
        if t_rel[k] < tau0:
            for o in range(n_o):
                outP[k, o] = 0.0
                outdP[k, o] = 0.0
            continue
        u = (t_rel[k] - tau0) / dt
        i = int(math.floor(u))
        if i < 0:
            i = 0
        elif i > m - 2:
            i = m - 2
        w = u - i
        if w < 0.0:
            w = 0.0
        elif w > 1.0:
            w = 1.0
        w1 = 1 - w
        for o in range(n_o):
            outP[k, o] = P[i, o] * w1 + P[i + 1, o] * w
            outdP[k, o] = dP[i, o] * w1 + dP[i + 1, o] * w
