"""The model-form budget, frequencies and damping as data, and magnitude/phase in the report.

The recordings (tests/data/budget_cases/, made by tests/budget_cases_make.py) are realised by
another route than the model under test: OpenSees, lumped mass, twice the engineer's mesh
along the span, on the 69 ft bridge (three runs, 16 sensors). Each pair is made so that a
stub fails one of its two tests:

* null (mesh and mass-form gap only) -> ``no_missing_physics``; the same with 35 % of the
  bridge's mass added (a heavy overlay: the first frequency 14 % low, four SDs of the
  frequency budget) -> ``missing_physics`` naming ``added_mass``;
* 3 % of the bridge's mass added (the first frequency 1.5 % low) is fitted to its value and
  left within the budget, not named: a 1.5 % frequency shift is half an SD of a grillage's
  mass idealisation (3 % on the first frequency), and nothing else about it differs (no
  static effect). A stub that names whatever it fits fails here;
* a 0.5 % frequency misfit alone (masses / 1.005^2) is seen as a frequency and names no
  mechanism, while a damping ratio 1.5 times the engineer's names ``damping`` (the identified
  decay says so);
* a strain gauge reading 6 % high, about one SD of the 5 % allowance, is named where the
  records put the quasi-static discrepancy at the floor of their own scale
  (budget.data_scale), and absorbed with the allowance as the evidence's scale; against the
  null, where that scale names nothing.

Runtime: one diagnosis per test, about 10-20 s each on one core.
"""
from __future__ import annotations

import functools
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from grillage_lib.diagnosis import diagnose
from grillage_lib.diagnosis.magnitude_phase import sprague_geers

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "tests" / "data" / "budget_cases"


@functools.lru_cache(maxsize=None)
def _diagnosed(kind, tmp_root, idealisation_scale=1.0):
    src = CASES / kind
    blind = Path(tmp_root) / f"{kind}_{idealisation_scale:g}"
    shutil.copytree(src, blind, ignore=shutil.ignore_patterns("truth.json"))
    return diagnose(blind / "bridge.toml", blind, idealisation_scale=idealisation_scale)


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    return str(tmp_path_factory.mktemp("budget_blind"))


def _ids(res):
    return sorted(m["id"] for m in res.report()["mechanisms"])


def test_null_with_mesh_and_mass_form_gap_is_inside_the_budget(root):
    res = _diagnosed("null", root)
    rep = res.report()
    assert rep["verdict"] == "no_missing_physics", res.text()
    assert rep["mechanisms"] == []
    # the budget is reported per sensor with its two parts; the discretisation part is the
    # tool's own measurement (non-zero: the mesh and mass form move every prediction)
    for s in res.sensors:
        b = rep["budget"][s.id]
        assert b["relative"] == pytest.approx(b["sources"]["discretisation"]
                                              + b["sources"]["idealisation"])
        assert b["sources"]["discretisation"] > 0
        assert not b["before"]["outside"]


def test_heavy_added_mass_is_named(root):
    """Against the null test: the stub that never names a mechanism fails here. 35 % of the
    bridge's mass added (first frequency 14 % low, four frequency-budget SDs): the fitted
    mass within 10 % of the concealed value or 2 reported SD."""
    res = _diagnosed("heavy_added_mass", root)
    rep = res.report()
    assert rep["verdict"] == "missing_physics", res.text()
    assert _ids(res) == ["added_mass"]
    got = rep["mechanisms"][0]
    v, sd = got["parameters"]["added_mass_psf"], got["uncertainty"]["added_mass_psf"]
    true = 0.35 * sum(g.mass_kg_m for g in res.bridge.girders) / (
        4.882427636 * (res.bridge.girder_y_m[-1] - res.bridge.girder_y_m[0]))
    assert abs(v - true) <= 0.1 * true or (sd < 0.25 * v and abs(v - true) <= 2 * sd)
    # material beyond the budget (its chi-square under noise + budget exceeds the BIC penalty
    # it paid), and the fitted model inside the budget on every sensor
    eb = got["evidence_beyond_budget"]
    assert eb["material"] and eb["dchi2"] > eb["penalty"]
    assert not any(b["after"]["outside"] for k, b in rep["budget"].items()
                   if k != "first_frequency")
    # the records' first frequency is identified below the engineer's model by what the
    # concealed mass does to the engineer's model (its first frequency with the true psf
    # spread as the generator spreads it; 12.8 %, less than a uniform 1 - 1 / sqrt(1.35) =
    # 13.9 % since the overhangs carry none), within 3 identification SDs plus 0.3 % (the
    # mesh and mass-form gap and the modes' interaction)
    from dataclasses import replace as dcr

    from grillage_lib.assembly import assemble
    from grillage_lib.modal import solve_modes
    b = res.bridge
    y = b.girder_y_m
    half = np.diff(y) / 2                     # each line carries half of each bay beside it
    widths = np.concatenate([[0.0], half]) + np.concatenate([half, [0.0]])
    heavy = b.replace(girders=tuple(dcr(g, mass_kg_m=g.mass_kg_m + true * 4.882427636 * w)
                                    for g, w in zip(b.girders, widths)))
    expect = (solve_modes(assemble(heavy), 1).frequencies_hz[0]
              / solve_modes(assemble(b), 1).frequencies_hz[0] - 1)
    rec, bef = rep["modal"]["record"][0], rep["modal"]["before"][0]
    shift = rec["f_hz"] / bef["f_hz"] - 1
    sd = math.hypot(rec["f_sd_hz"], bef["f_sd_hz"]) / bef["f_hz"]
    assert abs(shift - expect) < 3 * sd + 0.003, (shift, expect, sd)


def test_three_percent_added_mass_is_within_a_real_bridges_budget(root):
    """The same records with the default allowance: added mass is fitted to its value (10 %)
    and reported within the budget, not named, and the verdict is ``no_missing_physics``."""
    res = _diagnosed("added_mass", root)
    rep = res.report()
    assert rep["verdict"] == "no_missing_physics", res.text()
    assert rep["mechanisms"] == []
    wb = [m for m in rep["within_budget"] if m["id"] == "added_mass"]
    assert len(wb) == 1, res.text()
    true = 0.03 * sum(g.mass_kg_m for g in res.bridge.girders) / (
        4.882427636 * (res.bridge.girder_y_m[-1] - res.bridge.girder_y_m[0]))
    assert abs(wb[0]["parameters"]["added_mass_psf"] - true) <= 0.1 * true
    assert not wb[0]["evidence_beyond_budget"]["material"]


def test_gauge_six_percent_high_is_named_where_the_records_fit_closer_than_the_allowance(root):
    """Against the null test (the records' own scale must not name a mechanism there): one
    strain gauge reading 6 % high, about one SD of a grillage's 5 % strain allowance, on
    records that otherwise differ from the model by a mesh and a mass-form gap. The records
    put the quasi-static discrepancy at the floor of its scale (budget.data_scale: 0.2 of
    the allowance, 1 %), and the gain is named at its value (within its abs_tol, a quarter
    of the gain's departure from 1, or 2 reported SD). The same case judged with the
    allowance as the evidence's scale absorbs the gain (evidence below its penalty: a gain
    is the shape of a sensor's own idealised scale, and 6 % is about one SD of it): a stub
    that keeps the allowance fails here, one that names whatever it fits fails the 3 %
    added mass test."""
    import json
    res = _diagnosed("gain", root)
    rep = res.report()
    truth = json.loads((CASES / "gain" / "truth.json").read_text())["mechanisms"][0]
    sid, g_true = truth["parameters"]["sensor"], truth["parameters"]["gain"]["value"]
    assert rep["budget"][sid]["sources"]["data_scale"] == pytest.approx(0.2), res.text()
    assert rep["verdict"] == "missing_physics", res.text()
    assert _ids(res) == ["sensor_gain"], res.text()
    got = rep["mechanisms"][0]
    assert got["parameters"]["sensor"] == sid
    g, sd = got["parameters"]["gain"], got["uncertainty"]["gain"]
    assert abs(g - g_true) <= 0.25 * (g_true - 1) or abs(g - g_true) <= 2 * sd, (g, sd)
    eb = got["evidence_beyond_budget"]
    assert eb["material"] and eb["dchi2"] > eb["penalty"]
    # with the allowance as the evidence's scale the gain is fitted and absorbed
    from grillage_lib.diagnosis import budget as BG
    keep = BG.data_scale
    BG.data_scale = lambda *a, **k: (1.0, float("nan"))
    try:
        blind = Path(root) / "gain_allowance"
        shutil.copytree(CASES / "gain", blind, ignore=shutil.ignore_patterns("truth.json"))
        rep1 = diagnose(blind / "bridge.toml", blind).report()
    finally:
        BG.data_scale = keep
    assert rep1["mechanisms"] == [] and rep1["verdict"] == "no_missing_physics"
    wb = [m for m in rep1["within_budget"] if m["id"] == "sensor_gain"]
    assert wb and wb[0]["evidence_beyond_budget"]["dchi2"] < wb[0]["evidence_beyond_budget"]["penalty"]


def test_half_percent_frequency_misfit_names_no_mechanism(root):
    res = _diagnosed("frequency", root)
    rep = res.report()
    assert rep["mechanisms"] == [], res.text()
    assert rep["verdict"] == "no_missing_physics", res.text()
    # the misfit is seen as a frequency: the records' first frequency 0.5 % above the model's
    rec, bef = rep["modal"]["record"][0], rep["modal"]["before"][0]
    assert 0.002 < rec["f_hz"] / bef["f_hz"] - 1 < 0.008
    # and damping is not tried (the decay matches the model's)
    assert all(not k.startswith("damping") for k in rep["trials"])


def test_half_percent_frequency_misfit_is_seen_as_a_frequency_not_damping(root):
    """The same case: the records' first frequency identified 0.2-0.8 % above the model's
    (0.5 % concealed), the engineer's model inside the budget on every sensor, and damping
    neither tried nor named (the decay matches the model's). Against the damping test
    below: a stub that always tries damping fails here."""
    res = _diagnosed("frequency", root)
    rep = res.report()
    rec, bef = rep["modal"]["record"][0], rep["modal"]["before"][0]
    assert 0.002 < rec["f_hz"] / bef["f_hz"] - 1 < 0.008
    assert not any(b["before"]["outside"] for k, b in rep["budget"].items()
                   if k != "first_frequency")
    assert all(not k.startswith("damping") for k in rep["trials"])
    assert "damping" not in _ids(res)


def test_damping_one_and_a_half_times_is_named(root):
    """Against the frequency test: a stub that never names damping fails here. The fitted
    damping ratio within 10 % of the concealed 3 %."""
    res = _diagnosed("damping", root)
    rep = res.report()
    assert rep["verdict"] == "missing_physics", res.text()
    assert _ids(res) == ["damping"]
    z = rep["mechanisms"][0]["parameters"]["damping_ratio"]
    assert abs(z - 0.03) <= 0.003, z
    rec, bef = rep["modal"]["record"][0], rep["modal"]["before"][0]
    assert rec["zeta"] / bef["zeta"] > 1.3


def test_speed_twelve_percent_above_the_notes_is_named(tmp_path):
    """The null records with every logged speed written 1 / 1.12 times the true one (a field
    crew's radar reading low): a speed factor of 1.12, beyond what a sensitivity at the
    logged speed follows (the passage is 11 % shorter: the influence lines' ends move by a
    tenth of a crossing). The screen evaluates common speed factors exactly on a grid
    (select.SPEED_GRID, the arrivals re-fitted); the fitted factor is within 2 % of 1.12
    (the notes' rounding of 0.05 mph in 13-31 mph is under 0.4 %, the fit's SD far less).
    Against the null test: a stub that never names a speed error fails here, and so does
    the screen linearised at the logged speed alone (measured with ``SPEED_GRID = ()``:
    ``unexplained``, no speed error tried)."""
    import csv
    blind = tmp_path / "fast"
    shutil.copytree(CASES / "null", blind, ignore=shutil.ignore_patterns("truth.json"))
    rows = list(csv.DictReader(open(blind / "runs.csv")))
    for r in rows:
        r["speed"] = f"{float(r['speed'].split()[0]) / 1.12:.1f} mph"
    with open(blind / "runs.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    res = diagnose(blind / "bridge.toml", blind)
    rep = res.report()
    named = {m["id"]: m for m in rep["mechanisms"]}
    assert rep["verdict"] == "missing_physics" and "speed_error" in named, res.text()
    assert named["speed_error"]["parameters"]["speed_factor"] == pytest.approx(1.12, rel=0.02)


def test_magnitude_and_phase_are_told_apart():
    """A 10 % scale and a quarter-period shift of a decaying sinusoid: the first is all
    magnitude (M = 0.10, P = 0 to rounding), the second all phase (|M| < 0.01: the window
    holds many periods; P = 0.5 within 0.02: the decay makes the shift not exactly
    orthogonal)."""
    t = np.arange(0, 4, 0.005)
    m = np.exp(-0.3 * t) * np.sin(2 * np.pi * 5 * t)
    mag = sprague_geers(m, 1.1 * m)
    ph = sprague_geers(m, np.exp(-0.3 * t) * np.sin(2 * np.pi * 5 * t - np.pi / 2))
    assert mag["M"] == pytest.approx(0.10, abs=1e-12) and mag["P"] < 1e-6
    assert abs(ph["M"]) < 0.01 and abs(ph["P"] - 0.5) < 0.02


def test_report_carries_magnitude_phase_per_sensor_and_run(root):
    """The report's ``magnitude_phase``: one row per sensor and run; on the added-mass case
    the fitted model's phase error on the accelerometers is smaller than the engineer's
    (the mass moves the frequency, hence the phase) and the text report shows the table."""
    res = _diagnosed("heavy_added_mass", root)
    rep = res.report()
    rows = rep["magnitude_phase"]
    assert len(rows) == len(res.sensors) * len(res.runs)
    acc = {s.id for s in res.sensors if s.kind == "accel"}
    pb = np.mean([r["before"]["P"] for r in rows if r["sensor"] in acc])
    pa = np.mean([r["after"]["P"] for r in rows if r["sensor"] in acc])
    assert pa < 0.8 * pb, (pb, pa)
    assert "[[Magnitude and phase]]" in res.text() and "[[Model-form budget]]" in res.text()


def _bridge(kind="null"):
    from grillage_lib.files.bridge_file import bridge_from_dict, read_toml
    f = CASES / kind / "bridge.toml"
    return bridge_from_dict(read_toml(f), file=str(f))


def _modes(bridge, n=1):
    from grillage_lib.assembly import assemble
    from grillage_lib.modal import solve_modes
    m = solve_modes(assemble(bridge), n)
    return np.asarray(m.frequencies_hz, float), m


@pytest.mark.parametrize("f_ratio", [0.95, 1.03])
def test_profiled_frequency_meets_the_record(f_ratio):
    """The frequency nuisance profiled on the first-frequency datum: the mass-scaled model's
    first frequency is the record's (to the eigensolver's precision, 1e-9 relative: a uniform
    mass scale moves every frequency by exactly ``exp(-u / 2)``), and the nuisance's prior
    cost is ``(d / b_f)^2``. Either sign of the gap: a sign error moves the model away."""
    from grillage_lib.diagnosis import budget as BG
    b = _bridge()
    fm = _modes(b)[0][0]
    fr = f_ratio * fm
    datum = ((fr - fm) / fr, 1e-6)
    u, at, cost = BG.profiled_frequency(datum, 0.03)
    assert _modes(BG.mass_scaled(b, u))[0][0] == pytest.approx(fr, rel=1e-9)
    assert at == (0.0, 1e-6)
    assert cost == pytest.approx((datum[0] / 0.03) ** 2, rel=1e-12)
    assert BG.profiled_frequency(None, 0.03) == (0.0, None, 0.0)


@pytest.mark.parametrize("which", ["transverse", "torsion"])
def test_stiffness_nuisance_moves_the_most_sensitive_mode_by_the_frequency_budget(which):
    """A stiffness nuisance's SD (the transverse members', the girder lines' torsion) is the
    log factor that moves the most sensitive of the first three modes by ``b_f`` (Rayleigh's
    quotient ``s_k = d ln f_k / d ln k``): checked against the eigenvalues of the model with
    the members' stiffness scaled by ``exp(+-h)``, ``h = 0.01`` (a central difference, its
    second-order error far under the 2 % allowed), and the first-frequency loading
    ``s_1 SD`` likewise; at most the cap (1, and ln 2 for the torsion). The torsion
    nuisance's SD is larger than a tenth (a grillage's first modes are far less sensitive to
    its girders' St Venant torsion than to its deck)."""
    from grillage_lib.diagnosis import budget as BG
    b = _bridge()
    bf = 0.03
    nuisance, scaled = {"transverse": (BG.transverse_nuisance, BG.transverse_scaled),
                        "torsion": (BG.torsion_nuisance, BG.torsion_scaled)}[which]
    sd, f1_load = nuisance(b, bf)
    cap = BG.TORSION_SD_MAX if which == "torsion" else 1.0
    assert 0 < sd <= cap
    h = 0.01
    s_k = (np.log(_modes(scaled(b, h), 3)[0]) - np.log(_modes(scaled(b, -h), 3)[0])) / (2 * h)
    if sd < cap:
        assert np.max(np.abs(s_k)) * sd == pytest.approx(bf, rel=0.02)
    else:                    # capped: the most sensitive mode moves by less than b_f
        assert np.max(np.abs(s_k)) * cap <= bf * (1 + 0.02)
    assert s_k[0] * sd == pytest.approx(f1_load, abs=0.02 * bf)
    if which == "torsion":
        assert sd > 0.1
        # only the torsion constants move: the girders' flexure and mass are the engineer's
        bt = scaled(b, 0.5)
        for g0, g1 in zip(b.girders, bt.girders):
            assert (g1.I_m4, g1.mass_kg_m) == (g0.I_m4, g0.mass_kg_m)
            assert g1.J_m4 == pytest.approx(g0.J_m4 * math.exp(0.5), rel=1e-12)


def test_parameter_variance_is_the_discrepancys_covariance_propagated():
    """The parameters' model-form variance (budget.parameter_variance) is ``diag(A^T C A)``
    with ``C`` the error model's discrepancy covariance: checked against ``C`` built densely,
    sample by sample (each sensor's common quasi-static scale and dynamic amplitude as rank-one
    terms over all runs, each crossing's term as ``b^2 S S^T`` times the exponential kernel),
    on random sensitivities and predictions of two runs and three sensors (two strain gauges of
    one section and an accelerometer). The function's kernel is truncated at ten correlation
    lengths (the tail under 5e-5), so the two agree to 1e-3 relative."""
    from types import SimpleNamespace as NS
    from grillage_lib.diagnosis import budget as BG
    from grillage_lib.diagnosis.locate import lowpass
    rng = np.random.default_rng(3)
    sensors = [NS(id="B1", kind="strain", x_m=10.0, z_m=0.0),
               NS(id="B2", kind="strain", x_m=10.5, z_m=0.0),
               NS(id="A1", kind="accel", x_m=10.0, z_m=0.0)]
    ns, nt, m, fs = 3, 400, 2, 100.0
    prob = NS(ctx=NS(sensors=sensors), w=np.array([2.0, 3.0, 0.5]))
    runs = [NS(Y=np.zeros((nt + 10, ns)), fit0=10, fs=fs, t_cross=0.6) for _ in range(2)]
    bud = BG.Budget(sensors, np.array([0.01, 0.02, 0.03]), np.array([0.05, 0.05, 0.10]), 0.0,
                    band_hz=(2.0, 12.0), section=BG.sections(sensors, 30.0))
    A = rng.normal(size=(2 * nt * ns, m))
    t = np.arange(nt) / fs
    pw = np.concatenate([np.column_stack([np.sin(np.pi * t / 4) * (1.3 + r),
                                          np.sin(np.pi * t / 4) ** 2 * 1.7,
                                          np.sin(2 * np.pi * 7 * t) * (1 + r)]).ravel()
                         for r in range(2)]) + 0.1 * rng.normal(size=2 * nt * ns)
    got = BG.parameter_variance(prob, runs, A, pw, bud)

    n = 2 * nt * ns
    C = np.zeros((n, n))
    common = np.zeros((ns, n))
    ampl = np.zeros((ns, n))
    lag = np.abs(t[:, None] - t[None, :])
    for r in range(2):
        P = pw[r * nt * ns:(r + 1) * nt * ns].reshape(nt, ns)
        S = BG.section_scale(P / prob.w[None, :], bud, fs) * prob.w[None, :]
        ell = 0.5 * runs[r].t_cross
        for j in range(ns):
            rows = r * nt * ns + np.arange(nt) * ns + j
            pd = lowpass(P[:, j], 12.0, fs) - lowpass(P[:, j], 2.0, fs)
            ampl[j, rows] = bud.dynamic[j] * pd
            if sensors[j].kind == "accel":
                continue
            common[j, rows] = bud.relative[j] * lowpass(P[:, j], 2.0, fs)
            s = bud.relative[j] * S[:, j]
            C[np.ix_(rows, rows)] += np.outer(s, s) * np.exp(-lag / ell)
    C += common.T @ common + ampl.T @ ampl
    want = np.einsum("ik,ij,jk->k", A, C, A)
    assert got == pytest.approx(want, rel=1e-3)
    assert np.all(want > 0)
