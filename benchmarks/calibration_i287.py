"""Chapter-4 calibration figures that are too slow or too broad for the tests.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/calibration_i287.py [--skip-opensees]

1. Wall time of the thesis-style calibration on path 3 (thesis.calibration).
2. Sensitivity of the calibration channel (B11) to the barriers' stiffness: why the barrier
   fraction is not calibrated on it.
3. The calibrated model against the thesis's own chapter-5 figure for this bridge: the
   HS20 maximum deflection at 60 mph, Table 5.3 (9 in deck: -0.0853 in). Not a target: a check.
4. Modal truncation of strain: the B11 peak of run 1_7 from the library's modal path (default
   and wide cut-offs) against the full-DOF path that the calibration uses.
5. The field model's two structural engines on one run: OpenSees (the field model) against the
   library's full-DOF solution of the same field bridge (a cross-check of the generator).

Single-threaded BLAS is advised on a shared 2-core machine: multithreaded OpenBLAS makes the
small banded factorisations of the full-DOF path stall for seconds under load.
"""
from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "generators"))

from thesis import calibration as C  # noqa: E402
from grillage_lib.assembly import assemble  # noqa: E402
from grillage_lib.dynamics import sensor_outputs, simulate  # noqa: E402
from grillage_lib.files.recordings import load_recordings  # noqa: E402
from grillage_lib.files.vehicle_file import load_vehicle  # noqa: E402
from grillage_lib.loads import wheel_load_vector  # noqa: E402
from grillage_lib.response import deflection, static_solve  # noqa: E402
from grillage_lib.units import IN, MPH  # noqa: E402


def hs20_deflection(bridge):
    """Static (HS20 moving force, front axle stepped along) and dynamic (HS20
    tractor-semitrailer, 60 mph, road class A) maximum midspan deflection, in."""
    m = assemble(bridge)
    v = load_vehicle(ROOT / "data/vehicles/hs20.toml")
    y = bridge.centre_y_m
    best = 0.0
    for xf in np.linspace(0.3 * bridge.span_m, bridge.span_m + 9.0, 80):
        u = static_solve(m, wheel_load_vector(m.grid, xf - v.wheel_x_m, y + v.wheel_y_m,
                                              v.wheel_static_n))
        best = min(best, float(deflection(m, u, np.full(bridge.n_girders, bridge.span_m / 2),
                                          bridge.girder_y_m).min()))
    ts = load_vehicle(ROOT / "data/vehicles/hs20_tractor_semitrailer.toml")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = simulate(m, ts, 60 * MPH, road="A", seed=1, dt_s=0.002, f_max_hz=8, method="full")
    dyn = min(float(r.disp[f"mid_g{k + 1}"].min()) for k in range(bridge.n_girders))
    return best / IN, dyn / IN


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--skip-opensees", action="store_true")
    a = ap.parse_args(argv)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rec = load_recordings(C.RECORDINGS)

    t0 = time.perf_counter()
    res = C.calibrate(rec)
    print(f"1. calibration: alpha = {res.alpha:.4f}, rms {res.rms_before:.2f} -> "
          f"{res.rms_after:.2f} microstrain, {res.n_simulations} simulations, "
          f"{time.perf_counter() - t0:.1f} s")

    p1, p0, rel = C.barrier_sensitivity(res, recordings=rec)
    print(f"2. B11 peak with barriers {p1:.3f}, without {p0:.3f} microstrain ({100 * rel:+.3f} %)")

    for name, b in (("uncalibrated", res.base), ("calibrated", res.bridge)):
        st, dy = hs20_deflection(b)
        print(f"3. {name:12s} HS20 max midspan deflection: static {st:.4f} in, 60 mph "
              f"tractor-semitrailer {dy:.4f} in (thesis Table 5.3: -0.0853 in)")

    s = res.settings
    m = assemble(res.bridge)
    out = sensor_outputs(m, C._specs(res.bridge, rec, [s.sensor]))
    run = rec.runs[s.run]
    y = C.lane_y(rec, s.run, res.bridge)
    peaks = {}
    for label, kw in (("full", dict(method="full", dt_s=0.002, f_max_hz=8)),
                      ("modal, cutoff 48 Hz", dict(method="modal", dt_s=0.001)),
                      ("modal, cutoff 200 Hz", dict(method="modal", dt_s=0.001,
                                                    cutoff_hz=200.0))):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = simulate(m, rec.vehicles[run.vehicle], run.speed_m_s, lane_offset_m=y,
                         road=s.roughness, seed=s.seed, approach_m=s.approach_m, outputs=out,
                         **kw)
        peaks[label] = float(r.disp[s.sensor].max()) * 1e6
    for label, v in peaks.items():
        print(f"4. B11 peak, {label:22s}: {v:.2f} microstrain "
              f"({100 * (v / peaks['full'] - 1):+.1f} % vs full)")

    if not a.skip_opensees:
        import field_i287 as F
        b = F.field_bridge()
        g = F.Gauges(b)
        truck = load_vehicle(F.VEHICLE_DIR / "i287_test_truck_sprung.toml")
        for rid in ("1_5", "1_6"):
            _, ro, _ = F.run_response(rid, b, g, truck, engine="opensees")
            _, rl, _ = F.run_response(rid, b, g, truck, engine="library")
            worst = max(abs(ro[k].max() - rl[k].max()) / abs(rl[k]).max()
                        for k in ("B3231", "B3227", "B2054") if abs(rl[k]).max() > 0)
            print(f"5. run {rid}: OpenSees vs library peak strain, largest relative "
                  f"difference {100 * worst:.2f} %")


if __name__ == "__main__":
    main()
