"""Benchmark: this engine against OpenSeesPy on the identical exported grillage.

The I-287 grillage (or the bridge given as the first argument) under the HS20 truck as moving
forces at 60 mph, dt = 1 ms, Rayleigh damping 2 % at modes 1 and 2, lumped masses (the
export's), the same nodal load histories in both codes. Prints one JSON line:

    {"ratio_per_step", "max_rel_diff", "full_dof_ratio_per_step", "full_dof_max_rel_diff",
     "ours_us_per_step", "opensees_us_per_step", "dof", "steps", ...}

``ratio_per_step`` is OpenSees's time per step over ours on the modal path (the default of
``simulate``), ``max_rel_diff`` the largest difference of the girders' midspan deflection
histories relative to OpenSees's peak. Ours is timed as the stepping kernel plus the per-step
wheel operators it needs; OpenSees as ``analyze`` alone (model and load patterns built before).
Each code runs five times and its fastest run counts (the machine is shared; compilation is
warmed first). Run: ``.venv/bin/python benchmarks/vs_opensees.py [BRIDGE.toml]``.
"""
from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.signal import butter, sosfiltfilt

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from grillage_lib.assembly import assemble  # noqa: E402
from grillage_lib.dynamics import Output, simulate  # noqa: E402
from grillage_lib.files.bridge_file import load_bridge  # noqa: E402
from grillage_lib.loads import point_operator, wheel_load_vector  # noqa: E402
from grillage_lib.modal import rayleigh_coefficients, solve_modes  # noqa: E402
from grillage_lib.opensees_export import opensees_moving_loads  # noqa: E402
from grillage_lib.units import KIP, MPH, FT  # noqa: E402
from grillage_lib.vehicles import Vehicle  # noqa: E402


REPEATS = 5


def hs20_forces():
    """HS20-44: 8, 32, 32 kip axles 14 ft apart, wheels 6 ft apart (AASHTO Standard Spec. 3.7)."""
    ax = np.array([0.0, 14.0, 28.0]) * FT
    load = np.array([8.0, 32.0, 32.0]) * KIP
    return Vehicle("HS20 forces", "moving_force", np.repeat(ax, 2),
                   np.tile([-3 * FT, 3 * FT], 3), np.repeat(load / 2, 2))


def main(path=None):
    path = Path(path or ROOT / "data" / "bridges" / "i287_span_092ft.toml")
    bridge = load_bridge(path).replace(mass_model="lumped")
    model = assemble(bridge)
    w = solve_modes(model, 2).omega
    a0, a1 = rayleigh_coefficients(w[0], w[1], 0.02, 0.02)
    veh = hs20_forces()
    speed, dt = 60 * MPH, 1e-3
    g = model.grid
    i_mid = int(np.argmin(np.abs(g.s_m - bridge.span_m / 2)))
    nodes = [g.node(i_mid, k) for k in range(g.n_girders)]
    d, c = point_operator(g, g.node_xy[nodes, 0], g.node_xy[nodes, 1])
    rows = np.zeros((len(nodes), model.n_free))
    f2f = model.full_to_free
    for r in range(len(nodes)):
        ok = f2f[d[r]] >= 0
        np.add.at(rows[r], f2f[d[r]][ok], c[r][ok])
    out = Output([f"node{n + 1}" for n in nodes], ["w"] * len(nodes), sp.csr_matrix(rows))
    kw = dict(dt_s=dt, approach_m=1.0, free_vibration_s=0.5, outputs=out)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for method in ("modal", "full"):                          # compile / load the cache
            simulate(model, veh, speed, method=method, **kw)
        # best of REPEATS for every code: the machine is shared, the minimum is the code's cost
        modal = min((simulate(model, veh, speed, method="modal", **kw) for _ in range(REPEATS)),
                    key=lambda r: r.kernel_s + r.operators_s)
        full = min((simulate(model, veh, speed, method="full", **kw) for _ in range(REPEATS)),
                   key=lambda r: r.kernel_s + r.operators_s)
    # the same nodal load histories for OpenSees
    X = modal.front_axle_x_m[:, None] - veh.wheel_x_m[None, :]
    Y = bridge.centre_y_m + veh.wheel_y_m
    loads = np.array([wheel_load_vector(g, X[n], Y, veh.wheel_static_n) for n in range(len(X))])
    runs = [opensees_moving_loads(bridge, loads, dt, nodes, rayleigh=(a0, a1))
            for _ in range(REPEATS)]
    w_os, wall_os = min(runs, key=lambda r: r[1])
    steps = modal.steps
    ours_modal = np.column_stack([modal.disp[n] for n in out.names])
    ours_full = np.column_stack([full.disp[n] for n in out.names])
    peak = np.max(np.abs(w_os))
    os_us = wall_os / steps * 1e6
    modal_us = (modal.kernel_s + modal.operators_s) / steps * 1e6
    full_us = (full.kernel_s + full.operators_s) / steps * 1e6
    acc_modal = np.column_stack([modal.acc[n] for n in out.names])
    acc_full = np.column_stack([full.acc[n] for n in out.names])
    # the modal path resolves up to f_max (16 Hz by default): compare low-passed there too;
    # raw accelerations hold every mode the cut-off keeps, so the truncation error of the raw
    # peaks is measured for a ladder of cut-offs (same dt and steps as the full-DOF path)
    sos = butter(4, 16.0, fs=1 / dt, output="sos")
    lp = lambda a: np.abs(sosfiltfilt(sos, a, axis=0)).max()  # noqa: E731
    ladder = []
    for cut in (64.0, 100.0, 150.0, 200.0):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            rc = min((simulate(model, veh, speed, method="modal", cutoff_hz=cut, **kw)
                      for _ in range(REPEATS)), key=lambda r: r.kernel_s + r.operators_s)
        acc_c = np.column_stack([rc.acc[n] for n in out.names])
        dis_c = np.column_stack([rc.disp[n] for n in out.names])
        ladder.append({"cutoff_hz": cut, "n_modes": int(rc.n_modes),
                       "ratio_per_step": float(wall_os / ((rc.kernel_s + rc.operators_s))),
                       "deflection_peak_rel": float(abs(np.abs(dis_c).max() / np.abs(ours_full).max() - 1)),
                       "accel_peak_rel": float(abs(np.abs(acc_c).max() / np.abs(acc_full).max() - 1))})
    ok = [c for c in ladder if c["deflection_peak_rel"] <= 0.005 and c["accel_peak_rel"] <= 0.03]
    result = {
        "ratio_per_step": os_us / modal_us,
        "max_rel_diff": float(np.max(np.abs(ours_modal - w_os)) / peak),
        "full_dof_ratio_per_step": os_us / full_us,
        "full_dof_max_rel_diff": float(np.max(np.abs(ours_full - w_os)) / peak),
        "modal_vs_full_deflection_peak_rel": float(
            abs(np.abs(ours_modal).max() / np.abs(ours_full).max() - 1)),
        "modal_vs_full_accel_peak_rel": float(abs(np.abs(acc_modal).max() / np.abs(acc_full).max() - 1)),
        "modal_vs_full_accel_peak_rel_lowpass_16hz": float(abs(lp(acc_modal) / lp(acc_full) - 1)),
        "cutoff_ladder": ladder,
        "smallest_cutoff_within_0.5pct_deflection_3pct_accel": ok[0] if ok else None,
        "ours_us_per_step": modal_us,
        "ours_kernel_us_per_step": modal.kernel_s / steps * 1e6,
        "full_dof_us_per_step": full_us,
        "full_dof_kernel_us_per_step": full.kernel_s / steps * 1e6,
        "opensees_us_per_step": os_us,
        "dof": int(model.n_free),
        "n_modes": int(modal.n_modes),
        "cutoff_hz": modal.cutoff_hz,
        "steps": int(steps),
        "peak_deflection_in": float(peak / 0.0254),
        "bridge": path.name,
        "repeats": REPEATS,
    }
    print(json.dumps(result))
    return result


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
