"""Where the independent truth's model-form gap comes from: the engineer's grillage against the
shell-deck truth of `generators/independent_truth.py`, mode by mode.

Three measurements per bridge of the independent set (the null truth, production mesh 0.6 m):

1. **Mode pairing.** The first modes of the truth and of the engineer's grillage
   (`data/independent_truth/ind_*.toml`), paired by the modal assurance criterion of their
   vertical deck shapes at the truth's deck nodes (the grillage read through its load-transfer
   operator), and the frequency gap ``model / truth - 1`` of each pair. A gap table that pairs
   modes by order is right only where the MAC of the pair is near 1.
2. **Horizontal inertia.** The truth again with every mass acting vertically only (the shell's
   density moved to vertical nodal masses, the line and barrier masses without their x and y
   components). The truth's deck and girders move along the span as the composite sections
   rotate about bottom-flange bearings (one line fixed), and across it in the torsional modes; a
   plane grillage (vertical translation and two rotations per node) has no such inertia. The
   first frequency's share is checked against a hand formula (:func:`sway_drop`).
3. **Transverse and torsional stiffness.** The grillage's frequencies as its transverse slab
   strips (EI and GJ together, ``TransverseSlab.stiffness_factor``) and its girders' St Venant
   J are scaled, to see whether any member property of a plane grillage reaches the truth's
   torsional modes.
4. **The deck's membrane coupling.** The truth (vertical masses only) again with the girders
   moved up to the deck's mid-surface with the engineer's composite inertia
   (:func:`concentric`): a continuous shell plate on concentric beams, which a plane grillage
   idealises.
5. **Mesh convergence and the drilling rotation.** The truth (vertical masses only) at 1.2 and
   0.6 m elements, with the girders' plan rotation free (version 1.3) and tied to the shell's
   drilling rotation (version 1.2, ``Options(tie_plan_rotation=True)``). A model-form
   difference converges with the mesh; a penalty artifact grows with it.
6. **The downstand grillage** (``[mesh] form = "downstand"``, the engineer's file otherwise
   unchanged) against the truth with vertical masses only.

Run: ``python benchmarks/truth_model_form.py [ind_045ft ind_080ft_skew ind_120ft_plate]``
(about 8 min; OpenSeesPy). It prints its figures; nothing is written.
"""
from __future__ import annotations

import dataclasses
import math
import sys
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "generators"))

import independent_truth as IT  # noqa: E402

from grillage_lib.assembly import assemble  # noqa: E402
from grillage_lib.files.bridge_file import bridge_from_dict, load_bridge  # noqa: E402
from grillage_lib.loads import point_operator  # noqa: E402
from grillage_lib.modal import solve_modes  # noqa: E402

N_MODES = 6
DX = 0.6                 # the truth's production mesh (m)


def mac(a, b):
    """Modal assurance criterion of two real shapes."""
    return float((a @ b) ** 2 / ((a @ a) * (b @ b)))


def truth(dr, vertical_mass_only=False, opt=None, dx=None):
    """The null truth's model (:func:`independent_truth.solve_truth`), optionally with every
    mass acting vertically only."""
    import openseespy.opensees as ops
    opt = opt or IT.Options()
    dx = dx or DX
    if not vertical_mass_only:
        return IT.solve_truth(dr, opt, [], dx)
    build, section, mass = IT.build_opensees, ops.section, ops.mass

    def section_without_density(*a):
        a = list(a)
        if a[0] == "ElasticMembranePlateSection":
            a[-1] = 0.0
        return section(*a)

    def build_vertical(dr_, opt, dx):
        ops.section, ops.mass = section_without_density, (lambda *a: None)
        try:
            b = build(dr_, opt, dx)
        finally:
            ops.section, ops.mass = section, mass
        for n, m in b.mass.items():          # every node's whole mass, shell's included
            if m > 0:
                ops.mass(n, 0.0, 0.0, m, 0.0, 0.0, 0.0)
        return b

    IT.build_opensees = build_vertical
    try:
        return IT.solve_truth(dr, opt, [], dx)
    finally:
        IT.build_opensees = build


def concentric(dr, eb):
    """The truth's drawings with every girder moved up to the deck's mid-surface and given the
    engineer's composite flexural inertia less the slab strip the shell already carries
    (``I - (E_c / E_s) b t^3 / 12``, ``b`` the tributary width), its own St Venant J: the deck
    plate and the beams then bend about one level, so the shell's membrane no longer couples
    the girders' bending (as in a plane grillage), while the deck stays a continuous plate and
    the bearings stay at the bottom flange."""
    ys = np.asarray(dr.ys, float)
    trib = np.empty(len(ys))
    for k in range(len(ys)):
        left = dr.oh_left if k == 0 else 0.5 * (ys[k] - ys[k - 1])
        right = dr.oh_right if k == len(ys) - 1 else 0.5 * (ys[k + 1] - ys[k])
        trib[k] = left + right
    steel = tuple(dataclasses.replace(s, I=g.I_m4 - dr.E_c / dr.E_s * b * dr.t ** 3 / 12)
                  for s, g, b in zip(dr.steel, eb.girders, trib))
    return dataclasses.replace(dr, steel=steel)


def truth_concentric(dr, eb, vertical_mass_only=False):
    """The truth with concentric girders (:func:`concentric`)."""
    make = IT.make_mesh

    def level(dr_, dx):
        m = make(dr_, dx)
        m.z_g = tuple(0.0 for _ in m.z_g)
        return m

    IT.make_mesh = level
    try:
        return truth(concentric(dr, eb), vertical_mass_only)
    finally:
        IT.make_mesh = make


def grillage_shapes_at(model, modes, xy):
    """Vertical deck displacement of the grillage's modes at points ``xy`` (n, 2)."""
    d, c = point_operator(model.grid, xy[:, 0], xy[:, 1])
    full = np.array([model.expand(modes.shapes[:, k]) for k in range(modes.shapes.shape[1])]).T
    return np.einsum("pj,pjk->pk", c, full[d])


def sway_drop(bridge):
    """First-frequency drop from the superstructure's sway along the span, by hand: with one
    bearing line fixed at the bottom face, the neutral axis (height ``d`` above it, the girders'
    mass-weighted ``z_na_m``) translates by ``d w'(0)``; in the sine mode ``w = w0 sin(pi x/L)``
    the sway's kinetic energy over the bending one is ``2 (pi d / L)^2`` (the whole mass moves
    by ``d pi w0 / L`` against a mean square ``w0^2 / 2``), so Rayleigh's quotient lowers f1 by
    ``1 - 1 / sqrt(1 + 2 (pi d / L)^2)``. Returns (drop, d)."""
    m = sum(g.mass_kg_m for g in bridge.girders)
    d = sum(g.mass_kg_m * g.z_na_m for g in bridge.girders) / m
    ratio = 2.0 * (math.pi * d / bridge.span_m) ** 2
    return 1.0 - 1.0 / math.sqrt(1.0 + ratio), d


def on_deck(bridge, xy, margin=0.3):
    s = xy[:, 0] - xy[:, 1] * math.tan(bridge.skew_rad)
    return ((s > margin) & (s < bridge.span_m - margin) & (xy[:, 1] >= bridge.left_edge_m)
            & (xy[:, 1] <= bridge.right_edge_m))


def main(names):
    warnings.simplefilter("ignore")
    for name in names:
        dr = IT.read_drawings(ROOT / "data" / "independent_truth" / f"{name}.toml")
        eb = load_bridge(ROOT / "data" / "independent_truth" / f"{name}.toml")
        model = assemble(eb)
        gm = solve_modes(model, N_MODES)
        tm = truth(dr)
        xy = tm.built.xy_deck
        inside = on_deck(eb, xy)
        Wg = grillage_shapes_at(model, gm, xy[inside])
        Wt = tm.phi_deck[inside, :N_MODES]
        print(f"{name}: truth f = {np.round(tm.freqs_hz[:N_MODES], 3)} Hz; "
              f"grillage f = {np.round(gm.frequencies_hz[:N_MODES], 3)} Hz")
        for i in range(3):
            macs = [mac(Wt[:, i], Wg[:, k]) for k in range(N_MODES)]
            k = int(np.argmax(macs))
            print(f"  1. truth mode {i + 1} ({tm.freqs_hz[i]:.3f} Hz) pairs with grillage mode "
                  f"{k + 1} ({gm.frequencies_hz[k]:.3f} Hz), MAC {macs[k]:.3f}: gap "
                  f"{100 * (gm.frequencies_hz[k] / tm.freqs_hz[i] - 1):+.1f} %")
        tv = truth(dr, vertical_mass_only=True)
        f0, fv = tm.freqs_hz[:3], tv.freqs_hz[:3]
        print(f"  2. truth with vertical masses only: f1-3 = {np.round(fv, 3)} Hz, "
              f"{np.round(100 * (fv / f0 - 1), 2)} % above the truth's; the grillage's gap to it "
              f"{np.round(100 * (gm.frequencies_hz[:3] / fv - 1), 1)} %")
        drop, d_na = sway_drop(eb)
        print(f"     hand: the superstructure sways along the span by d theta(0) about the "
              f"fixed bottom-flange bearing (d = {d_na:.3f} m, the neutral axis above it): "
              f"f1 lower by {100 * drop:.2f} %, against {100 * (1 - f0[0] / fv[0]):.2f} % "
              f"measured")
        rows = []
        for slab in (1.0, 2.0, 3.0):
            for gj in (1.0, 2.0, 4.0):
                tr = dataclasses.replace(eb.transverse,
                                         stiffness_factor=eb.transverse.stiffness_factor * slab)
                gs = tuple(dataclasses.replace(g, J_m4=g.J_m4 * gj) for g in eb.girders)
                fr = solve_modes(assemble(eb.replace(transverse=tr, girders=gs)), 3).frequencies_hz
                rows.append((slab, gj, 100 * (fr / f0 - 1)))
        print("  3. grillage gap to the truth (f1, f2, f3, %) with the slab strips x s and the "
              "girders' J x j:")
        for slab, gj, g in rows:
            print(f"       s {slab:.0f}, j {gj:.0f}: {g[0]:+6.1f} {g[1]:+6.1f} {g[2]:+6.1f}")
        tc = truth_concentric(dr, eb, vertical_mass_only=True)
        fc = tc.freqs_hz[:3]
        print(f"  4. the truth (vertical masses only) with the girders concentric with the deck "
              f"(no membrane coupling of their bending): f1-3 = {np.round(fc, 3)} Hz, "
              f"{np.round(100 * (fc / fv - 1), 1)} % from the eccentric truth's; the grillage's "
              f"gap to it {np.round(100 * (gm.frequencies_hz[:3] / fc - 1), 1)} %")
        for tie in (False, True):
            fs = [truth(dr, True, IT.Options(tie_plan_rotation=tie), dx).freqs_hz[:3]
                  for dx in (1.2, 0.6)]
            print(f"  5. plan rotation {'tied to the drilling DOF' if tie else 'free'}: f1-3 at "
                  f"1.2 m {np.round(fs[0], 3)}, at 0.6 m {np.round(fs[1], 3)} Hz "
                  f"({np.round(100 * (fs[1] / fs[0] - 1), 1)} %)")
        doc = IT.tomllib.loads((ROOT / "data" / "independent_truth" / f"{name}.toml").read_text())
        doc.setdefault("mesh", {})["form"] = "downstand"
        fd = solve_modes(assemble(bridge_from_dict(doc, file=name)), 3).frequencies_hz
        print(f"  6. the downstand grillage: f1-3 = {np.round(fd, 3)} Hz, gap to the truth "
              f"with vertical masses only {np.round(100 * (fd / fv - 1), 1)} % (the plane "
              f"grillage's {np.round(100 * (gm.frequencies_hz[:3] / fv - 1), 1)} %)")
        sys.stdout.flush()


if __name__ == "__main__":
    main(sys.argv[1:] or ["ind_045ft", "ind_080ft_skew", "ind_120ft_plate"])
