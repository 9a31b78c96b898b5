"""Proof on concealed data: generate the benchmark cases, diagnose each blind, score.

    python benchmarks/diagnosis_cases.py                 # generate what is missing, diagnose, score
    python benchmarks/diagnosis_cases.py --regenerate    # generate every case again
    python benchmarks/diagnosis_cases.py --only case_03 case_17
    python benchmarks/diagnosis_cases.py --set unseen    # 8 cases on a bridge the 32 never use
    python benchmarks/diagnosis_cases.py --set independent   # 36 cases on a shell-deck truth
    python benchmarks/diagnosis_cases.py --set independent --score-only   # score the reports
                                                             # already in the case folders

Cases go to ``results/benchmark_cases/<case>/`` (generators/benchmark_cases.py). Each is copied
without its ``truth.json`` into a temporary folder and diagnosed there, so the diagnosis cannot
read the truth; the report is written to ``results/benchmark_cases/<case>/diagnosis.json`` (and
``diagnosis.txt``). The scorer then compares each report with the truth (interfaces page):

* verdict equal, and the set of mechanism ids equal;
* every truth parameter: a string (sensor, girder) equal; ``{"value", "abs_tol"}`` within the
  tolerance; a number within 10 % of the truth, or within twice the reported standard deviation
  where that is under a quarter of the value;
* the held-out noise-normalised RMS after the fit at most 1.3;

and prints a confusion table (truth against diagnosis) and the pass rate; ``score.json`` and
``score.md`` are written next to the cases.
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import math
import shutil
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "results" / "benchmark_cases"


def _generator(name="benchmark_cases"):
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, ROOT / "generators" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


OUTS = {"benchmark": OUT, "unseen": OUT.with_name("benchmark_cases_unseen"),
        "independent": OUT.with_name("benchmark_cases_independent")}


def score_parameter(truth, got, sd):
    if isinstance(truth, str):
        return str(got) == truth
    if got is None or isinstance(got, str):
        return False
    if isinstance(truth, dict):
        return abs(got - truth["value"]) <= truth["abs_tol"]
    if abs(got - truth) <= 0.1 * abs(truth):
        return True
    # "within twice the reported standard deviation where that is under a quarter of the
    # value": the reported value and its reported SD (the report's own claim of precision)
    return (sd is not None and math.isfinite(sd) and sd < 0.25 * abs(got)
            and abs(got - truth) <= 2 * sd)


def score_case(truth, rep, heldout_rms_max=1.3):
    """A case is right when its verdict, its mechanism set and every scored parameter are
    (:func:`score_parameter`) and, where ``heldout_rms_max`` is given, the held-out
    noise-normalised RMS after the fit is at most that (issue 5's rule for records made on
    the grillage itself; None for the independent set, whose records carry the shell-deck
    truth's model-form gap, many noise SDs: issue 12 scores verdict, set and parameters)."""
    ok_verdict = rep["verdict"] == truth["verdict"]
    t_ids = sorted(m["id"] for m in truth["mechanisms"])
    g_ids = sorted(m["id"] for m in rep["mechanisms"])
    ok_set = ok_verdict and t_ids == g_ids
    params = []
    if ok_set:
        got = {m["id"]: m for m in rep["mechanisms"]}
        for m in truth["mechanisms"]:
            g = got[m["id"]]
            for name, tv in m["parameters"].items():
                gv = g["parameters"].get(name)
                sd = g["uncertainty"].get(name)
                params.append((m["id"], name, tv, gv, sd, score_parameter(tv, gv, sd)))
    ok_params = ok_set and all(p[-1] for p in params)
    ho = rep["fit"]["heldout"].get("after", {}).get("rms")
    ok_ho = ho is None or heldout_rms_max is None or ho <= heldout_rms_max
    return {"verdict": ok_verdict, "set": ok_set, "params": ok_params, "heldout_rms": ho,
            "heldout_ok": ok_ho, "pass": ok_set and ok_params and ok_ho, "details": params,
            "truth_ids": t_ids, "got_ids": g_ids}


def label(verdict, ids, decoy=None):
    if verdict == "no_missing_physics":
        return "null"
    if verdict == "unexplained":
        return "unexplained" + (f" ({decoy})" if decoy else "")
    return "+".join(ids) if ids else "missing_physics (none named)"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default=None, help="default results/benchmark_cases[_unseen]")
    p.add_argument("--only", nargs="*", default=None)
    p.add_argument("--regenerate", action="store_true")
    p.add_argument("--jobs", type=int, default=2, help="processes for the generation")
    p.add_argument("--set", default="benchmark", choices=("benchmark", "unseen", "independent"),
                   help="the 32 benchmark cases, 8 on a bridge they never use (126 ft), or the "
                        "36 of the independent shell-deck truth (generators/independent_truth.py)")
    p.add_argument("--generate-only", action="store_true",
                   help="generate (cache) the set's missing cases and stop, without diagnosing")
    p.add_argument("--score-only", action="store_true",
                   help="score the diagnosis.json already written in each case folder (cases "
                        "without one are skipped), without generating or diagnosing")
    p.add_argument("--idealisation-scale", type=float, default=1.0,
                   help="the diagnosis's idealisation_scale (default 1, a real bridge's "
                        "allowance; the book's table of the score against the allowance "
                        "varies it)")
    a = p.parse_args(argv)
    scale = a.idealisation_scale
    rms_max = None if a.set == "independent" else 1.3
    print(f"idealisation_scale = {scale:g}", flush=True)
    out = Path(a.out or OUTS[a.set])
    if a.set == "independent":
        gen = _generator("independent_truth")
        cases = [c for c in gen.independent_cases() if not a.only or c.name in a.only]
    else:
        gen = _generator()
        cases = [c for c in gen.case_set(a.set) if not a.only or c.name in a.only]
    if a.score_only:
        cases = [c for c in cases if (out / c.name / "diagnosis.json").exists()
                 and (out / c.name / "truth.json").exists()]
        if not cases:
            raise SystemExit(f"no case in {out} has both truth.json and diagnosis.json")
    todo = [] if a.score_only else [
        c.name for c in cases if a.regenerate or not (out / c.name / "truth.json").exists()]
    if todo and a.set == "independent":
        print(f"generating {len(todo)} independent case(s) into {out} (minutes each) ...", flush=True)
        if a.regenerate:
            for n in todo:
                shutil.rmtree(out / n, ignore_errors=True)
        subprocess.run([sys.executable, str(ROOT / "generators" / "independent_truth.py"),
                        "--out", str(out), "--only", *todo], check=True)
    elif todo:
        print(f"generating {len(todo)} case(s) into {out} ...", flush=True)
        # as a script: its worker processes import it by path (not as an imported module)
        subprocess.run([sys.executable, str(ROOT / "generators" / "benchmark_cases.py"),
                        "--out", str(out), "--jobs", str(a.jobs), "--set", a.set, "--only", *todo],
                       check=True)

    if a.generate_only:
        return None
    from grillage_lib.diagnosis import diagnose

    rows = []
    for c in cases:
        folder = out / c.name
        truth = json.loads((folder / "truth.json").read_text())
        if a.score_only:
            rep = json.loads((folder / "diagnosis.json").read_text())
            sc = score_case(truth, rep, rms_max)
            n_runs = len([ln for ln in (folder / "runs.csv").read_text().splitlines()[1:] if ln.strip()])
            n_sens = len([ln for ln in (folder / "sensors.csv").read_text().splitlines()[1:] if ln.strip()])
            wall = float(rep.get("timing_s", {}).get("total_s", float("nan")))
            rows.append({"case": c.name, "bridge": c.site, "runs": n_runs, "sensors": n_sens,
                         "truth": label(truth["verdict"], sc["truth_ids"], truth.get("decoy")),
                         "got": label(rep["verdict"], sc["got_ids"]),
                         "severity_sigma": truth.get("severity_sigma"), "wall_s": wall, **sc})
            print(f"{c.name} ({c.site}): truth {rows[-1]['truth']:<28} diagnosis "
                  f"{rows[-1]['got']:<28} {'PASS' if sc['pass'] else 'FAIL'}  {wall:5.1f} s")
            continue
        with tempfile.TemporaryDirectory(prefix="blind_") as tmp:
            blind = Path(tmp) / c.name
            shutil.copytree(folder, blind, ignore=shutil.ignore_patterns(
                "truth.json", "diagnosis.json", "diagnosis.txt", "figures"))
            assert not (blind / "truth.json").exists()
            t0 = time.perf_counter()
            res = diagnose(blind / "bridge.toml", blind, figures=folder / "figures",
                           idealisation_scale=scale)
            wall = time.perf_counter() - t0
        rep = res.report()
        (folder / "diagnosis.json").write_text(json.dumps(rep, indent=2) + "\n")
        (folder / "diagnosis.txt").write_text(res.text() + "\n")
        sc = score_case(truth, rep, rms_max)
        n_runs, n_sens = len(res.runs), len(res.sensors)
        rows.append({"case": c.name, "bridge": c.site, "runs": n_runs, "sensors": n_sens,
                     "truth": label(truth["verdict"], sc["truth_ids"], truth.get("decoy")),
                     "got": label(rep["verdict"], sc["got_ids"]),
                     "severity_sigma": truth.get("severity_sigma"), "wall_s": wall, **sc})
        mark = "PASS" if sc["pass"] else "FAIL"
        print(f"{c.name} ({c.site}, {n_runs} runs x {n_sens} sensors): truth {rows[-1]['truth']:<28} "
              f"diagnosis {rows[-1]['got']:<28} {mark}  {wall:5.1f} s", flush=True)
        for mid, name, tv, gv, sd, ok in sc["details"]:
            tvv = tv["value"] if isinstance(tv, dict) else tv
            print(f"      {mid}.{name}: truth {tvv} got {gv} +/- {sd} {'ok' if ok else 'WRONG'}")

    # confusion table
    truths = sorted({r["truth"] for r in rows})
    gots = sorted({r["got"] for r in rows})
    cnt = Counter((r["truth"], r["got"]) for r in rows)
    w = max(len(t) for t in truths) + 2
    lines = ["", "confusion (rows: truth, columns: diagnosis; counts)"]
    short = {g: f"[{i}]" for i, g in enumerate(gots)}
    lines.append(" " * w + " ".join(f"{short[g]:>5}" for g in gots))
    for t in truths:
        lines.append(f"{t:<{w}}" + " ".join(f"{cnt.get((t, g), 0) or '.':>5}" for g in gots))
    lines.append("columns: " + "; ".join(f"{short[g]} {g}" for g in gots))
    n = len(rows)
    n_set = sum(r["set"] for r in rows)
    n_pass = sum(r["pass"] for r in rows)
    nulls = [r for r in rows if r["truth"] == "null"]
    decoys = [r for r in rows if r["truth"].startswith("unexplained")]
    ho = [r["heldout_rms"] for r in rows if r["heldout_rms"] is not None and r["set"]]
    big = [r for r in rows if r["runs"] >= 10 and r["sensors"] >= 25]
    summary = {
        "cases": n, "right_verdict_and_set": n_set, "right_including_parameters": n_pass,
        "pass_rate": n_pass / n if n else float("nan"),
        "null_cases_naming_a_mechanism": sum(1 for r in nulls if r["got_ids"]),
        "decoys_unexplained": sum(1 for r in decoys if r["got"].startswith("unexplained")),
        "decoys": len(decoys),
        "max_heldout_rms_after": max(ho) if ho else None,
        "wall_s": {r["case"]: round(r["wall_s"], 1) for r in rows},
        "wall_s_10_runs_25plus_sensors": {r["case"]: round(r["wall_s"], 1) for r in big},
        "idealisation_scale": scale if not a.score_only else None,
    }
    lines += ["", f"idealisation_scale: {scale:g}" + (" (as given; --score-only reads the "
                                                       "reports as they were made)"
                                                       if a.score_only else ""),
              f"right verdict and mechanism set: {n_set}/{n}",
              "right verdict, set and parameters"
              + (f" (and held-out rms <= {rms_max:g})" if rms_max is not None else "")
              + f": {n_pass}/{n} "
              f"= {100 * summary['pass_rate']:.0f} %",
              f"null cases naming a mechanism: {summary['null_cases_naming_a_mechanism']}",
              f"decoys unexplained: {summary['decoys_unexplained']}/{summary['decoys']}",
              f"largest held-out noise-normalised RMS after (right sets): "
              f"{summary['max_heldout_rms_after']}",
              f"time per case: {min(r['wall_s'] for r in rows):.1f}-"
              f"{max(r['wall_s'] for r in rows):.1f} s; 10-run cases with 25+ sensors: "
              f"{summary['wall_s_10_runs_25plus_sensors']}"]
    text = "\n".join(lines)
    print(text)
    (out / "score.json").write_text(json.dumps({"summary": summary, "cases": rows}, indent=2,
                                               default=str) + "\n")
    md = ["| case | bridge | runs x sensors | truth | diagnosis | pass | s |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['case']} | {r['bridge']} | {r['runs']} x {r['sensors']} | {r['truth']} | "
                  f"{r['got']} | {'yes' if r['pass'] else 'no'} | {r['wall_s']:.1f} |")
    (out / "score.md").write_text("\n".join(md) + "\n" + text + "\n")
    return summary


if __name__ == "__main__":
    main()
