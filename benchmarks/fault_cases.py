"""Recording faults found before the physics: the data-quality step scored on concealed cases.

    python benchmarks/fault_cases.py                  # everything below
    python benchmarks/fault_cases.py --no-diagnosis   # the data-quality step alone (cheap)
    python benchmarks/fault_cases.py --only fo_spike_small mf_offset_dropout

1. **No false findings**: the data-quality step (record checks and, with the case's
   ``bridge.toml``, the checks against the model) on every fault-free case of the diagnosis
   benchmark found on disk (``results/benchmark_cases``, ``..._unseen``, ``..._independent``,
   the committed independent cases ``data/independent_truth/committed/cases``; mechanism cases
   included), and the false-alarm rate per record (one channel in one run) it implies.
2. **Fault-only cases** (``FAULT_ONLY``): faults laid by ``generators/fault_injector.py`` on
   the fault-free cases of two bridges, one per kind at two sizes, strain and acceleration
   channels. Scored: every laid fault reported with its kind, sensor (or pair) and run (and a
   window overlapping the laid one), no other finding, verdict ``no_missing_physics``, held-out
   RMS within 0.05 of the fault-free case's.
3. **Faults on a concealed mechanism** (``ON_MECHANISM``): the mechanism scored as
   ``benchmarks/diagnosis_cases.py`` scores it, and the faults reported.
4. **Cost** of the data-quality step on the I-287 field folder (10 runs x 31 sensors).

Base cases missing from ``results/benchmark_cases`` are generated first (OpenSees, minutes
each). Fault cases go to ``results/fault_cases/<name>/`` with their diagnosis; the scores to
``results/fault_cases/score.json`` and ``score.md``.
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "results" / "benchmark_cases"
OUT = ROOT / "results" / "fault_cases"
SETS = {"benchmark": CASES, "unseen": CASES.with_name("benchmark_cases_unseen"),
        "independent": CASES.with_name("benchmark_cases_independent"),
        "committed": ROOT / "data" / "independent_truth" / "committed" / "cases"}

# (name, base case, faults kind:sensor_kind:size, seed). The fault-free bases: the 69 ft
# bridge's null case (case_30, 6 runs x 16 sensors) and the 126 ft bridge's (unseen_07, 6 x 17);
# the mechanism cases on the 69 ft bridge (bearing restraint, lateral offset, a weak gauge).
FAULT_ONLY = [
    ("fo_spike_small", "case_30", ["spike:strain:small"], 11),
    ("fo_spike_large", "unseen:unseen_07", ["spike:accel:large"], 12),
    ("fo_dropout_short", "case_30", ["dropout:accel:small"], 13),
    ("fo_dropout_long", "unseen:unseen_07", ["dropout:strain:large"], 14),
    ("fo_flatline_short", "unseen:unseen_07", ["flatline:strain:small"], 15),
    ("fo_flatline_long", "case_30", ["flatline:accel:large"], 16),
    ("fo_clipping_high", "case_30", ["clipping:strain:small"], 17),
    ("fo_clipping_low", "unseen:unseen_07", ["clipping:accel:large"], 18),
    ("fo_dead_noise", "unseen:unseen_07", ["dead:strain:small"], 19),
    ("fo_dead_nothing", "case_30", ["dead:accel:large"], 20),
    ("fo_polarity_strain", "case_30", ["polarity:strain"], 21),
    ("fo_polarity_accel", "unseen:unseen_07", ["polarity:accel"], 22),
    ("fo_swapped_near", "unseen:unseen_07", ["swapped:strain:small"], 23),
    ("fo_swapped_far", "case_30", ["swapped:strain:large"], 24),
]
ON_MECHANISM = [
    ("mf_restraint_spikes", "case_02", ["spike:strain:small", "spike:accel:large"], 31),
    ("mf_offset_dropout", "case_16", ["dropout:strain:large"], 32),
    ("mf_gain_polarity", "case_26", ["polarity:strain"], 33),
    ("mf_restraint_swapped", "case_02", ["swapped:strain:large"], 34),
]


N_DETECTORS = 7


def _fault_free_summary(ff):
    """The fault-free pass's summary from its case rows: records, false findings (with the
    model and record alone) and the false-alarm rate they imply."""
    n_records = sum(r["records"] for r in ff)
    n_false = sum(len(r["findings"]) for r in ff)
    n_det = N_DETECTORS
    return {
        "cases": len(ff), "records": n_records, "false_findings": n_false,
        "sets": sorted({r["set"] for r in ff}),
        "false_findings_record_alone": sum(len(r["findings_record_alone"]) for r in ff),
        "false_alarm_rate_per_record_and_detector_upper_95": (
            (3.0 if n_false == 0 else float("nan")) / max(n_records * n_det, 1)),
        "false_alarm_rate_per_record_all_detectors": (
            n_false / max(n_records, 1) if n_false else f"< {3.0 / max(n_records, 1):.1e} (95 %)"),
        "cases_detail": ff}


def base_folder(base: str) -> Path:
    """``case_30`` (benchmark set) or ``unseen:unseen_07``."""
    set_, _, name = base.rpartition(":")
    return SETS[set_ or "benchmark"] / name


def _load(name, path):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def ensure_cases(names, folder=CASES, set_="benchmark"):
    todo = [n for n in names if not (folder / n / "truth.json").exists()]
    if todo:
        print(f"generating {todo} into {folder} ...", flush=True)
        subprocess.run([sys.executable, str(ROOT / "generators" / "benchmark_cases.py"), "--out",
                        str(folder), "--set", set_, "--jobs", "1", "--only", *todo], check=True)


def quality_only(folder: Path, with_model=True, bridge=None):
    from grillage_lib.diagnosis.pipeline import check_quality
    from grillage_lib.files.recordings import load_recordings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rec = load_recordings(folder)
        st = check_quality(rec, bridge=(bridge or folder / "bridge.toml") if with_model else None)
    n_rec = sum(1 for rid in rec.runs for s in rec.sensors
                if s in rec.record(rid).columns)
    return st, n_rec, len(rec.sensors)


def match(laid, found):
    """Each laid fault matched by a finding of its kind, sensor (pair) and run, and for a
    windowed fault a window overlapping it (0.05 s slack). Returns (matched flags, unmatched
    findings)."""
    used = set()
    ok = []
    for f in laid:
        hit = None
        for i, d in enumerate(found):
            if d["kind"] != f["kind"]:
                continue
            if set(d["sensor"].split(",")) != set(f["sensor"].split(",")):
                continue
            if f["run"] != "*" and d["run"] not in (f["run"], "*"):
                continue
            if f["run"] == "*" and d["run"] != "*":
                continue
            if f.get("window_s") and d.get("window_s"):
                a0, a1 = f["window_s"]
                b0, b1 = d["window_s"]
                if b1 < a0 - 0.05 or b0 > a1 + 0.05:
                    continue
            hit = i
            break
        ok.append(hit is not None)
        if hit is not None:
            used.add(hit)
    # several findings may describe one laid fault (a clipped run split in two): they are not
    # false when they overlap a laid fault of their kind on that sensor and run
    extra = []
    for i, d in enumerate(found):
        if i in used:
            continue
        same = [f for f in laid if f["kind"] == d["kind"] and set(f["sensor"].split(","))
                == set(d["sensor"].split(",")) and f["run"] in (d["run"], "*")]
        if not same:
            extra.append(d)
    return ok, extra


def spike_power(folder: Path, sizes=(5, 7.5, 10, 15, 20, 30), trials=60, seed=7, widths=(1,)):
    """Share of spikes the record checks find, by size (noise SD of the first 0.8 s, as the
    injector draws it) and width (samples: one, or a burst of one level), on one fault-free
    case: each trial lays one spike at a uniformly drawn time on a drawn channel of a drawn run
    (strain and accel apart) and runs the record checks on that run. Keys ``kind_SIZEsd`` for
    single samples, ``kind_SIZEsd_WIDTH`` for bursts."""
    import numpy as np
    from grillage_lib.diagnosis import quality as Q
    from grillage_lib.files.recordings import load_recordings
    rng = np.random.default_rng(seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rec = load_recordings(folder)
    ids = list(rec.sensors)
    kinds = {s: rec.sensors[s].kind for s in ids}
    runs = list(rec.runs)
    data = {}
    for r in runs:
        df = rec.record(r)
        data[r] = (df["time_s"].to_numpy(float), df[ids].to_numpy(float))
    out = {}
    for kind in ("strain", "accel"):
        cols = [j for j, s in enumerate(ids) if kinds[s] == kind]
        for size in sizes:
            for w in widths:
                hit = 0
                for _ in range(trials):
                    r = runs[int(rng.integers(len(runs)))]
                    j = cols[int(rng.integers(len(cols)))]
                    t, Y = data[r]
                    Y = Y.copy()
                    n = len(t)
                    sd = float(np.nanstd(Y[:int(0.8 * rec.runs[r].fs_hz), j], ddof=1))
                    i = int(rng.integers(int(0.1 * n), int(0.9 * n) - w + 1))
                    Y[i:i + w, j] += size * sd * (1 if rng.uniform() < 0.5 else -1)
                    f, _, _ = Q.record_faults({r: (t, Y)}, ids, kinds, {r: rec.runs[r].fs_hz},
                                              aa={r: rec.runs[r].antialias_hz})
                    hit += any(x.kind == "spike" and x.sensor == ids[j]
                               and x.index[0] <= i + w - 1 and x.index[1] >= i for x in f)
                out[f"{kind}_{size:g}sd" + (f"_{w}" if w > 1 else "")] = hit / trials
    return out


def burst_matched(folders, sizes=(5.0, 7.5, 10.0), widths=(1, 2, 3, 4, 5), trials=40, seed=8):
    """A burst-matched statistic against the Hampel bound, raw (before the shape, band and
    shared-departure tests), on fault-free records and on laid boxcars.

    On each record: the Hampel departure ``z`` in its noise SDs (the spike test's scale, the
    larger of the record's noise scale and its local level, times ``E_TAIL_SD / E_SD``);
    ``T_w(i) = sum z[i..i+w-1] / sqrt(w)`` for ``w`` = 1..5, each in its own MAD scale over the
    record (the median filter correlates neighbouring departures); a record raises the burst
    statistic where ``max |T_w|`` exceeds the Bonferroni bound for ``5 n`` tests at ``ALPHA``,
    and the single-sample Hampel statistic where ``max |z|`` exceeds the bound for ``n``.
    Returns the share of fault-free records each raises, the bound (in units of the
    Bonferroni bound) at which 1 in 100 fault-free records raises each, and per size (noise SD
    of the first 0.8 s, as the injector draws it) and width the share of laid boxcars each
    reaches at the Bonferroni bound and at the 1-in-100 bound."""
    import numpy as np
    from grillage_lib.diagnosis import quality as Q
    from grillage_lib.files.recordings import load_recordings
    from scipy import ndimage

    def stats_of(y, fs):
        f = Q._fill(y)
        e = f - ndimage.median_filter(f, size=2 * Q.HAMPEL_HALF + 1, mode="nearest")
        sig = Q.noise_sd(y)
        s_glob = Q.E_TAIL_MAD * 1.4826 * float(np.median(np.abs(e)))
        d2 = np.diff(y, 2)
        s_glob = max(s_glob, Q.E_TAIL_SD * 1.4826 * float(np.median(np.abs(d2 - np.median(d2))))
                     / np.sqrt(6.0)) if sig > 0 else s_glob
        w = max(5, int(round(Q.SCALE_WINDOW_S * fs)) | 1)
        loc = ndimage.median_filter(np.abs(e), size=w, mode="nearest") * (1.4826 * Q.E_TAIL_MAD)
        z = e / np.maximum(max(s_glob, 1e-300), loc) * (Q.E_TAIL_SD / Q.E_SD)
        out = {}
        for wd in widths:
            T = np.convolve(z, np.ones(wd), mode="valid") / np.sqrt(wd)
            s = 1.4826 * float(np.median(np.abs(T - np.median(T))))
            out[wd] = np.abs(T) / max(s, 1e-300)
        return np.abs(z), out

    rng = np.random.default_rng(seed)
    recs, n_ff, ff_h, ff_b, max_h, max_b = [], 0, 0, 0, [], []
    for folder in folders:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            rec = load_recordings(folder)
        for rid in rec.runs:
            df = rec.record(rid)
            fs = rec.runs[rid].fs_hz
            for sid in rec.sensors:
                if sid not in df.columns:
                    continue
                y = df[sid].to_numpy(float)
                if np.isfinite(y).sum() < 100 or not Q.noise_sd(y) > 0:
                    continue
                n = int(np.isfinite(y).sum())
                za, T = stats_of(y, fs)
                k1 = Q.hampel_k(n)
                kb = Q.hampel_k(n * len(widths))
                n_ff += 1
                mh, mb = float(np.max(za)), max(float(np.max(v)) for v in T.values())
                ff_h += bool(mh > k1)
                ff_b += bool(mb > kb)
                max_h.append(mh / k1)
                max_b.append(mb / kb)
                recs.append((y, fs, n, k1, kb))
    # the bounds at which 1 in 100 fault-free records raises each (their maxima's 99th
    # percentile, in units of the Bonferroni bound): the comparison at one false-alarm rate
    q_h, q_b = float(np.quantile(max_h, 0.99)), float(np.quantile(max_b, 0.99))
    power = {}
    for size in sizes:
        for wd in widths:
            hh = hb = hh1 = hb1 = 0
            for _ in range(trials):
                y, fs, n, k1, kb = recs[int(rng.integers(len(recs)))]
                y = y.copy()
                sd = float(np.nanstd(y[:int(0.8 * fs)], ddof=1))
                i = int(rng.integers(int(0.1 * n), int(0.9 * n) - wd))
                y[i:i + wd] += size * sd * (1 if rng.uniform() < 0.5 else -1)
                za, T = stats_of(y, fs)
                mh = float(np.max(za[i:i + wd]))
                mb = max(float(np.max(v[max(i - w2 + 1, 0):i + wd])) for w2, v in T.items())
                hh += mh > k1
                hb += mb > kb
                hh1 += mh > q_h * k1
                hb1 += mb > q_b * kb
            power[f"{size:g}sd_{wd}"] = {"hampel": hh / trials, "burst": hb / trials,
                                         "hampel_at_1_in_100": hh1 / trials,
                                         "burst_at_1_in_100": hb1 / trials}
    return {"records": n_ff, "fault_free_raised_hampel": ff_h / max(n_ff, 1),
            "fault_free_raised_burst": ff_b / max(n_ff, 1),
            "bound_at_1_in_100_hampel": q_h, "bound_at_1_in_100_burst": q_b,
            "laid": power}


def diagnose_blind(folder: Path):
    from grillage_lib.diagnosis import diagnose
    with tempfile.TemporaryDirectory(prefix="blind_") as tmp:
        blind = Path(tmp) / folder.name
        shutil.copytree(folder, blind, ignore=shutil.ignore_patterns(
            "truth.json", "diagnosis.json", "diagnosis.txt", "figures"))
        t0 = time.perf_counter()
        res = diagnose(blind / "bridge.toml", blind, figures=folder / "figures")
        wall = time.perf_counter() - t0
    rep = res.report()
    (folder / "diagnosis.json").write_text(json.dumps(rep, indent=2) + "\n")
    (folder / "diagnosis.txt").write_text(res.text() + "\n")
    return rep, wall


def _group_summaries(rows, summary, diagnosed=True):
    """The fault-only and on-mechanism scores of the case rows, into ``summary``."""
    for group in ("fault_only", "on_mechanism"):
        g = [r for r in rows if r["group"] == group]
        if not g:
            continue
        summary[group] = {
            "cases": len(g), "faults_laid": sum(len(r["laid"]) for r in g),
            "faults_reported": sum(sum(r["reported_each"]) for r in g),
            "cases_all_reported": sum(r["all_reported"] for r in g),
            "false_findings": sum(len(r["false_findings"]) for r in g),
            "bridges": sorted({json.loads((base_folder(r["base"]) / "truth.json").read_text())
                               ["bridge"] for r in g})}
        if diagnosed:
            summary[group]["pass"] = sum(r["pass"] for r in g)
            if group == "fault_only":
                summary[group]["verdict_no_missing_physics"] = sum(
                    r["verdict"] == "no_missing_physics" for r in g)
                summary[group]["heldout_within_0_05"] = sum(r["heldout_within_0_05"] for r in g)
            else:
                summary[group]["mechanism_scored_pass"] = sum(r["score"]["pass"] for r in g)
        print(f"{group}: {json.dumps(summary[group])}", flush=True)


def _write_scores(summary, rows, suffix=""):
    (OUT / f"score{suffix}.json").write_text(json.dumps({"summary": summary, "cases": rows},
                                                        indent=2, default=str) + "\n")
    md = ["| case | base | laid | reported | other findings | verdict | held-out rms (fault-free) | pass |",
          "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        laid = "; ".join(f"{x['kind']} {x['sensor']} {x['run']}" for x in r["laid"])
        md.append(f"| {r['case']} | {r['base']} | {laid} | {sum(r['reported_each'])}/"
                  f"{len(r['reported_each'])} | {len(r['false_findings'])} | "
                  f"{r.get('verdict', '')} | {r.get('heldout_rms', '')} "
                  f"({r.get('heldout_rms_fault_free', '')}) | {r.get('pass', '')} |")
    (OUT / f"score{suffix}.md").write_text("\n".join(md) + "\n")


def merge(tags):
    """score.json and score.md from the part files ``score_TAG.json`` of runs made on the same
    rules (e.g. the fault cases split over two runs, the fault-free pass in a third): the case
    rows joined (a case in two parts: the later part's row), the group scores recomputed, the
    other summary entries taken from the parts that have them (later parts win)."""
    summary, rows, ff = {}, {}, []
    for t in tags:
        d = json.loads((OUT / f"score_{t}.json").read_text())
        for r in d["cases"]:
            rows[r["case"]] = r
        for k, v in d["summary"].items():
            if k == "fault_free":
                if v.get("cases"):
                    ff.append(v)           # (a part that skipped the fault-free pass has none)
            elif k not in ("fault_only", "on_mechanism"):
                summary[k] = v
    if ff:                                 # fault-free passes over different sets: joined
        detail = {(r["set"], r["case"]): r for v in ff for r in v["cases_detail"]}
        summary["fault_free"] = _fault_free_summary(list(detail.values()))
    order = [n for n, *_ in FAULT_ONLY + ON_MECHANISM]
    rows = sorted(rows.values(), key=lambda r: order.index(r["case"]))
    summary["merged_from"] = [f"score_{t}.json" for t in tags]
    _group_summaries(rows, summary, all("verdict" in r for r in rows))
    _write_scores(summary, rows)
    return summary


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--only", nargs="*", default=None, help="fault case names")
    p.add_argument("--no-diagnosis", action="store_true",
                   help="the data-quality step alone (no diagnosis of the fault cases)")
    p.add_argument("--part", default=None, help="K/N: the K-th of N interleaved parts of the "
                   "fault cases (to run in N processes; scores of each part are written to "
                   "score_partK.json)")
    p.add_argument("--power", action="store_true",
                   help="measure the share of single-sample spikes found, by size (case_30)")
    p.add_argument("--burst-power", action="store_true",
                   help="share of laid bursts (2-5 samples, 5-15 noise SDs) the record checks find")
    p.add_argument("--burst", action="store_true",
                   help="measure a burst-matched statistic (sum over 1-5 samples) against the "
                        "Hampel bound, raw, on the fault-free cases and on laid boxcars")
    p.add_argument("--reuse-base", action="store_true",
                   help="reuse a fault-free base case's diagnosis made by an earlier run")
    p.add_argument("--tag", default="", help="suffix of the score files (score_TAG.json)")
    p.add_argument("--sets", nargs="*", default=None, choices=list(SETS),
                   help="the fault-free sets to check (default: every set on disk)")
    p.add_argument("--skip-fault-free", action="store_true",
                   help="skip the no-false-findings check on the fault-free cases")
    p.add_argument("--no-field-model", action="store_true",
                   help="time the field folder's record checks only (its model checks locate "
                        "ten blank paths: minutes)")
    p.add_argument("--no-generate", action="store_true",
                   help="skip fault cases whose base case is not on disk")
    p.add_argument("--merge", nargs="*", default=None, metavar="TAG",
                   help="write score.json/score.md from score_TAG.json files and stop")
    a = p.parse_args(argv)
    if a.merge:
        return merge(a.merge)
    inj = _load("fault_injector", ROOT / "generators" / "fault_injector.py")
    dc = _load("diagnosis_cases", ROOT / "benchmarks" / "diagnosis_cases.py")
    plan = [(n, b, f, s, "fault_only") for n, b, f, s in FAULT_ONLY] + \
           [(n, b, f, s, "on_mechanism") for n, b, f, s in ON_MECHANISM]
    if a.only:
        plan = [x for x in plan if x[0] in a.only]
    suffix = f"_{a.tag}" if a.tag else ""
    if a.part:
        k, n = (int(v) for v in a.part.split("/"))
        # by base, so that each base case is diagnosed in one part only
        bases = sorted({x[1] for x in plan})
        mine = {b for i, b in enumerate(bases) if i % n == k - 1}
        plan = [x for x in plan if x[1] in mine]
        suffix = f"_part{k}"
    if a.no_generate:
        plan = [x for x in plan if (base_folder(x[1]) / "truth.json").exists()]
    else:
        for set_ in ("benchmark", "unseen"):
            ensure_cases(sorted({base_folder(b).name for _, b, *_ in plan
                                 if base_folder(b).parent == SETS[set_]}), SETS[set_], set_)
    summary = {}

    # ---------------------------------------------------------------- 1. no false findings
    print("== data-quality step on the fault-free cases (record and model checks)", flush=True)
    ff = []
    for set_, folder in SETS.items():
        if not folder.is_dir() or a.skip_fault_free or (a.sets and set_ not in a.sets):
            continue
        for case in sorted(x for x in folder.iterdir() if (x / "truth.json").exists()):
            t0 = time.perf_counter()
            st, n_rec, n_s = quality_only(case)
            wall = time.perf_counter() - t0
            st_r, _, _ = quality_only(case, with_model=False)      # without the model
            truth = json.loads((case / "truth.json").read_text())
            kind = "+".join(m["id"] for m in truth["mechanisms"]) or (
                truth.get("decoy") or "null")
            ff.append({"set": set_, "case": case.name, "truth": kind, "records": n_rec,
                       "findings": st.report(), "wall_s": round(wall, 1),
                       "findings_record_alone": st_r.report()})
            print(f"  {set_:<11} {case.name:<10} {kind:<34} {n_rec:4d} records: "
                  f"{len(st.findings)} finding(s)  {wall:5.1f} s; without the model "
                  f"{len(st_r.findings)}", flush=True)
            for d in st_r.report():
                print(f"      without the model: {d}")
            for d in st.report():
                print(f"      FALSE: {d}")
    summary["fault_free"] = _fault_free_summary(ff)
    n_records = summary["fault_free"]["records"]
    n_false = summary["fault_free"]["false_findings"]
    n_det = N_DETECTORS
    print(f"fault-free cases: {len(ff)} ({', '.join(summary['fault_free']['sets'])}), "
          f"{n_records} records (channel x run): {n_false} false finding(s)"
          + (f"; rate per record and detector < {3.0 / max(n_records * n_det, 1):.1e} (95 %)"
             if n_false == 0 else ""), flush=True)

    # ---------------------------------------------------------------- 2-3. fault cases
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / ".gitignore").write_text("# made by benchmarks/fault_cases.py: only the scores are "
                                     "tracked\n*\n!.gitignore\n!score.json\n!score.md\n")
    rows = []
    base_reports = {}
    for name, base, faults, seed, group in plan:
        laid = inj.inject(base_folder(base), OUT / name, [inj.Fault.parse(f) for f in faults], seed)
        row = {"case": name, "group": group, "base": base, "laid": laid}
        if a.no_diagnosis:             # the data-quality step alone (with the model)
            t0 = time.perf_counter()
            st, _, _ = quality_only(OUT / name)
            found = st.report()
            row["quality_wall_s"] = round(time.perf_counter() - t0, 1)
        else:
            found = None
        if not a.no_diagnosis:
            done0 = OUT / f"_base_{base_folder(base).name}" / "diagnosis.json"
            if base not in base_reports and a.reuse_base and done0.exists():
                base_reports[base] = json.loads(done0.read_text())
                print(f"  base {base}: reusing {done0}", flush=True)
            if base not in base_reports:
                rep0, w0 = diagnose_blind(_scratch_copy(base_folder(base),
                                                        OUT / f"_base_{base_folder(base).name}"))
                base_reports[base] = rep0
                print(f"  base {base}: {rep0['verdict']} "
                      f"{[m['id'] for m in rep0['mechanisms']]} held-out rms "
                      f"{rep0['fit']['heldout'].get('after', {}).get('rms')} ({w0:.0f} s)",
                      flush=True)
            rep, wall = diagnose_blind(OUT / name)
            truth = json.loads((OUT / name / "truth.json").read_text())
            found = rep.get("data_quality", [])
            ok_d, extra_d = match(laid, found)
            row["quality_wall_s"] = round(rep["timing_s"].get("data_quality_s", float("nan")), 2)
            ho = rep["fit"]["heldout"].get("after", {}).get("rms")
            ho0 = base_reports[base]["fit"]["heldout"].get("after", {}).get("rms")
            sc = dc.score_case(truth, rep)
            row.update({"verdict": rep["verdict"], "mechanisms": [m["id"] for m in rep["mechanisms"]],
                        "diagnosis_reported_each": ok_d, "diagnosis_false_findings": extra_d,
                        "heldout_rms": ho, "heldout_rms_fault_free": ho0,
                        "heldout_within_0_05": (ho is not None and ho0 is not None
                                                and abs(ho - ho0) <= 0.05),
                        "score": {k: sc[k] for k in ("verdict", "set", "params", "heldout_ok",
                                                     "pass")},
                        "wall_s": round(wall, 1)})
            if group == "fault_only":
                row["pass"] = (all(ok_d) and not extra_d and rep["verdict"] == "no_missing_physics"
                               and row["heldout_within_0_05"])
            else:
                row["pass"] = all(ok_d) and sc["pass"]
        ok, extra = match(laid, found)
        row.update({"found": found, "reported_each": ok, "all_reported": all(ok),
                    "false_findings": extra})
        rows.append(row)
        what = ", ".join(f"{x['kind']} {x['sensor']} run {x['run']}" for x in laid)
        line = (f"  {name:<22} on {base}: laid {what}; reported {sum(ok)}/{len(ok)}, "
                f"{len(extra)} other finding(s)")
        if "verdict" in row:
            line += (f"; diagnosis {row['verdict']} {row['mechanisms']} held-out rms "
                     f"{row['heldout_rms']:.3f} (fault-free {row['heldout_rms_fault_free']:.3f})"
                     f" {'PASS' if row['pass'] else 'FAIL'} {row['wall_s']:.0f} s")
        print(line, flush=True)
    _group_summaries(rows, summary, not a.no_diagnosis)

    # ---------------------------------------------------------------- detection power of spikes
    for name, folder in (("case_30", CASES / "case_30"),
                         ("ind_34", SETS["independent"] / "ind_34"),     # 100 Hz; 200 Hz, 40 Hz
                         ("case_29", CASES / "case_29")):                # 200 Hz, 80 Hz
        if a.power and (folder / "truth.json").exists():
            summary[f"spike_detection_share_{name}"] = spike_power(folder)
            print(f"single-sample spikes found (record checks, {name}, 60 per size): "
                  f"{summary[f'spike_detection_share_{name}']}", flush=True)
        if a.burst_power and (folder / "truth.json").exists():
            summary[f"burst_detection_share_{name}"] = spike_power(
                folder, sizes=(5, 6.5, 8, 10, 15), trials=40, seed=9, widths=(2, 3, 4, 5))
            print(f"bursts found (record checks, {name}, 40 per size and width): "
                  f"{summary[f'burst_detection_share_{name}']}", flush=True)

    if a.burst:
        folders = [c for set_, fo in SETS.items() if fo.is_dir() and (not a.sets or set_ in a.sets)
                   for c in sorted(fo.iterdir()) if (c / "truth.json").exists()]
        summary["burst_matched"] = burst_matched(folders)
        print(f"burst-matched statistic (raw, {len(folders)} fault-free cases): "
              f"{json.dumps(summary['burst_matched'])}", flush=True)

    # ---------------------------------------------------------------- 4. cost on the field folder
    field = ROOT / "data" / "field_i287"
    st, n_rec, n_s = quality_only(field, with_model=False)
    summary["field_i287_record_checks_s"] = round(st.timing["record_s"], 2)
    summary["field_i287_findings_record"] = st.report()
    print(f"I-287 field folder (10 runs x {n_s} sensors): record checks "
          f"{summary['field_i287_record_checks_s']:.2f} s, {len(st.findings)} finding(s)",
          flush=True)
    if not a.no_field_model:
        # the field folder has no bridge.toml: the model chapter 4 diagnoses it with
        st2, _, _ = quality_only(field, with_model=True, bridge=ROOT / "data" / "bridges"
                                 / "i287_span_092ft_calibrated.toml")
        summary["field_i287_with_model_s"] = {k: round(v, 2) for k, v in st2.timing.items()}
        summary["field_i287_findings"] = st2.report()
        print(f"  with the model: {summary['field_i287_with_model_s']} s; findings "
              f"{len(st2.findings)}", flush=True)
    _write_scores(summary, rows, suffix)
    return summary


def _scratch_copy(src: Path, dst: Path) -> Path:
    """A copy of a base case to diagnose (its own diagnosis files stay as the benchmark wrote)."""
    if dst.exists():
        shutil.rmtree(dst)
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("diagnosis.*", "figures"))
    return dst


if __name__ == "__main__":
    main()
