"""The downstand form (the deck's membrane at its mid-surface, the girders below it on rigid
offsets) against hand results: the transformed-section beam, the plane-stress patch test, and
the superstructure's sway about bearings at the bottom face."""
import copy
import dataclasses

import numpy as np
import pytest

from grillage_lib.assembly import assemble
from grillage_lib.bridge import Bridge, GirderLine, Membrane, TransverseSlab
from grillage_lib.elements import membrane_stiffness
from grillage_lib.files.bridge_file import bridge_from_dict
from grillage_lib.modal import solve_modes
from grillage_lib.response import GirderGauge, deflection, static_wheels
from grillage_lib.units import InputError

L, E = 20.0, 2.0e11
A_S, I_S, E_OFF, Z_C = 0.03, 0.004, 0.60, 0.45          # steel: m^2, m^4, m below the deck, m
A_D, I_D = 0.08, 1.0e-4                                  # deck strip, transformed to steel
MASS = 2000.0


def composite_line(n, form="downstand"):
    """One girder line and its deck strip, in either form, with the same transformed section."""
    EA, ES = A_S + A_D, A_S * E_OFF
    ED = I_S + A_S * E_OFF**2 + I_D
    I_c = ED - ES**2 / EA                       # the transformed section about its own axis
    z_na = E_OFF + Z_C - ES / EA                # its neutral axis above the bottom face
    g = GirderLine("G1", 0.0, E, I_c, 7.7e10, 1e-4, MASS, z_na_m=z_na, steel_A_m2=A_S,
                   steel_I_m4=I_S, steel_offset_m=E_OFF, steel_zc_m=Z_C, steel_mass_kg_m=0.0,
                   strip_A_m2=A_D, strip_I_m4=I_D)
    b = Bridge("line", L, (g,), np.linspace(0, L, n + 1), form=form,
               membrane=Membrane(2.6e10, 0.2, 0.25) if form == "downstand" else None)
    return assemble(b), E * I_c, z_na


@pytest.mark.parametrize("a", [L / 2, 0.37 * L])
def test_composite_line_is_the_transformed_section_beam(a):
    # The eccentric element's axial field (linear plus a condensed bubble) holds the composite
    # section's zero-axial-force strain exactly under a linear moment, so a point load at a
    # node or between nodes gives the beam solution to round-off (1e-9) in deflection and in
    # bottom-face strain, and the same as the plane form built from the transformed section.
    P = 1.0e5
    down, EI_c, z_na = composite_line(8)
    plane, _, _ = composite_line(8, form="plane")
    for x in (L / 2, 0.65 * L + 0.1):             # a node, and inside an unloaded element
        w = [deflection(m, static_wheels(m, [a], [0.0], [P]), [x], [0.0])[0]
             for m in (down, plane)]
        b_ = L - a
        xx = min(x, a) if x <= a else x
        exact = (-P * b_ * xx * (L**2 - b_**2 - xx**2) / (6 * L * EI_c) if x <= a
                 else -P * a * (L - x) * (L**2 - a**2 - (L - x) ** 2) / (6 * L * EI_c))
        assert w[0] == pytest.approx(exact, rel=1e-9)
        assert w[1] == pytest.approx(exact, rel=1e-9)
        u = static_wheels(down, [a], [0.0], [P])
        M = P * b_ * x / L if x <= a else P * a * (L - x) / L
        for z in (0.0, 0.3, E_OFF + Z_C):           # bottom face, web, deck mid-surface
            eps = GirderGauge(down, 0, x).strain(u, z)
            assert eps == pytest.approx(M * (z_na - z) / EI_c, rel=1e-9, abs=1e-12)


def test_membrane_panel_passes_the_patch_test_and_has_three_rigid_modes():
    # Constant strain on a skewed panel: the incompatible modes (centre-Jacobian corrected)
    # must leave the energy of a linear field exactly the plane-stress value, and the three
    # in-plane rigid-body motions must cost nothing (relative 1e-12).
    xy = np.array([[0.0, 0.0], [1.3, 0.0], [2.4, 2.1], [1.1, 2.1]])    # a parallelogram
    Et, nu = 5.0e9, 0.2
    k = membrane_stiffness(xy, Et, nu, 1.0)
    ex, ey, gxy = 1.0e-4, -3.0e-5, 2.0e-5
    q = np.column_stack([ex * xy[:, 0] + 0.5 * gxy * xy[:, 1],
                         ey * xy[:, 1] + 0.5 * gxy * xy[:, 0]]).ravel()
    D = Et / (1 - nu**2) * np.array([[1, nu, 0], [nu, 1, 0], [0, 0, (1 - nu) / 2]])
    eps = np.array([ex, ey, gxy])
    area = 1.3 * 2.1
    assert 0.5 * q @ k @ q == pytest.approx(0.5 * eps @ D @ eps * area, rel=1e-12)
    scale = np.abs(k).max()
    for rigid in (np.tile([1.0, 0.0], 4), np.tile([0.0, 1.0], 4),
                  np.column_stack([-xy[:, 1], xy[:, 0]]).ravel()):
        assert np.abs(k @ rigid).max() <= 1e-12 * scale * np.abs(rigid).max()


def test_pure_in_plane_bending_of_a_rectangle_is_exact():
    # Wilson's incompatible modes represent pure bending of a rectangle exactly: equal and
    # opposite end couples give the beam's end rotation M a / (E I) for a strip of length a.
    a, h, Et = 4.0, 1.0, 1.0e9
    xy = np.array([[0, 0], [a, 0], [a, h], [0, h]], float)
    k = membrane_stiffness(xy, Et, 0.0, 1.0)
    # hold the left edge (u1 = u4 = 0, v1 = 0), couple on the right edge by axial forces
    free = [2, 3, 4, 5, 7]                       # u2, v2, u3, v3, v4
    F = 1.0e5
    f = np.zeros(8)
    f[2], f[4] = F, -F                           # tension at the bottom, compression at the top
    u = np.zeros(8)
    u[free] = np.linalg.solve(k[np.ix_(free, free)], f[free])
    theta = (u[2] - u[4]) / h
    M, I = F * h, h**3 / 12
    assert theta == pytest.approx(M * a / (Et * I), rel=1e-9)


def test_sway_about_bottom_face_bearings_lowers_f1_by_the_hand_value(beam_free_bridge):
    # Every girder held along the span at its bottom face: the superstructure translates by
    # d theta(0) with the end rotation, a rotary inertia M d^2 on it. On the sine mode
    # Rayleigh's quotient gives f1 lower by 1 - 1 / sqrt(1 + 2 (pi d / L)^2) (assembly.
    # sway_inertia's note); the downstand form gets it from its own in-plane inertia. The
    # neutral-axis restraint (no fixed bearing given) is the reference. Tolerance 0.1 % of f1:
    # the rotary inertia of the sections themselves differs between the two restraints.
    free_b = beam_free_bridge
    held = free_b.replace(sway_girders=tuple(range(free_b.n_girders)))
    f_free = solve_modes(assemble(free_b), 1).frequencies_hz[0]
    f_held = solve_modes(assemble(held), 1).frequencies_hz[0]
    g = free_b.girders[0]
    d = g.z_na_m
    hand = 1 - 1 / np.sqrt(1 + 2 * (np.pi * d / free_b.span_m) ** 2)
    assert 1 - f_held / f_free == pytest.approx(hand, abs=1e-3)


@pytest.fixture
def beam_free_bridge():
    """Three identical composite lines 2 m apart, so that the membrane and the transverse
    members are present: the membrane carries the deck between the lines (its E t over the
    2 m spacing is A_D E), the two fascia lines half of A_D each as strips."""
    m, _, _ = composite_line(16)
    b = m.bridge
    g0 = b.girders[0]
    gs = tuple(dataclasses.replace(g0, name=f"G{k + 1}", y_m=2.0 * k,
                                   strip_A_m2=A_D / 2 if k in (0, 2) else 0.0)
               for k in range(3))
    return b.replace(girders=gs, membrane=Membrane(E * A_D / (2.0 * 0.25), 0.2, 0.25),
                     transverse=TransverseSlab(2.6e10, 0.25, 1.1e10))


def _engineering_doc():
    return {
        "bridge": {"name": "t", "span": "60 ft"},
        "deck": {"thickness": "8 in", "density": "150 lb/ft^3", "fc": "4 ksi",
                 "overhang_left": "3 ft", "overhang_right": "3 ft"},
        "girder_layout": {"spacings": ["8 ft", "8 ft"]},
        "girder_lines": [{"section": "W33X130"}] * 3,
        "mesh": {"n_long": 12, "form": "downstand"},
    }


def test_engineering_form_compiles_the_downstand_section():
    # The compiled steel, offsets and strips rebuild the engineer's transformed section: with
    # the tributary width as the strip (what the plane form uses) the composite inertia
    # ED - ES^2 / EA equals the plane form's I to 1e-9.
    b = bridge_from_dict(_engineering_doc())
    m = b.membrane
    assert b.form == "downstand" and m is not None
    g = b.girders[1]
    trib = 8 * 0.3048
    A = g.steel_A_m2 + m.E_pa / g.E_pa * m.thickness_m * trib
    ES = g.steel_A_m2 * g.steel_offset_m
    ED = g.steel_I_m4 + g.steel_A_m2 * g.steel_offset_m**2 + g.strip_I_m4
    assert ED - ES**2 / A == pytest.approx(g.I_m4, rel=1e-9)
    assert g.steel_offset_m + g.steel_zc_m - ES / A == pytest.approx(g.z_na_m, rel=1e-9)


@pytest.mark.parametrize("change, field", [
    (lambda d: d.__setitem__("composite", {"fraction": "50 %"}), "composite.fraction"),
    (lambda d: d["mesh"].__setitem__("form", "upstand"), "mesh.form"),
])
def test_downstand_input_errors_name_the_field(change, field):
    doc = copy.deepcopy(_engineering_doc())
    change(doc)
    with pytest.raises(InputError) as err:
        bridge_from_dict(doc, file="b.toml")
    assert field in str(err.value)

