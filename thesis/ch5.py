"""Chapter 5 of the thesis: the sweep's results beside Tables 5.3-5.12, and the conclusions.

:func:`ch5_report` writes the tables of the book's chapter 5 (the thesis's Tables 5.3-5.12
with ours beside them, every variant's statistics and criteria, the coverage of the thesis's
single-profile accelerations by our prediction intervals, and the verdict on each conclusion
of section 6.2); :func:`ch5_beyond_report` the studies beyond the thesis (speed, roughness,
the AASHTO density-modulus link). The sweep (:func:`grillage_lib.run_sweep`) calls them by the
name a spec's ``tables`` gives (``ch5``, ``ch5_beyond``), registered in the
``grillage_lib.reports`` entry point group (``pyproject.toml``).

The thesis's values come from ``thesis/tables/`` (:mod:`thesis.transcription`); the
statistics are :func:`grillage_lib.sweep.case_statistics`.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from grillage_lib.files.output import (RESULTS_SIGNIFICANT_DIGITS, write_atomic, write_json_atomic,
                                       write_table_atomic)
from grillage_lib.sweep import case_statistics

from .transcription import (THESIS_CH5, THESIS_CH5_AVERAGES, THESIS_CH5_SPAN_TO_DEPTH,
                            THESIS_CONCLUSIONS, thesis_number)

__all__ = ["ch5_report", "ch5_beyond_report", "ch5_conclusions", "roughness_class_scores",
           "SUMMARY_COLUMNS"]

#: Columns of ``ch5_sweep_summary.csv``.
SUMMARY_COLUMNS = ["span_ft", "study", "level", "max_deflection_in", "max_abs_accel_in_s2",
                   "accel_mean_in_s2", "accel_ci95_low", "accel_ci95_high",
                   "thesis_max_deflection_in", "thesis_max_abs_accel_in_s2"]


def _write(df, path):
    write_table_atomic(df, path, RESULTS_SIGNIFICANT_DIGITS)


def _thesis_values() -> dict:
    """(span_ft, study, level, quantity) -> the thesis's value in Tables 5.3-5.10."""
    return {(span, tab["study"], level, tab["quantity"]): thesis_number(v)
            for tab in THESIS_CH5.values() for span, cells in tab["cells"].items()
            for level, (v, _) in zip(tab["levels"], cells)}


#: (column suffix, case_statistics column) of our values beside the thesis's tables
_DEFLECTION_TABLE_COLUMNS = (("max_deflection_in", "max_deflection_mean_in"),
                             ("change_pct", "deflection_change_pct"),
                             ("change_ci95_low", "deflection_change_ci95_low"),
                             ("change_ci95_high", "deflection_change_ci95_high"))
_ACCEL_TABLE_COLUMNS = (("single_in_s2", "accel_single_in_s2"),
                        ("single_change_pct", "accel_single_change_pct"),
                        ("mean_in_s2", "accel_mean_in_s2"),
                        ("mean_change_pct", "accel_mean_change_pct"),
                        ("pi95_low", "accel_pi95_low"), ("pi95_high", "accel_pi95_high"))


def ch5_report(table, tables_dir, spec):
    """Write the chapter-5 tables (thesis 5.3-5.5, Tables 5.3-5.12; the book's chapter 5).

    ``ch5_sweep_summary.csv`` (one row per span and level), ``table_5_3.csv`` ..
    ``table_5_12.csv`` (the thesis's tables with ours beside them), ``ch5_variants.csv``
    (every variant: frequencies, intervals, AASHTO LRFD, Wright-Walker, comfort criteria),
    ``ch5_thesis_coverage.csv``, ``ch5_conclusions.csv``, ``ch5_summary.json`` (the headline
    figures) and ``ch5_README.md``, at the tables' stated precision.

    Parameters
    ----------
    table : pandas.DataFrame
        The sweep's tidy results (:attr:`grillage_lib.sweep.SweepResult.table`).
    tables_dir : str or Path
        Where to write.
    spec : grillage_lib.sweep.SweepSpec
        The sweep's spec (its studies' design levels are the changes' baselines).

    Returns
    -------
    dict
        The headline figures written to ``ch5_summary.json``.
    """
    import pandas as pd

    tables_dir = Path(tables_dir)
    baselines = spec.baselines
    var = case_statistics(table, baselines)
    _write(var, tables_dir / "ch5_variants.csv")
    vidx = {(r.span_ft, r.study, r.level): r for r in var.itertuples(index=False)}
    spans = sorted({int(s) for s in var["span_ft"]})

    # the summary, one row per span and level, the thesis value of that study's table
    thesis_val = _thesis_values()
    srows = []
    for r in var.itertuples(index=False):
        srows.append({
            "span_ft": r.span_ft, "study": r.study, "level": r.level,
            "max_deflection_in": r.max_deflection_mean_in,
            "max_abs_accel_in_s2": r.accel_single_in_s2, "accel_mean_in_s2": r.accel_mean_in_s2,
            "accel_ci95_low": r.accel_pi95_low, "accel_ci95_high": r.accel_pi95_high,
            "thesis_max_deflection_in": thesis_val.get((r.span_ft, r.study, r.level,
                                                        "max_deflection_in"), float("nan")),
            "thesis_max_abs_accel_in_s2": thesis_val.get((r.span_ft, r.study, r.level,
                                                          "max_abs_accel_in_s2"), float("nan")),
        })
    summary = pd.DataFrame(srows, columns=SUMMARY_COLUMNS)
    _write(summary, tables_dir / "ch5_sweep_summary.csv")

    # the thesis's tables with ours beside them
    for num, tab in THESIS_CH5.items():
        defl = tab["quantity"] == "max_deflection_in"
        rows = []
        for i, (trow, level) in enumerate(zip(tab["rows"], tab["levels"])):
            row = {"thesis_row": trow, "level": level}
            for span in spans:
                cells = tab["cells"].get(span)
                v = vidx.get((span, tab["study"], level))
                p = f"{span}ft_"
                row[p + "thesis"] = cells[i][0] if cells else None
                row[p + "thesis_change"] = cells[i][1] if cells else None
                cols = (_DEFLECTION_TABLE_COLUMNS if defl else _ACCEL_TABLE_COLUMNS)
                for name, attr in cols:
                    row[p + name] = getattr(v, attr, np.nan) if v is not None else np.nan
            rows.append(row)
        _write(pd.DataFrame(rows), tables_dir / f"table_{num.replace('.', '_')}.csv")
    for num, tab in THESIS_CH5_AVERAGES.items():
        rows = []
        for (trow, level), (td, ta) in zip(zip(tab["rows"], tab["levels"]), tab["cells"]):
            vs = [vidx.get((s, tab["study"], level)) for s in spans]
            vs = [v for v in vs if v is not None]

            def avg(k, vs=vs):
                return float(np.mean([getattr(v, k, np.nan) for v in vs])) if vs else np.nan
            rows.append({"thesis_row": trow, "level": level,
                         "thesis_max_deflection_change": td, "thesis_max_abs_accel_change": ta,
                         "deflection_change_pct": avg("deflection_change_pct"),
                         "accel_mean_change_pct": avg("accel_mean_change_pct"),
                         "accel_single_change_pct": avg("accel_single_change_pct"),
                         "spans": len(vs)})
        _write(pd.DataFrame(rows), tables_dir / f"table_{num.replace('.', '_')}.csv")
    rows = []
    for span, ratios in THESIS_CH5_SPAN_TO_DEPTH["rows"].items():
        row = {"bridge": f"{span} FT Span"}
        for col, level, tv in zip(THESIS_CH5_SPAN_TO_DEPTH["columns"],
                                  THESIS_CH5_SPAN_TO_DEPTH["levels"], ratios):
            v = vidx.get((span, "girder_size", level))
            row[f"thesis_{col}"] = tv
            row[f"ours_{col}"] = v.span_to_depth if v else np.nan
        rows.append(row)
    _write(pd.DataFrame(rows), tables_dir / "table_5_12.csv")

    # coverage of the thesis's single-profile accelerations by our prediction intervals
    cov = summary.dropna(subset=["thesis_max_abs_accel_in_s2"]).copy()
    cov["inside"] = ((cov["thesis_max_abs_accel_in_s2"] >= cov["accel_ci95_low"])
                     & (cov["thesis_max_abs_accel_in_s2"] <= cov["accel_ci95_high"]))
    cov["side"] = np.where(cov["inside"], "inside", np.where(
        cov["thesis_max_abs_accel_in_s2"] < cov["accel_ci95_low"], "thesis below", "thesis above"))
    cov["ratio_thesis_to_mean"] = cov["thesis_max_abs_accel_in_s2"] / cov["accel_mean_in_s2"]
    bound = np.where(cov["side"] == "thesis below", cov["accel_ci95_low"], cov["accel_ci95_high"])
    cov["beyond_bound_pct"] = np.where(cov["inside"], 0.0, 100 * np.abs(
        cov["thesis_max_abs_accel_in_s2"] / bound - 1))
    reasons = []
    for r in cov.itertuples(index=False):
        if r.inside:
            reasons.append("")
            continue
        b = cov[(cov.span_ft == r.span_ft) & (cov.study == r.study)
                & (cov.level == baselines.get(r.study))]
        if len(b) and not bool(b.iloc[0]["inside"]) and b.iloc[0]["side"] == r.side:
            reasons.append(f"the whole bridge: its design level is outside on the same side "
                           f"(thesis / our mean {b.iloc[0]['ratio_thesis_to_mean']:.2f} there)")
        elif r.beyond_bound_pct < 5.0:
            reasons.append(f"marginal: {r.beyond_bound_pct:.1f} % beyond the interval")
        else:
            reasons.append(f"this level: thesis / our mean {r.ratio_thesis_to_mean:.2f}, the "
                           f"design level inside")
    cov["reason"] = reasons
    _write(cov, tables_dir / "ch5_thesis_coverage.csv")

    conc = ch5_conclusions(var, baselines)
    _write(conc, tables_dir / "ch5_conclusions.csv")

    # headline figures
    def base(span, study="deck_thickness"):
        return vidx.get((span, study, baselines.get(study)))
    head = {"sweep": spec.name, "realizations": spec.realizations, "roughness": spec.roughness,
            "bridge_files": sorted({str(f) for f in table["bridge_file"]}),
            "baseline_deflection": [], "thesis_coverage": {}, "girder_minus30_mean_change_pct":
            None, "density_max_abs_deflection_change_pct": None}
    for span in spans:
        b = base(span)
        t = thesis_val.get((span, "deck_thickness", baselines.get("deck_thickness"),
                            "max_deflection_in"))
        if b is not None and t is not None:
            head["baseline_deflection"].append({
                "span_ft": span, "ours_mean_in": b.max_deflection_mean_in, "thesis_in": t,
                "ratio": b.max_deflection_mean_in / t})
    gs = [getattr(vidx.get((s, "girder_size", "-30%")), "deflection_change_pct", np.nan)
          for s in spans if (s, "girder_size", "-30%") in vidx]
    if gs:
        head["girder_minus30_mean_change_pct"] = float(np.nanmean(gs))
    dens = var[var["study"] == "deck_density"]
    if len(dens) and "deflection_change_pct" in dens:
        head["density_max_abs_deflection_change_pct"] = float(np.nanmax(
            np.abs(dens["deflection_change_pct"])))
    if len(cov):
        head["thesis_coverage"] = {
            "variants": int(len(cov)), "inside": int(cov["inside"].sum()),
            "fraction": float(cov["inside"].mean()),
            "fraction_by_span": {str(k): float(g["inside"].mean())
                                 for k, g in cov.groupby("span_ft")},
            "outside": [f"{r.span_ft} ft {r.study} {r.level} ({r.side}: thesis "
                        f"{r.thesis_max_abs_accel_in_s2:.1f}, ours {r.accel_ci95_low:.1f}-"
                        f"{r.accel_ci95_high:.1f} in/s^2; {r.reason})"
                        for r in cov[~cov["inside"]].itertuples(index=False)]}
    write_json_atomic(tables_dir / "ch5_summary.json", head)   # floats to the tables' digits
    write_atomic(tables_dir / "ch5_README.md", CH5_README.format(spec=spec.name,
                                                                 n=spec.realizations))
    return head


CH5_README = """# Chapter-5 sweep tables (written by thesis.ch5.ch5_report, sweep `{spec}`)

Every choice behind these numbers (vehicle, lane, roughness class, measures, girder-size
reading, stiffness factors) is documented once, in `data/sweeps/ch5.toml`.  "Single profile" is
the first road seed; means and intervals are over the {n} road profiles, the same for every
level (common random numbers).  Deflections are signed (negative = down), in inches;
accelerations in in/s^2; changes in per cent of the study's design level.

| file | what |
| --- | --- |
| `ch5_sweep_summary.csv` | one row per span and level: `max_deflection_in` (mean over the profiles), `max_abs_accel_in_s2` (single profile), `accel_mean_in_s2`, `accel_ci95_low`/`high` (95 % prediction interval of a single profile: lognormal, Student t), and the thesis's values of that study's table (`thesis_*`; Tables 5.3/5.4, 5.6/5.7, 5.9/5.10 -- their design rows differ, each is kept) |
| `table_5_3.csv` ... `table_5_12.csv` | the thesis's tables, transcribed exactly (strings as printed), with ours beside them: mean deflection and its change with a paired 95 % interval; single-profile and mean accelerations, their changes and the prediction interval; averages over the bridges (5.5, 5.8, 5.11); span/depth ratios (5.12) |
| `ch5_variants.csv` | every variant: natural frequencies (f1-f3 of the grillage, f1 of the Wright-Walker beam formula), deflection and acceleration statistics (raw and 20 Hz low-passed; ISO 2631-1 Wk-weighted r.m.s. and MTVV), AASHTO LRFD live-load deflection by its own rules (all design lanes, design truck + 33 % IM, multiple presence; 25 % truck + lane) against L/800, Wright-Walker's acceleration estimate, and the placement on the comfort criteria (Table 2.2, Billing and Green, ISO 2631-1, BS 5400 -- a footbridge rule --, and the Canadian and Australian curves, which are provisional stand-ins: see grillage_lib.criteria.CANADIAN_CURVES) |
| `ch5_thesis_coverage.csv` | whether the thesis's single-profile acceleration lies in our single-profile 95 % prediction interval, on which side it falls otherwise, and why (`reason`) |
| `ch5_conclusions.csv` | each conclusion of thesis 6.2: does it hold on the thesis's numbers, on our single profile, on our means (roughness noise averaged out), with the evidence |
| `ch5_summary.json` | the headline figures: baseline deflections against Table 5.3, coverage, the -30 % girder-size change, the density effect |
| `ch5_girder_size_readings.csv` | (written by chapter 5's notebook, `thesis.fits.girder_size_readings`) how each reading of "girder size" reproduces Table 5.11's mean deflection changes, and the exponent the sweep uses |
"""


def ch5_conclusions(var, baselines):
    """Whether each of the thesis's conclusions (6.2) holds.

    On the thesis's own numbers, on our single profile, and on our means over the profiles
    (roughness noise averaged out, the changes judged by their paired 95 % intervals).

    Parameters
    ----------
    var : pandas.DataFrame
        The per-case statistics (:func:`grillage_lib.sweep.case_statistics`).
    baselines : dict
        Study name -> the label of its design level.

    Returns
    -------
    pandas.DataFrame
        One row per conclusion: ``conclusion``, ``text``, ``holds_thesis_numbers``,
        ``holds_ours_single_profile``, ``holds_ours_mean`` (True, False or None where the
        conclusion is not a sweep result) and ``evidence``.
    """
    import pandas as pd
    from scipy.stats import spearmanr
    vidx = {(r.span_ft, r.study, r.level): r for r in var.itertuples(index=False)}
    spans = sorted({int(s) for s in var["span_ft"]})
    tv = _thesis_values()
    top = {"deck_thickness": "12 in", "deck_density": "205 lb/ft^3", "girder_size": "+30%"}
    step = {"deck_thickness": "10 in", "deck_density": "165 lb/ft^3", "girder_size": "+10%"}
    rows = []

    def add(i, thesis, single, mean, evidence):
        rows.append({"conclusion": i, "text": THESIS_CONCLUSIONS[i - 1],
                     "holds_thesis_numbers": thesis, "holds_ours_single_profile": single,
                     "holds_ours_mean": mean, "evidence": evidence})

    def fmt_ok(flags):
        flags = [f for f in flags if f is not None]
        return (all(flags), f"{sum(flags)}/{len(flags)}") if flags else (None, "0/0")

    add(1, None, None, None, "not a sweep result: see the verification and calibration chapters")

    # 2: acceleration falls from the baseline to the top level of each study
    t_ok, s_ok, m_ok, sig_ok, ev = [], [], [], [], []
    for study, lv in top.items():
        b = baselines.get(study)
        for span in spans:
            v, v0 = vidx.get((span, study, lv)), vidx.get((span, study, b))
            if v is None or v0 is None:
                continue
            ta, ta0 = tv.get((span, study, lv, "max_abs_accel_in_s2")), tv.get(
                (span, study, b, "max_abs_accel_in_s2"))
            t_ok.append(None if ta is None else bool(ta < ta0))
            s_ok.append(bool(v.accel_single_in_s2 < v0.accel_single_in_s2))
            m_ok.append(bool(v.accel_mean_in_s2 < v0.accel_mean_in_s2))
            sig_ok.append(bool(getattr(v, "accel_change_ci95_high", np.nan) < 0))
        ev.append(study)
    a, an = fmt_ok(t_ok)
    s, sn = fmt_ok(s_ok)
    m, mn = fmt_ok(m_ok)
    add(2, a, s, m, f"acceleration lower at the top level than the design (12 in, 205 lb/ft^3, "
        f"+30 %), all studies x spans: thesis {an}, ours single profile {sn}, ours mean {mn} "
        f"(paired 95 % interval below zero in {sum(sig_ok)}/{len(sig_ok)})")

    # 3: +10 % girder beats +1 in deck and +20 lb/ft^3 on deflection: on the average over the
    # bridges (the thesis's own argument, Tables 5.5, 5.8, 5.11) and span by span
    t3, s3, m3, tav, sav, mav = [], [], [], {}, {}, {}
    for span in spans:
        cs = {st: vidx.get((span, st, lv)) for st, lv in step.items()}
        cb = {st: vidx.get((span, st, baselines.get(st))) for st in step}
        if all(cs.values()) and all(cb.values()):
            ch = {st: getattr(c, "deflection_change_pct", np.nan) for st, c in cs.items()}
            chs = {st: 100 * (cs[st].max_deflection_single_in / cb[st].max_deflection_single_in
                              - 1) for st in step}
            m3.append(bool(ch["girder_size"] < min(ch["deck_thickness"], ch["deck_density"])))
            s3.append(bool(chs["girder_size"] < min(chs["deck_thickness"], chs["deck_density"])))
            for st in step:
                mav.setdefault(st, []).append(ch[st])
                sav.setdefault(st, []).append(chs[st])
        tch = {st: tv.get((span, st, lv, "max_deflection_in")) for st, lv in step.items()}
        tb = {st: tv.get((span, st, baselines.get(st), "max_deflection_in")) for st in step}
        if all(x is not None for x in list(tch.values()) + list(tb.values())):
            rel = {st: 100 * (tch[st] / tb[st] - 1) for st in step}
            t3.append(bool(rel["girder_size"] < min(rel["deck_thickness"], rel["deck_density"])))
            for st in step:
                tav.setdefault(st, []).append(rel[st])

    def avg_ok(av):
        if len(av) < 3:
            return None, "n/a"
        m = {st: float(np.mean(v)) for st, v in av.items()}
        return (bool(m["girder_size"] < min(m["deck_thickness"], m["deck_density"])),
                f"{m['girder_size']:+.1f} / {m['deck_thickness']:+.1f} / "
                f"{m['deck_density']:+.1f} %")
    (ta3, tt3), (sa3, st3), (ma3, mt3) = avg_ok(tav), avg_ok(sav), avg_ok(mav)
    add(3, ta3, sa3, ma3, f"average deflection change over the bridges, +10 % girder / +1 in deck "
        f"/ +20 lb/ft^3: thesis {tt3}, ours single profile {st3}, ours mean {mt3}; span by span "
        f"the girder wins in thesis {fmt_ok(t3)[1]}, ours single {fmt_ok(s3)[1]}, ours mean "
        f"{fmt_ok(m3)[1]}")

    # 4: density has virtually no effect on deflection (|change| < 5 %), on the average over the
    # bridges (Table 5.8's basis) and span by span
    d_s, ci, per_t, per_m = [], [], {}, {}
    for lv in ("165 lb/ft^3", "185 lb/ft^3", "205 lb/ft^3"):
        for span in spans:
            v = vidx.get((span, "deck_density", lv))
            v0 = vidx.get((span, "deck_density", baselines.get("deck_density")))
            t = tv.get((span, "deck_density", lv, "max_deflection_in"))
            t0 = tv.get((span, "deck_density", baselines.get("deck_density"), "max_deflection_in"))
            if t is not None and t0 is not None:
                per_t.setdefault(lv, []).append(100 * (t / t0 - 1))
            if v is not None and v0 is not None and hasattr(v, "deflection_change_pct"):
                per_m.setdefault(lv, []).append(v.deflection_change_pct)
                d_s.append(abs(100 * (v.max_deflection_single_in / v0.max_deflection_single_in
                                      - 1)))
                ci.append(max(abs(v.deflection_change_ci95_low),
                              abs(v.deflection_change_ci95_high)))
    avg_t = max((abs(np.mean(x)) for x in per_t.values()), default=float("nan"))
    avg_m = max((abs(np.mean(x)) for x in per_m.values()), default=float("nan"))
    max_t = max((abs(y) for x in per_t.values() for y in x), default=float("nan"))
    max_m = max((abs(y) for x in per_m.values() for y in x), default=float("nan"))
    worst = ""
    if per_m:
        lv_w, i_w = max(((lv, i) for lv, x in per_m.items() for i in range(len(x))),
                        key=lambda p: abs(per_m[p[0]][p[1]]))
        worst = f" (largest: {spans[i_w]} ft at {lv_w}, {per_m[lv_w][i_w]:+.1f} %)"
    add(4, bool(avg_t < 5) if per_t else None,
        bool(max(d_s) < 5) if d_s else None, bool(avg_m < 5) if per_m else None,
        f"|average deflection change over the bridges| at the worst density level: thesis "
        f"{avg_t:.2f} %, ours mean {avg_m:.2f} %; span by span at most: thesis {max_t:.2f} %, "
        f"ours mean {max_m:.2f} %{worst}, single profile {max(d_s) if d_s else float('nan'):.2f} "
        f"%; under 5 % counts as virtually none")

    # 5: high acceleration + low deflection not unpleasant: the 29 ft bridge on the comfort
    # criteria (raw peak vs ISO-weighted r.m.s. and the 20 Hz low-passed peak)
    v = vidx.get((29, "deck_thickness", baselines.get("deck_thickness")))
    if v is not None:
        ok = v.iso2631_comfort in ("not uncomfortable", "a little uncomfortable")
        add(5, None, None, bool(ok),
            f"29 ft as designed: raw peak {v.accel_mean_in_s2:.0f} in/s^2 (Table 2.2: "
            f"'{v.table_2_2_response}') at f1 = {v.f1_hz:.1f} Hz, but 20 Hz low-passed peak "
            f"{v.accel_lp_mean_in_s2:.0f} in/s^2 ('{v.table_2_2_response_lp}') and ISO 2631-1 "
            f"Wk-weighted r.m.s. {v.aw_rms_mean_m_s2:.2f} m/s^2 ('{v.iso2631_comfort}'); the "
            f"perception claim itself is the inspectors' (Table 5.2), not a model result")
    # 6: as designed under 100 in/s^2 except the 29 ft
    t6, s6, m6, ev6 = [], [], [], []
    for span in spans:
        v = vidx.get((span, "deck_thickness", baselines.get("deck_thickness")))
        t = tv.get((span, "deck_thickness", baselines.get("deck_thickness"), "max_abs_accel_in_s2"))
        want = span == 29
        if t is not None:
            t6.append(bool((t > 100) == want))
        if v is not None:
            s6.append(bool((v.accel_single_in_s2 > 100) == want))
            m6.append(bool((v.accel_mean_in_s2 > 100) == want))
            ev6.append(f"{span} ft {v.accel_mean_in_s2:.0f} [{v.accel_pi95_low:.0f}-"
                       f"{v.accel_pi95_high:.0f}]")
    add(6, all(t6) if t6 else None, all(s6) if s6 else None, all(m6) if m6 else None,
        "baseline mean [single-profile 95 % interval] in/s^2: " + ", ".join(ev6))
    add(7, None, None, None, "not a model result (traffic and site data)")
    # 8: span vs acceleration correlation; L/800 and L/D
    acc = [(span, vidx[(span, "deck_thickness", baselines.get("deck_thickness"))])
           for span in spans if (span, "deck_thickness", baselines.get("deck_thickness")) in vidx]
    if len(acc) >= 3:
        rho_m = spearmanr([s for s, _ in acc], [v.accel_mean_in_s2 for _, v in acc])[0]
        ta = [tv.get((s, "deck_thickness", baselines.get("deck_thickness"),
                      "max_abs_accel_in_s2")) for s, _ in acc]
        rho_t = spearmanr([s for s, _ in acc], ta)[0]
        passes = [f"{s} ft L/800 {'passes' if v.passes_l800 else 'fails'} "
                  f"({v.lrfd_over_l800:.2f}), L/D {v.span_to_depth:.1f}" for s, v in acc]
        rho_s = spearmanr([s for s, _ in acc], [v.accel_single_in_s2 for _, v in acc])[0]
        strong = lambda r: bool(abs(round(float(r), 6)) >= 0.8)  # noqa: E731
        add(8, not strong(rho_t), not strong(rho_s), not strong(rho_m),
            f"(second sentence) Spearman rank correlation of span with the baseline "
            f"acceleration: thesis {rho_t:.2f}, ours single profile {rho_s:.2f}, ours mean "
            f"{rho_m:.2f} (|rho| >= 0.8 counted as strong; 5 bridges). First sentence, AASHTO "
            f"LRFD live-load deflection / (L/800) by its own rules and span/depth: "
            + "; ".join(passes))
    return pd.DataFrame(rows)


def roughness_class_scores(table, study: str = "roughness"):
    """How well each roughness class reproduces the thesis's baseline accelerations (Table 5.4).

    Per class, the median over the profiles of the peak acceleration over the thesis's value,
    per span, and the sum over the spans of the squared log ratios (``score``, smaller is
    better; ``chosen`` marks the smallest). This is how ch5.toml's class was chosen -- once,
    from the design bridges only.

    Parameters
    ----------
    table : pandas.DataFrame
        A sweep's tidy results with a roughness study.
    study : str, optional
        The roughness study's name.

    Returns
    -------
    pandas.DataFrame
        One row per class: ``roughness``, ``<span>ft_median_over_thesis``, ``score``,
        ``chosen``.
    """
    import pandas as pd
    base = {span: thesis_number(cells[0][0])
            for span, cells in THESIS_CH5["5.4"]["cells"].items()}
    d = table[table["study"] == study]
    rows = []
    for cls, g in d.groupby("level", sort=True):
        row = {"roughness": cls}
        logs = []
        for span, t in base.items():
            x = g[g["span_ft"] == span]["max_abs_accel_in_s2"]
            if len(x):
                r = float(x.median()) / t
                row[f"{span}ft_median_over_thesis"] = r
                logs.append(math.log(r))
        row["score"] = float(np.sum(np.square(logs))) if logs else float("nan")
        rows.append(row)
    out = pd.DataFrame(rows)
    if len(out):
        out["chosen"] = out["score"] == out["score"].min()
    return out


def ch5_beyond_report(table, tables_dir, spec):
    """Write the studies beyond the thesis (the book's chapter 5, "beyond the thesis").

    ``ch5_speed_study.csv``, ``ch5_roughness_study.csv``, ``ch5_density_modulus_study.csv``
    (one row per span and level), ``ch5_roughness_choice.csv`` (:func:`roughness_class_scores`)
    and ``ch5_beyond_variants.csv``.

    Parameters
    ----------
    table : pandas.DataFrame
        The sweep's tidy results.
    tables_dir : str or Path
        Where to write.
    spec : grillage_lib.sweep.SweepSpec
        The sweep's spec.

    Returns
    -------
    pandas.DataFrame
        The per-case statistics written to ``ch5_beyond_variants.csv``.
    """
    baselines = spec.baselines
    var = case_statistics(table, baselines)
    cols = ["span_ft", "study", "level", "n", "f1_hz", "max_deflection_mean_in",
            "max_deflection_ci95_low", "max_deflection_ci95_high", "deflection_change_pct",
            "deflection_change_ci95_low", "deflection_change_ci95_high", "accel_single_in_s2",
            "accel_mean_in_s2", "accel_mean_ci95_low", "accel_mean_ci95_high", "accel_pi95_low",
            "accel_pi95_high", "accel_mean_change_pct", "accel_change_ci95_low",
            "accel_change_ci95_high", "accel_lp_mean_in_s2", "aw_rms_mean_m_s2",
            "mtvv_mean_m_s2", "iso2631_comfort", "table_2_2_response",
            "wright_walker_accel_in_s2", "static_deflection_in", "lost_contact_runs"]
    scores = roughness_class_scores(table)
    if len(scores):
        _write(scores, Path(tables_dir) / "ch5_roughness_choice.csv")
    names = {"speed": "ch5_speed_study.csv", "roughness": "ch5_roughness_study.csv",
             "deck_density_aashto": "ch5_density_modulus_study.csv"}
    for study, fname in names.items():
        d = var[var["study"] == study]
        if len(d):
            _write(d[[c for c in cols if c in d.columns]], Path(tables_dir) / fname)
    _write(var, Path(tables_dir) / "ch5_beyond_variants.csv")
    return var
