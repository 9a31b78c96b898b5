"""Benchmark cases for the diagnosis (issue 5): recordings of concealed physics.

Each case is a recordings folder (interfaces page, "Recordings (field data)") made the way a
load test makes one, plus the engineer's ``bridge.toml`` (the model as the engineer has it,
without what is concealed) and a sealed ``truth.json``. Nothing here imports
``grillage_lib.diagnosis``: the cases are made by other code than the code that inverts them.

How the truth is made
---------------------
* **Structural physics is realised in OpenSeesPy** on the exported model of the *true* bridge
  (:func:`grillage_lib.opensees_export.opensees_moving_loads`, ``record_nodes=None``: the whole
  displacement history): rotational bearing springs (``bearing_rot_stiffness_nm_rad``), changed
  members (``modifiers`` for damage, girder ``I`` and ``z_na`` recompiled from the engineering
  form for barrier participation and composite loss, ``transverse.stiffness_factor``), masses
  (girder ``mass``), Rayleigh damping (``a0, a1`` from OpenSees's own first two frequencies).
  OpenSees uses lumped masses and its own Newmark integration at ``DT_S`` = 1 ms; the
  diagnosis's model has consistent masses: that difference is part of the test.
* Sensors are read off the displacement history with the public gauge objects of the true
  model: ``GirderGauge`` (strain, from the member end forces of the *true* members and the true
  neutral axis), ``point_vector`` (deflection). **Accelerations** are the second central
  difference of the deflection history at 1 ms (error (w dt)^2/12, under 0.2 % below 40 Hz).
* **Vehicles**: a moving force is applied as its wheel loads moved along the path. A sprung
  vehicle (``vehicle_interaction``, ``joint_bump``) is first run with our coupled
  :func:`grillage_lib.dynamics.simulate` on the true bridge; its wheel forces are then applied
  in OpenSees as moving loads (the bridge response comes from OpenSees; the forces from the
  coupled solution).
* **Decoys** outside the library: a support settling during the test (an imposed, growing
  vertical displacement of one bearing: an OpenSees ``sp`` constraint on a ``Path`` series) and
  soft (vertically flexible) bearings (``zeroLength`` vertical springs under every girder end).
* **Acquisition**: every channel gets a zero offset, noise (strain 0.5-1 microstrain, accel
  0.2-0.5 in/s^2, deflection 0.001-0.003 in standard deviation; 70 % of the variance analog,
  before the anti-alias filter, 30 % white after it), a 4-pole Butterworth anti-alias filter at
  0.4 fs (corner given in ``runs.csv`` ``antialias_hz``), sampling at fs = 100 or 200 Hz with
  the vehicle arriving at a random time 1-2.5 s after the record starts, quantisation, a few
  missing samples. Field notes: speeds to 0.1 mph, lane offsets to 1 in, and the truth is within
  that precision (uniform within half the last digit); some runs' notes are blank.
* **Severity**: each effect's parameter is chosen so that it changes the most affected sensor
  by a target number of noise standard deviations (3-10); the change is computed with our
  full-DOF engine (``simulate(method="full")``) with and without the effect, after the
  anti-alias filter, at the time shift of each run that minimises it (an arrival time is a
  nuisance every diagnosis estimates: a change a shift removes is none) and, for a speed or path
  error, against the closest run within the notes' precision; written to ``truth.json``
  (``severity_sigma``).

Run ``python generators/benchmark_cases.py --out results/benchmark_cases`` (all cases) or
``--only case_03``; ``--jobs 2`` uses two processes.
"""
from __future__ import annotations

import os

# small matrices: one BLAS thread is faster, much faster when another process holds a core
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import gzip
import json
import math
import re
import shutil
import tempfile
import time
import warnings
from dataclasses import dataclass, field
from dataclasses import replace as dc_replace
from pathlib import Path

import numpy as np
import scipy.signal as ss

from grillage_lib.assembly import assemble
from grillage_lib.bridge import Damping, StiffnessModifier
from grillage_lib.dynamics import sensor_outputs, simulate
from grillage_lib.files.bridge_file import bridge_from_dict
from grillage_lib.files.output import write_atomic
from grillage_lib.files.vehicle_file import load_vehicle
from grillage_lib.loads import point_operator, point_vector
from grillage_lib.modal import rayleigh_coefficients
from grillage_lib.opensees_export import opensees_frequencies, opensees_moving_loads, opensees_script
from grillage_lib.response import GirderGauge
from grillage_lib.road import RoadTracks
from grillage_lib.vehicles import AxleSpec, G_ACC, natural_frequencies, sprung_mass, static_axle_loads

ROOT = Path(__file__).resolve().parents[1]
IN, FT, MPH, KIP = 0.0254, 0.3048, 0.44704, 4448.2216152605
PSF_KG_M2 = 4.882427636        # 1 lb (mass) per ft^2 in kg/m^2
DT_S = 1e-3                    # OpenSees and internal acquisition time step
UNITS = {"strain": ("microstrain", 1e-6), "accel": ("in/s^2", IN), "disp": ("in", IN)}
NOISE = {"strain": (0.5, 1.0), "accel": (0.2, 0.5), "disp": (0.001, 0.003)}   # sensor units
ZERO = {"strain": 40.0, "accel": 0.3, "disp": 0.05}                            # zero offsets
QUANTUM = {"strain": 0.01, "accel": 0.001, "disp": 1e-5}
DECIMALS = {"strain": 2, "accel": 3, "disp": 5}
MECHANISM_IDS = ("bearing_restraint", "barrier_participation", "composite_loss", "girder_damage",
                 "added_mass", "diaphragm_stiffness", "damping", "lateral_offset", "speed_error",
                 "joint_bump", "vehicle_interaction", "sensor_drift", "sensor_gain")


# ------------------------------------------------------------------------------- bridges
@dataclass(frozen=True)
class BridgeSite:
    key: str
    file: str
    vehicle: str            # moving-force test vehicle
    vehicle_sprung: str     # its sprung version (for joint_bump cases)
    paths_in: tuple         # lane centre lines (y, in) of paths 1..3
    fs_hz: float
    sensors: tuple          # (kind, girder name, x as fraction of span or "in:<x>", z: "0"|"web")
    damage: tuple           # (girder name, first node, last node): an element-aligned segment
    gain_sensor: int        # index into sensors
    drift_sensor: int
    skew_deg: float = 0.0   # the shipped file's skew replaced by this (an oblique mesh)


# I-287: 9 lines S4 S3 B14..B8 at 0, 84, 168, 267, ..., 762 in; paths toward B8 (thesis 4.5).
I287 = BridgeSite(
    key="i287", file="data/bridges/i287_span_092ft.toml", vehicle="i287_test_truck",
    vehicle_sprung="i287_test_truck_sprung", paths_in=(690.0, 450.0, 200.0), fs_hz=200.0,
    sensors=tuple([("strain", g, 0.5, "0") for g in ("S4", "S3", "B14", "B13", "B12", "B11",
                                                    "B10", "B9", "B8")]
                  + [("strain", g, 0.25, "0") for g in ("S3", "B13", "B11", "B9")]
                  + [("strain", g, 0.75, "0") for g in ("B12", "B10")]
                  + [("strain", g, "in:36", "0") for g in ("B14", "B11", "B8")]
                  + [("strain", g, 0.5, "web") for g in ("B11", "B8")]
                  + [("accel", g, 0.5, "0") for g in ("S3", "B13", "B11", "B9")]
                  + [("accel", "B11", 0.25, "0")]
                  + [("disp", g, 0.5, "0") for g in ("B12", "B10", "B8")]),
    damage=("B11", 6, 8), gain_sensor=6, drift_sensor=12)

# 69 ft: 5 lines G1..G5 at 84 in.
S069 = BridgeSite(
    key="s069", file="data/bridges/span_069ft.toml", vehicle="hs20", vehicle_sprung="hs20_sprung",
    paths_in=(268.0, 168.0, 68.0), fs_hz=100.0,
    sensors=tuple([("strain", g, 0.5, "0") for g in ("G1", "G2", "G3", "G4", "G5")]
                  + [("strain", g, 0.25, "0") for g in ("G2", "G4")]
                  + [("strain", "G3", 0.75, "0")]
                  + [("strain", g, "in:30", "0") for g in ("G1", "G3")]
                  + [("strain", "G3", 0.5, "web")]
                  + [("accel", g, 0.5, "0") for g in ("G2", "G4")]
                  + [("accel", "G3", 0.25, "0")]
                  + [("disp", g, 0.5, "0") for g in ("G1", "G3")]),
    damage=("G4", 11, 13), gain_sensor=2, drift_sensor=14)

# 69 ft with its bearing lines skewed 20 deg (an oblique mesh)
S069K = BridgeSite(**{**S069.__dict__, "key": "s069k", "skew_deg": 20.0})

# 126 ft: 6 plate-girder lines G1..G6 at 102 in (a bridge the 32 cases never use: the
# "unseen" set checks that nothing in the diagnosis is tied to the two benchmark bridges)
S126 = BridgeSite(
    key="s126", file="data/bridges/span_126ft.toml", vehicle="hs20", vehicle_sprung="hs20_sprung",
    paths_in=(420.0, 290.0, 160.0), fs_hz=100.0,
    sensors=tuple([("strain", g, 0.5, "0") for g in ("G1", "G2", "G3", "G4", "G5", "G6")]
                  + [("strain", g, 0.25, "0") for g in ("G2", "G5")]
                  + [("strain", "G3", 0.75, "0")]
                  + [("strain", g, "in:40", "0") for g in ("G1", "G4")]
                  + [("strain", "G4", 0.5, "web")]
                  + [("accel", g, 0.5, "0") for g in ("G2", "G5")]
                  + [("accel", "G3", 0.25, "0")]
                  + [("disp", g, 0.5, "0") for g in ("G3", "G6")]),
    damage=("G2", 6, 8), gain_sensor=3, drift_sensor=15)

SITES = {"i287": I287, "s069": S069, "s069k": S069K, "s126": S126}

# runs: (path 1..3, speed mph, direction)
RUNS_8 = ((1, 10.0, 1), (1, 20.0, 1), (1, 40.0, 1), (2, 20.0, 1), (2, 40.0, 1), (3, 20.0, 1),
          (3, 40.0, 1), (2, 30.0, 1))
RUNS_10 = RUNS_8 + ((1, 30.0, 1), (3, 10.0, 1))
RUNS_6 = ((1, 10.0, 1), (1, 35.0, 1), (2, 25.0, 1), (3, 15.0, 1), (3, 40.0, 1), (2, 30.0, -1))


# ------------------------------------------------------------------------------- case specs
@dataclass(frozen=True)
class Effect:
    id: str
    sigma: float                 # target severity (noise standard deviations)
    sign: int = 1                # direction where the mechanism has two
    amplitude: float | None = None   # fixed amplitude instead of the severity search (tests)


@dataclass(frozen=True)
class CaseSpec:
    name: str
    site: str
    effects: tuple = ()
    decoy: str | None = None     # "settling" | "soft_bearings"
    decoy_sigma: float = 7.0
    decoy_amplitude: float | None = None   # fixed settlement (in) or bearing stiffness (kip/in)
    seed: int = 0
    runs: tuple = RUNS_8
    blank: str = ""              # "speed" | "offset" | "" : one run's note left blank


def all_cases() -> list[CaseSpec]:
    """The benchmark: every mechanism twice (two bridges, two severities, two seeds), two
    cases with two mechanisms, two null cases and two decoys: 32 cases."""
    cases = []
    n = 0
    for i, mid in enumerate(MECHANISM_IDS):
        lo, hi = 4.5, 8.0
        for j, site in enumerate(("i287", "s069")):
            n += 1
            sev = (lo, hi)[(i + j) % 2]
            runs = RUNS_8 if site == "i287" else RUNS_6
            if mid == "girder_damage" and site == "i287":
                runs = RUNS_10                    # the timing case: 10 runs x 28 sensors
            blank = ("", "speed", "offset")[(i + 2 * j) % 3]
            if mid in ("speed_error", "lateral_offset"):
                blank = ""
            cases.append(CaseSpec(f"case_{n:02d}", site, (Effect(mid, sev, 1 if j == 0 else -1),),
                                  seed=1000 + 17 * n, runs=runs, blank=blank))
    n += 1
    cases.append(CaseSpec(f"case_{n:02d}", "i287", (Effect("bearing_restraint", 6.0),
                                                     Effect("sensor_gain", 6.0)),
                          seed=1000 + 17 * n, runs=RUNS_8, blank="offset"))
    n += 1
    cases.append(CaseSpec(f"case_{n:02d}", "s069", (Effect("added_mass", 6.0),
                                                     Effect("lateral_offset", 6.0, -1)),
                          seed=1000 + 17 * n, runs=RUNS_6))
    n += 1
    cases.append(CaseSpec(f"case_{n:02d}", "i287", (), seed=1000 + 17 * n, runs=RUNS_10,
                          blank="speed"))
    n += 1
    cases.append(CaseSpec(f"case_{n:02d}", "s069", (), seed=1000 + 17 * n, runs=RUNS_6,
                          blank="offset"))
    n += 1
    cases.append(CaseSpec(f"case_{n:02d}", "i287", (), decoy="soft_bearings",
                          seed=1000 + 17 * n, runs=RUNS_8))
    n += 1
    cases.append(CaseSpec(f"case_{n:02d}", "s069", (), decoy="settling", seed=1000 + 17 * n,
                          runs=RUNS_6))
    return cases


def unseen_cases() -> list[CaseSpec]:
    """Cases on bridges the 32 never use (``--set unseen``): eight on the 126 ft bridge (six
    mechanisms, a null case and a decoy) and five on the 69 ft bridge skewed 20 deg (four
    mechanisms and a null case)."""
    runs = ((1, 15.0, 1), (1, 40.0, 1), (2, 25.0, 1), (3, 20.0, 1), (3, 45.0, 1), (2, 35.0, -1))
    plan = [("bearing_restraint", 6.0, 1, ""), ("girder_damage", 5.0, 1, "speed"),
            ("added_mass", 6.0, 1, "offset"), ("composite_loss", 6.0, 1, ""),
            ("sensor_gain", 6.0, -1, "speed"), ("lateral_offset", 6.0, 1, "")]
    cases = [CaseSpec(f"unseen_{i + 1:02d}", "s126", (Effect(mid, sev, sign),),
                      seed=5000 + 17 * i, runs=runs, blank=blank)
             for i, (mid, sev, sign, blank) in enumerate(plan)]
    cases.append(CaseSpec("unseen_07", "s126", (), seed=5200, runs=runs, blank="offset"))
    cases.append(CaseSpec("unseen_08", "s126", (), decoy="soft_bearings", seed=5217, runs=runs))
    # the 69 ft bridge skewed 20 deg: sensors on the oblique girder lines, deck coordinates
    plan = [("bearing_restraint", 6.0, 1, ""), ("girder_damage", 6.0, 1, ""),
            ("diaphragm_stiffness", 6.0, 1, "offset"), ("sensor_gain", 6.0, 1, "")]
    cases += [CaseSpec(f"unseen_{9 + i:02d}", "s069k", (Effect(mid, sev, sign),),
                       seed=5300 + 17 * i, runs=RUNS_6, blank=blank)
              for i, (mid, sev, sign, blank) in enumerate(plan)]
    cases.append(CaseSpec("unseen_13", "s069k", (), seed=5400, runs=RUNS_6))
    return cases


def case_set(name: str = "benchmark") -> list[CaseSpec]:
    """``benchmark``: the 32 of :func:`all_cases`; ``unseen``: :func:`unseen_cases`."""
    if name == "benchmark":
        return all_cases()
    if name == "unseen":
        return unseen_cases()
    raise ValueError(f"case set: expected 'benchmark' or 'unseen', got {name!r}")


def small_cases() -> dict[str, CaseSpec]:
    """Four small, quick cases (69 ft bridge, 4 runs) for the test suite. Their amplitudes are
    fixed (no severity search, to keep the tests fast): each changes the most affected sensor
    by about 7-8 noise standard deviations (the search's result for the same seeds)."""
    runs = ((1, 15.0, 1), (2, 35.0, 1), (3, 25.0, 1), (2, 40.0, 1))
    return {
        "null": CaseSpec("small_null", "s069", (), seed=11, runs=runs),
        "structural": CaseSpec("small_structural", "s069",
                               (Effect("bearing_restraint", 7.0, amplitude=1.15e5),),
                               seed=12, runs=runs),
        "instrument": CaseSpec("small_instrument", "s069",
                               (Effect("sensor_gain", 7.0, amplitude=0.063),), seed=13, runs=runs),
        "decoy": CaseSpec("small_decoy", "s069", (), decoy="settling", decoy_sigma=8.0,
                          decoy_amplitude=0.007, seed=14, runs=runs),
    }


# ------------------------------------------------------------------------------- the engineer's model
def engineer_toml(site: BridgeSite) -> str:
    """The shipped bridge file as the engineer of the benchmark has it: the barriers' mass is
    counted but not their stiffness (the usual design assumption), so that barrier
    participation can be what the model lacks."""
    text = (ROOT / site.file).read_text(encoding="utf-8")
    if site.skew_deg:
        text, n = re.subn(r'^skew = "[^"]*"[^\n]*', f'skew = "{site.skew_deg:g} deg"   # benchmark: '
                          "the shipped bridge with its bearing lines skewed", text, flags=re.M)
        assert n == 1, site.file
    text = re.sub(r"acts = true[^\n]*", "acts = false                   # benchmark: the "
                  "engineer counts the barriers' mass only", text)
    return ("# Benchmark case: the engineer's model (generators/benchmark_cases.py), from "
            f"{site.file}\n" + text)


def _doc_bridge(doc, **changes):
    """Compile an engineering-form document after changing composite fraction or barriers."""
    import copy
    d = copy.deepcopy(doc)
    if "composite_fraction" in changes:
        d.setdefault("composite", {})["fraction"] = f"{100 * changes['composite_fraction']:.6f} %"
    if "barrier_fraction" in changes:
        for bar in d.get("barriers", []):
            bar["acts"] = True
            bar["composite"] = True
            bar["stiffness_fraction"] = f"{100 * changes['barrier_fraction']:.6f} %"
    return bridge_from_dict(d, file="bridge.toml")


# ------------------------------------------------------------------------------- truth scenario
@dataclass
class RunTruth:
    id: str
    path: int
    direction: int
    speed_logged: float           # m/s (nan when the note is blank)
    lane_logged: float            # m
    speed: float                  # true
    lane: float
    t_pre: float                  # arrival time in the record (s)
    t_post: float
    vehicle: str                  # file stem given in runs.csv


@dataclass
class Truth:
    spec: CaseSpec
    site: BridgeSite
    doc: dict
    bridge0: object               # the engineer's Bridge
    bridge: object                # the true Bridge
    vehicle_file: str             # vehicle stem the recordings carry
    vehicle0: object              # that vehicle
    vehicle: object               # the true vehicle
    road: object = None
    runs: list = field(default_factory=list)
    sensors: list = field(default_factory=list)    # dicts
    gains: dict = field(default_factory=dict)      # sensor index -> gain
    drifts: dict = field(default_factory=dict)     # sensor index -> drift (sensor units/s)
    damping_ratio: float = 0.02
    soft_kv: float = 0.0          # N/m per bearing
    settle: tuple | None = None   # (grid node, settlement per run (m))
    mechanisms: list = field(default_factory=list)


def _sensor_rows(site, bridge, rng):
    rows = []
    used = set()
    span = bridge.span_m
    for kind, gname, xf, zf in site.sensors:
        k = bridge.girder_index(gname)
        g = bridge.girders[k]
        x = float(xf[3:]) * IN if isinstance(xf, str) else xf * span
        z = 0.5 * g.depth_m if zf == "web" else 0.0
        prefix = {"strain": "B", "accel": "A", "disp": "D"}[kind]
        while True:
            sid = f"{prefix}{rng.integers(1000, 9999)}"
            if sid not in used:
                used.add(sid)
                break
        lo, hi = NOISE[kind]
        # x: the deck coordinate (what sensors.csv gives); x_span: along the girder line from
        # its own bearing (an oblique mesh shifts each line by y tan(skew))
        rows.append({"id": sid, "kind": kind, "girder": gname, "k": k, "x_span": x,
                     "x": x + g.y_m * math.tan(bridge.skew_rad), "y": g.y_m, "z": z,
                     "face": "web" if zf == "web" else "bottom_flange",
                     "sigma": float(rng.uniform(lo, hi)), "unit": UNITS[kind][0],
                     "to_si": UNITS[kind][1]})
    return rows


def _run_plan(spec, site, bridge, rng):
    runs = []
    blank_run = int(rng.integers(0, len(spec.runs))) if spec.blank else -1
    for i, (p, mph, d) in enumerate(spec.runs):
        lane = site.paths_in[p - 1] * IN
        v = mph * MPH
        # the truth within the notes' precision (speed to 0.1 mph, path to 1 in)
        rt = RunTruth(id=f"1_{i + 1}", path=p, direction=d,
                      speed_logged=round(v / MPH, 1) * MPH, lane_logged=round(lane / IN) * IN,
                      speed=v + float(rng.uniform(-0.05, 0.05)) * MPH,
                      lane=lane + float(rng.uniform(-0.5, 0.5)) * IN,
                      t_pre=float(rng.uniform(1.0, 2.5)), t_post=float(rng.uniform(2.0, 3.0)),
                      vehicle="")
        if i == blank_run and spec.blank == "speed":
            rt.speed_logged = float("nan")
        if i == blank_run and spec.blank == "offset":
            rt.lane_logged = float("nan")
        runs.append(rt)
    return runs


def sprung_version(vehicle, f_body_hz, unsprung_frac, tire_defl_m, zeta_body):
    """A sprung_mass vehicle with the moving-force vehicle's axles: unsprung mass a fraction of
    each axle's mass, tire stiffness from a static tire deflection, suspension giving the body
    bounce frequency ``f_body_hz`` (suspension and tire in series), viscous suspension damping
    ``zeta_body`` of critical."""
    xs, loads = static_axle_loads(vehicle)
    gauges = []
    for a in range(len(xs)):
        wy = vehicle.wheel_y_m[vehicle.wheel_axle == a]
        gauges.append(float(np.ptp(wy)) if len(wy) > 1 else 0.0)
    axles = []
    for x, P, gm in zip(xs, loads, gauges):
        mt = P / G_ACC
        mu = unsprung_frac * mt
        ms = mt - mu
        kt = P / tire_defl_m
        keff = ms * (2 * math.pi * f_body_hz) ** 2
        ks = 1.0 / (1.0 / keff - 1.0 / kt)
        axles.append(AxleSpec(x_m=float(x), load_n=float(P), gauge_m=gm, sprung_mass_kg=ms,
                              unsprung_mass_kg=mu, suspension_k=ks,
                              suspension_c=2 * zeta_body * math.sqrt(keff * ms), tire_k=kt))
    return sprung_mass(axles, name=f"{vehicle.name} (sprung)")


def joint_road(bridge, h_m, ramp_m, x_joint_m=0.0):
    """Both wheel tracks: a smooth step of height ``h_m`` over ``ramp_m`` at the joint."""
    x = np.concatenate([np.linspace(-200.0, x_joint_m - 0.5, 400),
                        np.linspace(x_joint_m - 0.5, x_joint_m + 0.5, 2001)[1:-1],
                        np.linspace(x_joint_m + 0.5, bridge.span_m + 400.0, 1200)])
    s = np.clip((x - x_joint_m + 0.5 * ramp_m) / ramp_m, 0.0, 1.0)
    z = h_m * (3 * s ** 2 - 2 * s ** 3)
    return RoadTracks(x, z.copy(), z.copy())


def build_truth(spec: CaseSpec, sites=SITES) -> Truth:
    site = sites[spec.site]
    rng = np.random.default_rng(spec.seed)
    text = engineer_toml(site)
    import tomllib
    doc = tomllib.loads(text)
    b0 = bridge_from_dict(doc, file="bridge.toml")
    ids = {e.id for e in spec.effects}
    vfile = site.vehicle_sprung if "joint_bump" in ids else site.vehicle
    v0 = load_vehicle(ROOT / "data" / "vehicles" / f"{vfile}.toml")
    tr = Truth(spec=spec, site=site, doc=doc, bridge0=b0, bridge=b0, vehicle_file=vfile,
               vehicle0=v0, vehicle=v0, damping_ratio=b0.damping.ratio)
    tr.sensors = _sensor_rows(site, b0, rng)
    tr.runs = _run_plan(spec, site, b0, rng)
    for r in tr.runs:
        r.vehicle = vfile
    return tr


# ------------------------------------------------------------------------------- applying effects
def apply_effect(tr: Truth, eff: Effect, a: float, rng_seed: int):
    """Realise effect ``eff`` at amplitude ``a`` (>= 0) on the truth; returns its parameters
    in the report's names and units."""
    b = tr.bridge
    sgn = eff.sign
    rng = np.random.default_rng(rng_seed)
    if eff.id == "bearing_restraint":
        k = a * KIP * IN
        tr.bridge = b.replace(bearing_rot_stiffness_nm_rad=k)
        return {"rotational_stiffness_kip_in_per_rad": a}
    if eff.id == "barrier_participation":
        f = min(a, 1.0)
        bb = _doc_bridge(tr.doc, barrier_fraction=f)
        gs = list(b.girders)
        for k in (0, len(gs) - 1):
            gs[k] = dc_replace(gs[k], I_m4=bb.girders[k].I_m4, z_na_m=bb.girders[k].z_na_m)
        tr.bridge = b.replace(girders=tuple(gs))
        return {"stiffness_fraction": f}
    if eff.id == "composite_loss":
        c = max(1.0 - a, 0.0)
        bb = _doc_bridge(tr.doc, composite_fraction=c)
        gs = [dc_replace(g, I_m4=gb.I_m4, z_na_m=gb.z_na_m) for g, gb in zip(b.girders, bb.girders)]
        tr.bridge = b.replace(girders=tuple(gs))
        return {"composite_fraction": c}
    if eff.id == "girder_damage":
        gname, n0, n1 = tr.site.damage
        k = b.girder_index(gname)
        x0, x1 = float(b.x_nodes_m[n0]), float(b.x_nodes_m[n1])
        loss = min(a, 0.9)
        tr.bridge = b.replace(modifiers=b.modifiers + (StiffnessModifier(k, x0, x1, 1 - loss),))
        elem = float(np.max(np.diff(b.x_nodes_m)[n0:n1]))
        tol = max(elem, 0.1 * b.span_m) / FT
        return {"girder": gname, "x_start_ft": {"value": x0 / FT, "abs_tol": tol},
                "x_end_ft": {"value": x1 / FT, "abs_tol": tol}, "stiffness_loss": loss}
    if eff.id == "added_mass":
        psf = a
        ys = b.girder_y_m
        gs = list(b.girders)
        for k in range(len(gs)):
            w = 0.0
            if k > 0:
                w += 0.5 * (ys[k] - ys[k - 1])
            if k < len(gs) - 1:
                w += 0.5 * (ys[k + 1] - ys[k])
            gs[k] = dc_replace(gs[k], mass_kg_m=gs[k].mass_kg_m + psf * PSF_KG_M2 * w)
        tr.bridge = b.replace(girders=tuple(gs))
        return {"added_mass_psf": psf}
    if eff.id == "diaphragm_stiffness":
        f = math.exp(sgn * a)
        t = b.transverse
        tr.bridge = b.replace(transverse=dc_replace(t, stiffness_factor=f))
        return {"transverse_stiffness_factor": f}
    if eff.id == "damping":
        z = b.damping.ratio * math.exp(sgn * a)
        tr.bridge = b.replace(damping=Damping(b.damping.model, z, b.damping.modes))
        tr.damping_ratio = z
        return {"damping_ratio": z}
    if eff.id == "lateral_offset":
        off = sgn * a * IN
        for r in tr.runs:
            r.lane = r.lane + off
        return {"offset_in": sgn * a}
    if eff.id == "speed_error":
        f = 1 + sgn * a
        for r in tr.runs:
            r.speed = r.speed * f
        return {"speed_factor": {"value": f, "abs_tol": 0.25 * abs(f - 1)}}
    if eff.id == "joint_bump":
        h = sgn * a * IN
        ramp = float(rng.uniform(2.0, 6.0)) * IN
        tr.road = joint_road(b, h, ramp, 0.0)
        return {"bump_height_in": sgn * a, "joint_x_ft": {"value": 0.0, "abs_tol": 0.1 * b.span_m / FT}}
    if eff.id == "vehicle_interaction":
        fb = a
        tr.vehicle = sprung_version(tr.vehicle0, fb, float(rng.uniform(0.08, 0.12)),
                                    float(rng.uniform(0.8, 1.1)) * IN,
                                    float(rng.uniform(0.05, 0.10)))
        fr = [m.frequency_hz for m in natural_frequencies(tr.vehicle) if "body" in m.label]
        return {"body_frequency_hz": float(np.mean(fr))}
    if eff.id == "sensor_gain":
        i = tr.site.gain_sensor
        g = 1 + sgn * a
        tr.gains[i] = g
        return {"sensor": tr.sensors[i]["id"], "gain": {"value": g, "abs_tol": 0.25 * abs(g - 1)}}
    if eff.id == "sensor_drift":
        i = tr.site.drift_sensor
        d = sgn * a
        tr.drifts[i] = d
        return {"sensor": tr.sensors[i]["id"], "drift_per_s": d}
    raise ValueError(eff.id)


# ------------------------------------------------------------------------------- engine response (severity)
_AA = {}


def aa_sos(fc, fs_int):
    key = (round(fc, 6), round(fs_int, 6))
    if key not in _AA:
        _AA[key] = ss.butter(4, fc, fs=fs_int, output="sos")
    return _AA[key]


def _engine_specs(tr, bridge):
    return [(s["id"], s["kind"], s["k"], s["x_span"], s["y"], s["z"]) for s in tr.sensors]


def engine_histories(tr, bridge, vehicle, road, runs, dt=2e-3):
    """Per run: (tau, Y (n, n_sensors) in SI) from our full-DOF engine, anti-alias filtered."""
    model = assemble(bridge)
    out = sensor_outputs(model, _engine_specs(tr, bridge))
    res = []
    fs = tr.site.fs_hz
    for r in runs:
        t_cross = _t_cross(bridge, vehicle, r)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sim = simulate(model, vehicle, r.speed, lane_offset_m=r.lane, road=road, dt_s=dt,
                           method="full", free_vibration_s=r.t_post, outputs=out,
                           direction=r.direction, approach_m=100 * IN)
        Y = np.column_stack([sim.acc[s["id"]] if s["kind"] == "accel" else sim.disp[s["id"]]
                             for s in tr.sensors])
        Y = ss.sosfilt(aa_sos(0.4 * fs, 1 / dt), Y, axis=0)
        res.append((sim.time_s, Y, t_cross))
    return res


def _aligned_change(t0, Y0, t1, Y1, sig, max_shift=0.1, step=5e-3):
    """The smallest largest change (noise SDs) over common time shifts of the new history:
    an arrival time is a nuisance every diagnosis estimates, so a change a shift removes is no
    change. ``min over shifts of max over sensors and samples``; the zero shift included, so
    it never exceeds the unshifted change."""
    def worst(dt):
        Y1i = np.column_stack([np.interp(t0, t1 - dt, Y1[:, i], left=0.0, right=Y1[-1, i])
                               for i in range(Y1.shape[1])])
        return float((np.abs(Y1i - Y0) / sig).max())
    grid = np.arange(-max_shift, max_shift + step / 2, step)
    vals = [worst(d) for d in grid]
    k = int(np.argmin(vals))
    fine = np.arange(grid[k] - step, grid[k] + step + 1e-9, step / 5)
    return min(min(vals), min(worst(d) for d in fine), worst(0.0))


def severity(tr, base, new, alternatives=()):
    """Largest change of any sensor in any run, in that sensor's noise standard deviations,
    after the arrival shift that minimises it; ``alternatives``: other reference histories
    (the run at the ends of its notes' precision) of which the closest counts."""
    sig = np.array([s["sigma"] * s["to_si"] for s in tr.sensors])
    worst = 0.0
    for n, ((t1, Y1, _)) in enumerate(new):
        refs = [base[n]] + [alt[n] for alt in alternatives]
        worst = max(worst, min(_aligned_change(t0[::2], Y0[::2], t1, Y1, sig)
                               for (t0, Y0, _) in refs))
    return worst


def _instrument_severity(tr, base, eff, a):
    sig = np.array([s["sigma"] * s["to_si"] for s in tr.sensors])
    if eff.id == "sensor_gain":
        i = tr.site.gain_sensor
        return max(float(np.abs(Y[:, i]).max()) for _, Y, _ in base) * a / sig[i]
    i = tr.site.drift_sensor
    T = max(r.t_pre + t_c + r.t_post for r, (_, _, t_c) in zip(tr.runs, base))
    return a * (T - 0.5 * min(r.t_pre for r in tr.runs)) / tr.sensors[i]["sigma"]


A_START = {"bearing_restraint": 2e5, "barrier_participation": 0.2, "composite_loss": 0.1,
           "girder_damage": 0.2, "added_mass": 3.0, "diaphragm_stiffness": 0.5, "damping": 0.4,
           "lateral_offset": 6.0, "speed_error": 0.03, "joint_bump": 0.15,
           "vehicle_interaction": 1.7, "sensor_gain": 0.05, "sensor_drift": 0.5}
A_MAX = {"barrier_participation": 1.0, "composite_loss": 0.9, "girder_damage": 0.9,
         "damping": 1.6, "vehicle_interaction": 2.6}
A_MIN = {"vehicle_interaction": 1.2}


def choose_amplitudes(tr: Truth):
    """For each effect the amplitude giving its target severity: secant iterations on log a vs
    log severity with the engine (the vehicle body frequency by bisection). Each effect's
    severity is measured against the truth with the effects before it."""
    import copy
    params, sev = [], []
    for n, eff in enumerate(tr.spec.effects):
        seed = tr.spec.seed + 101 * (n + 1)
        base = engine_histories(tr, tr.bridge, tr.vehicle, tr.road, tr.runs)
        alts = []
        if eff.id in ("speed_error", "lateral_offset"):
            # what the notes' precision leaves open is no contradiction of them: the closest of
            # the runs at either end of the precision counts (speed to 0.05 mph, path 0.5 in)
            for sgn_ in (-1, 1):
                rv = [copy.copy(r) for r in tr.runs]
                for r in rv:
                    if eff.id == "speed_error":
                        r.speed = r.speed + sgn_ * 0.05 * MPH
                    else:
                        r.lane = r.lane + sgn_ * 0.5 * IN
                alts.append(engine_histories(tr, tr.bridge, tr.vehicle, tr.road, rv))

        def sev_at(a):
            t2 = copy.copy(tr)
            t2.runs = [copy.copy(r) for r in tr.runs]
            t2.gains, t2.drifts = dict(tr.gains), dict(tr.drifts)
            p = apply_effect(t2, eff, a, seed)
            if eff.id in ("sensor_gain", "sensor_drift"):
                return _instrument_severity(t2, base, eff, a)
            new = engine_histories(t2, t2.bridge, t2.vehicle, t2.road, t2.runs)
            return severity(t2, base, new, alts)

        target = eff.sigma
        if eff.amplitude is not None:
            a = eff.amplitude
            s = sev_at(a)
        elif eff.id == "vehicle_interaction":
            lo, hi = A_MIN[eff.id], A_MAX[eff.id]
            if sev_at(lo) >= target:
                a = lo
            else:
                for _ in range(7):
                    mid = 0.5 * (lo + hi)
                    if sev_at(mid) < target:
                        lo = mid
                    else:
                        hi = mid
                a = 0.5 * (lo + hi)
            s = sev_at(a)
        else:
            a = A_START[eff.id]
            s = sev_at(a)
            prev = None
            for _ in range(7):
                if abs(math.log(s / target)) < 0.06:
                    break
                slope = 1.0
                if prev is not None and abs(math.log(prev[0] / a)) > 1e-6:
                    slope = math.log(prev[1] / s) / math.log(prev[0] / a)
                    slope = min(max(slope, 0.3), 3.0)
                a_new = min(a * (target / s) ** (1.0 / slope), A_MAX.get(eff.id, 1e12))
                if a_new == a:
                    break
                prev = (a, s)
                a = a_new
                s = sev_at(a)
        p = apply_effect(tr, eff, a, seed)          # realise it on the truth itself
        params.append({"id": eff.id, "parameters": p})
        sev.append(s)
    return params, sev


# ------------------------------------------------------------------------------- OpenSees realisation
def _loads_history(grid, X, Y, P):
    """(n_t, n_dof) nodal loads of downward wheel forces P (n_t, n_w) at (X, Y)."""
    n_t, n_w = X.shape
    d, c = point_operator(grid, X.ravel(), Y.ravel())
    F = np.zeros((n_t, grid.n_dof))
    rows = np.repeat(np.arange(n_t), n_w)
    np.add.at(F, (np.repeat(rows, d.shape[1]), d.ravel()), (-P.ravel()[:, None] * c).ravel())
    return F


def _t_cross(bridge, vehicle, run):
    """Time from arrival until the last axle leaves the span along the run's path (on an
    oblique mesh the bearing lines at the path's y are shifted by y tan(skew))."""
    y_far = abs(run.lane) + float(np.max(np.abs(vehicle.wheel_y_m)))
    return (bridge.span_m + y_far * abs(math.tan(bridge.skew_rad))
            + float(vehicle.wheel_x_m.max())) / run.speed


def _wheel_paths(bridge, vehicle, r, tau):
    wx = vehicle.wheel_x_m
    if r.direction == 1:
        xf = r.speed * tau
        X = xf[:, None] - wx[None, :]
        Y = np.broadcast_to(r.lane + vehicle.wheel_y_m, X.shape)
    else:                        # as simulate: the far bearing line at the path's y
        xf = bridge.span_m + r.lane * math.tan(bridge.skew_rad) - r.speed * tau
        X = xf[:, None] + wx[None, :]
        Y = np.broadcast_to(r.lane - vehicle.wheel_y_m, X.shape)
    return X, np.ascontiguousarray(Y)


def _rayleigh(tr, bridge, ratio):
    """Rayleigh a0, a1 giving ``ratio`` at OpenSees's own first two modes of ``bridge``."""
    key = (bridge.bearing_rot_stiffness_nm_rad, tuple(g.I_m4 for g in bridge.girders),
           tuple(g.mass_kg_m for g in bridge.girders), bridge.modifiers,
           bridge.transverse.stiffness_factor if bridge.transverse else 1.0)
    cache = tr.__dict__.setdefault("_os_freq", {})
    if key not in cache:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            cache[key] = opensees_frequencies(bridge, 2)
    f = cache[key]
    if ratio == 0:
        return (0.0, 0.0)
    return rayleigh_coefficients(2 * math.pi * f[0], 2 * math.pi * f[1], ratio, ratio)


def _support_nodes(grid):
    ng, ns = grid.n_girders, grid.n_sections
    return list(range(ng)) + [(ns - 1) * ng + k for k in range(ng)]


def _decoy_script(bridge, tr, dt, n_steps, settle_history=None):
    """The exported script with soft bearings or a settling bearing added."""
    grid = assemble(bridge).grid
    text = opensees_script(bridge)
    ends = _support_nodes(grid)
    lines = []
    free_uz = set(ends) if tr.soft_kv > 0 else ({tr.settle[0]} if tr.settle else set())
    for ln in text.splitlines():
        m = re.match(r"ops\.fix\((\d+), 1, 1, 1, 1, 0, 1\)", ln)
        if m and int(m.group(1)) - 1 in free_uz:
            ln = f"ops.fix({m.group(1)}, 1, 1, 0, 1, 0, 1)"
        lines.append(ln)
    if tr.soft_kv > 0:
        lines.append(f"ops.uniaxialMaterial('Elastic', 9001, {float(tr.soft_kv)!r})")
        for j, n in enumerate(ends):
            x, y = grid.node_xy[n]
            lines.append(f"ops.node({900000 + j}, {float(x)!r}, {float(y)!r}, 0.0)")
            lines.append(f"ops.fix({900000 + j}, 1, 1, 1, 1, 1, 1)")
            lines.append(f"ops.element('zeroLength', {900000 + j}, {900000 + j}, {n + 1}, "
                         "'-mat', 9001, '-dir', 3)")
    return "\n".join(lines) + "\n"


def _opensees_decoy(bridge, tr, F, dt, rayleigh, settle_history=None):
    """The transient of opensees_moving_loads on the decoy's modified script (same set-up:
    Path series per loaded DOF, Newmark average acceleration, linear algorithm)."""
    import openseespy.opensees as ops
    script = _decoy_script(bridge, tr, dt, len(F) - 1)
    exec(compile(script, "<opensees decoy>", "exec"), {})
    n_steps = F.shape[0] - 1
    used = np.flatnonzero(np.any(F != 0.0, axis=0))
    for tag, dof in enumerate(used, start=10):
        ops.timeSeries("Path", tag, "-dt", dt, "-values", *F[:, dof].tolist())
        ops.pattern("Plain", tag, tag)
        comp = [0.0] * 6
        comp[2 + dof % 3] = 1.0
        ops.load(int(dof // 3) + 1, *comp)
    if settle_history is not None:
        tag = 5
        ops.timeSeries("Path", tag, "-dt", dt, "-values", *settle_history.tolist())
        ops.pattern("Plain", tag, tag)
        ops.sp(tr.settle[0] + 1, 3, -1.0)
    a0, a1 = rayleigh
    if a0 or a1:
        ops.rayleigh(a0, a1, 0.0, 0.0)
    tmp = tempfile.mkdtemp(prefix="bench_ops_")
    try:
        path = os.path.join(tmp, "disp.out")
        n_nodes = F.shape[1] // 3
        ops.recorder("Node", "-file", path, "-node", *range(1, n_nodes + 1), "-dof", 3, 4, 5,
                     "disp")
        ops.system("BandGeneral")
        ops.numberer("RCM")
        ops.constraints("Transformation")
        ops.integrator("Newmark", 0.5, 0.25)
        ops.algorithm("Linear")
        ops.analysis("Transient")
        ok = ops.analyze(n_steps, dt)
        ops.wipe()
        if ok != 0:
            raise RuntimeError("OpenSees decoy transient failed")
        w = np.loadtxt(path, ndmin=2)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return np.vstack([np.zeros((1, w.shape[1])), w])


def _output_rows(tr, bridge):
    """Full-DOF rows of every sensor on the true model (strain from the true members)."""
    model = assemble(bridge)
    rows = []
    for s in tr.sensors:
        if s["kind"] == "strain":
            g = GirderGauge(model, s["k"], s["x_span"])
            rows.append(g.vector * (bridge.girders[s["k"]].z_na_m - s["z"]) / g.EI)
        else:
            rows.append(point_vector(model.grid, s["x"], s["y"]))
    return model, np.array(rows)


def opensees_histories(tr, run):
    """(tau, Y (n, n_sensors) SI): the truth of one run from OpenSees, before acquisition."""
    b = tr.bridge
    model, R = _output_rows(tr, b)
    veh = tr.vehicle
    t_cross = _t_cross(b, veh, run)
    t_end = t_cross + run.t_post + 0.05
    if veh.is_dynamic:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sim = simulate(model, veh, run.speed, lane_offset_m=run.lane, road=tr.road,
                           dt_s=DT_S, method="full", free_vibration_s=run.t_post + 0.05,
                           direction=run.direction, approach_m=100 * IN)
        tau = sim.time_s
        X, Y = _wheel_paths(b, veh, run, tau)
        P = sim.wheel_force_n
    else:
        tau = np.arange(-2, int(math.ceil(t_end / DT_S)) + 1) * DT_S
        X, Y = _wheel_paths(b, veh, run, tau)
        P = np.broadcast_to(veh.wheel_static_n, X.shape)
    F = _loads_history(model.grid, X, Y, P)
    ray = _rayleigh(tr, b, tr.damping_ratio)
    if tr.soft_kv > 0 or tr.settle is not None:
        hist = None
        if tr.settle is not None:
            # the bearing settles as its reaction grows and does not recover: the imposed
            # settlement follows the largest reaction so far, scaled so that the largest
            # reaction of the whole test gives settlement_per_run
            reac = _bearing_reaction(model, F, tr.settle[0])
            hist = tr.settle[1] * np.maximum.accumulate(np.clip(reac, 0, None)) / tr.settle[2]
        U = _opensees_decoy(b, tr, F, DT_S, ray, hist)
    else:
        tmp = tempfile.mkdtemp(prefix="bench_ops_")
        try:
            U, _ = opensees_moving_loads(b, F, DT_S, record_nodes=None, rayleigh=ray, out_dir=tmp)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    Ys = U @ R.T
    acc = np.zeros_like(Ys)
    acc[1:-1] = (Ys[2:] - 2 * Ys[1:-1] + Ys[:-2]) / DT_S ** 2
    kinds = np.array([s["kind"] for s in tr.sensors])
    Ys[:, kinds == "accel"] = acc[:, kinds == "accel"]
    return tau, Ys


def _bearing_reaction(model, F, node, every=10):
    """Static (quasi-static) reaction history of the bearing at grid node ``node`` (N, up)
    under the nodal load history F (n_t, n_dof), from our engine's static solution."""
    import scipy.sparse.linalg as spla
    from grillage_lib.elements import W
    lu = spla.splu(model.K.tocsc())
    idx = np.arange(0, F.shape[0], every)
    U = np.zeros((model.grid.n_dof, len(idx)))
    U[model.free] = lu.solve(np.ascontiguousarray(F[idx][:, model.free].T))
    dof = 3 * node + W
    R = np.asarray(model.K_full[dof] @ U).ravel() - F[idx, dof]
    return np.interp(np.arange(F.shape[0]), idx, R)


def _node_load_share(grid, X, Y, P, node):
    """How much of the wheel loads a support node's line carries (a proxy of its reaction):
    wheels near the bearing line and the girder line, weighted linearly."""
    xn, yn = grid.node_xy[node]
    span = grid.s_m[-1]
    ys = grid.y_m
    spacing = float(np.min(np.diff(ys))) if len(ys) > 1 else 1.0
    on = (X >= 0) & (X <= span)
    wx = np.clip(1 - np.abs(X - xn) / span, 0, 1)
    wy = np.clip(1 - np.abs(Y - yn) / (2 * spacing), 0, 1)
    return (P * wx * wy * on).sum(axis=1)


# ------------------------------------------------------------------------------- acquisition
def acquire(tr, run, tau, Ys, rng):
    """Records as the acquisition writes them (sensor units), with record times."""
    fs = tr.site.fs_hz
    fc = 0.4 * fs
    veh = tr.vehicle
    t_cross = _t_cross(tr.bridge, veh, run)
    T = run.t_pre + t_cross + run.t_post
    n_rec = int(T * fs)
    t_rec = np.arange(n_rec) / fs
    t_int = np.arange(-0.5, T + 0.05, DT_S)
    sos = aa_sos(fc, 1 / DT_S)
    imp = np.zeros(2000)
    imp[0] = 1.0
    h2 = float(np.sum(ss.sosfilt(sos, imp) ** 2))
    out = np.empty((n_rec, len(tr.sensors)))
    for i, s in enumerate(tr.sensors):
        y = np.interp(t_int - run.t_pre, tau, Ys[:, i], left=0.0, right=Ys[-1, i]) / s["to_si"]
        y = y * tr.gains.get(i, 1.0)
        sig = s["sigma"]
        analog = rng.standard_normal(len(t_int)) * math.sqrt(0.7) * sig / math.sqrt(h2)
        yf = ss.sosfilt(sos, y + analog)
        yk = np.interp(t_rec, t_int, yf)
        yk += rng.standard_normal(n_rec) * math.sqrt(0.3) * sig
        yk += rng.uniform(-1, 1) * ZERO[s["kind"]]
        yk += tr.drifts.get(i, 0.0) * t_rec
        q = QUANTUM[s["kind"]]
        out[:, i] = np.round(yk / q) * q
    return t_rec, out


# ------------------------------------------------------------------------------- writing a case
def _fmt_len(m):
    return f"{m / IN:.2f} in"


def write_case(tr: Truth, out_dir: Path, params, sev, rng, wall):
    out_dir = Path(out_dir)
    if out_dir.exists():
        shutil.rmtree(out_dir)
    (out_dir / "runs").mkdir(parents=True)
    (out_dir / "vehicles").mkdir()
    write_atomic(out_dir / "bridge.toml", engineer_toml(tr.site))
    shutil.copy(ROOT / "data" / "vehicles" / f"{tr.vehicle_file}.toml",
                out_dir / "vehicles" / f"{tr.vehicle_file}.toml")
    lines = ["sensor_id,kind,girder,x,y,z,face,units,notes"]
    for s in tr.sensors:
        lines.append(f"{s['id']},{s['kind']},{s['girder']},{_fmt_len(s['x'])},{_fmt_len(s['y'])},"
                     f"{_fmt_len(s['z'])},{s['face']},{s['unit']},")
    write_atomic(out_dir / "sensors.csv", "\n".join(lines) + "\n")
    rl = ["run_id,vehicle,speed,lane_offset,direction,fs_hz,file,notes,antialias_hz"]
    recs = []
    for r in tr.runs:
        tau, Ys = opensees_histories(tr, r)
        t_rec, Yr = acquire(tr, r, tau, Ys, rng)
        # a few missing samples in some records
        if rng.uniform() < 0.25:
            i = int(rng.integers(0, Yr.shape[1]))
            j = int(rng.integers(0, Yr.shape[0] - 20))
            Yr[j:j + int(rng.integers(3, 15)), i] = np.nan
        cols = ["time_s"] + [s["id"] for s in tr.sensors]
        body = [",".join(cols)]
        fmts = [DECIMALS[s["kind"]] for s in tr.sensors]
        for k in range(len(t_rec)):
            vals = [f"{t_rec[k]:.5f}"] + ["" if np.isnan(v) else f"{v:.{d}f}"
                                          for v, d in zip(Yr[k], fmts)]
            body.append(",".join(vals))
        fname = f"runs/{r.id}.csv.gz"
        write_atomic(out_dir / fname, gzip.compress(("\n".join(body) + "\n").encode(), mtime=0))
        speed = "" if np.isnan(r.speed_logged) else f"{r.speed_logged / MPH:.1f} mph"
        lane = "" if np.isnan(r.lane_logged) else f"{r.lane_logged / IN:.0f} in"
        note = f"path {r.path}" + ("" if speed else "; speed not recorded") + \
            ("" if lane else "; path offset not recorded")
        rl.append(f"{r.id},{tr.vehicle_file},{speed},{lane},{'+x' if r.direction > 0 else '-x'},"
                  f"{tr.site.fs_hz:g},{fname},{note},{0.4 * tr.site.fs_hz:g}")
        recs.append(r)
    write_atomic(out_dir / "runs.csv", "\n".join(rl) + "\n")
    readme = f"""# Benchmark case {tr.spec.name}

Generated by `generators/benchmark_cases.py` (grillage_lib issue 5): a diagnostic load test of
the bridge of `bridge.toml` ({tr.bridge0.name}) simulated in OpenSeesPy, recorded as a
data-acquisition export. The physics of the test may differ from `bridge.toml` in a way that is
concealed (in the sealed `truth.json`, read by the scorer only).

* sensors: {len(tr.sensors)} (strain in microstrain, acceleration in in/s^2, deflection in in),
  positions in `sensors.csv`;
* runs: {len(tr.runs)} passes of the test vehicle (`vehicles/`), speeds and paths as the field
  notes give them (`runs.csv`; blank where not recorded);
* acquisition: {tr.site.fs_hz:g} Hz, anti-alias low-pass filter at `antialias_hz`, each record
  starting before the vehicle arrives; missing samples are empty cells.
"""
    write_atomic(out_dir / "README.md", readme)
    truth = {
        "verdict": ("unexplained" if tr.spec.decoy else
                    "missing_physics" if params else "no_missing_physics"),
        "mechanisms": params if not tr.spec.decoy else [],
        "severity_sigma": [round(s, 2) for s in sev],
        "decoy": tr.spec.decoy,
        "decoy_parameters": tr.mechanisms,
        "bridge": tr.site.file,
    }
    p = out_dir / "truth.json"
    write_atomic(p, json.dumps(truth, indent=2) + "\n")
    os.chmod(p, 0o444)
    return out_dir


def _max_reaction(tr, model, q, node):
    tau = np.arange(0, int(math.ceil(_t_cross(tr.bridge, tr.vehicle, q) / DT_S)) + 1) * DT_S
    X, Y = _wheel_paths(tr.bridge, tr.vehicle, q, tau)
    Fq = _loads_history(model.grid, X, Y, np.broadcast_to(tr.vehicle.wheel_static_n, X.shape))
    return float(_bearing_reaction(model, Fq, node).max())


def _apply_decoy(tr: Truth):
    """Soft bearings or a settling bearing, sized to ``decoy_sigma`` with OpenSees."""
    spec = tr.spec
    sig = np.array([s["sigma"] * s["to_si"] for s in tr.sensors])
    fs = tr.site.fs_hz
    sos = aa_sos(0.4 * fs, 1 / DT_S)
    # the run that loads the decoy most: the crawl run on path 1
    r = min(tr.runs, key=lambda q: q.speed)
    tau0, Y0 = opensees_histories(tr, r)
    Y0 = ss.sosfilt(sos, Y0, axis=0)

    def sev_of():
        tau1, Y1 = opensees_histories(tr, r)
        Y1 = ss.sosfilt(sos, Y1, axis=0)
        return _aligned_change(tau0[::5], Y0[::5], tau1, Y1, sig)

    if spec.decoy == "soft_bearings":
        kv = 5000 * KIP / IN if spec.decoy_amplitude is None else spec.decoy_amplitude * KIP / IN
        for _ in range(4 if spec.decoy_amplitude is None else 0):
            tr.soft_kv = kv
            s = sev_of()
            kv = kv * s / spec.decoy_sigma
            if abs(math.log(s / spec.decoy_sigma)) < 0.1:
                break
        tr.soft_kv = kv
        tr.mechanisms = [{"id": "soft_bearings (decoy)", "parameters":
                          {"vertical_stiffness_kip_in_per_bearing": kv / (KIP / IN)}}]
    else:
        model = assemble(tr.bridge)
        grid = model.grid
        k = tr.bridge.girder_index(tr.sensors[[s["kind"] for s in tr.sensors].index("disp")]["girder"])
        node = grid.node(0, k)                 # the first bearing of a girder with a deflection gauge
        # the largest reaction of that bearing over the test, and the run that gives it
        reac = {q.id: _max_reaction(tr, model, q, node) for q in tr.runs}
        R_ref = max(reac.values())
        r = max(tr.runs, key=lambda q: reac[q.id])
        tau0, Y0 = opensees_histories(tr, r)
        Y0 = ss.sosfilt(sos, Y0, axis=0)
        tr.settle = (node, 0.01 * IN, R_ref)
        if spec.decoy_amplitude is not None:
            delta = spec.decoy_amplitude * IN
        else:
            s = sev_of()
            if not s > 0.05:
                raise RuntimeError("the settling bearing does not respond: choose another")
            delta = 0.01 * IN * spec.decoy_sigma / s
        tr.settle = (node, delta, R_ref)
        tr.mechanisms = [{"id": "support_settling (decoy)", "parameters":
                          {"girder": tr.bridge.girders[k].name, "bearing_x_ft": 0.0,
                           "settlement_at_largest_reaction_in": delta / IN}}]
    return [spec.decoy_sigma]


def generate_case(spec: CaseSpec, out_root, verbose=True) -> Path:
    t0 = time.perf_counter()
    tr = build_truth(spec)
    rng = np.random.default_rng(spec.seed + 7)
    if spec.decoy:
        params, sev = [], _apply_decoy(tr)
    else:
        params, sev = choose_amplitudes(tr)
    out = write_case(tr, Path(out_root) / spec.name, params, sev, rng, time.perf_counter() - t0)
    if verbose:
        what = spec.decoy or ", ".join(e.id for e in spec.effects) or "null"
        print(f"{spec.name}: {what} ({spec.site}) severity {[round(s, 1) for s in sev]} sigma, "
              f"{time.perf_counter() - t0:.0f} s", flush=True)
    return out


def _generate_safe(spec, out):
    import traceback
    try:
        generate_case(spec, out)
        return spec.name, None
    except Exception:
        tb = traceback.format_exc()
        print(f"{spec.name}: FAILED\n{tb}", flush=True)
        return spec.name, tb


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default=str(ROOT / "results" / "benchmark_cases"))
    p.add_argument("--only", nargs="*", default=None, help="case names (case_01 ...)")
    p.add_argument("--jobs", type=int, default=1)
    p.add_argument("--set", default="benchmark", choices=("benchmark", "unseen"),
                   help="the 32 benchmark cases, or 8 on a bridge they never use")
    a = p.parse_args(argv)
    cases = [c for c in case_set(a.set) if not a.only or c.name in a.only]
    Path(a.out).mkdir(parents=True, exist_ok=True)
    if a.jobs > 1:
        from joblib import Parallel, delayed
        res = Parallel(n_jobs=a.jobs)(delayed(_generate_safe)(c, a.out) for c in cases)
    else:
        res = [_generate_safe(c, a.out) for c in cases]
    failed = [n for n, tb in res if tb]
    if failed:
        raise SystemExit(f"failed: {failed}")


if __name__ == "__main__":
    main()
