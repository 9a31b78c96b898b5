"""The modal path's residual flexibility in the coupling, on a long, flexible span.

A 69 m beam line (first frequency 2 Hz) keeps only 4 modes below the default cut-off (48 Hz):
the wheel must still feel the flexibility of the modes left out."""
import warnings

import numpy as np
import pytest

from grillage_lib.assembly import assemble
from grillage_lib.dynamics import modal_floor, residual_wheel_flexibility, simulate
from grillage_lib.files.bridge_file import bridge_from_dict
from grillage_lib.modal import solve_modes
from grillage_lib.reference import sprung_mass_on_beam
from grillage_lib.vehicles import Vehicle

E, I, m = 29.43e9, 2.9, 2303.0       # the interfaces page's beam (Yang and Yau 1997)
EI = E * I
F1 = 2.0
L = float(np.sqrt(np.pi / (2 * F1) * np.sqrt(EI / m)))   # pi/(2 L^2) sqrt(EI/m) = F1: 69.1 m
G = 9.80665


def long_beam(n_long=40):
    doc = {"bridge": {"name": "long beam", "span": f"{L} m"},
           "girders": [{"y": "0 m", "E": "29.43 GPa", "I": "2.9 m^4", "G": "11.3 GPa",
                        "J": "0.05 m^4", "mass": "2303 kg/m", "z_na": "30 in"}],
           "mesh": {"n_long": n_long}, "damping": {"ratio": "0 %"}}
    return assemble(bridge_from_dict(doc))


def sprung(mv, kv):
    return Vehicle("sprung", "sprung_mass", np.array([0.0]), np.array([0.0]),
                   np.array([mv * G]), M=np.array([[mv]]), K=np.zeros((1, 1)),
                   C=np.zeros((1, 1)), tire_B=np.array([[1.0]]), tire_k=np.array([kv]),
                   tire_c=np.array([0.0]), body_z_B=np.array([[1.0]]), body_names=("body",))


def _residual_along(model, modes, x, y=0.0):
    """F_r of one wheel at the positions x (m along the span), as the coupling sees it."""
    from grillage_lib.dynamics import _free_operator

    yy = np.full_like(x, y)
    d, c, _ = _free_operator(model, x, yy)
    return residual_wheel_flexibility(model, modes.shapes, modes.omega, x[:, None],
                                      yy[:, None], c[:, None, :])[:, 0, 0]


def test_residual_flexibility_is_the_analytic_static_minus_modal_sum():
    """F_r at the wheel = a^2 b^2 / (3 L EI) (static flexibility of a simply supported beam,
    Gere and Goodno, App. D) minus the kept modes' sum (2/(mL)) sin^2(j pi a/L) / w_j^2
    (analytic modes). At the nodes Hermite elements give the exact static flexibility and the
    4 modes of 40 elements are within 1e-5 of the analytic frequencies: 2e-4 of the peak
    residual is a margin over the 5e-5 measured. The residual is a small share of the
    static flexibility (0.5 % at midspan), so it is compared with itself, not with that."""
    model = long_beam()
    modes = solve_modes(model, 4)
    h = L / 40
    x = np.arange(-8, 40 * 8 + 9) * (h / 8)              # every 8th point a node
    Fr = _residual_along(model, modes, x)
    a = np.clip(x, 0.0, L)
    j = np.arange(1, 5)[:, None]
    w_j = (j * np.pi / L) ** 2 * np.sqrt(EI / m)
    modal = (2 / (m * L) * np.sin(j * np.pi * a / L) ** 2 / w_j**2).sum(axis=0)
    exact = a**2 * (L - a) ** 2 / (3 * L * EI) - modal
    assert np.max(exact) < 0.01 * L**3 / (48 * EI)
    node = np.arange(x.size) % 8 == 0
    assert np.max(np.abs(Fr - exact)[node]) < 2e-4 * np.max(exact)
    assert np.all(Fr[(x < 0) | (x > L)] == 0.0)


def test_residual_flexibility_exact_at_every_position_on_a_grid():
    """On a five-girder grid with two wheels off the girder lines (one on an overhang), the
    per-step F_r (a cubic per element, 4 x 4 per pair of elements) equals l_i^T R l_k
    evaluated directly with R = K^-1 - Phi W^-2 Phi^T from a dense inverse, to 1e-10 of its
    peak (round-off), at positions that are not sampled anywhere else (random, seeded)."""
    from grillage_lib.dynamics import _free_operator

    doc = {"bridge": {"name": "grid", "span": "20 m", "deck_left_y": "-1 m",
                      "deck_right_y": "11 m"},
           "girders": [{"y": f"{y} m", "E": "29.43 GPa", "I": "0.58 m^4", "G": "11.3 GPa",
                        "J": "0.01 m^4", "mass": "460 kg/m", "z_na": "30 in"}
                       for y in (0.0, 2.5, 5.0, 7.5, 10.0)],
           "transverse": {"E": "25 GPa", "thickness": "0.2 m"},
           "mesh": {"n_long": 12}, "damping": {"ratio": "0 %"}}
    model = assemble(bridge_from_dict(doc))
    modes = solve_modes(model, 6)
    rng = np.random.default_rng(7)
    x = np.sort(rng.uniform(-2.0, 24.0, 300))
    X = np.column_stack([x, x - 3.7])
    Y = np.broadcast_to(np.array([1.25, -0.6]), X.shape)
    d, c, _ = _free_operator(model, X.ravel(), Y.ravel())
    c = c.reshape(X.shape + (-1,))
    d = d.reshape(X.shape + (-1,))
    Fr = residual_wheel_flexibility(model, modes.shapes, modes.omega, X, Y, c)
    R = np.linalg.inv(model.K.toarray()) - (modes.shapes / modes.omega**2) @ modes.shapes.T
    ref = np.zeros_like(Fr)
    for n in range(x.size):
        l = np.zeros((2, model.n_free))
        for i in range(2):
            ok = d[n, i] >= 0
            np.add.at(l[i], d[n, i][ok], c[n, i][ok])
        ref[n] = l @ R @ l.T
    assert np.max(np.abs(ref)) > 0.0
    assert np.max(np.abs(Fr - ref)) < 1e-10 * np.max(np.abs(ref))


@pytest.fixture(scope="module")
def crossing():
    """Vehicle / span mass 0.15, body on a 2 Hz spring (rigid contact), 30 m/s, smooth road."""
    mv = 0.15 * m * L
    kv = mv * (2 * np.pi * 2.0) ** 2
    v = 30.0
    # independent reference: 20 analytic modes (those above are 0.03 % of the body
    # acceleration), DOP853 at rtol 1e-6 with absolute tolerances scaled by each mode's
    # frequency for the velocities (3e-6 of the peak from rtol 1e-9, atol 1e-12)
    n = 20
    om = (np.arange(1, n + 1) * np.pi / L) ** 2 * np.sqrt(EI / m)
    atol = np.concatenate([np.full(n, 1e-9), 1e-9 * om, [1e-9, 1e-7]])
    t, w_ref, a_ref = sprung_mass_on_beam(L, EI, m, v, mv, kv, n_modes=n, rtol=1e-6,
                                          atol=atol, dt_out=1e-3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = simulate(long_beam(), sprung(mv, kv), v, dt_s=1e-4, approach_m=0.0,
                     free_vibration_s=0.0)
    sel = r.time_s <= L / v
    a = np.interp(t, r.time_s[sel], r.body_a_m_s2[sel, 0])
    w = np.interp(t, r.time_s[sel], r.disp["mid_g1"][sel])
    F = np.interp(t, r.time_s[sel], r.wheel_force_n[sel, 0])
    return r, (t, w_ref, a_ref, mv * G + mv * a_ref), (a, w, F)


def test_long_flexible_span_body_acceleration_against_independent_ode(crossing):
    """Default modal path (4 modes kept): body acceleration within 0.3 % of its peak, wheel
    force within 0.5 %, midspan deflection within 0.1 % (the acceptance limits; measured
    0.03 %, 0.001 % and 0.006 %). Without the residual flexibility the body acceleration is
    2.2 % off and this fails."""
    r, (t, w_ref, a_ref, F_ref), (a, w, F) = crossing
    assert r.n_modes == 4
    assert np.max(np.abs(a - a_ref)) < 3e-3 * np.max(np.abs(a_ref))
    assert np.max(np.abs(F - F_ref)) < 5e-3 * np.max(np.abs(F_ref))
    assert np.max(np.abs(w - w_ref)) < 1e-3 * np.max(np.abs(w_ref))


def test_stiff_grid_keeps_one_mode_per_girder_line():
    """A short, stiff five-girder deck (the beam's section split into five lines 2.5 m apart
    with a 0.2 m slab, first frequency 30 Hz, 17.9 m) has its first family of modes at 30.0,
    30.3, 32.1, 38.7 and 52.1 Hz: the fifth lies above the 48 Hz default cut-off. A force
    rolling on off-centre at 30 m/s sets each mode vibrating; the static correction holds a
    left-out mode's static share but not that free vibration, so with 4 modes the midspan
    deflections are 0.29 % of their peak off the full-DOF path (same step, every DOF), and
    the default path, which keeps one mode per girder line (modal_floor), must be within the
    acceptance limit of 0.1 % (measured against the full-DOF path: 0.016 % with 5 modes,
    0.29 % with 4; 0.017 % against the independent grid reference for a sprung mass,
    benchmarks/modal_accuracy.py)."""
    f1 = 30.0
    span = float(np.sqrt(np.pi / (2 * f1) * np.sqrt(EI / m)))
    ys = (0.0, 2.5, 5.0, 7.5, 10.0)
    doc = {"bridge": {"name": "stiff grid", "span": f"{span} m", "deck_left_y": "-1 m",
                      "deck_right_y": "11 m"},
           "girders": [{"y": f"{y} m", "E": "29.43 GPa", "I": f"{I / 5} m^4", "G": "11.3 GPa",
                        "J": "0.01 m^4", "mass": f"{m / 5} kg/m", "z_na": "30 in"} for y in ys],
           "transverse": {"E": "25 GPa", "thickness": "0.2 m"},
           "mesh": {"n_long": 40}, "damping": {"ratio": "0 %"}}
    model = assemble(bridge_from_dict(doc))
    assert modal_floor(model) == 5
    force = Vehicle("force", "moving_force", np.array([0.0]), np.array([0.0]),
                    np.array([100e3]))
    v, dt = 30.0, 1e-3 / f1
    runs = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name, kw in (("default", {}), ("four", {"n_modes": 4}), ("full", {"method": "full"})):
            runs[name] = simulate(model, force, v, dt_s=dt, approach_m=0.0,
                                  free_vibration_s=0.0, lane_offset_m=1.25, **kw)
    assert runs["default"].n_modes == 5
    sel = runs["full"].time_s <= span / v
    mids = [k for k in runs["full"].disp if k.startswith("mid_g")]
    ref = np.column_stack([runs["full"].disp[k][sel] for k in mids])

    def err(r):
        w = np.column_stack([r.disp[k][sel] for k in mids])
        return np.max(np.abs(w - ref)) / np.max(np.abs(ref))

    assert err(runs["default"]) < 1e-3
    assert err(runs["four"]) > 2e-3
