"""Benchmark: accuracy of the default modal path on long, flexible spans (residual flexibility).

A sprung mass (body on a spring whose lower end follows the deck, rigid contact, smooth road,
body frequency 2 Hz) crosses a simply supported bridge whose first frequency is 2, 3, 5, 10, 20
or 30 Hz, with vehicle / span mass 0.05, 0.15 or 0.3, at 15 or 30 m/s. Two bridges:

* ``beam``: the interfaces page's beam line (EI = 29.43 GPa x 2.9 m^4, 2303 kg/m; Yang and
  Yau 1997), its span chosen for the first frequency, ``f1 = pi / (2 L^2) sqrt(EI / m)``.
  Reference: the independent modal ODE of :func:`grillage_lib.reference.sprung_mass_on_beam`
  (the beam's analytic modes, 20 of them, DOP853 at rtol 1e-6 with the velocities' absolute
  tolerances scaled by each mode's frequency: 3e-6 of the body acceleration's peak from
  rtol 1e-9, atol 1e-12; the modes above the 20th are 0.03 % of it), which shares no code
  with the engine.
* ``grid``: the same deck split into five girder lines 2.5 m apart (each a fifth of the
  rigidity and the mass, so the first frequency is the beam's) joined by a 0.2 m slab, the
  vehicle off-centre at y = 1.25 m (between lines 1 and 2: torsion and the slab's bending are
  excited). Reference: :func:`grillage_lib.reference.sprung_mass_on_grid`, which shares only
  the assembled K and M with the engine (their assembly is verified by the static and modal
  tests): the massless DOFs condensed exactly, every mode from a dense ``eigh``, those up to
  1000 Hz integrated by DOP853 and those above static (1000 vs 3000 Hz: 3e-6 of the body
  acceleration's peak at 20 Hz), the deck point by its own shape functions. ``--full`` adds
  the engine's full-DOF path against it (a column ``full``).

The engine runs its default modal path (cut-off 3 x 16 Hz, static output correction) with and
without the residual flexibility in the coupling. Errors are the largest absolute difference
over the crossing divided by the reference's peak: body acceleration, midspan deflection (the
worst girder line) and wheel force. The time step is 1/1000 of the first period (at most
0.1 ms), so the Newmark error is far below the truncation error measured here.

The default modal path keeps at least one mode per girder line
(:func:`grillage_lib.dynamics.modal_floor`): on the grid at 30 Hz the fifth mode (52 Hz) lies
above the 48 Hz cut-off, and without it the midspan deflection was 0.29 % of its peak off.

Prints a table and one JSON line with the worst errors per bridge; ``--csv PATH`` writes the
rows too. ``--ref-cache DIR`` keeps each reference solution in DIR, keyed by the case and a
digest of the model's K and M (a grid reference takes from 20 s to several minutes). Run:
``.venv/bin/python benchmarks/modal_accuracy.py [--quick] [--bridges beam,grid]``
(quick: f1 in 2, 5, 20 Hz, one speed, 30 m/s).
"""
from __future__ import annotations

import argparse
import csv
import hashlib
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from grillage_lib.assembly import assemble  # noqa: E402
from grillage_lib.dynamics import simulate  # noqa: E402
from grillage_lib.files.bridge_file import bridge_from_dict  # noqa: E402
from grillage_lib.reference import sprung_mass_on_beam, sprung_mass_on_grid  # noqa: E402
from grillage_lib.vehicles import Vehicle  # noqa: E402

G_ACC = 9.80665                    # m/s^2, standard gravity (the engine's)
E_PA, I_M4, MASS_KG_M = 29.43e9, 2.9, 2303.0
EI = E_PA * I_M4
BODY_HZ = 2.0
N_LONG = 40
F1_HZ = (2.0, 3.0, 5.0, 10.0, 20.0, 30.0)
MASS_RATIOS = (0.05, 0.15, 0.3)
SPEEDS_M_S = (15.0, 30.0)
GRID_Y_M = (0.0, 2.5, 5.0, 7.5, 10.0)
GRID_LANE_M = 1.25
REF_MODES = 20
GRID_SPLIT_HZ = 1000.0   # grid reference: modes above respond statically
LIMITS = {"body_acc": 0.003, "midspan": 0.001, "wheel_force": 0.005}


def span_for(f1_hz: float) -> float:
    """Span (m) of the beam line with first frequency ``f1_hz``: pi/(2 L^2) sqrt(EI/m) = f1."""
    return float(np.sqrt(np.pi / (2 * f1_hz) * np.sqrt(EI / MASS_KG_M)))


def bridge_doc(span_m: float, kind: str) -> dict:
    """The beam line, or the same deck as five girder lines and a slab."""
    if kind == "beam":
        girders = [{"y": "0 m", "E": f"{E_PA} Pa", "I": f"{I_M4} m^4", "G": "11.3 GPa",
                    "J": "0.05 m^4", "mass": f"{MASS_KG_M} kg/m", "z_na": "30 in"}]
        doc = {"bridge": {"name": "beam", "span": f"{span_m} m"}, "girders": girders}
    else:
        n = len(GRID_Y_M)
        girders = [{"y": f"{y} m", "E": f"{E_PA} Pa", "I": f"{I_M4 / n} m^4", "G": "11.3 GPa",
                    "J": f"{0.05 / n} m^4", "mass": f"{MASS_KG_M / n} kg/m", "z_na": "30 in"}
                   for y in GRID_Y_M]
        doc = {"bridge": {"name": "grid", "span": f"{span_m} m", "deck_left_y": "-1 m",
                          "deck_right_y": "11 m"},
               "girders": girders, "transverse": {"E": "25 GPa", "thickness": "0.2 m"}}
    doc["mesh"] = {"n_long": N_LONG}
    doc["damping"] = {"ratio": "0 %"}
    return doc


def sprung(mass_kg: float, k_n_m: float) -> Vehicle:
    """One body on one spring; the spring's lower end follows the deck."""
    return Vehicle("sprung", "sprung_mass", np.array([0.0]), np.array([0.0]),
                   np.array([mass_kg * G_ACC]), M=np.array([[mass_kg]]), K=np.zeros((1, 1)),
                   C=np.zeros((1, 1)), tire_B=np.array([[1.0]]), tire_k=np.array([k_n_m]),
                   tire_c=np.array([0.0]), body_z_B=np.array([[1.0]]), body_names=("body",))


def _run(model, veh, v, dt, lane, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate(model, veh, v, dt_s=dt, approach_m=0.0, free_vibration_s=0.0,
                        lane_offset_m=lane, **kw)


def _histories(r, t):
    """Body acceleration, midspan deflections (every girder line) and wheel force at times t."""
    sel = r.time_s <= t[-1] + 0.5 * r.dt_s
    ts = r.time_s[sel]
    mids = [k for k in r.disp if k.startswith("mid_g")]
    return (np.interp(t, ts, r.body_a_m_s2[sel, 0]),
            np.column_stack([np.interp(t, ts, r.disp[k][sel]) for k in mids]),
            np.interp(t, ts, r.wheel_force_n[sel, 0]))


def _err(x, ref):
    return float(np.max(np.abs(x - ref)) / np.max(np.abs(ref)))


def _cached(cache, model, key, solve):
    """The reference ``solve()``, from ``cache`` (a folder, or None) when the same case on the
    same K and M was solved before."""
    if cache is None:
        return solve()
    h = hashlib.sha1(repr(key).encode())
    for A in (model.K.tocsr(), model.M.tocsr()):
        h.update(A.indptr.tobytes() + A.indices.tobytes() + A.data.tobytes())
    path = Path(cache) / f"ref_{h.hexdigest()[:16]}.npz"
    if path.exists():
        z = np.load(path)
        return tuple(z[f"a{i}"] for i in range(len(z.files)))
    out = solve()
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path, **{f"a{i}": x for i, x in enumerate(out)})
    return out


def case(kind: str, f1_hz: float, ratio: float, v: float, models: dict,
         full: bool = False, ref_cache=None) -> dict:
    L = span_for(f1_hz)
    mv = ratio * MASS_KG_M * L
    veh = sprung(mv, mv * (2 * np.pi * BODY_HZ) ** 2)
    dt = min(1e-4, 1e-3 / f1_hz)
    if (kind, f1_hz) not in models:
        models[(kind, f1_hz)] = assemble(bridge_from_dict(bridge_doc(L, kind)))
    model = models[(kind, f1_hz)]
    lane = 0.0 if kind == "beam" else GRID_LANE_M
    t0 = time.perf_counter()
    if kind == "beam":
        om = (np.arange(1, REF_MODES + 1) * np.pi / L) ** 2 * np.sqrt(EI / MASS_KG_M)
        atol = np.concatenate([np.full(REF_MODES, 1e-9), 1e-9 * om, [1e-9, 1e-7]])
        t, w_ref, a_ref = _cached(ref_cache, model, ("beam", L, v, mv, REF_MODES), lambda: (
            sprung_mass_on_beam(L, EI, MASS_KG_M, v, mv, veh.tire_k[0], n_modes=REF_MODES,
                                rtol=1e-6, atol=atol)))
        ref = (a_ref, w_ref[:, None], mv * G_ACC + mv * a_ref)   # F = W + m_s z''
    else:
        g = model.grid
        t, w_ref, a_ref, F_ref = _cached(
            ref_cache, model, ("grid", L, lane, v, mv, GRID_SPLIT_HZ, dt), lambda: (
                sprung_mass_on_grid(model.K, model.M, model.free, g.s_m, g.y_m, lane, v, mv,
                                    veh.tire_k[0], f_split_hz=GRID_SPLIT_HZ, dt_out=dt)))
        ref = (a_ref, w_ref, F_ref)
    ref_s = time.perf_counter() - t0
    row = {"bridge": kind, "f1_hz": f1_hz, "span_m": round(L, 2), "mass_ratio": ratio,
           "speed_m_s": v, "dt_s": dt, "ref_s": round(ref_s, 1)}
    runs = [("rf", {"residual_flexibility": True}), ("plain", {"residual_flexibility": False})]
    if full and kind == "grid":
        runs.append(("full", {"method": "full"}))
    for tag, kw in runs:
        r = _run(model, veh, v, dt, lane, **kw)
        a, w, F = _histories(r, t)
        if tag != "full":
            row["n_modes"] = int(r.n_modes)
        row[f"body_acc_{tag}"] = _err(a, ref[0])
        # midspan: the worst girder line, relative to the largest reference peak
        row[f"midspan_{tag}"] = float(np.max(np.abs(w - ref[1])) / np.max(np.abs(ref[1])))
        row[f"wheel_force_{tag}"] = _err(F, ref[2])
    return row


def tractor_check() -> dict:
    """Convergence check: the HS20 tractor-semitrailer over I-287 at 40 mph on the class A road
    of ``benchmarks/tractor_run.py`` (dt = 1 ms), default modal path with and without the
    residual flexibility against the full-DOF path (same step, same contact code). Errors over
    the crossing (first axle on to last axle off): every body's acceleration, every girder
    line's midspan deflection and every wheel's force, each relative to the full path's peak of
    that quantity."""
    from grillage_lib.files.bridge_file import load_bridge
    from grillage_lib.files.vehicle_file import load_vehicle
    from grillage_lib.road import road_for_run
    from grillage_lib.units import IN, MPH

    bridge = load_bridge(ROOT / "data" / "bridges" / "i287_span_092ft.toml")
    veh = load_vehicle(ROOT / "data" / "vehicles" / "hs20_tractor_semitrailer.toml")
    model = assemble(bridge)
    speed = 40 * MPH
    road = road_for_run("A", seed=1, x_min_m=-100 * IN - veh.wheel_x_m.max() - 1,
                        x_max_m=bridge.span_m + 40, track_spacing_m=float(np.ptp(veh.wheel_y_m)))
    runs = {}
    for name, kw in (("full", {"method": "full"}), ("rf", {}),
                     ("plain", {"residual_flexibility": False})):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            runs[name] = simulate(model, veh, speed, road=road, dt_s=1e-3, **kw)
    ref = runs["full"]
    on = (ref.time_s >= 0) & (ref.time_s <= (bridge.span_m + veh.wheel_x_m.max()) / speed)
    mids = [k for k in ref.disp if k.startswith("mid_g")]
    out = {"n_modes": int(runs["rf"].n_modes), "steps": int(ref.steps)}
    for tag in ("rf", "plain"):
        r = runs[tag]
        out[f"body_acc_{tag}"] = float(max(
            np.abs(r.body_a_m_s2[on, j] - ref.body_a_m_s2[on, j]).max()
            / np.abs(ref.body_a_m_s2[on, j]).max() for j in range(ref.body_a_m_s2.shape[1])))
        out[f"midspan_{tag}"] = float(max(
            np.abs(r.disp[k][on] - ref.disp[k][on]).max() / np.abs(ref.disp[k][on]).max()
            for k in mids))
        out[f"wheel_force_{tag}"] = float(max(
            np.abs(r.wheel_force_n[on, j] - ref.wheel_force_n[on, j]).max()
            / np.abs(ref.wheel_force_n[on, j]).max() for j in range(ref.wheel_force_n.shape[1])))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--bridges", default="beam,grid")
    ap.add_argument("--f1", default=None, help="comma-separated first frequencies (Hz)")
    ap.add_argument("--no-tractor", action="store_true")
    ap.add_argument("--full", action="store_true", help="grid: the full-DOF path too")
    ap.add_argument("--ratios", default=None, help="comma-separated mass ratios")
    ap.add_argument("--speeds", default=None, help="comma-separated speeds (m/s)")
    ap.add_argument("--csv", default=None, help="write the rows to this CSV file")
    ap.add_argument("--ref-cache", default=None, help="folder keeping the reference solutions")
    args = ap.parse_args(argv)
    tractor = None
    if not args.no_tractor:
        tractor = tractor_check()
        print("tractor-semitrailer over I-287 vs the full-DOF path (% of peak, rf / plain): "
              + ", ".join(f"{k} {100 * tractor[k + '_rf']:.3f} / {100 * tractor[k + '_plain']:.3f}"
                          for k in LIMITS), flush=True)
    f1s = (2.0, 5.0, 20.0) if args.quick else F1_HZ
    if args.f1:
        f1s = tuple(float(f) for f in args.f1.split(","))
    speeds = (30.0,) if args.quick else SPEEDS_M_S
    if args.speeds:
        speeds = tuple(float(x) for x in args.speeds.split(","))
    ratios = tuple(float(x) for x in args.ratios.split(",")) if args.ratios else MASS_RATIOS
    models: dict = {}
    rows = []
    head = (f"{'bridge':6} {'f1':>4} {'span':>6} {'m/M':>5} {'v':>4} {'modes':>5} | "
            f"{'body acc % (rf / plain)':>23} | {'midspan %':>17} | {'wheel force %':>17}")
    print(head)
    print("-" * len(head))
    for kind in args.bridges.split(","):
        for f1 in f1s:
            for ratio in ratios:
                for v in speeds:
                    r = case(kind, f1, ratio, v, models, full=args.full,
                             ref_cache=args.ref_cache)
                    rows.append(r)
                    print(f"{kind:6} {f1:4g} {r['span_m']:6.1f} {ratio:5.2f} {v:4g} "
                          f"{r['n_modes']:5d} | {100 * r['body_acc_rf']:10.3f} / "
                          f"{100 * r['body_acc_plain']:10.3f} | {100 * r['midspan_rf']:7.3f} / "
                          f"{100 * r['midspan_plain']:7.3f} | {100 * r['wheel_force_rf']:7.3f} / "
                          f"{100 * r['wheel_force_plain']:7.3f}"
                          + (f" | full {100 * r['body_acc_full']:.3f} {100 * r['midspan_full']:.3f}"
                             f" {100 * r['wheel_force_full']:.3f}" if "body_acc_full" in r else ""),
                          flush=True)
    summary = {}
    for kind in args.bridges.split(","):
        rs = [r for r in rows if r["bridge"] == kind]
        s = {}
        for item, lim in LIMITS.items():
            for tag in ("rf", "plain"):
                s[f"worst_{item}_{tag}"] = max(r[f"{item}_{tag}"] for r in rs)
            s[f"{item}_within_{lim:g}"] = all(r[f"{item}_rf"] <= lim for r in rs)
        s["cases"] = len(rs)
        summary[kind] = s
    print(json.dumps({"summary": summary, "tractor": tractor, "rows": rows}))
    if args.csv:
        keys = list(dict.fromkeys(k for r in rows for k in r))
        with open(args.csv, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=keys)
            w.writeheader()
            w.writerows(rows)
    return rows


if __name__ == "__main__":
    main()
