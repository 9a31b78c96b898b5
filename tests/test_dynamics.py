"""Coupled dynamics against exact and independent solutions."""
import functools
import warnings

import numpy as np
import pytest

from grillage_lib.assembly import assemble
from grillage_lib.dynamics import RoadTracks, simulate
from grillage_lib.files.bridge_file import bridge_from_dict
from grillage_lib.reference import fryba_moving_force, sprung_mass_on_beam
from grillage_lib.vehicles import Vehicle

L, E, I, m = 25.0, 29.43e9, 2.9, 2303.0     # the interfaces page's beam = Yang and Yau (1997)
EI = E * I
P = 1.0e5
F1 = np.pi / (2 * L**2) * np.sqrt(EI / m)


def beam_model(ratio="0 %", n_long=28):
    doc = {"bridge": {"name": "beam", "span": "25 m"},
           "girders": [{"y": "0 m", "E": "29.43 GPa", "I": "2.9 m^4", "G": "11.3 GPa",
                        "J": "0.05 m^4", "mass": "2303 kg/m", "z_na": "30 in"}],
           "mesh": {"n_long": n_long}, "damping": {"ratio": ratio}}
    return assemble(bridge_from_dict(doc))


def force(p=P):
    return Vehicle("force", "moving_force", np.array([0.0]), np.array([0.0]), np.array([p]))


def sprung(mv, kv, cv=0.0):
    return Vehicle("sprung", "sprung_mass", np.array([0.0]), np.array([0.0]),
                   np.array([mv * 9.80665]), M=np.array([[mv]]), K=np.zeros((1, 1)),
                   C=np.zeros((1, 1)), tire_B=np.array([[1.0]]), tire_k=np.array([kv]),
                   tire_c=np.array([cv]), body_z_B=np.array([[1.0]]), body_names=("body",))


def fryba_midspan(t, v):
    return fryba_moving_force(t, L / 2, v, L, EI, m, P)


def run(model, vehicle, v, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate(model, vehicle, v, **kw)


@pytest.mark.parametrize("alpha", [0.05, 0.15, 0.3, 0.5])
@pytest.mark.parametrize("method", ["modal", "full"])
def test_moving_force_matches_fryba(alpha, method):
    # tolerance 0.5 % of peak (acceptance); the residual is time-stepping error, O(dt^2)
    v = alpha * 2 * F1 * L
    r = run(beam_model(), force(), v, dt_s=min(1e-3, L / v / 800), method=method,
            approach_m=0.0, free_vibration_s=0.1, cutoff_hz=2000.0)
    exact = fryba_midspan(r.time_s, v)
    assert np.max(np.abs(r.disp["mid_g1"] - exact)) < 5e-3 * np.max(np.abs(exact))


def test_newmark_second_order():
    # in the asymptotic range (modes kept have w dt << 1: 61 Hz at dt 0.4 ms gives 0.15)
    model = beam_model()
    v = 0.3 * 2 * F1 * L
    base = 4e-4
    res = {}
    for k in (1, 2, 4, 32):
        r = run(model, force(), v, dt_s=base / k, approach_m=0.0, free_vibration_s=0.05,
                n_modes=2)
        res[k] = r.disp["mid_g1"][::k][: int(0.1 / base)]
    e1 = np.max(np.abs(res[1] - res[32]))
    e2 = np.max(np.abs(res[2] - res[32]))
    e4 = np.max(np.abs(res[4] - res[32]))
    # halving dt quarters the error (second order); 3.5..4.5 allows the reference's own error
    assert 3.5 < e1 / e2 < 4.6 and 3.5 < e2 / e4 < 4.6, (e1 / e2, e2 / e4)


def test_free_vibration_conserves_energy():
    # average-acceleration Newmark conserves the energy of undamped linear free vibration exactly
    model = beam_model()
    v = 0.2 * 2 * F1 * L
    r = run(model, force(), v, dt_s=2e-4, approach_m=0.0, free_vibration_s=10 / F1, n_modes=8)
    q = r.modal_state
    w = 2 * np.pi * r.frequencies_hz
    energy = 0.5 * (q[:, :, 1] ** 2 + (w * q[:, :, 0]) ** 2).sum(axis=1)
    after = r.time_s > L / v + 2 * r.dt_s
    e = energy[after]
    assert np.max(np.abs(e / e[0] - 1)) < 1e-6


@pytest.mark.parametrize("fv_hz,label", [(10.0, "interaction"), (None, "yang_yau")])
def test_sprung_mass_against_independent_solution(fv_hz, label):
    mv = 0.1 * m * L                                     # vehicle/span mass ratio 0.1
    kv = mv * (2 * np.pi * fv_hz) ** 2 if fv_hz else 1595e3   # Yang & Yau: 1595 kN/m, 5750 kg
    if not fv_hz:
        mv = 5750.0
    v = 100 / 3.6
    t_end = L / v
    tr, wr, ar = sprung_mass_on_beam(L, EI, m, v, mv, kv, n_modes=12)
    # both solutions keep the same 12 modes (the body acceleration feels the higher modes under
    # the wheel: truncating one and not the other costs ~2.6 % of its peak)
    r = run(beam_model(), sprung(mv, kv), v, dt_s=1e-4, approach_m=0.0, free_vibration_s=0.0,
            cutoff_hz=2500.0)
    assert r.n_modes == 12
    sel = r.time_s <= t_end
    w = np.interp(tr, r.time_s[sel], r.disp["mid_g1"][sel])
    a = np.interp(tr, r.time_s[sel], r.body_a_m_s2[sel, 0])
    assert np.max(np.abs(w - wr)) < 0.01 * np.max(np.abs(wr)), label
    assert np.max(np.abs(a - ar)) < 0.01 * np.max(np.abs(ar)), label


def test_contact_loss_is_detected_and_force_never_tensile():
    model = beam_model(ratio="2 %")
    mv = 2000.0
    veh = sprung(mv, mv * (2 * np.pi * 3.0) ** 2)
    x = np.linspace(-10, 40, 5001)
    bump = np.where((x > 2) & (x < 2.3), 0.12, 0.0)          # a 120 mm step up and down
    road = RoadTracks(x, bump, bump)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = simulate(model, veh, 20.0, dt_s=2e-4, road=road, approach_m=5.0,
                     free_vibration_s=0.2, cutoff_hz=200.0)
    assert r.lost_contact, "a 120 mm bump at 20 m/s must throw a 3 Hz quarter car off the road"
    assert any("lost contact" in str(w.message) for w in caught)
    assert r.wheel_force_n.min() >= 0.0
    assert np.all(r.iterations < 50)


def test_time_step_guard_warns():
    with pytest.warns(UserWarning, match="exceeds 1/\\(20 f\\)"):
        simulate(beam_model(), force(), 30.0, dt_s=5e-3, f_max_hz=16.0, free_vibration_s=0.0)


@functools.lru_cache(maxsize=None)
def riding_mass_reference(ms, ks, mu, v, n_modes):
    """The independent ODE solution of the riding-mass case, computed once for both paths."""
    return sprung_mass_on_beam(L, EI, m, v, ms, ks, unsprung_kg=mu, n_modes=n_modes)


@pytest.mark.parametrize("method", ["modal", "full"])
def test_rigid_contact_riding_mass_against_independent_solution(method):
    """A sprung body on a suspension whose unsprung mass rides the deck (rigid contact):
    the bridge receives the riding mass's inertia too. Reference: analytic beam modes, the mass
    matrix (I + m_u phi phi^T) of the modes under the moving mass (convective terms neglected in
    both), DOP853 at rtol 1e-11."""
    from grillage_lib.vehicles import AxleSpec, sprung_mass

    mu, ms = 0.1 * m * L, 1000.0
    ks = ms * (2 * np.pi * 5.0) ** 2
    veh = sprung_mass([AxleSpec(x_m=0.0, sprung_mass_kg=ms, suspension_k=ks,
                                unsprung_mass_kg=mu)])
    assert veh.rigid_contact.all() and veh.wheel_rigid_mass_kg.sum() == pytest.approx(mu)
    v, n_modes = 100 / 3.6, 12
    t_end = L / v
    W = (ms + mu) * 9.80665
    t, w_ref, _ = riding_mass_reference(ms, ks, mu, v, n_modes)
    r = run(beam_model(), veh, v, dt_s=1e-4, approach_m=0.0, free_vibration_s=0.0,
            cutoff_hz=2500.0, method=method)
    assert method == "full" or r.n_modes == n_modes
    sel = r.time_s <= t_end
    w = np.interp(t, r.time_s[sel], r.disp["mid_g1"][sel])
    assert np.max(np.abs(w - w_ref)) < 0.01 * np.max(np.abs(w_ref))
    # the riding mass matters: a moving force of the same weight differs by more than 1 %
    rf = run(beam_model(), force(W), v, dt_s=1e-4, approach_m=0.0, free_vibration_s=0.0,
             cutoff_hz=2500.0)
    wf = np.interp(t, rf.time_s[rf.time_s <= t_end], rf.disp["mid_g1"][rf.time_s <= t_end])
    assert np.max(np.abs(wf - w_ref)) > 0.01 * np.max(np.abs(w_ref))


def test_run_toward_minus_x_mirrors_plus_x():
    # a uniform beam line is symmetric about midspan: the -x run is the +x run mirrored
    model = beam_model(ratio="2 %")
    veh = sprung(3000.0, 3000.0 * (2 * np.pi * 3) ** 2)
    a = run(model, veh, 25.0, dt_s=5e-4, free_vibration_s=0.2)
    b = run(model, veh, 25.0, dt_s=5e-4, free_vibration_s=0.2, direction=-1)
    assert np.allclose(b.front_axle_x_m, L - a.front_axle_x_m)
    assert np.max(np.abs(a.disp["mid_g1"] - b.disp["mid_g1"])) < 1e-9 * np.abs(a.disp["mid_g1"]).max()


@pytest.mark.parametrize("method", ["modal", "full"])
def test_run_toward_minus_x_over_the_mirrored_road_mirrors_plus_x_with_tire_damping(method):
    """A -x run over the mirrored road is the +x run mirrored (the beam line is symmetric about
    midspan), tire damping included: the road's rate under a wheel and the convective part of
    the deck's velocity there are slopes times the signed travel dx/dt, -speed on a -x run.
    With the speed unsigned the tire damper pushed the wrong way on every slope, and the
    midspan deflections differed by 9e-4 of their peak (measured); this asserts 1e-9."""
    model = beam_model(ratio="2 %")
    mv = 3000.0
    kv = mv * (2 * np.pi * 3) ** 2
    veh = sprung(mv, kv, cv=0.3 * 2 * np.sqrt(kv * mv))
    x = np.linspace(-20.0, L + 20.0, 9001)
    s = np.clip((x - 4.0) / 0.5, 0.0, 1.0)
    z = 0.01 * (3 * s ** 2 - 2 * s ** 3)                      # a 10 mm smooth step at x = 4 m
    a = run(model, veh, 20.0, dt_s=5e-4, free_vibration_s=0.2, road=RoadTracks(x, z, z),
            approach_m=5.0, cutoff_hz=200.0, method=method)
    zm = np.interp(L - x, x, z)                                # the same step at x = L - 4 m
    b = run(model, veh, 20.0, dt_s=5e-4, free_vibration_s=0.2, road=RoadTracks(x, zm, zm),
            approach_m=5.0, cutoff_hz=200.0, direction=-1, method=method)
    peak = np.abs(a.disp["mid_g1"]).max()
    assert np.max(np.abs(a.disp["mid_g1"] - b.disp["mid_g1"])) < 1e-9 * peak
    assert np.max(np.abs(a.wheel_force_n - b.wheel_force_n)) < 1e-9 * np.abs(a.wheel_force_n).max()


def test_tractor_semitrailer_run_converges_every_step():
    from conftest import ROOT
    from grillage_lib.files.bridge_file import load_bridge
    from grillage_lib.files.vehicle_file import load_vehicle

    model = assemble(load_bridge(ROOT / "data" / "bridges" / "i287_span_092ft.toml"))
    veh = load_vehicle(ROOT / "data" / "vehicles" / "hs20_tractor_semitrailer.toml")
    r = run(model, veh, 40 * 0.44704, road="A", seed=3, dt_s=1e-3, max_iter=50)
    # the fixed point on leaf-spring hysteresis and contact closes within the limit at every step
    assert r.iterations[1:].max() < 50 and r.iterations[1:].min() >= 1
    # static equilibrium at the start: the wheel forces carry the weight (HS20: 72 kip, 0.1 %)
    assert r.wheel_force_n[0].sum() == pytest.approx(72 * 4448.2216152605, rel=1e-3)
    # on the approach, before the bridge, the road alone moves the wheels: forces stay positive
    assert r.wheel_force_n.min() > 0


@pytest.mark.parametrize("vehicle_file", ["hs20.toml", "hs20_sprung.toml"])
def test_free_vibration_after_the_crossing_is_each_modes_damped_oscillation(vehicle_file):
    """Once the last axle has left the deck, every mode is a free damped oscillator: from its
    state at that step, q(t) = exp(-z w t) (q0 cos wd t + (v0 + z w q0) / wd sin wd t). The
    kernel's steps with no wheel on the deck skip the wheel terms, so this checks them against
    the closed form. Newmark's average acceleration keeps the amplitude and lengthens the
    period by (w dt)^2 / 12 (8e-5 for 5 Hz at 1 ms): over 3 s of a 69 ft bridge's first two
    modes the phase drifts by under 2e-2 rad, so 2 % of the amplitude bounds the difference."""
    from pathlib import Path

    from grillage_lib.files.bridge_file import load_bridge
    from grillage_lib.files.vehicle_file import load_vehicle
    root = Path(__file__).resolve().parents[1]
    b = load_bridge(root / "data" / "bridges" / "span_069ft.toml")
    v = load_vehicle(root / "data" / "vehicles" / vehicle_file)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = simulate(assemble(b), v, 20.0, dt_s=1e-3, free_vibration_s=3.0, method="modal",
                     cutoff_hz=40.0)
    off = np.nonzero(r.front_axle_x_m - v.wheel_x_m.max() > b.span_m + 1e-9)[0][0]
    t = r.time_s[off:] - r.time_s[off]
    from grillage_lib.modal import modal_damping_ratios
    w = 2 * np.pi * r.frequencies_hz[:2]
    z = modal_damping_ratios(b.damping, 2 * np.pi * r.frequencies_hz)[:2]
    for j in range(2):
        q0, v0 = r.modal_state[off, j, 0], r.modal_state[off, j, 1]
        wd = w[j] * np.sqrt(1 - z[j] ** 2)
        q = np.exp(-z[j] * w[j] * t) * (q0 * np.cos(wd * t)
                                         + (v0 + z[j] * w[j] * q0) / wd * np.sin(wd * t))
        amp = np.abs(r.modal_state[off:, j, 0]).max()
        assert amp > 0
        assert np.abs(r.modal_state[off:, j, 0] - q).max() <= 2e-2 * amp, (j, np.abs(r.modal_state[off:, j, 0] - q).max() / amp)
