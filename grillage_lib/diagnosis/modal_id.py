"""Frequencies and damping as data: the first mode identified from the free vibration.

After the last axle leaves the span the accelerometers record a free decay,
``y_c(t) = e^{-zeta w t} (A_c cos w_d t + B_c sin w_d t) + c_c`` (book Part I, eq. 3.1 with
no load; ``w = 2 pi f``, ``w_d = w sqrt(1 - zeta^2)``), shared by every channel with its own
amplitudes. Per run, ``f`` and ``zeta`` are fitted by variable projection (amplitudes
linear; :func:`.locate.free_decay_modes`), and their standard deviations come from the
Gauss-Newton covariance ``s^2 (J^T J)^-1`` of the fit, ``s^2`` the residual variance per
sample times the noise's autocorrelation time (correlated samples carry less information).
The runs are combined by inverse-variance weighting, with the scatter across runs as a floor
(the Birge ratio: an SD is never smaller than the runs' disagreement says).

The same identification is applied to the model's predictions before and after the fit, so
that what is compared is like with like (a short window biases a damping estimate, the same
way for the record and for the model).
"""
from __future__ import annotations

import math

import numpy as np

from .locate import free_decay_modes

MIN_WINDOW_CYCLES = 2.0        # a decay shorter than two periods does not fix f and zeta


def _fit_sd(t, X, f, z):
    """Gauss-Newton SDs of (f, zeta) at the fitted values (finite differences)."""
    ok = np.all(np.isfinite(X), axis=1)
    t = t[ok] - t[ok][0]
    X = X[ok]

    def res(p):
        w = 2 * math.pi * p[0]
        env = np.exp(-p[1] * w * t)
        wd = w * math.sqrt(max(1 - p[1] ** 2, 1e-6))
        B = np.column_stack([env * np.cos(wd * t), env * np.sin(wd * t), np.ones_like(t)])
        coef, *_ = np.linalg.lstsq(B, X, rcond=None)
        return (X - B @ coef).ravel()

    p0 = np.array([f, z])
    r0 = res(p0)
    steps = np.array([1e-4 * f, max(1e-4, 1e-3 * z)])
    J = np.column_stack([(res(p0 + np.eye(2)[k] * steps[k]) - r0) / steps[k] for k in range(2)])
    dof = max(len(r0) - 2 - 3 * X.shape[1], 1)
    s2 = float(r0 @ r0) / dof
    # correlated residual samples (the record's band-limited noise): about one independent
    # sample per autocorrelation time, estimated from the residual's lag-1 correlation
    rr = r0.reshape(X.shape)
    rho = np.nanmean([np.corrcoef(rr[:-1, c], rr[1:, c])[0, 1] for c in range(rr.shape[1])
                      if np.std(rr[:, c]) > 0] or [0.0])
    tau = (1 + rho) / (1 - rho) if np.isfinite(rho) and rho < 0.99 else 100.0
    try:
        cov = np.linalg.inv(J.T @ J) * s2 * max(tau, 1.0)
    except np.linalg.LinAlgError:
        return float("nan"), float("nan")
    return float(math.sqrt(max(cov[0, 0], 0))), float(math.sqrt(max(cov[1, 1], 0)))


def identify(t, X, f_guess):
    """(f, f_sd, zeta, zeta_sd) of the first mode of the decay ``X`` (n, channels), or None."""
    fz = free_decay_modes(t, X, [f_guess], n_modes=1, min_cycles=MIN_WINDOW_CYCLES)
    if fz is None:
        return None
    f, z = float(fz[0][0]), float(fz[1][0])
    f_sd, z_sd = _fit_sd(t, X, f, z)
    return f, f_sd, z, z_sd


def combine(rows):
    """Inverse-variance mean of per-run (f, f_sd, zeta, zeta_sd), the SD floored by the
    scatter across runs (Birge ratio). Returns a dict of the report's ``modal`` entries."""
    rows = [r for r in rows if r is not None and all(np.isfinite(r))]
    if not rows:
        return None
    a = np.array(rows)
    out = {"runs": len(rows)}
    for name, k in (("f_hz", 0), ("zeta", 2)):
        v, sd = a[:, k], np.maximum(a[:, k + 1], 1e-12)
        w = 1 / sd ** 2
        m = float(np.sum(w * v) / np.sum(w))
        se = float(1 / math.sqrt(np.sum(w)))
        if len(v) >= 2:
            chi2 = float(np.sum(w * (v - m) ** 2)) / (len(v) - 1)
            se *= math.sqrt(max(chi2, 1.0))
        out[name] = m
        out[("f_sd_hz" if name == "f_hz" else "zeta_sd")] = se
    return out


def record_modes(prob, runs, preds_before, preds_after, f_guess):
    """The report's ``modal``: the first mode from the records' free vibration and from the
    model's before and after, ``{"record": [...], "before": [...], "after": [...]}`` (one entry,
    the first mode, each ``{"f_hz", "f_sd_hz", "zeta", "zeta_sd", "runs"}``), plus per run."""
    kinds = np.array([s.kind for s in prob.ctx.sensors])
    cols = np.flatnonzero(kinds == "accel")
    if not len(cols):
        cols = np.arange(len(kinds))
    per = {"record": [], "before": [], "after": []}
    per_run = []
    for r in runs:
        m = r.t > r.arrival + r.t_cross + 0.05
        if m.sum() < 20:
            continue
        use = cols[np.isfinite(r.Y[m][:, cols]).sum(axis=0) >= 20]
        if not len(use):
            continue
        sig = prob.noise.sigma[use]
        row = {"run": r.id}
        for name, X in (("record", r.Y[m][:, use] - r.zero[use]),
                        ("before", preds_before[r.id][m][:, use]),
                        ("after", preds_after[r.id][m][:, use])):
            est = identify(r.t[m], X / sig, f_guess)
            per[name].append(est)
            if est is not None:
                row[name] = {"f_hz": est[0], "f_sd_hz": est[1], "zeta": est[2],
                             "zeta_sd": est[3]}
        per_run.append(row)
    out = {}
    for name, rows in per.items():
        c = combine(rows)
        out[name] = [c] if c else []
    out["per_run"] = per_run
    return out


def damping_says_so(modal, z=3.0, materiality=0.10):
    """Whether the identified decay says the damping differs from the model's: the record's
    ``zeta`` and the engineer's model's (identified the same way) differ by more than ``z``
    combined SDs and by more than ``materiality`` of the model's (a 10 % change of a damping
    ratio moves a free decay's amplitude after five periods by e^{-0.1 x 2 pi x 5 x 0.02} -
    1 = 6 %: below that no record tells damping from the idealisation of its amplitude)."""
    rec, bef = (modal.get("record") or [None])[0], (modal.get("before") or [None])[0]
    if not rec or not bef:
        return False
    d = rec["zeta"] - bef["zeta"]
    sd = math.hypot(rec["zeta_sd"], bef["zeta_sd"])
    return abs(d) > z * sd and abs(d) > materiality * bef["zeta"]


def added_mass_from_frequency(modal, bridge, z=3.0):
    """The added mass (psf over the deck between the fascia girders, as the ``added_mass``
    mechanism spreads it) that lowers the engineer's model's first frequency to the records':
    ``f ~ 1 / sqrt(m)``, so ``m_added / m = (f_model / f_record)^2 - 1`` of the mass per
    length the lines carry. None unless the records' frequency is below the model's by more
    than ``z`` combined identification SDs."""
    from ..units import PSF_MASS
    rec, bef = (modal.get("record") or [None])[0], (modal.get("before") or [None])[0]
    if not rec or not bef:
        return None
    fr, fm = rec["f_hz"], bef["f_hz"]
    sd = math.hypot(rec.get("f_sd_hz", 0.0) or 0.0, bef.get("f_sd_hz", 0.0) or 0.0)
    if not (np.isfinite(fr) and np.isfinite(fm)) or fm - fr <= z * sd:
        return None
    width = float(bridge.girder_y_m[-1] - bridge.girder_y_m[0])
    m = sum(g.mass_kg_m for g in bridge.girders)
    return m * ((fm / fr) ** 2 - 1.0) / (PSF_MASS * width)
