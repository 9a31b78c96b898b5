"""The diagnosis's forward model beyond the simulations: the quasi-static crossing (the lane
scan's model), the path scan itself, and the bound on the simulated free vibration."""
import math
from pathlib import Path

import numpy as np
import pytest

from grillage_lib.diagnosis import mechanisms as MM
from grillage_lib.diagnosis.forward import FREE_DECAY, Forward, RunSetting, SensorSpec, sample
from grillage_lib.diagnosis.locate import Noise, RunData
from grillage_lib.diagnosis.select import Problem
from grillage_lib.files.bridge_file import bridge_from_dict, load_bridge
from grillage_lib.files.vehicle_file import load_vehicle
from grillage_lib.reference import beam_point_load_deflection
from grillage_lib.vehicles import Vehicle

ROOT = Path(__file__).resolve().parents[1]
MPH = 0.44704


def test_quasi_static_crossing_is_the_beam_influence_line(beam_doc):
    """Two wheel loads walking over the single beam line (the conftest's 25 m beam), both
    ways: the midspan deflection and a bottom-flange strain at L/3 against the simply
    supported beam's influence lines, P b x (L^2 - b^2 - x^2) / (6 L EI) and M z_na / EI. The beam's
    Hermite elements are exact for point loads anywhere (tests/test_beam.py), so only
    round-off remains: tolerance 1e-9 of the peak (the strain while no wheel is on the gauge's
    element, where the element's cubic is not the loaded beam's curve)."""
    b = bridge_from_dict(beam_doc)
    L, EI, z_na = b.span_m, b.girders[0].E_pa * b.girders[0].I_m4, b.girders[0].z_na_m
    xs = L / 3
    sens = [SensorSpec("d", "disp", 0, L / 2, 0.0, 0.0, 1.0, "m"),
            SensorSpec("e", "strain", 0, xs, 0.0, 0.0, 1.0, "strain"),
            SensorSpec("a", "accel", 0, L / 2, 0.0, 0.0, 1.0, "m/s^2")]
    fw = Forward(sens, 40.0, {})
    P = np.array([1.0e5, 0.6e5])
    veh = Vehicle("two loads", "moving_force", wheel_x_m=[0.0, 4.3], wheel_y_m=[0.0, 0.0],
                  wheel_static_n=P)
    v = 7.0
    tau = np.linspace(0.0, (L + 4.3) / v, 157)
    for direction in (1, -1):
        out = fw.quasi_static(b, (), veh, v, 0.0, direction, tau)
        x_front = v * tau if direction == 1 else L - v * tau
        a = x_front[:, None] - direction * veh.wheel_x_m[None, :]       # each wheel's position
        on = (a >= 0) & (a <= L)
        ac = np.clip(a, 0.0, L)
        w = np.sum(np.where(on, P * beam_point_load_deflection(L / 2, ac, L, EI, 1.0), 0.0), 1)
        M = np.where(ac <= xs, ac * (L - xs) / L, xs * (L - ac) / L)
        eps = np.sum(np.where(on, P * M, 0.0), 1) * z_na / EI
        assert np.max(np.abs(out[:, 0] - w)) <= 1e-9 * np.max(np.abs(w))
        # a strain reads the element's curvature, exact while no wheel is on that element
        # (between loads the moment is linear along it)
        h = b.span_m / beam_doc["mesh"]["n_long"]
        clear = np.all(~on | (np.abs(a - xs) > h), axis=1)
        assert clear.sum() > 100
        assert np.max(np.abs(out[clear, 1] - eps[clear])) <= 1e-9 * np.max(np.abs(eps))
        assert np.all(out[:, 2] == 0.0)         # no quasi-static acceleration


def _blank_path_run(lane_m, shift_s, fs=100.0, seed=11, noise=0.4e-6):
    """A run on the 69 ft bridge recorded by the dynamic route (modal integration with the
    static correction and the anti-alias filter, 25 mph), its path note blank."""
    b = load_bridge(ROOT / "data" / "bridges" / "span_069ft.toml")
    v = load_vehicle(ROOT / "data" / "vehicles" / "hs20.toml")
    xs = (0.5, 0.5, 0.5, 0.5, 0.5, 0.3, 0.7)
    sens = [SensorSpec(f"s{i}", "strain", k % b.n_girders, f * b.span_m,
                       b.girders[k % b.n_girders].y_m, 0.0, 1e-6, "microstrain")
            for i, (k, f) in enumerate(zip((0, 1, 2, 3, 4, 1, 3), xs))]
    aa = 0.4 * fs
    fw = Forward(sens, aa, {"r": aa})
    resp = fw.response(b, ("truth",), "r", RunSetting(v, 25 * MPH, lane_m, 1), 3.0)
    t = np.arange(0, 2.0 + resp.t_cross + 3.0, 1 / fs)
    P, _ = sample(resp, t - shift_s)
    rng = np.random.default_rng(seed)
    Y = P + noise * rng.standard_normal(P.shape)
    run = RunData("r", t, Y, fs, aa, "hs20", 25 * MPH, float("nan"), 1)
    run.zero = np.zeros(len(sens))
    run.speed = 25 * MPH
    ctx = MM.Context(b, None, sens, {"r": v}, [run])
    prob = Problem(ctx, Forward(sens, aa, {"r": aa}),
                   Noise(np.full(len(sens), noise), np.ones(len(sens))))
    return prob, MM.realise(ctx, []), run


@pytest.mark.parametrize("lane_in", [60.0, 150.0, 222.0])
def test_lane_scan_places_a_dynamic_crossing(lane_in):
    """The quasi-static scan (another route: influence surfaces, no inertia) places the path
    of a dynamically simulated crossing to its grid step (0.05 m) and the arrival to one
    sample of its low-passed rate (the scan's resolution; the simulations refine both)."""
    prob, st, run = _blank_path_run(lane_in * 0.0254, 2.137)
    lane, arrival = prob.scan_lane(st, run)
    q = max(1, int(run.fs // (8.0 * 0.5 * prob.fw.first_frequency(st.bridge, st.bkey))))
    assert abs(lane - lane_in * 0.0254) <= 0.05 + 1e-9, (lane, lane_in * 0.0254)
    assert abs(arrival - 2.137) <= q / run.fs + 1e-9, arrival


def test_free_vibration_bound_changes_the_record_below_its_share():
    """The free vibration after a crossing is simulated until the slowest integrated mode has
    decayed to FREE_DECAY (1e-4) of its amplitude; the later samples hold the last value.
    Against the same run simulated over the whole record: every sample within 2 FREE_DECAY of
    the channel's peak (the envelope bound, doubled for the beat of modes of nearly equal
    decay), while the bounded simulation is shorter."""
    b = load_bridge(ROOT / "data" / "bridges" / "span_069ft.toml")
    v = load_vehicle(ROOT / "data" / "vehicles" / "hs20.toml")
    sens = [SensorSpec("e", "strain", 2, b.span_m / 2, b.girders[2].y_m, 0.0, 1e-6, "ue"),
            SensorSpec("a", "accel", 1, b.span_m / 2, b.girders[1].y_m, 0.0, 1.0, "m/s^2")]
    fw = Forward(sens, 40.0, {"r": 40.0})
    rs = RunSetting(v, 30 * MPH, b.centre_y_m, 1)
    t_after = 40.0
    bounded = fw.response(b, ("k",), "r", rs, t_after)
    e = fw.entry(b, ("k",))
    assert bounded.tau[-1] < bounded.t_cross + t_after - 1.0
    e.decay_s = math.inf
    full = fw.response(b, ("k",), "r", RunSetting(v, 30 * MPH, b.centre_y_m, 1, key=("full",)),
                       t_after)
    assert full.tau[-1] >= full.t_cross + t_after - 0.01
    P1, _ = sample(bounded, full.tau)
    for j in range(2):
        peak = np.abs(full.P[:, j]).max()
        assert np.abs(P1[:, j] - full.P[:, j]).max() <= 2 * FREE_DECAY * peak, j
