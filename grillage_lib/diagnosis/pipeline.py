"""``diagnose``: locate, name, model, show (see the package docstring)."""
from __future__ import annotations

import dataclasses
import itertools
import math
import time
import warnings
from pathlib import Path

import numpy as np

from ..units import InputError
from . import mechanisms as MM
from .forward import Forward, sensor_specs
from .locate import (Noise, load_runs, pooled_noise, provisional_zero,
                     qs_noise_fraction, residual_cells, robust_sigma, zero_and_noise)
from .select import (A_MIN, EPS_PRIOR, MAX_MECHANISMS, MAX_PARTIAL_MECHANISMS, PRIOR_BASED,
                     SCREEN_TOP, Fitter, Problem, Screener, consistency, leaves_modes_alone)

#: candidates fitted per round when the slots of absorbed mechanisms are refilled (ranked by
#: their evidence beyond the budget, which costs two simulations per run each)
REFILL_TOP = 6
#: the span's idealisation as a length (m): a grillage puts each support's line of action at
#: the bearing's centre line, a real bearing anywhere on its pad (steel-reinforced elastomeric
#: pads are typically 9-14 in long along the girder: half of 12 in), so a crossing's time scale
#: is known to this share of the span only and a common speed factor within it is a nuisance
SPAN_IDEALISATION_M = 0.15


def _load_inputs(bridge, recordings):
    from ..bridge import Bridge
    from ..files.bridge_file import bridge_from_dict, is_engineering_form, read_toml
    from ..files.recordings import Recordings, load_recordings

    doc = None
    if isinstance(bridge, Bridge):
        b = bridge
        src = Path(b.source) if b.source else None
        if src is not None and src.suffix == ".toml" and src.exists():
            d = read_toml(src)
            if is_engineering_form(d):
                doc = d
    else:
        d = read_toml(bridge)
        b = bridge_from_dict(d, file=str(bridge))
        if is_engineering_form(d):
            doc = d
    if b.form != "plane":
        raise InputError(b.source or None, "mesh.form", "'plane' for the diagnosis (its "
                         "mechanisms change the plane form's transformed sections; the "
                         "downstand form is for analysis)", b.form)
    notes = []
    if isinstance(recordings, Recordings):
        rec = recordings
    else:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            rec = load_recordings(recordings, bridge=b)
        for w in caught:
            msg = str(w.message)
            if msg not in notes and len(notes) < 20:
                notes.append(msg)
    return b, doc, rec, notes


def _heldout_ids(runs, heldout):
    """The runs kept out of every fit: those given, else about a third of the runs chosen so
    that every path and direction of the test stays in the calibration set (runs grouped by
    logged path, blank paths together, and direction; in each group of two or more the 2nd,
    5th, ... run in file order is held out; a run alone in its group is never held out)."""
    run_ids = [r.id for r in runs]
    if heldout is not None:
        h = [str(x) for x in heldout]
        unknown = [x for x in h if x not in run_ids]
        if unknown:
            raise InputError("(heldout)", "heldout", f"run ids of runs.csv {run_ids}", unknown)
        return set(h)
    groups = {}
    for r in runs:
        key = ("blank" if r.lane_blank else round(r.lane_logged / 0.3048), r.direction)
        groups.setdefault(key, []).append(r.id)
    out = set()
    for members in groups.values():
        if len(members) >= 2:
            out.update(m for i, m in enumerate(members) if i % 3 == 1)
    return out


def metrics(prob, runs, preds):
    """Noise-normalised RMS, R^2 and mean peak error (noise SDs) over the fit windows."""
    sig = prob.noise.sigma
    ss_r = ss_y = n = 0.0
    peaks = []
    for r in runs:
        Y = r.Y[r.fit0:] - r.zero[None, :]
        P = preds[r.id][r.fit0:]
        R = (Y - P) / sig[None, :]
        ok = np.isfinite(R)
        ss_r += float(np.sum(R[ok] ** 2))
        ss_y += float(np.sum((Y / sig[None, :])[ok] ** 2))
        n += ok.sum()
        for j in range(Y.shape[1]):
            m = ok[:, j]
            if m.sum() > 5:
                peaks.append(abs(np.max(np.abs(Y[m, j])) - np.max(np.abs(P[m, j]))) / sig[j])
    return {"rms": math.sqrt(ss_r / max(n, 1)), "r2": 1.0 - ss_r / max(ss_y, 1e-300),
            "peak_error_sigma": float(np.mean(peaks)) if peaks else float("nan"),
            "samples": int(n)}


_RUN_STATE = ("zero", "speed", "lane", "dspeed", "dlane", "arrival", "fit0", "t_cross",
              "dspeed_free", "dlane_free")


def _per_run(prob, runs, step):
    """``step(run)`` for every run, independent per run (on the cores, :mod:`._parallel`):
    each run's located state (:data:`_RUN_STATE`) is set from the task's result, and the
    workers' simulation counts are added to the forward model's. Returns the steps' values."""
    from ._parallel import run_all
    fw = prob.fw

    def task(r):
        def go():
            n0, s0 = fw.n_sims, fw.sim_s
            v = step(r)
            return {k: getattr(r, k) for k in _RUN_STATE}, v, fw.n_sims - n0, fw.sim_s - s0
        return go

    n0 = fw.n_sims
    out = run_all([task(r) for r in runs])
    serial = fw.n_sims != n0                 # the tasks ran here (counted already)
    vals = []
    for r, (state, v, n, s) in zip(runs, out):
        for k, x in state.items():
            setattr(r, k, x)
        if not serial:
            fw.n_sims += n
            fw.sim_s += s
        vals.append(v)
    return vals


def _nuisances(prob, base, runs, b, vehicles):
    """Locate each run's nuisances under the engineer's model: zero and noise from the record
    before arrival, blank speed and path, arrival time, the speed and path within the notes'
    precision; sets each run's fit window and crossing time. Returns (noise, arrival SDs).
    Each run is located on its own between the poolings of the noise (:func:`_per_run`)."""
    sensors = prob.ctx.sensors
    sig0 = np.median([robust_sigma(r) for r in runs], axis=0)
    prob.set_noise(Noise(sig0, np.ones(len(sensors))))

    def first(r):
        # provisional zero and noise from the first samples; blank speed and path first (the
        # arrival, hence the pre-arrival window, depends on them)
        r.zero = provisional_zero(r)
        r.speed = r.speed_logged if not r.speed_blank else 12.0
        r.lane = r.lane_logged if not r.lane_blank else b.centre_y_m
        r.dspeed, r.dlane = 0.0, 0.0
        r.arrival = float("nan")
        if r.speed_blank:
            prob.search_blank(base, r, "speed")
        if r.lane_blank:
            prob.search_blank(base, r, "lane")
            if r.speed_blank:
                prob.search_blank(base, r, "speed", local=True)
        r.arrival, _ = prob.fit_arrival(base, r, coarse=True)

    def again(r):
        if r.speed_blank:
            prob.search_blank(base, r, "speed", local=True)
        if r.lane_blank:
            prob.search_blank(base, r, "lane", local=True)
        r.arrival, _ = prob.fit_arrival(base, r)

    def last(r):
        r.fit0 = int(np.searchsorted(r.t, r.arrival - 0.05))
        prob.refine_kinematics(base, r)
        r.arrival, sd = prob.fit_arrival(base, r)
        veh = vehicles[r.id]
        # until the last axle leaves the span (an oblique mesh: the far bearing line runs
        # across the deck, as Forward.response has it)
        r.t_cross = (b.span_m + float(veh.wheel_x_m.max()) + abs(math.tan(b.skew_rad))
                     * (b.right_edge_m - b.left_edge_m)) / prob.setting(base, r).speed
        return sd

    _per_run(prob, runs, first)
    sigmas = {}
    for it in range(2):
        for r in runs:
            _, sd, _ = zero_and_noise(r)
            sigmas[r.id] = sd
        noise = pooled_noise(runs, sigmas)
        prob.set_noise(noise)
        _per_run(prob, runs, again)
    sds = _per_run(prob, runs, last)
    arr_sd = {r.id: sd for r, sd in zip(runs, sds)}
    return noise, arr_sd


def diagnose(bridge, recordings, *, heldout=None, figures=None, report=None, verbose=False,
             max_mechanisms=MAX_MECHANISMS, idealisation_scale=1.0):
    """Diagnose the mismatch between a bridge model and load-test recordings.

    ``bridge``: a bridge file (path) or a :class:`~grillage_lib.bridge.Bridge`; an
    engineering-form file lets composite action and barrier participation be tried.
    ``recordings``: a recordings folder (path) or a loaded ``Recordings``. ``heldout``: the run
    ids kept out of every fit (default: about a third, every path and direction kept in the
    calibration set). ``figures``: a folder for the figures;
    ``report``: a JSON file to write. ``idealisation_scale``: multiplies the model-form
    budget's idealisation allowances (budget.IDEALISATION, the mirrors' asymmetry
    budget.MIRROR_ASYMMETRY and the span's SPAN_IDEALISATION_M; 1 for a grillage of a real bridge;
    below 1 only where the records are known to come from a structure idealised as the model
    is, e.g. a finer model of the same grillage, where 0 leaves the measured discretisation
    part alone). Returns a :class:`~.report.DiagnosisResult`.
    """
    if not (isinstance(idealisation_scale, (int, float)) and math.isfinite(idealisation_scale)
            and idealisation_scale >= 0):
        raise InputError(None, "idealisation_scale", "a finite number >= 0 (1 for a real bridge)",
                         idealisation_scale)
    from ._blas import single_threaded_blas

    with single_threaded_blas():
        return _diagnose(bridge, recordings, heldout=heldout, figures=figures, report=report,
                         verbose=verbose, max_mechanisms=max_mechanisms,
                         idealisation_scale=float(idealisation_scale))


def _diagnose(bridge, recordings, *, heldout, figures, report, verbose, max_mechanisms,
              idealisation_scale=1.0):
    from .report import DiagnosisResult

    t_start = time.perf_counter()
    log = (lambda *a: print(*a, flush=True)) if verbose else (lambda *a: None)
    b, doc, rec, load_notes = _load_inputs(bridge, recordings)
    sensors = sensor_specs(b, rec)
    runs = load_runs(rec, sensors)
    if not runs:
        raise InputError(str(getattr(rec, "folder", "")), "runs.csv", "at least one run")
    held = _heldout_ids(runs, heldout)
    for r in runs:
        r.heldout = r.id in held
    f_hi = min(r.aa_hz if np.isfinite(r.aa_hz) else 0.45 * r.fs for r in runs)
    f_hi = min(f_hi, min(0.45 * r.fs for r in runs))
    fw = Forward(sensors, f_hi, {r.id: r.aa_hz for r in runs})
    vehicles = {r.id: rec.vehicles[r.vehicle] for r in runs}
    ctx = MM.Context(b, doc, sensors, vehicles, runs)
    ctx.notes.extend(load_notes)
    MM.engineering_sensitivities(ctx)
    prob = Problem(ctx, fw)
    base = MM.realise(ctx, [])
    timing = {}

    # ---------------------------------------------------------------- data quality (record)
    # faults of the recording itself (spikes, dropouts, flat lines, clipping, dead channels)
    # found from the records alone and masked or left out before any physics
    from . import quality as DQ
    dq = DQ.screen_runs(runs, sensors)
    timing["data_quality_s"] = dq.wall_s

    # ---------------------------------------------------------------- locate: nuisances
    t0 = time.perf_counter()
    noise, arr_sd = _nuisances(prob, base, runs, b, vehicles)
    timing["nuisances_s"] = time.perf_counter() - t0
    log(f"nuisances: {timing['nuisances_s']:.1f} s")

    def preds_for(state, rr):
        return {r.id: prob.predict(state, r)[0] for r in rr}

    # ---------------------------------------------------------------- data quality (model)
    # reversed polarity, swapped labels and dead channels against the engineer's model at the
    # located nuisances: corrected or left out, then the nuisances located again
    pred0 = preds_for(base, runs)
    if DQ.screen_model(runs, sensors, pred0, noise.sigma, dq):
        t0 = time.perf_counter()
        noise, arr_sd = _nuisances(prob, base, runs, b, vehicles)
        timing["nuisances_s"] += time.perf_counter() - t0
        pred0 = preds_for(base, runs)
    timing["data_quality_s"] = dq.wall_s
    log(f"data quality: {len(dq.findings)} finding(s), {dq.wall_s:.2f} s")
    f1 = fw.first_frequency(b, base.bkey)
    f_qs = 0.5 * f1
    noise.qs_fraction = qs_noise_fraction(runs, noise, f_qs)

    cal = [r for r in runs if not r.heldout]
    hold = [r for r in runs if r.heldout]
    cands = MM.candidates(ctx)

    # ---------------------------------------------------------------- the model-form budget
    # discretisation part measured on the engineer's bridge (twice the mesh, the other mass
    # form) on the calibration runs, plus the frozen idealisation allowance (budget.py)
    from . import budget as BG
    from . import modal_id as MI
    bud = BG.measure(prob, base, cal, fw, scale=idealisation_scale)
    timing["budget_s"] = bud.wall_s
    # frequencies and damping as data: the first mode of the records' free vibration and of
    # the engineer's model; `damping` is a candidate only when the identified decay says so
    modal0 = MI.record_modes(prob, runs, pred0, pred0, f1)
    if not MI.damping_says_so(modal0):
        cands = [c for c in cands if c.id != "damping"]
        ctx.notes.append("damping not tried: the records' free decay matches the model's "
                         "(identified damping ratio within its uncertainty and 10 %)")
    log(f"budget: {bud.wall_s:.1f} s; modal {modal0.get('record')} vs {modal0.get('before')}")

    def residuals(preds, rr):
        return {r.id: np.where(np.arange(len(r.t))[:, None] >= r.fit0,
                               r.Y - r.zero[None, :] - preds[r.id], np.nan) for r in rr}

    psf_from_f1 = MI.added_mass_from_frequency(modal0, b)
    nuis0 = {r.id: (r.arrival, r.dspeed, r.dlane) for r in runs}
    cells0 = residual_cells(runs, residuals(pred0, runs), sensors, noise, f_qs)

    # ---------------------------------------------------------------- name: screening
    t0 = time.perf_counter()
    fitter = Fitter(prob, cal)
    base_fit = fitter.fit([], with_sd=False)
    base_fit.apply(cal)
    # the records' own scale of the quasi-static idealisation allowance, read from the
    # engineer's model at its fitted nuisances (budget.data_scale: its median sensor at the
    # budget test's median; at most the allowance, at least DATA_SCALE_FLOOR of it)
    t1 = time.perf_counter()
    s_data, p_hi = BG.data_scale(prob, cal, preds_for(base, cal), bud, f1)
    bud_ev = BG.with_data_scale(bud, s_data)   # a mechanism's evidence is weighed under this
    bud.evidence_scale = s_data        # reported; the budget test keeps the allowance
    timing["budget_s"] += time.perf_counter() - t1
    if s_data < 1.0:
        ctx.notes.append(f"model-form budget: the records put the quasi-static idealisation "
                         f"discrepancy at {s_data:.2f} of the allowance (the engineer's model's "
                         f"median strain, deflection or tilt sensor at the budget test's median "
                         f"there; its median p-value {p_hi:.2f} at the full allowance): a "
                         f"mechanism's evidence is weighed under that, each sensor still judged "
                         f"against the full allowance")
    log(f"budget data scale {s_data:.3f} ({time.perf_counter() - t1:.1f} s)")
    scr = Screener(prob, cal, base, base_fit)
    scr.added_mass_psf = psf_from_f1
    screens = scr.screen_all(cands)
    screens += scr.damage()
    timing["screening_s"] = time.perf_counter() - t0
    log(f"screening: {timing['screening_s']:.1f} s, {fw.n_sims} simulations")

    # ---------------------------------------------------------------- name + model: selection
    t0 = time.perf_counter()
    active = []                  # [(cand, x)]
    current = base_fit
    history = []
    tried = {}
    r_cur = scr.r0
    def settle(active, fit):
        """The within-precision nuisances re-fitted under the model of ``active`` (each run
        on its own); ``fit``'s chi-square and nuisances set there. Returns the whitened
        residual of the calibration runs."""
        st = MM.realise(ctx, active)
        _per_run(prob, cal, lambda r: prob.refine_kinematics(st, r, iters=1))
        pc = preds_for(st, cal)
        fit.chi2 = float(sum(np.sum(prob.whitened(r, pc[r.id]) ** 2) for r in cal))
        fit.nuis = {r.id: (r.arrival, r.dspeed, r.dlane) for r in cal}
        return np.concatenate([prob.whitened(r, pc[r.id]).ravel() for r in cal])

    damp_c = next((c for c in cands if c.id == "damping"), None)
    z_rec, z_eng = ((modal0.get(k) or [None])[0] for k in ("record", "before"))
    if damp_c is not None and max_mechanisms > 0 and b.damping.ratio > 0 and z_rec and z_eng:
        # damping enters on the decay's evidence, at the ratio the decay gives (the
        # engineer's ratio times the records' identified ratio over the engineer's model's:
        # the identification's own bias cancels), before any waveform trial: a time-domain
        # fit cannot see a decay whose phase drifts with a frequency a few per cent off (a
        # lighter damping rings longer, out of phase). It enters where the decay datum's
        # chi-square beats the candidate's penalty (the gate opened at three SDs).
        dz = z_rec["zeta"] - z_eng["zeta"]
        var_z = (z_rec.get("zeta_sd") or 0.0) ** 2 + (z_eng.get("zeta_sd") or 0.0) ** 2
        d_decay = dz * dz / max(var_z, 1e-12)
        ratio = b.damping.ratio * z_rec["zeta"] / z_eng["zeta"]
        if d_decay - scr.penalty(damp_c) > 0 and ratio > 0:
            x_d = np.array([math.log(max(ratio, 1e-4))])
            active = [(damp_c, x_d)]
            current = dataclasses.replace(base_fit, active=list(active), x=[x_d], sd=None)
            r_cur = settle(active, current)
            history.append({"accepted": damp_c.label, "dbic": d_decay - scr.penalty(damp_c),
                            "dchi2": d_decay, "effect_sigma": float("nan"), "where": (),
                            "from": "decay"})
            log(f"  damping from the decay: {ratio:.4f} (decay chi-square {d_decay:.1f}, "
                f"penalty {scr.penalty(damp_c):.1f})")
    def select(active, current, r_cur, exclude=frozenset(), rank=None, top_k=SCREEN_TOP,
               cap=None):
        """Forward selection from ``active`` (fitted as ``current``, its whitened residual
        ``r_cur``): each round screens the candidates not yet in (nor in ``exclude``: labels,
        or ids excluded whatever their choice), fits the best ``top_k`` and accepts the best
        by its BIC gain, up to ``max_mechanisms`` (``cap`` where given); with ``rank(fit,
        mechanisms)`` (the gain beyond the budget less the penalty), by that instead, where it
        is positive.
        Returns (active, current, r_cur)."""
        while len(active) < (cap or max_mechanisms):
            ids = {c.id for c, _ in active}
            if active:
                sc = scr.screen_all(cands, r_cur, skip_ids=ids)
                if "girder_damage" not in ids | set(exclude):
                    sc += scr.damage(r_cur)
            else:
                sc = screens
            sc = [s for s in sc if s.cand.id not in ids and s.dbic > 0
                  and s.cand.label not in exclude and s.cand.id not in exclude
                  and (not np.isfinite(s.effect_sigma) or s.effect_sigma >= 0.5 * A_MIN)]
            best_per_id = {}
            for s in sorted(sc, key=lambda s: -s.dbic):
                best_per_id.setdefault(s.cand.id, s)
            top = sorted(best_per_id.values(), key=lambda s: -s.dbic)[:top_k]
            if not top:
                break
            def trial_fit(s):
                trial = active + [(s.cand, s.x)]
                if s.cand.id == "added_mass" and psf_from_f1 is not None:
                    # frequencies as data: start where the records' first frequency says (a
                    # waveform fit from a small step cannot wrap a phase many cycles over)
                    p0 = s.cand.params[0]
                    trial = active + [(s.cand, np.array([float(np.clip(psf_from_f1, p0.lo, p0.hi))]))]
                kin = s.cand.id in ("speed_error", "lateral_offset")
                keep_kin = {r.id: (r.dspeed, r.dlane, r.arrival) for r in cal}
                if kin and s.note == "grid":
                    # start where the exact screen found it, each run's deviation as it is, the
                    # arrivals re-fitted there (Screener.exact)
                    st_g = MM.realise(ctx, active + [(s.cand, s.x)])
                    for r in cal:
                        r.arrival = prob._arrival_chi2(st_g, r, coarse=True)[1]
                    trial = active + [(s.cand, np.asarray(s.x, float))]
                elif kin:
                    # start from what the runs' free estimates say in common
                    what = "speed" if s.cand.id == "speed_error" else "lane"
                    common, rest = prob.common_kinematic(cal, what)
                    x0 = math.exp(common) if what == "speed" else common / MM.IN
                    p0 = s.cand.params[0]
                    trial = active + [(s.cand, np.array([float(np.clip(x0, p0.lo, p0.hi))]))]
                    for r in cal:
                        if r.id in rest:
                            if what == "speed":
                                r.dspeed = rest[r.id]
                            else:
                                r.dlane = rest[r.id]
                J_init = None
                if s.J is not None and all(getattr(c, "_J", None) is not None for c, _ in active):
                    J_init = np.column_stack([-c._J for c, _ in active] + [-s.J])
                # a speed or path error is judged with each run's speed and path free within its
                # note's precision (what the note allows is a nuisance)
                fr = fitter.fit(trial, J_init=J_init, max_nfev=8, with_sd=False, kinematic=kin)
                for r in cal:
                    r.dspeed, r.dlane, r.arrival = keep_kin[r.id]
                eff, where = effect_of(prob, cal, fr, s.cand)
                score = (rank(fr, [c for c, _ in active] + [s.cand]) if rank is not None
                         else None)
                return (dataclasses.replace(fr, active=None), eff, where, fw.n_sims, fw.sim_s,
                        score)

            # the round's trial fits are independent of each other (on the cores, ._parallel)
            from ._parallel import run_all
            n0, s0 = fw.n_sims, fw.sim_s
            done = run_all([lambda s=s: trial_fit(s) for s in top])
            serial = fw.n_sims != n0
            trials = []
            for s, (fr, eff, where, n_end, s_end, score) in zip(top, done):
                if not serial:
                    fw.n_sims += n_end - n0
                    fw.sim_s += s_end - s0
                trial_cands = [c for c, _ in active] + [s.cand]
                fr.active = [(c, x) for c, x in zip(trial_cands, fr.x)]
                fr.effect_sigma, fr.effect_where = eff, where
                dchi2 = current.chi2 - fr.chi2
                dbic = dchi2 - scr.penalty(s.cand)
                trials.append((dbic if score is None else score, dchi2, fr, s))
                tried[s.cand.label] = {"dchi2": dchi2, "dbic": dbic, "effect_sigma": eff,
                                       "x": [float(v) for v in np.atleast_1d(fr.x[-1])]}
                log(f"  trial {s.cand.label}: dchi2 {dchi2:.1f} dBIC {dbic:.1f} effect {eff:.2f} sigma "
                    f"x {np.round(fr.x[-1], 4)} ({fr.nfev} evals, {fr.wall_s:.1f} s)"
                    + ("" if score is None else f"; beyond the budget, less the penalty {score:.1f}"))
            trials.sort(key=lambda t: -t[0])

            def within_notes(fr, s):
                """A speed or path that differs from the notes by less than they are written to
                is a nuisance, not a contradiction of the notes (within the tightest note: a
                larger change contradicts at least that one); a common speed factor also
                within what the span's idealisation leaves (its time scale: the support's line
                of action anywhere on the bearing, SPAN_IDEALISATION_M of the span)."""
                if s.cand.id not in ("speed_error", "lateral_offset"):
                    return False
                xv = float(np.atleast_1d(fr.x[-1])[0])
                if s.cand.id == "speed_error":
                    prec = min((r.speed_prec for r in cal if not r.speed_blank), default=0.0)
                    span_ideal = SPAN_IDEALISATION_M * bud.idealisation_scale / b.span_m
                    return abs(math.log(xv)) <= math.hypot(prec, span_ideal)
                prec = min((r.lane_prec for r in cal if not r.lane_blank), default=0.0)
                return abs(xv * MM.IN) <= prec

            # the best trial that is not a nuisance (a trial within the notes is passed over:
            # the next may be physics)
            nuisance = [within_notes(t[2], t[3]) for t in trials]
            ok = [t for t, nu in zip(trials, nuisance) if not nu]
            for t, nu in zip(trials, nuisance):
                if nu:
                    history.append({"rejected": t[3].cand.label, "dbic": t[0],
                                    "effect_sigma": t[2].effect_sigma, "why": "within the notes"})
            if not ok or ok[0][0] <= 0 or ok[0][2].effect_sigma < A_MIN:
                if ok:
                    history.append({"rejected": ok[0][3].cand.label, "dbic": ok[0][0],
                                    "effect_sigma": ok[0][2].effect_sigma})
                break
            dbic, dchi2, fr, s = ok[0]
            s.cand._J = s.J
            active = [(c, x) for (c, _), x in zip(fr.active, fr.x)]
            history.append({"accepted": s.cand.label, "dbic": dbic, "dchi2": dchi2,
                            "effect_sigma": fr.effect_sigma, "where": fr.effect_where})
            current = fr
            fr.apply(cal)
            r_cur = settle(active, current)
        return active, current, r_cur

    active, current, r_cur = select(active, current, r_cur)
    timing["selection_s"] = time.perf_counter() - t0

    # ---------------------------------------------------------------- the error model's helpers
    def preds_with(state, store):
        """Predictions of ``state`` over every run with each run's nuisances (arrival, blank
        speed and path, speed and path) from ``store``."""
        out = {}
        for r in runs:
            keep = (r.arrival, r.dspeed, r.dlane, r.speed, r.lane)
            r.arrival, r.dspeed, r.dlane, r.speed, r.lane = store[r.id]
            out[r.id] = prob.predict(state, r)[0]
            r.arrival, r.dspeed, r.dlane, r.speed, r.lane = keep
        return out

    f_base = fw.first_frequency(b, base.bkey)
    # the stiffness nuisances of the dynamic data: (SD, first-frequency loading, realisation,
    # profiled): the transverse stiffness by its secant, the girders' torsion by its models
    # (budget.EnergyProfile: it spaces the first torsional mode from the first bending one,
    # and a sensor's energy near their crossing is far from linear in it)
    stiff_nuis = [(*BG.transverse_nuisance(b, bud.frequency), BG.transverse_scaled_state, False),
                  (*BG.torsion_nuisance(b, bud.frequency), BG.torsion_scaled_state, True)]
    z_base = BG.first_mode_damping(b)
    # the first mode identified from the records and from the engineer's model (each pass of
    # the show phase sets it from its own identification)
    modal_ref = {"record": None, "before": None}

    def preds_at(state, store):
        def at(u):
            return preds_with(BG.mass_scaled_state(state, u), store)
        return at

    def secants(state, store):
        """The shared dynamic nuisances about a model: the frequency's and the transverse
        stiffness's energy secants, the girders' torsional stiffness's profile
        (budget.transverse_nuisance, budget.torsion_nuisance, budget.EnergyProfile)."""
        out = [(BG.energy_frequency_secant(prob, runs, preds_at(state, store), bud, f1),
                bud.frequency)]
        for sd, f1_load, scaled_state, by_models in stiff_nuis:
            if sd > 0 and by_models:
                pz = [preds_with(scaled_state(state, z * sd), store) if z else
                      preds_with(state, store) for z in BG.PROFILE_Z]
                out.append(BG.energy_profile(prob, runs, pz, bud, f1_load))
            elif sd > 0:
                hi, lo = (preds_with(scaled_state(state, v), store) for v in (sd, -sd))
                out.append((BG.energy_secant(prob, runs, hi, lo, bud), f1_load))
        return out

    def profiled(state, store):
        """A model's predictions with the frequency nuisance profiled on the first-frequency
        datum (budget.profiled_frequency), the datum there and the nuisance's prior cost."""
        fd = BG.frequency_datum(fw.first_frequency(state.bridge, state.bkey), f_base,
                                modal_ref["record"], modal_ref["before"])
        u, fd_p, cost = BG.profiled_frequency(fd, bud.frequency)
        st_u = BG.mass_scaled_state(state, u) if u else state
        return preds_with(st_u, store), fd_p, cost

    def f1_read(state):
        """A model's first frequency read through the identification (as the report's
        modal entries), for the frequency test (budget.frequency_inside)."""
        mb = modal_ref["before"]
        if not mb or mb.get("f_hz") is None:
            return None
        return dict(mb, f_hz=mb["f_hz"] * fw.first_frequency(state.bridge, state.bkey) / f_base)

    def bump_by_error_model(active, final):
        """A joint bump's height read from the error model's quadratic form (the dynamic
        band's energies), not from the time-domain fit: the bump's effect is linear in its
        height, and where the record's modes sit a few per cent from the model's (a grillage's
        higher modes do) a least-squares amplitude shrinks by the waveforms' correlation
        (Brynjarsdottir and O'Hagan 2014: a fit without the discrepancy is biased). The
        height minimising budget._quad_form over the calibration runs, with every other
        mechanism and nuisance as fitted and the covariance held about the least squares'
        model, then about each estimate to its fixed point (a form whose covariance moved with
        the trial height would favour any larger one); its SD from the form's curvature (a
        change of 1), the fit's prior part (the joint's shape) and half the difference from
        the least squares (what the two readings of the idealisation leave open)."""
        n_ = next(i for i, (c, _) in enumerate(active) if c.id == "joint_bump")
        cand, x1 = active[n_]
        h1 = float(x1[0])
        if abs(h1) < 1e-6:
            return active
        store = {r.id: (r.arrival, r.dspeed, r.dlane, r.speed, r.lane) for r in runs}
        st1 = MM.realise(ctx, active)
        p1, fd, _ = profiled(st1, store)
        p0 = profiled(MM.realise(ctx, [a if i != n_ else (cand, np.zeros(1))
                                       for i, a in enumerate(active)]), store)[0]
        e_g = secants(st1, store)

        def at(sc):
            return {r.id: p0[r.id] + sc * (p1[r.id] - p0[r.id]) for r in cal}

        def q(sc, centre):
            """The form of the residual at height ``sc h1`` under the covariance built about
            ``centre`` (held, not moved with ``sc``: a covariance that grows with the signal,
            rebuilt about each trial, would lower the form for any larger amplitude)."""
            pp = at(sc)
            res = {r.id: r.Y - r.zero[None, :] - pp[r.id] for r in cal}
            return BG._quad_form(prob, cal, centre, res, bud, f1, e_g=e_g, freq=fd)

        sc, curv = BG.reweighted_scale(lambda v, c: q(v, at(c)))
        if sc is None:
            return active
        h = sc * h1
        p_h = cand.params[0]
        if not p_h.lo <= h <= p_h.hi:          # beyond the mechanism's range: not identified
            return active
        sd_q = abs(h1) * math.sqrt(2.0 / curv) if curv > 0 else float("inf")
        # the estimator's own model form: the phase-coherent least squares and the energies
        # answer different idealisation errors (a phase drift shrinks the first, unmodelled
        # high-frequency energy inflates the second); half their difference is an SD of its own
        sd_est = 0.5 * abs(h - h1)
        k0 = sum(len(c.params) for c, _ in active[:n_])      # the height's place in the fit
        pri = (final.sd_parts or {}).get("priors")
        sd_pri = float(pri[k0]) if pri is not None and len(pri) > k0 else 0.0
        sd_h = math.sqrt(sd_q ** 2 + (sd_pri * sc) ** 2 + sd_est ** 2)
        x_new = np.array([h])
        final.x[n_] = x_new
        if final.sd:
            final.sd[n_] = np.array([sd_h])
            final.sd_parts = None
        log(f"  joint bump's height by the error model: {h:.4f} in (least squares "
            f"{h1:.4f} in; SD {sd_h:.4f} in)")
        return [a if i != n_ else (cand, x_new) for i, a in enumerate(active)]

    # ---------------------------------------------------------------- model: final fit
    t0 = time.perf_counter()
    if any(c.id == "girder_damage" for c, _ in active):
        current = scr.refine_damage(fitter, current, log=log)
        current.apply(cal)
        active = [(c, x) for (c, _), x in zip(current.active, current.x)]
    first = None              # the first pass, where the named model is refitted
    base_once = {}
    refilled = False          # whether the slots of mechanisms the budget absorbed were refilled
    refit_next = True         # whether a pass may still be followed by the named model's refit
    extended = None           # the state before the partial explanation was extended
    pruned = False            # whether its mechanisms the budget does not support were left out
    take_extended = True      # whether the extended partial explanation stands
    while True:
        for pass_ in range(4):       # at most: first, named refit, refill, named refit
            if active:
                # mechanisms that leave the modes alone are fitted at the record's first frequency
                # (the frequency nuisance at its profiled value, as the budget judges them)
                u_fit = 0.0
                if leaves_modes_alone(active):
                    st0 = MM.realise(ctx, active)
                    m_rec = modal_ref["record"] or (modal0.get("record") or [None])[0]
                    m_bef = modal_ref["before"] or (modal0.get("before") or [None])[0]
                    fd = BG.frequency_datum(fw.first_frequency(st0.bridge, st0.bkey), f_base,
                                            m_rec, m_bef)
                    u_fit = BG.profiled_frequency(fd, bud.frequency)[0]
                final = fitter.fit(active, max_nfev=8, with_sd=True, kinematic=True,
                                   frequency_sd=bud.frequency, budget=bud, mass_scale=u_fit)
                final.apply(cal)
                active = [(c, x) for (c, _), x in zip(final.active, final.x)]
                if any(c.id == "joint_bump" for c, _ in active):
                    active = bump_by_error_model(active, final)
            else:
                final = current
            st_final = MM.realise(ctx, active)
            timing["final_fit_s"] = time.perf_counter() - t0

            # ---------------------------------------------------------------- show
            t0 = time.perf_counter()
            # nuisances under each model: the calibration runs' from the fits; the held-out runs'
            # (arrival, blank speed and path, speed and path within the notes' precision) estimated
            # from their records under each model, as for any run
            nuis_a = {r.id: (r.arrival, r.dspeed, r.dlane, r.speed, r.lane) for r in cal}
            nuis_b = {r.id: base_fit.nuis[r.id] + (r.speed, r.lane) for r in cal}
            for r in hold:
                keep = (r.arrival, r.dspeed, r.dlane, r.speed, r.lane)
                nuis_b[r.id] = nuis0[r.id] + (r.speed, r.lane)        # located under the base model
                if active:
                    if r.speed_blank:
                        prob.search_blank(st_final, r, "speed", local=True)
                    if r.lane_blank:
                        prob.search_blank(st_final, r, "lane", local=True)
                    r.arrival, _ = prob.fit_arrival(st_final, r)
                    prob.refine_kinematics(st_final, r)
                nuis_a[r.id] = (r.arrival, r.dspeed, r.dlane, r.speed, r.lane)
                r.arrival, r.dspeed, r.dlane, r.speed, r.lane = keep

            # the engineer's model's predictions and energy secants do not change between the
            # passes (its nuisances are the same): made once
            if "pb" not in base_once:
                base_once["pb"] = preds_with(base, nuis_b)
            pb = base_once["pb"]
            if any(c.id == "damping" for c, _ in active):
                # the damping ratio read from the decay, not from the time-domain fit, where it trades
                # against the phase drift a frequency a few per cent off makes over the free vibration
                # (budget.damping_datum: the identification's own bias cancels in the ratio)
                md = MI.record_modes(prob, runs, pb, pb, f1)
                zr, zb = ((md.get(k) or [None])[0] for k in ("record", "before"))
                if zr and zb and (zr.get("zeta") or 0) > 0 and (zb.get("zeta") or 0) > 0 and z_base > 0:
                    n_ = next(i for i, (c, _) in enumerate(active) if c.id == "damping")
                    ratio = b.damping.ratio * zr["zeta"] / zb["zeta"]
                    sd_ln = math.hypot((zr.get("zeta_sd") or 0.0) / zr["zeta"],
                                       (zb.get("zeta_sd") or 0.0) / zb["zeta"])
                    x_new = np.array([math.log(max(ratio, 1e-4))])
                    active[n_] = (active[n_][0], x_new)
                    final.x[n_] = x_new
                    if final.sd:
                        final.sd[n_] = np.array([sd_ln])
                        final.sd_parts = None
                    st_final = MM.realise(ctx, active)
                    log(f"  damping ratio from the decay: {ratio:.4f} (ln SD {sd_ln:.3f})")
            pa = preds_with(st_final, nuis_a)
            fit = {
                "calibration": {"runs": [r.id for r in cal], "before": metrics(prob, cal, pb),
                                "after": metrics(prob, cal, pa)},
                "heldout": {"runs": [r.id for r in hold], "before": metrics(prob, hold, pb) if hold else {},
                            "after": metrics(prob, hold, pa) if hold else {}},
            }
            ok_before, worst_before = consistency(prob, runs, pb)
            extra = None
            if any(c.id in PRIOR_BASED for c, _ in active):
                # a mechanism resting on priors (quarter-vehicle masses and tires, the joint's
                # shape) reproduces its own effect to about EPS_PRIOR: that share is allowed
                st_wo = MM.realise(ctx, [(c, x) for c, x in active if c.id not in PRIOR_BASED])
                pwo = preds_with(st_wo, nuis_a)
                extra = {rid: (EPS_PRIOR * (pa[rid] - pwo[rid])) ** 2 for rid in pa}
            ok_after, worst_after = consistency(prob, runs, pa, extra_var=extra)
            cells1 = residual_cells(runs, residuals(pa, runs), sensors, noise, f_qs)
            modal = MI.record_modes(prob, runs, pb, pa, f1)
            # each named mechanism's evidence beyond the budget: the chi-square its effect buys when
            # the residual's covariance holds the budget's discrepancy as well as the noise
            # (the first frequency a datum of its own, sharing the frequency budget with the dynamic
            # data: budget.frequency_datum, budget.energy_frequency_secant)
            mrec = (modal.get("record") or [None])[0]
            mbase = (modal.get("before") or [None])[0]
            # from here on, the frequency and damping data are the final identification's
            modal_ref.update(record=mrec, before=mbase)
            esd_a = secants(st_final, nuis_a)
            if "esd_b" not in base_once:
                base_once["esd_b"] = secants(base, nuis_b)
            esd_b = base_once["esd_b"]
            z_with = BG.damping_datum(BG.first_mode_damping(st_final.bridge), z_base, mrec, mbase)

            pa_p, f_with, cost_with = profiled(st_final, nuis_a)
            f_in_with = BG.frequency_inside(mrec, f1_read(st_final), bud)[0]
            material = {}
            for c, _ in active:
                st_wo = MM.realise(ctx, [(cc, xx) for cc, xx in active if cc is not c])
                p_wo, f_wo, cost_wo = profiled(st_wo, nuis_a)
                z_wo = BG.damping_datum(BG.first_mode_damping(st_wo.bridge), z_base, mrec, mbase)
                ev = BG.evidence_beyond_budget(prob, cal, pa_p, p_wo, bud, f1, (f_with, f_wo), esd_a,
                                               (z_with, z_wo), (cost_with, cost_wo),
                                               form_budget=bud_ev)
                sd_t = stiff_nuis[0][0]
                if c.id == "diaphragm_stiffness" and sd_t > 0:
                    # the mechanism's parameter is the transverse stiffness, an idealisation of its
                    # own (budget.transverse_nuisance): its evidence is what it buys beyond the
                    # model without it with that stiffness free at its prior cost, profiled on the
                    # models at PROFILE_Z of its SD (budget.profile_minimum)
                    evs = []
                    for z in BG.PROFILE_Z:
                        if z == 0.0:
                            evs.append(ev)
                            continue
                        st_z = BG.transverse_scaled_state(st_wo, z * sd_t)
                        p_z, f_z, cost_z = profiled(st_z, nuis_a)
                        z_z = BG.damping_datum(BG.first_mode_damping(st_z.bridge), z_base, mrec,
                                               mbase)
                        evs.append(BG.evidence_beyond_budget(
                            prob, cal, pa_p, p_z, bud, f1, (f_with, f_z), esd_a, (z_with, z_z),
                            (cost_with, cost_z), form_budget=bud_ev))
                    log(f"  evidence of {c.label} before its own idealisation is profiled: {ev:.1f}")
                    ev = BG.profile_minimum(evs)
                # material also when the model without it is falsified on the first frequency (outside
                # the frequency budget) and the model with it is not: the profiled nuisance prices a
                # gap by its prior alone, the frequency test by where it lies
                f_out_wo = f_in_with and not BG.frequency_inside(mrec, f1_read(st_wo), bud)[0]
                material[c.label] = (ev, scr.penalty(c), ev > scr.penalty(c) or f_out_wo)
                log(f"  evidence beyond the budget of {c.label}: {ev:.1f} (penalty {scr.penalty(c):.1f})"
                    + ("; without it the first frequency is outside its budget" if f_out_wo else ""))
            # the budget test of the engineer's model and of the named model (the material mechanisms
            # only: a fitted mechanism the budget absorbs is not named, so the verdict does not rest
            # on it), each with the frequency nuisance profiled; the frequency itself is judged on
            # its own (budget.frequency_inside)
            pb_p = profiled(base, nuis_b)[0]      # on this pass's identified frequency
            named = [(c, x) for c, x in active if material[c.label][2]]
            f_named = None
            if not named:
                pn_p = pb_p
            elif len(named) == len(active):
                pn_p = pa_p
            else:
                st_n = MM.realise(ctx, named)
                pn_p = profiled(st_n, nuis_a)[0]
                f_named = f1_read(st_n)
            # the named model falsified by the budget test: the largest set of its mechanisms whose
            # model is not (error-domain falsification, Goulet and Smith 2013: of the candidate
            # models, keep those the data do not falsify), whether or not the engineer's model is
            # (largest_unfalsified_subset)
            demoted = []

            def prior_share(mechs):
                """The model of ``mechs`` without its prior-based mechanisms (profiled), whose
                effect the budget test allows EPS_PRIOR of (budget.judge); None without one."""
                if not any(c.id in PRIOR_BASED for c, _ in mechs):
                    return None
                st_w = MM.realise(ctx, [(c, x) for c, x in mechs if c.id not in PRIOR_BASED])
                return profiled(st_w, nuis_a)[0], EPS_PRIOR

            def falsified(p_s, f_s, mechs, e_g=esd_a):
                j = BG.judge(prob, runs, p_s, bud, f1, e_g=e_g, prior=prior_share(mechs))
                f_in = BG.frequency_inside(mrec, f_s, bud)[0] if f_s is not None else True
                return (not f_in or any(v["outside"] for v in j.values()),
                        sum(v["Q"] / max(v["expected"], 1e-300) for v in j.values()))

            if len(named) >= 2 and falsified(
                    pn_p, f_named if f_named is not None else f1_read(st_final), named)[0]:
                def judged(sub):
                    st_s = MM.realise(ctx, [named[i] for i in sub])
                    p_s = profiled(st_s, nuis_a)[0]
                    f_s = f1_read(st_s)
                    return (*falsified(p_s, f_s, [named[i] for i in sub]), (p_s, f_s))

                found = largest_unfalsified_subset(len(named), judged)
                if found is not None:
                    sub, (pn_p, f_named) = found
                    demoted = [c.label for i, (c, _) in enumerate(named) if i not in sub]
                    named = [named[i] for i in sub]
                    log("  falsified together, not named: " + ", ".join(demoted))
            # the held-out fit of both models with the frequency nuisance profiled too (the models
            # the budget test judges): a mechanism that is right on the decay but leaves the
            # frequency as it was shows its improvement there, not in a free vibration drifting
            # out of phase
            blk_p = "heldout" if hold else "calibration"
            rr_p = hold if hold else cal
            fit[blk_p]["before_profiled"] = metrics(prob, rr_p, pb_p)
            fit[blk_p]["after_profiled"] = metrics(prob, rr_p, pn_p)
            verdict, budget_rep, _outside0 = materiality(prob, runs, pb_p, pn_p, bud, f1, modal, fit,
                                                      bool(named), (esd_b, esd_a if named else esd_b),
                                                      f_named, prior_share(named))
            mp = magnitude_phase_rows(runs, sensors, pb, pa)
            timing["show_s"] = time.perf_counter() - t0
            absorbed = [c for c, _ in active if not material[c.label][2]]
            refill = (not refilled and verdict == "unexplained" and bool(absorbed)
                      and len(named) < max_mechanisms
                      and any(v.get("after", {}).get("outside") for k, v in budget_rep.items()
                              if k != "first_frequency"))
            if pass_ == 3 or not refill and (not refit_next or not named
                                              or len(named) == len(active)):
                break
            if first is None:
                first = {"active": active, "final": final, "material": material,
                         "named": {c.label for c, _ in named}, "verdict": verdict,
                         "shown": (st_final, pa, fit, ok_after, worst_after, cells1, modal, named,
                                   demoted, verdict, budget_rep, mp, nuis_a)}
            t0 = time.perf_counter()
            if refill:
                # the residual is unexplained and some fitted mechanisms are absorbed by the budget:
                # their slots went to what the noise alone could not tell from model form. The
                # selection is run again from the named mechanisms with the absorbed ones left out
                # (at their location: an absorbed gauge's gain leaves the other gauges' open), its
                # trials ranked by their evidence beyond the budget on the sensors the named model
                # leaves outside it (what is to be explained), so that a mechanism the first
                # selection ranked below them is tried
                refilled = True
                exclude = {c.label for c in absorbed} | {c.id for c in absorbed
                                                         if c.id == "girder_damage"}
                log("  unexplained, the budget absorbing " + ", ".join(c.label for c in absorbed)
                    + ": the selection again from the named model without them")
                if named:
                    current = fitter.fit(list(named), max_nfev=8, with_sd=False)
                else:
                    current = dataclasses.replace(base_fit, active=[], x=[], sd=None)
                current.apply(cal)
                r_cur = settle(list(named), current)
                # the sensors the named model leaves outside the budget: what the slots are for
                outside_idx = [j for j, s_ in enumerate(sensors)
                               if budget_rep.get(s_.id, {}).get("after", {}).get("outside")]

                def beyond_budget(fr, mechs):
                    """A trial's evidence beyond the budget less its penalty (its own nuisances;
                    the dynamic data's secants of the model just shown): the noise alone ranked
                    the absorbed mechanisms first."""
                    keep = {r.id: (r.arrival, r.dspeed, r.dlane) for r in cal}
                    fr.apply(cal)
                    act = list(zip(mechs, fr.x))
                    st_w, st_o = MM.realise(ctx, act), MM.realise(ctx, act[:-1])
                    p_w = {r.id: prob.predict(st_w, r)[0] for r in cal}
                    p_o = {r.id: prob.predict(st_o, r)[0] for r in cal}
                    for r in cal:
                        r.arrival, r.dspeed, r.dlane = keep[r.id]
                    return (BG.evidence_beyond_budget(prob, cal, p_w, p_o, bud, f1, e_g=esd_a,
                                                      only=outside_idx, form_budget=bud_ev)
                            - scr.penalty(mechs[-1]))

                new_active, current, r_cur = select(list(named), current, r_cur, exclude,
                                                    rank=beyond_budget, top_k=REFILL_TOP)
                if len(new_active) > len(named):
                    if any(c.id == "girder_damage" for c, _ in new_active[len(named):]):
                        current = scr.refine_damage(fitter, current, log=log)
                        current.apply(cal)
                        new_active = [(c, x) for (c, _), x in zip(current.active, current.x)]
                    active = new_active
                    refit_next = True
                    continue
                if not named or len(named) == len(active):
                    final.apply(cal)          # nothing new: this pass stands
                    break
            # the named model is a subset of the fitted one (mechanisms the budget absorbs or
            # falsified together): refit it alone and show and judge it again, so that the
            # named values are not those fitted beside the mechanisms not named
            log("  refit the named model: " + ", ".join(c.label for c, _ in named))
            active = list(named)
            refit_next = False
        if first is not None and verdict == "unexplained" == first["verdict"]:
            # unexplained before and after the refit: the first pass is reported, its fitted
            # mechanisms the partial explanation (what helps most, not the named subset alone)
            log("  unexplained with the refitted named model too: the first pass reported")
            active, final, material = first["active"], first["final"], first["material"]
            (st_final, pa, fit, ok_after, worst_after, cells1, modal, named, demoted, verdict,
             budget_rep, mp, nuis_a) = first["shown"]
            final.apply(cal)
            first = None
        # unexplained with as many mechanisms as the selection allows: the selection goes
        # on by the same evidence (noise-only dBIC, effect >= A_MIN) to at most
        # MAX_PARTIAL_MECHANISMS, and the pass is shown again; its fitted mechanisms are the
        # partial explanation where the verdict stays unexplained (a verdict it would
        # change is not taken: more simultaneous omissions than MAX_MECHANISMS are not
        # named from a load test)
        if (extended is None and verdict == "unexplained" and max_mechanisms == MAX_MECHANISMS
                and len(active) >= max_mechanisms):
            extended = (active, final, material, (st_final, pa, fit, ok_after, worst_after,
                                                  cells1, modal, named, demoted, verdict,
                                                  budget_rep, mp, nuis_a), len(history))
            final.apply(cal)
            ext, current, r_cur = select(list(active), final, settle(list(active), final),
                                         cap=MAX_PARTIAL_MECHANISMS)
            if len(ext) > len(active):
                log("  unexplained with " + str(len(active)) + " mechanisms: the selection on "
                    "to " + str(len(ext)) + " for the partial explanation")
                active, first, refilled, refit_next = ext, None, True, False
                continue
            extended = None
        elif extended is not None and not pruned and verdict == "unexplained":
            # of the mechanisms beyond MAX_MECHANISMS, those the evidence beyond the budget
            # supports (material) are kept, and the model of those shown again
            pruned = True
            n0 = len(extended[0])
            keep = active[:n0] + [(c, x) for c, x in active[n0:] if material[c.label][2]]
            if len(keep) == n0:
                log("  no mechanism beyond " + str(n0) + " is material: the partial "
                    "explanation as it was")
                take_extended = False
            elif len(keep) < len(active):
                log("  the partial explanation's material mechanisms beyond " + str(n0) + ": "
                    + ", ".join(c.label for c, _ in keep[n0:]))
                active, first, refilled, refit_next = keep, None, True, False
                continue
        break
    if extended is not None and (verdict != "unexplained" or not take_extended):
        log("  the extended model not taken (verdict " + verdict + ")")
        active, final, material = extended[:3]
        (st_final, pa, fit, ok_after, worst_after, cells1, modal, named, demoted, verdict,
         budget_rep, mp, nuis_a) = extended[3]
        del history[extended[4]:]
        final.apply(cal)

    # ---------------------------------------------------------------- mechanisms for the report
    def report_entries(active, final):
        """The report's entry of each fitted mechanism (parameters, uncertainties, evidence)."""
        out = []
        for n_, (c, x) in enumerate(active):
            sd = final.sd[n_] if final.sd else None
            extra = None
            if c.id == "girder_damage":
                # location and loss spread over the segments the refinement tried (the loss of a
                # segment trades against its length where the gauges cannot tell them apart)
                avg = scr.damage_spread(final.red_chi2)
                if avg is not None:
                    extra = {"unc": {"x_start_ft": avg["x0"][1] / MM.FT,
                                     "x_end_ft": avg["x1"][1] / MM.FT},
                             "loss_spread": avg["loss"][1]}
            params, unc = MM.report_parameters(c, x, sd, extra)
            if c.id == "vehicle_interaction":
                # reported as the fitted vehicle's body bounce mode (the coupled quarter vehicle)
                veh = MM.sprung_version(next(iter(vehicles.values())), float(x[0]),
                                        zeta_body=float(math.exp(x[1])))
                f_mode = MM.body_frequency(veh)
                if np.isfinite(f_mode):
                    ratio = f_mode / params["body_frequency_hz"]
                    params["body_frequency_hz"] = f_mode
                    if "body_frequency_hz" in unc:
                        unc["body_frequency_hz"] *= ratio
            if extra and "loss_spread" in extra:
                unc["stiffness_loss"] = math.hypot(unc.get("stiffness_loss", 0.0), extra["loss_spread"])
            h = next((h for h in history if h.get("accepted") == c.label), {})
            units = ctx.sensors[c.choice["j"]].units if "j" in c.choice else ""
            fmt = dict(params)
            fmt["units"] = units
            fmt["direction"] = ("less" if params.get("transverse_stiffness_factor", 1) > 1 else "more")
            if c.id == "joint_bump":
                fmt["joint_where"] = (
                    "at both joints (the deck above both approaches; every run steps up as it "
                    "enters)" if params["joint"] == "both" else
                    f"at the joint at x = {params['joint_x_ft']:.0f} ft")
            try:
                expl = c.mech.explanation.format(**fmt)
            except (KeyError, ValueError, IndexError):
                expl = c.mech.explanation
            where = h.get("where", ())
            lowers = ("its free decay's chi-square is" if h.get("from") == "decay"
                      else "adding it lowers chi-square by")
            evidence = (f"{lowers} {h.get('dchi2', float('nan')):.0f} "
                        f"(evidence dBIC = {h.get('dbic', float('nan')):.0f} after paying "
                        f"{scr.penalty(c):.0f} for {len(c.params)} parameter(s) and "
                        f"{c.n_alternatives} alternative(s)); its largest effect is "
                        f"{h.get('effect_sigma', float('nan')):.1f} noise SD"
                        + (f" on {where[0]} in run {where[1]}" if where else "")
                        + f". Signature: {c.mech.signature}.")
            parts = {}
            if final.sd_parts:
                i0 = sum(len(cc.params) for cc, _ in active[:n_])
                for part, arr in final.sd_parts.items():
                    _, u = MM.report_parameters(c, x, arr[i0:i0 + len(c.params)])
                    for name, v in u.items():
                        parts.setdefault(name, {})[part] = v
            out.append({"id": c.id, "parameters": params, "uncertainty": unc,
                             "uncertainty_parts": parts, "evidence": evidence, "explanation": expl,
                             "label": c.label})
        return out

    mech_out = report_entries(active, final)
    partial = []
    within_budget = []
    for m in mech_out:
        ev, pen, ok = material.get(m["label"], (float("nan"), float("nan"), True))
        m["evidence_beyond_budget"] = {"dchi2": ev, "penalty": pen, "material": bool(ok)}
    # the first pass's mechanisms left out of the refitted named model, as fitted there
    left_out = []
    if first is not None:
        for m in report_entries(first["active"], first["final"]):
            if m["label"] in first["named"]:
                continue
            ev, pen, ok = first["material"].get(m["label"], (float("nan"), float("nan"), False))
            m["evidence_beyond_budget"] = {"dchi2": ev, "penalty": pen, "material": bool(ok)}
            left_out.append(m)
        if left_out:
            ctx.notes.append("fitted beside the named mechanisms, then left out and the named "
                             "model refitted without them: "
                             + ", ".join(m["id"] for m in left_out))
    if verdict == "unexplained" and mech_out:
        partial = mech_out
        mech_out = []
    elif verdict == "no_missing_physics" and mech_out:
        within_budget = mech_out
        mech_out = []
        absorbed = [m["id"] for m in within_budget if not m["evidence_beyond_budget"]["material"]]
        contradicted = [m["id"] for m in within_budget if m["evidence_beyond_budget"]["material"]]
        if absorbed:
            ctx.notes.append("fitted but within the model-form budget, not named: "
                             + ", ".join(absorbed))
        if contradicted:
            ctx.notes.append("fitted and material, but not bringing every sensor inside the "
                             "budget (or not improving the held-out fit) where the engineer's "
                             "model is inside on every sensor, not named: "
                             + ", ".join(contradicted))
    else:
        # a mechanism whose effect the budget's discrepancy absorbs (it mostly scales the
        # prediction within what the model's idealisation allows) is not named
        within_budget = [m for m in mech_out if not m["evidence_beyond_budget"]["material"]]
        dem = [m for m in mech_out if m["label"] in demoted]
        mech_out = [m for m in mech_out if m["evidence_beyond_budget"]["material"]
                    and m["label"] not in demoted]
        if within_budget:
            ctx.notes.append("fitted but within the model-form budget, not named: "
                             + ", ".join(m["id"] for m in within_budget))
        if dem:
            ctx.notes.append("material alone, but the model with it is outside the budget where "
                             "the model with the named mechanisms only is inside, not named: "
                             + ", ".join(m["id"] for m in dem))
            within_budget = within_budget + dem
    within_budget = within_budget + left_out

    timing["total_s"] = time.perf_counter() - t_start
    result = DiagnosisResult(
        bridge=b, recordings=rec, sensors=sensors, runs=runs, noise=noise, verdict=verdict,
        mechanisms=mech_out, partial=partial, cells_before=cells0, cells_after=cells1,
        fit=fit, screens=screens, tried=tried, history=history, nuisances={
            "arrival_before": {k: v[0] for k, v in nuis_b.items()},
            "arrival_after": {k: v[0] for k, v in nuis_a.items()}, "arrival_sd": arr_sd,
            "speed_after": {k: v[3] * math.exp(v[1]) for k, v in nuis_a.items()},
            "lane_after": {k: v[4] + v[2] for k, v in nuis_a.items()}},
        consistency={"before": {"ok": ok_before, "worst": worst_before[:10]},
                     "after": {"ok": ok_after, "worst": worst_after[:10]}},
        modal=modal, notes=ctx.notes, timing=timing, preds_before=pb, preds_after=pa,
        f_qs=f_qs, n_sims=fw.n_sims, sim_s=fw.sim_s, quality=dq, budget=budget_rep,
        magnitude_phase=mp, within_budget=within_budget)
    if report:
        result.write_json(report)
    if figures:
        result.figures(figures)
    return result


def largest_unfalsified_subset(n, judged):
    """Of ``n`` named mechanisms whose model together is falsified by the budget test, the
    largest strict subset (at least one) whose model is not: error-domain falsification
    (Goulet and Smith 2013) keeps, of the candidate models, those the data do not falsify.

    ``judged(sub)`` takes a tuple of indices and returns ``(falsified, q, extra)``, ``q`` the
    sum over sensors of ``Q / E[Q]`` (of the unfalsified subsets of one size, the one with the
    smallest ``q`` is kept) and
    ``extra`` whatever the caller wants back for the subset kept. Returns ``(sub, extra)``, or
    None where every strict subset is falsified too."""
    for k in range(n - 1, 0, -1):
        options = []
        for sub in itertools.combinations(range(n), k):
            out_s, q_s, extra = judged(sub)
            if not out_s:
                options.append((q_s, sub, extra))
        if options:
            _, sub, extra = min(options, key=lambda o: o[0])
            return sub, extra
    return None


def effect_of(prob, runs, fr, cand):
    """Largest change (noise SDs) the fitted candidate makes to one sensor in one run."""
    others = [(c, x) for c, x in fr.active if c is not cand]
    st_w = MM.realise(prob.ctx, fr.active)
    st_o = MM.realise(prob.ctx, others)
    worst, where = 0.0, ()
    for r in runs:
        ta, ds, dl = fr.nuis[r.id]
        P1, _, _ = prob.predict(st_w, r, ta, dspeed=ds, dlane=dl)
        P0, _, _ = prob.predict(st_o, r, ta, dspeed=ds, dlane=dl)
        d = np.abs(P1[r.fit0:] - P0[r.fit0:]) / prob.noise.sigma[None, :]
        d = np.where(np.isfinite(r.Y[r.fit0:]), d, 0.0)
        if d.size and d.max() > worst:
            worst = float(d.max())
            j = int(np.unravel_index(np.argmax(d), d.shape)[1])
            where = (prob.ctx.sensors[j].id, r.id)
    return worst, where


def materiality(prob, runs, pb, pa, bud, f1, modal, fit, any_active, e_g=(None, None),
                f_after=None, prior_after=None):
    """The verdict on materiality (budget.py for the test):

    * ``no_missing_physics``: no fitted mechanism is material beyond the budget
      (``any_active`` false: budget.evidence_beyond_budget) and the engineer's model is inside
      the budget on every sensor and its first frequency inside the frequency budget;
    * ``missing_physics``: material mechanisms, which bring every sensor (and the frequency)
      inside the budget, and the held-out fit improves (the calibration fit where no run is
      held out), as the models stand or with each one's frequency nuisance profiled;
    * ``unexplained``: what remains is significant and larger than the budget on some sensor.

    Where material mechanisms do not bring every sensor inside (or the held-out fit does not
    improve) but the engineer's model is inside on every sensor and its frequency, the verdict
    is ``no_missing_physics``: the mechanisms are contradicted on the sensors they put outside.

    ``pb`` and ``pa`` are the predictions the sensors are judged on (the engineer's model and
    the named model, each with its frequency nuisance profiled); ``f_after`` the named model's
    first frequency where it is not the diagnosed model's of ``modal``; ``prior_after`` the
    named model's prior-based share (budget.judge's ``prior``).

    Returns (verdict, the report's ``budget``, ids outside before)."""
    from . import budget as BG
    jb = BG.judge(prob, runs, pb, bud, f1, e_g=e_g[0])
    ja = BG.judge(prob, runs, pa, bud, f1, e_g=e_g[1], prior=prior_after)
    rec = (modal.get("record") or [None])[0]
    fb_in, fb_mis, f_lim = BG.frequency_inside(rec, (modal.get("before") or [None])[0], bud)
    fa_in, fa_mis, _ = BG.frequency_inside(
        rec, f_after if f_after is not None else (modal.get("after") or [None])[0], bud)
    inside_b = fb_in and not any(v["outside"] for v in jb.values())
    inside_a = fa_in and not any(v["outside"] for v in ja.values())
    blk = fit["heldout"] if fit["heldout"].get("before") else fit["calibration"]
    # improves as the models stand, or with each one's frequency nuisance profiled (as the
    # budget test judges them)
    improves = (blk["after"]["rms"] < blk["before"]["rms"]
                or ("after_profiled" in blk
                    and blk["after_profiled"]["rms"] < blk["before_profiled"]["rms"]))
    if any_active:
        # mechanisms that leave a sensor outside the budget the engineer's model is inside
        # on every sensor are contradicted there: the engineer's model stands
        verdict = ("missing_physics" if (inside_a and improves) else
                   "no_missing_physics" if inside_b else "unexplained")
    else:
        verdict = "no_missing_physics" if inside_b else "unexplained"
    rep = bud.report()
    for sid, v in rep.items():
        if sid in jb:
            v["before"] = {k: jb[sid][k] for k in ("excess", "p", "outside", "mirror_p")}
            v["after"] = {k: ja[sid][k] for k in ("excess", "p", "outside", "mirror_p")}
    rep["first_frequency"].update({"limit": f_lim, "before": {"misfit": fb_mis, "outside": not fb_in},
                                   "after": {"misfit": fa_mis, "outside": not fa_in}})
    return verdict, rep, [k for k, v in jb.items() if v["outside"]]


def magnitude_phase_rows(runs, sensors, pb, pa):
    """The report's ``magnitude_phase``: Sprague and Geers M and P of the engineer's model
    (before) and of the diagnosed model (after) against each record, per sensor and run, over
    the fit window (magnitude_phase.py)."""
    from .magnitude_phase import magnitude_phase_table
    recs, bef, aft = {}, {}, {}
    for r in runs:
        Y = r.Y[r.fit0:] - r.zero[None, :]
        for j, s in enumerate(sensors):
            key = (s.id, r.id)
            recs[key] = Y[:, j]
            bef[key] = pb[r.id][r.fit0:, j]
            aft[key] = pa[r.id][r.fit0:, j]
    return magnitude_phase_table(recs, bef, aft, 1.0)


def check_quality(recordings, bridge=None):
    """The data-quality step alone (``grillage check``): the record-alone checks and, with a
    bridge, the checks against the engineer's model at the located nuisances (polarity,
    swapped labels, dead channels). Returns a :class:`~.quality.QualityState` (its
    ``timing``: record checks, nuisances, model checks in s)."""
    from ..files.recordings import load_recordings
    from . import quality as DQ
    from ._blas import single_threaded_blas

    timing = {}
    if bridge is None:
        rec = recordings if not isinstance(recordings, (str, Path)) else \
            load_recordings(recordings)
        return DQ.check_recordings(rec)
    with single_threaded_blas():
        b, doc, rec, _ = _load_inputs(bridge, recordings)
        sensors = sensor_specs(b, rec)
        runs = load_runs(rec, sensors)
        st = DQ.screen_runs(runs, sensors)
        timing["record_s"] = st.wall_s
        t0 = time.perf_counter()
        f_hi = min(r.aa_hz if np.isfinite(r.aa_hz) else 0.45 * r.fs for r in runs)
        f_hi = min(f_hi, min(0.45 * r.fs for r in runs))
        fw = Forward(sensors, f_hi, {r.id: r.aa_hz for r in runs})
        vehicles = {r.id: rec.vehicles[r.vehicle] for r in runs}
        ctx = MM.Context(b, doc, sensors, vehicles, runs)
        prob = Problem(ctx, fw)
        base = MM.realise(ctx, [])
        noise, _ = _nuisances(prob, base, runs, b, vehicles)
        timing["nuisances_s"] = time.perf_counter() - t0
        w0 = st.wall_s
        pred0 = {r.id: prob.predict(base, r)[0] for r in runs}
        t1 = time.perf_counter()
        DQ.screen_model(runs, sensors, pred0, noise.sigma, st)
        timing["model_s"] = st.wall_s - w0
        timing["predictions_s"] = t1 - t0 - timing["nuisances_s"]
    st.timing = timing
    return st
