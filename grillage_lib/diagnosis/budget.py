"""The model-form budget: how far the engineer's grillage may sit from a real bridge's records
before the difference means missing physics.

The residual of a record against the model is the noise plus a model-form discrepancy
(Kennedy and O'Hagan, "Bayesian calibration of computer models", J. R. Statist. Soc. B 63
(2001) 425-464: calibration with a discrepancy term; Brynjarsdottir and O'Hagan, "Learning
about physical parameters: the importance of model discrepancy", Inverse Problems 30 (2014)
114007: without one the parameters come out biased and over-confident). One error model serves
both the budget test (:func:`judge`) and a mechanism's evidence (:func:`evidence_beyond_budget`).
It reads each record in two parts, split at the quasi-static corner ``f_qs = f1 / 2``:

* **the quasi-static waveform** (strains, deflections, tilts: record and model low-passed at
  ``f_qs``, zero phase), with the covariance per sensor ``j``

      C_j = sigma_j^2 R_tau  +  b_j^2 diag(S_r) K_l diag(S_r)  (each run r)
                             +  b_j^2 P P^T                     (all runs together),

  ``sigma_j`` the pre-arrival noise SD (``R_tau`` its autocorrelation, integrated time ``tau``
  samples), ``b_j`` the sensor's relative budget, ``K_l(t, t') = exp(-|t - t'| / l)`` with
  ``l = t_cross / 2`` (an idealisation moves a whole influence line together). The budget
  applies twice: once as a scale of the sensor's own response common to every run (a girder's
  section and share idealised once for the whole test), once per crossing, scaled by ``S_r(t)``,
  the largest quasi-static response of the sensor's cross-section (:func:`sections`: a
  grillage's load distribution is idealised for the section as a whole, so a fascia girder
  under a far lane, whose own share is small, errs by a fraction of the largest share);
* **the dynamic band** (every sensor between ``f_qs`` and ``BAND_TOP`` times the model's third
  frequency: the modes a grillage is trusted for; above them the records hold local deck and
  higher-mode response no grillage idealises): not its waveform, whose phase drifts by a cycle
  over a crossing for a frequency a few per cent off, but its mean energy on the span in each
  run, a datum with the noise's variance and an amplitude budget (:attr:`Budget.dynamic`, the
  accelerations' allowance). Four nuisances are shared by these data: each sensor's amplitude
  (one per sensor, common to its runs, SD the same budget), the frequency (one for the whole
  test, SD the frequency budget ``b_f``; it moves every energy by its secant,
  :func:`energy_frequency_secant`, and the model's first frequency by ``b_f``) and the
  transverse stiffness and the girder lines' torsional stiffness (each one for the whole
  test, SD the log factor that moves the most sensitive of the first three modes by ``b_f``:
  :func:`transverse_nuisance`, :func:`torsion_nuisance`; a grillage idealises the spacing of
  its torsional modes from its bending ones as well as their level). The torsion is profiled
  on its models rather than linearised (:class:`EnergyProfile`): near a crossing of the
  first bending and torsional modes a sensor's energy is far from linear in it;
* **the first frequency** identified from the free vibration (:mod:`.modal_id`), a datum with
  its identification SD, sharing those nuisances (:func:`frequency_datum`);
* **an accelerometer's trend**: its residual low-passed at ``f_qs`` and projected on the
  centred time of the fit window, one datum per run (a bridge at rest before and after has
  no acceleration trend: a trend is the gauge's zero drifting; :func:`_split`).

Sensors that a symmetry of the engineer's bridge maps onto each other (:func:`mirror_groups`)
share their scale common to every run but for ``MIRROR_ASYMMETRY`` (a grillage idealises
mirrored girders alike), and each such group has a contrast test of its own in the budget
test (:func:`mirror_contrasts`).

The frequency nuisance is **profiled** where the record's first frequency is identified
(:func:`profiled_frequency`): each model is judged, and a mechanism's evidence measured, with
its masses scaled so that its first frequency is the record's, at the nuisance's prior cost
``(d / b_f)^2``; the secants then carry only what the identification leaves. A frequency
misfit is thus handled exactly, on every sensor, with one value for all runs, as an
idealisation is; damping is left to the modal data (the decay).

**The budget** ``b_j`` is the sum of two parts (each a relative SD of the signal):

* *discretisation*, measured by the tool on the engineer's bridge at diagnosis time: the
  model against itself at twice the mesh along the span and with the other mass form
  (consistent <-> lumped, book eqs. 3.9-3.10, Part I chapter 3), as the RMS of the
  difference over the RMS of the signal on the calibration runs (and the relative change of
  the first frequency);
* *idealisation*, a frozen allowance for idealising a slab-on-girder bridge as a grillage
  (effective widths, transformed sections, tributary masses, the deck as transverse beams):
  ``IDEALISATION`` below. Published comparisons of grillages with shell/solid finite element
  models and with load tests put girder moments and strains within about 5-10 % and first
  bending frequencies within a few % (E. C. Hambly, *Bridge Deck Behaviour*, 2nd ed., E & FN
  Spon 1991, ch. 5 and 12; T. Zokaie, T. Osterkamp and R. Imbsen, *Distribution of wheel
  loads on highway bridges*, NCHRP 12-26 final report 1991; P. J. Barr, M. O. Eberhard and
  J. F. Stanton, J. Bridge Eng. 6 (2001) 298-306; W. Chung and E. D. Sotelino, Engineering
  Structures 28 (2006) 63-71). The constants are the low end of those ranges (the allowance
  is a standard deviation, not a bound), fixed before any independent case was scored and
  never tuned on a case's score. ``diagnose(..., idealisation_scale=s)`` multiplies them (0:
  records of the same idealisation, where only the discretisation part is left). A strain
  gauge on the web has the flange's allowance in the flange's terms
  (:func:`neutral_axis_factor`: an error of the neutral axis's height moves every strain of
  the section by the same amount, so a gauge near the axis errs by more in its own terms).

**The records' own scale** (:func:`data_scale`): a bridge whose records the engineer's model
fits more closely than the allowance says so on most of its sensors. The factor at which the
model's median strain, deflection or tilt sensor sits at the budget test's median is the
scale of the quasi-static allowance a mechanism's evidence is weighed under
(:func:`evidence_beyond_budget`'s ``form_budget``; at most 1, at least ``DATA_SCALE_FLOOR``);
each sensor is still judged against the allowance itself (the allowance bounds what an
idealisation may do to any one sensor; the scale is what it does to the typical one).

**The test** (error-domain falsification with thresholds from model and measurement
uncertainty together: J.-A. Goulet and I. F. C. Smith, "Structural identification with
systematic errors and unknown uncertainty dependencies", Computers and Structures 128 (2013)
251-258): per sensor the quasi-static residual's noise-normalised sum of squares plus the
dynamic data's quadratic form (chi-square with one degree per run) is compared with its
distribution under the covariance above by its first two moments, matched to a scaled
chi-square (Satterthwaite), at a family error rate ``ALPHA_FAMILY`` Bonferroni-split over the
sensors. A sensor is *outside the budget* when its ``Q`` is significant there.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy import stats

from .locate import lowpass

#: relative idealisation allowance per sensor kind (SD of the discrepancy / signal) and on the
#: first frequency (see the module docstring for the sources)
IDEALISATION = {"strain": 0.05, "disp": 0.05, "tilt": 0.05, "accel": 0.10}
IDEALISATION_FREQUENCY = 0.03
ALPHA_FAMILY = 1e-3          # family error rate of the budget test (as the noise F-tests)
BAND_TOP = 1.25              # the dynamic band ends 25 % above the model's third frequency
SECTION_DX = 0.10            # sensors within a tenth of the span along it share a section
TORSION_SD_MAX = math.log(2.0)   # the girders' torsion nuisance: at most a factor 2 per SD
PROFILE_Z = (-2.0, -1.0, 0.0, 1.0, 2.0)   # a profiled nuisance's models, in its prior SDs
PROFILE_DENSE = np.linspace(-2.0, 2.0, 81)  # where the profile is minimised (interpolated)
#: SD of the part of a sensor's scale its mirror does not share (as-built differences of
#: mirrored girders and gauges, root sum of squares: ASTM A6/A6M lets a rolled shape's weight,
#: so its area, differ by 2.5 % from nominal, taken as two SDs; a gauge factor's tolerance,
#: about 1 %; the gauge's placement and bonding, about 1 %)
MIRROR_ASYMMETRY = 0.02
#: the least factor the records may put on the quasi-static idealisation allowance
#: (:func:`data_scale`): 0.2 of 5 % is 1 %, a strain gauge's gauge-factor tolerance and a
#: displacement transducer's calibration (MIRROR_ASYMMETRY's sources), below which no load
#: test's records can say a model fits them better
DATA_SCALE_FLOOR = 0.2
#: the largest factor a strain gauge's height puts on its allowance (neutral_axis_factor): a
#: gauge within a tenth of the bottom fibre's distance from the neutral axis reads little of
#: the girder's bending and is allowed ten times the flange's relative discrepancy
NEUTRAL_AXIS_FACTOR_MAX = 10.0

SOURCES = {
    "idealisation": "grillage idealisation of a slab-on-girder bridge: strains and deflections "
                    "5 %, accelerations 10 %, first frequency 3 % (Hambly 1991; NCHRP 12-26, "
                    "Zokaie et al. 1991; Barr et al. 2001; Chung and Sotelino 2006)",
    "discretisation": "measured: the engineer's model at twice the mesh along the span and with "
                      "the other mass form, RMS difference / RMS signal on the calibration runs",
    "data_scale": "the records' own: the factor on the quasi-static allowance at which the "
                  "engineer's model's median strain, deflection or tilt sensor sits at the "
                  "median of the budget test's distribution (at most 1, at least the floor); "
                  "a mechanism's evidence is weighed under it, the sensor judged against the "
                  "allowance itself",
}


@dataclasses.dataclass
class Budget:
    """Per sensor: relative discretisation and idealisation parts; the frequency budget."""
    sensors: list
    discretisation: np.ndarray
    idealisation: np.ndarray
    f_discretisation: float
    f_idealisation: float = IDEALISATION_FREQUENCY
    wall_s: float = 0.0
    dynamic_idealisation: float = IDEALISATION["accel"]
    band_hz: tuple = (float("nan"), float("nan"))   # the quasi-static corner; the dynamic
                                                    # band's top (module docstring)
    band_noise: np.ndarray = None   # per sensor: the noise variance's share in the band
    section: list = None            # per sensor: the sensors of its cross-section (sections)
    mirror: list = None             # groups of sensors the bridge's symmetry maps onto each
                                    # other (mirror_groups); their scales share all but
                                    # MIRROR_ASYMMETRY
    idealisation_scale: float = 1.0   # the factor on every idealisation allowance (measure)
    data_scale: float = 1.0           # the records' own factor on the quasi-static allowance
                                      # (data_scale: at most 1, at least DATA_SCALE_FLOOR)
    neutral_axis: np.ndarray = None   # per sensor: the factor its height puts on its
                                      # allowance (neutral_axis_factor; in idealisation)
    evidence_scale: float = 1.0       # the scale a mechanism's evidence is weighed at (the
                                      # report's; the budget test keeps the allowance)

    def mirror_rho(self) -> np.ndarray:
        """Per sensor, the share of its scale's variance common to its mirror group (0 for a
        sensor with no mirror): ``1 - (MIRROR_ASYMMETRY / b_j)^2`` (the asymmetry an
        idealisation allowance too, scaled with the others)."""
        rho = np.zeros(len(self.sensors))
        asym = MIRROR_ASYMMETRY * self.idealisation_scale * self.data_scale
        for g in self.mirror or []:
            if len(g) > 1:
                b = self.relative[g]
                rho[g] = np.clip(1.0 - (asym / np.maximum(b, 1e-12)) ** 2, 0.0, 1.0)
        return rho

    @property
    def dynamic(self) -> np.ndarray:
        """Per sensor: the relative budget of the dynamic part's amplitude (every sensor's
        response above the quasi-static corner is modal, idealised as an accelerometer's)."""
        return self.discretisation + self.dynamic_idealisation

    @property
    def relative(self) -> np.ndarray:
        return self.discretisation + self.idealisation

    @property
    def frequency(self) -> float:
        return self.f_discretisation + self.f_idealisation

    def report(self) -> dict:
        out = {}
        for j, s in enumerate(self.sensors):
            out[s.id] = {"relative": float(self.relative[j]),
                         "sources": {"discretisation": float(self.discretisation[j]),
                                     "idealisation": float(self.idealisation[j]),
                                     "discretisation_from": SOURCES["discretisation"],
                                     "idealisation_from": SOURCES["idealisation"],
                                     "neutral_axis_factor": (
                                         1.0 if self.neutral_axis is None
                                         else float(self.neutral_axis[j])),
                                     "data_scale": (float(self.evidence_scale)
                                                    if s.kind != "accel" else 1.0),
                                     "data_scale_from": SOURCES["data_scale"]}}
        out["first_frequency"] = {"relative": self.frequency,
                                  "sources": {"discretisation": self.f_discretisation,
                                              "idealisation": self.f_idealisation}}
        return out


def refined_bridge(bridge):
    """The bridge at twice the mesh along the span (a node midway in every element)."""
    x = np.asarray(bridge.x_nodes_m, float)
    return bridge.replace(x_nodes_m=np.sort(np.concatenate([x, 0.5 * (x[1:] + x[:-1])])))


def other_mass_form(bridge):
    """The bridge with the other mass form (consistent <-> lumped)."""
    return bridge.replace(mass_model="lumped" if bridge.mass_model != "lumped" else "consistent")


def measure(prob, base, runs, fw, scale=1.0):
    """The budget on the engineer's bridge: the discretisation part from ``runs`` (the model at
    twice the mesh and with the other mass form, the larger of the two per sensor), plus the
    idealisation allowance times ``scale`` (1 in a diagnosis; the book's table varies it)."""
    import time
    t0 = time.perf_counter()
    sensors = prob.ctx.sensors
    ns = len(sensors)
    b = base.bridge
    disc = np.zeros(ns)
    f0 = fw.first_frequency(b, base.bkey)
    df = 0.0
    for tag, bb in (("mesh2x", refined_bridge(b)), ("massform", other_mass_form(b))):
        st = dataclasses.replace(base, bridge=bb, bkey=tuple(base.bkey) + (("budget", tag),))
        num = np.zeros(ns)
        den = np.zeros(ns)
        for r in runs:
            P0 = prob.predict(base, r)[0][r.fit0:]
            P1 = prob.predict(st, r)[0][r.fit0:]
            num += np.sum((P1 - P0) ** 2, axis=0)
            den += np.sum(P0 ** 2, axis=0)
        disc = np.maximum(disc, np.sqrt(num / np.maximum(den, 1e-300)))
        df = max(df, abs(fw.first_frequency(bb, st.bkey) / f0 - 1.0))
    na = neutral_axis_factor(b, sensors)
    ideal = np.array([IDEALISATION.get(s.kind, IDEALISATION["strain"]) for s in sensors]) * na * scale
    band = dynamic_band(fw, b, base.bkey)
    return Budget(sensors, disc, ideal, df, IDEALISATION_FREQUENCY * scale,
                  wall_s=time.perf_counter() - t0,
                  dynamic_idealisation=IDEALISATION["accel"] * scale, band_hz=band,
                  band_noise=band_noise_fraction(runs, band),
                  section=sections(sensors, b.span_m), mirror=mirror_groups(b, sensors),
                  idealisation_scale=float(scale), neutral_axis=na)


def neutral_axis_factor(bridge, sensors, cap=NEUTRAL_AXIS_FACTOR_MAX) -> np.ndarray:
    """Per sensor, the factor on a strain gauge's relative allowance for its height: the
    bottom fibre's distance from the girder's neutral axis over the gauge's,
    ``z_na / |z_na - z|`` (at least 1, at most ``cap``; 1 for every other kind).

    A grillage idealises a girder's neutral-axis height (effective width, composite action,
    the concrete's modulus) as much as its stiffness: an error ``d`` of ``z_na`` moves the
    strain ``(z_na - z) kappa`` at any height by ``kappa d``, the same absolute amount, so a
    web gauge near the axis, which reads a fraction of the flange's strain, errs by that
    fraction's inverse in its own terms. The allowance (IDEALISATION) is the bottom
    flange's, where the sources compare strains."""
    out = np.ones(len(sensors))
    for j, s in enumerate(sensors):
        if s.kind != "strain":
            continue
        z_na = float(getattr(bridge.girders[s.girder], "z_na_m", float("nan")))
        if not (np.isfinite(z_na) and z_na > 0):
            continue
        lever = abs(z_na - float(s.z_m))
        out[j] = float(np.clip(z_na / max(lever, 1e-9), 1.0, cap))
    return out


def dynamic_band(fw, bridge, bkey):
    """The band the error model compares the dynamic response in: from the quasi-static
    corner ``f1 / 2`` to ``BAND_TOP x f3`` of the engineer's model (the modes a grillage is
    trusted for; the idealisation allowance's sources compare the first few modes), at most
    the forward model's top frequency."""
    from ..modal import solve_modes
    e = fw.entry(bridge, bkey)
    f = np.asarray(solve_modes(e.model, 3).frequencies_hz, float)
    return 0.5 * float(f[0]), float(min(BAND_TOP * f[-1], fw.f_hi))


def band_noise_fraction(runs, band) -> np.ndarray:
    """Per sensor, the share of the noise variance in the dynamic band (the zero-phase
    low-passes at its ends subtracted): Welch spectrum of the pre-arrival records weighted
    by the band's squared gain."""
    import scipy.signal as ss
    ns = runs[0].Y.shape[1]
    out = np.zeros(ns)
    for j in range(ns):
        num = den = 0.0
        for r in runs:
            x = r.Y[:r.pre_n, j] - r.zero[j]
            x = x[np.isfinite(x)]
            if len(x) < 32:
                continue
            f, p = ss.welch(x, fs=r.fs, nperseg=min(len(x), 256), detrend=False)
            g = []
            for fc in band:
                if fc >= 0.5 * r.fs:
                    g.append(np.ones_like(f))
                    continue
                sos = ss.butter(4, fc, fs=r.fs, output="sos")
                g.append(np.abs(ss.sosfreqz(sos, worN=f, fs=r.fs)[1]) ** 2)
            num += float(np.sum(p * (g[1] - g[0]) ** 2)) * len(x)
            den += float(np.sum(p)) * len(x)
        out[j] = num / den if den > 0 else 2 * (band[1] - band[0]) / runs[0].fs
    return np.clip(out, 1e-4, 1.0)


def _kernel_sum(a, dt, ell):
    """sum_{t,t'} a_t a_t' exp(-2 |t - t'| / ell) for a sampled series (exponential kernel
    squared), by a truncated convolution (lags beyond 6 ell / 2 carry < 1e-5)."""
    n = len(a)
    m = int(min(n - 1, math.ceil(3.0 * ell / dt)))
    k = np.exp(-2.0 * np.abs(np.arange(-m, m + 1)) * dt / ell)
    return float(a @ np.convolve(a, k, mode="full")[m:m + n])


def _split(prob, r, P, R, j, kind, band):
    """One sensor in one run, as the error model reads it (module docstring): the
    quasi-static waveform (``P`` and the residual ``R`` low-passed at ``band[0]``, on the fit
    window; for an accelerometer its linear trend there, the projection of each on the
    centred time) and the dynamic band's mean energy on the span (the
    part between ``band[0]`` and ``band[1]``) of the record, of the model whose residual
    ``R`` is (the record less ``R``) and of ``P`` (around which the covariance is built)."""
    f_qs, f_hi = band
    t = r.t[r.fit0:]
    m = np.isfinite(R)
    on_span = m & (t <= r.arrival + r.t_cross)
    Y = np.where(m, r.Y[r.fit0:, j] - r.zero[j], 0.0)
    if kind == "accel":
        # an accelerometer's slow datum is its linear trend on the fit window (the centred
        # time, orthogonal to a constant, so an error of the zero does not enter): a bridge at
        # rest before and after has no acceleration trend (the integral of a is the change of
        # velocity), so a trend is its zero drifting; above it, the crossing's slow
        # acceleration and a vehicle's body bounce near f_qs are left to the dynamic band
        # (of the record and model low-passed at f_qs: the free vibration a short record ends
        # in projects on a ramp by its phase, and a phase is the dynamic band's to judge)
        tt = np.where(m, t - (float(t[m].mean()) if m.any() else 0.0), 0.0)
        nrm = math.sqrt(float(tt @ tt))
        phi = tt / nrm if nrm > 0 else tt
        Pl = phi * float(phi @ np.where(m, lowpass(P, f_qs, r.fs), 0.0))
        Rl = phi * float(phi @ np.where(m, lowpass(np.where(m, R, 0.0), f_qs, r.fs), 0.0))
    else:
        Pl = lowpass(P, f_qs, r.fs)
        Rl = np.where(m, lowpass(np.where(m, R, 0.0), f_qs, r.fs), 0.0)
    n = int(on_span.sum())
    if not n:
        return m, Pl, Rl, 0, float("nan"), float("nan"), float("nan")
    return (m, Pl, Rl, n, _band_energy(r, Y, on_span, band),
            _band_energy(r, Y - np.where(m, R, 0.0), on_span, band),
            _band_energy(r, P, on_span, band))


def _band_energy(r, x, on_span, band):
    """The dynamic band's mean energy of ``x`` on the span (the samples ``on_span``): the
    part between the zero-phase low-passes at ``band[0]`` and ``band[1]``."""
    f_qs, f_hi = band
    return float(np.mean((lowpass(x, f_hi, r.fs) - lowpass(x, f_qs, r.fs))[on_span] ** 2))


def model_energy(r, P, R, band):
    """The dynamic band's mean energy on the span of a prediction ``P`` (sensor units on the
    fit window), the span's samples those where the residual ``R`` is recorded: the model's
    energy of :func:`_split` alone (NaN without a sample), without the record's and the
    waveforms it does not need."""
    m = np.isfinite(R)
    on_span = m & (r.t[r.fit0:] <= r.arrival + r.t_cross)
    return _band_energy(r, P, on_span, band) if on_span.any() else float("nan")


def sections(sensors, span_m, dx=None):
    """Per sensor, the sensors of its cross-section: the same kind (not an accelerometer),
    within ``SECTION_DX`` of the span along it and 5 cm in height. A grillage's load
    distribution is idealised for the section as a whole: a girder's share of the section's
    load effect errs by a fraction of the largest share, not of its own (a fascia girder
    under a far lane carries a small share whose error is not small beside it)."""
    dx = SECTION_DX * span_m if dx is None else dx
    out = []
    for s in sensors:
        if s.kind == "accel":
            out.append(np.array([], int))
            continue
        out.append(np.array([k for k, t in enumerate(sensors) if t.kind == s.kind
                             and abs(t.x_m - s.x_m) <= dx and abs(t.z_m - s.z_m) <= 0.05], int))
    return out


def section_scale(P, budget, fs):
    """Per sample and sensor, the scale of the per-crossing discrepancy: the largest
    quasi-static response of the sensor's cross-section (:func:`sections`)."""
    Pf = np.where(np.isfinite(P), P, 0.0)
    A = np.abs(lowpass(Pf, budget.band_hz[0], fs))
    out = A.copy()
    for j, sec in enumerate(budget.section or []):
        if len(sec):
            out[:, j] = A[:, sec].max(axis=1)
    return out


def bridge_symmetries(bridge, tol_m=0.05):
    """The maps of the span plane ``(x along the span, y)`` onto itself that the engineer's
    bridge is symmetric under: the reflection across its middle girder line ``y -> 2 y_c - y``
    (girder lines mirrored in position and section, the deck's edges too), the reflection
    ``x -> L - x`` (diaphragms and stiffness changes mirrored along the span) and their
    product, the half-turn about the deck's centre; on a skewed deck only the half-turn (a
    parallelogram's one symmetry). Each map is ``(flip_x, flip_y)``; ``y_c`` the middle."""
    g = bridge.girders
    n = len(g)
    y = np.array([gi.y_m for gi in g])
    yc = 0.5 * (y[0] + y[-1])
    across = all(abs((y[i] - yc) + (y[n - 1 - i] - yc)) <= tol_m
                 and all(math.isclose(getattr(g[i], f), getattr(g[n - 1 - i], f), rel_tol=1e-3)
                         for f in ("E_pa", "I_m4", "G_pa", "J_m4", "mass_kg_m")) for i in range(n))
    if bridge.deck_left_y_m is not None and bridge.deck_right_y_m is not None:
        across = across and abs((bridge.deck_left_y_m - yc) + (bridge.deck_right_y_m - yc)) <= tol_m
    L = bridge.span_m

    def along_ok(flip_y):
        ds = [(d.x_m, d.EI_nm2, d.GJ_nm2) for d in bridge.diaphragms]
        for x, ei, gj in ds:
            if not any(abs(L - x - x2) <= tol_m and math.isclose(ei, e2, rel_tol=1e-3)
                   and math.isclose(gj, g2, rel_tol=1e-3)
                       for x2, e2, g2 in ds):
                return False
        for m in bridge.modifiers:
            k2 = n - 1 - m.girder if flip_y else m.girder
            if not any(m2.girder == k2 and abs(L - m.x_end_m - m2.x_start_m) <= tol_m
                       and abs(L - m.x_start_m - m2.x_end_m) <= tol_m
                       and math.isclose(m.factor, m2.factor, rel_tol=1e-3)
                       for m2 in bridge.modifiers):
                return False
        return True

    out = []
    if abs(bridge.skew_rad) < 1e-9:
        if across and not bridge.modifiers:
            out.append((False, True))
        if along_ok(False):
            out.append((True, False))
    if across and along_ok(True):
        out.append((True, True))
    return out, yc


def mirror_groups(bridge, sensors, tol_m=0.15):
    """Groups of sensors (index arrays; every sensor in one, most alone) that a symmetry of
    the bridge (:func:`bridge_symmetries`) maps onto each other: the same kind, not an
    accelerometer, at the mirrored position within ``tol_m`` (and ``tol_m / 3`` in height).
    A grillage idealises mirrored girders alike, so their sensors' scale errors are shared;
    a gauge's gain, or a girder's loss, shows as a difference between them."""
    maps, yc = bridge_symmetries(bridge)
    L = bridge.span_m
    parent = list(range(len(sensors)))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for fx, fy in maps:
        for i, s in enumerate(sensors):
            if s.kind == "accel":
                continue
            xm = L - s.x_m if fx else s.x_m
            ym = 2 * yc - s.y_m if fy else s.y_m
            for k, t in enumerate(sensors):
                if (k != i and t.kind == s.kind and abs(t.x_m - xm) <= tol_m
                        and abs(t.y_m - ym) <= tol_m and abs(t.z_m - s.z_m) <= tol_m / 3):
                    parent[root(i)] = root(k)
    groups = {}
    for i in range(len(sensors)):
        groups.setdefault(root(i), []).append(i)
    return [np.array(v, int) for v in groups.values()]


def _mirror_correction(pr, pp, b, rho):
    """``u^T (I + U^T A^-1 U)^-1 u`` for the scales of one mirror group: each sensor's
    prediction ``p_j`` scaled by an SD ``b_j sqrt(1 - rho_j)`` of its own and ``b_j
    sqrt(rho_j)`` shared by the group (``pr_j = p_j^T A^-1 r``, ``pp_j = p_j^T A^-1 p_j``
    over all runs, ``A`` the rest of the covariance, block-diagonal per sensor). For one
    sensor it is ``pr^2 / (1 / b^2 + pp)``."""
    pr, pp, b, rho = (np.asarray(v, float) for v in (pr, pp, b, rho))
    k = len(pr)
    a_i = b * np.sqrt(1.0 - rho)
    a_s = b * np.sqrt(rho)
    M = np.eye(k + 1)
    M[:k, :k] += np.diag(a_i * a_i * pp)
    M[k, k] += float(np.sum(a_s * a_s * pp))
    M[:k, k] = M[k, :k] = a_i * a_s * pp
    u = np.concatenate([a_i * pr, [float(np.sum(a_s * pr))]])
    return float(u @ np.linalg.solve(M, u))


def mirror_contrasts(budget, num, den, pc):
    """Per mirror group (:func:`mirror_groups`), the chi-square of its sensors' scales
    differing from each other: each sensor's quasi-static residual as a scale of its
    prediction common to every run, ``s_j = sum P w R / sum P w P``, of covariance ``V = diag(1
    / den_j + pc_j / den_j^2) + B`` (the noise's and each crossing's discrepancy's share, the
    latter ``pc_j = b_j^2 sum_r (w P S)^T K_l (w P S)``; ``B_jk = b_j b_k`` times 1 or
    ``sqrt(rho_j rho_k)``, the scales the budget allows), less its common part: ``s^T V^-1 s -
    (1^T V^-1 s)^2 / 1^T V^-1 1``, chi-square with ``len(g) - 1`` degrees under the budget.
    A grillage idealises mirrored girders alike, so a gauge's gain or a girder's loss shows
    here where each sensor alone is inside. Returns [(indices, q)]."""
    rho = budget.mirror_rho()
    b = budget.relative
    out = []
    for g in budget.mirror or []:
        g = np.array([int(j) for j in g if den[int(j)] > 0], int)
        if len(g) < 2:
            continue
        sj = num[g] / den[g]
        C = np.sqrt(np.outer(rho[g], rho[g]))
        np.fill_diagonal(C, 1.0)
        Vm = np.diag(1.0 / den[g] + pc[g] / den[g] ** 2) + np.outer(b[g], b[g]) * C
        Vi_s = np.linalg.solve(Vm, sj)
        Vi_1 = np.linalg.solve(Vm, np.ones(len(g)))
        q = float(sj @ Vi_s - (Vi_1 @ sj) ** 2 / float(Vi_1.sum()))
        out.append((g, max(q, 0.0)))
    return out


def _energy_term(prob, j, n, e_rec, e_mod, b_dyn, s2, e_cov=None):
    """The dynamic band's mean energy on the span as a datum: its residual ``E_rec - sigma_d^2
    - E_model`` (the noise's share ``s2 = sigma_d^2`` in the band removed from the record's)
    and its variance (around the model ``e_cov``, ``e_mod`` by default): the noise's, ``4 E
    sigma_d^2 tau / n + 2 sigma_d^4 tau / n``, plus the budget's (an amplitude error ``b_dyn``
    is an energy error ``2 b_dyn E``). The frequency budget's share is a nuisance common to
    every datum (:func:`_shared`). Returns None without enough samples."""
    tau = max(float(prob.noise.tau[j]), 1.0)
    if n < 5 or not np.isfinite(e_rec):
        return None
    ec = e_mod if e_cov is None else e_cov
    var = (4 * ec * s2 * tau + 2 * s2 ** 2 * tau) / n + (2 * b_dyn * ec) ** 2
    return e_rec - s2 - e_mod, max(var, 1e-300)


@dataclasses.dataclass
class EnergyProfile:
    """A shared nuisance of the dynamic data evaluated rather than linearised: per run, the
    change of every sensor's dynamic band energy on the span, ``(len(PROFILE_Z), n_sensors)``,
    with the nuisance at ``PROFILE_Z`` of its prior SDs (the models themselves, not a secant:
    near a crossing of two modes a sensor's energy is far from linear in the stiffness that
    spaces them); ``f1_load`` how far one SD moves the first frequency (relative; linear)."""
    delta: dict
    f1_load: float


def energy_profile(prob, runs, preds_z, budget, f1_load):
    """The :class:`EnergyProfile` of a nuisance from the predictions ``preds_z`` of its models
    at ``PROFILE_Z`` (the middle one the model itself)."""
    i0 = PROFILE_Z.index(0.0)
    e = {}
    for r in runs:
        E = np.zeros((len(PROFILE_Z), len(prob.ctx.sensors)))
        for k, pp in enumerate(preds_z):
            for j, s in enumerate(prob.ctx.sensors):
                P = np.where(np.isfinite(pp[r.id][r.fit0:, j]), pp[r.id][r.fit0:, j], 0.0)
                E[k, j] = model_energy(r, P, r.Y[r.fit0:, j] - r.zero[j] - P, budget.band_hz)
        e[r.id] = np.where(np.isfinite(E), E - E[i0], 0.0)
    return EnergyProfile(e, float(f1_load))


def reweighted_scale(form, lo=0.0, hi=3.0, edge=0.05, max_iter=8, rtol=2e-3):
    """The scale ``a`` of an effect linear in it (the prediction ``P0 + a (P1 - P0)``, ``a = 1``
    where it was fitted) that minimises an error model's quadratic form whose covariance grows
    with the signal, by iteratively reweighted least squares: ``form(a, a_c)`` is the form of
    the residual at ``a`` with the covariance built about the model at ``a_c``. Minimised
    about ``a_c = 1``, then about each estimate, half-stepped to the fixed point (a full step
    can circle it). Minimising ``form(a, a)`` instead, the covariance moving with the trial,
    favours a larger ``a``: a larger signal carries a larger allowed discrepancy.

    Returns ``(a, curvature)``, the curvature ``d^2 form / da^2`` at the fixed point with the
    covariance held there (``2 / curvature`` is ``a``'s variance), or ``(None, None)`` where
    the minimum sits within ``edge`` of a bound (the effect not identified within
    ``lo``..``hi``)."""
    from scipy.optimize import minimize_scalar
    a = 1.0
    for it in range(max_iter):
        a_c = a
        sol = minimize_scalar(lambda v: form(v, a_c), bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-3, "maxiter": 30})
        x = float(sol.x)
        if not lo + edge < x < hi - edge:
            return None, None
        a_new = x if it == 0 else 0.5 * (a + x)
        done = abs(a_new - a) < rtol * abs(a_new)
        a = a_new
        if done:
            break
    d = 0.05 * a
    curv = (form(a + d, a) - 2.0 * form(a, a) + form(a - d, a)) / d ** 2
    return a, curv


def profile_minimum(values):
    """``min_z [v(z) + z^2]`` over ``PROFILE_DENSE`` for a quantity ``values`` given at the
    nuisance's ``PROFILE_Z`` prior SDs, interpolated by a cubic spline (not-a-knot: exact for a
    quadratic, the form a quadratic form takes in a nuisance it is linear in): a nuisance
    profiled at its prior cost."""
    from scipy.interpolate import CubicSpline
    v = CubicSpline(np.asarray(PROFILE_Z, float), np.asarray(values, float))(PROFILE_DENSE)
    return float(np.min(v + PROFILE_DENSE ** 2))


def _loadings(e_g, budget):
    """The shared dynamic nuisances as ``([(secants, first-frequency loading)], profile)``:
    ``e_g`` is None, one dict of energy secants (:func:`energy_frequency_secant`, the
    frequency nuisance, which moves the first frequency by ``budget.frequency``) or a list of
    such pairs and at most one :class:`EnergyProfile` (the frequency's and the transverse
    stiffness's secants and the girders' torsion's profile, as the diagnosis builds them)."""
    if e_g is None:
        return [], None
    if isinstance(e_g, dict):
        return [(e_g, budget.frequency)], None
    lin = [x for x in e_g if not isinstance(x, EnergyProfile)]
    prof = [x for x in e_g if isinstance(x, EnergyProfile)]
    if len(prof) > 1:
        raise ValueError("at most one profiled nuisance of the dynamic data")
    return lin, (prof[0] if prof else None)


def _profile_column(prof, rid, j):
    """A datum's energy change along the profile (None without one)."""
    return None if prof is None else prof.delta[rid][:, j]


def _shared(data, n_sensors):
    """``d^T (diag(v) + G G^T)^-1 d`` (Woodbury) for the dynamic data ``data`` = [(d, v, g,
    j, h)]: independent residuals ``d`` with variances ``v``, and nuisances of unit SD shared
    by many of them: the frequency, the transverse stiffness and the girders' torsion (each
    one for all; they move datum ``i`` by the vector ``g_i``) and each sensor's dynamic amplitude (one per sensor
    ``j``, common to its runs; ``h_i``)."""
    if not data:
        return 0.0
    prof = [x[5] if len(x) > 5 else None for x in data]
    d, v, g, j, h = zip(*(x[:5] for x in data))
    d, v, h = (np.asarray(a, float) for a in (d, v, h))
    j = np.asarray(j, int)
    g = np.array([np.atleast_1d(np.asarray(x, float)) for x in g])
    k = g.shape[1]
    G = np.zeros((len(d), k + n_sensors))
    G[:, :k] = g
    G[np.arange(len(d)), k + j] = h
    G = G[:, np.any(G != 0, axis=0)]
    M = np.eye(G.shape[1]) + G.T @ (G / v[:, None])
    if all(p is None for p in prof):
        Vd = d / v
        u = G.T @ Vd
        return float(d @ Vd - u @ np.linalg.solve(M, u))
    # a profiled nuisance (EnergyProfile): the residuals with the nuisance at z SDs (each
    # datum's change interpolated between the models at PROFILE_Z), the form minimised over
    # z with its prior cost z^2 (for a linear change this is the marginal form exactly)
    z = PROFILE_DENSE
    D = np.array([di - (np.interp(z, PROFILE_Z, p) if p is not None else 0.0)
                  for di, p in zip(d, prof)])
    VD = D / v[:, None]
    U = G.T @ VD
    q = np.sum(D * VD, axis=0) - np.sum(U * np.linalg.solve(M, U), axis=0) + z * z
    return float(q.min())


def judge(prob, runs, preds, budget, f1_hz, alpha=ALPHA_FAMILY, e_g=None, prior=None):
    """The budget test per sensor over ``runs``: ``{sensor id: {"Q", "expected", "p",
    "outside", "excess"}}``. ``Q`` is the quasi-static residual's noise-normalised sum of
    squares plus one chi-square(1) per run for the dynamic part's energy
    (:func:`_energy_term`); its first two moments under noise plus the budget's discrepancy
    (module docstring) are matched to a scaled chi-square. ``excess`` is the quasi-static
    residual's relative size beyond the noise, ``sqrt(max(Q_qs - E_noise, 0) / sum P^2 /
    sigma^2 tau)`` (to read against ``budget.relative``); for an accelerometer the RMS of the
    runs' relative energy misfits, halved (an amplitude's).

    ``prior = (preds_without, eps)`` where the model holds mechanisms resting on priors (a
    quarter-vehicle's masses and tires, a joint's shape): such a mechanism reproduces its own
    effect to a share ``eps`` only, so each dynamic-band energy datum's variance gains
    ``(eps (E_model - E_without))^2``, ``E_without`` the energy of ``preds_without`` (the model
    without those mechanisms): the allowance the noise test gives them (select.consistency),
    on the data where their effect lives."""
    sensors = prob.ctx.sensors
    ns = len(sensors)
    sig = prob.noise.sigma
    tau = np.maximum(prob.noise.tau, 1.0)
    b = budget.relative
    band = budget.band_hz
    f_qs = band[0]
    Q = np.zeros(ns)
    Qq = np.zeros(ns)
    E = np.zeros(ns)
    En = np.zeros(ns)
    V = np.zeros(ns)
    S = np.zeros(ns)
    As = np.zeros(ns)
    Nd = np.zeros(ns)    # the dynamic data per sensor (one chi-square(1) each)
    dyn = [[] for _ in range(ns)]
    dvg = [[] for _ in range(ns)]
    sc_num, sc_den, sc_pc = np.zeros(ns), np.zeros(ns), np.zeros(ns)   # mirror contrasts
    nus, prof = _loadings(e_g, budget)
    for r in runs:
        P = preds[r.id][r.fit0:]
        R = r.Y[r.fit0:] - r.zero[None, :] - P
        dt = 1.0 / r.fs
        Ssec = section_scale(P, budget, r.fs)
        for j, s in enumerate(sensors):
            Pj = np.where(np.isfinite(P[:, j]), P[:, j], 0.0)
            m, Pl, Rl, n, e_rec, e_mod, _ = _split(prob, r, Pj, R[:, j], j, s.kind, band)
            dv = _energy_term(prob, j, n, e_rec, e_mod, budget.dynamic[j],
                              sig[j] ** 2 * budget.band_noise[j])
            if dv is not None and prior is not None:
                Pw = prior[0][r.id][r.fit0:, j]
                Pw = np.where(np.isfinite(Pw), Pw, 0.0)
                e_wo = model_energy(r, Pw, R[:, j], band)
                dv = (dv[0], dv[1] + (prior[1] * (e_mod - e_wo)) ** 2)
            if dv is not None:
                dvg[j].append((dv[0], dv[1], [e[r.id][j] for e, _ in nus] or [0.0], j,
                               2 * budget.dynamic[j] * max(e_mod, 0.0),
                               _profile_column(prof, r.id, j)))
                E[j] += 1
                V[j] += 2
                Nd[j] += 1
            if dv is not None and e_mod > 0:
                dyn[j].append((e_rec - sig[j] ** 2 * budget.band_noise[j]) / e_mod - 1)
            if Pl is None or m.sum() < 5:
                continue
            w = 1.0 / (sig[j] ** 2 * tau[j])
            N = float(m.sum())
            if s.kind == "accel":
                # the trend: one noise degree of freedom per run (_split)
                c, N, k_ind, Sj = 1.0, 1.0, 1.0, np.abs(Pl)
            else:
                c = float(prob.noise.qs_fraction[j]) / tau[j]
                k_ind = max(N * 2 * f_qs * dt, 1.0)        # independent samples below f_qs
                Sj = Ssec[:, j]
            ell = max(0.5 * r.t_cross, 2 * dt)
            a = np.where(m, (b[j] * Sj) ** 2 * w, 0.0)
            A = float(a.sum())
            q_qs = float(np.sum(Rl[m] ** 2) * w)
            Q[j] += q_qs
            Qq[j] += q_qs
            En[j] += c * N
            E[j] += c * N + A
            V[j] += 2 * (c * N) ** 2 / k_ind + 4 * A * c * N / k_ind + 2 * _kernel_sum(a, dt, ell)
            As[j] += float(np.sum(np.where(m, (b[j] * Pl) ** 2 * w, 0.0)))  # the shared scale
            S[j] += float(np.sum(Pl[m] ** 2) * w)
            if s.kind != "accel":
                wp = np.where(m, Pl * w, 0.0)
                sc_num[j] += float(wp @ np.where(m, Rl, 0.0))
                sc_den[j] += float(wp @ np.where(m, Pl, 0.0))
                sc_pc[j] += b[j] ** 2 * _kernel_sum(wp * Sj, dt, 2.0 * ell)
    # each mirror group's contrast is a test of its own (the family split over the sensors
    # and the groups): a gauge's gain or a girder's loss shows there where each sensor's own
    # scale is inside its budget
    p_mirror = {}
    contrasts = mirror_contrasts(budget, sc_num, sc_den, sc_pc)
    for g, q_c in contrasts:
        p_c = float(stats.chi2.sf(q_c, len(g) - 1))
        for j in g:
            p_mirror[int(j)] = (p_c, float(q_c))
    n_tests = ns + len(contrasts)
    out = {}
    for j, s in enumerate(sensors):
        Q[j] += _shared(dvg[j], ns)
        if E[j] <= 0:
            continue
        EE = E[j] + As[j]
        VV = V[j] + 2 * As[j] ** 2 + 4 * As[j] * (En[j] / max(len(runs), 1))
        g = VV / (2 * EE)
        h = 2 * EE ** 2 / VV
        p = float(stats.chi2.sf(Q[j] / g, h))
        if s.kind == "accel":
            ex = 0.5 * math.sqrt(float(np.mean(np.square(dyn[j])))) if dyn[j] else 0.0
        else:
            ex = math.sqrt(max(Qq[j] - En[j], 0.0) / max(S[j], 1e-300))
        p_c, q_c = p_mirror.get(j, (1.0, 0.0))
        # the quasi-static part alone (its data and moments without the dynamic data's)
        Eq, Vq = EE - Nd[j], VV - 2 * Nd[j]
        p_qs = (float(stats.chi2.sf(Qq[j] / (Vq / (2 * Eq)), 2 * Eq ** 2 / Vq))
                if s.kind != "accel" and Eq > 0 and Vq > 0 else float("nan"))
        out[s.id] = {"Q": float(Q[j]), "expected": float(EE), "p": p, "p_qs": p_qs,
                     "outside": bool(min(p, p_c) < alpha / n_tests), "excess": float(ex),
                     "budget": float(b[j] if s.kind != "accel" else budget.dynamic[j]),
                     "mirror_q": q_c, "mirror_p": p_c}
    return out


def with_data_scale(budget, scale):
    """The budget with the quasi-static idealisation allowance (every sensor but the
    accelerometers; :attr:`Budget.dynamic` and the frequency budget are their own) times
    ``scale`` (:func:`data_scale`)."""
    qs = np.array([s.kind != "accel" for s in budget.sensors])
    base = budget.idealisation / max(budget.data_scale, 1e-12)
    return dataclasses.replace(budget, idealisation=np.where(qs, base * scale, base),
                               data_scale=float(scale))


def data_scale(prob, runs, preds, budget, f1_hz, lo=DATA_SCALE_FLOOR, hi=1.0, iters=10):
    """The records' own factor on the quasi-static idealisation allowance: the ``s`` in
    ``[lo, hi]`` at which the median over the strain, deflection and tilt sensors of the
    budget test's quasi-static p-value (:func:`judge`'s ``p_qs``) of the model ``preds``
    (the engineer's, nuisances fitted) is 1/2, by bisection in ``log s``.

    The allowance (``IDEALISATION``) is the most a grillage's idealisation is allowed; a
    bridge whose records the engineer's model fits more closely says so on most of its
    sensors, and the discrepancy its model is granted is then that much smaller
    (Kennedy and O'Hagan 2001 estimate the discrepancy's scale from the data; a median
    rather than a likelihood, so that what a few sensors show, a girder's damage, a gauge,
    a bearing, does not raise the scale that is to judge it). Never above ``hi`` (a model
    worse than the allowance on most sensors keeps the allowance and is judged by it), never
    below ``lo`` (DATA_SCALE_FLOOR). Returns (s, the median p at ``hi``)."""
    qs = [j for j, s in enumerate(budget.sensors) if s.kind != "accel"]
    if not qs or not np.any(budget.idealisation[qs] > 0):
        return 1.0, float("nan")

    def median_p(scale):
        jd = judge(prob, runs, preds, with_data_scale(budget, scale), f1_hz)
        p = [jd[budget.sensors[j].id]["p_qs"] for j in qs if budget.sensors[j].id in jd]
        p = [v for v in p if np.isfinite(v)]
        return float(np.median(p)) if p else float("nan")

    p_hi = median_p(hi)
    if not np.isfinite(p_hi) or p_hi <= 0.5:
        return float(hi), p_hi
    if median_p(lo) >= 0.5:
        return float(lo), p_hi
    a, b = math.log(lo), math.log(hi)
    for _ in range(iters):
        c = 0.5 * (a + b)
        if median_p(math.exp(c)) >= 0.5:
            b = c
        else:
            a = c
    return float(math.exp(b)), p_hi


def frequency_inside(record, model, budget):
    """Whether the model's first frequency is inside the frequency budget of the record's:
    ``|f_model / f_record - 1| <= z sqrt(b_f^2 + (f_sd / f)^2)`` with ``z`` the two-sided
    normal quantile at ``ALPHA_FAMILY`` (one mode). Returns (inside, relative misfit, limit)
    or (True, nan, nan) when either is missing."""
    if not record or not model:
        return True, float("nan"), float("nan")
    fr, fm = record.get("f_hz"), model.get("f_hz")
    if fr is None or fm is None or not (np.isfinite(fr) and np.isfinite(fm)):
        return True, float("nan"), float("nan")
    z = float(stats.norm.isf(ALPHA_FAMILY / 2))
    sd = math.hypot(record.get("f_sd_hz", 0.0) or 0.0, model.get("f_sd_hz", 0.0) or 0.0) / fr
    lim = z * math.hypot(budget.frequency, sd)
    mis = fm / fr - 1.0
    return abs(mis) <= lim, mis, lim


def _ou_precision_banded(n, rho):
    """Upper banded form (for ``scipy.linalg.solveh_banded``) of the inverse of the unit
    exponential (Ornstein-Uhlenbeck) correlation matrix on a regular grid, ``rho =
    exp(-dt / l)``: tridiagonal, ``1 / (1 - rho^2) x [1, 1 + rho^2, ..., 1 + rho^2, 1]`` on
    the diagonal and ``-rho / (1 - rho^2)`` beside it."""
    c = 1.0 / (1.0 - rho * rho)
    ab = np.zeros((2, n))
    ab[1, :] = c * (1.0 + rho * rho)
    ab[1, 0] = ab[1, -1] = c
    ab[0, 1:] = -rho * c
    return ab


def _quad_form(prob, runs, preds, resid, budget, f1_hz, parts=None, e_g=None, freq=None,
               damp=None, skip=()):
    """``sum_j q_j`` over sensors, the residual's quadratic form under noise plus the
    budget's discrepancy around ``preds`` (module docstring): per sensor,

    * the quasi-static waveform of every run (strains, deflections, tilts), by the Woodbury
      identity with the exponential kernel's tridiagonal inverse (O(n) per sensor and run),

          r^T A^-1 r = r^T W r - u^T (K^-1 + D W D)^-1 u,   u = D W r,   D = diag(b P),

      ``W`` the noise's precision (``1 / (sigma^2 tau)``, zero where a sample is missing),
      and then the scale common to every run, a rank-one term ``b^2 P P^T`` over the runs
      together (Sherman-Morrison): ``q = sum r^T A^-1 r - (sum P^T A^-1 r)^2 / (1 / b^2 +
      sum P^T A^-1 P)``;
    * the dynamic band's energy on the span in every run (:func:`_energy_term`), with the
      first frequency ``freq`` (:func:`frequency_datum`), under their shared nuisances
      (:func:`_shared`);
    * the first mode's damping ratio ``damp`` (:func:`damping_datum`)."""
    from scipy.linalg import solveh_banded
    sensors = prob.ctx.sensors
    sig = prob.noise.sigma
    tau = np.maximum(prob.noise.tau, 1.0)
    b = budget.relative
    band = budget.band_hz
    total = 0.0
    shared = {}
    dvg = []
    nus, prof = _loadings(e_g, budget)
    for r in runs:
        P = preds[r.id][r.fit0:]
        R = resid[r.id][r.fit0:]
        dt = 1.0 / r.fs
        Ssec = section_scale(P, budget, r.fs)
        for j, s in enumerate(sensors):
            if j in skip:
                continue
            Pj = np.where(np.isfinite(P[:, j]), P[:, j], 0.0)
            m, Pl, Rl, n, e_rec, e_mod, e_cov = _split(prob, r, Pj, R[:, j], j, s.kind, band)
            dv = _energy_term(prob, j, n, e_rec, e_mod, budget.dynamic[j],
                              sig[j] ** 2 * budget.band_noise[j], e_cov)
            if dv is not None:
                dvg.append((dv[0], dv[1], [e[r.id][j] for e, _ in nus] or [0.0], j,
                            2 * budget.dynamic[j] * max(e_cov, 0.0),
                            _profile_column(prof, r.id, j)))
                if parts is not None:
                    parts[(s.id, "dynamic")] = (parts.get((s.id, "dynamic"), 0.0)
                                                + dv[0] ** 2 / dv[1])
            if Pl is None or m.sum() < 5:
                continue
            ell = max(0.5 * r.t_cross, 2 * dt)
            w = np.where(m, 1.0 / (sig[j] ** 2 * tau[j]), 0.0)
            Dg = b[j] * (np.abs(Pl) if s.kind == "accel" else Ssec[:, j])
            ab = _ou_precision_banded(len(Rl), math.exp(-dt / ell))
            ab[1] += Dg * Dg * w

            def ainv(v):
                u = Dg * w * v
                return w * v - w * Dg * solveh_banded(ab, u)

            Ad = ainv(Rl)
            total += float(Rl @ Ad)
            if parts is not None:
                parts[(s.id, "quasi_static")] = (parts.get((s.id, "quasi_static"), 0.0)
                                                 + float(Rl @ Ad))
            Pm = np.where(m, Pl, 0.0)
            acc = shared.setdefault(j, [0.0, 0.0])
            acc[0] += float(Pm @ Ad)
            acc[1] += float(Pm @ ainv(Pm))
    # the scales common to every run: one per sensor, shared with its mirrors (mirror_groups)
    rho = budget.mirror_rho()
    groups = budget.mirror or [np.array([j]) for j in range(len(sensors))]
    for g in groups:
        g = [int(j) for j in g if int(j) in shared and b[int(j)] > 0]
        if not g:
            continue
        if len(g) == 1:
            j = g[0]
            pr, pp = shared[j]
            corr = pr ** 2 / (1.0 / b[j] ** 2 + pp)
        else:
            corr = _mirror_correction([shared[j][0] for j in g], [shared[j][1] for j in g],
                                      b[g], rho[g])
        total -= corr
        if parts is not None:
            for j in g:
                parts[(sensors[j].id, "quasi_static")] -= corr / len(g)
    # the dynamic data and the first frequency share one frequency nuisance (the frequency
    # budget, one SD of which moves the model's first frequency by budget.frequency and the
    # energies by the secants e_g)
    if freq is not None:
        dvg.append((freq[0], freq[1], [f for _, f in nus] or [budget.frequency], 0, 0.0,
                    None if prof is None else prof.f1_load * np.asarray(PROFILE_Z)))
    q_dyn = _shared(dvg, len(sensors))
    if damp is not None:
        q_dyn += damp[0] ** 2 / damp[1]
    if parts is not None:
        parts[("frequency", "shared")] = q_dyn - sum(
            v for k, v in parts.items() if k[1] == "dynamic") - (
            freq[0] ** 2 / freq[1] if freq is not None else 0.0)
    return total + q_dyn


def mass_scaled(bridge, ln_kappa):
    """The bridge with every line's mass (and its torsional and steel parts) times
    ``exp(ln_kappa)``: every natural frequency moves by ``exp(-ln_kappa / 2)``, the static
    response not at all."""
    k = math.exp(float(ln_kappa))
    return bridge.replace(girders=tuple(
        dataclasses.replace(g, mass_kg_m=g.mass_kg_m * k, polar_mass_kg_m=g.polar_mass_kg_m * k,
                            steel_mass_kg_m=g.steel_mass_kg_m * k) for g in bridge.girders))


def mass_scaled_state(state, ln_kappa):
    """A model state (mechanisms.State) on the bridge :func:`mass_scaled` by ``exp(ln_kappa)``,
    under its own forward-model key."""
    return dataclasses.replace(state, bridge=mass_scaled(state.bridge, ln_kappa),
                               bkey=tuple(state.bkey) + (("mass_scale", round(float(ln_kappa), 9)),))


def energy_frequency_secant(prob, runs, preds_at, budget, f1_hz):
    """Per run and sensor, how far the dynamic band's energy on the span moves when every
    frequency moves by one frequency-budget SD: ``(E(f (1 + b_f)) - E(f (1 - b_f))) / 2``,
    ``preds_at(u)`` the predictions with the bridge's mass scaled by ``exp(u)``
    (:func:`mass_scaled`; ``u = -2 ln(1 + b_f)`` raises the frequencies by ``b_f``). A secant,
    not a derivative: near a resonance of the axle spacing the energy is far from linear in
    the frequency."""
    bf = min(float(budget.frequency), 0.5)
    return energy_secant(prob, runs, preds_at(-2 * math.log1p(bf)),
                         preds_at(-2 * math.log1p(-bf)), budget)


def energy_secant(prob, runs, hi, lo, budget):
    """Per run and sensor, half the difference of the dynamic band's energy on the span
    between the predictions ``hi`` and ``lo`` (a nuisance one SD up and one SD down)."""
    band = budget.band_hz
    out = {}
    for r in runs:
        e = np.zeros(len(prob.ctx.sensors))
        for j, s in enumerate(prob.ctx.sensors):
            ee = []
            for pp in (hi, lo):
                P = np.where(np.isfinite(pp[r.id][r.fit0:, j]), pp[r.id][r.fit0:, j], 0.0)
                R = r.Y[r.fit0:, j] - r.zero[j] - P
                ee.append(model_energy(r, P, R, band))
            e[j] = 0.5 * (ee[0] - ee[1]) if all(np.isfinite(ee)) else 0.0
        out[r.id] = e
    return out


def profiled_frequency(datum, b_f):
    """The frequency nuisance profiled on the first-frequency datum (:func:`frequency_datum`):
    the mass scale ``u`` (:func:`mass_scaled`) that moves the model's first frequency onto the
    record's, ``u = 2 ln(1 - d)`` for the datum's residual ``d = (f_rec - f_m) / f_rec``
    (``f_rec = f_m / (1 - d)``, and the frequencies move by ``exp(-u / 2)``); the
    datum there (residual 0, the same variance); and the nuisance's prior cost there,
    ``(d / b_f)^2`` (one frequency-budget SD moves the datum by ``b_f``).

    The identification pins the frequency far more tightly than the budget (an SD of a few
    tenths of a per cent against ``b_f`` of a few per cent), so the nuisance's best value is
    where the datum is met; evaluating the model there, not by a secant about the unshifted
    model, keeps a frequency gap of one or two budget SDs from being read as missing mass.
    Returns ``(0, datum, 0)`` without a datum."""
    if datum is None or not b_f > 0:
        return 0.0, datum, 0.0
    d = float(np.clip(datum[0], -0.5, 0.5))
    return 2.0 * math.log1p(-d), (0.0, datum[1]), (d / b_f) ** 2


def transverse_scaled(bridge, ln_factor):
    """The bridge with its transverse members' stiffness (the deck's slab strips and the
    diaphragms) times ``exp(ln_factor)`` (also the ``diaphragm_stiffness`` mechanism's
    realisation)."""
    t = bridge.transverse
    return bridge.replace(transverse=dataclasses.replace(
        t, stiffness_factor=t.stiffness_factor * math.exp(float(ln_factor))))


def transverse_scaled_state(state, ln_factor):
    """A model state on the bridge :func:`transverse_scaled` by ``exp(ln_factor)``."""
    return dataclasses.replace(state, bridge=transverse_scaled(state.bridge, ln_factor),
                               bkey=tuple(state.bkey) + (("transverse", round(float(ln_factor), 9)),))


def torsion_scaled(bridge, ln_factor):
    """The bridge with its girder lines' St Venant torsion constants (the girder's and its
    deck strip's, thesis eq. 3.1) times ``exp(ln_factor)``."""
    k = math.exp(float(ln_factor))
    return bridge.replace(girders=tuple(dataclasses.replace(g, J_m4=g.J_m4 * k)
                                        for g in bridge.girders))


def torsion_scaled_state(state, ln_factor):
    """A model state on the bridge :func:`torsion_scaled` by ``exp(ln_factor)``."""
    return dataclasses.replace(state, bridge=torsion_scaled(state.bridge, ln_factor),
                               bkey=tuple(state.bkey) + (("torsion", round(float(ln_factor), 9)),))


def _stiffness_nuisance(bridge, scaled, b_f, n_modes, cap=1.0):
    """SD (a log factor) of a stiffness nuisance realised by ``scaled(bridge, ln_factor)``:
    the factor that moves the most sensitive of the first ``n_modes`` modes by ``b_f``,
    ``b_f / max_k s_k``, ``s_k = d ln f_k / d ln k = phi_k^T K_s phi_k / (2 omega_k^2)``
    (Rayleigh's quotient, mass-normalised shapes, ``K_s`` the scaled members' stiffness), at
    most ``cap``; and how far one SD moves the first frequency (relative)."""
    from ..assembly import assemble
    from ..modal import solve_modes
    m0 = assemble(bridge)
    Ks = assemble(scaled(bridge, math.log(2.0))).K - m0.K
    modes = solve_modes(m0, n_modes)
    w2 = (2 * np.pi * np.asarray(modes.frequencies_hz, float)) ** 2
    phi = np.asarray(modes.shapes)
    sk = np.array([phi[:, k] @ (Ks @ phi[:, k]) for k in range(phi.shape[1])]) / (2 * w2)
    smax = float(np.max(np.abs(sk))) if len(sk) else 0.0
    sd = min(b_f / smax, cap) if smax > 0 else 0.0
    return sd, float(sk[0] * sd) if len(sk) else 0.0


def transverse_nuisance(bridge, b_f, n_modes=3):
    """The transverse stiffness as a nuisance of the dynamic data: its SD (a log factor) and
    how far one SD moves the first frequency (relative).

    A grillage idealises the deck's transverse stiffness (slab strips of an effective width,
    diaphragms as beams), and with it the spacing of the torsional and transverse modes from
    the bending ones; the frequency budget ``b_f`` (the first modes within a few per cent:
    module docstring) is read as holding for each of the first ``n_modes`` modes, not only
    for all together. The SD is thus the log factor that moves the most sensitive of them by
    ``b_f`` (:func:`_stiffness_nuisance`; ``K_s`` the transverse members' stiffness)."""
    return _stiffness_nuisance(bridge, transverse_scaled, b_f, n_modes)


def torsion_nuisance(bridge, b_f, n_modes=3):
    """The girder lines' torsional stiffness as a nuisance of the dynamic data, by the same
    rule as :func:`transverse_nuisance` (``K_s`` the longitudinal members' St Venant torsion).

    A grillage's longitudinal torsion constant is an idealisation of its own: the deck's
    twisting stiffness shared between the longitudinal and transverse members (``b d^3 / 6``
    each, Hambly 1991 ch. 5, against ``b d^3 / 3`` for a beam alone), the girder's open
    section with no warping restraint from the deck. It sets the spacing of the torsional
    modes from the bending ones: where they lie within a few per cent (a long narrow span),
    which girder carries the free vibration after an eccentric crossing depends on that
    spacing through the beat of the two modes, while the static response barely moves. The
    SD is at most ``ln 2`` (:data:`TORSION_SD_MAX`), the factor between those two
    conventions: the energies' secants are taken one SD either side, and where the first
    modes hardly feel the girders' torsion a wider one would lie far outside their linear
    range."""
    return _stiffness_nuisance(bridge, torsion_scaled, b_f, n_modes, cap=TORSION_SD_MAX)


def frequency_datum(f_model_hz, f_base_hz, modal_record, modal_base):
    """The first frequency as a datum: ``(f_rec - f_m) / f_rec`` and its variance (both
    identification SDs, relative), ``f_m`` the model's first frequency read through the
    identification (``f_model_hz / f_base_hz`` times the frequency identified from the
    engineer's model's predictions, so that the identification's own bias cancels). The
    frequency budget is the nuisance it shares with the dynamic data (:func:`_quad_form`).
    None when either is missing."""
    if not modal_record or not modal_base:
        return None
    fr, fb = modal_record.get("f_hz"), modal_base.get("f_hz")
    if fr is None or fb is None or not (np.isfinite(fr) and np.isfinite(fb)):
        return None
    var = ((modal_record.get("f_sd_hz") or 0.0) ** 2
           + (modal_base.get("f_sd_hz") or 0.0) ** 2) / fr ** 2
    fm = fb * f_model_hz / f_base_hz
    return (fr - fm) / fr, max(var, 1e-12)


def damping_datum(zeta_model, zeta_base, modal_record, modal_base):
    """The first mode's damping ratio as a datum: ``zeta_rec - zeta_m`` and its variance (both
    identification SDs), ``zeta_m`` the model's ratio read through the identification
    (``zeta_model / zeta_base`` times the ratio identified from the engineer's model's
    predictions: a short window biases a decay's estimate the same way for both). The damping
    ratio is the engineer's input, not a grillage idealisation: no budget of its own. None
    when either is missing."""
    if not modal_record or not modal_base or not zeta_base:
        return None
    zr, zb = modal_record.get("zeta"), modal_base.get("zeta")
    if zr is None or zb is None or not (np.isfinite(zr) and np.isfinite(zb)):
        return None
    var = (modal_record.get("zeta_sd") or 0.0) ** 2 + (modal_base.get("zeta_sd") or 0.0) ** 2
    return zr - zb * zeta_model / zeta_base, max(var, 1e-12)


def first_mode_damping(bridge) -> float:
    """The first mode's damping ratio under the bridge's damping model."""
    d = bridge.damping
    if d.model in ("modal", "stiffness") or d.ratio == 0 or 1 in tuple(d.modes):
        return float(d.ratio)
    from ..assembly import assemble
    from ..modal import modal_damping_ratios, solve_modes
    m = solve_modes(assemble(bridge), max(d.modes))
    return float(modal_damping_ratios(d, 2 * np.pi * np.asarray(m.frequencies_hz))[0])


def evidence_beyond_budget(prob, runs, preds, preds_without, budget, f1_hz, freq=(None, None),
                           e_g=None, damp=(None, None), freq_cost=(0.0, 0.0), only=None,
                           form_budget=None):
    """The chi-square a mechanism buys under the error model (module docstring): the
    quadratic form of the residual without it less that with it, both with the covariance
    around the model with it (``preds``), the first frequency a datum of each
    (``freq`` = (with, without), :func:`frequency_datum`), its damping ratio too (``damp``,
    :func:`damping_datum`) and ``e_g`` the dynamic energies' frequency secants
    (:func:`energy_frequency_secant`).

    A mechanism that only scales the quasi-static response within the budget is largely
    absorbed by the discrepancy (a grillage's idealisation does that); one that only moves the
    frequencies or the dynamic amplitude within their budgets buys little (added mass within
    about twice the frequency budget cannot be told from a grillage's mass idealisation); one
    whose effect has a shape of its own keeps its evidence.

    With the frequency nuisance profiled (:func:`profiled_frequency`), ``preds`` and
    ``preds_without`` are each model's predictions at its profiled mass scale, ``freq`` the
    data there and ``freq_cost`` = (with, without) the nuisance's prior cost at each; the
    evidence is then ``Q_without + cost_without - Q_with - cost_with``.

    A sensor outside the budget under both models (:func:`judge` on ``runs``) is left out of
    both forms; with ``only`` (sensor indices), every sensor but those is left out too.

    ``form_budget``: the budget the two forms are built with where it is not ``budget`` (the
    records' own scale of the quasi-static allowance, :func:`data_scale`); which sensors are
    outside is judged against ``budget``."""
    def resid(pp):
        return {r.id: r.Y - r.zero[None, :] - pp[r.id] for r in runs}
    # a sensor outside the budget under both models carries no evidence about the difference
    # between them: its misfit is physics neither holds, and its datum's variance, built on a
    # model far from the record, would weigh their small differences as if they explained it
    jw = judge(prob, runs, preds, budget, f1_hz, e_g=e_g)
    jo = judge(prob, runs, preds_without, budget, f1_hz, e_g=e_g)
    skip = {j for j, s in enumerate(prob.ctx.sensors)
            if s.id in jw and jw[s.id]["outside"] and jo[s.id]["outside"]}
    if only is not None:
        skip |= set(range(len(prob.ctx.sensors))) - set(only)
    fb = budget if form_budget is None else form_budget
    return (_quad_form(prob, runs, preds, resid(preds_without), fb, f1_hz, e_g=e_g,
                       freq=freq[1], damp=damp[1], skip=skip)
            - _quad_form(prob, runs, preds, resid(preds), fb, f1_hz, e_g=e_g, freq=freq[0],
                         damp=damp[0], skip=skip)
            + float(freq_cost[1]) - float(freq_cost[0]))


def parameter_variance(prob, runs, A, pred_w, budget):
    """Per fitted parameter, the variance the budget's discrepancy (module docstring) puts on
    it: the parameters of a least-squares fit move by ``-A^T d`` for a change ``d`` of the
    whitened data residual (``A = J (J^T J)^-1``, the data rows), so a discrepancy of
    covariance ``C`` gives them ``diag(A^T C A)`` (Kennedy and O'Hagan 2001;
    Brynjarsdottir and O'Hagan 2014: without it the parameters come out over-confident).
    ``C`` holds the error model's three parts, each independent of the others:

    * each sensor's quasi-static scale common to every run, SD ``b_j`` of its prediction
      low-passed at ``f_qs``: ``(sum_r a_rj . b_j P_rj)^2`` per sensor;
    * each crossing's discrepancy, ``b_j^2 diag(S) K_l diag(S)`` (``S`` the section's largest
      quasi-static response, ``K_l`` the exponential kernel, ``l = t_cross / 2``):
      ``b_j^2 (a S)^T K_l (a S)`` per sensor and run;
    * each sensor's dynamic amplitude common to its runs, SD the dynamic budget, on its
      prediction in the dynamic band.

    ``A`` is ``(n_data, m)`` in the fit's row order (per run the fit window's samples times
    sensors, row-major), ``pred_w`` the whitened prediction in the same order. The frequency
    budget's share is the fit's own (a mass-scaled model: select.Fitter.fit)."""
    from scipy.signal import fftconvolve
    sensors = prob.ctx.sensors
    ns = len(sensors)
    m = A.shape[1]
    w = prob.w
    b = budget.relative
    b_dyn = budget.dynamic
    f_qs, f_hi = budget.band_hz
    qs = np.array([s.kind != "accel" for s in sensors])   # an accelerometer's trend: no budget
    common = np.zeros((ns, m))
    amplitude = np.zeros((ns, m))
    var = np.zeros(m)
    off = 0
    for r in runs:
        n = r.Y[r.fit0:].size
        nt = n // ns
        Ar = A[off:off + n].reshape(nt, ns, m)
        Pw = pred_w[off:off + n].reshape(nt, ns)
        off += n
        P_qs = lowpass(Pw, f_qs, r.fs)
        Pl = P_qs * qs[None, :]
        Pd = lowpass(Pw, f_hi, r.fs) - P_qs
        common += np.einsum("tj,tjk->jk", Pl, Ar)
        amplitude += np.einsum("tj,tjk->jk", Pd, Ar)
        # per crossing: the section's largest quasi-static response, whitened per sensor
        S = section_scale(Pw / np.where(w > 0, w, 1.0)[None, :], budget, r.fs) * w[None, :]
        X = (Ar * (b * S * qs[None, :])[:, :, None]).reshape(nt, ns * m)
        dt = 1.0 / r.fs
        ell = max(0.5 * r.t_cross, 2 * dt)
        M = int(min(nt - 1, math.ceil(10.0 * ell / dt)))   # the kernel beyond: < 5e-5
        kern = np.exp(-np.abs(np.arange(-M, M + 1)) * dt / ell)
        KX = fftconvolve(X, kern[:, None], mode="full", axes=0)[M:M + nt]
        var += np.sum(X * KX, axis=0).reshape(ns, m).sum(axis=0)
    rho = budget.mirror_rho()
    own = b[:, None] * np.sqrt(1.0 - rho)[:, None] * common
    var += np.sum(own ** 2, axis=0)
    for g in budget.mirror or [np.array([j]) for j in range(ns)]:
        var += np.sum(b[g, None] * np.sqrt(rho[g])[:, None] * common[g], axis=0) ** 2
    var += np.sum((b_dyn[:, None] * amplitude) ** 2, axis=0)
    return var
