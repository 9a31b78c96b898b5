"""Single beam line against the textbook beam solutions (Hermite elements are exact there)."""
import numpy as np
import pytest

from grillage_lib.assembly import assemble
from grillage_lib.files.bridge_file import bridge_from_dict
from grillage_lib.modal import solve_modes
from grillage_lib.reference import beam_point_load_deflection
from grillage_lib.response import GirderGauge, static_wheels

L, E, I, m = 25.0, 29.43e9, 2.9, 2303.0
EI = E * I
P = 1.0e5


def beam_deflection(x, a):
    """Downward deflection of the simply supported beam under the downward point load P at a."""
    return -beam_point_load_deflection(x, a, L, EI, P)


@pytest.mark.parametrize("a", [0.37, 3.0, 7.77, 12.5, 19.99, 24.6])
def test_nodal_deflections_exact_anywhere(beam_doc, a):
    # Hermite cubics contain the exact solution between loads, and consistent nodal loads make
    # the nodal values exact for a load anywhere: only round-off remains (tolerance 1e-9).
    model = assemble(bridge_from_dict(beam_doc))
    u = static_wheels(model, [a], [0.0], [P])
    exact = beam_deflection(model.grid.s_m, a)
    w = u[0::3]
    assert np.max(np.abs(-w - exact)) <= 1e-9 * np.max(exact)


def test_midspan_strain_and_web_gauge(beam_doc):
    model = assemble(bridge_from_dict(beam_doc))
    u = static_wheels(model, [L / 2], [0.0], [P])
    gauge = GirderGauge(model, 0, L / 2)
    z_na = 30 * 0.0254
    bottom = gauge.strain(u, 0.0)
    assert bottom == pytest.approx(P * L / 4 * z_na / EI, rel=1e-9)
    # a web gauge reads in proportion to its distance from the neutral axis; above it, compression
    for z in (0.1, 0.5, z_na, 1.2):
        assert gauge.strain(u, z) == pytest.approx(bottom * (z_na - z) / z_na, rel=1e-12, abs=1e-18)
    # the moment between nodes is linear along an unloaded member: quarter span M = P L / 8
    q = GirderGauge(model, 0, L / 4 + 0.1)
    assert q.moment(u) == pytest.approx(P / 2 * (L / 4 + 0.1), rel=1e-9)


def exact_frequency(n):
    return n**2 * np.pi / (2 * L**2) * np.sqrt(EI / m)


def test_frequency_convergence_rate(beam_doc):
    # consistent-mass Hermite elements converge at O(h^4) in frequency (Strang and Fix 1973)
    errs = []
    meshes = [4, 8, 16]
    for n in meshes:
        beam_doc["mesh"]["n_long"] = n
        f = solve_modes(assemble(bridge_from_dict(beam_doc)), 3).frequencies_hz
        errs.append(abs(f[2] / exact_frequency(3) - 1))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > 3.5), orders


def test_default_mesh_f1_and_modes(beam_doc):
    f = solve_modes(assemble(bridge_from_dict(beam_doc)), 6).frequencies_hz
    assert f[0] == pytest.approx(exact_frequency(1), rel=1e-3)
    for n in range(1, 7):
        assert f[n - 1] == pytest.approx(exact_frequency(n), rel=2e-3)


def test_lumped_mass_converges_from_above_and_below(beam_doc):
    # consistent mass over-estimates frequencies (Rayleigh quotient, upper bound); the lumped mass
    # of a beam under-estimates them: the exact value lies between
    beam_doc["mesh"]["n_long"] = 8
    fc = solve_modes(assemble(bridge_from_dict(beam_doc)), 2).frequencies_hz
    fl = solve_modes(assemble(bridge_from_dict(beam_doc), mass="lumped"), 2).frequencies_hz
    for n in (1, 2):
        assert fl[n - 1] < exact_frequency(n) < fc[n - 1]


def rotary_end_inertia_frequency(J):
    """First frequency (Hz) of the simply supported Euler beam with a rotary inertia ``J``
    (kg m^2) on its end rotation at x = 0: ``w = A sin bx + B cos bx + C sinh bx + D cosh bx``,
    ``b^4 = w^2 m / EI``, with w(0) = w(L) = w''(L) = 0 and, from the stationary Rayleigh
    quotient, ``EI w''(0) + w^2 J w'(0) = 0``; the smallest root of the 3 x 3 determinant in
    (A, C, D) (B = -D) by Brent's method."""
    from scipy.optimize import brentq

    def det(bl):
        b = bl / L
        s, c, sh, ch = np.sin(bl), np.cos(bl), np.sinh(bl), np.cosh(bl)
        j = b**3 * J / m
        return np.linalg.det(np.array([[s, sh, ch - c], [-s, sh, c + ch], [j, j, 2.0]]))

    bl = brentq(det, 0.5 * np.pi, np.pi - 1e-12)
    return (bl / L) ** 2 * np.sqrt(EI / m) / (2 * np.pi)


def test_sway_about_a_fixed_bottom_flange_bearing(beam_doc):
    # a girder held along the span at its bottom face, z_na below the neutral axis: the whole
    # mass m L sways by z_na theta(0), a rotary inertia m L z_na^2 on the end rotation; the
    # first frequency against the exact beam with that end inertia (consistent Hermite
    # elements, 28 of them: 1e-6 of f1 from the mesh; tolerance 1e-4), and the drop is the
    # sway's, not nothing (3.4 % here, Rayleigh's 1 - 1/sqrt(1 + 2 (pi z_na / L)^2) to 0.2 %)
    z_na = 1.5
    beam_doc["girders"][0]["z_na"] = f"{z_na} m"
    plain = solve_modes(assemble(bridge_from_dict(beam_doc)), 1).frequencies_hz[0]
    beam_doc["supports"] = {"fixed_along_span": ["G1"]}
    b = bridge_from_dict(beam_doc)
    assert b.sway_girders == (0,)
    f1 = solve_modes(assemble(b), 1).frequencies_hz[0]
    exact = rotary_end_inertia_frequency(m * L * z_na**2)
    assert plain == pytest.approx(exact_frequency(1), rel=1e-4)
    assert f1 == pytest.approx(exact, rel=1e-4)
    assert exact < 0.97 * exact_frequency(1)
    rayleigh = exact_frequency(1) / np.sqrt(1 + 2 * (np.pi * z_na / L) ** 2)
    assert f1 == pytest.approx(rayleigh, rel=2e-3)


def test_fixed_along_span_needs_a_known_girder_and_its_neutral_axis(beam_doc):
    from grillage_lib.files.common import InputError

    doc = dict(beam_doc, supports={"fixed_along_span": ["G7"]})
    with pytest.raises(InputError, match="supports.fixed_along_span"):
        bridge_from_dict(doc)
    del beam_doc["girders"][0]["z_na"]
    doc = dict(beam_doc, supports={"fixed_along_span": ["G1"]})
    with pytest.raises(InputError, match=r"girders\[0\].z_na"):
        bridge_from_dict(doc)
