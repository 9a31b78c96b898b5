# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Chapter 4: the I-287 load test and the calibrated model
#
# The thesis instrumented the I-287 NB bridge over US 202-206 (NJDOT 1815-154) in October 2018
# (4.3), ran a test truck along three paths at 20-40 mph (4.5), and calibrated its grillage on
# one run: path 3 at 20 mph, girder B11 (4.8-4.9). This chapter prints the test's tables
# (4.1-4.3), draws the model's grid as the thesis tabulates it (Figures 4.16, 4.17), reads the
# recordings (`data/field_i287/`, the recordings layout of the user guide), puts the model
# against them before and after calibration (Figures 4.18, 4.19), compares every published
# value, and runs the diagnosis that names what the model leaves out, with its proof on
# cases whose answer is sealed away from it.
#
# The load test's time histories are not published: `data/field_i287/` holds records
# **reconstructed** by a field model that keeps every published value (sensor ids, runs, the
# peaks of Table 4.3, the 66 microstrain peak); its README says how. Figures 4.1-4.7 and 4.13
# are plans, details and photographs, and Figures 4.8, 4.14 and 4.15 drawings: all lost in
# the text, so not reproduced (their content is reconstructed in the data files; see the
# appendix).
#
# **Rerunning it:** `make ch4`, or e.g. `make ch4 PARAMS="-p calibration_runs '[\"1_7\",\"1_8\"]'"`.

# %% tags=["parameters"]
results_dir = "results"          # tables/ and figures/ go here (relative to the repository root)
quick = False                    # True: small parameters (CI)
bridge_file = "data/bridges/i287_span_092ft.toml"
field_dir = "data/field_i287"    # the recordings folder
calibration_runs = ["1_7"]       # thesis 4.8 item 4: path 3 (B11) at 20 mph
heldout_runs = ["1_8"]           # path 3 at 40 mph, not used to fit
calibration_dt_s = 0.002         # time step of the calibration's runs (thesis.calibration: 2 ms)
diagnosis_bridge_file = "data/bridges/i287_span_092ft_calibrated.toml"   # the model diagnosed
benchmark_dir = "results/benchmark_cases"   # diagnosis cases with sealed answers (truth.json),
                                 # made here when missing; data/benchmark_cases/ holds the six below
# concealed cases diagnosed here (generated when missing; "all" for the 32 of
# generators/benchmark_cases.py, as `python benchmarks/diagnosis_cases.py` does)
benchmark_cases = ["case_07", "case_08", "case_20", "case_28", "case_30", "case_32"]
# the independent set's null cases (generators/independent_truth.py: a shell deck on beam girders
# in OpenSees, another model form than the grillage), committed: a bridge whose only difference
# from the engineer's model is the model form itself
independent_cases = ["ind_32", "ind_33", "ind_34"]
independent_dir = "data/independent_truth/committed/cases"
diagnose_field = True            # diagnose the I-287 recordings (about 4 min)
jobs = 2                         # cases generated and diagnosed in parallel

# %%
if quick:
    benchmark_cases = []         # the diagnosis takes minutes per case: full build only
    independent_cases = []
    diagnose_field = False
    calibration_dt_s = 0.004     # half the runs' steps: the quick book only has to run

# %% [markdown]
# Set-up: the repository root, the output folders, writers that replace a file only when its
# content changes, and a note for parts whose library module has not landed yet.

# %% tags=["hide-input"]
import importlib.util
import io
import json
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from IPython.display import Markdown, display

from thesis import TABLES_DIR, ResultsFolder

results = ResultsFolder(results_dir)   # tables/ and figures/, written only when changed
ROOT, OUT, TABLES, FIGURES = results.root, results.out, results.tables, results.figures
save_table, save_figure = results.save_table, results.save_figure
THESIS = TABLES_DIR                     # the thesis's transcribed tables (thesis/tables/)
ResultsFolder.book_style()


def have(module):
    return importlib.util.find_spec(module) is not None


def pending(what, needs):
    display(Markdown(f"> **Pending.** {what} needs {needs}, which is not in this build yet; "
                     "this section fills in when it lands (no result is shown in its place)."))


HAVE_FIELD = (ROOT / field_dir / "runs.csv").exists() and (ROOT / field_dir / "sensors.csv").exists()
if HAVE_FIELD:
    from grillage_lib.files.bridge_file import load_bridge as _lb
    from grillage_lib.files.recordings import load_recordings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # missing samples are warnings, by design
        rec = load_recordings(ROOT / field_dir, bridge=_lb(ROOT / bridge_file))
t_start = time.perf_counter()

# %% [markdown]
# ## 4.3 Sensors: Table 4.1
#
# Eight long-term and twenty short-term sensors (thesis Table 4.1, transcribed in
# `thesis/tables/`). Where the recordings folder is present, its `sensors.csv` is
# checked to carry every id of the table.

# %%
t41 = pd.read_csv(THESIS / "table_4_1.csv")
save_table(t41, "table_4_1")
if HAVE_FIELD:
    ids = set(rec.sensors)
    missing = [s for s in t41["sensor_id"] if not s.startswith("(") and s not in ids]
    display(Markdown(f"`{field_dir}/sensors.csv`: {len(ids)} sensors; Table 4.1 ids missing "
                     f"from it: {', '.join(missing) if missing else 'none'}."))
display(Markdown("**Table 4.1: identification of sensors** (thesis)"))
t41

# %% [markdown]
# ## 4.5 Diagnostic testing: Table 4.2
#
# The field notes of the ten runs (thesis Table 4.2). The test truck ran paths 1-3 at 20-40
# mph; lateral positions were not recorded (thesis 4.8 item 1).

# %%
t42 = pd.read_csv(THESIS / "table_4_2.csv", dtype=str)
save_table(t42, "table_4_2")
if HAVE_FIELD:
    display(Markdown(f"`{field_dir}/runs.csv` lists runs {', '.join(rec.runs)}."))
display(Markdown("**Table 4.2: field notes, paths 1 to 3** (thesis)"))
t42

# %% [markdown]
# ## 4.7 The I-287 grillage: Figures 4.16 and 4.17
#
# The thesis tabulates its grid (after Figure 4.17): 9 girder lines, 29 cross-sections with
# elements of 9 x 53 in, 10 x 15 in, 8 x 53 in and 53.5 in, the line spacings 84, 84, then
# 99 in six times, and a node numbering that runs across the girders at each cross-section.
# The bridge file reproduces it; here it is drawn with the thesis's node numbers (4.16) and
# its element lengths and spacings (4.17).

# %%
from grillage_lib.assembly import assemble
from grillage_lib.files.bridge_file import load_bridge
from grillage_lib.units import FT, IN, KIP, MPH

bridge = load_bridge(ROOT / bridge_file)
model = assemble(bridge)
g = model.grid
fig, ax = plt.subplots(figsize=(12, 4.2))
for (n1, n2), kind in zip(g.mem_nodes, g.mem_kind):
    p = g.node_xy[[n1, n2]] / IN
    ax.plot(p[:, 0], p[:, 1], "-", color="C0" if kind == 0 else "C1", lw=1.2 if kind == 0 else 0.5)
for n, (x, y) in enumerate(g.node_xy / IN):
    ax.annotate(str(n + 1), (x, y), fontsize=4.5, ha="center", va="bottom", xytext=(0, 1.5),
                textcoords="offset points")
for k, gl in enumerate(bridge.girders):
    ax.annotate(gl.name, (-30, gl.y_m / IN), fontsize=8, ha="right", va="center")
ax.set(xlabel="x (in)", ylabel="y (in)", xlim=(-80, bridge.span_m / IN + 20),
       title="Figure 4.16: I-287 grillage grid and node numbers (thesis numbering, 1-based)")
save_figure(fig, "fig_4_16")

fig, ax = plt.subplots(figsize=(12, 3.6))
s_in = g.s_m / IN
for k, gl in enumerate(bridge.girders):
    ax.plot([0, bridge.span_m / IN], [gl.y_m / IN] * 2, "C0", lw=1)
for x in s_in:
    ax.plot([x, x], [g.y_m[0] / IN, g.y_m[-1] / IN], "C1", lw=0.5)
for a, b in zip(s_in[:-1], s_in[1:]):
    ax.annotate(f"{b - a:g}", ((a + b) / 2, g.y_m[-1] / IN + 12), fontsize=5.5, ha="center", rotation=90)
for a, b in zip(g.y_m[:-1] / IN, g.y_m[1:] / IN):
    ax.annotate(f"{b - a:g} in", (bridge.span_m / IN + 15, (a + b) / 2), fontsize=7, va="center")
ax.set(xlabel="x (in)", ylabel="y (in)", xlim=(-20, bridge.span_m / IN + 90),
       ylim=(-20, g.y_m[-1] / IN + 60),
       title="Figure 4.17: I-287 grid properties: element lengths (top, in) and girder spacings (right)")
save_figure(fig, "fig_4_17")
grid_tab = pd.DataFrame({"element_lengths_in": [", ".join(f"{v:g}" for v in np.diff(s_in))],
                         "spacings_in": [", ".join(f"{v:g}" for v in np.diff(g.y_m / IN))],
                         "span_in": [bridge.span_m / IN], "nodes": [g.n_nodes],
                         "girder_members": [int((g.mem_kind == 0).sum())],
                         "transverse_members": [int((g.mem_kind == 1).sum())]})
save_table(grid_tab, "table_4_grid")
grid_tab

# %% [markdown]
# ## 4.4 The test truck
#
# Figure 4.8 (the truck's drawing) is lost; the thesis says only that its rear tandem had to be
# split into two axles 0.1 in apart for the program. The reconstructed truck
# (`data/vehicles/i287_test_truck.toml`, reasons in the appendix):

# %%
from grillage_lib.files.vehicle_file import load_vehicle

truck = load_vehicle(ROOT / "data/vehicles/i287_test_truck.toml")
axles = pd.DataFrame({"x_ft": truck.wheel_x_m / FT, "y_ft": truck.wheel_y_m / FT,
                      "wheel_load_kip": truck.wheel_static_n / KIP})
fig, ax = plt.subplots(figsize=(6, 2.4))
ax.scatter(axles["x_ft"], axles["y_ft"], s=axles["wheel_load_kip"] * 12, color="k")
for _, r in axles.iterrows():
    ax.annotate(f"{r['wheel_load_kip']:.1f}", (r["x_ft"], r["y_ft"]), xytext=(4, 4),
                textcoords="offset points", fontsize=7)
ax.set(xlabel="distance behind the front axle (ft)", ylabel="y (ft)", ylim=(-5, 5),
       title=f"{truck.name}: wheel loads (kip), total {truck.total_load_n / KIP:.0f} kip (reconstructed)")
save_figure(fig, "fig_4_test_truck")

# %% [markdown]
# ## 4.5 The recordings: Figures 4.10-4.12 and Table 4.3
#
# Typical records as the thesis shows them: strain at the sagging fascia girder B8 (path 1;
# the thesis reports 66 microstrain at B3231 and B3678), acceleration at B8 (A3008) and its
# neighbour B9 (A2125), and the laser (LDV) deflection of run 1_9 (the thesis reports 2.1 in,
# which its own strains contradict; see the field README). Table 4.3 compares the short- and
# long-term strain gauges; the recordings' peaks are put beside the thesis's.

# %%
if HAVE_FIELD:
    kinds = {sid: sn.kind for sid, sn in rec.sensors.items()}

    def zeroed(df, sid):
        """A channel with its zero (the median of the record's first 5 %, before the truck) removed."""
        x = df[sid]
        return x - x.iloc[: max(20, len(x) // 20)].median()

    def plot_record(run_id, ids, ylabel, title, name):
        df = rec.record(run_id)
        fig, ax = plt.subplots(figsize=(8, 2.8))
        for sid in ids:
            if sid in df:
                ax.plot(df["time_s"], zeroed(df, sid), lw=0.7, label=sid)
        ax.set(xlabel="time since the acquisition started (s)", ylabel=ylabel, title=f"{title} (run {run_id})")
        ax.legend(fontsize=8)
        save_figure(fig, name)

    path1 = [r for r, run in rec.runs.items() if r in ("1_1", "1_2", "1_3", "1_4", "1_9", "1_10")]
    peak_b3231 = {r: zeroed(rec.record(r), "B3231").abs().max() for r in path1}
    r_max = max(peak_b3231, key=peak_b3231.get)
    plot_record(r_max, ["B3231", "B3678", "B1002"], "strain (microstrain)",
                "Figure 4.10: strain at the sagging girder B8, path 1", "fig_4_10")
    plot_record(r_max, ["A3008", "A2125"], "acceleration (in/s$^2$)",
                "Figure 4.11: acceleration at B8 (A3008) and B9 (A2125)", "fig_4_11")
    disp = [sid for sid, k in kinds.items() if k == "disp"]
    if "1_9" in rec.runs and disp:
        plot_record("1_9", disp, "deflection (in)", "Figure 4.12: LDV deflection", "fig_4_12")

    # every published value beside the recordings
    lines = (ROOT / field_dir / "published_values.csv").read_text().splitlines(keepends=True)
    pub = pd.read_csv(io.StringIO("".join(ln for ln in lines if not ln.startswith("#"))),
                      dtype={"run": str, "path": str})
    rows = []
    for _, r in pub.iterrows():
        rec_val = np.nan
        if isinstance(r["sensor"], str) and r["sensor"] in rec.sensors:
            if isinstance(r["run"], str) and r["run"] in rec.runs:
                runs_ = [r["run"]]
            else:                                  # the path's runs, where no run is named
                runs_ = [k for k, v in rec.runs.items() if v.extra.get("path") == r["path"]]
            vals = [zeroed(rec.record(k), r["sensor"]).abs().max() for k in runs_
                    if r["sensor"] in rec.record(k)]
            rec_val = max(vals) if vals else np.nan
        rows.append({"value_id": r["value_id"], "quantity": r["quantity"], "run": r["run"],
                     "sensor": r["sensor"], "published": r["value"], "units": r["units"],
                     "recorded": rec_val, "source": r["source"]})
    pubc = pd.DataFrame(rows)
    pubc["difference"] = pubc["recorded"] - pubc["published"]
    save_table(pubc, "table_4_published")
    t43c = pubc[pubc.value_id.str.startswith("t43_")].copy()
    save_table(t43c, "table_4_3")
    display(Markdown("**Table 4.3: long-term vs short-term strain gauges** (thesis), with the "
                     "recordings' peaks (zero taken before the truck arrives)"))
    display(t43c)
    display(Markdown("Every value the thesis publishes about the test, and the recordings' "
                     "counterpart (a peak over the run, or over the path's runs where the thesis "
                     "names none):"))
    display(pubc)
else:
    save_table(pd.read_csv(THESIS / "table_4_3.csv"), "table_4_3")
    pending("Reading the load-test recordings (Figures 4.10-4.12, the recorded side of Table 4.3)",
            f"the recordings folder `{field_dir}/`")
    display(pd.read_csv(THESIS / "table_4_3.csv"))

# %% [markdown]
# ## 4.8-4.9 Calibration: Figures 4.18 and 4.19
#
# The thesis's model assumptions (4.8): truck at the centre of each lane, barriers' mass and
# stiffness added to the fascia girders, the overlay composite with the deck, full composite
# action, 2 % damping, a random road; calibration on path 3, girder B11, 20 mph. Here the
# calibration (`thesis.calibration`) fits the model to the runs `calibration_runs` and is
# judged on `heldout_runs` it did not see; Figure 4.18 is the strain at B11 (B2054) against
# the recording, Figure 4.19 the calibrated model's strain, deflection, velocity and
# acceleration.

# %%
if have("thesis.calibration") and HAVE_FIELD:
    from thesis import calibration as CAL

    settings = CAL.Settings(run=calibration_runs[0], dt_s=calibration_dt_s)
    result = CAL.calibrate(rec, base=bridge, settings=settings)
    paths = CAL.write_tables(TABLES, result=result, recordings=rec)
    comp = pd.read_csv(paths["table_4_3_comparison"])
    display(Markdown("```text\n" + CAL.report(result, comp) + "\n```"))
    f = result.fit
    fig, ax = plt.subplots(figsize=(8, 3))
    ax.plot(f["time_s"], f["record"], "k", lw=0.8, label=f"recorded {settings.sensor}")
    ax.plot(f["time_s"], f["model_before"], "C1--", lw=1, label="model, before calibration")
    ax.plot(f["time_s"], f["model_after"], "C0", lw=1.2, label=f"model, calibrated (alpha = {result.alpha:.3f})")
    ax.set(xlabel="record time (s)", ylabel="strain (microstrain)",
           title=f"Figure 4.18: experimental vs model strain, {settings.sensor} (B11), run {settings.run}")
    ax.legend(fontsize=8)
    save_figure(fig, "fig_4_18")
    # Figure 4.19: the calibrated model's responses at B11 midspan in the same run
    from grillage_lib.dynamics import sensor_outputs, simulate

    cmodel = assemble(result.bridge)
    k11 = bridge.girder_index("B11")
    xm, y11, z_na = bridge.span_m / 2, bridge.girders[k11].y_m, bridge.girders[k11].z_na_m
    outs = sensor_outputs(cmodel, [("w", "disp", k11, xm, y11, 0.0), ("eps", "strain", k11, xm, y11, 0.0)])
    run = rec.runs[settings.run]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rr = simulate(cmodel, rec.vehicles[run.vehicle], run.speed_m_s, lane_offset_m=CAL.lane_y(rec, settings.run, bridge),
                      road=settings.roughness, seed=settings.seed, dt_s=settings.dt_s,
                      approach_m=settings.approach_m, outputs=outs, direction=run.direction)
    E = bridge.girders[k11].E_pa
    panels = [("bottom-flange stress (ksi)", rr.disp["eps"] * E / 6.894757e6),
              ("deflection (in)", rr.disp["w"] / IN), ("velocity (in/s)", rr.vel["w"] / IN),
              ("acceleration (in/s$^2$)", rr.acc["w"] / IN)]
    fig, axs = plt.subplots(2, 2, figsize=(10, 5), sharex=True)
    for ax, (lab, y) in zip(axs.ravel(), panels):
        ax.plot(rr.time_s, y, lw=0.8)
        ax.set(ylabel=lab)
    for ax in axs[1]:
        ax.set(xlabel="time (s)")
    fig.suptitle(f"Figure 4.19: calibrated model at B11 midspan, run {settings.run} ({run.speed_m_s / MPH:.0f} mph)")
    fig.tight_layout()
    save_figure(fig, "fig_4_19")
    display(Markdown("**Every published value against the recordings and the model**, before and "
                     "after calibration (`table_4_3_comparison.csv`):"))
    display(comp)
    pred = pd.read_csv(paths["table_4_prediction_runs"])
    display(Markdown(f"The calibrated model predicts every run and sensor (`table_4_prediction_runs.csv`, "
                     f"{len(pred)} rows); the held-out runs {', '.join(heldout_runs)}:"))
    display(pred[pred["run"].astype(str).isin(heldout_runs)])
else:
    pending("The calibration (Figures 4.18, 4.19, the comparison with every published value)",
            "`thesis.calibration` and the recordings in `data/field_i287/`")

# %% [markdown]
# ## Diagnosis: what the model leaves out
#
# `grillage diagnose BRIDGE RECORDINGS` (user guide) locates where model and recordings
# disagree and names the physics responsible from a library of mechanisms (bearing restraint,
# barrier participation, composite loss, girder damage, added mass, ...). On the I-287
# recordings it runs against the calibrated thesis-style model (`diagnosis_bridge_file`): the
# model an engineer has after section 4.8's calibration, which absorbs the global stiffness
# into one factor and leaves the rest unexplained. The reconstructed field records hide six
# mechanisms at once (their README); with that many, the honest verdict may be `unexplained`
# with a partial explanation, which is scored below against the sealed answer.

# %%
def truth_rows(truth, found):
    """Each concealed mechanism against what the diagnosis reported (named or partial)."""
    got = {m["id"]: m for m in found}
    rows = []
    for m in truth.get("mechanisms", []):
        g = got.get(m["id"])
        for name, tv in m["parameters"].items():
            tvv = tv["value"] if isinstance(tv, dict) else tv
            gv = None if g is None else g["parameters"].get(name)
            rows.append({"mechanism": m["id"], "parameter": name, "truth": tvv,
                         "found": gv if g is not None else "not found"})
    for mid in sorted(set(got) - {m["id"] for m in truth.get("mechanisms", [])}):
        rows.append({"mechanism": mid, "parameter": "", "truth": "not present", "found": "named"})
    # numbers stay floats, so that the table writer rounds them to the book's digits
    return pd.DataFrame(rows).map(lambda v: v if v is None or isinstance(v, float) else str(v))


if have("grillage_lib.diagnosis") and HAVE_FIELD and diagnose_field:
    from grillage_lib.diagnosis import diagnose

    diag = diagnose(ROOT / diagnosis_bridge_file, ROOT / field_dir)
    rep = diag.report()
    display(Markdown("```text\n" + diag.text() + "\n```"))
    # faults of the recording itself, found before the physics (spikes, dropouts, clipping,
    # dead channels, reversed polarity, swapped labels): reported, never mechanisms
    dq = pd.DataFrame(rep.get("data_quality", []),
                      columns=["sensor", "run", "kind", "window_s", "action", "note"])
    save_table(dq, "table_4_data_quality")
    display(Markdown(f"Faults of the recording found before the physics (`data_quality`, "
                     f"`table_4_data_quality.csv`): {len(dq) or 'none'}."))
    found = rep.get("mechanisms", []) or rep.get("partial_explanation", [])
    mech = pd.DataFrame([{"id": m["id"], "named": bool(rep.get("mechanisms")),
                          **{f"p_{k}": v for k, v in m.get("parameters", {}).items()}} for m in found])
    save_table(mech if len(mech) else pd.DataFrame({"id": []}), "table_4_diagnosis_mechanisms")
    fitrows = [{"set": k, "when": w, **rep["fit"][k][w]} for k in ("calibration", "heldout")
               for w in ("before", "after") if k in rep.get("fit", {})]
    fit = save_table(pd.DataFrame(fitrows), "table_4_diagnosis_fit")
    display(Markdown(f"Verdict: **{rep['verdict']}**. Noise-normalised fit (1 = noise):"))
    display(fit)
    field_truth = json.loads((ROOT / field_dir / "truth.json").read_text())   # scoring only
    display(Markdown("What the records conceal (the field model's sealed `truth.json`, read "
                     "here for scoring only) against what the diagnosis "
                     + ("named" if rep.get("mechanisms") else "gave as its partial explanation")
                     + " (`table_4_diagnosis_vs_truth.csv`):"))
    display(save_table(truth_rows(field_truth, found), "table_4_diagnosis_vs_truth"))
elif not diagnose_field:
    display(Markdown("> Quick mode: the diagnosis of the I-287 recordings runs in the full build only."))
else:
    pending("The diagnosis of the I-287 recordings", "`grillage_lib.diagnosis`")

# %% [markdown]
# **The proof on concealed cases.** `generators/benchmark_cases.py` makes load tests of two
# bridges in OpenSeesPy with physics concealed from the model (every mechanism twice, two
# pairs, two null cases and two decoys outside the library); each is diagnosed here from a
# copy without its `truth.json` and scored as `benchmarks/diagnosis_cases.py` scores the
# whole set (verdict, mechanism set, parameters within 10 % or twice the reported standard
# deviation, held-out noise-normalised RMS at most 1.3). The six diagnosed here are in
# `data/benchmark_cases/`, as the generator made them (its README gives the command).
#
# Beside them, the independent set's three null cases: load tests of a 45 ft, an 80 ft skewed
# and a 120 ft plate-girder bridge made by `generators/independent_truth.py` with a shell deck
# on beam girders (another model form than the grillage, as a real bridge is). Nothing is
# concealed in them but that model form, so the right answer is `no_missing_physics`.
#
# How the engineer's plane grillage sits against these truths
# (`python benchmarks/truth_model_form.py`, `results/benchmarks/truth_model_form.txt`):
#
# - Against the truth with every mass acting vertically, f1-f3 are within +2.1 to +8.5 %
#   (45 ft), -3.6 to +3.1 % (80 ft) and -0.2 to +2.2 % (120 ft). An earlier version of the
#   truth tied each girder's plan rotation to the shell's drilling rotation, a penalty
#   variable: its torsional modes then stiffened as the mesh was refined (by 3.6-4.6 % and
#   5.7-6.6 % on f2 and f3 from 1.2 to 0.6 m elements), a gap of 8-16 % that was the truth's
#   artifact, not the grillage's.
# - The truth's horizontal inertia, which a plane grillage has not: the sway of the
#   superstructure about its fixed bottom-flange bearing lowers f1 by 1.3-2.5 %, and the
#   girders swinging across below the deck lower f3 by 3.7-7.3 %.
#
# The diagnosis judges these gaps with one error model for its budget test and for a
# mechanism's evidence (the method page, section 5): the quasi-static waveform with the budget
# as a scale common to all runs and per crossing, the dynamic band as each run's energy with
# shared frequency and transverse-stiffness nuisances and the girders' torsion profiled on its
# models, the first frequency and damping ratio as data; each model is judged with its
# frequency nuisance profiled on the record's identified first frequency. On the 45 ft and the
# 80 ft skewed bridges' null cases the engineer's model is inside the budget on every sensor
# and on its first frequency (4.7 and 4.8 % off against limits of 9.9 and 10.8 %), and no
# fitted mechanism is named. Added mass fitted to the frequency is not material (evidence -6.8
# and -14.9 against penalties of 10): the profiled nuisance already moves the frequency, at its
# prior cost. On the 80 ft bridge the diaphragm stiffness the noise-only selection takes is
# material (evidence 83.3; the girder damage beside it is not, -19.8) but leaves the gauge 3 ft
# from a bearing outside (B3138, excess 0.35) where the engineer's model is inside, so the
# engineer's model stands. (Figures of commit 72ef3fe, results/benchmarks/README.md.) (With the secant frequency term of the previous version the 45 ft
# case named 15 psf of added mass, evidence 11.2 against 10.1.) On the
# 120 ft bridge the grillage's first bending and torsional modes are 0.7 % apart, the shell
# deck's 3.4 %: after an eccentric crossing the grillage keeps the free vibration on the
# loaded girder (1.3-1.7 times the record's RMS there, 0.5-0.8 times on the far one), which
# put two accelerometers outside the budget until the girders' torsion became a nuisance of
# the dynamic data (the method page, sections 5 and 7); the engineer's model now stands.

# %%
def load_module(name, path):
    spec = importlib.util.spec_from_file_location(name, ROOT / path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


if benchmark_cases and have("grillage_lib.diagnosis"):
    from joblib import Parallel, delayed

    from grillage_lib.diagnosis import diagnose

    gen = load_module("benchmark_cases", "generators/benchmark_cases.py")
    scorer = load_module("diagnosis_cases", "benchmarks/diagnosis_cases.py")
    names = [c.name for c in gen.all_cases()]
    names = names if benchmark_cases == "all" else [n for n in names if n in benchmark_cases]
    bdir = ROOT / benchmark_dir
    committed = ROOT / "data" / "benchmark_cases"   # the six of the default list, as the generator made them
    indep = ROOT / independent_dir
    sets = {**{n: "twin" for n in names}, **{n: "independent" for n in independent_cases}}

    def case_dir(name):
        if sets[name] == "independent":
            return indep / name
        return committed / name if (committed / name / "truth.json").exists() else bdir / name

    missing = [n for n in names if not (case_dir(n) / "truth.json").exists()]
    absent = [n for n in independent_cases if not (case_dir(n) / "truth.json").exists()]
    if absent:
        raise FileNotFoundError(f"independent_cases {absent}: no <case>/truth.json under "
                                f"{independent_dir} (the committed cases are {sorted(p.name for p in indep.glob('ind_*'))})")
    if missing:                                  # made by other code than the diagnosis
        subprocess.run([sys.executable, str(ROOT / "generators/benchmark_cases.py"), "--out", str(bdir),
                        "--jobs", str(jobs), "--only", *missing], check=True, capture_output=True)

    def diagnose_blind(name):
        with tempfile.TemporaryDirectory(prefix="blind_") as tmp:
            blind = Path(tmp) / name
            shutil.copytree(case_dir(name), blind, ignore=shutil.ignore_patterns(
                "truth.json", "diagnosis.*", "figures"))
            t0 = time.perf_counter()
            res = diagnose(blind / "bridge.toml", blind)
            return name, res.report(), len(res.runs), len(res.sensors), time.perf_counter() - t0

    rows = []
    for name, rep, n_runs, n_sens, wall in Parallel(n_jobs=jobs)(delayed(diagnose_blind)(n) for n in sets):
        truth = json.loads((case_dir(name) / "truth.json").read_text())      # read by the scoring only
        # (issue 5's held-out RMS rule for the twin set; the independent set is scored on its
        # verdict, set and parameters, its records carrying the shell deck's model-form gap)
        sc = scorer.score_case(truth, rep, None if sets[name] == "independent" else 1.3)
        rows.append({"set": sets[name], "case": name, "runs_x_sensors": f"{n_runs} x {n_sens}",
                     "truth": scorer.label(truth["verdict"], sc["truth_ids"], truth.get("decoy")),
                     "diagnosis": scorer.label(rep["verdict"], sc["got_ids"]),
                     "parameters_right": sc["params"], "heldout_rms_after": sc["heldout_rms"],
                     "pass": sc["pass"]})
    bench = save_table(pd.DataFrame(rows), "table_4_diagnosis_benchmarks")
    right = bench.groupby("set", sort=False)["pass"].agg(["sum", "size"])
    display(Markdown(
        "Concealed cases diagnosed here, side by side: the twin set (realised on the engineer's own "
        "grillage with another mass form) and the independent set's null cases (another model form). "
        + "; ".join(f"{k}: right verdict, mechanisms and parameters in {int(r['sum'])} of {int(r['size'])}"
                    for k, r in right.iterrows())
        + ". The full sets: `python benchmarks/diagnosis_cases.py` (32 twin cases) and "
        "`python benchmarks/diagnosis_cases.py --set independent`."))
    display(bench)
elif not benchmark_cases:
    display(Markdown("> Quick mode: the concealed cases are diagnosed in the full build only."))
else:
    pending("The diagnosis's proof on concealed cases", "`grillage_lib.diagnosis`")

# %%
display(Markdown(f"Chapter 4 ran in {time.perf_counter() - t_start:.1f} s."))
