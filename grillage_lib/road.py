"""Random road roughness profiles and the International Roughness Index (thesis section 3.2).

Plain functions on numpy arrays. Everything inside is SI: distances and elevations in m,
spatial frequencies ``n`` in cycles/m, displacement PSDs in m^3 (= m^2 per cycle/m).

* :data:`ISO8608_CLASSES`, :func:`psd_iso8608`, :func:`class_of_gd` -- the ISO 8608 roughness
  classes and the power-law displacement PSD ``Gd(n) = Gd(n0) (n/n0)^-w``.
* :func:`generate_profile` -- one track by the spectral representation (sum of cosines,
  thesis eq 3.45).
* :func:`coherence_isotropic`, :func:`generate_two_tracks` -- two parallel wheel tracks on an
  isotropic surface (Dodds & Robson 1973; thesis eqs 3.59-3.60).
* :func:`read_profile` -- a measured two-track profile from a CSV file.
* :func:`iri`, :func:`quarter_car_transition` -- IRI from the Golden Car (Sayers 1995;
  ASTM E1926).

PSD convention: every PSD here is **one-sided in spatial frequency**, ``Gd(n)`` with
``var(z) = integral_0^inf Gd(n) dn`` (ISO 8608). The thesis (eqs 3.39-3.45) writes a two-sided
``S`` with ``var = 2 sum S dgamma`` and so an amplitude ``sqrt(4 S dgamma)``; with ``Gd = 2 S``
that is the amplitude ``sqrt(2 Gd dn)`` used below. The two forms give the same profile.

References
----------
* ASTM E1926-08 (2021). Standard practice for computing International Roughness Index of roads
  from longitudinal profile measurements.
* Dodds, C.J. & Robson, J.D. (1973). The description of road surface roughness. J. Sound Vib.
  31(2), 175-183.
* ISO 8608:1995 / ISO 8608:2016. Mechanical vibration -- Road surface profiles -- Reporting of
  measured data.
* Kamash, K.M.A. & Robson, J.D. (1978). The application of isotropy in road surface modelling.
  J. Sound Vib. 57(1), 89-100.
* Sayers, M.W. (1995). On the calculation of International Roughness Index from longitudinal road
  profile. Transp. Res. Rec. 1501, 1-12.
* Shinozuka, M. & Jan, C.-M. (1972). Digital simulation of random processes and its applications.
  J. Sound Vib. 25(1), 111-128.
* DLMF 10.32.11 (integral representation of the modified Bessel function K_nu).
"""
from __future__ import annotations

import csv
import math
import os
import warnings

from dataclasses import dataclass

from pathlib import Path

import numpy as np
import scipy.integrate
import scipy.linalg
import scipy.special
from numba import njit

from .units import FT, IN, InputError

__all__ = [
    "ISO8608_N0",
    "ISO8608_CLASSES",
    "psd_iso8608",
    "class_of_gd",
    "generate_profile",
    "coherence_isotropic",
    "generate_two_tracks",
    "read_profile",
    "GOLDEN_CAR",
    "quarter_car_transition",
    "iri",
]

# ---------------------------------------------------------------------------------------------
# ISO 8608 classes
# ---------------------------------------------------------------------------------------------

#: Reference spatial frequency of ISO 8608, cycles/m (wavelength 10 m).
ISO8608_N0 = 0.1

#: ISO 8608:1995/2016 road classes, Table 1 (spatial frequency form):
#: class letter -> ``(Gd_lower, Gd_geometric_mean, Gd_upper)`` of the one-sided displacement PSD
#: ``Gd(n0)`` at ``n0 = 0.1 cycles/m``, in m^3. Each class spans a factor 2 either side of its
#: geometric mean (class boundaries 32e-6, 128e-6, ... 131072e-6 m^3). ISO leaves class A open
#: below and class H open above; the tuples give the nominal factor-2 bounds 8e-6 (A) and
#: 524288e-6 (H) so every class has a finite range, while :func:`class_of_gd` keeps the open ends.
ISO8608_CLASSES: dict[str, tuple[float, float, float]] = {
    letter: (mean / 2.0, mean, mean * 2.0)
    for letter, mean in zip("ABCDEFGH", (16e-6 * 4.0 ** k for k in range(8)))
}


def _gd0(roughness) -> float:
    """Gd(n0) in m^3 from a class letter (its geometric mean) or a positive number."""
    if isinstance(roughness, str):
        key = roughness.strip().upper()
        if key not in ISO8608_CLASSES:
            raise ValueError(f"roughness: unknown ISO 8608 class {roughness!r}; "
                             f"expected one of {', '.join(ISO8608_CLASSES)} or Gd(n0) in m^3")
        return ISO8608_CLASSES[key][1]
    gd = float(roughness)
    if not (math.isfinite(gd) and gd > 0.0):
        raise ValueError(f"roughness: Gd(n0) must be a positive finite number in m^3, got {roughness!r}")
    return gd


def psd_iso8608(n, roughness, waviness: float = 2.0):
    """One-sided displacement PSD of ISO 8608 (its eq. for the fitted PSD; thesis eq 3.40).

    ::

        Gd(n) = Gd(n0) * (n / n0) ** (-w),     n0 = 0.1 cycles/m

    Parameters
    ----------
    n : array_like
        Spatial frequency, cycles/m, > 0.
    roughness : str or float
        ISO 8608 class letter ``'A'``..``'H'`` (uses the class geometric mean of
        :data:`ISO8608_CLASSES`) or ``Gd(n0)`` in m^3.
    waviness : float
        Exponent ``w`` (ISO 8608: 2, i.e. white-noise slope).

    Returns
    -------
    ndarray
        ``Gd(n)`` in m^3 (m^2 per cycle/m), one-sided: ``var(z) = int_0^inf Gd dn``.
    """
    n = np.asarray(n, dtype=float)
    if np.any(~(n > 0.0)):
        raise ValueError("n: spatial frequencies must be positive (cycles/m)")
    return _gd0(roughness) * (n / ISO8608_N0) ** (-float(waviness))


def class_of_gd(gd_n0: float) -> str:
    """ISO 8608 class letter whose range contains ``Gd(n0)`` (m^3, at n0 = 0.1 cycles/m).

    A class covers ``lower <= Gd(n0) < upper`` with the boundaries of ISO 8608 Table 1
    (32e-6, 128e-6, ..., 131072e-6 m^3). As in ISO 8608 class A is open below (any positive value
    under 32e-6 is 'A') and class H open above (anything from 131072e-6 up is 'H').
    """
    gd = float(gd_n0)
    if not (math.isfinite(gd) and gd > 0.0):
        raise ValueError(f"gd_n0: expected a positive finite Gd(n0) in m^3, got {gd_n0!r}")
    for letter, (_lo, _mean, hi) in ISO8608_CLASSES.items():
        if gd < hi or letter == "H":
            return letter
    raise AssertionError("unreachable")


# ---------------------------------------------------------------------------------------------
# Spectral representation
# ---------------------------------------------------------------------------------------------

def _cosine_sum(freqs, coef, dx, n_samples, chunk=2048):
    """``Re sum_k coef_k exp(2 pi i freqs_k x_j)`` at ``x_j = j dx``, j = 0..n_samples-1.

    Exact (to round-off) evaluation in O(n_samples * K) multiply-adds but only
    O(2 sqrt(n_samples) * K) complex exponentials: with ``j = b*B + r``,
    ``exp(2 pi i f x_j) = exp(2 pi i f b B dx) exp(2 pi i f r dx)``, so the sum is one complex
    matrix product ``P @ Q.T`` per chunk of components.
    """
    freqs = np.asarray(freqs, dtype=float)
    coef = np.asarray(coef, dtype=complex)
    B = max(1, int(math.ceil(math.sqrt(n_samples))))
    nb = int(math.ceil(n_samples / B))
    xb = np.arange(nb) * (B * dx)
    xr = np.arange(B) * dx
    out = np.zeros((nb, B))
    for s in range(0, freqs.size, chunk):
        f = freqs[s:s + chunk]
        # phase in cycles reduced mod 1 before the 2 pi: keeps the argument small for long x
        P = coef[s:s + chunk] * np.exp(2j * np.pi * np.mod(np.outer(xb, f), 1.0))
        Q = np.exp(2j * np.pi * np.mod(np.outer(xr, f), 1.0))
        out += (P @ Q.T).real
    return out.ravel()[:n_samples]


def _spectral_setup(length_m, dx_m, roughness, seed, n_min, n_max, n_components, waviness):
    """Grid, band frequencies, amplitudes and the generator shared by the two generators."""
    length_m = float(length_m)
    dx_m = float(dx_m)
    if not (math.isfinite(length_m) and length_m > 0.0):
        raise ValueError(f"length_m: expected a positive length in m, got {length_m!r}")
    if not (math.isfinite(dx_m) and 0.0 < dx_m <= length_m):
        raise ValueError(f"dx_m: expected 0 < dx_m <= length_m (m), got {dx_m!r}")
    nyquist = 0.5 / dx_m
    if n_max is None:
        n_max = min(nyquist, 3.0)
    n_min = float(n_min)
    n_max = float(n_max)
    if not (0.0 < n_min < n_max):
        raise ValueError(f"n_min, n_max: expected 0 < n_min < n_max (cycles/m), got {n_min}, {n_max}")
    if n_max > nyquist * (1.0 + 1e-12):
        raise ValueError(f"n_max = {n_max} cycles/m exceeds the Nyquist frequency 1/(2 dx) = {nyquist}")
    if n_components is None:
        n_components = max(int(math.ceil((n_max - n_min) * length_m - 1e-9)), 256)
    n_components = int(n_components)
    if n_components < 1:
        raise ValueError(f"n_components: expected >= 1, got {n_components}")
    n_samples = int(math.floor(length_m / dx_m + 1e-9)) + 1
    x = np.arange(n_samples) * dx_m

    rng = np.random.default_rng(seed)
    dn = (n_max - n_min) / n_components
    # one frequency drawn uniformly inside each band: no periodicity, and the ensemble PSD is
    # exactly Gd(n) (E[Gd(n_k)] dn = integral of Gd over the band)
    freqs = n_min + (np.arange(n_components) + rng.random(n_components)) * dn
    amp = np.sqrt(2.0 * psd_iso8608(freqs, roughness, waviness) * dn)
    return x, freqs, amp, dn, rng


def generate_profile(length_m, dx_m, roughness, *, seed, n_min=0.01, n_max=None,
                     n_components=None, waviness=2.0):
    """One random road profile by the spectral representation (thesis eq 3.45).

    ::

        z(x) = sum_k  sqrt(2 Gd(n_k) dn) cos(2 pi n_k x + phi_k),      k = 1..K

    with ``Gd`` the one-sided ISO 8608 PSD (:func:`psd_iso8608`), ``phi_k`` independent and
    uniform on [0, 2 pi) (Shinozuka & Jan 1972). Each cosine carries the variance
    ``Gd(n_k) dn`` of its band. The thesis writes the same sum with a two-sided ``S = Gd/2`` and
    amplitude ``sqrt(4 S dgamma)`` (eqs 3.42-3.45).

    Bands: ``[n_min, n_max]`` is cut into ``K`` equal bands of width ``dn = (n_max-n_min)/K``
    and ``n_k`` is drawn uniformly inside band k (random frequency jitter). The jitter removes
    the period ``1/dn`` of an evenly spaced sum and makes the ensemble PSD exactly ``Gd(n)``
    inside the band-limits (zero outside them).

    Parameters
    ----------
    length_m, dx_m : float
        Profile length and sample interval, m. The profile has ``floor(L/dx) + 1`` samples
        ``x = 0, dx, 2 dx, ...``.
    roughness : str or float
        ISO 8608 class letter or ``Gd(n0)`` in m^3.
    seed : int, numpy.random.SeedSequence or numpy.random.Generator
        Passed to :func:`numpy.random.default_rng`; an int gives identical output on every call.
    n_min : float
        Lowest spatial frequency, cycles/m (default 0.01: 100 m wavelength; ISO 8608 reports
        from 0.011).
    n_max : float, optional
        Highest spatial frequency, cycles/m. Default ``min(1/(2 dx), 3.0)``: the Nyquist
        frequency capped at 3 cycles/m (0.33 m wavelength; ISO 8608 reports up to 2.83); shorter
        waves are largely enveloped by the tyre contact patch.
    n_components : int, optional
        Number of bands ``K``. Default ``max(ceil((n_max - n_min) L), 256)``, i.e. ``dn <= 1/L``:
        the bands are no wider than the record's frequency resolution 1/L, so the line
        spectrum is at least as fine as anything the record can resolve (an evenly spaced sum
        would repeat only after ``1/dn >= L``; with the jitter it never repeats), and at least
        256 cosines keep short profiles near-Gaussian.
    waviness : float
        PSD exponent ``w`` (ISO 8608: 2).

    Returns
    -------
    x, z : ndarray
        Stations (m) and elevations (m).

    Notes
    -----
    Cost O(N K) multiply-adds in complex matrix products with O(sqrt(N) K) exponentials
    (:func:`_cosine_sum`): about 10 ms for 5000 samples x 2000 components.
    """
    x, freqs, amp, _dn, rng = _spectral_setup(length_m, dx_m, roughness, seed, n_min, n_max,
                                              n_components, waviness)
    phi = rng.uniform(0.0, 2.0 * np.pi, freqs.size)
    z = _cosine_sum(freqs, amp * np.exp(1j * phi), float(dx_m), x.size)
    return x, z


def coherence_isotropic(n, track_spacing_m, waviness=2.0, *, method="closed", squared=False):
    """Coherence between two parallel tracks ``b`` apart on an isotropic surface (thesis eq 3.59).

    On an isotropic surface (Dodds & Robson 1973; Kamash & Robson 1978) the 2-D PSD depends on
    the wavenumber magnitude only, ``S2(kappa)``, ``kappa = sqrt(n^2 + m^2)`` (n along, m across
    the road, cycles/m). The one-track PSD and the cross-spectrum of two tracks ``b`` apart are
    sections of it::

        G11(n) = int S2(sqrt(n^2 + m^2)) dm,
        G12(n) = int S2(sqrt(n^2 + m^2)) cos(2 pi m b) dm       (real: S2 even in m)

    (the wavenumber form of eq 3.59, whose correlation form is
    ``int R(sqrt(xi^2 + b^2)) e^{-i w xi} dxi / int R(xi) e^{-i w xi} dxi``). A one-track PSD
    ``Gd ~ n^-w`` needs ``S2 ~ kappa^-(w+1)``; with ``m = n u`` and DLMF 10.32.11::

        gamma(n) = G12 / G11 = int_0^inf (1+u^2)^-(w+1)/2 cos(zeta u) du
                               / int_0^inf (1+u^2)^-(w+1)/2 du
                 = 2^(1-nu) / Gamma(nu) * zeta^nu K_nu(zeta),   nu = w/2,  zeta = 2 pi n b

    (a Matern function of ``zeta``). For ISO 8608's ``w = 2`` this is
    ``gamma = zeta K_1(zeta)``; ``w = 1`` gives ``exp(-zeta)``. ``gamma = 1`` at ``b = 0`` and
    tends to 0 as ``n b`` grows.

    Parameters
    ----------
    n : array_like
        Spatial frequency along the road, cycles/m (>= 0).
    track_spacing_m : float
        Lateral distance ``b`` between the tracks, m (>= 0).
    waviness : float
        Exponent ``w > 0`` of the one-track PSD.
    method : {'closed', 'quad'}
        ``'closed'``: the Bessel-function form above (any ``w > 0``). ``'quad'``: the ratio of
        the two integrals by numerical quadrature (QUADPACK QAWF for the cosine weight; a
        RuntimeWarning if its error estimate exceeds 1e-4, in practice it agrees with the
        closed form to ~1e-14). ``'quad'`` is slower (~1 ms per frequency).
    squared : bool
        False (default): return ``gamma``, the real cross-spectrum ratio ``G12/G11`` of
        eq 3.59 (the square root of the magnitude-squared coherence); this is the factor of
        the shared component in eq 3.60. True: return ``gamma^2``, the magnitude-squared
        coherence ``|G12|^2/(G11 G22)`` that :func:`scipy.signal.coherence` estimates.

    Returns
    -------
    ndarray
        ``gamma`` (or ``gamma^2``), dimensionless, in [0, 1].
    """
    n = np.asarray(n, dtype=float)
    b = float(track_spacing_m)
    w = float(waviness)
    if np.any(~(n >= 0.0)):
        raise ValueError("n: spatial frequencies must be >= 0 (cycles/m)")
    if not (math.isfinite(b) and b >= 0.0):
        raise ValueError(f"track_spacing_m: expected a distance >= 0 in m, got {track_spacing_m!r}")
    if not (math.isfinite(w) and w > 0.0):
        raise ValueError(f"waviness: expected w > 0 (the integrals diverge otherwise), got {waviness!r}")
    zeta = 2.0 * np.pi * n * b
    if method == "closed":
        nu = 0.5 * w
        small = zeta < 1e-8  # gamma = 1 - O(zeta^min(2, w)): 1 to round-off
        zs = np.where(small, 1.0, zeta)
        with np.errstate(over="ignore", invalid="ignore"):
            g = (2.0 ** (1.0 - nu) / scipy.special.gamma(nu)) * zs ** nu \
                * scipy.special.kve(nu, zs) * np.exp(-zs)
        g = np.where(small, 1.0, np.nan_to_num(g, nan=0.0, posinf=0.0))
    elif method == "quad":
        p = 0.5 * (w + 1.0)

        def f(u):
            return (1.0 + u * u) ** (-p)

        den = scipy.integrate.quad(f, 0.0, np.inf, epsabs=1e-13, epsrel=1e-11, limit=200)[0]

        def one(z):
            if z == 0.0:
                return 1.0
            # QAWF flags the slowly decaying integrand for w <= 1.5 although it converges;
            # judge by the error estimate instead of the flag
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", scipy.integrate.IntegrationWarning)
                num, err = scipy.integrate.quad(f, 0.0, np.inf, weight="cos", wvar=z,
                                                epsabs=1e-13, limlst=100)[:2]
            if not err <= 1e-4 * den:  # the estimate is pessimistic: actual error ~1e-15
                warnings.warn(f"coherence_isotropic: quadrature error {err:.1e} at zeta = {z:.4g}",
                              RuntimeWarning, stacklevel=3)
            return num / den

        g = np.vectorize(one, otypes=[float])(zeta)
    else:
        raise ValueError(f"method: expected 'closed' or 'quad', got {method!r}")
    g = np.clip(g, 0.0, 1.0)
    return g * g if squared else g


def generate_two_tracks(length_m, dx_m, roughness, track_spacing_m, *, seed, n_min=0.01,
                        n_max=None, n_components=None, waviness=2.0, coherence=None):
    """Left and right wheel-track profiles of one isotropic surface (thesis eq 3.60).

    ::

        z_L(x) = sum_k A_k cos(2 pi n_k x + phi_k)
        z_R(x) = sum_k gamma(n_k) A_k cos(2 pi n_k x + phi_k)
               + sum_k sqrt(1 - gamma(n_k)^2) A_k cos(2 pi n_k x + psi_k)

    with ``A_k = sqrt(2 Gd(n_k) dn)`` and ``phi_k``, ``psi_k`` independent uniform phases. Both
    tracks then have the PSD ``Gd`` and the cross-spectrum ``gamma Gd``: ``gamma`` is the
    coherence function of eq 3.59 (:func:`coherence_isotropic` with ``squared=False``) and the
    magnitude-squared coherence of the pair is ``gamma^2``.

    Parameters
    ----------
    length_m, dx_m : float
        Profile length and sample interval, m (as :func:`generate_profile`).
    roughness : str or float
        ISO 8608 class letter or ``Gd(n0)`` in m^3.
    track_spacing_m : float
        Lateral distance between the wheel tracks, m.
    seed : int, numpy.random.SeedSequence or numpy.random.Generator
        Passed to :func:`numpy.random.default_rng`.
    n_min, n_max : float, optional
        Lowest and highest spatial frequency, cycles/m (as :func:`generate_profile`).
    n_components : int, optional
        Number of bands (as :func:`generate_profile`).
    waviness : float, optional
        PSD exponent ``w`` (ISO 8608: 2).
    coherence : callable, optional
        ``gamma(n)`` (the square root of the magnitude-squared coherence) to use instead of
        the isotropic one, e.g. a measured coherence.

    Returns
    -------
    x, z_left, z_right : ndarray
        ``z_left`` is identical to :func:`generate_profile` with the same arguments and seed.
    """
    x, freqs, amp, _dn, rng = _spectral_setup(length_m, dx_m, roughness, seed, n_min, n_max,
                                              n_components, waviness)
    phi = rng.uniform(0.0, 2.0 * np.pi, freqs.size)
    psi = rng.uniform(0.0, 2.0 * np.pi, freqs.size)
    if coherence is None:
        gam = coherence_isotropic(freqs, track_spacing_m, waviness)
    else:
        gam = np.clip(np.broadcast_to(np.asarray(coherence(freqs), dtype=float), freqs.shape),
                      0.0, 1.0)
    dx = float(dx_m)
    c_left = amp * np.exp(1j * phi)
    c_right = amp * (gam * np.exp(1j * phi) + np.sqrt(1.0 - gam * gam) * np.exp(1j * psi))
    z_left = _cosine_sum(freqs, c_left, dx, x.size)
    z_right = _cosine_sum(freqs, c_right, dx, x.size)
    return x, z_left, z_right


# ---------------------------------------------------------------------------------------------
# Measured profiles
# ---------------------------------------------------------------------------------------------

_LENGTH_UNITS = {"m": 1.0, "mm": 1e-3, "in": IN, "ft": FT}
_PROFILE_COLUMNS = ("x", "left", "right")


def read_profile(path):
    """Read a measured two-track profile from a CSV file; return ``x, left, right`` in m.

    The header names the columns ``x``, ``left`` and ``right``, each with a unit suffix
    ``_m``, ``_mm``, ``_in`` or ``_ft`` (e.g. ``x_m,left_m,right_m`` or ``x_ft,left_in,right_in``;
    units may differ between columns). Other columns are ignored. Lines starting with ``#``
    before the header are comments. ``x`` must be strictly increasing (it need not be evenly
    spaced); every cell of the three columns must be a finite number.

    Raises
    ------
    grillage_lib.units.InputError (a ValueError)
        naming the file, the column and, for bad data, the line of the file, for: a missing,
        duplicated or unit-less column, an unknown unit, an empty/non-numeric/NaN/inf cell, a
        blank line inside the data, a short row, or a non-increasing ``x``.
    """
    fname = os.fspath(path)
    with open(fname, newline="", encoding="utf-8-sig") as fh:
        lines = list(csv.reader(fh))

    # header: first line that is neither blank nor a comment
    h = 0
    while h < len(lines) and (not any(c.strip() for c in lines[h]) or lines[h][0].lstrip().startswith("#")):
        h += 1
    if h == len(lines):
        raise InputError(fname, "header", "a header line naming columns x_<unit>, left_<unit>, right_<unit>")
    header = [c.strip() for c in lines[h]]

    found: dict[str, tuple[int, str, float]] = {}
    for j, name in enumerate(header):
        base, _, unit = name.rpartition("_")
        if not base:
            base, unit = name, ""
        base_l = base.lower()
        if base_l not in _PROFILE_COLUMNS:
            if name.lower() in _PROFILE_COLUMNS:
                raise InputError(fname, name, "a unit suffix _m, _mm, _in or _ft (e.g. 'x_m')", name)
            continue
        if unit.lower() not in _LENGTH_UNITS:
            raise InputError(fname, name, "a unit suffix _m, _mm, _in or _ft", unit)
        if base_l in found:
            raise InputError(fname, name, f"a single '{base_l}' column", f"also {found[base_l][1]!r}")
        found[base_l] = (j, name, _LENGTH_UNITS[unit.lower()])
    for col in _PROFILE_COLUMNS:
        if col not in found:
            raise InputError(fname, col, f"a column '{col}_<unit>' (unit m, mm, in or ft) in the header",
                             ",".join(header))

    data = lines[h + 1:]
    while data and not any(c.strip() for c in data[-1]):  # trailing blank lines are fine
        data.pop()
    if len(data) < 2:
        raise InputError(fname, found["x"][1], "at least two data rows", len(data))
    out = {col: np.empty(len(data)) for col in _PROFILE_COLUMNS}
    for i, row in enumerate(data):
        lineno = h + 2 + i  # 1-based line number in the file
        if not any(c.strip() for c in row):
            raise InputError(fname, f"{found['x'][1]} (line {lineno})",
                             "no blank lines (gaps) inside the data", "")
        for col in _PROFILE_COLUMNS:
            j, name, scale = found[col]
            where = f"{name} (line {lineno})"
            if j >= len(row) or not row[j].strip():
                raise InputError(fname, where, "a number (no missing values)", "")
            try:
                v = float(row[j])
            except ValueError:
                raise InputError(fname, where, "a number", row[j]) from None
            if not math.isfinite(v):
                raise InputError(fname, where, "a finite number (no NaN or inf)", row[j])
            out[col][i] = v * scale
    x = out["x"]
    bad = np.flatnonzero(np.diff(x) <= 0.0)
    if bad.size:
        i = int(bad[0]) + 1
        raise InputError(fname, f"{found['x'][1]} (line {h + 2 + i})", "strictly increasing x",
                         f"{data[i][found['x'][0]].strip()} after {data[i - 1][found['x'][0]].strip()}")
    return x, out["left"], out["right"]


# ---------------------------------------------------------------------------------------------
# IRI
# ---------------------------------------------------------------------------------------------

#: Golden Car parameters per unit sprung mass (Sayers 1995; ASTM E1926): tyre stiffness k1,
#: suspension stiffness k2 (1/s^2), unsprung/sprung mass ratio mu, suspension damping c (1/s).
GOLDEN_CAR = {"k1": 653.0, "k2": 63.3, "mu": 0.15, "c": 6.0}


def quarter_car_transition(dx_m, speed_kmh=80.0, car=None):
    """Exact discrete-time Golden Car matrices ``ST``, ``PR`` for a sample interval (Sayers 1995).

    State ``z = [zs, zs', zu, zu']`` (sprung and unsprung positions and velocities) obeys
    ``z' = A z + B y`` with::

        A = [[0, 1, 0, 0], [-k2, -c, k2, c], [0, 0, 0, 1], [k2/mu, c/mu, -(k1+k2)/mu, -c/mu]]
        B = [0, 0, 0, k1/mu]

    Over a step ``dt = dx / V`` with the input held constant (ASTM E1926)::

        ST = expm(A dt),    PR = A^-1 (ST - I) B,    z[i+1] = ST z[i] + PR y[i]

    Because the model is linear the same matrices propagate the state in slope units (states
    divided by V, input the profile slope), which is how :func:`iri` uses them.
    """
    p = dict(GOLDEN_CAR if car is None else car)
    k1, k2, mu, c = p["k1"], p["k2"], p["mu"], p["c"]
    A = np.array([[0.0, 1.0, 0.0, 0.0],
                  [-k2, -c, k2, c],
                  [0.0, 0.0, 0.0, 1.0],
                  [k2 / mu, c / mu, -(k1 + k2) / mu, -c / mu]])
    B = np.array([0.0, 0.0, 0.0, k1 / mu])
    dt = float(dx_m) / (float(speed_kmh) / 3.6)
    ST = scipy.linalg.expm(A * dt)
    PR = np.linalg.solve(A, (ST - np.eye(4)) @ B)
    return ST, PR


@njit(cache=True)
def _rectified_slope_sum(ST, PR, u, z0):
    """Sum over steps of ``|z1 - z3|`` for ``z[i+1] = ST z[i] + PR u[i]`` (Sayers 1995 loop)."""
    z = z0.copy()
    zn = np.empty(4)
    rs = 0.0
    for i in range(u.size):
        for j in range(4):
            acc = PR[j] * u[i]
            for jj in range(4):
                acc += ST[j, jj] * z[jj]
            zn[j] = acc
        for j in range(4):
            z[j] = zn[j]
        rs += abs(z[0] - z[2])
    return rs


def iri(x, z, speed_kmh=80.0):
    """International Roughness Index of one profile, m/km (= mm/m) (Sayers 1995; ASTM E1926).

    The Golden Car quarter-car (:data:`GOLDEN_CAR`: k1 = 653, k2 = 63.3, mu = 0.15, c = 6.0 per
    unit sprung mass) is driven at 80 km/h over the profile, and the IRI is its average
    rectified slope, the mean of ``|zs' - zu'| / V`` (suspension stroke velocity over speed),
    per unit length. As in the reference code of Sayers (1995) / ASTM E1926:

    1. 250 mm moving average: the input is the slope over the base length
       ``BL = (K-1) dx`` with ``K = max(2, nint(0.25/dx) + 1)`` samples,
       ``u_i = (z[i+K-1] - z[i]) / BL`` (for dx >= 0.25 m, no smoothing: ``BL = dx``).
       This is the derivative of the moving average over ``BL``, whose gain at wavelength
       ``lambda`` is ``|sin(pi BL/lambda) / (pi BL/lambda)|``.
    2. Initial state from the slope over the first 11 m:
       ``z0 = [s11, 0, s11, 0]``, ``s11 = (z(11 m) - z(0)) / 11 m``.
    3. The state in slope units is stepped with the exact transition matrices of
       :func:`quarter_car_transition` at ``dt = dx / V``; ``IRI = mean_i |z1 - z3| * 1000``.

    Parameters
    ----------
    x, z : array_like
        Stations and elevations, m. ``x`` strictly increasing. If the spacing is not even
        (spread of ``diff(x)`` above 0.1 % of its median) the profile is linearly resampled onto
        a grid of the median spacing from ``x[0]``; otherwise ``dx = (x[-1]-x[0])/(N-1)``.
        Profiles shorter than 11 m are initialised from the slope over their whole length.
    speed_kmh : float
        Simulation speed. The IRI is defined at 80 km/h; any other speed gives the average
        rectified slope (ARS) at that speed.

    Returns
    -------
    float
        IRI in m/km.
    """
    x = np.asarray(x, dtype=float)
    z = np.asarray(z, dtype=float)
    if x.ndim != 1 or x.shape != z.shape:
        raise ValueError(f"x, z: expected 1-D arrays of equal length, got shapes {x.shape}, {z.shape}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(z))):
        raise ValueError("x, z: NaN or inf in the profile")
    if x.size < 3:
        raise ValueError("x, z: need at least 3 samples")
    d = np.diff(x)
    if np.any(d <= 0.0):
        raise ValueError(f"x: must be strictly increasing (first failure at index {int(np.argmax(d <= 0)) + 1})")
    dmed = float(np.median(d))
    if np.ptp(d) > 1e-3 * dmed:  # not evenly spaced: resample onto the median spacing
        n_new = int(math.floor((x[-1] - x[0]) / dmed + 1e-9)) + 1
        xs = x[0] + np.arange(n_new) * dmed
        z = np.interp(xs, x, z)
        x = xs
        dx = dmed
    else:
        dx = (x[-1] - x[0]) / (x.size - 1)
    v = float(speed_kmh) / 3.6
    if not v > 0.0:
        raise ValueError(f"speed_kmh: expected a positive speed, got {speed_kmh!r}")

    K = max(2, int(0.5 + 0.25 / dx) + 1)
    BL = (K - 1) * dx
    if z.size < K + 1:
        raise ValueError(f"x, z: profile of {z.size} samples is shorter than the 250 mm base length + 1 sample")
    u = (z[K - 1:] - z[:z.size - K + 1]) / BL
    i11 = min(int(0.5 + 11.0 / dx), z.size - 1)
    s11 = (z[i11] - z[0]) / (i11 * dx)
    z0 = np.array([s11, 0.0, s11, 0.0])
    ST, PR = quarter_car_transition(dx, speed_kmh)
    rs = _rectified_slope_sum(np.ascontiguousarray(ST), np.ascontiguousarray(PR),
                              np.ascontiguousarray(u), z0)
    return 1000.0 * rs / u.size


# ---- road surfaces for a run -----------------------------------------------------------------
@dataclass
class RoadTracks:
    """Road elevation (m, up) along x (bridge coordinates, m) for the two wheel tracks.

    ``left`` is the track on the +y side of the vehicle (the driver's left when travelling
    toward +x with z up), ``right`` the -y side. A wheel on the centre line sees their mean.
    """

    x_m: np.ndarray
    left_m: np.ndarray
    right_m: np.ndarray

    def at(self, x, side):
        """Elevation and slope at x for wheels on ``side`` (+1 left, -1 right, 0 centre)."""
        x = np.asarray(x, float)
        if x.min() < self.x_m[0] - 1e-9 or x.max() > self.x_m[-1] + 1e-9:
            raise ValueError(f"road profile covers x = {self.x_m[0]:.3f}..{self.x_m[-1]:.3f} m "
                             f"but the wheels travel {x.min():.3f}..{x.max():.3f} m")
        out_z = np.empty_like(x)
        out_s = np.empty_like(x)
        side = np.broadcast_to(side, x.shape)
        for sgn in (-1, 0, 1):
            m = side == sgn
            if not m.any():
                continue
            z = self.right_m if sgn < 0 else self.left_m if sgn > 0 else \
                0.5 * (self.left_m + self.right_m)
            slope = np.gradient(z, self.x_m)
            out_z[m] = np.interp(x[m], self.x_m, z)
            out_s[m] = np.interp(x[m], self.x_m, slope)
        return out_z, out_s



def road_for_run(roughness, *, seed, x_min_m, x_max_m, track_spacing_m, dx_m=0.05,
                 waviness=2.0):
    """The road under a run: ``None`` for a smooth road, a random two-track profile for an ISO
    8608 class letter (``"A"``..``"H"``) or a Gd(n0) value in m^3, or a measured profile file.

    Random profiles start at ``x_min_m`` (bridge coordinates, x = 0 at the first bearing line) and
    cover at least to ``x_max_m``; the seed makes them reproducible. A measured file's x is taken
    in the same bridge coordinates.

    Parameters
    ----------
    roughness : None, str, float or path
        ``None`` or ``"none"``, an ISO 8608 class letter, ``Gd(n0)`` in m^3, or a profile file
        (:func:`read_profile`).
    seed : int
        The random profile's seed.
    x_min_m, x_max_m : float
        The x range the profile must cover (m, bridge coordinates).
    track_spacing_m : float
        Lateral distance between the wheel tracks, m.
    dx_m : float, optional
        Sample interval, m.
    waviness : float, optional
        PSD exponent ``w`` (ISO 8608: 2).

    Returns
    -------
    RoadTracks or None
        The two tracks, or None for a smooth road.
    """
    if roughness is None or (isinstance(roughness, str) and roughness.lower() == "none"):
        return None
    if isinstance(roughness, str) and roughness.upper() in ISO8608_CLASSES:
        roughness = roughness.upper()
    elif isinstance(roughness, (str, Path)) and not isinstance(roughness, float):
        x, left, right = read_profile(roughness)
        return RoadTracks(x, left, right)
    length = (x_max_m - x_min_m) + 2 * dx_m
    x, zl, zr = generate_two_tracks(length, dx_m, roughness, track_spacing_m, seed=seed,
                                    waviness=waviness)
    return RoadTracks(x + x_min_m - dx_m, zl, zr)
