"""Data quality: each detector on a synthetic record with and without its fault, physics that
must not look like a fault, and ``grillage check`` on good and faulty folders.

The records are made here, not by the library: a strain history from the analytic influence
line of a simply supported beam under a two-axle vehicle (with the sharp turn where an axle
crosses the gauge), through a 4-pole anti-alias filter, with the benchmark's noise model
(70 % of the variance before the filter, 30 % white after it), a zero offset and quantisation
to 0.01 microstrain. The fault-free records must raise nothing: each detector's false-alarm
probability is at most ALPHA = 1e-4 per record, so 24 records x 4 detectors raise a false
finding by chance with probability under 1 %.
"""
import gzip
import json
import math

import numpy as np
import pytest
import scipy.signal as ss

from grillage_lib.cli import main
from grillage_lib.diagnosis import quality as Q

FS = 100.0
L_M = 28.0                       # span (m)


def influence_strain(x_gauge, a):
    """Bottom-face strain (microstrain per unit) of a simply supported beam at x_gauge under a
    unit load at a (the moment influence line, triangular)."""
    a = np.asarray(a, float)
    on = (a >= 0) & (a <= L_M)
    m = np.where(a <= x_gauge, a * (L_M - x_gauge) / L_M, x_gauge * (L_M - a) / L_M)
    return np.where(on, m, 0.0)


def fixed_strain(x, a, rho):
    """The same gauge with the beam's ends restrained: (1 - rho) pinned + rho fixed-fixed
    (end moments -P a b^2 / L^2 and -P a^2 b / L^2)."""
    a = np.asarray(a, float)
    on = (a >= 0) & (a <= L_M)
    b = L_M - a
    MA = -a * b ** 2 / L_M ** 2
    RA = b ** 2 * (3 * a + b) / L_M ** 3
    m = MA + RA * x - np.where(x > a, x - a, 0.0)
    return (1 - rho) * influence_strain(x, a) + rho * np.where(on, m, 0.0)


def record(seed, x_gauge=14.0, speed=18.0, peak=60.0, sigma=0.7, n_s=10.0, shape=None):
    """A strain record (microstrain) of a two-axle vehicle crossing at ``speed`` m/s."""
    rng = np.random.default_rng(seed)
    dt = 1e-3
    t_int = np.arange(0, n_s, dt)
    t0 = 2.0
    axles = ((0.0, 0.35), (4.3, 0.65))
    f = shape or influence_strain
    y = sum(w * f(x_gauge, speed * (t_int - t0) - d) for d, w in axles)
    y = peak * y / max(np.max(np.abs(y)), 1e-12)
    sos = ss.butter(4, 0.4 * FS, fs=1 / dt, output="sos")
    imp = np.zeros(2000)
    imp[0] = 1
    h2 = float(np.sum(ss.sosfilt(sos, imp) ** 2))
    yf = ss.sosfilt(sos, y + rng.standard_normal(len(t_int)) * math.sqrt(0.7) * sigma / math.sqrt(h2))
    t = np.arange(int(n_s * FS)) / FS
    yk = np.interp(t, t_int, yf) + rng.standard_normal(len(t)) * math.sqrt(0.3) * sigma
    yk += rng.uniform(-40, 40)
    return t, np.round(yk / 0.01) * 0.01


def kinds_of(findings):
    return sorted(f.kind for f in findings)


@pytest.mark.parametrize("speed", [4.5, 9.0, 18.0, 27.0])
@pytest.mark.parametrize("x_gauge", [0.9, 7.0, 14.0])
def test_fault_free_records_raise_nothing(speed, x_gauge):
    for seed in (1, 2):
        t, y = record(seed, x_gauge=x_gauge, speed=speed)
        cc = Q.check_channel(t, y, FS, "S1", "r1")
        assert cc.findings == [], [f.as_dict() for f in cc.findings]
        assert not cc.mask.any()


def test_spikes_found_and_masked():
    t, y = record(3)
    sd = 0.7
    y = y.copy()
    y[150] += 8 * sd                           # before the vehicle
    y[620:623] -= 12 * sd                      # a burst of three after it
    cc = Q.check_channel(t, y, FS, "S1", "r1")
    spikes = [f for f in cc.findings if f.kind == "spike"]
    assert len(spikes) == 2 and kinds_of(cc.findings) == ["spike", "spike"]
    assert spikes[0].window_s == (t[150], t[150]) and spikes[0].action == "masked"
    assert spikes[1].window_s == (t[620], t[622])
    assert cc.mask[150] and cc.mask[620:623].all()
    assert cc.mask.sum() <= 1 + 3 + 4          # the spikes and one sample either side


def test_spike_threshold_is_the_bonferroni_bound():
    # k such that n Gaussian samples exceed it with probability alpha: 2 n Phi(-k) = alpha
    for n in (500, 2000, 20000):
        k = Q.hampel_k(n, 1e-4)
        assert 2 * n * 0.5 * math.erfc(k / math.sqrt(2)) == pytest.approx(1e-4, rel=1e-6)


@pytest.mark.parametrize("held", [False, True])
def test_dropout_and_flatline(held):
    t, y = record(4)
    y = y.copy()
    i0, n = 420, 20                            # 0.2 s during the passage
    y[i0:i0 + n] = y[i0 - 1] if held else 0.0
    cc = Q.check_channel(t, y, FS, "S1", "r1")
    assert kinds_of(cc.findings) == ["flatline" if held else "dropout"]
    f = cc.findings[0]
    assert f.window_s[0] == pytest.approx(t[i0 - 1 if held else i0])
    assert f.window_s[1] == pytest.approx(t[i0 + n - 1])
    assert cc.mask[i0:i0 + n].all() and cc.mask.sum() <= n + 1


def test_flat_run_threshold_follows_the_chance_of_ties():
    # n p^(L-1) <= alpha at the threshold, > alpha one sample shorter
    for n, p in ((1000, 0.01), (20000, 0.1), (5000, 0.3)):
        L = Q.flat_threshold(n, p, 1e-4)
        assert n * p ** (L - 1) <= 1e-4
        assert L == Q.MIN_FLAT or n * p ** (L - 2) > 1e-4


@pytest.mark.parametrize("level", [0.6, 0.95])
def test_clipping(level):
    t, y = record(5)
    z = float(np.mean(y[:150]))
    c = round(z + level * float(np.max(y - z)), 2)
    yc = np.minimum(y, c)
    cc = Q.check_channel(t, yc, FS, "S1", "r1")
    assert kinds_of(cc.findings) == ["clipping"]
    assert cc.mask[yc == c].all() and cc.mask.sum() == int((yc == c).sum())


def test_dead_channel_from_the_record_alone():
    recs, kinds = {}, {}
    ids = ["S1", "S2", "S3", "S4"]
    rng = np.random.default_rng(9)
    for k, rid in enumerate(("r1", "r2", "r3")):
        cols = []
        for j, s in enumerate(ids):
            t, y = record(100 + 10 * k + j, x_gauge=7.0 + 3 * j)
            cols.append(y)
        Y = np.column_stack(cols)
        Y[:, 1] = 12.0 + 0.7 * rng.standard_normal(len(t))   # S2: noise only, every run
        recs[rid] = (t, Y)
    kinds = {s: "strain" for s in ids}
    fs = {r: FS for r in recs}
    f, masks, dead = Q.record_faults(recs, ids, kinds, fs)
    assert [(x.kind, x.sensor, x.run, x.action) for x in f] == [("dead", "S2", "*", "excluded")]
    assert all(masks[r][:, 1].all() and not masks[r][:, [0, 2, 3]].any() for r in recs)
    # nothing at all (one value over the whole run) is dead in that run
    t, y = record(7)
    cc = Q.check_channel(t, np.full_like(y, 3.0), FS, "S9", "r1")
    assert kinds_of(cc.findings) == ["dead"] and cc.dead


# ------------------------------------------------------------------ against the model
GIRDERS_Y = np.array([0.0, 2.1, 4.2, 6.3, 8.4])


def transverse(y_load):
    """Share of a load at y_load carried by each girder line (a smooth distribution with the
    far girders lifting, as a grillage's: positive near the load, slightly negative beyond
    about two spacings)."""
    d = (GIRDERS_Y - y_load) / 2.1
    w = np.exp(-0.5 * d ** 2) - 0.08 * np.exp(-0.5 * ((np.abs(d) - 3.0) / 0.8) ** 2)
    return w / np.sum(np.exp(-0.5 * d ** 2))


def model_case(seed=0, lanes=(1.5, 4.2, 6.9), lane_error=0.0, gains=None, x_gauge=14.0,
               restraint=None):
    """Records and predictions of 5 midspan gauges (one per girder) plus one near-bearing
    gauge on girder 3 (column 5): predictions at the logged lanes, records at the true lanes
    (``lane_error``), gauge gains, and optionally the bearings restrained (``rho``) in the
    records only."""
    rng = np.random.default_rng(seed)
    Ys, Ps = {}, {}
    sigma = np.full(6, 0.7e-6)
    g = np.ones(6) if gains is None else np.asarray(gains, float)
    for k, lane in enumerate(lanes):
        t, base = record(50 + k, x_gauge=x_gauge, sigma=1e-9, peak=1.0)
        _, near = record(60 + k, x_gauge=0.9, sigma=1e-9, peak=1.0)
        base -= base[:100].mean()
        near -= near[:100].mean()
        P = np.column_stack([60e-6 * w * base for w in transverse(lane)]
                            + [60e-6 * transverse(lane)[2] * 0.25 * near])
        wt = transverse(lane + lane_error)
        Tr = np.column_stack([60e-6 * w * base for w in wt] + [60e-6 * wt[2] * 0.25 * near])
        if restraint is not None:
            _, nr = record(60 + k, x_gauge=0.9, sigma=1e-9, peak=1.0,
                           shape=lambda x, a: fixed_strain(x, a, restraint))
            nr -= nr[:100].mean()
            Tr[:, 5] = 60e-6 * wt[2] * 0.25 * nr     # as large as the prediction, hogging
        Y = Tr * g[None, :] + sigma[None, :] * rng.standard_normal(Tr.shape)
        Ys[f"r{k}"] = Y
        Ps[f"r{k}"] = P
    ids = [f"S{j + 1}" for j in range(6)]
    return Ys, Ps, sigma, ids, ["strain"] * 6


def test_model_checks_on_a_fault_free_test():
    Ys, Ps, sig, ids, kinds = model_case()
    assert Q.model_faults(Ys, Ps, sig, ids, kinds) == []


def test_polarity_found():
    Ys, Ps, sig, ids, kinds = model_case(1)
    for r in Ys:
        Ys[r][:, 1] *= -1
    f = Q.model_faults(Ys, Ps, sig, ids, kinds)
    assert [(x.kind, x.sensor, x.run, x.action) for x in f] == [("polarity", "S2", "*", "corrected")]


@pytest.mark.parametrize("pair", [(1, 2), (0, 3)])
def test_swapped_labels_found(pair):
    Ys, Ps, sig, ids, kinds = model_case(2)
    i, j = pair
    for r in Ys:
        Ys[r][:, [i, j]] = Ys[r][:, [j, i]]
    f = Q.model_faults(Ys, Ps, sig, ids, kinds)
    assert [(x.kind, x.run) for x in f] == [("swapped", "*")]
    assert set(f[0].sensor.split(",")) == {ids[i], ids[j]}


def test_dead_against_the_model():
    Ys, Ps, sig, ids, kinds = model_case(3)
    Ys["r1"][:, 2] = sig[2] * np.random.default_rng(4).standard_normal(len(Ys["r1"]))
    f = Q.model_faults(Ys, Ps, sig, ids, kinds)
    assert [(x.kind, x.sensor, x.run) for x in f] == [("dead", "S3", "r1")]


@pytest.mark.parametrize("what", ["lateral_offset", "weak_gauge", "stiffer", "restraint",
                                  "lightly_loaded"])
def test_physics_is_not_a_fault(what):
    """A lateral offset (far girders lift), a weak gauge (gain 0.3), a bridge twice as stiff
    as modelled, and bearing restraint turning the near-bearing gauge's strain hogging: none
    is a recording fault; nor a gauge that the model over-predicts fifty times in every run (a
    girder far more lightly loaded than modelled: tested against its own gain)."""
    kw = {"lateral_offset": dict(lane_error=1.2),
          "weak_gauge": dict(gains=[1, 1, 0.3, 1, 1, 1]),
          "stiffer": dict(gains=[0.5] * 6),
          "restraint": dict(restraint=1.0),
          "lightly_loaded": dict(gains=[1, 1, 0.02, 1, 1, 1])}[what]
    Ys, Ps, sig, ids, kinds = model_case(5, **kw)
    if what == "restraint":          # the near-bearing gauge does read hogging
        assert sum(np.sum(Ys[r][:, 5] * Ps[r][:, 5]) for r in Ys) < 0
    assert Q.model_faults(Ys, Ps, sig, ids, kinds) == []


# ------------------------------------------------------------------ grillage check
SENSORS = """sensor_id,kind,girder,x,y,z,face,units,notes
S1,strain,1,46 ft,0 in,0 in,bottom_flange,microstrain,
S2,strain,2,46 ft,84 in,0 in,bottom_flange,microstrain,
S3,strain,3,23 ft,168 in,0 in,bottom_flange,microstrain,
"""
TRUCK = """[vehicle]
name = "truck"
model = "moving_force"

[[axles]]
x = "0 ft"
load = "10 kip"
gauge = "6 ft"
"""


def make_folder(root, fault=None):
    root.mkdir(parents=True)
    (root / "vehicles").mkdir()
    (root / "runs").mkdir()
    (root / "vehicles" / "truck.toml").write_text(TRUCK)
    (root / "sensors.csv").write_text(SENSORS)
    (root / "runs.csv").write_text("run_id,vehicle,speed,lane_offset,direction,fs_hz,file,notes\n"
                                   "r1,truck,20 mph,,+x,100,runs/r1.csv.gz,\n"
                                   "r2,truck,30 mph,,+x,100,runs/r2.csv.gz,\n")
    for k, rid in enumerate(("r1", "r2")):
        cols = [record(200 + 3 * k + j, x_gauge=(14.0, 14.0, 7.0)[j],
                       speed=(9.0, 13.4)[k], peak=(50, 30, 20)[j])[1] for j in range(3)]
        t = np.arange(len(cols[0])) / FS
        Y = np.column_stack(cols)
        if fault and rid == "r2":
            Y[850, 0] += 15.0                    # a spike of about 20 noise SD, after the passage
            Y[500:540, 2] = 0.0                  # a 0.4 s dropout
        lines = ["time_s,S1,S2,S3"] + [f"{t[i]:.2f}," + ",".join(f"{v:.2f}" for v in Y[i])
                                       for i in range(len(t))]
        (root / "runs" / f"{rid}.csv.gz").write_bytes(gzip.compress(("\n".join(lines) + "\n").encode()))
    return root


def test_check_command_good_and_faulty_folders(tmp_path, capsys):
    good = make_folder(tmp_path / "good")
    bad = make_folder(tmp_path / "bad", fault=True)
    assert main(["check", str(good), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["errors"] == [] and out["data_quality"] == []
    assert main(["check", str(bad), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    got = sorted((d["kind"], d["sensor"], d["run"], d["action"]) for d in out["data_quality"])
    assert got == [("dropout", "S3", "r2", "masked"), ("spike", "S1", "r2", "masked")]
    drop = next(d for d in out["data_quality"] if d["kind"] == "dropout")
    assert drop["window_s"] == [5.0, 5.39]
    assert main(["check", str(bad)]) == 0                     # the text form lists them too
    text = capsys.readouterr().out
    assert "dropout" in text and "spike" in text and "2 finding(s)" in text


def test_check_command_on_a_malformed_folder(tmp_path, capsys):
    bad = make_folder(tmp_path / "bad")
    (bad / "sensors.csv").write_text(SENSORS.replace("microstrain,\nS2", "volts,\nS2"))
    assert main(["check", str(bad), "--json"]) == 2
    out = json.loads(capsys.readouterr().out)
    assert len(out["errors"]) == 1 and "sensors.csv" in out["errors"][0] and "units" in out["errors"][0]


def test_a_transient_every_accelerometer_shares_is_not_a_spike():
    """An axle entering the span excites every accelerometer at once: the same sharp departure
    on three channels is the structure's; the same departure on one channel alone is a spike."""
    rng = np.random.default_rng(21)
    n = 1000
    t = np.arange(n) / FS
    ids = ["A1", "A2", "A3"]
    Y = 0.3 * rng.standard_normal((n, 3))
    shared = Y.copy()
    shared[400:402, :] += np.array([[-3.0, -4.5, -6.0], [-3.5, -5.0, -6.5]])   # 10-20 SD, all
    lone = Y.copy()
    lone[400:402, 2] += np.array([-6.0, -6.5])                                  # one channel
    kinds = {s: "accel" for s in ids}
    f_shared, _, _ = Q.record_faults({"r1": (t, shared)}, ids, kinds, {"r1": FS})
    f_lone, m, _ = Q.record_faults({"r1": (t, lone)}, ids, kinds, {"r1": FS})
    assert f_shared == []
    assert [(x.kind, x.sensor) for x in f_lone] == [("spike", "A3")] and m["r1"][400:402, 2].all()


def test_a_spike_the_model_predicts_is_restored():
    """A sharp departure the model predicts (its residual is noise) is the structure's; one
    it does not is a spike."""
    t, y = record(8)
    _, clean = record(8, sigma=1e-9)               # the same history without noise
    z = float(np.mean(clean[:150]))
    y2, model = y.copy(), clean - z
    y2[600:602] += 12 * 0.7
    assert not Q._explained(y2, z, model, 599, 602, 0.7)
    model[600:602] += 12 * 0.7                     # the model has the transient too
    assert Q._explained(y2, z, model, 599, 602, 0.7)


def accel_record(seed, fs=200.0, aa=40.0, n_s=6.0, sigma=0.3, burst=30.0, f_burst=32.0):
    """An accelerometer record at ``fs`` behind a 4-pole anti-alias filter at ``aa`` (the
    benchmark's noise model): the structure's transient a wheel's entry excites, a decaying
    ``f_burst`` Hz oscillation (a higher mode the grillage lacks) of ``burst`` noise SDs at
    2 s, below the filter's corner."""
    rng = np.random.default_rng(seed)
    dt = 1e-3
    t_int = np.arange(0, n_s, dt)
    u = np.clip(t_int - 2.0, 0.0, None)
    y = burst * sigma * np.exp(-u / 0.08) * np.sin(2 * np.pi * f_burst * u) * (t_int >= 2.0)
    sos = ss.butter(4, aa, fs=1 / dt, output="sos")
    imp = np.zeros(2000)
    imp[0] = 1
    h2 = float(np.sum(ss.sosfilt(sos, imp) ** 2))
    yf = ss.sosfilt(sos, y + rng.standard_normal(len(t_int)) * math.sqrt(0.7) * sigma / math.sqrt(h2))
    t = np.arange(int(n_s * fs)) / fs
    yk = np.interp(t, t_int, yf) + rng.standard_normal(len(t)) * math.sqrt(0.3) * sigma
    return t, np.round(yk / 0.001) * 0.001


def test_a_band_limited_transient_is_not_a_spike():
    """A 32 Hz transient of 30 noise SDs behind a 40 Hz anti-alias filter departs from the
    running median by far more than the Hampel bound (the Hampel rule alone, a corner not given
    and no level test, takes it for spikes), but nothing of it reaches the band above the corner: with
    the corner it is the structure's. Spikes laid beside it (12 noise SDs, one sample; 15, three
    samples) reach that band and are found."""
    fs = 200.0
    for seed in (31, 32, 33):
        t, y = accel_record(seed)
        orig = Q._level_pulse           # the Hampel rule alone: no corner, no level test
        try:
            Q._level_pulse = lambda *a, **k: True
            old = Q.check_channel(t, y, fs, "A1", "r1")
        finally:
            Q._level_pulse = orig
        assert any(f.kind == "spike" and 1.95 <= f.window_s[0] <= 2.4 for f in old.findings)
        cc = Q.check_channel(t, y, fs, "A1", "r1", aa_hz=40.0)
        assert cc.findings == [], [f.as_dict() for f in cc.findings]
        sd = float(np.std(y[:300]))
        y2 = y.copy()
        y2[700] += 12 * sd
        y2[900:903] -= 15 * sd
        cc = Q.check_channel(t, y2, fs, "A1", "r1", aa_hz=40.0)
        assert [(f.kind, f.index[0] <= 700 <= f.index[1] or f.index[0] <= 901 <= f.index[1])
                for f in cc.findings] == [("spike", True)] * 2


def test_the_band_test_needs_a_band_above_the_corner():
    """A corner at 0.4 fs leaves under a fifth of the Nyquist band above 1.4 times it: no band
    test (the Hampel rule alone, as for an unknown corner)."""
    assert Q.band_filter(200.0, 40.0) is not None
    assert Q.band_filter(200.0, 80.0) is None and Q.band_filter(100.0, 40.0) is None
    assert Q.band_filter(200.0, float("nan")) is None


def noisy(Ys, sig, factor, seed):
    """The records with extra white noise (``factor`` times the noise SD): a noisy channel."""
    rng = np.random.default_rng(seed)
    out = {r: Y + factor * sig[None, :] * rng.standard_normal(Y.shape) for r, Y in Ys.items()}
    return out, sig * math.sqrt(1 + factor ** 2)


def test_a_noisy_reversed_channel_is_found():
    """A reversed gauge whose noise keeps its correlation with the prediction near 0.7 even
    when wired right (an accelerometer's usual lot): its correlation -0.69 is short of a fixed
    0.9 but is the negative of all its noise allows (sqrt(signal / (signal + noise)) = 0.70).
    The same records wired right raise nothing."""
    Ys, Ps, sig, ids, kinds = model_case(7)
    Yn, sn = noisy(Ys, sig, 6.0, 8)
    assert Q.model_faults(Yn, Ps, sn, ids, kinds) == []
    for r in Yn:
        Yn[r][:, 2] *= -1
    yp = sum(float(np.sum(Yn[r][:, 2] * Ps[r][:, 2])) for r in Yn)
    yy = sum(float(np.sum(Yn[r][:, 2] ** 2)) for r in Yn)
    pp = sum(float(np.sum(Ps[r][:, 2] ** 2)) for r in Yn)
    assert -0.9 < yp / math.sqrt(yy * pp) < -0.6          # a fixed 0.9 misses it
    f = Q.model_faults(Yn, Ps, sn, ids, kinds)
    assert [(x.kind, x.sensor, x.run) for x in f] == [("polarity", "S3", "*")]


class _Run:
    def __init__(self, rid, t, Y, fs):
        self.id, self.t, self.Y, self.fs, self.aa_hz = rid, t, Y, fs, 0.4 * fs
        self.fit0, self.zero = 0, np.zeros(Y.shape[1])


def test_a_spike_the_structures_motion_hides_is_found_against_the_model():
    """Accelerometers at 100 Hz in strong vibration during the passage (7 and 17 Hz, 40 noise
    SDs): the record's local scale rises with the motion and hides a 15-SD spike laid on one of
    them; the residual from the prediction keeps only the noise and finds it. The same records
    without the spike raise nothing, on the record or against the model."""
    fs = 100.0
    rng = np.random.default_rng(41)
    n = 800
    t = np.arange(n) / fs
    env = np.exp(-0.5 * ((t - 4.0) / 1.0) ** 2)
    sd = 0.3
    motion = np.column_stack([40 * sd * env * (np.sin(2 * np.pi * 7 * t + p) + 0.6 * np.sin(2 * np.pi * 17 * t + 2 * p))
                              for p in (0.0, 0.7, 1.9)])
    Y = motion + sd * rng.standard_normal((n, 3))
    ids, kinds = ["A1", "A2", "A3"], ["accel"] * 3
    kd = dict(zip(ids, kinds))
    assert Q.record_faults({"r": (t, Y)}, ids, kd, {"r": fs})[0] == []
    assert Q.residual_spikes([_Run("r", t, Y.copy(), fs)], ids, kinds, {"r": motion}) == []
    Ys = Y.copy()
    i = int(np.argmax(np.abs(motion[:, 1])))          # at the largest motion
    Ys[i, 1] += 15 * sd * np.sign(-motion[i, 1])
    assert Q.record_faults({"r": (t, Ys)}, ids, kd, {"r": fs})[0] == []     # hidden
    f = Q.residual_spikes([_Run("r", t, Ys.copy(), fs)], ids, kinds, {"r": motion})
    assert [(x.kind, x.sensor, x.index[0] <= i <= x.index[1]) for x in f] == [("spike", "A2", True)]


def pulse_record(seed, width_s=0.03, size=20.0, fs=200.0, aa=80.0, n_s=6.0, sigma=0.3):
    """An accelerometer record at 200 Hz behind an 80 Hz anti-alias filter (no band above
    1.4 times the corner) carrying the structure's pulse: a half-sine of ``width_s`` (an axle's
    short impact, e.g. over a restrained bearing) of ``size`` noise SDs at 2 s, through the
    filter with the noise (the benchmark's noise model, as :func:`accel_record`)."""
    rng = np.random.default_rng(seed)
    dt = 1e-4
    t_int = np.arange(0, n_s, dt)
    u = t_int - 2.0
    y = np.where((u >= 0) & (u <= width_s), np.sin(np.pi * np.clip(u, 0, width_s) / width_s),
                 0.0)
    sos = ss.butter(4, aa, fs=1 / dt, output="sos")
    imp = np.zeros(4000)
    imp[0] = 1
    h2 = float(np.sum(ss.sosfilt(sos, imp) ** 2))
    pulse = ss.sosfilt(sos, y)
    t = np.arange(int(n_s * fs)) / fs
    noise = ss.sosfilt(sos, rng.standard_normal(len(t_int)) * math.sqrt(0.7) * sigma
                       / math.sqrt(h2))
    yk = (np.interp(t, t_int, noise) + rng.standard_normal(len(t)) * math.sqrt(0.3) * sigma
          + size * sigma * np.interp(t, t_int, pulse) / np.max(pulse))
    return t, np.round(yk / 0.001) * 0.001


def test_a_pulse_through_the_filter_is_not_a_spike():
    """At 200 Hz behind an 80 Hz filter no band lies above the corner, and the structure's
    30 ms pulse of 20 noise SDs (rise and decay over six samples) departs from the running
    median and from the lines either side beyond the Hampel bound (in each of 20 seeds); but it
    holds no one level over its samples (its shoulders on either side of the peak), so it is
    the structure's (0 of 20 taken for a spike). Shorter pulses come closer to a level: at 20
    noise SDs, 1 of 20 at 25 ms, 5 at 20 ms, 3 at 16 ms, 17 at 12 ms (2.4 samples: a two-sample
    level), measured with ``pulse_record``'s seeds 41-60.
    Boxcars laid beside it (14 noise SDs, one and three samples, and 25 SDs over five) hold
    one level on the background and are found."""
    fs = 200.0
    for seed in (41, 42, 43):
        t, y = pulse_record(seed)
        cc = Q.check_channel(t, y, fs, "A1", "r1", aa_hz=80.0)
        assert cc.findings == [], [f.as_dict() for f in cc.findings]
        orig = Q._level_pulse            # the rule without the level test takes it for a spike
        try:
            Q._level_pulse = lambda *a, **k: True
            old = Q.check_channel(t, y, fs, "A1", "r1", aa_hz=80.0)
        finally:
            Q._level_pulse = orig
        assert any(f.kind == "spike" and 1.99 <= f.window_s[0] <= 2.03 for f in old.findings)
        y2 = y.copy()
        y2[600] += 14 * 0.3
        y2[800:803] -= 14 * 0.3
        y2[1000:1005] += 25 * 0.3
        cc = Q.check_channel(t, y2, fs, "A1", "r1", aa_hz=80.0)
        assert [(f.kind, f.index[0] <= 600 <= f.index[1] or f.index[0] <= 801 <= f.index[1]
                 or f.index[0] <= 1002 <= f.index[1]) for f in cc.findings] == [("spike", True)] * 3


def test_a_weak_burst_on_a_strain_gauge_is_found():
    """A burst of four samples at 6.5 noise SDs each, where no one sample clears the Hampel
    bound with any margin (k = 5.3 for 1000 samples), laid before, during and after the passage
    on six records (18 bursts): the burst statistic (its mean against the background
    interpolated across it, 6.5 / 0.73 = 8.9 scales against k_b = 5.6) and its level test find
    at least 16, and mask them; nothing else is raised. Measured: 17 of 18 (the one missed lies
    on the record's steepest fall, 1.3 noise SDs a sample, where one jump of the slope fits it
    within the level test's margin). The single-sample rule alone (``bursts=False``) finds at
    most 2 (measured 0). Fault-free records raise nothing with the burst test on
    (``test_fault_free_records_raise_nothing``)."""
    sd = 0.7
    found = found_old = 0
    for seed in (3, 4, 5, 6, 7, 8):
        t, y = record(seed)
        for i0 in (120, 330, 700):            # before the vehicle, under the axles, after
            y2 = y.copy()
            y2[i0:i0 + 4] += 6.5 * sd * (1 if seed % 2 else -1)
            cc = Q.check_channel(t, y2, FS, "S1", "r1")
            hit = [f for f in cc.findings if f.kind == "spike"
                   and f.index[0] <= i0 + 1 and f.index[1] >= i0 + 2]
            assert len(cc.findings) == len(hit) <= 1, [f.as_dict() for f in cc.findings]
            if hit:
                found += 1
                assert cc.mask[i0:i0 + 4].all() and cc.mask.sum() <= 4 + 2 + 2
            old = Q.check_channel(t, y2, FS, "S1", "r1", bursts=False)
            found_old += any(f.kind == "spike" for f in old.findings)
    assert found >= 16 and found_old <= 2, (found, found_old)


def test_burst_weights_pass_a_quadratic_background():
    """The burst statistic's weights: the window's mean less the quadratic fitted to six
    samples either side, so any quadratic background gives zero, a unit boxcar over the window
    gives one, and white noise gives |c| (0.73 for four samples)."""
    for w in Q.BURST_WIDTHS:
        c = Q.burst_weights(w)
        x = np.arange(len(c), dtype=float)
        for poly in (np.ones_like(x), x, x ** 2):
            assert abs(float(c @ poly)) < 1e-9 * float(np.abs(poly).max())
        box = np.zeros(len(c))
        box[Q.BURST_SIDE:Q.BURST_SIDE + w] = 1.0
        assert float(c @ box) == pytest.approx(1.0, abs=1e-12)
    assert np.linalg.norm(Q.burst_weights(4)) == pytest.approx(0.7296, abs=1e-3)


def test_a_residual_spike_at_the_models_step_is_the_structures():
    """At 200 Hz behind an 80 Hz filter an axle's entry steps the acceleration within a
    sample. A prediction one sample late leaves the step in the residual as one sample of 10
    noise SDs (where the record's own departure stays under the bound): the residual test would take it for a spike, but it lies at a step of the
    prediction (``at_model_step``), so it is the structure's. The rule holds at the step alone
    (within ``STEP_REACH`` samples), not where the prediction oscillates after it."""
    fs = 200.0
    rng = np.random.default_rng(7)
    n = 1200
    t = np.arange(n) / fs
    sd = 0.3
    i_step = 400
    shape = np.where(np.arange(n) >= i_step, -10.0 * sd * np.exp(-(np.arange(n) - i_step) / 60.0)
                     * np.cos(2 * np.pi * 6.0 * (np.arange(n) - i_step) / fs), 0.0)
    late = np.roll(shape, 1)
    late[:1] = 0.0
    Y = (shape + sd * rng.standard_normal(n))[:, None]
    P = {"r": late[:, None]}
    assert Q.at_model_step(late, i_step, i_step, sd, fs)
    assert not Q.at_model_step(late, 900, 900, sd, fs)
    orig = Q.at_model_step
    try:                                          # without the rule: a false spike
        Q.at_model_step = lambda *a, **k: False
        old = Q.residual_spikes([_Run("r", t, Y.copy(), fs)], ["A1"], ["accel"], P)
    finally:
        Q.at_model_step = orig
    assert [(f.kind, f.index[0] <= i_step <= f.index[1]) for f in old] == [("spike", True)]
    assert Q.residual_spikes([_Run("r", t, Y.copy(), fs)], ["A1"], ["accel"], P) == []
    # the rule is the step's alone: nowhere else does the prediction step (its oscillation
    # after the entry moves steadily), so a spike anywhere else stays a spike
    near = [i for i in range(n) if Q.at_model_step(late, i, i, sd, fs)]
    assert near and min(near) >= i_step - Q.STEP_REACH and max(near) <= i_step + Q.STEP_REACH + 1
