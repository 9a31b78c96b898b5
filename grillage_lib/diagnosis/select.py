"""Name and model: choose the smallest set of mechanisms that explains the residual, and fit it.

The data are whitened: every residual sample is divided by its sensor's noise standard
deviation times the square root of the noise's autocorrelation time, so that the sum of squares
``chi2`` is a chi-square with ``N_eff`` (the sum of 1/tau over the samples) degrees of freedom
when the model explains everything.

1. **Sensitivities.** Each candidate's sensitivity ``J = d prediction / d parameter`` at the
   engineer's model (one simulation set per candidate at a physical step; analytic for the
   instrument candidates; for the vehicle's dynamics at five body frequencies; for girder
   damage the quasi-static adjoint sensitivity of every girder element,
   ``lambda_o^T K_e u(t)``, summed over contiguous element segments).
2. **Sparse screening.** With the nuisances (each run's arrival, and speed or path where the
   notes are blank) profiled out, each candidate's best linear improvement ``dchi2`` (one-sided
   where the physics is, e.g. a loss of composite action only lowers the composite fraction).
3. **Evidence.** A candidate enters when its Bayesian information criterion improves after a
   nonlinear fit (``scipy.optimize.least_squares``, the nuisances fitted with it):
   ``dBIC = dchi2 - k ln N_eff - ln(n_alternatives) > 0`` (k parameters; the last term pays for
   picking one of n sensors, joints or damage segments), **and** it is material: its effect
   changes some sensor in some run by at least ``A_MIN = 1`` noise standard deviations (an
   effect smaller than that is not visible in any one record; the benchmark effects are 3-10).
   Forward selection, the best candidate per round, each mechanism id at most once, at most
   ``MAX_MECHANISMS = 3`` (more simultaneous omissions than that are not identifiable from a
   load test: the verdict is then ``unexplained``; its partial explanation may go on to
   ``MAX_PARTIAL_MECHANISMS``, keeping those beyond three that are material beyond the
   model-form budget, where the verdict stays ``unexplained``: pipeline).
4. **Explained?** After the fit, every sensor's residual variance over all runs (and every
   sensor x run x window cell's) is compared with its pre-arrival noise by an F-test at a family
   error rate of 0.1 % (Bonferroni over sensors and over cells), allowing a model-form floor of
   ``EPS_MODEL = 0.5 %`` of the predicted signal (the agreement of this model with an
   independent code, OpenSees, on the same grillage: benchmarks/vs_opensees.py and the
   diagnosis tests). Consistent -> ``missing_physics`` (or ``no_missing_physics`` with no
   mechanism); not -> ``unexplained``.

Uncertainties, added in quadrature: the noise, ``(J^T J)^-1`` of the whitened problem at the
solution (fresh finite differences) scaled by the reduced chi-square where that exceeds one; the
model form, the model-form budget's discrepancy propagated to the parameters
(budget.parameter_variance); the frequency budget's share; and, for a
mechanism resting on priors, the change that compensates each prior moved by its standard
deviation.
"""
from __future__ import annotations

import math
import time
import dataclasses
from dataclasses import dataclass

import numpy as np
import scipy.sparse.linalg as spla
from scipy import stats
from scipy.optimize import least_squares, minimize_scalar

from ..elements import local_stiffness, to_global
from ..grid import GIRDER
from ..loads import point_operator
from . import mechanisms as MM
from .forward import RunSetting, sample
from .locate import lowpass, refine_arrival

A_MIN = 1.0
EPS_PRIOR = 0.2              # share of a prior-based mechanism's own effect it is trusted to
PRIOR_BASED = ("vehicle_interaction", "joint_bump")
MAX_MECHANISMS = 3
#: where the residual stays unexplained with MAX_MECHANISMS fitted, the selection goes on by the
#: same evidence to at most this many for the partial explanation (pipeline; never named)
MAX_PARTIAL_MECHANISMS = 6
EPS_MODEL = 0.005
ALPHA_FAMILY = 1e-3
SCREEN_TOP = 3
VI_GRID_HZ = (1.4, 1.9, 2.4, 2.9)
SPEED_GRID = (-0.10, -0.05, 0.05, 0.10)   # ln of the common speed factors screened exactly
DAMAGE_MAX_FRACTION = 0.35   # longest damaged length screened, as a fraction of the span


class _Sum:
    """Several responses added (the joint-bump effect on a moving force)."""

    def __init__(self, parts):
        self.parts = parts
        self.t_cross = parts[0][0].t_cross

    def at(self, t_rel):
        if len(self.parts) == 1 and self.parts[0][1] == 1.0:
            return sample(self.parts[0][0], t_rel)       # (0 + 1 x p: the same numbers)
        P = dP = 0.0
        for resp, s in self.parts:
            p, d = sample(resp, t_rel)
            P = P + s * p
            dP = dP + s * d
        return P, dP


class Problem:
    """The data, the nuisances and the model evaluations of one diagnosis.

    A run's speed is ``reference x exp(dspeed)`` and its path ``reference + dlane``: the
    reference is the logged value (times the speed-error factor, plus the lateral offset of the
    active mechanisms) or, where the note is blank, the nuisance estimate ``run.speed`` /
    ``run.lane``; ``dspeed`` and ``dlane`` are per-run nuisances bounded by the notes' precision
    (half a unit of the last digit written) for logged values.
    """

    def __init__(self, ctx: MM.Context, forward, noise=None):
        self.ctx = ctx
        self.fw = forward
        self.runs = ctx.runs
        self._veh = {}
        self.n_eval = 0
        if noise is not None:
            self.set_noise(noise)

    def set_noise(self, noise):
        self.noise = noise
        self.w = 1.0 / (noise.sigma * np.sqrt(noise.tau))

    # ------------------------------------------------------------------ model evaluation
    def vehicle(self, state, run):
        v = self.ctx.vehicles[run.id]
        if state.vehicle_fn is None:
            return v
        key = (state.vkey, run.vehicle)
        if key not in self._veh:
            self._veh[key] = state.vehicle_fn(v)
        return self._veh[key]

    def ref_speed(self, state, run):
        return run.speed if run.speed_blank else run.speed_logged * state.speed_factor

    def ref_lane(self, state, run):
        return run.lane if run.lane_blank else run.lane_logged + state.lane_shift

    def setting(self, state, run, dspeed=None, dlane=None, speed=None, lane=None):
        veh = self.vehicle(state, run)
        ds = run.dspeed if dspeed is None else dspeed
        dl = run.dlane if dlane is None else dlane
        sp_ = speed if speed is not None else self.ref_speed(state, run) * math.exp(ds)
        ln = lane if lane is not None else self.ref_lane(state, run) + dl
        return RunSetting(veh, float(sp_), float(ln), run.direction, state.road,
                          key=(state.vkey, state.rkey))

    def _t_after(self, run, rs, bridge):
        veh_len = float(rs.vehicle.wheel_x_m.max()) if rs.vehicle.n_wheels else 0.0
        t_cross = (bridge.span_m + veh_len) / rs.speed
        t_a = run.arrival if np.isfinite(run.arrival) else run.t[0]
        need = run.t[-1] - t_a - t_cross + 0.25
        return max(0.5, math.ceil(need / 0.5) * 0.5)

    def response(self, state, run, **kw):
        rs = self.setting(state, run, **kw)
        b = state.bridge
        t_after = self._t_after(run, rs, b)
        resp = self.fw.response(b, state.bkey, run.id, rs, t_after)
        if state.bump_effect:
            h, xj, ramp = state.bump_effect
            key = ("bump_prior", run.vehicle)
            if key not in self._veh:
                self._veh[key] = MM.sprung_version(self.ctx.vehicles[run.id],
                                                   MM.PRIOR_BUMP_BODY_HZ)
            veh = self._veh[key]
            rs0 = RunSetting(veh, rs.speed, rs.lane, rs.direction, None, key=key + (0.0,))
            rs1 = RunSetting(veh, rs.speed, rs.lane, rs.direction,
                             MM.joint_road(b, h, xj, ramp), key=key + (round(h, 9), xj, ramp))
            r0 = self.fw.response(b, state.bkey, run.id, rs0, t_after)
            r1 = self.fw.response(b, state.bkey, run.id, rs1, t_after)
            return _Sum([(resp, 1.0), (r1, 1.0), (r0, -1.0)])
        return _Sum([(resp, 1.0)])

    def predict(self, state, run, t_a=None, **kw):
        """(P, dP, t_cross) at the record's times (SI, zero removed), instrument effects in."""
        self.n_eval += 1
        resp = self.response(state, run, **kw)
        t_a = run.arrival if t_a is None else t_a
        P, dP = resp.at(run.t - t_a)
        P = P * state.gains
        dP = dP * state.gains
        if np.any(state.drifts):
            P = P + state.drifts[None, :] * (run.t - self.t_ref(run))[:, None]
        return P, dP, resp.t_cross

    def t_ref(self, run):
        """Mean time of the pre-arrival window (where the zero is measured)."""
        n = max(run.pre_n, 1)
        return float(np.mean(run.t[:n]))

    def whitened(self, run, P):
        """Whitened residual on the fit window, zero where the record is missing."""
        R = (run.Y[run.fit0:] - run.zero[None, :] - P[run.fit0:]) * self.w[None, :]
        return np.where(np.isfinite(R), R, 0.0)

    def valid(self, run):
        return np.isfinite(run.Y[run.fit0:])

    def n_eff(self, runs):
        return float(sum((self.valid(r) / self.noise.tau[None, :]).sum() for r in runs))

    # ------------------------------------------------------------------ nuisance helpers
    def fit_arrival(self, state, run, coarse=False, **kw):
        """Arrival time of a run under a state (Gauss-Newton; a coarse search first)."""
        from .locate import coarse_arrival
        resp = self.response(state, run, **kw)
        drift = None
        if np.any(state.drifts):
            drift = state.drifts[None, :] * (run.t - self.t_ref(run))[:, None]
        t0 = run.arrival
        if coarse or not np.isfinite(t0):
            t0 = coarse_arrival(run, resp.parts[0][0], self.noise.sigma, run.zero)
        return _refine_sum(run, resp, self.noise.sigma, run.zero, t0, state.gains, drift)

    def search_blank(self, state, run, what, local=False):
        """Bounded 1-D search of a blank speed or path (arrival re-fitted at each trial):
        the quasi-static scan over the plausible range (:meth:`scan_speed`,
        :meth:`scan_lane`), then Brent's bounded method around its best (3 % of the speed,
        0.3 m of the path); ``local``: Brent only, around the current speed or path."""
        b = state.bridge
        if what == "speed":
            def f(u):
                return self._chi2_at(state, run, speed=math.exp(u))

            if not (local and np.isfinite(run.speed)):
                run.speed = self.scan_speed(state, run)
            a, c = math.log(run.speed) - 0.03, math.log(run.speed) + 0.03
            res = minimize_scalar(f, bounds=(a, c), method="bounded", options={"xatol": 5e-4})
            run.speed = math.exp(res.x)
        else:
            def f(y):
                return self._chi2_at(state, run, lane=y)

            if not (local and np.isfinite(run.lane)):
                # the quasi-static scan across the deck places the path (and, on the way, the
                # arrival, so that the simulations below run over the record's remaining
                # length rather than the whole record)
                run.lane, run.arrival = self.scan_lane(state, run)
            a, c = run.lane - 0.3, run.lane + 0.3
            res = minimize_scalar(f, bounds=(a, c), method="bounded", options={"xatol": 0.002})
            run.lane = float(res.x)
        if what == "speed":
            run.dspeed = 0.0
        else:
            run.dlane = 0.0

    def scan_speed(self, state, run, v_min=1.5, v_max=45.0, n=240):
        """Speed of a run whose note is blank, from the quasi-static response: one simulation
        at a reference speed, low-passed below half the first frequency, is a function of the
        vehicle's position, so at any other speed it is the same history time-scaled; every
        speed of a 1.4 % grid is scored with the best arrival (FFT cross-correlation)."""
        b = state.bridge
        v_ref = 10.0
        resp = self.response(state, run, speed=v_ref).parts[0][0]
        f1 = self.fw.first_frequency(b, state.bkey)
        f_lp = 0.5 * f1
        dt = resp.tau[1] - resp.tau[0]
        Pq = lowpass(resp.P, f_lp, 1.0 / dt)
        Yz = run.Y - run.zero[None, :]
        Yq = lowpass(Yz, f_lp, run.fs)
        ok = np.isfinite(Yz)
        Yq = np.where(ok, Yq, 0.0)
        W = 1.0 / self.noise.sigma ** 2
        nrec = len(run.t)
        nfft = 1 << int(math.ceil(math.log2(2 * nrec)))
        FY = np.fft.rfft(Yq, nfft, axis=0)
        FV = np.fft.rfft(ok.astype(float), nfft, axis=0)
        best = (-np.inf, v_ref)
        veh = self.vehicle(state, run)
        L = b.span_m + float(veh.wheel_x_m.max())
        for v in np.geomspace(v_min, v_max, n):
            T = L / v + 1.0
            m = int(T * run.fs)
            if m >= nrec:
                continue
            tt = np.arange(m) / run.fs * v / v_ref          # time at the reference speed
            p = np.column_stack([np.interp(tt, resp.tau, Pq[:, j], left=0.0, right=0.0)
                                 for j in range(Pq.shape[1])])
            FP = np.fft.rfft(p, nfft, axis=0)
            FP2 = np.fft.rfft(p ** 2, nfft, axis=0)
            c = np.fft.irfft(FY * np.conj(FP), nfft, axis=0)[:nrec - m]
            e = np.fft.irfft(FV * np.conj(FP2), nfft, axis=0)[:nrec - m]
            score = (2 * c - e) @ W
            k = int(np.argmax(score))
            if score[k] > best[0]:
                best = (float(score[k]), float(v))
        return best[1]

    def scan_lane(self, state, run, step_m=0.05):
        """Path (and arrival) of a run whose path note is blank, from the quasi-static
        response: below half the first frequency a crossing is the static wheel loads' walk
        over the sensors' influence surfaces (:meth:`Forward.quasi_static`), so every path of a
        ``step_m`` grid across the deck is scored, with the best arrival (FFT
        cross-correlation), on the low-passed record at a rate of eight times that corner.
        The speed is the run's current one. Returns (lane, arrival) in m and s."""
        from .locate import lowpass
        b = state.bridge
        rs = self.setting(state, run, lane=b.centre_y_m)
        veh = rs.vehicle
        f_lp = 0.5 * self.fw.first_frequency(b, state.bkey)
        q = max(1, int(run.fs // (8.0 * f_lp)))
        fs = run.fs / q
        Yz = run.Y - run.zero[None, :]
        ok = np.isfinite(Yz)
        Yq = np.where(ok, lowpass(Yz, f_lp, run.fs), 0.0)[::q]
        ok = ok[::q]
        cols = self.fw.kinds != "accel"           # accelerations carry no quasi-static part
        W = 1.0 / self.noise.sigma[cols] ** 2
        nrec = Yq.shape[0]
        L = (b.span_m + float(veh.wheel_x_m.max())
             + abs(math.tan(b.skew_rad)) * (b.right_edge_m - b.left_edge_m))
        m = min(int((L / rs.speed + 1.0) * fs), nrec - 1)
        tau = np.arange(m) / fs
        nfft = 1 << int(math.ceil(math.log2(nrec + m)))
        # chi2(shift) = sum_j W_j sum_t (Y_j - p_j(t - shift))^2 over the recorded samples
        #             = const - sum_j W_j [2 (Y_j * p_j) - (V_j * p_j^2)](shift)  (correlations)
        FY = 2.0 * np.fft.rfft(Yq[:, cols], nfft, axis=0) * W
        FV = np.fft.rfft(ok[:, cols].astype(float), nfft, axis=0) * W
        scores = {}

        def score(y):
            y = round(float(y), 9)
            if y not in scores:
                p = lowpass(self.fw.quasi_static(b, state.bkey, veh, rs.speed, y, run.direction,
                                                 tau)[:, cols], f_lp, fs)
                spec = (np.sum(FY * np.conj(np.fft.rfft(p, nfft, axis=0)), axis=1)
                        - np.sum(FV * np.conj(np.fft.rfft(p * p, nfft, axis=0)), axis=1))
                sc = np.fft.irfft(spec, nfft)[:nrec - m]
                k = int(np.argmax(sc))
                scores[y] = (float(sc[k]), float(run.t[k * q]))
            return scores[y]

        # a coarse pass across the deck (five steps), then the step around its best
        coarse = np.arange(b.left_edge_m, b.right_edge_m + 2.5 * step_m, 5 * step_m)
        y0 = max(coarse, key=lambda y: score(y)[0])
        fine = y0 + step_m * np.arange(-5, 6)
        y1 = max(fine, key=lambda y: score(y)[0])
        return round(float(y1), 9), score(y1)[1]

    def _chi2_at(self, state, run, **kw):
        return self._arrival_chi2(state, run, coarse=True, **kw)[0]

    def refine_kinematics(self, state, run, iters=2):
        """Arrival, and speed and path within the notes' precision (bounded linear least
        squares on finite-difference sensitivities, twice). The unbounded estimates (what the
        records alone say, within 10 % and 1 m) are kept as ``run.dspeed_free`` and
        ``run.dlane_free``: a speed or path error common to the runs starts from them."""
        from scipy.optimize import lsq_linear
        run.dspeed_free, run.dlane_free = run.dspeed, run.dlane
        for it in range(iters + 1):
            free = it == 0                          # first the records alone, then bounded
            if free:
                keep = (run.arrival, run.dspeed, run.dlane)
            P, dP, _ = self.predict(state, run)
            r = self.whitened(run, P).ravel()
            cols = [(dP[run.fit0:] * self.w[None, :] * self.valid(run)).ravel()]
            lo, hi = [-2.0 / run.fs], [2.0 / run.fs]
            names = ["arrival"]
            if run.speed_prec > 0 and not run.speed_blank:
                h = 0.5 * run.speed_prec
                P2, _, _ = self.predict(state, run, dspeed=run.dspeed + h)
                cols.append((self.whitened(run, P2).ravel() - r) / h * -1.0)
                b_ = 0.1 if free else run.speed_prec
                lo.append(-b_ - run.dspeed)
                hi.append(b_ - run.dspeed)
                names.append("speed")
            if run.lane_prec > 0 and not run.lane_blank:
                h = 0.5 * run.lane_prec
                P2, _, _ = self.predict(state, run, dlane=run.dlane + h)
                cols.append((self.whitened(run, P2).ravel() - r) / h * -1.0)
                b_ = 1.0 if free else run.lane_prec
                lo.append(-b_ - run.dlane)
                hi.append(b_ - run.dlane)
                names.append("lane")
            A = np.column_stack(cols)
            # r(theta) ~ r - A d  (A = d prediction / d theta, whitened; arrival: -dP)
            A[:, 0] = -A[:, 0]
            sol = lsq_linear(A, r, bounds=(np.array(lo), np.array(hi)))
            for nm, d in zip(names, sol.x):
                if nm == "arrival":
                    run.arrival += float(d)
                elif nm == "speed":
                    run.dspeed += float(d)
                else:
                    run.dlane += float(d)
            if free:
                run.dspeed_free, run.dlane_free = run.dspeed, run.dlane
                run.arrival, run.dspeed, run.dlane = keep
                run.dspeed = float(np.clip(run.dspeed_free, -run.speed_prec, run.speed_prec))
                run.dlane = float(np.clip(run.dlane_free, -run.lane_prec, run.lane_prec))
        if run.speed_prec > 0 and not run.speed_blank:
            self._scan_logged_speed(state, run)

    def _arrival_chi2(self, state, run, coarse=False, **kw):
        """(chi-square of the whole record, arrival) with the arrival re-fitted, from the
        run's current arrival or (``coarse``) from a coarse search. The whole record: the
        same samples for every trial."""
        from .locate import coarse_arrival
        resp = self.response(state, run, **kw)
        t0 = (coarse_arrival(run, resp.parts[0][0], self.noise.sigma, run.zero) if coarse
              else run.arrival)
        t_a, _ = _refine_sum(run, resp, self.noise.sigma, run.zero, t0, state.gains, None)
        P, _ = resp.at(run.t - t_a)
        R = (run.Y - run.zero[None, :] - P * state.gains) / self.noise.sigma[None, :]
        return float(np.nansum(R ** 2)), t_a

    def _scan_logged_speed(self, state, run):
        """A logged speed's error within the notes' precision by a bounded 1-D search (Brent),
        the arrival re-fitted at each trial; kept where it lowers the chi-square. The linear
        steps above can stall or overshoot here: sharp axle-entry transients (strong on an
        oblique mesh, where each wheel crosses the bearing line on its own) make the residual
        far from linear in the speed, while a 0.5 % speed error shifts the last transients by
        tens of milliseconds."""
        c0, _ = self._arrival_chi2(state, run)
        p = run.speed_prec
        res = minimize_scalar(lambda d: self._arrival_chi2(state, run, dspeed=d)[0],
                              bounds=(-p, p), method="bounded",
                              options={"xatol": p / 40, "maxiter": 14})
        if res.fun < c0:
            run.dspeed = float(res.x)
            _, run.arrival = self._arrival_chi2(state, run)

    def common_kinematic(self, runs, what):
        """A speed factor (or path offset, m) common to the logged runs, from their free
        estimates: their mean weighted by the notes' precision (a rounding error of the note
        is uniform within it: variance precision^2 / 3), and each run's remaining deviation
        within its precision."""
        rows = [(r.dspeed_free if what == "speed" else r.dlane_free,
                 r.speed_prec if what == "speed" else r.lane_prec, r) for r in runs
                if getattr(r, "dspeed_free", None) is not None
                and not (r.speed_blank if what == "speed" else r.lane_blank)]
        rows = [x for x in rows if x[1] > 0]
        if not rows:
            return 0.0, {}
        w = np.array([3.0 / p ** 2 for _, p, _ in rows])
        d = np.array([v for v, _, _ in rows])
        common = float(np.sum(w * d) / np.sum(w))
        rest = {r.id: float(np.clip(v - common, -p, p)) for v, p, r in rows}
        return common, rest


def _refine_sum(run, resp, sig, zero, t_a, gains=None, drift=None, iters=6):
    """Gauss-Newton on the arrival for a (sum) response (:func:`.locate.refine_arrival`)."""
    return refine_arrival(run, resp, sig, zero, t_a, iters=iters, gains=gains, drift=drift)


# ====================================================================== the fit
@dataclass
class FitResult:
    active: list                  # [(Candidate, x)]
    chi2: float
    n_eff: float
    x: list                       # per candidate: fitted values (fit coordinates)
    sd: list                      # per candidate: SDs (fit coordinates)
    nuis: dict                    # run id -> (arrival, dspeed, dlane)
    effect_sigma: float = 0.0     # largest effect of the last-added candidate (noise SDs)
    effect_where: tuple = ()
    nfev: int = 0
    wall_s: float = 0.0
    red_chi2: float = 1.0
    corr: np.ndarray = None
    sd_parts: dict = None         # the SDs' parts: noise, model_form, priors (fit coordinates)
    r: np.ndarray = None          # the whitened data residual at the solution

    def apply(self, runs):
        for r in runs:
            if r.id in self.nuis:
                r.arrival, r.dspeed, r.dlane = self.nuis[r.id]


class Fitter:
    """Nonlinear least squares of the active mechanisms with the run nuisances: each run's
    arrival, its speed and path where blank (wide bounds) and, with ``kinematic=True``, within
    the notes' precision where logged."""

    def __init__(self, prob: Problem, runs):
        self.prob = prob
        self.runs = runs

    def _layout(self, kinematic):
        """Nuisance columns (kind, run, lower, upper, prior SD): a logged speed or path is
        known to its notes' precision, a uniform prior approximated by a Gaussian of the same
        standard deviation (precision / sqrt 3) in the fit and in the covariance."""
        cols = []
        for r in self.runs:
            cols.append(("arrival", r.id, -0.3, 0.3, 0.0))
            if r.speed_blank:
                cols.append(("speed", r.id, -0.5 - r.dspeed, 0.5 - r.dspeed, 0.0))
            elif kinematic and r.speed_prec > 0:
                cols.append(("speed", r.id, -r.speed_prec - r.dspeed, r.speed_prec - r.dspeed,
                             r.speed_prec / math.sqrt(3)))
            if r.lane_blank:
                cols.append(("lane", r.id, -3.0 - r.dlane, 3.0 - r.dlane, 0.0))
            elif kinematic and r.lane_prec > 0:
                cols.append(("lane", r.id, -r.lane_prec - r.dlane, r.lane_prec - r.dlane,
                             r.lane_prec / math.sqrt(3)))
        return cols

    def fit(self, active, J_init=None, max_nfev=10, with_sd=True, kinematic=False,
            frequency_sd=0.0, budget=None, mass_scale=0.0):
        """Fit the active mechanisms' parameters with the run nuisances (bounded least
        squares on the whitened residual). With ``with_sd`` the parameters' SDs hold the
        noise's part, the model form's (the discrepancy of the model-form ``budget``
        propagated, budget.parameter_variance; required with ``with_sd``), the priors' and,
        with
        ``frequency_sd`` (the model-form budget's relative SD of the frequencies,
        budget.Budget.frequency), what a frequency error of that size moves them by: a mass
        or stiffness parameter trades against it. ``mass_scale`` (``u``): every model of the fit
        on the bridge with its masses scaled by ``exp(u)`` (budget.mass_scaled_state), the
        frequency nuisance held at its profiled value (budget.profiled_frequency) for
        mechanisms that leave the bridge's modes alone (:func:`leaves_modes_alone`)."""
        t0 = time.perf_counter()
        prob = self.prob
        if mass_scale:
            from .budget import mass_scaled_state

            def realise(act):
                return mass_scaled_state(MM.realise(prob.ctx, act), mass_scale)
        else:
            def realise(act):
                return MM.realise(prob.ctx, act)
        m = sum(len(c.params) for c, _ in active)
        if with_sd and m and budget is None:
            raise ValueError("Fitter.fit: the parameters' SDs need the model-form budget "
                             "(budget=budget.measure(...)), or with_sd=False")
        ncols = self._layout(kinematic)
        x0 = np.concatenate([np.atleast_1d(np.asarray(x, float)) for _, x in active]) \
            if active else np.zeros(0)
        lo = np.concatenate([[p.lo for p in c.params] for c, _ in active]) if active else np.zeros(0)
        hi = np.concatenate([[p.hi for p in c.params] for c, _ in active]) if active else np.zeros(0)
        steps = np.concatenate([[abs(p.step) if p.step else 0.1 for p in c.params]
                                for c, _ in active]) if active else np.zeros(0)
        base = {r.id: (r.arrival, r.dspeed, r.dlane) for r in self.runs}
        nlo = np.array([c[2] for c in ncols])
        nhi = np.array([c[3] for c in ncols])
        theta0 = np.concatenate([np.clip(x0, lo + 1e-12, hi - 1e-12),
                                 np.clip(np.zeros(len(ncols)), nlo, nhi)])
        lo_all = np.concatenate([lo, nlo])
        hi_all = np.concatenate([hi, nhi])
        run_index = {r.id: i for i, r in enumerate(self.runs)}
        sizes = [r.Y[r.fit0:].size for r in self.runs]
        offs = np.concatenate([[0], np.cumsum(sizes)])
        cache = {}

        def split(theta):
            xs = []
            i = 0
            for c, _ in active:
                n = len(c.params)
                xs.append(theta[i:i + n])
                i += n
            nu = {(kind, rid): v for (kind, rid, _, _, _), v in zip(ncols, theta[m:])}
            return xs, nu

        def run_args(r, nu):
            ta = base[r.id][0] + nu.get(("arrival", r.id), 0.0)
            ds = base[r.id][1] + nu.get(("speed", r.id), 0.0)
            dl = base[r.id][2] + nu.get(("lane", r.id), 0.0)
            return ta, ds, dl

        def evaluate(theta):
            key = tuple(np.round(theta, 12))
            if key in cache:
                return cache[key]
            xs, nu = split(theta)
            st = realise([(c, x) for (c, _), x in zip(active, xs)])
            out_r, out_d = [], []
            for r in self.runs:
                ta, ds, dl = run_args(r, nu)
                P, dP, _ = prob.predict(st, r, ta, dspeed=ds, dlane=dl)
                out_r.append(prob.whitened(r, P).ravel())
                out_d.append((dP[r.fit0:] * prob.w[None, :] * prob.valid(r)).ravel())
            res = (np.concatenate(out_r), out_d, st)
            if len(cache) > 40:
                cache.pop(next(iter(cache)))
            cache[key] = res
            return res

        prior = np.array([c[4] for c in ncols])
        pri = np.flatnonzero(prior > 0)
        base_nu = np.array([base[c[1]][1] if c[0] == "speed" else base[c[1]][2] if c[0] == "lane"
                            else 0.0 for c in ncols])

        def fun(theta):
            r = evaluate(theta)[0]
            if len(pri):
                # prior rows: (the run's total speed or path change) / prior SD
                r = np.concatenate([r, (base_nu[pri] + theta[m:][pri]) / prior[pri]])
            return r

        def prior_rows(J):
            if not len(pri):
                return J
            P = np.zeros((len(pri), J.shape[1]))
            P[np.arange(len(pri)), m + pri] = 1.0 / prior[pri]
            return np.vstack([J, P])

        state = {"J_m": None, "theta": None, "r": None, "Jn": None}
        if J_init is not None and m:
            state["J_m"] = np.array(J_init, float).reshape(-1, m)

        def nuisance_cols(theta, r0, dlist):
            cols = np.zeros((len(r0), len(ncols)))
            xs, nu = split(theta)
            st = None
            for j, (kind, rid, _, _, _) in enumerate(ncols):
                i = run_index[rid]
                sl = slice(offs[i], offs[i + 1])
                if kind == "arrival":
                    cols[sl, j] = dlist[i]            # r = y - g P(t - t_a): dr/dt_a = g dP
                    continue
                if st is None:
                    st = realise([(c, x) for (c, _), x in zip(active, xs)])
                r = self.runs[i]
                ta, ds, dl = run_args(r, nu)
                if kind == "speed":
                    h = max(0.5 * r.speed_prec, 1e-4) if not r.speed_blank else 0.01
                    P2, _, _ = prob.predict(st, r, ta, dspeed=ds + h, dlane=dl)
                else:
                    h = max(0.5 * r.lane_prec, 1e-3) if not r.lane_blank else 0.02
                    P2, _, _ = prob.predict(st, r, ta, dspeed=ds, dlane=dl + h)
                cols[sl, j] = (prob.whitened(r, P2).ravel() - r0[sl]) / h
            return cols

        def mech_fd(theta, r0):
            J = np.zeros((len(r0), m))
            for k in range(m):
                h = 0.5 * steps[k]
                t2 = theta.copy()
                if t2[k] + h > hi_all[k]:
                    h = -h
                t2[k] += h
                J[:, k] = (evaluate(t2)[0] - r0) / h
            return J

        def jac(theta):
            r0, dlist, _ = evaluate(theta)
            if m:
                if state["J_m"] is None:
                    state["J_m"] = mech_fd(theta, r0)
                elif state["theta"] is not None:
                    dth = theta[:m] - state["theta"][:m]
                    nrm = float(dth @ dth)
                    if nrm > 0:
                        # Broyden rank-one update of the mechanism columns (the nuisances'
                        # share of the change predicted by their own columns)
                        dr = r0 - state["r"] - state["Jn"] @ (theta[m:] - state["theta"][m:])
                        Jm = state["J_m"]
                        state["J_m"] = Jm + np.outer(dr - Jm @ dth, dth) / nrm
            if state.get("Jn_kin") is None or not len(pri):
                Jn = nuisance_cols(theta, r0, dlist)
                state["Jn_kin"] = Jn
            else:
                # speed and path columns kept from the first evaluation (tiny changes; the
                # sensitivity to them hardly moves), arrival columns fresh (analytic)
                Jn = state["Jn_kin"].copy()
                for j, (kind, rid, _, _, _) in enumerate(ncols):
                    if kind == "arrival":
                        i = run_index[rid]
                        Jn[:, j] = 0.0
                        Jn[offs[i]:offs[i + 1], j] = dlist[i]
            state["theta"], state["r"], state["Jn"] = theta.copy(), r0.copy(), Jn
            return prior_rows(np.hstack([state["J_m"] if m else np.zeros((len(r0), 0)), Jn]))

        sol = least_squares(fun, theta0, jac=jac, bounds=(lo_all, hi_all), method="trf",
                            x_scale="jac", max_nfev=max_nfev, ftol=1e-4, xtol=1e-6)
        theta = sol.x
        r0, dlist, st = evaluate(theta)
        chi2 = float(r0 @ r0)
        chi2_prior = float(np.sum(fun(theta)[len(r0):] ** 2))
        n_eff = prob.n_eff(self.runs)
        xs, nu = split(theta)
        sds = [np.full(len(c.params), np.nan) for c, _ in active]
        red = max(1.0, chi2 / max(n_eff - len(theta), 1.0))
        corr = None
        parts = {}
        if with_sd and m:
            Jm = mech_fd(theta, r0)
            J = prior_rows(np.hstack([Jm, nuisance_cols(theta, r0, dlist)]))
            Ginv = np.linalg.pinv(J.T @ J)
            cov = Ginv * red
            var_noise = np.maximum(np.diag(cov), 0.0)

            def shift(dr):
                """Parameter change that compensates a change dr of the data residual."""
                v = np.concatenate([dr, np.zeros(J.shape[0] - len(dr))])
                return -Ginv @ (J.T @ v)

            y_w = np.concatenate([np.where(prob.valid(r), (r.Y[r.fit0:] - r.zero[None, :])
                                           * prob.w[None, :], 0.0).ravel() for r in self.runs])
            # model form: the budget's discrepancy propagated (budget.parameter_variance)
            from .budget import parameter_variance
            var_model = np.zeros(len(theta))
            var_model[:m] = parameter_variance(prob, self.runs, J[:len(r0)] @ Ginv[:, :m],
                                               y_w - r0, budget)
            # priors of prior-based mechanisms, one standard deviation each
            var_prior = np.zeros(len(theta))
            for n_, (c, _) in enumerate(active):
                for name, (val, sd_p) in c.priors().items():
                    act2 = [(cc.with_prior(name, val + sd_p) if j == n_ else cc, xx)
                            for j, ((cc, _), xx) in enumerate(zip(active, xs))]
                    st2 = realise(act2)
                    rr = []
                    for r in self.runs:
                        ta, ds, dl = run_args(r, nu)
                        P2, _, _ = prob.predict(st2, r, ta, dspeed=ds, dlane=dl)
                        rr.append(prob.whitened(r, P2).ravel())
                    var_prior += shift(np.concatenate(rr) - r0) ** 2
            # the frequency budget: every frequency one budget SD higher (the bridge's mass
            # scaled by 1 / (1 + b_f)^2), the residual's change compensated by the parameters
            var_freq = np.zeros(len(theta))
            if frequency_sd > 0:
                from .budget import mass_scaled_state
                stf = mass_scaled_state(st, -2.0 * math.log1p(frequency_sd))
                rr = []
                for r in self.runs:
                    ta, ds, dl = run_args(r, nu)
                    P2, _, _ = prob.predict(stf, r, ta, dspeed=ds, dlane=dl)
                    rr.append(prob.whitened(r, P2).ravel())
                var_freq = shift(np.concatenate(rr) - r0) ** 2
            sd_all = np.sqrt(var_noise + var_model + var_prior + var_freq)
            parts = {"noise": np.sqrt(var_noise[:m]), "model_form": np.sqrt(var_model[:m]),
                     "priors": np.sqrt(var_prior[:m]), "frequency_budget": np.sqrt(var_freq[:m])}
            i = 0
            for n_, (c, _) in enumerate(active):
                k = len(c.params)
                sds[n_] = sd_all[i:i + k]
                i += k
            dd = np.sqrt(np.outer(np.diag(cov), np.diag(cov)))
            corr = np.where(dd > 0, cov / np.where(dd > 0, dd, 1), 0)[:m, :m]
        nuis = {r.id: run_args(r, nu) for r in self.runs}
        return FitResult(active=[(c, x) for (c, _), x in zip(active, xs)], chi2=chi2,
                         n_eff=n_eff, x=xs, sd=sds, nuis=nuis, nfev=sol.nfev,
                         wall_s=time.perf_counter() - t0, red_chi2=red, corr=corr,
                         sd_parts=parts, r=r0)


def leaves_modes_alone(active) -> bool:
    """Whether none of the mechanisms moves the bridge's frequencies: road, vehicle,
    kinematics and instruments act on what loads or reads the bridge, and damping on its decay
    alone. Their parameters do not trade against the frequency nuisance, so a fit may hold it
    at its profiled value (the record's first frequency) instead of fitting them on a model
    whose free vibration drifts out of phase with the record's."""
    return bool(active) and all(c.layer != "bridge" or c.id == "damping" for c, _ in active)


def fit_all(fitter, trials, **kw):
    """``[fitter.fit(t, **kw) for t in trials]`` for independent trial sets, on the cores
    (:mod:`._parallel`: the same numbers as the serial loop); the workers' simulation counts
    are added to the forward model's."""
    import dataclasses

    from ._parallel import run_all
    fw = fitter.prob.fw
    n0, s0 = fw.n_sims, fw.sim_s

    def task(t):
        def go():
            fr = fitter.fit(t, **kw)
            return dataclasses.replace(fr, active=None), fw.n_sims, fw.sim_s
        return go

    out = run_all([task(t) for t in trials])
    serial = fw.n_sims != n0
    fits = []
    for t, (fr, n_end, s_end) in zip(trials, out):
        if not serial:
            fw.n_sims += n_end - n0
            fw.sim_s += s_end - s0
        fr.active = [(c, x) for (c, _), x in zip(t, fr.x)]
        fits.append(fr)
    return fits


# ====================================================================== screening
@dataclass
class Screen:
    cand: object
    dchi2: float
    x: np.ndarray                 # linear estimate (fit coordinates)
    effect_sigma: float
    penalty: float
    J: np.ndarray = None          # whitened sensitivity (for the fit's first Jacobian)
    note: str = ""

    @property
    def dbic(self):
        return self.dchi2 - self.penalty


class Screener:
    """Linearised sensitivities of every candidate at the engineer's model."""

    def __init__(self, prob: Problem, runs, base_state, base_fit: FitResult):
        self.prob = prob
        self.runs = runs
        self.base = base_state
        self.fit = base_fit
        self.n_eff = prob.n_eff(runs)
        self.lnN = math.log(max(self.n_eff, 2.0))
        P0, D0, offs = [], [], [0]
        self.tau_sqrt = np.sqrt(prob.noise.tau)
        for r in runs:
            P, dP, _ = prob.predict(base_state, r)
            P0.append(P)
            D0.append(dP)
            offs.append(offs[-1] + r.Y[r.fit0:].size)
        self.P0, self.D0 = P0, D0
        self.offs = offs
        self.r0 = np.concatenate([prob.whitened(r, P).ravel() for r, P in zip(runs, P0)])
        self._build_projector()

    # nuisance projection per run
    def _build_projector(self):
        prob = self.prob
        self.blocks = []
        for i, r in enumerate(self.runs):
            cols = [(self.D0[i][r.fit0:] * prob.w[None, :] * prob.valid(r)).ravel()]
            if r.speed_blank:
                P2, _, _ = prob.predict(self.base, r, dspeed=r.dspeed + 0.01)
                cols.append((prob.whitened(r, P2).ravel() - prob.whitened(r, self.P0[i]).ravel()) / 0.01)
            if r.lane_blank:
                P2, _, _ = prob.predict(self.base, r, dlane=r.dlane + 0.02)
                cols.append((prob.whitened(r, P2).ravel() - prob.whitened(r, self.P0[i]).ravel()) / 0.02)
            N = np.column_stack(cols)
            Q, _ = np.linalg.qr(N)
            self.blocks.append(Q)

    def project(self, v):
        out = v.copy()
        for i, Q in enumerate(self.blocks):
            sl = slice(self.offs[i], self.offs[i + 1])
            out[sl] -= Q @ (Q.T @ v[sl])
        return out

    def sensitivity(self, cand, dx):
        """Whitened d(prediction)/dx by a forward difference at the base (all runs)."""
        prob = self.prob
        x = cand.x0 + dx
        st = MM.realise(prob.ctx, [(cand, x)])
        cols = []
        for i, r in enumerate(self.runs):
            P, _, _ = prob.predict(st, r)
            cols.append(((P[r.fit0:] - self.P0[i][r.fit0:]) * prob.w[None, :] * prob.valid(r)).ravel())
        return np.concatenate(cols) / dx[0]

    def effect_sigma(self, Jx):
        """Largest change of one sensor (noise SDs) for a whitened prediction change."""
        worst = 0.0
        ns = len(self.prob.ctx.sensors)
        for i, r in enumerate(self.runs):
            blk = Jx[self.offs[i]:self.offs[i + 1]].reshape(-1, ns) * self.tau_sqrt[None, :]
            worst = max(worst, float(np.abs(blk).max()) if blk.size else 0.0)
        return worst

    def linear(self, cand, J, r, one_sided_sign=0, step=None):
        PJ = self.project(J)
        g = float(PJ @ PJ)
        if g <= 0:
            return Screen(cand, 0.0, cand.x0, 0.0, self.penalty(cand), J)
        # r(x) = r - J (x - x0)
        a = float(PJ @ r) / g
        if one_sided_sign and a * one_sided_sign < 0:
            a = 0.0
        p0 = cand.params[0]
        a = float(np.clip(p0.x0 + a, p0.lo, p0.hi) - p0.x0)
        d = 2 * a * float(PJ @ r) - a * a * g
        eff = self.effect_sigma(J * a)
        return Screen(cand, max(d, 0.0), cand.x0 + a, eff, self.penalty(cand), J)

    def penalty(self, cand):
        return len(cand.params) * self.lnN + math.log(max(cand.n_alternatives, 1))

    # ------------------------------------------------------------------ all candidates
    def screen_all(self, cands, r=None, skip_ids=()):
        prob = self.prob
        r = self.r0 if r is None else r
        Pr = self.project(r)
        out = []
        ns = len(prob.ctx.sensors)
        self._J = getattr(self, "_J", {})
        for c in cands:
            if c.id in skip_ids:
                continue
            if c.layer == "instrument":
                out.append(self._instrument(c, Pr, ns))
                continue
            if c.id == "vehicle_interaction":
                out.append(self._vehicle(c, r))
                continue
            p = c.params[0]
            one = 0
            if c.id in ("bearing_restraint", "added_mass"):
                one = 1
            if c.id == "composite_loss":
                one = -1
            if c.id == "barrier_participation" and p.x0 <= p.lo + 1e-9:
                one = 1
            if c.label not in self._J:
                self._J[c.label] = self.sensitivity(c, np.array([p.step]))
            scr = lin = self.linear(c, self._J[c.label], r, one)
            # also screened exactly where the records' own estimate puts it, the better of
            # the two kept: a sensitivity at the engineer's model cannot follow a change that
            # wraps the phase of the free vibration or shifts an influence line by much of
            # its width
            x_f1 = getattr(self, "added_mass_psf", None)
            if c.id == "added_mass" and x_f1 is not None:
                # frequencies as data: where the records' first frequency puts the mass
                ex = self.exact(c, np.array([float(np.clip(x_f1, p.lo, p.hi))]), r)
                scr = ex if ex.dchi2 > scr.dchi2 else scr
            if c.id == "speed_error":
                # on a grid of common speed factors (SPEED_GRID, as the vehicle's body
                # frequency) and where the runs' free estimates put it, each run's remaining
                # deviation within its note's precision (as the trial fit starts,
                # pipeline.diagnose); only beyond the tightest note (within it a speed error
                # is a nuisance)
                common, rest = prob.common_kinematic(self.runs, "speed")
                prec = min((rr.speed_prec for rr in self.runs if not rr.speed_blank),
                           default=0.0)
                tries = [(g, None) for g in SPEED_GRID if abs(g) > prec]
                if abs(common) > prec:
                    tries.append((common, ("speed", rest)))
                for g, kin in tries:
                    xk = float(np.clip(math.exp(g), p.lo, p.hi))
                    # (a trial from a grid point starts there: pipeline.diagnose)
                    ex = self.exact(c, np.array([xk]), r, kinematic=kin,
                                    note="grid" if kin is None else "")
                    if kin is not None:
                        # the trial starts there as from the linear screen: its sensitivity
                        # at the logged speed stays the fit's first Jacobian
                        ex = dataclasses.replace(ex, J=lin.J)
                    scr = ex if ex.dchi2 > scr.dchi2 else scr
            out.append(scr)
        return out

    def exact(self, c, x, r, kinematic=None, note=""):
        """The candidate's improvement of the residual ``r`` at ``x``, not linearised: the
        whitened change of the predictions from the engineer's model's, with the nuisance
        projection (the vehicle's body-frequency grid, :meth:`_vehicle`, and the exact screens
        of :meth:`screen_all`). ``kinematic`` = (``"speed"`` or ``"lane"``, {run id:
        deviation}): each run's own speed or path deviation meanwhile; a kinematic
        candidate's arrivals are re-fitted at ``x``."""
        prob = self.prob
        key = (c.label, tuple(np.round(np.asarray(x, float), 9)), kinematic is not None)
        if key not in self._J:
            st = MM.realise(prob.ctx, [(c, x)])
            cols = []
            for i, run in enumerate(self.runs):
                keep = (run.dspeed, run.dlane)
                if kinematic is not None and run.id in kinematic[1]:
                    if kinematic[0] == "speed":
                        run.dspeed = kinematic[1][run.id]
                    else:
                        run.dlane = kinematic[1][run.id]
                try:
                    # a speed or path change moves the whole passage: the arrival re-fitted
                    t_a = (prob._arrival_chi2(st, run, coarse=True)[1] if c.layer == "kinematics"
                           else None)
                    P, _, _ = prob.predict(st, run, t_a)
                finally:
                    run.dspeed, run.dlane = keep
                cols.append(((P[run.fit0:] - self.P0[i][run.fit0:]) * prob.w[None, :]
                             * prob.valid(run)).ravel())
            self._J[key] = np.concatenate(cols)
        D = self._J[key]
        PD = self.project(D)
        d = 2 * float(PD @ r) - float(PD @ PD)
        return Screen(c, max(d, 0.0), np.asarray(x, float), self.effect_sigma(D),
                      self.penalty(c), None, note)

    def _instrument(self, c, Pr, ns):
        prob = self.prob
        j = c.choice["j"]
        cols = []
        for i, run in enumerate(self.runs):
            blk = np.zeros((run.Y.shape[0] - run.fit0, ns))
            if c.id == "sensor_gain":
                blk[:, j] = self.P0[i][run.fit0:, j]
            else:
                blk[:, j] = (run.t[run.fit0:] - prob.t_ref(run)) * prob.ctx.sensors[j].to_si
            blk *= prob.w[None, :] * prob.valid(run)
            cols.append(blk.ravel())
        J = np.concatenate(cols)
        PJ = self.project(J)
        g = float(PJ @ PJ)
        if g <= 0:
            return Screen(c, 0.0, c.x0, 0.0, self.penalty(c), J)
        a = float(PJ @ Pr) / g
        d = a * a * g
        return Screen(c, d, c.x0 + a, self.effect_sigma(J * a), self.penalty(c), J)

    def _vehicle(self, c, r):
        """Body frequency on a grid: the exact (not linearised) improvement at each."""
        return max((self.exact(c, np.array([fb] + [p.x0 for p in c.params[1:]]), r)
                    for fb in VI_GRID_HZ), key=lambda s: s.dchi2)

    # ------------------------------------------------------------------ girder damage
    def element_sensitivities(self, state, r, runs=None):
        """Quasi-static adjoint sensitivity of the whitened predictions to a stiffness loss of
        every girder element (a fraction of its engineer's EI), at ``state``: the projections
        ``B_e = S_e . r`` on the residual ``r`` and the Gram matrix ``G = S^T S``.
        ``S_e(t, o) = lambda_o^T K_e u(t)`` with ``u = K^-1 f(t)`` (the vehicle's static wheel
        loads at the record's times, decimated to 25 Hz on the span) and ``lambda_o = K^-1 o``.
        """
        prob = self.prob
        ctx = prob.ctx
        runs = self.runs if runs is None else runs
        e = prob.fw.entry(state.bridge, state.bkey)
        model = e.model
        grid = model.grid
        g0 = prob.fw.entry(self.base.bridge, self.base.bkey).model.grid
        ns = len(ctx.sensors)
        O = e.out.rows.toarray().T                        # (n_free, n_out)
        lu = spla.splu(model.K.tocsc())
        lam = lu.solve(O)                                  # adjoints
        mem = np.flatnonzero(grid.mem_kind == GIRDER)
        kb = to_global(local_stiffness(g0.mem_L[mem], g0.mem_EI[mem], 0.0 * g0.mem_GJ[mem]),
                       g0.mem_alpha[mem])                  # (n_e, 6, 6), the engineer's EI
        n = grid.mem_nodes[mem]
        dofs = np.column_stack([3 * n[:, 0], 3 * n[:, 0] + 1, 3 * n[:, 0] + 2,
                                3 * n[:, 1], 3 * n[:, 1] + 1, 3 * n[:, 1] + 2])
        fdofs = model.full_to_free[dofs]
        fixed = fdofs < 0
        fd = np.where(fixed, 0, fdofs)
        lam_e = lam[fd]                                    # (n_e, 6, n_out)
        lam_e[fixed] = 0.0
        ne = len(mem)
        B = np.zeros(ne)
        G = np.zeros((ne, ne))
        offs = {run.id: (self.offs[i], self.offs[i + 1]) for i, run in enumerate(self.runs)}
        for run in runs:
            veh = prob.vehicle(state, run)
            rs = prob.setting(state, run)
            t_a = run.arrival
            t = run.t[run.fit0:]
            on = (t >= t_a) & (t <= t_a + run.t_cross)
            k_dec = max(1, int(run.fs // 25))
            idx = np.flatnonzero(on)[::k_dec]
            if len(idx) < 3:
                continue
            tau = t[idx] - t_a
            wx = veh.wheel_x_m
            if run.direction == 1:
                X = rs.speed * tau[:, None] - wx[None, :]
                Y = np.broadcast_to(rs.lane + veh.wheel_y_m, X.shape)
            else:
                X = state.bridge.span_m - rs.speed * tau[:, None] + wx[None, :]
                Y = np.broadcast_to(rs.lane - veh.wheel_y_m, X.shape)
            d, c = point_operator(grid, X.ravel(), np.ascontiguousarray(Y).ravel())
            F = np.zeros((len(tau), grid.n_dof))
            rows = np.repeat(np.arange(len(tau)), X.shape[1] * d.shape[1])
            np.add.at(F, (rows, d.ravel()),
                      (-np.broadcast_to(veh.wheel_static_n, X.shape).ravel()[:, None] * c).ravel())
            U = lu.solve(np.ascontiguousarray(F[:, model.free].T))   # (n_free, n_t)
            Ue = U[fd]                                     # (n_e, 6, n_t)
            Ue[fixed] = 0.0
            v = np.einsum("eab,ebt->eat", kb, Ue)
            S = np.einsum("eao,eat->teo", lam_e, v)        # (n_t, n_e, n_out)
            S *= prob.w[None, None, :] * state.gains[None, None, :]
            o0, o1 = offs[run.id]
            rr = r[o0:o1].reshape(-1, ns)
            rq = lowpass(rr, 10.0, run.fs)[idx]            # smooth like the sensitivity
            ok = prob.valid(run)[idx]
            S = S * ok[:, None, :]
            B += k_dec * np.einsum("teo,to->e", S, rq)
            Sm = S.transpose(1, 0, 2).reshape(ne, -1)
            G += k_dec * (Sm @ Sm.T)
        return mem, B, G

    def damage(self, r=None, top=3):
        """Best damage segments from the quasi-static adjoint screening at the base model."""
        prob = self.prob
        ctx = prob.ctx
        b = self.base.bridge
        grid = prob.fw.entry(b, self.base.bkey).model.grid
        r = self.r0 if r is None else r
        mem, B, G = self.element_sensitivities(self.base, r)
        # segments per girder line
        results = []
        span = b.span_m
        s = b.x_nodes_m
        nsec = len(s) - 1
        count = 0
        table = {}
        for k in range(b.n_girders):
            ids = [int(np.flatnonzero(mem == grid.girder_member(k, i))[0]) for i in range(nsec)]
            Bk = np.concatenate([[0.0], np.cumsum(B[ids])])
            Gk = G[np.ix_(ids, ids)]
            C = np.zeros((nsec + 1, nsec + 1))
            C[1:, 1:] = np.cumsum(np.cumsum(Gk, axis=0), axis=1)
            for i0 in range(nsec):
                for i1 in range(i0 + 1, nsec + 1):
                    if s[i1] - s[i0] > DAMAGE_MAX_FRACTION * span + 1e-9:
                        break
                    count += 1
                    bb = Bk[i1] - Bk[i0]
                    gg = C[i1, i1] - C[i0, i1] - C[i1, i0] + C[i0, i0]
                    if gg <= 0 or bb <= 0:
                        continue
                    loss = bb / gg
                    table[(k, i0, i1)] = (bb * bb / gg, loss)
        self.damage_table = table
        self.damage_count = max(count, 1)
        best_per_girder = {}
        for (k, i0, i1), (d, loss) in table.items():
            if k not in best_per_girder or d > best_per_girder[k][0]:
                best_per_girder[k] = (d, loss, i0, i1)
        ranked = sorted(best_per_girder.items(), key=lambda kv: -kv[1][0])[:top]
        for k, (d, loss, i0, i1) in ranked:
            cand = MM.damage_candidate(ctx, k, i0, i1, self.damage_count)
            loss = min(loss, 0.85)
            scr = Screen(cand, d, np.array([loss]), float("nan"), self.penalty(cand), None,
                         note="quasi-static adjoint screening")
            results.append(scr)
        return results

    def refine_damage(self, fitter, fit, max_moves=4, log=None):
        """Move the ends of the fitted damage segment one element at a time: the two moves
        (extend or shrink at either end) the adjoint sensitivity at the fitted model ranks
        best are refitted, and the better is kept while chi-square falls by more than the
        model-form margin (what an error of EPS_MODEL of the prediction could change the
        difference by). The chi-square of
        every segment tried is kept (``self.damage_tried``) for the uncertainty of the
        location and of the loss."""
        prob = self.prob
        tried = {}
        for _ in range(max_moves):
            k_dmg = next((i for i, (c, _) in enumerate(fit.active) if c.id == "girder_damage"), None)
            if k_dmg is None:
                break
            cand, x = fit.active[k_dmg]
            k, i0, i1 = cand.choice["k"], cand.choice["i0"], cand.choice["i1"]
            tried[(k, i0, i1)] = (fit.chi2, float(x[0]), fit.r)
            st = MM.realise(prob.ctx, fit.active)
            fit.apply(self.runs)
            r = np.concatenate([prob.whitened(run, prob.predict(st, run)[0]).ravel()
                                for run in self.runs])
            mem, B, G = self.element_sensitivities(st, r)
            grid = prob.fw.entry(self.base.bridge, self.base.bkey).model.grid
            nsec = grid.n_sections - 1
            idx = {i: int(np.flatnonzero(mem == grid.girder_member(k, i))[0]) for i in range(nsec)}
            loss = float(x[0])
            moves = []
            for name, el, sign, n0, n1 in (("extend left", i0 - 1, 1, i0 - 1, i1),
                                           ("extend right", i1, 1, i0, i1 + 1),
                                           ("shrink left", i0, -1, i0 + 1, i1),
                                           ("shrink right", i1 - 1, -1, i0, i1 - 1)):
                if el < 0 or el >= nsec or n1 - n0 < 1 or (k, n0, n1) in tried:
                    continue
                e_ = idx[el]
                bb, gg = B[e_], G[e_, e_]
                gain = bb * bb / gg if gg > 0 and bb * sign > 0 else 0.0
                moves.append((gain, name, n0, n1))
            moves.sort(reverse=True)
            best = None
            s_ = grid.s_m
            trials = []
            for gain, name, n0, n1 in moves[:2]:
                new = MM.damage_candidate(prob.ctx, k, n0, n1, cand.n_alternatives)
                l_new = min(0.85, loss * (s_[i1] - s_[i0]) / (s_[n1] - s_[n0]))
                trials.append([(c, xx) if j != k_dmg else (new, np.array([l_new]))
                               for j, (c, xx) in enumerate(fit.active)])
            fits = fit_all(fitter, trials, max_nfev=6, with_sd=False)
            for (gain, name, n0, n1), trial, fr in zip(moves[:2], trials, fits):
                new = trial[k_dmg][0]
                tried[(k, n0, n1)] = (fr.chi2, float(fr.x[k_dmg][0]), fr.r)
                if log:
                    log(f"  damage {name}: {cand.label} -> {new.label}: chi2 {fit.chi2:.1f} -> "
                        f"{fr.chi2:.1f}")
                if best is None or fr.chi2 < best.chi2:
                    best = fr
            # keep a move only when chi2 falls by more than a model-form error of EPS_MODEL
            # of the prediction could change the difference (see damage_spread)
            margin = 0.0
            if best is not None and best.r is not None and fit.r is not None:
                y_w = np.concatenate([np.where(prob.valid(r), (r.Y[r.fit0:] - r.zero[None, :])
                                               * prob.w[None, :], 0.0).ravel() for r in self.runs])
                margin = 2.0 * abs(float((EPS_MODEL * (y_w - fit.r)) @ (best.r - fit.r)))
            if best is None or fit.chi2 - best.chi2 <= margin:
                if log and best is not None:
                    log(f"  damage: kept {cand.label} (the move gains {fit.chi2 - best.chi2:.1f}, "
                        f"model-form margin {margin:.1f})")
                fit.apply(self.runs)
                break
            fit = best
        self.damage_tried = tried
        return fit

    def damage_spread(self, red_chi2=1.0):
        """Weighted mean and spread of start, end and loss over the segments tried by
        :meth:`refine_damage`. Weights ``exp(-max(0, dchi2 - m) / 2)``: ``dchi2`` from the best
        segment, ``m`` what a model-form error of EPS_MODEL of the prediction could change that
        difference by, ``2 |e . (r_seg - r_best)|`` with ``e = EPS_MODEL x prediction``; a
        segment the model cannot tell from the best within its own accuracy counts fully."""
        tried = getattr(self, "damage_tried", None)
        if not tried:
            return None
        prob = self.prob
        s = self.prob.ctx.bridge.x_nodes_m
        keys = list(tried)
        c2 = np.array([tried[k][0] for k in keys])
        best = keys[int(np.argmin(c2))]
        r_best = tried[best][2]
        y_w = np.concatenate([np.where(prob.valid(r), (r.Y[r.fit0:] - r.zero[None, :])
                                       * prob.w[None, :], 0.0).ravel() for r in self.runs])
        e = EPS_MODEL * (y_w - r_best)
        d = []
        for k in keys:
            rk = tried[k][2]
            m = 2.0 * abs(float(e @ (rk - r_best))) if rk is not None and r_best is not None else 0.0
            d.append(max(0.0, (tried[k][0] - c2.min()) / red_chi2 - m))
        w = np.exp(-np.array(d) / 2.0)
        w /= w.sum()

        def ms(v):
            v = np.asarray(v, float)
            m_ = float(np.sum(w * v))
            return m_, float(math.sqrt(max(np.sum(w * (v - m_) ** 2), 0.0)))
        return {"x0": ms([s[k[1]] for k in keys]), "x1": ms([s[k[2]] for k in keys]),
                "loss": ms([tried[k][1] for k in keys]), "n": len(keys),
                "weights": {k: float(wi) for k, wi in zip(keys, w)}}


# ====================================================================== consistency
def consistency(prob: Problem, runs, preds, alpha=ALPHA_FAMILY, eps=EPS_MODEL, extra_var=None):
    """F-tests of residual variance against the pre-arrival noise, per sensor and per
    sensor x run x window; returns (ok, worst list). ``extra_var`` (run id -> (n, ns) SI^2):
    model-form variance allowed on top of the model floor (a prior-based mechanism's)."""
    ns = len(prob.ctx.sensors)
    sig = prob.noise.sigma
    tau = prob.noise.tau
    npre = np.zeros(ns)
    for r in runs:
        npre += np.isfinite(r.Y[:r.pre_n]).sum(axis=0)
    d2 = np.maximum(npre / tau, 5.0)
    num = np.zeros(ns)
    cnt = np.zeros(ns)
    cells = []
    for r in runs:
        P = preds[r.id]
        R = r.Y[r.fit0:] - r.zero[None, :] - P[r.fit0:]
        var = sig[None, :] ** 2 + (eps * P[r.fit0:]) ** 2
        if extra_var is not None and r.id in extra_var:
            var = var + extra_var[r.id][r.fit0:]
        E = np.where(np.isfinite(R), R ** 2 / var, 0.0)
        ok = np.isfinite(R)
        num += E.sum(axis=0)
        cnt += ok.sum(axis=0)
        t = r.t[r.fit0:]
        tend = r.arrival + r.t_cross
        for wname, wm in (("on_span", (t >= r.arrival) & (t <= tend)), ("free_vibration", t > tend)):
            for j in range(ns):
                m = wm & ok[:, j]
                n = int(m.sum())
                if n >= 10:
                    cells.append((float(E[m, j].mean()), n / tau[j], d2[j], j, r.id, wname))
    worst = []
    ok_all = True
    crit_s = stats.f.isf(alpha / ns, np.maximum(cnt / tau, 1.0), d2)
    F_s = num / np.maximum(cnt, 1)
    for j in range(ns):
        if cnt[j] > 0 and F_s[j] > crit_s[j]:
            ok_all = False
            worst.append({"sensor": prob.ctx.sensors[j].id, "run": "all", "F": float(F_s[j]),
                          "critical": float(crit_s[j])})
    nc = max(len(cells), 1)
    for F, d1, dd2, j, rid, wname in cells:
        crit = stats.f.isf(alpha / nc, max(d1, 1.0), dd2)
        if F > crit:
            ok_all = False
            worst.append({"sensor": prob.ctx.sensors[j].id, "run": rid, "window": wname,
                          "F": float(F), "critical": float(crit)})
    worst.sort(key=lambda w: -w["F"] / w["critical"])
    return ok_all, worst
