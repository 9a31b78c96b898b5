"""Data quality: faults of the recording itself, found before the physics and kept out of it.

A load-test record carries faults no structural mechanism explains. This module finds them per
run and channel and says what was done (interfaces page, the report's ``data_quality``):

From the record alone (:func:`record_faults`, any recordings folder):

* **flat runs** -- a value repeated over ``L`` or more consecutive samples. Noise makes two
  consecutive samples equal with probability ``p`` (measured on the record: the share of zero
  first differences outside long runs, at least the quantisation's ``q / (2 sqrt(pi) sigma)``),
  so ``L`` or more equal samples occur by chance ``n p^(L-1)`` times in a record of ``n``
  samples; ``L`` is the smallest length with that below ``ALPHA`` (and at least 4). A flat run
  at exactly zero is a ``dropout``, at the record's extreme ``clipping``, else a ``flatline``
  (a value held); a flat run over most of the record is a ``dead`` channel;
* **clipping** -- samples stuck at the record's largest or smallest value: ``c`` samples at
  the extreme where noise puts a sample within one quantum ``q`` of the extreme with
  probability about ``2 sqrt(2 ln n) q / sigma`` (the gap between a Gaussian sample's largest
  values is ``sigma / sqrt(2 ln n)``), so ``c`` is the smallest count with ``2 P^(c-1)`` below
  ``ALPHA`` (and at least 3);
* **spikes** -- the Hampel identifier (Pearson 2002; Liu et al. 2004): a sample is an outlier
  when it departs from the running median of ``2 h + 1`` samples (``h = 6``: bursts of up to
  five samples stay outliers) by more than ``k`` scales, ``k`` the Bonferroni bound
  ``Phi^-1(1 - ALPHA / 2n)`` for Gaussian noise, so that a fault-free record of ``n`` samples
  raises a false spike with probability at most ``ALPHA``. The scale is the larger of the
  record's noise scale of that departure (its MAD, and the second-difference noise estimate,
  each converted to the departure's tail scale for Gaussian noise, ``E_TAIL_*``) and its local
  level (the running median of its absolute value over 0.25 s): where the signal itself moves
  fast the threshold rises with it. Where the signal turns (an axle over a gauge) the running
  median falls behind the turn, but the straight line through the samples on either side
  leads into it: a spike must also depart by ``k`` noise SDs (times the extrapolation's noise
  factor) from the lines fitted to the five samples before it and to the five after it. A
  fault enters after the anti-alias filter, so it holds one level over its one to five samples
  and leaves its neighbours on the background; a transient of the structure passed the filter
  and the structure's own dynamics, which spread it into a rise and a decay: a spike must be
  one level (a boxcar over the candidate's samples, up to ``MAX_BURST`` = 5) on the background
  (the running median without the boxcar's samples) within the chi-square's ``1 - ALPHA_SHAPE``
  point over the ``2 MAX_BURST + 3`` samples around it (:func:`_level_pulse`; a laid boxcar
  fails it with probability 1e-3). This is the test that separates the two where the filter's
  corner lies near the Nyquist frequency (200 Hz behind 80 Hz: the filter's sampled impulse
  response is itself one sample wide, 0.07/1/-0.02, so no band and no rise time tells them
  apart; the benchmark's axle pulses there rise over two samples and decay over three). An
  accelerometer's departure that another accelerometer shares (within two samples beyond 3 of
  its scales and 30 % of the spike's own departure, or a sum of squares over those seven
  samples beyond the chi-square's 99 % point and twice that square) is the structure's: an
  axle entering the span excites every accelerometer at once. Where the acquisition's
  anti-alias corner ``f_aa`` is known (runs.csv ``antialias_hz``) and leaves a band above
  ``1.4 f_aa`` of at least a fifth of the Nyquist band (e.g. 56-100 Hz behind a 40 Hz filter
  at 200 Hz), a spike must also be a step the band-limited structure cannot make: everything
  the structure does has passed that filter (a 4-pole Butterworth is 60 dB down by 2.7
  ``f_aa``) and lies below the corner, while a spike of one to five samples is broad-band. The
  record is high-passed above ``1.4 f_aa`` (a 31-tap zero-phase Kaiser FIR, ~60 dB stop band);
  the candidate's boxcar, matched in that band (the output's correlation with the filtered
  boxcar), must exceed ``k`` times that statistic's scale (its MAD over the record, and over
  0.5 s around it: calibrated on the record, noise coloured by the filter included), and the
  band output around it must be the filter's kernel alone (fitted at each of its samples, the
  residual over the kernel's reach within 4 scales): a higher mode of the structure folded
  into the band, or above the corner, oscillates over many samples and fails it. Measured on
  the diagnosis benchmark's fault-free records behind 40 Hz filters at 200 Hz (the shell-deck
  set: wheel entries, higher modes), the band test clears every structural transient the
  Hampel rule alone took for a spike, at the same detection power for one-sample spikes
  (``benchmarks/fault_cases.py`` measures both). With the model
  (:func:`screen_model`), a spike whose departure the prediction explains (the residual's
  departure within the threshold: e.g. the acceleration pulse of an axle passing right over an
  accelerometer) is the structure's too, and is restored; and the same test on the residual
  from the prediction (:func:`residual_spikes`) finds a spike the record's local scale hid
  (an accelerometer sampled at 100 Hz in the passage's vibration, where no band lies above
  the corner), where the record's own departure stayed under the bound; but not where the
  prediction itself steps (:func:`at_model_step`: an axle entering or leaving the deck, where
  the structure's transient differs from the model's in size, timing and shape: a prediction
  one sample late leaves the step in the residual as one sample), and a record spike at such
  a step is restored as the structure's;
* **bursts** on the smooth channels (strain, deflection, tilt): two to five samples of one
  level, each under the single-sample bound, found by their mean against the background
  interpolated across them (:func:`burst_candidates`: the quadratic through the six samples
  either side; the statistic's scale is the largest of the noise's, its MAD over the record
  and its local level, the 90th percentile of its size within 0.5 s as a scale), at the
  Bonferroni bound for every window of every width; the burst must hold one level on that
  background and fit it better than one jump of the slope would (:func:`_burst_level`: the
  strain under a moving axle is continuous, its slope jumps where an axle crosses the gauge's
  section or enters the span, a fault jumps the value). The band test is not asked of a
  burst: a burst of a few samples at 5-8 noise SDs puts too little of itself above the corner
  to show there (a 4-sample burst at 200 Hz has 7 % of its energy in 56-100 Hz: 2.8 SDs for
  5.5 SDs a sample), and a strain gauge's structure is what the two background models
  describe (measured on the independent set's 200 Hz strain records behind 40 Hz filters:
  no false finding without it, and 95-100 % of 8-SD bursts found against 53-80 % with it).
  Not on accelerometers: behind a 40 Hz filter at 100 Hz the
  structure's own response to an axle is a burst of two or three samples, and the burst test
  raised 45 false findings in the benchmark's 6684 fault-free records, every one an
  accelerometer's during the passage (0 on strain);
* **dead** -- a channel that shows nothing but noise in every run, while the other channels of
  its kind respond: the range of its 0.1 s moving average stays within what noise alone gives
  (``2 sqrt(2 ln m)`` standard deviations of the average over ``m`` blocks, times a margin of
  3) in every run.

Against the model's prediction (:func:`model_faults`, with a bridge; after the arrival of each
run is known), from the noise-weighted products of every record with every prediction over the
fit windows: each channel's gain ``g`` (record / prediction, shared by the runs) relative to
the median gain of its kind (a global stiffness error scales every channel alike), and its
correlation ``rho`` with the prediction:

* **polarity** -- ``rho <= -min(RHO_MIN, RHO_SHARE rho_exp)`` and a relative gain between
  -1.6 and -0.5: the record is the negative of what its position demands. ``rho_exp =
  sqrt((C - N) / C)`` is the correlation a record that is its prediction plus its own noise
  reaches (``C`` the whitened record's energy over ``N`` samples of unit noise): a noisy
  accelerometer cannot reach 0.9 even when wired right (2 noise SDs of rms response: 0.89;
  the 126 ft benchmark bridge's accelerometers reach 0.88-0.93), a strain gauge reaches 0.99.
  A reversed channel reaches -0.99 to -1.0 of its ``rho_exp`` (measured on the fault cases);
  a near-bearing gauge turned hogging by fully fixed bearings reaches -0.90 of it (the test's
  restraint case), hence the share 0.95. Only a channel with ``rho_exp >= RHO_EXP_MIN`` is
  tested;
* **swapped** -- two channels of one kind whose records each match the other's prediction
  (correlation at least ``min(RHO_MIN, RHO_SHARE rho_exp)``, both fits better by at least ``DCHI2_MIN``
  noise-weighted chi-square) while their own fits are worse;
* **dead** -- a channel silent (its regression on the prediction under ``T_DEAD`` standard
  errors either way, and no more energy than noise gives: an excess over the noise at most six
  times its standard deviation, or a sixteenth of the predicted energy) in every run, where the
  kind's median gain predicts ``DEAD_ALL_SNR`` = 100 noise SDs of energy or more over the runs;
  or silent in one run where its own gain, established in the other runs (``2 T_DEAD``
  standard errors), predicts at least ``SNR_TESTABLE`` noise SDs. A gauge the model
  over-predicts in every run (a lightly loaded girder) is tested against its own gain, not
  the kind's.

Only a channel the model predicts clearly is tested, and a test asks for the pattern the fault
makes in every sample, not for a size: bearing restraint (hogging near the bearings), a lateral
offset (far girders lifting) or a lightly loaded girder change gains or shapes part-way and
are left to the physics.

Actions (:func:`apply`): spikes, dropouts, flat lines and clipped samples become missing
samples (``masked``); a dead channel is left out of the fit (``excluded``, in that run or
every run ``*``); reversed polarity is undone and swapped labels are exchanged back
(``corrected``). The false-alarm rate of every detector is at most ``ALPHA`` = 1e-4 per
fault-free record (one channel in one run) under Gaussian noise by construction;
``benchmarks/fault_cases.py`` measures it on the diagnosis benchmark's fault-free records
(every set on disk, mechanism cases included). Measured on 17 December 2026 with these rules:
record and model checks (what a diagnosis reports), 0 false findings in the 6474 records of 48
fault-free cases (the 32 of the benchmark set, unseen_07, the independent and committed
independent sets) and in the I-287 field folder's 288; record checks alone, 1 in 6762 (a
single sample of 8.3 noise SDs where case_31's soft-bearings decoy lets an axle leave the span,
on a 200 Hz accelerometer behind an 80 Hz filter; the model's step there restores it). The
detection limit (laid spikes, the record checks of one run; the book's method page gives the
table): single samples on strain gauges none at 5 noise SDs, 17-42 % at 7.5 SD, 88-92 % at
10 SD; bursts of 2-5 samples on strain gauges 22-70 % at 5 SD, 65-100 % at 6.5 SD, 93-100 % at
8 SD; accelerometers, record alone, 18-78 % of single samples at 10 SD and 15-95 % of bursts at
15 SD (the lowest at 100 Hz during the passage, where the record's own motion sets the scale).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage, special

ALPHA = 1e-4              # false-alarm probability per fault-free record and detector
HAMPEL_HALF = 6           # running-median half window (samples)
SCALE_WINDOW_S = 0.25     # window of the local scale of the Hampel departure
MIN_FLAT = 4              # shortest flat run ever reported
MIN_CLIP = 3              # fewest samples at an extreme ever reported as clipping
K_COINCIDE = 3.0          # another channel's departure (scales) that makes a spike a shared event
SS_COINCIDE = 18.5        # ... or its sum of squares over the 7 samples (chi-square 7, 99 %)
SHARE_COINCIDE = 0.3      # ... and at least this share of the spike's own departure
DEAD_FRACTION = 0.8       # a flat run over this share of a record: the channel is dead
DEAD_MARGIN = 3.0         # noise-only range margin of the record-alone dead test
RHO_MIN = 0.9             # correlation a polarity or swap must reach ...
RHO_SHARE = 0.95          # ... or this share of the correlation its noise allows, if lower
RHO_EXP_MIN = 0.5         # the correlation its noise allows a channel tested for either
DCHI2_MIN = 100.0         # noise-weighted chi-square a swap must gain per channel
SNR_TESTABLE = 40.0       # predicted response energy (noise SDs) for a channel to be tested
T_DEAD = 5.0              # regression t-statistic below which a predicted response is absent
DEAD_ALL_SNR = 100.0      # predicted energy (noise SDs, all runs) for a channel silent in all
# the Hampel departure e = y - median_13(y) of Gaussian white noise of SD sigma has a tail
# P(|e| > k s) <= 2 Phi(-k) at s = 1.06 sigma (its SD is 0.98 sigma, its MAD-scale 0.909 sigma:
# the sample itself pulls the median); measured on 2e6 samples (tests/test_quality.py)
E_TAIL_SD = 1.06
E_TAIL_MAD = 1.06 / 0.909
E_SD = 0.98               # ... the departure's SD in noise SDs
MAX_BURST = 5             # the longest fault pulse (samples) the level test fits
ALPHA_SHAPE = 1e-3        # share of fault pulses the level test gives to the structure
BAND_STOP = 1.4           # the band test's cut-off over the anti-alias corner
BAND_TAPS = 31            # its zero-phase FIR high-pass (Kaiser window, beta 6: ~60 dB stop)
BAND_SCALE_S = 0.5        # window of the band output's local scale
K_BAND_REST = 4.0         # residual (band scales) a spike's kernel may leave around it
BAND_MIN = 0.2            # share of the Nyquist band above the cut-off the test needs
K_STEP = 5.0              # a step of the prediction: its first difference over the running median
STEP_MIN = 1.0            # ... and at least this many noise SDs
STEP_REACH = 2            # ... within this many samples of a departure: the structure's
BURST_WIDTHS = (2, 3, 4, 5)   # bursts the burst statistic tests (one sample: the Hampel rule)
BURST_SIDE = 6            # samples either side the burst's background is fitted to ...
BURST_DEG = 2             # ... by a polynomial of this degree
KINK_ALPHA = 1e-2         # level at which a burst must fit better than a jump of the slope
BURST_LOCAL_Q = 0.9       # the quantile of |T| around a burst that sets its local scale ...
BURST_LOCAL_Z = 1.6449    # ... over that quantile of |N(0, 1)|
KINDS = ("spike", "dropout", "flatline", "clipping", "dead", "polarity", "swapped")


@dataclass
class Finding:
    """One fault of the recording (the report's ``data_quality`` row)."""
    kind: str
    sensor: str                      # "S2", or "S1,S5" for a swapped pair
    run: str                         # run id, or "*" for every run
    window_s: tuple | None           # record time, None for a whole run
    action: str                      # masked | excluded | corrected
    note: str = ""
    index: tuple | None = field(default=None, repr=False)   # (i0, i1) samples, inclusive

    def as_dict(self) -> dict:
        w = None if self.window_s is None else [round(float(self.window_s[0]), 4),
                                                round(float(self.window_s[1]), 4)]
        return {"sensor": self.sensor, "run": self.run, "kind": self.kind, "window_s": w,
                "action": self.action, "note": self.note}


# ------------------------------------------------------------------------------ helpers
def noise_sd(y: np.ndarray) -> float:
    """Noise standard deviation from first differences (MAD, robust to the signal)."""
    d = np.diff(y)
    d = d[np.isfinite(d)]
    if len(d) < 4:
        return 0.0
    mad = float(np.median(np.abs(d - np.median(d))))
    return 1.4826 * mad / math.sqrt(2.0)


def quantum(y: np.ndarray) -> float:
    """The record's resolution: the smallest positive step between sorted distinct values."""
    v = np.unique(y[np.isfinite(y)])
    if len(v) < 2:
        return 0.0
    d = np.diff(v)
    d = d[d > 0]
    return float(np.min(d)) if len(d) else 0.0


def _flat_runs(y: np.ndarray):
    """Maximal runs of identical consecutive finite values: list of (i0, i1) inclusive, length
    >= 2."""
    eq = np.zeros(len(y), bool)
    eq[1:] = (y[1:] == y[:-1]) & np.isfinite(y[1:])
    # starts: eq[i] True and eq[i-1] False (the run begins at i-1)
    out = []
    if not eq.any():
        return out
    idx = np.flatnonzero(eq)
    brk = np.flatnonzero(np.diff(idx) > 1)
    starts = np.concatenate([[idx[0]], idx[brk + 1]])
    ends = np.concatenate([idx[brk], [idx[-1]]])
    for s, e in zip(starts, ends):
        out.append((int(s - 1), int(e)))
    return out


def flat_threshold(n: int, p: float, alpha: float = ALPHA) -> int:
    """Shortest flat run whose chance occurrence ``n p^(L-1)`` is below ``alpha``."""
    p = min(max(p, 1e-12), 0.999)
    L = 1 + math.log(alpha / max(n, 1)) / math.log(p)
    return max(MIN_FLAT, int(math.ceil(L)))


def clip_threshold(n: int, q: float, sigma: float, alpha: float = ALPHA) -> int:
    """Fewest samples at an extreme that noise does not put there by chance."""
    if sigma <= 0 or q <= 0:
        return MIN_CLIP
    P = min(0.999, 2.0 * math.sqrt(2.0 * math.log(max(n, 3))) * q / sigma)
    c = 1 + math.log(alpha / 2.0) / math.log(P)
    return max(MIN_CLIP, int(math.ceil(c)))


def hampel_k(n: int, alpha: float = ALPHA) -> float:
    """Bonferroni threshold (in scales) for ``n`` Gaussian samples at family rate ``alpha``."""
    return float(-special.ndtri(alpha / (2.0 * max(n, 1))))


def _fill(y):
    """NaN filled by linear interpolation (edges held), for the running median."""
    ok = np.isfinite(y)
    if ok.all() or not ok.any():
        return np.where(ok, y, 0.0)
    i = np.arange(len(y))
    return np.interp(i, i[ok], y[ok])


def _groups(idx, gap=1):
    """Consecutive indices (gaps up to ``gap``) as (i0, i1) inclusive."""
    if not len(idx):
        return []
    brk = np.flatnonzero(np.diff(idx) > gap + 1)
    starts = np.concatenate([[idx[0]], idx[brk + 1]])
    ends = np.concatenate([idx[brk], [idx[-1]]])
    return [(int(s), int(e)) for s, e in zip(starts, ends)]


# ------------------------------------------------------------------------------ record alone
@dataclass
class ChannelCheck:
    """The record-alone checks of one channel in one run."""
    findings: list
    mask: np.ndarray          # True where a sample is to be masked
    dead: bool
    sigma: float
    response: float           # range of the 0.1 s moving average, noise SDs of the average
    z: object = None          # _LocalScale: |departure from the running median| in scales


def check_channel(t: np.ndarray, y: np.ndarray, fs: float, sensor: str, run: str,
                  alpha: float = ALPHA, aa_hz: float = float("nan"),
                  bursts: bool = True) -> ChannelCheck:
    """Flat runs, clipping and spikes of one record (sensor units or SI: scale-free);
    ``aa_hz``: the acquisition's anti-alias corner (runs.csv ``antialias_hz``; NaN unknown);
    ``bursts``: also test bursts of two to five samples (:func:`burst_candidates`; a smooth
    channel, a strain gauge's or a displacement's, not an accelerometer's)."""
    n = len(y)
    mask = np.zeros(n, bool)
    finds = []
    ok = np.isfinite(y)
    n_ok = int(ok.sum())
    if n_ok < 10:
        return ChannelCheck(finds, mask, False, 0.0, 0.0)
    sig = noise_sd(y)
    q = quantum(y)
    # ---- flat runs
    runs = _flat_runs(y)
    long_ = [(a, b) for a, b in runs if b - a + 1 >= MIN_FLAT]
    in_long = np.zeros(n, bool)
    for a, b in long_:
        in_long[a:b + 1] = True
    d_ok = ok[1:] & ok[:-1] & ~in_long[1:]
    zero_d = (np.diff(y) == 0) & d_ok
    p = float(zero_d.sum()) / max(int(d_ok.sum()), 1)
    if sig > 0 and q > 0:
        p = max(p, q / (2.0 * math.sqrt(math.pi) * sig))
    p = max(p, 1.0 / n_ok)
    L = flat_threshold(n_ok, p, alpha)
    ymax, ymin = np.nanmax(y), np.nanmin(y)
    dead = False
    for a, b in long_:
        m = b - a + 1
        v = y[a]
        if m >= DEAD_FRACTION * n_ok:
            dead = True
            finds.append(Finding("dead", sensor, run, None, "excluded",
                                 f"one value ({v:g}) over {m} of {n_ok} samples: no signal"))
            break
        at_extreme = (v == ymax or v == ymin) and m >= MIN_CLIP and v != 0.0
        if m < L and not at_extreme:
            continue
        if v == 0.0:
            kind, what = "dropout", "zero"
        elif at_extreme:
            kind, what = "clipping", f"the record's {'largest' if v == ymax else 'smallest'} value"
        else:
            kind, what = "flatline", "one value held"
        if kind == "clipping":
            continue          # counted with the extreme samples below
        mask[a:b + 1] = True
        finds.append(Finding(kind, sensor, run, (t[a], t[b]), "masked",
                             f"{what} over {m} samples ({m / fs:.3f} s; chance run "
                             f"length {L})", (a, b)))
    if dead:
        mask[:] = True
        return ChannelCheck(finds, mask, True, sig, 0.0)
    # ---- clipping: samples at the record's extremes
    c_min = clip_threshold(n_ok, q, sig, alpha)
    rest = np.where(mask, np.nan, y)
    if not np.isfinite(rest).any():
        return ChannelCheck(finds, mask, False, sig, 0.0)
    for v, name in ((np.nanmax(rest), "largest"), (np.nanmin(rest), "smallest")):
        at = np.flatnonzero(rest == v)
        if len(at) >= c_min:
            mask[at] = True
            finds.append(Finding("clipping", sensor, run, (t[at[0]], t[at[-1]]), "masked",
                                 f"{len(at)} samples stuck at the record's {name} value {v:g} "
                                 f"(chance count {c_min})", (int(at[0]), int(at[-1]))))
    # ---- spikes (Hampel identifier on what is left)
    zs = None
    if sig > 0:
        yy = np.where(mask, np.nan, y)
        f = _fill(yy)
        med = ndimage.median_filter(f, size=2 * HAMPEL_HALF + 1, mode="nearest")
        e = f - med
        good = np.isfinite(yy)
        # the tail scale of the departure under noise: the larger of its MAD-scale and the
        # second-difference noise estimate, each times its ratio to the departure's tail
        # scale for Gaussian noise (E_TAIL_MAD, E_TAIL_SD: by simulation, see the constants)
        s_glob = 0.0
        if good.any():
            d2 = np.diff(yy, 2)
            d2 = d2[np.isfinite(d2)]
            s2 = 1.4826 * float(np.median(np.abs(d2 - np.median(d2)))) / math.sqrt(6.0) \
                if len(d2) > 10 else 0.0
            s_glob = max(E_TAIL_MAD * 1.4826 * float(np.median(np.abs(e[good]))),
                         E_TAIL_SD * s2)
        w = max(5, int(round(SCALE_WINDOW_S * fs)) | 1)
        k = hampel_k(int(good.sum()), alpha)
        ae = np.where(good, np.abs(e), 0.0)
        zs = _LocalScale(ae, s_glob, w)
        out = ae > k * max(s_glob, 1e-300)
        if out.any():
            cand = np.flatnonzero(out)
            out[cand[ae[cand] <= k * zs.scale(cand)]] = False
        if out.any():
            # a turn of the signal (an axle over a gauge) leaves the running median behind,
            # but each side's straight line leads into it: a spike departs from the lines
            # fitted to the samples on both sides of it
            sn = s_glob / E_TAIL_SD
            for a, b in _groups(np.flatnonzero(out), gap=1):
                if not _departs_both_sides(f, good, a, b, k * sn):
                    out[a:b + 1] = False
        if out.any():
            # a fault enters after the anti-alias filter: it holds one level over its one to
            # five samples and leaves its neighbours on the background; a transient of the
            # structure passed the filter and the structure's own dynamics, which spread it
            # into a rise and a decay (shoulders) over the samples either side of its peak
            for a, b in _groups(np.flatnonzero(out), gap=1):
                if not _level_pulse(f, e, zs, good, a, b, fs):
                    out[a:b + 1] = False
        if out.any():
            # the structure's response passed the anti-alias filter: what it does lies below
            # the corner; a spike (a step of the record from one sample to the next) reaches
            # the band above it, where only the white part of the noise lives
            band = band_z(yy, fs, aa_hz, full=True)
            if band is not None:
                zb, hp_s, h = band
                for a, b in _groups(np.flatnonzero(out), gap=1):
                    if not np.isfinite(zb[max(a - 1, 0):b + 2]).all():
                        continue            # the band is not testable there (a gap nearby)
                    if not _band_departs(hp_s, h, a, b, k, fs) or not _kernel_alone(hp_s, h, a, b):
                        out[a:b + 1] = False
        spikes = [(a, b) for a, b in _groups(np.flatnonzero(out), gap=1)] if out.any() else []
        # bursts of two to five samples, each below the single-sample bound: the burst's mean
        # against the background interpolated across it (:func:`burst_candidates`)
        notes = {}
        band = None
        for a, b, zb_, kb in (burst_candidates(yy, good, sig, fs, alpha) if bursts else []):
            if any(a <= b1 + 1 and b >= a1 - 1 for a1, b1 in spikes):
                continue                   # already a spike
            if not _burst_level(yy, good, a, b, sig, fs):
                continue
            spikes.append((a, b))
            notes[(a, b)] = (f"a burst of {b - a + 1} samples, its mean {zb_:.1f} scales off the "
                             f"background interpolated across it (threshold {kb:.2f})")
        if spikes:
            for a, b in sorted(spikes):
                a0, b0 = max(a - 1, 0), min(b + 1, n - 1)
                mask[a0:b0 + 1] |= np.isfinite(y[a0:b0 + 1])
                big = float(np.max(np.abs(e[a:b + 1])))
                finds.append(Finding("spike", sensor, run, (t[a], t[b]), "masked", notes.get(
                    (a, b), f"{b - a + 1} sample(s) up to {big / max(s_glob, 1e-300):.1f} "
                            f"noise SDs off the running median (threshold {k:.2f})"), (a0, b0)))
    # ---- response: range of the 0.1 s moving average in its noise SDs
    m = max(3, int(round(0.1 * fs)))
    yy = np.where(mask, np.nan, y)
    ma = ndimage.uniform_filter1d(_fill(yy), size=m, mode="nearest")
    resp = float(np.ptp(ma[np.isfinite(yy)])) / (sig / math.sqrt(m)) if sig > 0 else 0.0
    return ChannelCheck(finds, mask, False, sig, resp, zs)


def burst_weights(w: int, m: int = BURST_SIDE, deg: int = BURST_DEG) -> np.ndarray:
    """Weights ``c`` (``2 m + w``) of the burst statistic of a window of ``w`` samples:
    ``sum_j c_j y[i - m + j]`` is the mean of ``y[i .. i + w - 1]`` less the mean over those
    samples of the polynomial of degree ``deg`` fitted by least squares to the ``m`` samples on
    either side (the background interpolated across the window). Under white noise of SD
    ``sigma`` the statistic has SD ``sigma |c|``; a smooth signal (a polynomial of degree
    ``deg`` over the ``2 m + w`` samples) gives zero."""
    x = np.arange(-m, w + m) - 0.5 * (w - 1)
    side = np.r_[np.arange(m), np.arange(m + w, 2 * m + w)]
    pred = np.vander(x[m:m + w], deg + 1).mean(axis=0) @ np.linalg.pinv(np.vander(x[side], deg + 1))
    c = np.zeros(2 * m + w)
    c[m:m + w] = 1.0 / w
    c[side] -= pred
    return c


def burst_candidates(yy: np.ndarray, good: np.ndarray, sig: float, fs: float,
                     alpha: float = ALPHA):
    """Bursts of ``BURST_WIDTHS`` samples whose mean departs from the background interpolated
    across them (:func:`burst_weights`) by more than the Bonferroni bound ``k_b`` for every
    window of every width (``hampel_k(n_windows, alpha)``).

    A burst of ``w`` samples at ``A`` noise SDs each, none of them beyond the single-sample
    bound, gives ``A / |c|`` scales (``|c|`` = 0.74 for four samples between six and six: a
    4-sample burst at 5.5 SDs reaches 7.4 against ``k_b`` = 5.6 for 800 samples). The scale is
    the largest of the noise's (``sig |c|``), the statistic's MAD over the record (noise the
    anti-alias filter coloured) and its local level (the median of ``|T|`` over
    ``BAND_SCALE_S`` either side, the windows that share a sample with the candidate left out,
    over 0.6745): where the structure moves faster than the background's polynomial follows
    (the passage's vibration) the bound rises with it. Returns ``(a, b, z, k_b)`` for each
    window beyond the bound, the largest first and none overlapping another."""
    n = len(yy)
    f = np.where(good, yy, 0.0)
    bad = (~good).astype(float)
    rows = []
    n_tests = 0
    half = int(round(BAND_SCALE_S * fs))
    if not sig > 0:
        return []
    for w in BURST_WIDTHS:
        c = burst_weights(w)
        L = len(c)
        if n < L + 2 * half:
            continue
        T = np.correlate(f, c, mode="valid")                 # T[j]: window starts at j + m
        ok = np.convolve(bad, np.ones(L), mode="valid") < 0.5
        v = T[ok]
        if len(v) < 50:
            continue
        n_tests += len(v)
        s_rec = 1.4826 * float(np.median(np.abs(v - np.median(v))))
        s0 = max(sig * float(np.linalg.norm(c)), s_rec)
        aT = np.where(ok, np.abs(T), np.nan)
        for j in np.flatnonzero(ok & (np.abs(T) > 4.0 * s0)):
            rows.append((w, int(j), float(T[j]), s0, aT, L))
    if not rows:
        return []
    kb = hampel_k(n_tests, alpha)
    found = []
    for w, j, Tj, s0, aT, L in rows:
        lo, hi = max(j - half, 0), min(j + half + 1, len(aT))
        near = np.arange(lo, hi)
        far = aT[near[np.abs(near - j) >= L]]
        far = far[np.isfinite(far)]
        s_loc = float(np.quantile(far, BURST_LOCAL_Q)) / BURST_LOCAL_Z if len(far) >= 10 else 0.0
        z = abs(Tj) / max(s0, s_loc)
        if z > kb:
            a = j + BURST_SIDE
            found.append((z, a, a + w - 1))
    found.sort(reverse=True)
    out = []
    for z, a, b in found:
        if all(b < a1 - 1 or a > b1 + 1 for a1, b1, *_ in out):
            out.append((a, b, z, kb))
    return out


def _burst_level(yy, good, a, b, sig, fs, alpha=ALPHA_SHAPE):
    """Whether samples a..b hold one level on a smooth background: over the burst statistic's
    window (``BURST_SIDE`` samples either side), the quadratic background plus a boxcar over
    a..b fitted by least squares leaves a residual within the chi-square's ``1 - alpha`` point
    of ``N - 4`` degrees of freedom in noise SDs (``sig``), times the ratio of the same sum
    for the quadratic alone over the record's other windows within ``BAND_SCALE_S`` to the
    chi-square's median where that exceeds one (noise coloured by the anti-alias filter, a
    background the quadratic follows less well). The structure's transient (a rise and a decay
    about its peak) holds no level and fails it; a laid burst fails it with probability
    ``alpha``. A jump of the slope alone (an axle over the gauge) must fit worse (below).
    The burst route's counterpart of :func:`_level_pulse`, on the burst statistic's
    own background model."""
    from scipy import stats
    n, m, w = len(yy), BURST_SIDE, b - a + 1
    lo, hi = a - m, b + m + 1
    if lo < 0 or hi > n or not good[lo:hi].all() or not sig > 0:
        return False
    x = np.arange(lo, hi) - 0.5 * (a + b)
    V = np.vander(x, BURST_DEG + 1)
    box = ((np.arange(lo, hi) >= a) & (np.arange(lo, hi) <= b)).astype(float)
    X = np.column_stack([V, box])
    r = yy[lo:hi] - X @ np.linalg.lstsq(X, yy[lo:hi], rcond=None)[0]
    ss = float(r @ r) / sig ** 2
    N = hi - lo
    # a strain record under a moving axle is continuous: its slope jumps where an axle
    # crosses the gauge's section or enters or leaves the span (the influence line's tip and
    # ends); a fault jumps the value. The quadratic with one slope jump anywhere inside the
    # window (half-sample steps) must fit worse than the boxcar by the chi-square's
    # ``1 - KINK_ALPHA`` point of one degree of freedom (a likelihood ratio: the burst
    # statistic's Bonferroni bound already holds the false alarms of noise; this asks only
    # that the data prefer a jump of the value to a jump of the slope)
    ss_kink = np.inf
    for xk in np.arange(x[1], x[-2] + 0.25, 0.5):
        K = np.column_stack([V, np.maximum(x - xk, 0.0)])
        rk = yy[lo:hi] - K @ np.linalg.lstsq(K, yy[lo:hi], rcond=None)[0]
        ss_kink = min(ss_kink, float(rk @ rk) / sig ** 2)
    # the quadratic alone over the other windows of N samples nearby: the calibration
    half = int(round(BAND_SCALE_S * fs))
    P = np.eye(N) - V @ np.linalg.pinv(V)
    R = []
    for i in range(max(lo - half, 0), min(lo + half, n - N) + 1):
        if abs(i - lo) < N or not good[i:i + N].all():
            continue
        q = P @ yy[i:i + N]
        R.append(float(q @ q) / sig ** 2)
    c = 1.0
    if len(R) >= 20:
        c = max(1.0, float(np.median(R)) / float(stats.chi2.median(N - BURST_DEG - 1)))
    return (ss <= c * float(stats.chi2.ppf(1.0 - alpha, N - BURST_DEG - 2))
            and ss_kink - ss > c * float(stats.chi2.ppf(1.0 - KINK_ALPHA, 1)))


def band_filter(fs: float, aa_hz: float):
    """The band test's zero-phase FIR high-pass (cut-off ``BAND_STOP`` times the anti-alias
    corner), or None where the band above it is under ``BAND_MIN`` of the Nyquist band or the
    corner is unknown (e.g. a corner at 0.4 fs leaves no band to test)."""
    from scipy import signal as ss
    if not (np.isfinite(aa_hz) and aa_hz > 0):
        return None
    fc = BAND_STOP * aa_hz
    if fc > (1.0 - BAND_MIN) * 0.5 * fs:
        return None
    return ss.firwin(BAND_TAPS, fc, fs=fs, pass_zero=False, window=("kaiser", 6.0))


def band_z(y: np.ndarray, fs: float, aa_hz: float, full: bool = False):
    """|high-pass output| of a record in its robust scale (MAD of the output), NaN where the
    filter's support reaches a missing or masked sample; None where there is no band to test
    (:func:`band_filter`). Under Gaussian noise the output is Gaussian, so the Bonferroni bound
    of the Hampel test holds for it; a band-limited transient of the structure (e.g. a higher
    mode at 30 Hz behind a 40 Hz filter) stays below it (its output is attenuated ~60 dB)."""
    h = band_filter(fs, aa_hz)
    if h is None or len(y) < 4 * len(h):
        return None
    ok = np.isfinite(y)
    hp = np.convolve(np.where(ok, y, 0.0), h, mode="same")
    bad = np.convolve((~ok).astype(float), np.ones(len(h)), mode="same") > 0.5
    hp[bad] = np.nan
    v = hp[np.isfinite(hp)]
    if len(v) < 100:
        return None
    s = 1.4826 * float(np.median(np.abs(v - np.median(v))))
    if not s > 0:
        return None
    # the local scale: where the band itself carries the structure's response (a local mode
    # above the corner, or one folded into the band by sampling, which the filter attenuates
    # but does not remove) the output oscillates over many samples and its running MAD rises;
    # a spike's output is the filter's kernel, a few samples wide, which leaves it unchanged
    w = max(5, int(round(BAND_SCALE_S * fs)) | 1)
    a = np.abs(np.where(np.isfinite(hp), hp, 0.0))
    loc = 1.4826 * ndimage.median_filter(a, size=w, mode="nearest")
    z = np.abs(hp) / np.maximum(s, loc)
    return (z, hp / s, h) if full else z


def _band_departs(hp_s, h, a, b, k, fs):
    """Whether a step of samples a..b (a boxcar) shows in the band: the band output matched to
    the boxcar's own (its correlation with ``h * boxcar``) beyond ``k`` times its scale, the
    scale the larger of its MAD over the record and its running MAD over ``BAND_SCALE_S``
    (so that the statistic's noise, coloured by the filter, is calibrated on the record)."""
    g = np.convolve(np.ones(b - a + 1), h)
    x = np.where(np.isfinite(hp_s), hp_s, 0.0)
    T = np.correlate(x, g, mode="full")          # T[i + len(g) - 1] = sum_k g[k] x[i + k]
    T = T[len(g) - 1:]                           # T[i]: the boxcar's output starting at i
    # (near a gap the missing outputs count as zero: the statistic loses a little power)
    full = np.convolve(np.isfinite(hp_s).astype(float), np.ones(len(g)))[len(g) - 1:]
    v = T[full > len(g) - 0.5]
    if len(v) < 100:
        return True
    s = 1.4826 * float(np.median(np.abs(v - np.median(v))))
    if not s > 0:
        return True
    i0 = a - len(h) // 2                         # where the boxcar's output starts
    if not 0 <= i0 < len(T):
        return True
    w = max(5, int(round(BAND_SCALE_S * fs)) | 1)
    lo, hi = max(i0 - w // 2, 0), min(i0 + w // 2 + 1, len(T))
    loc = 1.4826 * float(np.nanmedian(np.abs(T[lo:hi])))
    return abs(float(T[i0])) > k * max(s, loc)


def _kernel_alone(hp_s, h, a, b, z_rest=K_BAND_REST):
    """Whether the band output around samples a..b is a spike's alone: the filter's kernel
    at each of the samples a-1..b+1 (amplitudes fitted by least squares to the output, in its
    noise scale ``hp_s``, over the kernel's reach on either side) leaves no residual beyond
    ``z_rest`` scales. A band-limited burst of the structure in the band (many samples
    oscillating) leaves one; noise does with probability under 1e-3 over the ~40 samples."""
    n, m = len(hp_s), len(h) // 2
    lo, hi = max(a - 1 - m, 0), min(b + 2 + m, n)
    idx = np.arange(lo, hi)
    r = hp_s[lo:hi]
    fin = np.isfinite(r)              # near a gap: the samples the band output has
    cols = []
    for j in range(max(a - 1, 0), min(b + 2, n)):
        c = np.zeros(len(idx))
        k = idx - j + m                 # output at i of an impulse at j: h[i - j + m]
        ok = (k >= 0) & (k < len(h))
        c[ok] = h[k[ok]]
        cols.append(c)
    X = np.array(cols).T[fin]
    r = r[fin]
    amp, *_ = np.linalg.lstsq(X, r, rcond=None)
    res = r - X @ amp
    return not bool(np.any(np.abs(res) > z_rest))


def _level_pulse(f, e, zs, good, a, b, fs, alpha=ALPHA_SHAPE):
    """Whether the record ``f`` around samples a..b holds a fault's pulse: one level over
    ``w`` consecutive samples (``b - a + 1 <= w <= MAX_BURST``, placed over a..b) on the
    background elsewhere in the window ``b - MAX_BURST - 1 .. a + MAX_BURST + 1``. The
    background is the running median of ``2 HAMPEL_HALF + 1`` samples with the boxcar's own
    samples left out (so that a large burst does not pull it). The residual of the best such
    boxcar, in the departure's noise SD (``E_SD / E_TAIL_SD`` of the test's scale), is about a
    chi-square of ``m - 1`` degrees of freedom (``m`` good samples in the window) under
    Gaussian noise; the pulse is a fault's unless it exceeds the chi-square's ``1 - alpha``
    point (a laid boxcar spike fails this with probability about ``alpha``), times the ratio
    of the same sum over the record's other windows within ``BAND_SCALE_S`` (``e``: the Hampel
    departure, no boxcar) to the chi-square's median where that exceeds one (the structure's
    motion makes the background's departures correlated, not white). A transient of
    the structure has a peak with shoulders (measured on the benchmark's 200 Hz records behind
    an 80 Hz filter: 3 and 3 scales before a 12-scale peak, 7 after it), which no level fits."""
    from scipy import stats
    n, h = len(f), HAMPEL_HALF
    lo, hi = max(b - MAX_BURST - 1, 0), min(a + MAX_BURST + 2, n)
    idx = np.arange(lo, hi)
    idx = idx[good[idx]]
    if len(idx) < 4:
        return True
    # the departure's noise SD: one value over the window (the test's scale there, its
    # median), so that a large level is not made uneven by the scale's own variation
    sc = float(np.median(zs.scale(idx))) * (E_SD / E_TAIL_SD)
    L = b - a + 1
    best = np.inf
    for w in range(L, max(L, MAX_BURST) + 1):
        for i0 in range(b - w + 1, a + 1):
            inb = (idx >= i0) & (idx < i0 + w)
            if not inb.any():
                continue
            z = np.empty(len(idx))
            for m, i in enumerate(idx):
                j = np.arange(max(i - h, 0), min(i + h + 1, n))
                j = j[good[j] & ((j < i0) | (j >= i0 + w))]
                z[m] = (f[i] - np.median(f[j])) / sc if len(j) else 0.0
            lev = float(z[inb].mean())
            r = float((z[~inb] ** 2).sum() + ((z[inb] - lev) ** 2).sum())
            best = min(best, r)
    # the bound, calibrated on the record around it: where the structure moves the background's
    # departures are larger and correlated over the window (not white noise); the same sum of
    # squares over every other window of ``m`` samples within ``BAND_SCALE_S`` of it (no boxcar
    # fitted) gives its median, and the bound rises by its ratio to the chi-square's median
    m = len(idx)
    dof = m - 1
    half = int(round(BAND_SCALE_S * fs))
    lo2, hi2 = max(a - half, 0), min(b + half + 1, n)
    q = np.where(good[lo2:hi2], e[lo2:hi2] / sc, 0.0) ** 2
    R = np.convolve(q, np.ones(m), mode="valid")          # R[k]: window lo2 + k .. + m - 1
    start = np.arange(lo2, lo2 + len(R))
    away = (start + m <= a - 1) | (start >= b + 2)
    c = 1.0
    if away.sum() >= 20:
        c = max(1.0, float(np.median(R[away])) / float(stats.chi2.median(m)))
    return best <= c * float(stats.chi2.ppf(1.0 - alpha, dof))


def _departs_both_sides(f, good, a, b, thr, m=5):
    """Whether samples a..b depart by more than ``thr`` (times the extrapolation's noise
    factor) from the straight lines fitted to the ``m`` good samples before a and after b."""
    n = len(f)
    worst = 0.0
    sides = []
    for idx in (np.arange(a - m, a), np.arange(b + 1, b + 1 + m)):
        idx = idx[(idx >= 0) & (idx < n)]
        idx = idx[good[idx]]
        if len(idx) < 3:
            sides.append(None)
            continue
        x = idx.astype(float)
        xm = x.mean()
        sxx = float(((x - xm) ** 2).sum())
        slope = float(((x - xm) * (f[idx] - f[idx].mean())).sum()) / sxx
        sides.append((f[idx].mean(), slope, xm, sxx, len(idx)))
    for i in range(a, b + 1):
        dev = []
        for sd in sides:
            if sd is None:
                continue
            mu, slope, xm, sxx, mm = sd
            fac = math.sqrt(1.0 + 1.0 / mm + (i - xm) ** 2 / sxx)
            dev.append(abs(f[i] - (mu + slope * (i - xm))) / fac)
        if dev:
            worst = max(worst, min(dev))
    return worst > thr


class _LocalScale:
    """The spike test's scale at any sample: the larger of the record's noise scale of the
    departure and its running median over ``w`` samples (as a scale), computed where asked."""

    def __init__(self, ae, s_glob, w):
        self.ae, self.s_glob, self.h = ae, max(s_glob, 1e-300), w // 2
        self.pad = np.pad(ae, self.h, mode="edge")

    def scale(self, idx):
        idx = np.asarray(idx)
        win = self.pad[idx[:, None] + np.arange(2 * self.h + 1)[None, :]]
        return np.maximum(self.s_glob, np.median(win, axis=1) * (1.4826 * E_TAIL_MAD))

    def z(self, lo, hi):
        idx = np.arange(lo, hi)
        return self.ae[lo:hi] / self.scale(idx)


def noise_only_range(n: int, fs: float) -> float:
    """Range (in SDs of the 0.1 s average) that noise alone stays within: 2 sqrt(2 ln m),
    m the number of independent 0.1 s blocks."""
    m = max(2.0, n / max(3, round(0.1 * fs)))
    return 2.0 * math.sqrt(2.0 * math.log(m))


def record_faults(records: dict, sensors: list, kinds: dict, fs: dict, alpha: float = ALPHA,
                  aa: dict = None, bursts: bool = True):
    """Record-alone checks of every run.

    ``records``: run id -> (t, Y) with Y (n, n_sensors) in any units, NaN where missing;
    ``sensors``: ids in column order; ``kinds``: id -> kind; ``fs``: run id -> Hz; ``aa``: run
    id -> anti-alias corner in Hz (None or NaN: unknown, no band test); ``bursts``: test the
    smooth channels (every kind but ``accel``) for bursts of two to five samples too.
    Returns (findings, masks, dead) with masks run id -> bool (n, n_sensors) and dead a set of
    (sensor, run) pairs ("*" for every run) to leave out.
    """
    findings, masks = [], {}
    resp = {}
    dead = set()
    for rid, (t, Y) in records.items():
        M = np.zeros(Y.shape, bool)
        aa_r = float("nan") if aa is None else float(aa.get(rid, float("nan")))
        ccs = [check_channel(t, Y[:, j], fs[rid], s, rid, alpha, aa_r,
                             bursts=bursts and kinds[s] != "accel")
               for j, s in enumerate(sensors)]
        for j, s in enumerate(sensors):
            cc = ccs[j]
            # a departure shared by other channels of the kind at the same moment is the
            # structure's (an axle entering the span excites every accelerometer at once): a
            # spike is one channel's
            keep = []
            for f in cc.findings:
                if f.kind == "spike" and kinds[s] == "accel":
                    a0, b0 = f.index
                    lo, hi = max(a0 - 2, 0), min(b0 + 3, len(t))
                    others = [ccs[o].z.z(lo, hi) for o in range(len(sensors))
                              if o != j and kinds[sensors[o]] == kinds[s]
                              and ccs[o].z is not None]
                    zj = float(np.max(cc.z.z(a0, b0 + 1)))
                    k_o = max(K_COINCIDE, SHARE_COINCIDE * zj)
                    if any(float(np.max(z)) >= k_o or float(z @ z) >= max(SS_COINCIDE, 2 * k_o ** 2)
                           for z in others):
                        cc.mask[a0:b0 + 1] = False
                        continue
                keep.append(f)
            findings.extend(keep)
            M[:, j] = cc.mask
            if cc.dead:
                dead.add((s, rid))
            elif np.isfinite(Y[:, j]).sum() >= 10:
                resp[(s, rid)] = (cc.response, noise_only_range(len(t), fs[rid]))
        masks[rid] = M
    # a channel dead in every run it was recorded in: one finding for every run
    for s in sensors:
        had = [r for r in records if np.isfinite(records[r][1][:, sensors.index(s)]).sum() >= 10]
        if len(had) >= 2 and all((s, r) in dead for r in had):
            mine = [f for f in findings if f.kind == "dead" and f.sensor == s]
            findings = [f for f in findings if f not in mine]
            findings.append(Finding("dead", s, "*", None, "excluded",
                                    mine[0].note + f" (every run, {len(had)})"))
            dead = (dead - {(s, r) for r in had}) | {(s, "*")}
    # a channel with nothing but noise in every run while its kind responds
    for s in sensors:
        mine = [(resp[(s, r)], r) for r in records if (s, r) in resp]
        if not mine or any((s, r) in dead for r in records):
            continue
        quiet = all(v <= DEAD_MARGIN * lim for (v, lim), _ in mine)
        if not quiet:
            continue
        peers = [resp[(o, r)][0] / resp[(o, r)][1] for o in sensors if o != s
                 and kinds[o] == kinds[s] for r in records if (o, r) in resp]
        if peers and np.median(peers) > 10 * DEAD_MARGIN:
            worst = max(v / lim for (v, lim), _ in mine)
            findings.append(Finding("dead", s, "*", None, "excluded",
                                    f"noise only in every run (largest response {worst:.1f} "
                                    f"times what noise gives) while the other {kinds[s]} "
                                    "channels respond"))
            dead.add((s, "*"))
            for r in records:
                masks[r][:, sensors.index(s)] = True
    return findings, masks, dead


# ------------------------------------------------------------------------------ against the model
def model_faults(Ys: dict, Ps: dict, sigma: np.ndarray, sensors: list, kinds: list,
                 times: dict = None, skip=()):
    """Polarity, swapped labels and dead channels against the model's prediction.

    ``Ys``, ``Ps``: run id -> (n, n_sensors) zeroed record and prediction (SI, NaN where the
    record is missing or outside the fit window); ``sigma`` per sensor (SI); ``sensors`` ids,
    ``kinds`` per column; ``skip``: sensor ids already left out. Returns findings.
    """
    ns = len(sensors)
    rids = list(Ys)
    A = np.zeros((ns, ns))            # sum_r y_i . p_k  (whitened)
    B = np.zeros(ns)                  # sum_r p_k . p_k on the samples of channel k
    C = np.zeros(ns)                  # sum_r y_i . y_i
    per_run = {}
    w = 1.0 / sigma
    for r in rids:
        Y = Ys[r] * w[None, :]
        P = Ps[r]
        ok = np.isfinite(Y) & np.isfinite(P)
        Yz = np.where(ok, Y, 0.0)
        # cross products: record i with prediction k (weighted by record i's noise)
        Pk = np.where(np.isfinite(P), P, 0.0)
        A += (Yz.T @ Pk) * 1.0
        Pw = np.where(ok, P * w[None, :], 0.0)
        b_r = np.sum(Pw ** 2, axis=0)
        a_r = np.sum(Yz * Pw, axis=0)
        B += b_r
        C += np.sum(Yz ** 2, axis=0)
        per_run[r] = (a_r, b_r, ok.sum(axis=0), np.sum(Yz ** 2, axis=0))
    out = []
    kinds = np.asarray(kinds)
    N = sum(per_run[r][2] for r in rids) if rids else np.zeros(ns)
    with np.errstate(invalid="ignore", divide="ignore"):
        g = np.diag(A) * w / B                       # own gain
        rho = np.diag(A) * w / np.sqrt(B * C)
        # the correlation a record that is its prediction (at any gain) plus its noise
        # reaches: sqrt(signal / (signal + noise)), the signal energy C - N of the whitened
        # record over N samples of unit noise (a noisy accelerometer at 3 noise SDs of rms
        # response reaches 0.95, at 2 only 0.89)
        rho_exp = np.sqrt(np.clip(C - N, 0.0, None) / C)
    # the correlation a polarity or swap must reach: RHO_MIN, or RHO_SHARE of what the
    # channel's noise allows where that is lower
    rho_min = np.minimum(RHO_MIN, RHO_SHARE * rho_exp)
    testable = np.sqrt(B) > SNR_TESTABLE
    skip = set(skip)
    for kind in np.unique(kinds):
        cols = [j for j in range(ns) if kinds[j] == kind and sensors[j] not in skip]
        good = [j for j in cols if testable[j] and np.isfinite(g[j])]
        if len(good) < 3:
            continue
        gk = float(np.median(np.abs([g[j] for j in good])))
        if not gk > 0:
            continue
        # ---- polarity
        flipped = set()
        for j in good:
            if (rho[j] <= -rho_min[j] and rho_exp[j] >= RHO_EXP_MIN
                    and -1.6 <= g[j] / gk <= -0.5 and np.sqrt(B[j]) * gk > SNR_TESTABLE):
                flipped.add(j)
                out.append(Finding("polarity", sensors[j], "*", None, "corrected",
                                   f"reads the negative of its position's prediction "
                                   f"(correlation {rho[j]:.3f}, of {rho_exp[j]:.3f} its noise "
                                   f"allows; gain {g[j] / gk:.2f} times its kind's median): "
                                   "sign reversed"))
        # ---- swaps: each record matches the other's prediction
        pairs = []
        for ii, i in enumerate(good):
            for j in good[ii + 1:]:
                if i in flipped or j in flipped:
                    continue
                # record i on prediction j (weighted by i's noise)
                a_ij = A[i, j] * w[i]
                a_ji = A[j, i] * w[j]
                b_j_i = B[j] * (w[i] / w[j]) ** 2         # p_j whitened by i's noise
                b_i_j = B[i] * (w[j] / w[i]) ** 2
                if a_ij <= 0 or a_ji <= 0:
                    continue
                r_ij = a_ij / math.sqrt(b_j_i * C[i])
                r_ji = a_ji / math.sqrt(b_i_j * C[j])
                s_own_i = C[i] - A[i, i] ** 2 * w[i] ** 2 / B[i] if A[i, i] > 0 else C[i]
                s_own_j = C[j] - A[j, j] ** 2 * w[j] ** 2 / B[j] if A[j, j] > 0 else C[j]
                s_ij = C[i] - a_ij ** 2 / b_j_i
                s_ji = C[j] - a_ji ** 2 / b_i_j
                gi, gj = a_ij / b_j_i / gk, a_ji / b_i_j / gk
                if (r_ij >= rho_min[i] and r_ji >= rho_min[j]
                        and min(rho_exp[i], rho_exp[j]) >= RHO_EXP_MIN
                        and s_own_i - s_ij > DCHI2_MIN
                        and s_own_j - s_ji > DCHI2_MIN and 0.5 <= gi <= 2.0
                        and 0.5 <= gj <= 2.0):
                    pairs.append((s_own_i + s_own_j - s_ij - s_ji, i, j, r_ij, r_ji))
        used = set()
        for d, i, j, r_ij, r_ji in sorted(pairs, reverse=True):
            if i in used or j in used:
                continue
            used.update((i, j))
            out.append(Finding("swapped", f"{sensors[i]},{sensors[j]}", "*", None, "corrected",
                               f"each record matches the other's position (correlations "
                               f"{r_ij:.3f} and {r_ji:.3f}; chi-square lower by {d:.0f}): "
                               "labels exchanged"))
        # ---- dead against the prediction
        for j in cols:
            if j in flipped or j in used:
                continue
            quiet, energies = {}, {}
            for r in rids:
                a_r, b_r, n_r, c_r = per_run[r]
                if n_r[j] < 10 or not b_r[j] > 0:
                    continue
                tstat = a_r[j] / math.sqrt(b_r[j])
                # no response: not correlated with the prediction, and no more energy than
                # noise gives (a record of another shape, e.g. hogging near a restrained
                # bearing, has the energy)
                excess = c_r[j] - n_r[j]
                quiet[r] = (abs(tstat) < T_DEAD
                            and excess < max(6.0 * math.sqrt(2.0 * n_r[j]),
                                             (0.25 * math.sqrt(b_r[j]) * gk) ** 2), tstat)
            if len(quiet) < 1:
                continue
            a_all = sum(per_run[r][0][j] for r in quiet)
            b_all = sum(per_run[r][1][j] for r in quiet)
            if all(q for q, _ in quiet.values()):
                # silent in every run: dead where the kind's gain predicts a large response
                if math.sqrt(b_all) * gk >= DEAD_ALL_SNR and len(quiet) >= 2:
                    out.append(Finding("dead", sensors[j], "*", None, "excluded",
                                       f"no response in any of its {len(quiet)} runs (|t| < "
                                       f"{T_DEAD:g}) where the model predicts "
                                       f"{math.sqrt(b_all) * gk:.0f} noise SDs"))
                continue
            # silent in a run where its own gain, from the other runs, predicts a response
            for r, (q, tstat) in quiet.items():
                if not q:
                    continue
                a_o = a_all - per_run[r][0][j]
                b_o = b_all - per_run[r][1][j]
                if b_o <= 0 or a_o / math.sqrt(b_o) < 2 * T_DEAD:
                    continue                      # its response elsewhere is not established
                g_own = a_o / b_o
                snr = math.sqrt(per_run[r][1][j]) * g_own
                if snr >= SNR_TESTABLE:
                    out.append(Finding("dead", sensors[j], r, None, "excluded",
                                       f"no response (t = {tstat:.1f}) where its own gain in the "
                                       f"other runs predicts {snr:.0f} noise SDs"))
    return out


# ------------------------------------------------------------------------------ acting on runs
def at_model_step(pred: np.ndarray, a0: int, b0: int, sigma: float, fs: float) -> bool:
    """Whether the model's prediction steps within ``STEP_REACH`` samples of samples a0..b0:
    a first difference of at least ``STEP_MIN`` noise SDs and ``K_STEP`` times its running
    median over ``SCALE_WINDOW_S`` (an axle entering or leaving the deck, a wheel over a
    joint: exceptional where the prediction vibrates steadily). There the structure's own
    transient differs from the model's in size, timing and shape (a prediction one sample
    late leaves the step in the residual as one sample: measured on the benchmark's 200 Hz
    accelerometers behind 80 Hz filters, 6-8 noise SDs), so a departure there is the
    structure's, not the recording's. About 1.5 % of an accelerometer's samples in the fit
    window lie near such a step (the 92 ft benchmark bridge), 0.02 % of a strain gauge's."""
    n = len(pred)
    lo, hi = max(a0 - STEP_REACH, 1), min(b0 + STEP_REACH + 1, n)
    if hi <= lo or not sigma > 0:
        return False
    half = max(2, int(round(0.5 * SCALE_WINDOW_S * fs)))
    wl, wh = max(lo - half, 1), min(hi + half, n)
    d = np.abs(np.diff(pred[wl - 1:wh]))                 # d[k]: |pred[wl + k] - pred[wl + k - 1]|
    d = np.where(np.isfinite(d), d, 0.0)
    step = float(np.max(d[lo - wl:hi - wl]))
    return step >= STEP_MIN * sigma and step >= K_STEP * float(np.median(d))


def _explained(y, zero, pred, a0, b0, sigma):
    """Whether the model's prediction explains a spike's departure: the residual's Hampel
    departure at the spike's samples within the Bonferroni threshold of the noise, and (a
    spike of two to five samples) the residual's burst statistic over them within its bound
    (a burst of one level, each sample under the single-sample bound, is not explained by a
    prediction that leaves it in the residual)."""
    lo, hi = max(a0 - 30, 0), min(b0 + 31, len(y))
    R = y[lo:hi] - zero - pred[lo:hi]
    ok = np.isfinite(R)
    if ok.sum() < 2 * HAMPEL_HALF + 1:
        return False
    f = _fill(np.where(ok, R, np.nan))
    e = f - ndimage.median_filter(f, size=2 * HAMPEL_HALF + 1, mode="nearest")
    k = hampel_k(len(y))
    if float(np.max(np.abs(e[a0 - lo:b0 - lo + 1]))) > k * E_TAIL_SD * sigma:
        return False
    # nor a burst: the spike's samples (its mask less one sample either side) as a burst of
    # the residual against the background interpolated across them (:func:`burst_weights`)
    a, b = a0 + 1, b0 - 1
    w = b - a + 1
    if w in BURST_WIDTHS and a - BURST_SIDE >= lo and b + BURST_SIDE < hi:
        c = burst_weights(w)
        seg = R[a - BURST_SIDE - lo:b + BURST_SIDE + 1 - lo]
        if np.isfinite(seg).all():
            kb = hampel_k(len(y) * len(BURST_WIDTHS))
            if abs(float(c @ seg)) > kb * sigma * float(np.linalg.norm(c)):
                return False
    return True


def corrections(findings):
    """(sign flips, swaps, exclusions) from model findings: sets of ids, pairs, (id, run)."""
    flips = {f.sensor for f in findings if f.kind == "polarity"}
    swaps = [tuple(f.sensor.split(",")) for f in findings if f.kind == "swapped"]
    excl = {(f.sensor, f.run) for f in findings if f.kind == "dead"}
    return flips, swaps, excl


def summary_lines(findings: list) -> list[str]:
    """One line per finding, for a text report."""
    out = []
    for f in findings:
        d = f.as_dict() if isinstance(f, Finding) else f
        w = d["window_s"]
        ws = f"{w[0]:.3f}-{w[1]:.3f} s" if w else "whole run"
        out.append(f"{d['kind']:<9} {d['sensor']:<13} run {d['run']:<6} {ws:<19} "
                   f"{d['action']:<9} {d['note']}")
    return out


# ------------------------------------------------------------------------------ on the diagnosis's runs
@dataclass
class QualityState:
    """What the data-quality step found and did to the runs (:class:`~.locate.RunData`)."""
    findings: list = field(default_factory=list)
    masked: dict = field(default_factory=dict)      # run id -> bool (n, n_sensors)
    original: dict = field(default_factory=dict)    # run id -> the record before masking (SI)
    wall_s: float = 0.0

    def report(self) -> list:
        return [f.as_dict() for f in self.findings]


def screen_runs(runs, sensors, alpha: float = ALPHA) -> QualityState:
    """Record-alone checks of the diagnosis's runs; masks and exclusions applied in place
    (``run.Y`` set to NaN there)."""
    import time
    t0 = time.perf_counter()
    ids = [s.id for s in sensors]
    kinds = {s.id: s.kind for s in sensors}
    records = {r.id: (r.t, r.Y) for r in runs}
    findings, masks, _ = record_faults(records, ids, kinds, {r.id: r.fs for r in runs}, alpha,
                                       {r.id: getattr(r, "aa_hz", float("nan")) for r in runs})
    st = QualityState(findings)
    for r in runs:
        M = masks[r.id]
        st.original[r.id] = r.Y.copy()
        st.masked[r.id] = M & np.isfinite(r.Y)
        r.Y[M] = np.nan
    st.wall_s = time.perf_counter() - t0
    return st


def screen_model(runs, sensors, preds: dict, sigma: np.ndarray, st: QualityState) -> list:
    """Checks against the model's prediction (``preds``: run id -> (n, n_sensors) SI, zero
    removed, at each run's arrival); corrections and exclusions applied to the runs in place.
    Returns the new findings (also appended to ``st.findings``)."""
    import time
    t0 = time.perf_counter()
    ids = [s.id for s in sensors]
    kinds = [s.kind for s in sensors]
    Ys, Ps = {}, {}
    for r in runs:
        win = (np.arange(len(r.t)) >= r.fit0)[:, None]
        Y = np.where(win, r.Y - r.zero[None, :], np.nan)
        Ys[r.id] = Y
        Ps[r.id] = np.where(np.isfinite(Y), preds[r.id], np.nan)
    skip = {f.sensor for f in st.findings if f.kind == "dead" and f.run == "*"}
    new = model_faults(Ys, Ps, sigma, ids, kinds, skip=skip)
    flips, swaps, excl = corrections(new)
    # spikes the model explains (a transient of the structure) are restored
    touched = flips | {x for p in swaps for x in p} | {x for x, _ in excl}
    runs_by_id = {r.id: r for r in runs}
    for f in [f for f in st.findings if f.kind == "spike" and f.sensor not in touched]:
        r = runs_by_id[f.run]
        j = ids.index(f.sensor)
        a0, b0 = f.index
        # (before the vehicle arrives the prediction is zero: nothing is explained there; the
        # first axle's entry, at the arrival itself, is)
        if _explained(st.original[r.id][:, j], r.zero[j], preds[r.id][:, j], a0, b0, sigma[j]) \
                or at_model_step(preds[r.id][:, j], a0, b0, sigma[j], r.fs):
            r.Y[a0:b0 + 1, j] = st.original[r.id][a0:b0 + 1, j]
            st.masked[r.id][a0:b0 + 1, j] = False
            st.findings.remove(f)
    for r in runs:
        keep = [r.Y, st.original.get(r.id), st.masked.get(r.id)]
        for A in keep:
            if A is None:
                continue
            for s in flips:
                j = ids.index(s)
                A[:, j] = -A[:, j] if A.dtype != bool else A[:, j]
            for a, b in swaps:
                i, j = ids.index(a), ids.index(b)
                A[:, [i, j]] = A[:, [j, i]]
        for s, rid in excl:
            if rid in ("*", r.id):
                r.Y[:, ids.index(s)] = np.nan
    # spikes against the prediction: where the structure moves fast the record's own scale
    # rises and hides a spike (an accelerometer at 100 Hz during the passage); the residual
    # from the prediction does not move with the structure
    res = residual_spikes(runs, ids, kinds, preds, st.findings)
    for f in res:
        r = runs_by_id[f.run]
        a0, b0 = f.index
        j = ids.index(f.sensor)
        st.masked[r.id][a0:b0 + 1, j] |= np.isfinite(r.Y[a0:b0 + 1, j])
        r.Y[a0:b0 + 1, j] = np.nan
    new = new + res
    st.findings.extend(new)
    st.wall_s += time.perf_counter() - t0
    return new


def residual_spikes(runs, ids, kinds, preds, known=(), alpha: float = ALPHA) -> list:
    """Spikes of the residual ``record - zero - prediction`` over each run's fit window: the
    record-alone spike test (:func:`record_faults`: Hampel bound, lines either side, band
    test, departures shared by accelerometers) on the residual, which keeps the record's
    noise but not the structure's motion, on the runs with no band above the anti-alias corner
    (:func:`band_filter`). Spikes already found on the record are left out, and so are
    departures the record's own test reached and judged the structure's."""
    kd = dict(zip(ids, kinds))
    have = {(f.sensor, f.run) for f in known if f.kind in ("dead",)}
    seen = [f for f in known if f.index is not None]
    out = []
    for r in runs:
        if band_filter(r.fs, getattr(r, "aa_hz", float("nan"))) is not None:
            # a band above the corner: the record's band test already ignores the structure's
            # motion, and the prediction's own content there (a grillage's sharp axle entry
            # the acquisition's filter smooths differently) would pass into the residual's
            continue
        win = (np.arange(len(r.t)) >= r.fit0)[:, None]
        R = np.where(win, r.Y - r.zero[None, :] - preds[r.id], np.nan)
        found, _, _ = record_faults({r.id: (r.t, R)}, ids, kd, {r.id: r.fs}, alpha,
                                    {r.id: getattr(r, "aa_hz", float("nan"))}, bursts=False)
        for f in found:
            if f.kind != "spike" or (f.sensor, r.id) in have or (f.sensor, "*") in have:
                continue
            a0, b0 = f.index
            if any(g.sensor == f.sensor and g.run == r.id and g.index[0] <= b0
                   and g.index[1] >= a0 for g in seen):
                continue
            # the residual only lifts what the record's local scale hid: where the record's
            # own departure reached the bound and its shape tests (lines either side, the
            # band, departures shared) gave it to the structure, that verdict stands (a
            # prediction a fraction of a sample early leaves a pulse's edge in the residual)
            j = ids.index(f.sensor)
            if at_model_step(preds[r.id][:, j], a0, b0, noise_sd(r.Y[:, j]), r.fs):
                continue            # the model's transient, not the record's
            cc = check_channel(r.t, r.Y[:, j], r.fs, f.sensor, r.id, alpha,
                               getattr(r, "aa_hz", float("nan")))
            if cc.z is None:
                continue
            k = hampel_k(int(np.isfinite(r.Y[:, j]).sum()), alpha)
            if float(np.max(cc.z.z(a0, b0 + 1))) >= k:
                continue
            f.note = f.note.replace("off the running median", "off the residual's running "
                                    "median (record minus the model's prediction)")
            out.append(f)
    return out


class _PlainRun:
    """A run's record for the record checks alone (no model)."""

    def __init__(self, rid, t, Y, fs, aa_hz=float("nan")):
        self.id, self.t, self.Y, self.fs, self.aa_hz = rid, t, Y, float(fs), float(aa_hz)


def check_recordings(rec) -> QualityState:
    """The record checks of a loaded recordings folder (no model; ``grillage check`` without
    ``--bridge``). Values in SI, as the diagnosis has them."""
    import time
    import warnings
    from ..files.recordings import KINDS as UNIT_KINDS
    sens = list(rec.sensors.values())
    runs = []
    for rid in rec.runs:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            df = rec.record(rid)
        Y = np.full((len(df), len(sens)), np.nan)
        for j, s in enumerate(sens):
            if s.id in df.columns:
                Y[:, j] = df[s.id].to_numpy(float) * UNIT_KINDS[s.kind][s.units]
        runs.append(_PlainRun(rid, df["time_s"].to_numpy(float), Y, rec.runs[rid].fs_hz,
                              rec.runs[rid].antialias_hz))
    t0 = time.perf_counter()
    st = screen_runs(runs, sens)
    st.timing = {"record_s": time.perf_counter() - t0}
    return st
