"""The error model's algebra (grillage_lib/diagnosis/budget.py) against dense linear algebra
and an empirical variance, on small synthetic records.

* the dynamic data's quadratic form with shared nuisances (Woodbury) equals ``d^T (V + G
  G^T)^-1 d`` by a dense solve;
* the quasi-static part of ``_quad_form`` (exponential kernel by its tridiagonal inverse per
  run, the common scale by Sherman-Morrison over the runs) equals ``r^T C^-1 r`` with the
  covariance written out densely, the noise, the per-crossing discrepancy around the
  cross-section's largest response and the common scale;
* the noise share in the dynamic band equals the variance of white noise passed through the
  band (the two zero-phase low-passes subtracted), measured on the noise itself.

Tolerances: 1e-8 relative for the algebra (double precision, condition numbers below 1e6);
5 % for the band share (a 40,000-sample record: the variance's relative SE is about
sqrt(2 / n_eff) = 1.6 % with n_eff the band's 8,000 independent samples, and Welch's leakage
near the band edges).
"""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.linalg import block_diag

from grillage_lib.diagnosis import budget as BG
from grillage_lib.diagnosis.locate import lowpass


def test_shared_nuisances_match_a_dense_solve():
    rng = np.random.default_rng(3)
    n, ns = 12, 3
    d = rng.normal(size=n)
    v = rng.uniform(0.5, 2.0, n)
    g = rng.normal(size=n)
    j = rng.integers(0, ns, n)
    h = rng.uniform(0.1, 1.0, n)
    G = np.zeros((n, 1 + ns))
    G[:, 0] = g
    G[np.arange(n), 1 + j] = h
    dense = float(d @ np.linalg.solve(np.diag(v) + G @ G.T, d))
    got = BG._shared(list(zip(d, v, g, j, h)), ns)
    assert math.isclose(got, dense, rel_tol=1e-10)
    # and with no shared nuisance it is the plain sum
    assert math.isclose(BG._shared(list(zip(d, v, 0 * g, j, 0 * h)), ns),
                        float(np.sum(d * d / v)), rel_tol=1e-12)


def test_profiled_nuisance_is_the_marginal_form_where_it_is_linear():
    """A nuisance given by its models (budget.EnergyProfile, minimised over z with the prior
    cost z^2) is, where each datum's change is linear in it, the same quadratic form as the
    nuisance marginalised by Woodbury (``min_z [(d - g z)^T C^-1 (d - g z) + z^2] = d^T (C +
    g g^T)^-1 d``): equal to the dense grid's resolution (step 0.05: an error of at most
    ``(1 + g^T C^-1 g) 0.025^2``, 2e-3 relative here). Where the change is not linear (a datum
    met only at 1.5 SD, its secant over +-1 SD zero) the profile finds it, at its cost 1.5^2,
    and the secant does not."""
    rng = np.random.default_rng(5)
    n, ns = 12, 3
    v = rng.uniform(0.5, 2.0, n)
    g = rng.normal(size=n)
    gt = 0.4 * rng.normal(size=n)
    d = rng.normal(size=n) + 0.8 * gt
    j = rng.integers(0, ns, n)
    h = rng.uniform(0.1, 1.0, n)
    z = np.asarray(BG.PROFILE_Z)
    lin = BG._shared([(di, vi, [gi, gti], ji, hi) for di, vi, gi, gti, ji, hi
                      in zip(d, v, g, gt, j, h)], ns)
    prof = BG._shared([(di, vi, [gi], ji, hi, gti * z) for di, vi, gi, gti, ji, hi
                       in zip(d, v, g, gt, j, h)], ns)
    assert prof == pytest.approx(lin, rel=2e-3)
    assert prof >= lin * (1 - 1e-12)
    # a datum met only at 1.5 SD: no change up to 1 SD, then 2 d1 per SD (its secant over
    # +-1 SD is zero)
    d1, v1 = 3.0, 0.01
    pz = np.array([0.0, 0.0, 0.0, 0.0, 2 * d1])
    assert BG._shared([(d1, v1, [0.0], 0, 0.0, pz)], 1) == pytest.approx(1.5 ** 2, abs=0.02)
    secant = 0.5 * (pz[3] - pz[1])
    assert BG._shared([(d1, v1, [secant], 0, 0.0)], 1) == pytest.approx(d1 ** 2 / v1)


def _synthetic(n_runs=2, n=240, fs=50.0):
    """Two strain sensors of one cross-section (same x and height) and one elsewhere, in
    ``n_runs`` runs: an influence-line-like prediction, a record with noise and a shape error."""
    rng = np.random.default_rng(11)
    sensors = [SimpleNamespace(id=f"S{k}", kind="strain", x_m=x, z_m=0.0)
               for k, x in enumerate((10.0, 10.5, 3.0))]
    t = np.arange(n) / fs
    runs, preds, resid = [], {}, {}
    for i in range(n_runs):
        bump = np.exp(-0.5 * ((t - 2.4 - 0.2 * i) / 0.6) ** 2)
        P = np.column_stack([1.0 * bump, 0.3 * bump, 0.5 * bump ** 2])
        Y = P * (1 + 0.03 * rng.normal(size=3)) + 0.01 * rng.normal(size=P.shape)
        r = SimpleNamespace(id=f"r{i}", t=t, Y=Y, zero=np.zeros(3), fit0=0, fs=fs,
                            arrival=0.5, t_cross=4.0)
        runs.append(r)
        preds[r.id] = P
        resid[r.id] = Y - P
    noise = SimpleNamespace(sigma=np.full(3, 0.01), tau=np.ones(3), qs_fraction=np.full(3, 0.2))
    prob = SimpleNamespace(ctx=SimpleNamespace(sensors=sensors), noise=noise)
    bud = BG.Budget(sensors, np.zeros(3), np.array([0.05, 0.05, 0.05]), 0.0, 0.03,
                    band_hz=(0.25 * fs * 0.05, 0.4 * fs), band_noise=np.full(3, 0.5),
                    section=BG.sections(sensors, span_m=20.0))
    return prob, runs, preds, resid, bud


def _dense_run_covariance(prob, bud, r, P, j):
    """Sensor ``j``'s quasi-static covariance in run ``r`` written out densely: the noise and
    the per-crossing discrepancy around the cross-section's largest response with the
    exponential kernel, ``l = t_cross / 2``."""
    f_qs = bud.band_hz[0]
    S = np.abs(lowpass(P, f_qs, r.fs))[:, bud.section[j]].max(axis=1)
    tt = np.arange(len(S)) / r.fs
    K = np.exp(-np.abs(tt[:, None] - tt[None, :]) / (0.5 * r.t_cross))
    b = bud.relative[j]
    return (prob.noise.sigma[j] ** 2 * prob.noise.tau[j] * np.eye(len(S))
            + (b * S)[:, None] * K * (b * S)[None, :])


def test_quasi_static_quadratic_form_matches_the_dense_covariance():
    prob, runs, preds, resid, bud = _synthetic()
    parts = {}
    BG._quad_form(prob, runs, preds, resid, bud, f1_hz=1.0, parts=parts)
    f_qs = bud.band_hz[0]
    assert [list(s) for s in bud.section] == [[0, 1], [0, 1], [2]]
    for j, s in enumerate(prob.ctx.sensors):
        rs, Ps, blocks = [], [], []
        for r in runs:
            rs.append(lowpass(resid[r.id][:, j], f_qs, r.fs))
            Ps.append(lowpass(preds[r.id][:, j], f_qs, r.fs))
            blocks.append(_dense_run_covariance(prob, bud, r, preds[r.id], j))
        C = block_diag(*blocks)
        p = np.concatenate(Ps)
        C += bud.relative[j] ** 2 * np.outer(p, p)
        rr = np.concatenate(rs)
        dense = float(rr @ np.linalg.solve(C, rr))
        assert math.isclose(parts[(s.id, "quasi_static")], dense, rel_tol=1e-8), (s.id, dense)


def test_band_noise_share_is_the_variance_white_noise_keeps_in_the_band():
    fs, n = 200.0, 40000
    rng = np.random.default_rng(5)
    x = rng.normal(size=(n, 1))
    band = (1.5, 21.0)
    r = SimpleNamespace(Y=x, pre_n=n, zero=np.zeros(1), fs=fs)
    share = BG.band_noise_fraction([r], band)[0]
    xb = lowpass(x[:, 0], band[1], fs) - lowpass(x[:, 0], band[0], fs)
    empirical = float(np.var(xb[500:-500]) / np.var(x))
    assert abs(share / empirical - 1) < 0.05, (share, empirical)


def test_a_sensor_outside_under_both_models_carries_no_evidence():
    """A mechanism's evidence beyond the budget leaves out a sensor outside the budget under
    both models (its misfit is physics neither holds): with the third sensor's record twenty
    times both models' prediction (outside under both, checked), the evidence is the one the
    other two sensors give alone, to rounding; the same sensor inside under the model with the
    mechanism (its record as the others', the model without it 30 % high there) does count, so
    a stub that drops it always fails."""
    prob, runs, preds, _, bud = _synthetic()
    without = {k: v * np.array([1.08, 1.0, 1.05]) for k, v in preds.items()}
    for r in runs:
        r.Y[:, 2] = 20 * preds[r.id][:, 2] + 0.01 * np.random.default_rng(2).normal(size=len(r.t))
    for pp in (preds, without):
        assert BG.judge(prob, runs, pp, bud, 1.0)["S2"]["outside"]
    ev = BG.evidence_beyond_budget(prob, runs, preds, without, bud, 1.0)

    keep = [0, 1]
    prob2 = SimpleNamespace(ctx=SimpleNamespace(sensors=prob.ctx.sensors[:2]),
                            noise=SimpleNamespace(**{k: getattr(prob.noise, k)[keep] for k in
                                                     ("sigma", "tau", "qs_fraction")}))
    runs2 = [SimpleNamespace(**dict(vars(r), Y=r.Y[:, keep], zero=r.zero[keep])) for r in runs]
    bud2 = BG.Budget(prob2.ctx.sensors, bud.discretisation[keep], bud.idealisation[keep], 0.0,
                     0.03, band_hz=bud.band_hz, band_noise=bud.band_noise[keep],
                     section=BG.sections(prob2.ctx.sensors, span_m=20.0))
    ev2 = BG.evidence_beyond_budget(prob2, runs2, {k: v[:, keep] for k, v in preds.items()},
                                    {k: v[:, keep] for k, v in without.items()}, bud2, 1.0)
    assert ev == pytest.approx(ev2, rel=1e-9, abs=1e-9)

    prob3, runs3, preds3, _, bud3 = _synthetic()
    without3 = {k: v * np.array([1.08, 1.0, 1.3]) for k, v in preds3.items()}
    assert not BG.judge(prob3, runs3, preds3, bud3, 1.0)["S2"]["outside"]
    ev3 = BG.evidence_beyond_budget(prob3, runs3, preds3, without3, bud3, 1.0)
    ev3_two = BG.evidence_beyond_budget(prob2, [SimpleNamespace(**dict(vars(r), Y=r.Y[:, keep],
                                                                       zero=r.zero[keep]))
                                                for r in runs3],
                                        {k: v[:, keep] for k, v in preds3.items()},
                                        {k: v[:, keep] for k, v in without3.items()}, bud2, 1.0)
    assert abs(ev3 - ev3_two) > 1.0


def test_a_prior_based_mechanisms_own_share_is_allowed_in_the_dynamic_band():
    """budget.judge's ``prior``: a mechanism resting on priors (a quarter-vehicle, a joint's
    shape) is trusted to a share ``eps`` of its own effect, so each dynamic-band energy datum
    gains ``(eps (E_model - E_without))^2`` of variance. At an accelerometer whose record holds
    a 5 Hz vibration on the span (and noise; no slow part, as a bridge's acceleration has no
    trend), a model whose bounce (absent without the mechanism) holds half the record's band
    energy is outside the budget there (Q 41 against an expected 6.3: three runs' energies and
    trends); allowed its own effect it is inside (Q 25). With no effect to allow (the model
    without the mechanism the model itself) the test is unchanged, to rounding, so a stub that
    widens every datum fails, as one that ignores the share does."""
    prob, runs, preds, _, bud = _synthetic(n_runs=3, n=400)
    prob.ctx.sensors[2] = SimpleNamespace(id="S2", kind="accel", x_m=3.0, z_m=0.0)
    with_bounce, without = {}, {}
    rng = np.random.default_rng(4)
    for r in runs:
        on = (r.t > r.arrival) & (r.t < r.arrival + r.t_cross)
        osc = np.where(on, np.sin(2 * np.pi * 5.0 * r.t), 0.0)
        # an accelerometer's record and model: the vibration, no slow part (no trend)
        r.Y[:, 2] = 0.01 * rng.normal(size=len(r.t)) + 0.5 * osc
        without[r.id] = preds[r.id].copy()
        without[r.id][:, 2] = 0.0
        p = without[r.id].copy()
        p[:, 2] = math.sqrt(0.5) * 0.5 * osc
        with_bounce[r.id] = p
    plain = BG.judge(prob, runs, with_bounce, bud, 1.0)
    allowed = BG.judge(prob, runs, with_bounce, bud, 1.0, prior=(without, 1.0))
    assert plain["S2"]["outside"] and not allowed["S2"]["outside"], (plain["S2"], allowed["S2"])
    same = BG.judge(prob, runs, with_bounce, bud, 1.0, prior=(with_bounce, 0.5))
    for sid in plain:
        assert same[sid]["Q"] == pytest.approx(plain[sid]["Q"], rel=1e-12)
        assert same[sid]["outside"] == plain[sid]["outside"]


def test_an_accelerometers_trend_is_a_datum_and_its_zero_is_not():
    """An accelerometer's slow datum is its residual's linear trend on the fit window
    (budget._split: a bridge at rest before and after has no acceleration trend, so a trend is
    the gauge's zero drifting). A drift of 0.005 units/s (1.6 noise SD over the record, a
    trend coefficient of 11 of its SDs) puts it outside the budget and gives the model that
    holds the drift evidence beyond 50; a constant added to the record (an error of its zero,
    orthogonal to the centred trend and outside the dynamic band) changes neither, to
    rounding, so a stub that reads the mean, or no slow datum, fails."""
    prob, runs, preds, _, bud = _synthetic(n_runs=3, n=240)
    prob.ctx.sensors[2] = SimpleNamespace(id="S2", kind="accel", x_m=3.0, z_m=0.0)
    rng = np.random.default_rng(8)
    for r in runs:
        r.Y[:, 2] = preds[r.id][:, 2] + 0.01 * rng.normal(size=len(r.t))
    base = BG.judge(prob, runs, preds, bud, 1.0)["S2"]
    assert not base["outside"]
    keep = {r.id: r.Y.copy() for r in runs}
    for r in runs:
        r.Y[:, 2] += 0.3
    shifted = BG.judge(prob, runs, preds, bud, 1.0)["S2"]
    assert shifted["Q"] == pytest.approx(base["Q"], rel=1e-6)
    drift = 0.005
    with_drift = {}
    for r in runs:
        r.Y = keep[r.id].copy()
        r.Y[:, 2] += drift * r.t
        p = preds[r.id].copy()
        p[:, 2] += drift * (r.t - r.t.mean())
        with_drift[r.id] = p
    assert BG.judge(prob, runs, preds, bud, 1.0)["S2"]["outside"]
    assert not BG.judge(prob, runs, with_drift, bud, 1.0)["S2"]["outside"]
    assert BG.evidence_beyond_budget(prob, runs, with_drift, preds, bud, 1.0) > 50


def test_mirrored_sensors_share_their_scale_as_a_dense_covariance_says():
    """With sensors 0 and 2 a mirror group (budget.mirror), the quasi-static quadratic form
    over the two equals ``r^T C^-1 r`` with the covariance written out densely: each sensor's
    noise and per-crossing discrepancy, and scales common to every run of SD ``b_j`` whose
    correlation between the mirrors is ``sqrt(rho_0 rho_2)``, ``rho_j = 1 - (MIRROR_ASYMMETRY
    / b_j)^2`` (1e-8 relative). Over six runs, the record scaled 10 % on one mirror only is
    more than twice as far from the model (quasi-static form 8.4 against 2.5) under the mirror
    group as without it (a gain shows as a difference of mirrors), and scaled 10 % on both it
    is nearer (2.5 against 4.5: the shared scale absorbs it)."""
    prob, runs, preds, resid, bud = _synthetic()
    bud.discretisation = np.array([0.01, 0.0, 0.02])
    bud.mirror = [np.array([0, 2]), np.array([1])]
    rho = bud.mirror_rho()
    assert rho[1] == 0 and 0 < rho[0] < 1
    parts = {}
    BG._quad_form(prob, runs, preds, resid, bud, f1_hz=1.0, parts=parts)
    f_qs = bud.band_hz[0]
    b = bud.relative
    rs, cols, blocks = [], {0: [], 2: []}, []
    for j in (0, 2):
        for r in runs:
            Pl = lowpass(preds[r.id][:, j], f_qs, r.fs)
            blocks.append(_dense_run_covariance(prob, bud, r, preds[r.id], j))
            rs.append(lowpass(resid[r.id][:, j], f_qs, r.fs))
            for k in (0, 2):
                cols[k].append(Pl if k == j else np.zeros_like(Pl))
    C = block_diag(*blocks)
    p0, p2 = (np.concatenate(cols[k]) for k in (0, 2))
    c02 = math.sqrt(rho[0] * rho[2])
    C += (b[0] ** 2 * np.outer(p0, p0) + b[2] ** 2 * np.outer(p2, p2)
          + b[0] * b[2] * c02 * (np.outer(p0, p2) + np.outer(p2, p0)))
    rr = np.concatenate(rs)
    dense = float(rr @ np.linalg.solve(C, rr))
    got = parts[("S0", "quasi_static")] + parts[("S2", "quasi_static")]
    assert math.isclose(got, dense, rel_tol=1e-8), (got, dense)

    prob, runs, preds, resid, bud = _synthetic(n_runs=6)
    bud.discretisation = np.array([0.01, 0.0, 0.02])

    def form(scale, mirror):
        """The two mirrors' quasi-static form of a record that is the model scaled."""
        bud.mirror = mirror
        res = {k: preds[k] * scale - preds[k] for k in preds}
        parts = {}
        BG._quad_form(prob, runs, preds, res, bud, f1_hz=1.0, parts=parts)
        return parts[("S0", "quasi_static")] + parts[("S2", "quasi_static")]
    alone = [np.array([0]), np.array([1]), np.array([2])]
    pair = [np.array([0, 2]), np.array([1])]
    one = np.array([1.10, 1.0, 1.0])
    both = np.array([1.10, 1.0, 1.10])
    assert form(one, pair) > form(one, alone) * 2
    assert form(both, pair) < form(both, alone)


def test_mirror_groups_follow_the_bridges_symmetry():
    """budget.mirror_groups on the 45 ft independent bridge (four equal girders, square): the
    midspan gauges of the fascia pair and of the interior pair are mirrors, a quarter-point
    gauge is the mirror of the three-quarter one on the other interior girder, and an
    accelerometer has none. With one fascia girder's inertia changed by 5 % the bridge has no
    transverse symmetry and only the along-span mirror (quarter <-> three-quarter on one
    girder) is left; on a skew only the half-turn is a symmetry."""
    from pathlib import Path

    from grillage_lib.diagnosis.forward import SensorSpec
    from grillage_lib.files.bridge_file import bridge_from_dict, read_toml
    path = Path(__file__).resolve().parents[1] / "data" / "independent_truth" / "ind_045ft.toml"
    b = bridge_from_dict(read_toml(path), file=str(path))
    y = b.girder_y_m
    L = b.span_m
    n = len(y)

    def spec(i, kind, k, x):
        return SensorSpec(f"S{i}", kind, k, x, float(y[k]), 0.0, 1.0, "")
    sensors = [spec(0, "strain", 0, L / 2), spec(1, "strain", n - 1, L / 2),
               spec(2, "strain", 1, L / 2), spec(3, "strain", n - 2, L / 2),
               spec(4, "strain", 1, L / 4), spec(5, "strain", n - 2, 3 * L / 4),
               spec(6, "accel", 1, L / 2), spec(7, "accel", n - 2, L / 2)]

    def pairs(bridge):
        return sorted(tuple(int(j) for j in g) for g in BG.mirror_groups(bridge, sensors)
                      if len(g) > 1)
    assert BG.bridge_symmetries(b)[0] == [(False, True), (True, False), (True, True)]
    assert pairs(b) == [(0, 1), (2, 3), (4, 5)]
    g0 = b.girders[0]
    b2 = b.with_girder(0, I_m4=g0.I_m4 * 1.05)
    assert BG.bridge_symmetries(b2)[0] == [(True, False)]
    assert pairs(b2) == []
    sensors.append(spec(8, "strain", 1, 3 * L / 4))
    assert pairs(b2) == [(4, 8)]
    b3 = b.replace(skew_rad=math.radians(20.0))
    assert BG.bridge_symmetries(b3)[0] == [(True, True)]
    assert pairs(b3) == [(0, 1), (2, 3), (4, 5)]


def test_mirror_contrast_is_chi_square_under_the_budget_and_finds_one_gain():
    """budget.mirror_contrasts: records drawn from the error model itself (noise, each
    crossing's discrepancy around the section's largest response with the exponential kernel,
    and scales common to every run shared by the mirrors but for MIRROR_ASYMMETRY) give a
    contrast whose mean over 300 draws is its one degree of freedom (0.7-1.3: the mean of 300
    chi-square(1) has an SD of 0.08; the per-crossing share enters through a Riemann sum of the
    kernel, exact to the sampling), so its variance is neither too small (a false gain on every
    null) nor too large. A 15 % gain on one mirror, inside the budget on the sensor's own scale
    (judge without the group: p 0.002 against the family's 3e-4), puts that sensor outside
    through its group's contrast (a test of its own, the family split over three sensors and
    one group), and the model with the gain is inside."""
    prob, runs, preds, _, bud = _synthetic(n_runs=6, n=240)
    bud.mirror = [np.array([0, 2]), np.array([1])]
    rho = bud.mirror_rho()
    b = bud.relative
    f_qs = bud.band_hz[0]
    rng = np.random.default_rng(21)
    sig = prob.noise.sigma
    qs = []
    chol = {}
    for _ in range(300):
        z_g, z0, z2 = rng.normal(size=3)
        scale = {0: b[0] * (math.sqrt(rho[0]) * z_g + math.sqrt(1 - rho[0]) * z0),
                 2: b[2] * (math.sqrt(rho[2]) * z_g + math.sqrt(1 - rho[2]) * z2)}
        for r in runs:
            P = preds[r.id]
            Y = P.copy()
            for j in (0, 2):
                S = np.abs(lowpass(P, f_qs, r.fs))[:, bud.section[j]].max(axis=1)
                if r.id not in chol:
                    tt = np.arange(len(r.t)) / r.fs
                    K = np.exp(-np.abs(tt[:, None] - tt[None, :]) / (0.5 * r.t_cross))
                    chol[r.id] = np.linalg.cholesky(K + 1e-10 * np.eye(len(tt)))
                pc = b[j] * S * (chol[r.id] @ rng.normal(size=len(r.t)))
                Y[:, j] = P[:, j] * (1 + scale[j]) + pc + sig[j] * rng.normal(size=len(r.t))
            r.Y = Y
        num, den, pcs = np.zeros(3), np.zeros(3), np.zeros(3)
        for r in runs:
            for j in (0, 2):
                m, Pl, Rl = BG._split(prob, r, preds[r.id][:, j], r.Y[:, j] - preds[r.id][:, j],
                                      j, "strain", bud.band_hz)[:3]
                w = 1.0 / sig[j] ** 2
                S = np.abs(lowpass(preds[r.id], f_qs, r.fs))[:, bud.section[j]].max(axis=1)
                num[j] += float(Pl @ Rl) * w
                den[j] += float(Pl @ Pl) * w
                pcs[j] += b[j] ** 2 * BG._kernel_sum(w * Pl * S, 1 / r.fs, r.t_cross)
        (g, q), = BG.mirror_contrasts(bud, num, den, pcs)
        qs.append(q)
    assert 0.7 < float(np.mean(qs)) < 1.3, np.mean(qs)

    gain = np.array([1.15, 1.0, 1.0])
    for r in runs:
        P = preds[r.id]
        r.Y = P * gain + sig * rng.normal(size=P.shape)
    bud.mirror = None
    alone = BG.judge(prob, runs, preds, bud, 1.0)
    bud.mirror = [np.array([0, 2]), np.array([1])]
    pair = BG.judge(prob, runs, preds, bud, 1.0)
    assert not alone["S0"]["outside"] and pair["S0"]["outside"], (alone["S0"], pair["S0"])
    assert pair["S0"]["mirror_p"] < 1e-3 / 4 < alone["S0"]["p"]
    fitted = BG.judge(prob, runs, {k: v * gain for k, v in preds.items()}, bud, 1.0)
    assert not any(v["outside"] for v in fitted.values()), fitted


def test_profile_minimum_is_the_nuisance_profiled_at_its_prior_cost():
    """budget.profile_minimum: for ``v(z) = a (z - z0)^2 + c`` given at PROFILE_Z the minimum
    of ``v + z^2`` is ``c + a z0^2 / (1 + a)`` at ``z = a z0 / (1 + a)`` (to the dense grid's
    resolution, 0.05: at most ``(1 + a) 0.025^2``); where that lies beyond the profile's two
    SDs the minimum is at the edge, ``v(2) + 4``."""
    z = np.asarray(BG.PROFILE_Z)
    for a, z0, c in ((3.0, 1.2, 5.0), (0.5, -0.8, -2.0), (10.0, 0.3, 0.0)):
        got = BG.profile_minimum(a * (z - z0) ** 2 + c)
        assert got == pytest.approx(c + a * z0 ** 2 / (1 + a), abs=(1 + a) * 0.025 ** 2 + 1e-9)
    a, z0 = 40.0, 5.0
    assert BG.profile_minimum(a * (z - z0) ** 2) == pytest.approx(a * 9.0 + 4.0, rel=1e-9)


def test_reweighted_scale_is_unbiased_where_the_covariance_grows_with_the_signal():
    """An effect linear in its scale, ``y_i = a s_i (1 + b z_i) + sigma e_i``, under a form whose
    covariance grows with the signal, ``sigma^2 + (b a_c s_i)^2``. Iteratively reweighted
    (the covariance held about each estimate) the scale is unbiased and its curvature gives
    its spread; minimising with the covariance moved with every trial scale favours a larger
    one, by about ``b^2`` where the discrepancy dominates (the minimum of ``sum (u_i / a - 1)^2``
    is ``sum u^2 / sum u``). 400 draws; the bounds are five standard errors."""
    from scipy.optimize import minimize_scalar
    rng = np.random.default_rng(12)
    s = np.linspace(0.2, 1.0, 60)
    a_true, b, sig = 0.7, 0.3, 0.02
    irls, moved, sd_pred = [], [], []
    for _ in range(400):
        y = a_true * s * (1 + b * rng.standard_normal(s.size)) + sig * rng.standard_normal(s.size)

        def form(a, a_c):
            return float(np.sum((y - a * s) ** 2 / (sig ** 2 + (b * a_c * s) ** 2)))

        a, curv = BG.reweighted_scale(form)
        irls.append(a)
        sd_pred.append(math.sqrt(2.0 / curv))
        moved.append(float(minimize_scalar(lambda v: form(v, v), bounds=(0.05, 3.0),
                                           method="bounded").x))
    irls, moved = np.array(irls), np.array(moved)
    se = irls.std() / math.sqrt(irls.size)
    assert abs(irls.mean() - a_true) < 5 * se
    assert moved.mean() - a_true > 0.5 * b ** 2 * a_true          # biased up, by ~ b^2 a
    assert abs(np.mean(sd_pred) / irls.std() - 1) < 0.15
    # the effect absent: the minimum at the bound, no scale returned
    assert BG.reweighted_scale(lambda a, a_c: (a - 0.0) ** 2 / (1 + a_c ** 2)) == (None, None)


def _scale_records(rng, s_true, n_sensors=9, n_runs=6, n=240, fs=50.0, gain=None):
    """Strain records drawn from the error model at ``s_true`` times the 5 % allowance:
    nine sensors each a cross-section of its own, six runs; each sensor's scale common to
    every run, each crossing's discrepancy (exponential kernel, ``l = t_cross / 2``) and
    white noise. ``gain``: per sensor factors on the record (a few sensors' own physics)."""
    sensors = [SimpleNamespace(id=f"S{k}", kind="strain", x_m=5.0 + 10.0 * k, z_m=0.0)
               for k in range(n_sensors)]
    t = np.arange(n) / fs
    f_qs = 0.25 * fs * 0.05
    # the white noise's share below f_qs, as the pipeline measures it (its low-pass's)
    w = np.random.default_rng(0).normal(size=200_000)
    noise = SimpleNamespace(sigma=np.full(n_sensors, 0.01), tau=np.ones(n_sensors),
                            qs_fraction=np.full(n_sensors, np.var(lowpass(w, f_qs, fs))))
    prob = SimpleNamespace(ctx=SimpleNamespace(sensors=sensors), noise=noise)
    bud = BG.Budget(sensors, np.zeros(n_sensors), np.full(n_sensors, 0.05), 0.0, 0.03,
                    band_hz=(0.25 * fs * 0.05, 0.4 * fs), band_noise=np.full(n_sensors, 0.5),
                    section=BG.sections(sensors, span_m=50.0))
    K = np.exp(-np.abs(t[:, None] - t[None, :]) / 2.0)
    L = np.linalg.cholesky(K + 1e-10 * np.eye(n))
    b = 0.05 * s_true
    common = b * rng.normal(size=n_sensors)
    g = np.ones(n_sensors) if gain is None else np.asarray(gain, float)
    runs, preds = [], {}
    for i in range(n_runs):
        bump = np.exp(-0.5 * ((t - 2.4 - 0.1 * i) / 0.6) ** 2)
        P = np.outer(bump, np.linspace(0.6, 1.2, n_sensors))
        S = np.abs(lowpass(P, bud.band_hz[0], fs))
        Y = (P * (1 + common) + b * S * (L @ rng.normal(size=(n, n_sensors)))) * g
        Y += 0.01 * rng.normal(size=P.shape)
        r = SimpleNamespace(id=f"r{i}", t=t, Y=Y, zero=np.zeros(n_sensors), fit0=0, fs=fs,
                            arrival=0.5, t_cross=4.0, pre_n=0)
        runs.append(r)
        preds[r.id] = P
    return prob, runs, preds, bud


def test_data_scale_reads_the_discrepancys_size_and_not_a_few_sensors_physics():
    """budget.data_scale on records drawn from the error model at 0.4 of the allowance: over
    40 draws its median is 0.4 within 20 % (measured: 0.356, 11 % low, the scaled chi-square's
    median of a sum that two degrees of freedom per sensor dominate, one common scale and a
    crossing's; the spread per draw is 17 %, so the median of 40 is good to about 3 %). A
    25 % gain on two of the nine sensors (a gauge, a girder: physics of its own, 25 noise SD
    there) moves it by less than 30 % (measured 19 %: a median moves by about one order
    statistic of nine for two sensors beyond it), while the mean of Q / E over the sensors, a
    likelihood's reading, is pulled far beyond the allowance (measured 15.6, asserted > 2).
    Records that fit to their noise give the floor; records twice as far as the allowance
    keep it. The bounds were set after the measurement, each with a margin over it."""
    rng = np.random.default_rng(31)
    est, est_g, mean_g = [], [], []
    for _ in range(40):
        seed = int(rng.integers(1 << 31))
        prob, runs, preds, bud = _scale_records(np.random.default_rng(seed), 0.4)
        est.append(BG.data_scale(prob, runs, preds, bud, 1.0)[0])
        gain = np.ones(9)
        gain[[2, 6]] = 1.25
        prob, runs, preds, bud = _scale_records(np.random.default_rng(seed), 0.4, gain=gain)
        est_g.append(BG.data_scale(prob, runs, preds, bud, 1.0)[0])
        jd = BG.judge(prob, runs, preds, BG.with_data_scale(bud, est_g[-1]), 1.0)
        mean_g.append(np.mean([v["Q"] / v["expected"] for v in jd.values()]))
    assert abs(np.median(est) / 0.4 - 1) < 0.2, np.median(est)
    assert abs(np.median(est_g) / np.median(est) - 1) < 0.3, (np.median(est_g), np.median(est))
    assert np.median(mean_g) > 2.0, np.median(mean_g)   # what the gains do to a mean
    prob, runs, preds, bud = _scale_records(np.random.default_rng(1), 0.0)
    assert BG.data_scale(prob, runs, preds, bud, 1.0)[0] == BG.DATA_SCALE_FLOOR
    prob, runs, preds, bud = _scale_records(np.random.default_rng(2), 2.0)
    assert BG.data_scale(prob, runs, preds, bud, 1.0)[0] == 1.0
    # the scaled budget: the quasi-static allowance times the scale, the rest as it was
    half = BG.with_data_scale(bud, 0.5)
    assert np.allclose(half.relative, 0.025) and half.frequency == bud.frequency
    assert np.allclose(BG.with_data_scale(half, 1.0).idealisation, bud.idealisation)
