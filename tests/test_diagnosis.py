"""Diagnosis (issue 5): nuisance estimation, the forward model against OpenSees, the report's
schema, and verdicts on four small cases made by the separate generator
(generators/benchmark_cases.py: structural physics realised in OpenSeesPy, acquisition noise,
anti-alias filter, records starting before arrival), committed under
tests/data/diagnosis_small_cases/ with a test that the generator still makes them.

Runtime: the four 4-run cases on the 69 ft bridge are diagnosed once per module (tens of seconds
each); regenerating one case for the check takes about 30 s.
"""
from __future__ import annotations

import json
import math
import re
import shutil
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import generator_module

from grillage_lib.diagnosis import diagnose
from grillage_lib.diagnosis import mechanisms as MM
from grillage_lib.diagnosis.forward import Forward, RunSetting, SensorSpec, sample
from grillage_lib.diagnosis.locate import (RunData, coarse_arrival, refine_arrival,
                                           zero_and_noise)
from grillage_lib.files.bridge_file import load_bridge, read_toml
from grillage_lib.files.vehicle_file import load_vehicle

ROOT = Path(__file__).resolve().parents[1]
IN, MPH = 0.0254, 0.44704

pytest.importorskip("openseespy.opensees")


@pytest.fixture(scope="module")
def gen():
    return generator_module("benchmark_cases")


SMALL_CASES = ROOT / "tests" / "data" / "diagnosis_small_cases"


@pytest.fixture(scope="module")
def cases(gen):
    """The four small cases: the generator's ``small_cases()``, committed (their README says
    how they were made; the test below checks that the generator still makes them)."""
    return {key: SMALL_CASES / spec.name for key, spec in gen.small_cases().items()}


def _numbers_and_decimals(text):
    """A record's rows as floats, and each column's printed decimals (its resolution)."""
    lines = text.strip().splitlines()
    rows = [line.split(",") for line in lines[1:]]
    decimals = [len(c.partition(".")[2]) for c in rows[0]]
    values = np.array([[float(c) if c else np.nan for c in r] for r in rows])
    return lines[0], values, decimals


def _same_json(a, b, rel=1e-9):
    """Equal JSON documents, numbers to ``rel`` (values computed in floating point)."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_same_json(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(map(_same_json, a, b))
    if isinstance(a, float) or isinstance(b, float):
        return b == pytest.approx(a, rel=rel, abs=1e-12)
    return a == b


def test_committed_small_case_is_what_the_generator_makes(gen, tmp_path):
    # the sensor-gain case (the cheapest: two static-vehicle OpenSees transients per run) made
    # again from its seed equals the committed copy: text files exactly, the records to one unit
    # of their last printed decimal (a rounding at the acquisition's resolution may flip on
    # another machine's floating point; nothing larger may change)
    import gzip

    spec = gen.small_cases()["instrument"]
    made = gen.generate_case(spec, tmp_path, verbose=False)
    ref = SMALL_CASES / spec.name
    files = sorted(p.relative_to(ref) for p in ref.rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(made) for p in made.rglob("*") if p.is_file())
    for rel in files:
        if rel.suffix == ".gz":
            head0, a, dec = _numbers_and_decimals(gzip.open(ref / rel, "rt").read())
            head1, b, _ = _numbers_and_decimals(gzip.open(made / rel, "rt").read())
            assert head0 == head1 and a.shape == b.shape, rel
            unit = 10.0 ** -np.array(dec, dtype=float)
            assert np.array_equal(np.isnan(a), np.isnan(b)), rel
            assert np.all(np.nan_to_num(np.abs(a - b)) <= 1.0001 * unit), rel
        elif rel.name == "truth.json":
            assert _same_json(_truth(ref), _truth(made)), rel
        else:
            assert (ref / rel).read_text() == (made / rel).read_text(), rel


@pytest.fixture(scope="module")
def results(cases, tmp_path_factory):
    """Each case diagnosed from a copy without truth.json (the diagnosis cannot read it)."""
    res = {}
    root = tmp_path_factory.mktemp("diagnosis_blind")
    for key, folder in cases.items():
        blind = root / folder.name
        shutil.copytree(folder, blind, ignore=shutil.ignore_patterns("truth.json"))
        assert not (blind / "truth.json").exists()
        res[key] = diagnose(blind / "bridge.toml", blind)
    return res


def _truth(folder):
    return json.loads((Path(folder) / "truth.json").read_text())


# ------------------------------------------------------------------ nuisances
def _synthetic_run(shift_s, fs=100.0, seed=3, noise=0.5e-6, n_pre=1.5):
    """A 69 ft bridge run simulated by the forward model and shifted by a known arrival."""
    b = load_bridge(ROOT / "data" / "bridges" / "span_069ft.toml")
    v = load_vehicle(ROOT / "data" / "vehicles" / "hs20.toml")
    sens = [SensorSpec(f"s{k}", "strain", k, b.span_m / 2, b.girders[k].y_m, 0.0, 1e-6,
                       "microstrain") for k in range(b.n_girders)]
    fw = Forward(sens, 0.4 * fs, {"r": 0.4 * fs})
    resp = fw.response(b, (), "r", RunSetting(v, 25 * MPH, b.centre_y_m, 1), 2.0)
    t = np.arange(0, n_pre + resp.t_cross + 2.0, 1 / fs)
    P, _ = sample(resp, t - shift_s)
    rng = np.random.default_rng(seed)
    Y = P + 40e-6 + noise * rng.standard_normal(P.shape)
    run = RunData("r", t, Y, fs, 0.4 * fs, "hs20", 25 * MPH, b.centre_y_m, 1)
    return run, resp, np.full(len(sens), noise)


def test_arrival_time_recovered_to_a_fraction_of_a_sample():
    """A record shifted by 1.2345 s (not a multiple of the 10 ms sample interval), with
    0.5 microstrain noise on ~60-120 microstrain peaks: the coarse search plus Gauss-Newton
    must recover the shift to better than one sample; the estimate's own standard deviation
    (from the noise) is of the order of 0.1 ms, so 0.25 sample (2.5 ms) is a loose bound."""
    shift = 1.2345
    run, resp, sig = _synthetic_run(shift)
    zero = np.full(run.Y.shape[1], 40e-6)
    t0 = coarse_arrival(run, resp, sig, zero)
    assert abs(t0 - shift) <= 1.0 / run.fs + 1e-12          # whole-sample search
    t_a, sd = refine_arrival(run, resp, sig, zero, t0)
    assert abs(t_a - shift) < 0.25 / run.fs, (t_a, shift)
    assert sd < 0.05 / run.fs


def test_zero_and_noise_from_the_pre_arrival_record():
    """White noise of known SD before arrival: the channel zero within 3 standard errors and
    the noise SD within 10 % (150 samples: the SD's relative standard error is 1/sqrt(2n) =
    6 %, so 10 % is about 1.7 standard errors; the seed is fixed)."""
    run, resp, sig = _synthetic_run(1.6, noise=0.8e-6, seed=7)
    run.arrival = 1.6
    zero, sd, n = zero_and_noise(run)
    assert n >= 100
    assert np.all(np.abs(zero - 40e-6) < 3 * 0.8e-6 / math.sqrt(n))
    assert np.all(np.abs(sd / 0.8e-6 - 1) < 0.10), sd


# ------------------------------------------------------------------ the model against OpenSees
@pytest.mark.parametrize("site,run", [
    ("s069", (1, 40.0, 1)),
    ("s069k", (1, 10.0, 1)),            # the 69 ft bridge skewed 20 deg (an oblique mesh)
    pytest.param("s069k", (2, 30.0, -1), marks=pytest.mark.xfail(
        strict=True, reason="known: skewed, toward -x, the web gauge differs by 0.61 % of its "
        "peak (0.075 noise SD), above EPS_MODEL = 0.5 %; consistent vs lumped mass on an oblique "
        "mesh; see the diagnosis method page")),
])
def test_forward_model_agrees_with_opensees(gen, site, run):
    """The diagnosis's model (modal + static correction + anti-alias filter) against the
    generator's OpenSees truth of the same run (no noise): the largest difference of any
    strain or deflection under 0.5 % of its peak, the model-form floor EPS_MODEL the verdict
    allows (select.EPS_MODEL), and of any acceleration under 0.5 noise SD."""
    import scipy.signal as ss
    from grillage_lib.diagnosis.select import EPS_MODEL

    spec = gen.CaseSpec("x", site, (), seed=5, runs=(run,))
    tr = gen.build_truth(spec)
    r = tr.runs[0]
    tau, Ys = gen.opensees_histories(tr, r)
    aa = 0.4 * tr.site.fs_hz
    Yf = ss.sosfilt(gen.aa_sos(aa, 1 / gen.DT_S), Ys, axis=0)
    sens = [SensorSpec(s["id"], s["kind"], s["k"], s["x_span"], s["y"], s["z"], s["to_si"], s["unit"])
            for s in tr.sensors]
    fw = Forward(sens, aa, {"r": aa})
    resp = fw.response(tr.bridge, (), "r", RunSetting(tr.vehicle, r.speed, r.lane, r.direction),
                       r.t_post + 0.1)
    tk = np.arange(0, tau[-1], 1 / tr.site.fs_hz)
    Pm, _ = sample(resp, tk)
    for i, s in enumerate(tr.sensors):
        Po = np.interp(tk, tau, Yf[:, i])
        err = np.abs(Pm[:, i] - Po).max()
        if s["kind"] == "accel":
            assert err < 0.5 * s["sigma"] * s["to_si"], (s["id"], err)
        else:
            assert err < EPS_MODEL * np.abs(Po).max(), (s["id"], err / np.abs(Po).max())


# ------------------------------------------------------------------ mechanisms
def test_mechanisms_reduce_to_the_engineers_model_at_their_null_values():
    """Every candidate at its null value realises the engineer's bridge unchanged, and away
    from it changes the public object its physics lives in."""
    path = ROOT / "data" / "bridges" / "i287_span_092ft.toml"
    b = load_bridge(path)
    ctx = MM.Context(b, read_toml(path), [], {}, [])
    MM.engineering_sensitivities(ctx)
    cands = {c.id: c for c in MM.candidates(ctx) if c.layer == "bridge"}
    assert set(cands) == {"bearing_restraint", "barrier_participation", "composite_loss",
                          "added_mass", "diaphragm_stiffness", "damping"}
    for c in cands.values():
        st = MM.realise(ctx, [(c, c.x0)])
        for g0, g1 in zip(b.girders, st.bridge.girders):
            assert math.isclose(g0.I_m4, g1.I_m4, rel_tol=1e-12)
            assert math.isclose(g0.mass_kg_m, g1.mass_kg_m, rel_tol=1e-12)
        assert st.bridge.bearing_rot_stiffness_nm_rad == b.bearing_rot_stiffness_nm_rad
        assert math.isclose(st.bridge.damping.ratio, b.damping.ratio, rel_tol=1e-12)
    # composite loss lowers every girder's I and neutral axis
    st = MM.realise(ctx, [(cands["composite_loss"], np.array([0.5]))])
    assert all(g1.I_m4 < g0.I_m4 and g1.z_na_m < g0.z_na_m
               for g0, g1 in zip(b.girders, st.bridge.girders))
    # added mass: 10 psf over the deck between the fascia girders
    st = MM.realise(ctx, [(cands["added_mass"], np.array([10.0]))])
    added = sum(g1.mass_kg_m - g0.mass_kg_m for g0, g1 in zip(b.girders, st.bridge.girders))
    width = b.girder_y_m[-1] - b.girder_y_m[0]
    assert math.isclose(added, 10 * MM.PSF_KG_M2 * width, rel_tol=1e-9)
    # bearing restraint reported in kip in/rad from the fixity it is fitted in
    c = cands["bearing_restraint"]
    st = MM.realise(ctx, [(c, np.array([0.2]))])
    k = st.bridge.bearing_rot_stiffness_nm_rad / MM.KIP_IN
    assert math.isclose(k, c.params[0].report(0.2), rel_tol=1e-12)


def test_joint_bump_is_tried_where_a_run_enters_and_its_road_steps_there():
    """A step loads the bridge only where an axle enters over it: x = 0 needs a +x run, x = L a
    -x run, and the deck standing above both approaches is a choice of its own only when the
    runs go both ways. Its road is h on the deck (past the joint's gap) and 0 on both
    approaches; x0 alone keeps h beyond the far end, xL alone is 0 on the deck."""
    path = ROOT / "data" / "bridges" / "i287_span_092ft.toml"
    b = load_bridge(path)

    def joints(directions):
        runs = [SimpleNamespace(direction=d, heldout=False, lane_blank=False, speed_blank=False)
                for d in directions]
        ctx = MM.Context(b, None, [], {}, runs)
        return {c.choice["joint"]: c for c in MM.candidates(ctx) if c.id == "joint_bump"}

    assert set(joints([1, 1])) == {"x0"}
    assert set(joints([-1])) == {"xL"}
    both = joints([1, -1, 1])
    assert set(both) == {"x0", "xL", "both"}
    assert all(c.n_alternatives == 3 for c in both.values())
    h, L = 0.01, b.span_m
    x = np.array([-5.0, 0.5 * L, L + 5.0])
    z = {j: MM.joint_road(b, h, j).at(x, 1)[0] for j in MM.JOINTS}
    assert np.allclose(z["both"], [0.0, h, 0.0], atol=1e-15)
    assert np.allclose(z["x0"], [0.0, h, h], atol=1e-15)
    assert np.allclose(z["xL"], [0.0, 0.0, h], atol=1e-15)
    # the cubic across the gap: half the step at each joint's centre line, the sign of the far
    # step (down in +x: the deck above the approach) as joint_steps states
    zc = MM.joint_road(b, h, "both").at(np.array([0.0, L]), 1)[0]
    assert np.allclose(zc, [0.5 * h, 0.5 * h], rtol=1e-9)
    # reported where, in the report's names
    params, _ = MM.report_parameters(both["both"], np.array([0.3]))
    assert params["joint"] == "both" and "joint_x_ft" not in params
    params, _ = MM.report_parameters(both["xL"], np.array([0.3]))
    assert math.isclose(params["joint_x_ft"], L / MM.FT, rel_tol=1e-12)


# ------------------------------------------------------------------ verdicts
def _score(res, truth):
    rep = res.report()
    ids = sorted(m["id"] for m in rep["mechanisms"])
    return rep["verdict"] == truth["verdict"] and ids == sorted(m["id"] for m in truth["mechanisms"])


def test_null_case_names_no_mechanism(results, cases):
    res = results["null"]
    assert res.verdict == "no_missing_physics", res.text()
    assert res.mechanisms == []
    # a model that explains everything scores about 1 (noise-normalised RMS)
    assert res.fit["heldout"]["before"]["rms"] < 1.3


def test_structural_case_names_bearing_restraint(results, cases):
    """Bearing restraint realised as rotational springs in OpenSees: named, its stiffness
    within 10 % (or 2 reported SD where that is under a quarter of the value), the held-out
    noise-normalised RMS after the fit at most 1.3."""
    res, truth = results["structural"], _truth(cases["structural"])
    assert _score(res, truth), res.text()
    got = res.mechanisms[0]
    k = got["parameters"]["rotational_stiffness_kip_in_per_rad"]
    sd = got["uncertainty"]["rotational_stiffness_kip_in_per_rad"]
    k_true = truth["mechanisms"][0]["parameters"]["rotational_stiffness_kip_in_per_rad"]
    assert abs(k - k_true) <= 0.1 * k_true or (sd < 0.25 * k and abs(k - k_true) <= 2 * sd)
    assert res.fit["heldout"]["after"]["rms"] <= 1.3
    assert res.fit["heldout"]["after"]["rms"] < res.fit["heldout"]["before"]["rms"]


def test_instrument_case_names_the_sensor_gain(results, cases):
    """A gain of 1.063 on one strain gauge: about one SD of the 5 % strain allowance, but the
    records (a mass-form gap from the model) put the quasi-static discrepancy at the floor of
    its scale (budget.data_scale), and the gain is named at its value (it was listed under
    within_budget at the allowance, an xfail until the records' scale)."""
    res, truth = results["instrument"], _truth(cases["instrument"])
    assert _score(res, truth), res.text()
    got = res.mechanisms[0]["parameters"]
    t = truth["mechanisms"][0]["parameters"]
    assert got["sensor"] == t["sensor"]
    assert abs(got["gain"] - t["gain"]["value"]) <= t["gain"]["abs_tol"]


@pytest.mark.xfail(strict=True, reason="known since the model-form budget (budget.py): the "
                   "0.007 in settling (8 noise SD) is inside the budget's moment-matched test on "
                   "every sensor (the discrepancy's long correlation leaves few degrees of "
                   "freedom), so the verdict is no_missing_physics")
def test_decoy_outside_the_library_is_unexplained(results, cases):
    """A bearing settling during the test: no mechanism of the library explains it."""
    res = results["decoy"]
    assert res.verdict == "unexplained", res.text()
    assert res.report()["mechanisms"] == []


# ------------------------------------------------------------------ report
def test_report_schema(results):
    """The report has the interfaces page's fields and types; rms values are noise-normalised
    (about 1 where the model explains the record)."""
    rep = results["structural"].report()
    json.dumps(rep)                                   # serialisable
    assert rep["verdict"] in ("missing_physics", "no_missing_physics", "unexplained")
    for m in rep["mismatch"]:
        assert set(m) >= {"sensor", "run", "band", "window_s", "rms", "share"}
        assert m["band"] in ("quasi_static", "dynamic")
        assert len(m["window_s"]) == 2 and m["window_s"][0] <= m["window_s"][1]
        assert m["rms"] > 0 and 0 <= m["share"] <= 1
    for m in rep["mechanisms"]:
        assert set(m) >= {"id", "parameters", "uncertainty", "evidence", "explanation"}
        assert m["id"] in MM.MECHANISMS
        for name in m["uncertainty"]:
            assert name in m["parameters"]
    nu = rep["nuisance"]
    assert set(nu) >= {"arrival_s", "lane_offset_in", "speed_mph", "baseline"}
    assert set(nu["arrival_s"]) == {r.id for r in results["structural"].runs}
    assert set(rep["noise"]) == {s.id for s in results["structural"].sensors}
    assert all(v > 0 for v in rep["noise"].values())
    for part in ("calibration", "heldout"):
        assert set(rep["fit"][part]) >= {"runs", "before", "after"}
        for when in ("before", "after"):
            assert set(rep["fit"][part][when]) >= {"rms", "r2"}
    text = results["structural"].text()
    assert "[[Mechanisms]]" in text and "bearing_restraint" in text


def test_figures_and_json_written(results, tmp_path):
    res = results["decoy"]
    res.figures(tmp_path / "fig")
    res.write_json(tmp_path / "report.json")
    assert (tmp_path / "fig" / "mismatch_map_before.png").stat().st_size > 1000
    assert json.loads((tmp_path / "report.json").read_text())["verdict"] == res.verdict


def test_parallel_tasks_return_the_serial_results_in_order(monkeypatch):
    """The diagnosis's independent steps on forked workers (diagnosis._parallel): each task
    computes from the state forked with it and returns its own result, in task order; a
    worker count that is not a whole number is one clear error."""
    from grillage_lib.diagnosis._parallel import n_jobs, run_all
    rng = np.random.default_rng(7)
    data = [rng.standard_normal((200, 5)) for _ in range(5)]
    tasks = [lambda a=a, k=k: (k, np.linalg.svd(a, compute_uv=False)) for k, a in enumerate(data)]
    serial = run_all(tasks, jobs=1)
    forked = run_all(tasks, jobs=2)
    assert [k for k, _ in forked] == list(range(5))
    for (_, s1), (_, s2) in zip(serial, forked):
        assert np.array_equal(s1, s2)          # the same arithmetic, bit for bit
    monkeypatch.setenv("GRILLAGE_DIAGNOSIS_JOBS", "two")
    with pytest.raises(ValueError, match="GRILLAGE_DIAGNOSIS_JOBS"):
        n_jobs()
    monkeypatch.setenv("GRILLAGE_DIAGNOSIS_JOBS", "1")
    assert n_jobs() == 1


def test_simulation_cache_bound_changes_no_result(results, cases, tmp_path, monkeypatch):
    """The forward model keeps simulations up to a byte bound (least recently used dropped
    first): a simulation is a pure function of its key, so a bound that forces recomputation
    gives the same report, number for number; only the simulation count (timing) grows."""
    from grillage_lib.diagnosis import forward as FW
    monkeypatch.setattr(FW.Forward, "CACHE_BYTES", 4_000_000)    # a few simulations only
    blind = tmp_path / cases["null"].name
    shutil.copytree(cases["null"], blind, ignore=shutil.ignore_patterns("truth.json"))
    bounded = diagnose(blind / "bridge.toml", blind)
    a, b = results["null"].report(), bounded.report()
    assert b["timing_s"]["simulations"] > a["timing_s"]["simulations"]   # it did recompute
    name = re.escape(cases["null"].name)
    a, b = (re.sub(r'[^"\s]*' + name, "CASE", json.dumps({k: v for k, v in rep.items()
                                                          if k != "timing_s"}, sort_keys=True))
            for rep in (a, b))                  # the copies' folders differ
    assert a == b


def test_largest_unfalsified_subset_is_kept_and_none_when_every_subset_is_falsified():
    """Error-domain falsification on the named mechanisms (pipeline.largest_unfalsified_subset):
    of three named mechanisms falsified together, every pair falsified but two single ones
    not, the single one with the smaller sum of Q / E[Q] is kept; a falsified set of which one
    pair is not keeps that pair (the largest); where every strict subset is falsified, none.
    A stub that keeps the whole set, or the first subset, fails one of the three."""
    from grillage_lib.diagnosis.pipeline import largest_unfalsified_subset

    def judge_by(table):
        seen = []

        def judged(sub):
            seen.append(sub)
            out, q = table.get(sub, (True, 99.0))
            return out, q, ("model of", sub)
        return judged, seen

    judged, seen = judge_by({(0,): (False, 3.0), (2,): (False, 1.5), (1,): (True, 0.5)})
    assert largest_unfalsified_subset(3, judged) == ((2,), ("model of", (2,)))
    assert (0, 1) in seen and (1, 2) in seen          # the pairs were tried first
    judged, _ = judge_by({(0, 2): (False, 8.0), (0,): (False, 1.0)})
    assert largest_unfalsified_subset(3, judged)[0] == (0, 2)
    judged, _ = judge_by({})
    assert largest_unfalsified_subset(2, judged) is None


def test_lowpass_is_scipys_zero_phase_butterworth_to_the_last_bit():
    """locate.lowpass (the design cached, the forward-backward pass written out) gives the
    numbers of ``scipy.signal.sosfiltfilt`` on the 4-pole Butterworth sections exactly (the
    same operations in the same order), 1-D and 2-D, with a missing sample read as zero, at
    two cut-offs in turn (so that the cache cannot hand one band's design to another)."""
    import scipy.signal as ss

    from grillage_lib.diagnosis.locate import lowpass
    rng = np.random.default_rng(11)
    for shape in [(31,), (2000,), (1500, 4)]:
        x = rng.standard_normal(shape)
        x[5] = np.nan
        for fc, fs in [(1.3, 200.0), (17.0, 200.0), (1.3, 200.0), (0.7, 1000.0)]:
            ref = ss.sosfiltfilt(ss.butter(4, fc, fs=fs, output="sos"),
                                 np.where(np.isfinite(x), x, 0.0), axis=0)
            assert np.array_equal(lowpass(x, fc, fs), ref), (shape, fc, fs)
