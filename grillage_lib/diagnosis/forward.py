"""The model side of a diagnosis: what the sensors of a recordings folder read under a model.

For every run the engine's :func:`grillage_lib.dynamics.simulate` (modal path) is run with the
sensors as outputs (:func:`grillage_lib.dynamics.sensor_outputs`); then

* **static correction** (mode-acceleration method): the modes above the modal cut-off respond
  quasi-statically, so their share of every output, ``o^T (K^-1 - Phi Omega^-2 Phi^T) f(t)``, is
  added from the wheel loads ``f(t)`` (the contact forces of a sprung vehicle). Without it a
  40-mode modal solution misses 5-10 % of a midspan strain and up to half of a strain near a
  bearing; with it the model agrees with the full-DOF Newmark solution to 0.2 % of the peak
  (strain) and 0.01 % (deflection), at a tenth of its cost. The engine's own residual
  flexibility in the coupling (the same truncated modes felt by the wheels,
  :func:`grillage_lib.dynamics.residual_wheel_flexibility`) stays on: it changes the contact
  forces ``f(t)`` only, and this correction maps them to the sensors, so the truncated modes
  are counted once in each place;
* **anti-alias filter**: where ``runs.csv`` gives ``antialias_hz`` the outputs pass the same
  low-pass an acquisition applies (modelled as a 4-pole Butterworth, causal, digitised at the
  simulation rate), so that its delay and roll-off are in the model, not in the residual;
* the filtered history is sampled at the record's times, shifted by the run's arrival time
  (t = 0 of the simulation is the first axle at the first bearing line it meets), by linear
  interpolation on the fine simulation grid (at most 1 ms, at least 20 steps per period of the
  highest frequency the record resolves).

Everything a mechanism changes reaches this module through public objects: a modified
:class:`~grillage_lib.bridge.Bridge`, another :class:`~grillage_lib.vehicles.Vehicle`, a
:class:`~grillage_lib.road.RoadTracks`, a speed or a path, and the instrument gains and drifts.
"""
from __future__ import annotations

import hashlib
import math
import warnings
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
import scipy.signal as ss
import scipy.sparse.linalg as spla

from .. import kernels
from ..assembly import assemble
from ..dynamics import modes_below, sensor_outputs, simulate
from ..loads import point_operator
from ..modal import modal_damping_ratios, solve_modes

# the engine's own mode-acceleration correction (displacement-type outputs only) is switched off:
# this module applies it to every output, accelerations included (the second difference of
# the quasi-static share)
import inspect as _inspect
_HAS_ENGINE_CORRECTION = "static_correction" in _inspect.signature(simulate).parameters

AA_ORDER = 4            # anti-alias filter order assumed for the acquisition (Butterworth)
F_CAP_HZ = 50.0         # highest frequency the model resolves at most (see Forward)
APPROACH_SPRUNG_M = 100 * 0.0254   # vehicle start before the bridge for sprung vehicles
APPROACH_FORCE_M = 0.05            # a moving force does nothing before it arrives
FREE_DECAY = 1e-4       # free vibration simulated until every mode has decayed to this share


@dataclass(frozen=True)
class SensorSpec:
    id: str
    kind: str              # strain | accel | disp | tilt
    girder: int            # 0-based girder line
    x_m: float             # along the span (on the girder line for strain/tilt)
    y_m: float
    z_m: float
    to_si: float
    units: str


def sensor_specs(bridge, recordings) -> list[SensorSpec]:
    """The recordings' sensors on the bridge (deck x to span position on an oblique mesh)."""
    tan = math.tan(bridge.skew_rad)
    out = []
    for s in recordings.sensors.values():
        k = bridge.girder_index(s.girder)
        y = s.y_m if s.kind in ("disp", "accel") else float(bridge.girders[k].y_m)
        out.append(SensorSpec(s.id, s.kind, k, s.x_m - y * tan, y, s.z_m, s.to_si, s.units))
    return out


@dataclass
class RunSetting:
    """How a run is simulated: vehicle, speed (m/s), path (m), direction, road."""
    vehicle: object
    speed: float
    lane: float
    direction: int
    road: object = None
    key: tuple = ()


@dataclass
class SimResponse:
    tau: np.ndarray           # simulation time (s), 0 at arrival
    P: np.ndarray             # (n_tau, n_sensors) SI, filtered
    dP: np.ndarray            # time derivative of P
    t_cross: float            # time from arrival until the last axle leaves


def _nbytes(res: SimResponse) -> int:
    return res.tau.nbytes + res.P.nbytes + res.dP.nbytes


@dataclass
class ModelEntry:
    model: object
    out: object
    G: np.ndarray = None      # (n_free, n_out) residual flexibility of the truncated modes
    f1_hz: float = float("nan")
    G_static: np.ndarray = None   # (n_free, n_out) static flexibility K^-1 O^T
    decay_s: float = None         # free vibration simulated at most (Forward.free_decay_s)


class Forward:
    """Simulated sensor histories for runs under bridges, with caching."""

    CACHE_BYTES = 2_000_000_000   # simulated histories kept, at most (bytes)

    def __init__(self, sensors: list[SensorSpec], f_hi_hz: float, aa_hz: dict,
                 cache_size: int = 4000, cache_bytes: int | None = None):
        """``f_hi_hz``: the highest frequency the records resolve (the anti-alias corner, or
        0.45 fs); the model resolves up to ``min(f_hi_hz, F_CAP_HZ)`` (time step 1/20 of its
        period, at most 1 ms; modes to 2.5 times it integrated, the rest quasi-static). Above
        50 Hz neither the test vehicles nor the girder modes they excite carry measurable
        response: against OpenSees on the I-287 the residual of every channel is the same
        with 50 and with 80 Hz (tests/test_diagnosis.py checks the agreement).

        ``cache_size`` and ``cache_bytes`` bound the simulations kept (least recently used
        dropped first; default :attr:`CACHE_BYTES`, 2 GB): a simulation is a pure function of
        its key, so the bound changes only how often one is computed again, never a result.
        Unbounded by bytes, the I-287 field diagnosis (10 runs x 31 sensors, about 2,200
        simulations of several MB each) held 16 GB."""
        self.sensors = sensors
        self.kinds = np.array([s.kind for s in sensors])
        self.f_hi = float(min(f_hi_hz, F_CAP_HZ))
        self.cutoff_hz = max(2.5 * self.f_hi, 30.0)
        self.dt = min(1e-3, 1.0 / (20.0 * self.f_hi))
        self.aa_hz = aa_hz                 # run id -> corner (nan: none)
        self._models: dict = {}
        self._sims: OrderedDict = OrderedDict()
        self.cache_size = cache_size
        self.cache_bytes = self.CACHE_BYTES if cache_bytes is None else int(cache_bytes)
        self._sims_bytes = 0
        self.n_sims = 0
        self.sim_s = 0.0
        self._ops = OrderedDict()          # wheel point operators by grid and wheel positions
        self._sos = {}                     # anti-alias filters by corner

    # ---------------------------------------------------------------- models
    def entry(self, bridge, key) -> ModelEntry:
        if key in self._models:
            return self._models[key]
        model = assemble(bridge)
        specs = [(s.id, s.kind, s.girder, s.x_m, s.y_m, s.z_m) for s in self.sensors]
        out = sensor_outputs(model, specs)
        e = ModelEntry(model, out)
        if len(self._models) > 64:
            self._models.pop(next(iter(self._models)))
        self._models[key] = e
        return e

    def _residual_flexibility(self, e: ModelEntry, n_modes: int):
        if e.G is not None:
            return e.G
        model = e.model
        modes = None
        for k, v in model.cache.items():
            if isinstance(k, tuple) and k and k[0] == "modes" and len(v.frequencies_hz) == n_modes:
                modes = v
        if modes is None:
            modes = solve_modes(model, n_modes)
        O = e.out.rows.toarray().T                  # (n_free, n_out)
        phi = modes.shapes
        e.G = self.static_flexibility(e) - phi @ ((phi.T @ O) / (modes.omega ** 2)[:, None])
        e.f1_hz = float(modes.frequencies_hz[0])
        return e.G

    @staticmethod
    def static_flexibility(e: ModelEntry) -> np.ndarray:
        """``K^-1 O^T`` (n_free, n_out): every output's static response to a unit load on each
        free DOF (the outputs' influence surfaces, by reciprocity)."""
        if e.G_static is None:
            O = e.out.rows.toarray().T
            e.G_static = spla.splu(e.model.K.tocsc()).solve(O)
        return e.G_static

    def quasi_static(self, bridge, bkey, vehicle, speed, lane, direction, tau) -> np.ndarray:
        """The outputs' quasi-static histories (SI; no inertia, no filter) under the vehicle's
        static wheel loads moving at ``speed`` (m/s) along ``lane`` (m), at times ``tau`` (s)
        after the front axle meets the first bearing line: ``sum_w P_w a_w(t)^T K^-1 O^T``,
        ``a_w`` the deck point operator of wheel ``w`` (zero off the deck). Accelerations read
        zero. Shape (len(tau), n_out)."""
        from ..dynamics import wheel_positions
        e = self.entry(bridge, bkey)
        G = self.static_flexibility(e)
        _, X, Y = wheel_positions(bridge, vehicle, speed, lane, direction, tau)
        f, c = _free_point_operators(e.model, X, Y)      # not kept: each path of a scan is new
        P = np.ascontiguousarray(np.broadcast_to(vehicle.wheel_static_n, X.shape), dtype=float)
        out = np.zeros((X.shape[0], G.shape[1]))
        kernels.wheel_static_correction(f, c, P, np.ascontiguousarray(G, dtype=float), out)
        out[:, self.kinds == "accel"] = 0.0
        return out

    def first_frequency(self, bridge, key) -> float:
        e = self.entry(bridge, key)
        if not np.isfinite(e.f1_hz):
            m = solve_modes(e.model, 1)
            e.f1_hz = float(m.frequencies_hz[0])
        return e.f1_hz

    # ---------------------------------------------------------------- runs
    def response(self, bridge, bkey, run_id: str, rs: RunSetting, t_after_s: float) -> SimResponse:
        """The filtered sensor histories of one run (cached by bridge key and run setting)."""
        key = (bkey, run_id, rs.key, round(rs.speed, 10), round(rs.lane, 10), rs.direction,
               round(t_after_s, 1))
        hit = self._sims.get(key)
        if hit is not None:
            self._sims.move_to_end(key)
            return hit
        import time
        t0 = time.perf_counter()
        e = self.entry(bridge, bkey)
        veh = rs.vehicle
        span = bridge.span_m
        veh_len = float(veh.wheel_x_m.max()) if veh.n_wheels else 0.0
        t_cross = (span + veh_len + abs(math.tan(bridge.skew_rad)) * (bridge.right_edge_m
                                                                       - bridge.left_edge_m)) / rs.speed
        approach = APPROACH_SPRUNG_M if veh.is_dynamic else APPROACH_FORCE_M
        kw = {"static_correction": False} if _HAS_ENGINE_CORRECTION else {}
        t_free = max(min(t_after_s, self.free_decay_s(e)), 0.2)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = simulate(e.model, veh, rs.speed, lane_offset_m=rs.lane, road=rs.road,
                         dt_s=self.dt, approach_m=approach, free_vibration_s=t_free,
                         method="modal", cutoff_hz=self.cutoff_hz, outputs=e.out,
                         direction=rs.direction, **kw)
        names = e.out.names
        P = np.column_stack([r.acc[n] if k == "accel" else r.disp[n]
                             for n, k in zip(names, self.kinds)])
        G = self._residual_flexibility(e, r.n_modes)
        corr = self._static_correction(e, bridge, veh, rs, r, G)
        acc_cols = self.kinds == "accel"
        if acc_cols.any():
            # the quasi-static share's acceleration (second difference of its history)
            ca = np.zeros_like(corr[:, acc_cols])
            c = corr[:, acc_cols]
            ca[1:-1] = (c[2:] - 2 * c[1:-1] + c[:-2]) / self.dt ** 2
            corr[:, acc_cols] = ca
        P = P + corr
        aa = self.aa_hz.get(run_id, float("nan"))
        if np.isfinite(aa) and aa < 0.45 / self.dt:
            sos = self._sos.get(aa)
            if sos is None:
                sos = self._sos[aa] = ss.butter(AA_ORDER, aa, fs=1.0 / self.dt, output="sos")
            # sosfilt along axis 0 returns a Fortran-ordered array: make it row-major once
            # here, not at every sampling (the same numbers)
            P = np.ascontiguousarray(ss.sosfilt(sos, P, axis=0))
        dP = np.gradient(P, self.dt, axis=0)
        res = SimResponse(r.time_s, P, dP, t_cross)
        self._keep(key, res)
        self.n_sims += 1
        self.sim_s += time.perf_counter() - t0
        return res

    def free_decay_s(self, e: ModelEntry) -> float:
        """How long the free vibration after a crossing is simulated at most: until the
        slowest-decaying integrated mode's envelope ``exp(-zeta omega t)`` has fallen to
        :data:`FREE_DECAY` of its value when the last axle left (later samples hold the
        history's last value, :func:`sample`). The modes are those the simulation keeps (the
        model's cache: no extra eigen-solution). Unbounded without damping."""
        if e.decay_s is None:
            modes = modes_below(e.model, self.cutoff_hz)
            rate = modal_damping_ratios(e.model.bridge.damping, modes.omega) * modes.omega
            e.decay_s = (math.log(1.0 / FREE_DECAY) / float(rate.min()) if rate.size
                         and rate.min() > 0 else math.inf)
        return e.decay_s

    def _keep(self, key, res: SimResponse):
        """Keep a simulation, dropping the least recently used ones beyond the bounds."""
        self._sims[key] = res
        self._sims_bytes += _nbytes(res)
        while self._sims and (len(self._sims) > self.cache_size
                              or self._sims_bytes > self.cache_bytes):
            _, old = self._sims.popitem(last=False)
            self._sims_bytes -= _nbytes(old)

    @staticmethod
    def _wheels(bridge, veh, rs, r):
        wx = veh.wheel_x_m
        if rs.direction == 1:
            X = r.front_axle_x_m[:, None] - wx[None, :]
            Y = np.broadcast_to(rs.lane + veh.wheel_y_m, X.shape)
        else:
            X = r.front_axle_x_m[:, None] + wx[None, :]
            Y = np.broadcast_to(rs.lane - veh.wheel_y_m, X.shape)
        return X, Y

    OPS_CACHE = 16       # wheel operators kept (a fit's runs at their kinematics)

    def _operators(self, model, X, Y):
        """The wheels' deck point operators on free DOF numbers (-1: fixed), kept by content
        (the grid and the wheel positions): a fit evaluates every run under many models on
        one grid at unchanged speed and path."""
        g = model.grid
        b = g.bridge
        h = hashlib.sha1()
        for a in (np.asarray(g.s_m, float), np.asarray(g.y_m, float),
                  np.array([b.skew_rad, b.span_m]), model.full_to_free, X, Y):
            h.update(np.ascontiguousarray(a).tobytes())
        key = (X.shape, h.hexdigest())
        hit = self._ops.get(key)
        if hit is not None:
            self._ops.move_to_end(key)
            return hit
        out = _free_point_operators(model, X, Y)
        self._ops[key] = out
        while len(self._ops) > self.OPS_CACHE:
            self._ops.popitem(last=False)
        return out

    def _static_correction(self, e, bridge, veh, rs, r, G):
        """``A(t) G``: the wheel forces' nodal loads through the residual flexibility
        (:func:`grillage_lib.kernels.wheel_static_correction`, the module docstring)."""
        model = e.model
        X, Y = self._wheels(bridge, veh, rs, r)
        f, c = self._operators(model, X, np.ascontiguousarray(Y))
        P = r.wheel_force_n if veh.is_dynamic else np.broadcast_to(veh.wheel_static_n, X.shape)
        out = np.zeros((X.shape[0], G.shape[1]))
        kernels.wheel_static_correction(f, c, np.ascontiguousarray(P, dtype=float),
                                        np.ascontiguousarray(G, dtype=float), out)
        return out


def _free_point_operators(model, X, Y):
    """The deck point operators of wheels at ``X``, ``Y`` (step, wheel) on free DOF numbers
    (-1: fixed) and their coefficients, each (step, wheel, entry), row-major."""
    n_t, n_w = X.shape
    d, c = point_operator(model.grid, X.ravel(), np.ascontiguousarray(Y).ravel())
    return (np.ascontiguousarray(model.full_to_free[d].reshape(n_t, n_w, -1)),
            np.ascontiguousarray(c.reshape(n_t, n_w, -1)))


def sample(resp: SimResponse, t_rel: np.ndarray):
    """Interpolate a response (and its derivative) at times relative to arrival; zero before
    the simulation starts, the last value after it ends (linear between the simulation's
    steps: :func:`grillage_lib.kernels.sample_rows`)."""
    tau = resp.tau
    n_o = resp.P.shape[1]
    P = np.empty((len(t_rel), n_o))
    dP = np.empty((len(t_rel), n_o))
    kernels.sample_rows(np.ascontiguousarray(resp.P), np.ascontiguousarray(resp.dP),
                        np.ascontiguousarray(t_rel, dtype=float), float(tau[0]),
                        float(tau[1] - tau[0]), P, dP)
    return P, dP
