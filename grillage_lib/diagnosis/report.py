"""Show: the diagnosis report (JSON of the interfaces page), a readable text report, figures."""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..files.output import write_atomic
from . import mechanisms as MM

MPH, IN = 0.44704, 0.0254


def _f(v, nd=6):
    if isinstance(v, (float, np.floating)):
        v = float(v)
        return v if math.isfinite(v) else None
    return v


def _outside(v):
    """The text report's mark of a sensor outside the budget: its own test, or its mirror
    group's (budget.mirror_contrasts) where that is the smaller p."""
    if not v.get("outside"):
        return ""
    return " OUTSIDE" + (" (mirror)" if v.get("mirror_p", 1.0) < v.get("p", 1.0) else "")


def _clean(o):
    if isinstance(o, dict):
        return {str(k): _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (float, np.floating)):
        return _f(o)
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.ndarray):
        return _clean(o.tolist())
    return o


@dataclass
class DiagnosisResult:
    bridge: object
    recordings: object
    sensors: list
    runs: list
    noise: object
    verdict: str
    mechanisms: list
    partial: list
    cells_before: list
    cells_after: list
    fit: dict
    screens: list
    tried: dict
    history: list
    nuisances: dict
    consistency: dict
    modal: dict
    notes: list
    timing: dict
    preds_before: dict = field(repr=False, default=None)
    preds_after: dict = field(repr=False, default=None)
    f_qs: float = float("nan")
    n_sims: int = 0
    sim_s: float = 0.0
    quality: object = field(repr=False, default=None)    # quality.QualityState
    budget: dict = field(default_factory=dict)          # the model-form budget and its test
    magnitude_phase: list = field(default_factory=list)  # Sprague-Geers M, P per sensor and run
    within_budget: list = field(default_factory=list)   # mechanisms fitted but inside the budget

    @property
    def data_quality(self) -> list:
        """The recording faults found before the physics (the report's ``data_quality``)."""
        return self.quality.report() if self.quality is not None else []

    # ------------------------------------------------------------------ JSON report
    def _mismatch(self, cells, n=25):
        rows = [c for c in cells if c.rms > 1.5]
        rows.sort(key=lambda c: -c.excess)
        return [{"sensor": c.sensor, "run": c.run, "band": c.band, "window": c.window,
                 "window_s": [round(c.window_s[0], 3), round(c.window_s[1], 3)],
                 "rms": round(c.rms, 3), "share": round(c.excess, 4)} for c in rows[:n]]

    def report(self) -> dict:
        sens = self.sensors
        noise = {s.id: float(self.noise.sigma[j] / s.to_si) for j, s in enumerate(sens)}
        baseline = {r.id: {s.id: float(r.zero[j] / s.to_si) for j, s in enumerate(sens)}
                    for r in self.runs}
        speed = {r.id: self.nuisances["speed_after"][r.id] / MPH for r in self.runs if r.speed_blank}
        lane = {r.id: self.nuisances["lane_after"][r.id] / IN for r in self.runs if r.lane_blank}
        scr = sorted(self.screens, key=lambda s: -s.dbic)
        out = {
            "verdict": self.verdict,
            "data_quality": self.data_quality,
            "mismatch": self._mismatch(self.cells_before),
            "mechanisms": [{k: m[k] for k in ("id", "parameters", "uncertainty", "evidence",
                                              "explanation", "uncertainty_parts",
                                              "evidence_beyond_budget") if k in m}
                           for m in self.mechanisms],
            "nuisance": {
                "arrival_s": {k: round(v, 5) for k, v in self.nuisances["arrival_after"].items()},
                "arrival_sd_s": self.nuisances["arrival_sd"],
                "lane_offset_in": lane, "speed_mph": speed, "baseline": baseline},
            "noise": noise,
            "noise_autocorrelation_samples": {s.id: float(self.noise.tau[j])
                                              for j, s in enumerate(sens)},
            "fit": self.fit,
            "mismatch_after": self._mismatch(self.cells_after),
            "partial_explanation": [{k: m[k] for k in ("id", "parameters", "uncertainty",
                                                       "evidence")} for m in self.partial],
            "consistency": self.consistency,
            "budget": self.budget,
            "modal": self.modal,
            "magnitude_phase": self.magnitude_phase,
            "within_budget": [{k: m[k] for k in ("id", "parameters", "uncertainty",
                                                 "evidence_beyond_budget") if k in m}
                              for m in self.within_budget],
            "candidates": [{"candidate": s.cand.label, "dchi2_linear": s.dchi2,
                            "dbic_linear": s.dbic, "effect_sigma_linear": s.effect_sigma}
                           for s in scr[:15]],
            "trials": self.tried,
            "selection": self.history,
            "notes": self.notes,
            "timing_s": {**self.timing, "simulations": self.n_sims, "simulation_s": self.sim_s},
        }
        return _clean(out)

    def write_json(self, path):
        write_atomic(path, json.dumps(self.report(), indent=2) + "\n")

    # ------------------------------------------------------------------ text report
    def text(self) -> str:
        rep = self.report()
        L = []
        b = self.bridge
        cal, hold = self.fit["calibration"], self.fit["heldout"]
        L.append(f"[[Diagnosis]] {b.name}")
        L.append(f"    recordings         = {getattr(self.recordings, 'folder', '')}")
        L.append(f"    verdict            = {self.verdict}")
        L.append(f"    sensors            = {len(self.sensors)}")
        L.append(f"    runs               = {len(self.runs)} (calibration {len(cal['runs'])}, "
                 f"held-out {len(hold['runs'])})")
        L.append(f"    wall time          = {self.timing.get('total_s', 0):.1f} s "
                 f"({self.n_sims} simulations)")
        L.append("[[Fit]]  noise-normalised RMS (1 = noise), R^2, mean peak error (noise SD)")
        for name, blk in (("calibration", cal), ("held-out", hold)):
            if not blk.get("before"):
                continue
            bf, af = blk["before"], blk["after"]
            L.append(f"    {name:<12} before: rms {bf['rms']:8.3f}  R2 {bf['r2']:.5f}  peak "
                     f"{bf['peak_error_sigma']:.2f}   after: rms {af['rms']:8.3f}  R2 "
                     f"{af['r2']:.5f}  peak {af['peak_error_sigma']:.2f}")
            if blk.get("before_profiled"):
                L.append(f"    {'':<12} each model at the records' first frequency (the "
                         f"budget's frequency nuisance): rms {blk['before_profiled']['rms']:8.3f}"
                         f" -> {blk['after_profiled']['rms']:8.3f}")
        dq = self.data_quality
        L.append("[[Data quality]] faults of the recording, kept out of the physics"
                 + ("  (none found)" if not dq else ""))
        from .quality import summary_lines
        for line in summary_lines(dq):
            L.append(f"    {line}")
        L.append("[[Mechanisms]]" + ("  (none)" if not self.mechanisms else ""))
        for m in self.mechanisms:
            mech = MM.MECHANISMS[m["id"]]
            L.append(f"    {m['id']}: {mech.title}")
            for k, v in m["parameters"].items():
                u = m["uncertainty"].get(k)
                if isinstance(v, (int, float)):
                    rel = f" ({100 * abs(u / v):.1f}%)" if u and v else ""
                    L.append(f"        {k:<38} = {v:.5g}" + (f" +/- {u:.3g}{rel}" if u is not None else ""))
                else:
                    L.append(f"        {k:<38} = {v}")
            L.append(f"        what it means: {m['explanation']}")
            L.append(f"        evidence: {m['evidence']}")
        if self.partial:
            L.append("[[Partial explanation]] (the residual is not explained; these help most)")
            for m in self.partial:
                L.append(f"    {m['id']}: {m['parameters']}")
        if self.verdict == "unexplained":
            w = self.consistency["after" if self.partial else "before"]["worst"][:5]
            L.append("[[Unexplained residual]] (F = residual variance / noise variance)")
            for x in w:
                L.append(f"    {x['sensor']:<8} run {x['run']:<6} {x.get('window', ''):<15} "
                         f"F = {x['F']:.2f} (critical {x['critical']:.2f})")
        L.append("[[Where the mismatch lives]] (engineer's model; cells with rms > 1.5)")
        for c in rep["mismatch"][:10]:
            L.append(f"    {c['sensor']:<8} run {c['run']:<6} {c['band']:<13} {c['window']:<15} "
                     f"rms {c['rms']:7.2f}  share {c['share']:.3f}")
        L.append("[[Nuisances]]")
        for rid, ta in rep["nuisance"]["arrival_s"].items():
            extra = ""
            if rid in rep["nuisance"]["speed_mph"]:
                extra += f"  speed {rep['nuisance']['speed_mph'][rid]:.2f} mph (blank note)"
            if rid in rep["nuisance"]["lane_offset_in"]:
                extra += f"  path {rep['nuisance']['lane_offset_in'][rid]:.1f} in (blank note)"
            L.append(f"    run {rid:<6} arrival {ta:8.4f} s{extra}")
        md = self.modal or {}
        if md.get("record"):
            L.append("[[Free vibration]] first mode identified from the records and from the "
                     "models (free decay after the last axle leaves)")
            for k in ("record", "before", "after"):
                for e in md.get(k) or []:
                    L.append(f"    {k:<7} f = {e['f_hz']:.4f} +/- {e['f_sd_hz']:.4f} Hz, damping "
                             f"{100 * e['zeta']:.2f} +/- {100 * e['zeta_sd']:.2f} % "
                             f"({e['runs']} runs)")
        bud = self.budget or {}
        if bud:
            ff = bud.get("first_frequency", {})
            L.append("[[Model-form budget]] relative SD allowed (discretisation measured + "
                     "idealisation allowance); excess = residual beyond noise / signal")
            ds = next((v["sources"].get("data_scale") for k, v in bud.items()
                       if k != "first_frequency" and "sources" in v
                       and v["sources"].get("data_scale", 1.0) != 1.0), None)
            if ds is not None:
                L.append(f"    the records' own scale of the quasi-static allowance: {ds:.2f} (a "
                         f"mechanism's evidence is weighed under it; each sensor is judged "
                         f"against the allowance)")
            if ff:
                L.append(f"    first frequency  budget {100 * ff['relative']:.2f} % "
                         f"(limit {100 * (ff.get('limit') or float('nan')):.2f} %), misfit "
                         f"before {100 * (ff.get('before', {}).get('misfit') or float('nan')):+.2f} %"
                         f", after {100 * (ff.get('after', {}).get('misfit') or float('nan')):+.2f} %")
            for sid, v in bud.items():
                if sid == "first_frequency" or "before" not in v:
                    continue
                src = v["sources"]
                L.append(f"    {sid:<8} budget {100 * v['relative']:5.2f} % (disc "
                         f"{100 * src['discretisation']:.2f} + ideal {100 * src['idealisation']:.1f})"
                         f"  excess before {100 * v['before']['excess']:6.2f} %"
                         f"{_outside(v['before']) or '        '}"
                         f"  after {100 * v['after']['excess']:6.2f} %"
                         f"{_outside(v['after'])}")
        if self.within_budget:
            L.append("[[Within the budget]] fitted, but its evidence does not survive the "
                     "model-form budget (chi-square beyond the budget against the BIC penalty): "
                     "not named")
            for m in self.within_budget:
                eb = m.get("evidence_beyond_budget", {})
                L.append(f"    {m['id']}: {m['parameters']}  (evidence {eb.get('dchi2', float('nan')):.1f}, "
                         f"penalty {eb.get('penalty', float('nan')):.1f})")
        if self.magnitude_phase:
            L.append("[[Magnitude and phase]] Sprague-Geers M (magnitude, >0: model large) and "
                     "P (phase, 0..1), before -> after")
            for row in self.magnitude_phase:
                b_, a_ = row["before"], row["after"]
                fm = (lambda v: f"{v:+.3f}" if v is not None and math.isfinite(v) else "  n/a ")
                L.append(f"    {row['sensor']:<8} run {row['run']:<6} M {fm(b_['M'])} -> "
                         f"{fm(a_['M'])}   P {fm(b_['P'])} -> {fm(a_['P'])}")
        if self.notes:
            L.append("[[Notes]]")
            for n in self.notes:
                L.append(f"    {n}")
        return "\n".join(L)

    def __str__(self):
        return self.text()

    # ------------------------------------------------------------------ figures
    def figures(self, folder):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from .locate import mismatch_map_figure

        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        mismatch_map_figure(folder / "mismatch_map_before.png", self.sensors, self.runs,
                            self.cells_before, "noise-normalised residual, engineer's model")
        mismatch_map_figure(folder / "mismatch_map_after.png", self.sensors, self.runs,
                            self.cells_after, "noise-normalised residual, diagnosed model")
        # overlays of the worst cells
        worst = sorted(self.cells_before, key=lambda c: -c.excess)
        seen, picks = set(), []
        if self.quality is not None:
            # the records with masked samples first (up to two), so that the overlays show them
            for rid, M in self.quality.masked.items():
                for j in np.flatnonzero(M.any(axis=0)):
                    key = (self.sensors[j].id, rid)
                    if key not in seen and len(picks) < 2:
                        seen.add(key)
                        picks.append(key)
        for c in worst:
            if (c.sensor, c.run) not in seen:
                seen.add((c.sensor, c.run))
                picks.append((c.sensor, c.run))
            if len(picks) == 4:
                break
        if picks:
            fig, axes = plt.subplots(len(picks), 1, figsize=(9, 2.3 * len(picks)), squeeze=False)
            sid = [s.id for s in self.sensors]
            runs = {r.id: r for r in self.runs}
            for ax, (s, rid) in zip(axes[:, 0], picks):
                j = sid.index(s)
                r = runs[rid]
                u = self.sensors[j].to_si
                ax.plot(r.t, (r.Y[:, j] - r.zero[j]) / u, color="0.5", lw=0.7, label="record")
                q = self.quality
                if q is not None and rid in q.masked and q.masked[rid][:, j].any():
                    mk = q.masked[rid][:, j]
                    ax.plot(r.t[mk], (q.original[rid][mk, j] - r.zero[j]) / u, "x", color="C1",
                            ms=4, label="masked (data quality)")
                ax.plot(r.t, self.preds_before[rid][:, j] / u, color="C0", lw=1.0,
                        label="engineer's model")
                ax.plot(r.t, self.preds_after[rid][:, j] / u, color="C3", lw=1.0, ls="--",
                        label="diagnosed model")
                ax.set_ylabel(f"{s} ({self.sensors[j].units})", fontsize=8)
                ax.set_title(f"run {rid}", fontsize=8)
            axes[0, 0].legend(fontsize=7)
            axes[-1, 0].set_xlabel("time (s)")
            fig.tight_layout()
            fig.savefig(folder / "overlays.png", dpi=110)
            plt.close(fig)
        # spectra of the accelerometer with the largest dynamic residual
        import scipy.signal as ss
        acc = [j for j, s in enumerate(self.sensors) if s.kind == "accel"]
        if acc:
            dyn = [c for c in self.cells_before if c.band == "dynamic"
                   and self.sensors[[s.id for s in self.sensors].index(c.sensor)].kind == "accel"]
            c = max(dyn, key=lambda c: c.excess) if dyn else None
            if c is not None:
                j = [s.id for s in self.sensors].index(c.sensor)
                r = next(r for r in self.runs if r.id == c.run)
                fig, ax = plt.subplots(figsize=(7, 3.5))
                for lab, y, col in (("record", r.Y[r.fit0:, j] - r.zero[j], "0.4"),
                                    ("engineer's model", self.preds_before[r.id][r.fit0:, j], "C0"),
                                    ("diagnosed model", self.preds_after[r.id][r.fit0:, j], "C3")):
                    y = np.where(np.isfinite(y), y, 0.0) / self.sensors[j].to_si
                    f, p = ss.welch(y, fs=r.fs, nperseg=min(len(y), 256))
                    ax.semilogy(f, p, color=col, label=lab)
                ax.set_xlabel("frequency (Hz)")
                ax.set_ylabel(f"PSD of {c.sensor} ((in/s^2)^2/Hz)")
                ax.set_title(f"run {r.id}", fontsize=9)
                ax.legend(fontsize=7)
                fig.tight_layout()
                fig.savefig(folder / "spectra.png", dpi=110)
                plt.close(fig)
