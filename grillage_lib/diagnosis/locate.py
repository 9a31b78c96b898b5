"""Locate: what the records settle by themselves, and where the model and the records differ.

Nuisances (the book's "grillage diagnose" page: estimated, reported under ``nuisance``, never mechanisms):

* **arrival time** of each run: the record starts when the acquisition started, the model at
  the first axle on the bridge. A coarse search over whole-sample shifts (the weighted
  cross-correlation of the zeroed records with the model) followed by Gauss-Newton on the
  continuous shift, using the model's time derivative: a fraction of a sample;
* **channel zero and noise** from the record before arrival (ending 0.05 s, and at least 5
  samples, before it): the zero is the mean, the noise the standard deviation; the noise's
  integrated autocorrelation time ``tau = 1 + 2 sum rho_k`` (lags until rho < 0.05, at most 20)
  says how many samples are worth one independent one (an anti-alias filter makes noise
  correlated); pooled over the runs per sensor;
* **speed, lane offset** where the field notes are blank: a bounded one-dimensional search
  (scipy's ``minimize_scalar``) of the weighted residual, the arrival re-estimated at each trial.

The residual is then split by sensor, run, time window (``on_span``: first axle on the bridge
to the last axle off it; ``free_vibration``: after) and band (``quasi_static``: zero-phase
low-pass at half the model's first frequency; ``dynamic``: the rest). Each cell's ``rms`` is
divided by the noise standard deviation of that band (the noise's share of the band estimated
from the Welch spectrum of the pre-arrival records), so that a cell with nothing but noise
scores about 1; ``share`` is the cell's part of the excess residual energy.
"""
from __future__ import annotations

import functools
import math
import warnings
from dataclasses import dataclass, field

import numpy as np
import scipy.signal as ss

from .forward import sample

PRE_MARGIN_S = 0.05


@dataclass
class RunData:
    id: str
    t: np.ndarray               # record times (s, from the start of the acquisition)
    Y: np.ndarray               # (n, n_sensors) SI; NaN where missing
    fs: float
    aa_hz: float
    vehicle: str
    speed_logged: float         # m/s, nan if blank
    lane_logged: float          # m, nan if blank
    direction: int
    notes: str = ""
    arrival: float = float("nan")
    zero: np.ndarray = None
    pre_n: int = 0
    speed: float = float("nan")  # the speed used (logged, or the nuisance estimate)
    lane: float = float("nan")
    t_cross: float = float("nan")
    fit0: int = 0                # first sample of the fit window
    heldout: bool = False
    dspeed: float = 0.0          # log speed change (nuisance within the notes' precision)
    dlane: float = 0.0           # path change (m)
    speed_prec: float = 0.0      # relative precision of the logged speed (half a last digit)
    lane_prec: float = 0.0       # precision of the logged path (m)
    dspeed_free: float = None    # what the records alone say (unbounded estimates)
    dlane_free: float = None

    @property
    def speed_blank(self):
        return not np.isfinite(self.speed_logged)

    @property
    def lane_blank(self):
        return not np.isfinite(self.lane_logged)

    def zeroed(self):
        return self.Y - self.zero[None, :]


@dataclass
class Noise:
    sigma: np.ndarray            # per sensor (SI)
    tau: np.ndarray              # integrated autocorrelation time (samples)
    qs_fraction: np.ndarray = None   # share of the noise variance below the quasi-static corner
    per_run: dict = field(default_factory=dict)


def notes_precision(rec) -> dict:
    """Per run: (relative speed precision, path precision in m): half a unit of the last digit
    the notes write (\"20.0 mph\" -> 0.05 mph). Read from runs.csv's text."""
    import csv
    import re
    from ..units import parse_quantity
    out = {}
    path = getattr(rec, "folder", None)
    if path is None:
        return out
    f = path / "runs.csv"
    if not f.exists():
        return out
    with f.open(newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(line for line in fh if not line.lstrip().startswith("#")))
    num = re.compile(r"^\s*[-+]?(\d*)(?:\.(\d+))?(?:[eE][-+]?\d+)?\s*(.*)$")

    def half_unit(text, fam):
        if not text or not text.strip():
            return 0.0
        m = num.match(text)
        if not m or not m.group(3):
            return 0.0
        dec = len(m.group(2) or "")
        try:
            return parse_quantity(f"{0.5 * 10 ** -dec} {m.group(3)}", fam)
        except Exception:
            return 0.0
    for row in rows:
        rid = (row.get("run_id") or "").strip()
        sp_ = (row.get("speed") or "").strip()
        hs = half_unit(sp_, "speed")
        v = 0.0
        if sp_:
            try:
                v = parse_quantity(sp_, "speed")
            except Exception:
                v = 0.0
        out[rid] = (hs / v if v > 0 else 0.0, half_unit((row.get("lane_offset") or "").strip(),
                                                         "length"))
    return out


def load_runs(rec, sensors) -> list[RunData]:
    runs = []
    prec = notes_precision(rec)
    for rid, run in rec.runs.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            df = rec.record_si(rid)
        t = df["time_s"].to_numpy(float)
        Y = np.full((len(t), len(sensors)), np.nan)
        for j, s in enumerate(sensors):
            if s.id in df.columns:
                Y[:, j] = df[s.id].to_numpy(float)
        runs.append(RunData(rid, t, Y, float(run.fs_hz), float(run.antialias_hz), run.vehicle,
                            float(run.speed_m_s), float(run.lane_offset_m), int(run.direction),
                            run.notes))
        runs[-1].speed_prec, runs[-1].lane_prec = prec.get(rid, (0.0, 0.0))
    return runs


def _nanmean0(a, axis=0):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = np.nanmean(a, axis=axis)
    return np.where(np.isfinite(m), m, 0.0)


def provisional_zero(run: RunData) -> np.ndarray:
    """The median of the first 0.3 s (at least 10 samples), before the arrival is known."""
    n = max(10, int(0.3 * run.fs))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        z = np.nanmedian(run.Y[:n], axis=0)
    return np.where(np.isfinite(z), z, 0.0)


def robust_sigma(run: RunData) -> np.ndarray:
    """Noise estimate from first differences of the first 0.5 s (MAD), before arrival is known."""
    n = max(20, int(0.5 * run.fs))
    d = np.diff(run.Y[:n], axis=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mad = np.nanmedian(np.abs(d - np.nanmedian(d, axis=0)), axis=0)
    return np.where(np.isfinite(mad) & (mad > 0), 1.4826 * mad / math.sqrt(2), 1.0)


def pre_window(run: RunData) -> int:
    """Number of samples before arrival used for zero and noise."""
    margin = max(PRE_MARGIN_S, 5.0 / run.fs)
    return int(np.searchsorted(run.t, run.arrival - margin))


def zero_and_noise(run: RunData, min_samples: int = 20):
    """Zero (mean) and noise (standard deviation) of each channel before arrival."""
    n = pre_window(run)
    run.pre_n = n
    if n < min_samples:
        warnings.warn(f"run {run.id}: only {n} samples before the vehicle arrives; zero from "
                      "the first samples, noise from first differences", stacklevel=2)
        run.zero = provisional_zero(run)
        return run.zero, robust_sigma(run), n
    seg = run.Y[:n]
    run.zero = _nanmean0(seg)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sd = np.nanstd(seg, axis=0, ddof=1)
    return run.zero, sd, n


def autocorrelation_time(x: np.ndarray, max_lag: int = 20) -> float:
    """1 + 2 sum of the autocorrelation until it first drops below 0.05."""
    x = x[np.isfinite(x)]
    if len(x) < 4 * max_lag:
        return 1.0
    x = x - x.mean()
    v = float(x @ x)
    if v <= 0:
        return 1.0
    tau = 1.0
    for k in range(1, max_lag + 1):
        rho = float(x[:-k] @ x[k:]) / v
        if rho < 0.05:
            break
        tau += 2.0 * rho
    return tau


def pooled_noise(runs: list[RunData], sigmas: dict) -> Noise:
    """Per-sensor noise pooled over the runs' pre-arrival windows."""
    ns = runs[0].Y.shape[1]
    num = np.zeros(ns)
    den = np.zeros(ns)
    taus = [[] for _ in range(ns)]
    for r in runs:
        n = r.pre_n
        if n < 20:
            s = sigmas[r.id]
            num += s ** 2 * 10
            den += 10
            continue
        seg = r.Y[:n] - r.zero[None, :]
        for j in range(ns):
            x = seg[:, j]
            ok = np.isfinite(x)
            if ok.sum() > 2:
                num[j] += float(np.sum(x[ok] ** 2))
                den[j] += ok.sum() - 1
                taus[j].append((ok.sum(), autocorrelation_time(x)))
    sig = np.sqrt(num / np.maximum(den, 1))
    sig = np.where(sig > 0, sig, np.nanmax(sig) if np.any(sig > 0) else 1.0)
    tau = np.array([sum(n * t for n, t in tj) / sum(n for n, _ in tj) if tj else 1.0
                    for tj in taus])
    return Noise(sig, np.maximum(tau, 1.0), per_run=dict(sigmas))


def qs_noise_fraction(runs: list[RunData], noise: Noise, f_qs: float) -> np.ndarray:
    """Share of each sensor's noise variance passed by the quasi-static filter (the zero-phase
    4-pole Butterworth at f_qs): Welch spectrum of the pre-arrival records (no detrending, so
    the lowest frequencies count) weighted by the filter's squared gain."""
    ns = runs[0].Y.shape[1]
    out = np.zeros(ns)
    for j in range(ns):
        num = den = 0.0
        for r in runs:
            x = (r.Y[:r.pre_n, j] - r.zero[j])
            x = x[np.isfinite(x)]
            if len(x) < 32:
                continue
            f, p = ss.welch(x, fs=r.fs, nperseg=min(len(x), 256), detrend=False)
            sos = ss.butter(4, min(f_qs, 0.45 * r.fs), fs=r.fs, output="sos")
            _, h = ss.sosfreqz(sos, worN=f, fs=r.fs)
            num += float(np.sum(p * np.abs(h) ** 4)) * len(x)
            den += float(np.sum(p)) * len(x)
        out[j] = num / den if den > 0 else 2 * f_qs / runs[0].fs
    return np.clip(out, 1e-3, 1.0)


# ---------------------------------------------------------------------------- arrival time
def _weights(sig):
    return 1.0 / np.asarray(sig) ** 2


def coarse_arrival(run: RunData, resp, sig, zero) -> float:
    """Whole-sample shift maximising the weighted fit of the model to the zeroed record."""
    fs = run.fs
    dt = 1.0 / fs
    n = len(run.t)
    Yz = run.Y - zero[None, :]
    W = _weights(sig)
    tk = np.arange(0.0, resp.tau[-1], dt)
    P, _ = sample(resp, tk)
    m = len(tk)
    best, best_score = 0.0, -np.inf
    # score(shift) = 2 sum y p - sum p^2 over the overlap (weighted, all sensors)
    Yzf = np.where(np.isfinite(Yz), Yz, 0.0)
    valid = np.isfinite(Yz).astype(float)
    L = n + m
    nfft = 1 << int(math.ceil(math.log2(L)))
    corr = np.zeros(n)
    energy = np.zeros(n)
    for j in range(Yz.shape[1]):
        if W[j] == 0 or not np.any(P[:, j]):
            continue
        fy = np.fft.rfft(Yzf[:, j], nfft)
        fp = np.fft.rfft(P[:, j], nfft)
        fv = np.fft.rfft(valid[:, j], nfft)
        fp2 = np.fft.rfft(P[:, j] ** 2, nfft)
        c = np.fft.irfft(fy * np.conj(fp), nfft)[:n]
        e = np.fft.irfft(fv * np.conj(fp2), nfft)[:n]
        corr += W[j] * c
        energy += W[j] * e
    score = 2 * corr - energy
    # the whole passage must fit in the record
    t_need = resp.t_cross
    last = int(max(1, (run.t[-1] - t_need) * fs))
    k = int(np.argmax(score[:last]))
    best = run.t[0] + k * dt
    return best


def refine_arrival(run: RunData, resp, sig, zero, t_a: float, iters: int = 6,
                   gains=None, drift=None) -> tuple[float, float]:
    """Gauss-Newton on the continuous shift; returns (t_a, its standard deviation).

    ``resp`` is a :class:`~.forward.SimResponse` or any object with ``at(t_rel) -> (P, dP)``
    (a sum of responses)."""
    at = resp.at if hasattr(resp, "at") else (lambda t_rel: sample(resp, t_rel))
    W = _weights(sig)
    Yz = run.Y - zero[None, :]
    if drift is not None:
        Yz = Yz - drift
    ok = np.isfinite(Yz)
    g = np.ones(Yz.shape[1]) if gains is None else gains
    sd = float("nan")
    for _ in range(iters):
        P, dP = at(run.t - t_a)
        r = np.where(ok, Yz - g * P, 0.0)
        d = np.where(ok, g * dP, 0.0)        # d r / d t_a = + dP
        num = float(np.sum(W * np.sum(r * d, axis=0)))
        den = float(np.sum(W * np.sum(d * d, axis=0)))
        if den <= 0:
            break
        step = -num / den
        step = float(np.clip(step, -2.0 / run.fs, 2.0 / run.fs))
        t_a += step
        sd = 1.0 / math.sqrt(den)
        if abs(step) < 1e-6 / run.fs:
            break
    return t_a, sd


def arrival(run: RunData, resp, sig, zero=None) -> float:
    z = provisional_zero(run) if zero is None else zero
    t0 = coarse_arrival(run, resp, sig, z)
    t_a, _ = refine_arrival(run, resp, sig, z, t0)
    return t_a


# ---------------------------------------------------------------------------- residual cells
@functools.lru_cache(maxsize=256)
def _lowpass_design(fc: float, fs: float):
    """The 4-pole Butterworth low-pass's sections and their steady-state initial conditions
    (``scipy.signal.butter``, ``scipy.signal.sosfilt_zi``), designed once per (fc, fs): a
    diagnosis filters the same two bands thousands of times, and the design cost three times
    the filtering."""
    sos = ss.butter(4, fc, fs=fs, output="sos")
    return sos, ss.sosfilt_zi(sos)   # shared by every caller: never written to


def lowpass(x: np.ndarray, fc: float, fs: float) -> np.ndarray:
    """Zero-phase 4-pole Butterworth low-pass along axis 0 (NaN treated as 0): forward and
    backward through the sections with odd extension at both ends, as
    ``scipy.signal.sosfiltfilt`` with its default padding (the same operations in the same
    order, so the same numbers), the design cached (:func:`_lowpass_design`). Written out
    rather than calling ``sosfiltfilt`` on the cached sections: that recomputes the initial
    conditions and validates its padding on every call, 0.38 ms against 0.17 ms for a
    2,400-sample channel (measured), on a path a diagnosis takes about 10^5 times."""
    if fc >= 0.5 * fs:
        return x.copy()
    xx = np.where(np.isfinite(x), x, 0.0)
    if xx.shape[0] < 30:
        return xx
    sos, zi = _lowpass_design(float(fc), float(fs))
    edge = 3 * (2 * len(sos) + 1 - min(int((sos[:, 2] == 0).sum()), int((sos[:, 5] == 0).sum())))
    ext = np.concatenate((2 * xx[:1] - xx[edge:0:-1], xx, 2 * xx[-1:] - xx[-2:-(edge + 2):-1]),
                         axis=0)
    zi = zi.reshape((len(sos), 2) + (1,) * (xx.ndim - 1))
    y, _ = ss.sosfilt(sos, ext, axis=0, zi=zi * ext[:1])
    y, _ = ss.sosfilt(sos, y[::-1], axis=0, zi=zi * y[-1:])
    return y[::-1][edge:-edge]


@dataclass
class Cell:
    sensor: str
    run: str
    band: str
    window: str
    window_s: tuple
    rms: float
    n: int
    excess: float


def residual_cells(runs, residuals, sensors, noise: Noise, f_qs: float) -> list[Cell]:
    """Split residuals (dict run id -> (n, ns) SI, NaN outside the fit) into cells."""
    cells = []
    sig = noise.sigma
    frac = noise.qs_fraction
    for r in runs:
        R = residuals[r.id]
        i0 = r.fit0
        t = r.t[i0:]
        Rf = R[i0:]
        qs = lowpass(Rf, f_qs, r.fs)
        dyn = np.where(np.isfinite(Rf), Rf, 0.0) - qs
        okm = np.isfinite(Rf)
        t_end_span = r.arrival + r.t_cross
        wins = {"on_span": (t >= r.arrival) & (t <= t_end_span),
                "free_vibration": t > t_end_span}
        for wname, wm in wins.items():
            if wm.sum() < 5:
                continue
            ws = (float(t[wm][0]), float(t[wm][-1]))
            for band, X, f in (("quasi_static", qs, frac), ("dynamic", dyn, 1 - frac)):
                for j, s in enumerate(sensors):
                    m = wm & okm[:, j]
                    n = int(m.sum())
                    if n < 5:
                        continue
                    sb = sig[j] * math.sqrt(max(f[j], 1e-3))
                    e = float(np.mean(X[m, j] ** 2)) / sb ** 2
                    cells.append(Cell(s.id, r.id, band, wname, ws, math.sqrt(e), n,
                                      max(e - 1.0, 0.0) * n))
    tot = sum(c.excess for c in cells) or 1.0
    for c in cells:
        c.excess = c.excess / tot
    return cells


# ---------------------------------------------------------------------------- modal identification
def free_decay_modes(t, X, f_guess, n_modes=2, min_cycles=2.0):
    """Frequencies and damping ratios of a free decay shared by several channels: variable
    projection (scipy least_squares over f, zeta; amplitudes linear). ``X`` (n, m) zeroed;
    returns (f, zeta) arrays or None when the window is too short."""
    from scipy.optimize import least_squares

    ok = np.all(np.isfinite(X), axis=1)
    t = t[ok] - t[ok][0]
    X = X[ok]
    if len(t) < 20 or t[-1] * min(f_guess) < min_cycles:
        return None
    f_guess = list(f_guess)[:n_modes]

    def basis(p):
        cols = []
        for k in range(len(f_guess)):
            f, z = p[2 * k], p[2 * k + 1]
            w = 2 * math.pi * f
            env = np.exp(-z * w * t)
            wd = w * math.sqrt(max(1 - z * z, 1e-6))
            cols += [env * np.cos(wd * t), env * np.sin(wd * t)]
        cols.append(np.ones_like(t))
        return np.column_stack(cols)

    def res(p):
        B = basis(p)
        coef, *_ = np.linalg.lstsq(B, X, rcond=None)
        return (X - B @ coef).ravel()

    p0 = []
    lo, hi = [], []
    for f in f_guess:
        p0 += [f, 0.02]
        lo += [0.7 * f, 1e-4]
        hi += [1.3 * f, 0.3]
    try:
        sol = least_squares(res, p0, bounds=(lo, hi), x_scale="jac", max_nfev=60)
    except Exception:
        return None
    p = sol.x
    return np.array(p[0::2]), np.array(p[1::2])


def mismatch_map_figure(path, sensors, runs, cells, title="", value="rms"):
    """Heat map of the noise-normalised residual: sensors by (run, window), one panel per band."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = [(r.id, w) for r in runs for w in ("on_span", "free_vibration")]
    sid = [s.id for s in sensors]
    fig, axes = plt.subplots(1, 2, figsize=(max(8, 0.45 * len(cols) + 4), 0.28 * len(sid) + 2.2),
                             sharey=True)
    for ax, band in zip(axes, ("quasi_static", "dynamic")):
        M = np.full((len(sid), len(cols)), np.nan)
        for c in cells:
            if c.band != band:
                continue
            try:
                M[sid.index(c.sensor), cols.index((c.run, c.window))] = c.rms
            except ValueError:
                pass
        im = ax.imshow(np.log10(np.maximum(M, 0.3)), aspect="auto", cmap="magma_r",
                       vmin=0.0, vmax=max(1.0, np.nanmax(np.log10(np.maximum(M, 1.0)))
                                          if np.isfinite(M).any() else 1.0))
        ax.set_xticks(range(len(cols)))
        ax.set_xticklabels([f"{r} {'on' if w == 'on_span' else 'free'}" for r, w in cols],
                           rotation=90, fontsize=7)
        ax.set_yticks(range(len(sid)))
        ax.set_yticklabels(sid, fontsize=7)
        ax.set_title(f"{band.replace('_', '-')} band", fontsize=9)
        cb = fig.colorbar(im, ax=ax, fraction=0.04)
        cb.set_label("log10 noise-normalised RMS", fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
