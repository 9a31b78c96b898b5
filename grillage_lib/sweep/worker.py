"""The work of a sweep: one case, many road seeds (runs in a worker process or a Dask worker).

Named steps, each returning its value: :func:`case_bridge` (the bridge of a case, girders
scaled), :func:`build_case` (the model and the case-level quantities, kept per process so the
modes are solved once per case), :func:`case_road` (the road of a seed, the same surface for
every case: common random numbers), :func:`simulate_run`, :func:`run_measures` (what a run
measures, listed in the package docstring), :func:`one_run` and :func:`run_case`.
"""
from __future__ import annotations

import time
import warnings

import numpy as np

from ..units import FT, IN, KIP, LB_FT, parse_quantity
from .cases import scale_girders
from .settings import RunSettings, RunTask

_MODEL_CACHE: dict = {}          # per worker process: case key -> (bridge, model, case results)
_ROAD_CACHE: dict = {}           # per worker process: (class, seed, window, gauge) -> RoadTracks


def _clear_roadway_m(doc: dict, bridge) -> float:
    """Deck width between the barriers' inner faces (for the number of design lanes)."""
    from .. import sections as S
    width = bridge.right_edge_m - bridge.left_edge_m
    for bar in doc.get("barriers", []):
        if "width" in bar:
            width -= parse_quantity(bar["width"], "length")
        elif "profile" in bar and bar["profile"] in S.BARRIER_PROFILES:
            width -= S.BARRIER_PROFILES[bar["profile"]]().base_width_m
    return width


def _midspan_rows(model):
    from ..dynamics import default_outputs
    out = default_outputs(model)
    idx = [i for i, n in enumerate(out.names) if n.startswith("mid_g")]
    return out.rows[idx]


def lane_y(bridge, lane: str) -> float:
    """The vehicle centre line's y (m).

    Parameters
    ----------
    bridge : grillage_lib.bridge.Bridge
    lane : str
        ``"centre"`` (midway between the deck edges) or a y with its unit (``"120 in"``).

    Returns
    -------
    float
    """
    if lane == "centre":
        return bridge.centre_y_m
    return parse_quantity(lane, "length", field="sweep.lane")


def static_worst_deflection(model, vehicle, lane_y_m: float, n_positions: int = 97):
    """The vehicle's static axle loads moved along a lane: the worst midspan deflection.

    Parameters
    ----------
    model : grillage_lib.assembly.Model
    vehicle : grillage_lib.vehicles.Vehicle
    lane_y_m : float
        The vehicle centre line's y (m).
    n_positions : int, optional
        Positions from the first axle on the near bearing to the last on the far one.

    Returns
    -------
    tuple of (float, int)
        The most negative midspan deflection (m) of any girder line, and that line (0-based).
    """
    import scipy.sparse.linalg as spla

    from ..loads import wheel_load_vector
    bridge = model.bridge
    wx, wy, P = vehicle.wheel_x_m, lane_y_m + vehicle.wheel_y_m, vehicle.wheel_static_n
    xs = np.linspace(0.0, bridge.span_m + wx.max(), n_positions)
    F = np.column_stack([model.reduce(wheel_load_vector(model.grid, x - wx, wy, P)) for x in xs])
    W = _midspan_rows(model) @ spla.splu(model.K.tocsc()).solve(F)   # (girders, positions)
    k, j = np.unravel_index(np.argmin(W), W.shape)
    return float(W[k, j]), int(k)


def case_results(settings: RunSettings, bridge, model) -> dict:
    """Case-level quantities: frequencies, static deflection, AASHTO LRFD, Wright-Walker.

    Parameters
    ----------
    settings : RunSettings
    bridge : grillage_lib.bridge.Bridge
    model : grillage_lib.assembly.Model

    Returns
    -------
    dict
        The case columns of the results table (``f1_hz`` .. ``lane_y_in``; the package
        docstring lists them).
    """
    from .. import criteria as C
    from ..dynamics import modes_below
    from ..modal import solve_modes
    # the modes the runs use (cached on the model); at least three for the report
    f = modes_below(model, 3.0 * settings.f_max_hz).frequencies_hz
    if len(f) < 3:
        f = solve_modes(model, 3).frequencies_hz
    y = lane_y(bridge, settings.lane)
    static, k = static_worst_deflection(model, settings.vehicle, y)
    # whole-section stiffness and mass (with full-length modifiers at midspan)
    EI = 0.0
    for gk, g in enumerate(bridge.girders):
        fac = 1.0
        for m in bridge.modifiers:
            if m.girder == gk and m.x_start_m <= bridge.span_m / 2 <= m.x_end_m:
                fac *= m.factor
        EI += g.E_pa * g.I_m4 * fac
    mass = sum(g.mass_kg_m for g in bridge.girders)
    width = _clear_roadway_m(settings.doc, bridge)
    n_lanes = C.design_lanes(width)
    lrfd = C.lrfd_live_load_deflection(bridge.span_m, EI, n_lanes)
    depth = np.nanmax([g.depth_m for g in bridge.girders])
    return {
        "f1_hz": float(f[0]), "f2_hz": float(f[1]), "f3_hz": float(f[2]),
        "beam_f1_hz": float(C.beam_frequency_hz(EI, mass, bridge.span_m)),
        "static_deflection_in": static / IN, "static_girder": int(k + 1),
        "EI_total_kip_in2": EI / (KIP * IN**2),
        "mass_lb_ft": mass / LB_FT,
        "total_mass_kg": float(model.total_mass_kg),
        "span_to_depth": float(bridge.span_m / depth) if np.isfinite(depth) else float("nan"),
        "clear_roadway_ft": width / FT, "design_lanes": int(n_lanes),
        "lrfd_truck_in": lrfd["truck"] / IN, "lrfd_truck25_lane_in": lrfd["truck25_lane"] / IN,
        "lrfd_deflection_in": lrfd["governing"] / IN,
        "l800_in": float(C.aashto_deflection_limit(bridge.span_m)) / IN,
        "wright_walker_accel_in_s2": float(C.wright_walker_acceleration(
            static, f[0], bridge.span_m, settings.speed_m_s)) / IN,
        "lane_y_in": y / IN,
    }


def case_bridge(settings: RunSettings):
    """The bridge of a case: its document compiled, the girders scaled.

    Parameters
    ----------
    settings : RunSettings

    Returns
    -------
    grillage_lib.bridge.Bridge
    """
    from ..files.bridge_file import bridge_from_dict
    bridge = bridge_from_dict(settings.doc, settings.file)
    if settings.girder_scale != 1.0:
        bridge = scale_girders(settings.doc, bridge, settings.girder_scale, settings.scaling,
                               settings.file, settings.thickness_exponent)
    return bridge


def build_case(settings: RunSettings) -> tuple:
    """The bridge, model and case-level quantities of a case, kept per process (four cases).

    Parameters
    ----------
    settings : RunSettings

    Returns
    -------
    tuple
        ``(bridge, model, case_results)``.
    """
    from ..assembly import assemble
    key = settings.case_key
    if key in _MODEL_CACHE:
        return _MODEL_CACHE[key]
    bridge = case_bridge(settings)
    model = assemble(bridge)
    caseres = case_results(settings, bridge, model)
    if len(_MODEL_CACHE) >= 4:
        _MODEL_CACHE.pop(next(iter(_MODEL_CACHE)))
    _MODEL_CACHE[key] = (bridge, model, caseres)
    return _MODEL_CACHE[key]


def case_road(settings: RunSettings, seed: int):
    """The road of a seed over the sweep's window (one surface per seed: every case of a seed
    crosses the same road), kept per process.

    Parameters
    ----------
    settings : RunSettings
    seed : int

    Returns
    -------
    grillage_lib.road.RoadTracks or None
        None for ``roughness = "none"``.
    """
    from ..road import road_for_run
    if settings.roughness == "none":
        return None
    vehicle = settings.vehicle
    gauge = float(np.ptp(vehicle.wheel_y_m)) if vehicle.n_wheels > 1 else 0.0
    gauge = gauge if gauge > 0 else 1.8
    x0, x1 = settings.window
    rkey = (settings.roughness, int(seed), float(x0), float(x1), round(gauge, 9))
    road = _ROAD_CACHE.get(rkey)
    if road is None:
        road = road_for_run(settings.roughness, seed=seed, x_min_m=x0, x_max_m=x1,
                            track_spacing_m=gauge)
        if len(_ROAD_CACHE) >= 128:
            _ROAD_CACHE.pop(next(iter(_ROAD_CACHE)))
        _ROAD_CACHE[rkey] = road
    return road


def simulate_run(settings: RunSettings, bridge, model, seed: int, road):
    """The coupled run of one seed.

    Parameters
    ----------
    settings : RunSettings
    bridge : grillage_lib.bridge.Bridge
    model : grillage_lib.assembly.Model
    seed : int
    road : grillage_lib.road.RoadTracks or None

    Returns
    -------
    tuple of (grillage_lib.dynamics.SimulationResult, float)
        The run and its wall time (s).
    """
    from ..dynamics import simulate
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = simulate(model, settings.vehicle, settings.speed_m_s,
                     lane_offset_m=lane_y(bridge, settings.lane), road=road, seed=seed,
                     dt_s=settings.dt_s, f_max_hz=settings.f_max_hz,
                     free_vibration_s=settings.free_vibration_s,
                     approach_m=settings.approach_m, outputs=settings.outputs)
    return r, time.perf_counter() - t0


def run_measures(settings: RunSettings, bridge, r) -> dict:
    """What a run measures at the girder midspans (the package docstring lists them).

    Parameters
    ----------
    settings : RunSettings
    bridge : grillage_lib.bridge.Bridge
    r : grillage_lib.dynamics.SimulationResult

    Returns
    -------
    dict
        ``max_deflection_in`` .. ``steps`` (without the seed and the wall time).
    """
    import scipy.signal as sig

    from .. import criteria as C
    vehicle = settings.vehicle
    ng = bridge.n_girders
    W = np.column_stack([r.disp[f"mid_g{k + 1}"] for k in range(ng)])
    A = np.column_stack([r.acc[f"mid_g{k + 1}"] for k in range(ng)])
    i, k = np.unravel_index(np.argmin(W), W.shape)
    ia, ka = np.unravel_index(np.argmax(np.abs(A)), A.shape)
    fs = 1.0 / r.dt_s
    fc = settings.lowpass_hz
    if fc < 0.5 * fs:
        sos = sig.butter(4, fc, fs=fs, output="sos")
        A_lp = sig.sosfiltfilt(sos, A, axis=0)
    else:
        A_lp = A
    Aw = C.wk_filter(A, r.dt_s)
    on = (r.time_s >= 0.0) & (r.time_s <= (bridge.span_m + vehicle.wheel_x_m.max())
                              / settings.speed_m_s)
    aw = C.weighted_rms(Aw[on], axis=0) if on.any() else np.zeros(ng)
    mtvv = C.running_rms(Aw, r.dt_s, 1.0).max(axis=0)
    return {
        "max_deflection_in": float(W[i, k]) / IN, "max_deflection_girder": int(k + 1),
        "max_deflection_t_s": float(r.time_s[i]),
        "max_abs_accel_in_s2": float(abs(A[ia, ka])) / IN, "max_abs_accel_girder": int(ka + 1),
        "max_abs_accel_t_s": float(r.time_s[ia]),
        "max_abs_accel_lp_in_s2": float(np.abs(A_lp).max()) / IN,
        "aw_rms_m_s2": float(aw.max()), "mtvv_m_s2": float(mtvv.max()),
        "lost_contact": len(r.lost_contact), "n_modes": int(r.n_modes),
        "steps": int(r.steps),
    }


def one_run(settings: RunSettings, bridge, model, seed: int) -> dict:
    """One seed of a case: road, run, measures.

    Parameters
    ----------
    settings : RunSettings
    bridge : grillage_lib.bridge.Bridge
    model : grillage_lib.assembly.Model
    seed : int

    Returns
    -------
    dict
        The run's row: ``seed``, the measures of :func:`run_measures`, ``run_wall_s``.
    """
    r, wall = simulate_run(settings, bridge, model, seed, case_road(settings, seed))
    return {"seed": int(seed), **run_measures(settings, bridge, r), "run_wall_s": wall}


def run_case(task: RunTask) -> list:
    """Worker entry: build (or reuse) the case's model, run its seeds.

    Parameters
    ----------
    task : RunTask

    Returns
    -------
    list of (str, dict)
        ``(run key, row)`` per seed, the row the case's quantities and the run's.
    """
    settings = task.settings
    bridge, model, caseres = build_case(settings)
    out = []
    for seed, key in zip(task.seeds, task.keys):
        row = dict(caseres)
        row.update(one_run(settings, bridge, model, seed))
        out.append((key, row))
    return out


# The names the traffic study (grillage_lib.traffic) calls with its payload dicts.
def _build(payload) -> tuple:
    return build_case(RunSettings.of(payload))


def _one_run(payload, bridge, model, seed) -> dict:
    return one_run(RunSettings.of(payload), bridge, model, seed)
