"""Reading and validating bridge files (TOML).

Two forms are accepted:

* the **explicit form** (member properties per girder line), specified in the book's user guide, "Your own bridge file";
* the **engineering form** (deck, sections, barriers, overlay, ...) which
  :mod:`grillage_lib.files.engineering` compiles into the explicit form first.

Every problem is reported as one :class:`~grillage_lib.units.InputError` naming the file, the
field and what was expected.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..bridge import (Bridge, Damping, Diaphragm, GirderLine, Membrane, StiffnessModifier,
                      TransverseSlab)
from ..units import InputError, parse_quantity
from .common import check_keys as _check_keys, read_toml  # noqa: F401  (read_toml re-exported)

_TOP_KEYS = {"bridge", "girders", "transverse", "mesh", "damping", "supports", "diaphragms",
             "modifiers", "membrane", "provenance"}
# tables that belong to the engineering form only (compiled by files/engineering.py)
_ENGINEERING_KEYS = {"deck", "girder_lines", "girder_layout", "sections", "barriers", "overlay",
                     "composite", "materials"}
_BRIDGE_KEYS = {"name", "span", "skew", "deck_left_y", "deck_right_y", "notes"}
_GIRDER_KEYS = {"name", "y", "E", "I", "G", "J", "mass", "polar_mass", "z_na", "depth", "notes",
                "steel_A", "steel_I", "steel_offset", "steel_zc", "steel_mass", "strip_A",
                "strip_I"}
# the downstand form's girder keys: (key, family, required)
_DOWNSTAND_KEYS = (("steel_A", "area", True), ("steel_I", "inertia", True),
                   ("steel_offset", "length", True), ("steel_zc", "length", True),
                   ("steel_mass", "mass_per_length", False), ("strip_A", "area", False),
                   ("strip_I", "inertia", False))
_MEMBRANE_KEYS = {"E", "poisson", "thickness", "notes"}
_TRANSVERSE_KEYS = {"E", "thickness", "G", "stiffness_factor"}
_MESH_KEYS = {"n_long", "x_nodes", "mass", "form"}
_DAMPING_KEYS = {"model", "ratio", "modes"}
_SUPPORT_KEYS = {"rotational_stiffness", "fixed_along_span"}


def _req(table, key, file, where):
    if key not in table:
        raise InputError(file, f"{where}.{key}", "this required key")
    return table[key]


def load_bridge(path) -> Bridge:
    """Read a bridge file of either form and return a validated :class:`Bridge`.

    Parameters
    ----------
    path : str or path
        A TOML bridge file, explicit or engineering form (the book's "Bridge file" page).

    Returns
    -------
    Bridge
        The validated bridge.
    """
    doc = read_toml(path)
    return bridge_from_dict(doc, file=str(path))


def is_engineering_form(doc: dict) -> bool:
    return "deck" in doc or "girder_lines" in doc


def bridge_from_dict(doc: dict, file: str | None = None) -> Bridge:
    """Build a :class:`Bridge` from a parsed bridge document (either form).

    Parameters
    ----------
    doc : dict
        The parsed document (the book's "Bridge file" page).
    file : str, optional
        The file named in errors.

    Returns
    -------
    Bridge
        The validated bridge.
    """
    if not isinstance(doc, dict) or not doc:
        raise InputError(file, "(file)", "a bridge document with a [bridge] table")
    if is_engineering_form(doc):
        from .engineering import engineering_to_explicit
        doc = engineering_to_explicit(doc, file=file)
    return _explicit(doc, file)


def _explicit(doc: dict, file) -> Bridge:
    stray = sorted(set(doc) & _ENGINEERING_KEYS)
    if stray:
        raise InputError(file, stray[0], "no engineering-form table in an explicit-form file "
                         "(one with [[girders]]): write the engineering form with [deck] and "
                         "[[girder_lines]], or give the member properties under [[girders]]")
    _check_keys(doc, _TOP_KEYS, file, "")
    for key in ("diaphragms", "modifiers"):
        if key in doc and not isinstance(doc[key], list):
            raise InputError(file, key, f"an array of tables, written [[{key}]]")
    b = _req(doc, "bridge", file, "")
    _check_keys(b, _BRIDGE_KEYS, file, "bridge")
    name = str(b.get("name", Path(file).stem if file else "bridge"))
    span = parse_quantity(_req(b, "span", file, "bridge"), "length", file=file,
                          field="bridge.span", positive=True)
    skew = parse_quantity(b.get("skew", "0 deg"), "angle", file=file, field="bridge.skew")
    if not abs(skew) < math.radians(60):
        raise InputError(file, "bridge.skew", "a skew angle between -60 deg and 60 deg",
                         b.get("skew"))

    girders_doc = _req(doc, "girders", file, "")
    if not isinstance(girders_doc, list) or not girders_doc:
        raise InputError(file, "girders", "one or more [[girders]] tables")
    girders = []
    for k, g in enumerate(girders_doc):
        where = f"girders[{k}]"
        _check_keys(g, _GIRDER_KEYS, file, where)

        def q(key, fam, default=None, **kw):
            val = g.get(key, default) if default is not None else _req(g, key, file, where)
            return parse_quantity(val, fam, file=file, field=f"{where}.{key}", **kw)

        gname = str(g.get("name", f"G{k + 1}"))
        down = {}
        for key, fam, _ in _DOWNSTAND_KEYS:
            if key in g:
                down[key] = q(key, fam, positive=key in ("steel_A", "steel_I", "steel_zc"),
                              nonnegative=key not in ("steel_A", "steel_I", "steel_zc"))
        girders.append(GirderLine(
            name=gname,
            y_m=q("y", "length"),
            E_pa=q("E", "modulus", positive=True),
            I_m4=q("I", "inertia", positive=True),
            G_pa=q("G", "modulus", positive=True),
            J_m4=q("J", "inertia", positive=True),
            mass_kg_m=q("mass", "mass_per_length", positive=True),
            polar_mass_kg_m=q("polar_mass", "polar_mass", "0 kg*m", nonnegative=True),
            z_na_m=q("z_na", "length", "nan m") if "z_na" in g else float("nan"),
            depth_m=q("depth", "length", positive=True) if "depth" in g else float("nan"),
            **{f: down[key] for key, f in (
                ("steel_A", "steel_A_m2"), ("steel_I", "steel_I_m4"),
                ("steel_offset", "steel_offset_m"), ("steel_zc", "steel_zc_m"),
                ("steel_mass", "steel_mass_kg_m"), ("strip_A", "strip_A_m2"),
                ("strip_I", "strip_I_m4")) if key in down},
        ))
    ys = np.array([g.y_m for g in girders])
    if np.any(np.diff(ys) <= 0):
        k = int(np.argmax(np.diff(ys) <= 0)) + 1
        raise InputError(file, f"girders[{k}].y",
                         "girder lines in increasing order of y with distinct positions",
                         girders_doc[k].get("y"))
    names = [g.name for g in girders]
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise InputError(file, "girders.name", "a distinct name for every girder line", dup)

    transverse = None
    if "transverse" in doc:
        t = doc["transverse"]
        _check_keys(t, _TRANSVERSE_KEYS, file, "transverse")
        E_t = parse_quantity(_req(t, "E", file, "transverse"), "modulus", file=file,
                             field="transverse.E", positive=True)
        transverse = TransverseSlab(
            E_pa=E_t,
            thickness_m=parse_quantity(_req(t, "thickness", file, "transverse"), "length",
                                       file=file, field="transverse.thickness", positive=True),
            G_pa=parse_quantity(t["G"], "modulus", file=file, field="transverse.G",
                                positive=True) if "G" in t else E_t / 2.4,
            stiffness_factor=parse_quantity(t.get("stiffness_factor", 1.0), "ratio", file=file,
                                            field="transverse.stiffness_factor", positive=True),
        )
    elif len(girders) > 1:
        raise InputError(file, "transverse", "a [transverse] table when there is more than "
                         "one girder line")

    mesh = doc.get("mesh", {})
    _check_keys(mesh, _MESH_KEYS, file, "mesh")
    if "x_nodes" in mesh:
        xs = mesh["x_nodes"]
        if not isinstance(xs, list) or len(xs) < 2:
            raise InputError(file, "mesh.x_nodes", "a list of at least two positions with units")
        x_nodes = np.array([parse_quantity(v, "length", file=file, field=f"mesh.x_nodes[{i}]",
                                           nonnegative=True) for i, v in enumerate(xs)])
        if np.any(np.diff(x_nodes) <= 0):
            raise InputError(file, "mesh.x_nodes", "strictly increasing positions")
        if abs(x_nodes[0]) > 1e-9 * span or abs(x_nodes[-1] - span) > 1e-6 * span:
            raise InputError(file, "mesh.x_nodes",
                             f"positions from 0 to the span ({span:.6g} m), both bearing lines")
        x_nodes[0], x_nodes[-1] = 0.0, span
    else:
        n_long = mesh.get("n_long", 20)
        if isinstance(n_long, bool) or not isinstance(n_long, int) or n_long < 2:
            raise InputError(file, "mesh.n_long", "a whole number of elements >= 2", n_long)
        x_nodes = np.linspace(0.0, span, n_long + 1)
    mass_model = mesh.get("mass", "consistent")
    if mass_model not in ("consistent", "lumped"):
        raise InputError(file, "mesh.mass", "'consistent' or 'lumped'", mass_model)
    form = mesh.get("form", "plane")
    if form not in ("plane", "downstand"):
        raise InputError(file, "mesh.form", "'plane' (a grillage of transformed sections) or "
                         "'downstand' (the deck's membrane with the girders below it)", form)
    membrane = None
    if form == "downstand":
        for k, g in enumerate(girders_doc):
            for key, _, required in _DOWNSTAND_KEYS:
                if required and key not in g:
                    raise InputError(file, f"girders[{k}].{key}", "this key of the downstand "
                                     "form (mesh.form = 'downstand')")
            if "steel_mass" in g and girders[k].steel_mass_kg_m > girders[k].mass_kg_m:
                raise InputError(file, f"girders[{k}].steel_mass", "at most the line's mass",
                                 g["steel_mass"])
        mb = _req(doc, "membrane", file, "")
        _check_keys(mb, _MEMBRANE_KEYS, file, "membrane")
        nu = parse_quantity(mb.get("poisson", 0.2), "ratio", file=file,
                            field="membrane.poisson", nonnegative=True)
        if not nu < 0.5:
            raise InputError(file, "membrane.poisson", "a Poisson's ratio in [0, 0.5)",
                             mb.get("poisson"))
        membrane = Membrane(
            E_pa=parse_quantity(_req(mb, "E", file, "membrane"), "modulus", file=file,
                                field="membrane.E", positive=True),
            poisson=nu,
            thickness_m=parse_quantity(_req(mb, "thickness", file, "membrane"), "length",
                                       file=file, field="membrane.thickness", positive=True))
    elif "membrane" in doc:
        raise InputError(file, "mesh.form", "'downstand' when the file has a [membrane] table",
                         form)

    damping = _damping(doc.get("damping", {}), file)

    sup = doc.get("supports", {})
    _check_keys(sup, _SUPPORT_KEYS, file, "supports")
    k_rot = parse_quantity(sup.get("rotational_stiffness", "0 N*m"), "rot_stiffness", file=file,
                           field="supports.rotational_stiffness", nonnegative=True)

    def edge(key):
        if key not in b:
            return None
        return parse_quantity(b[key], "length", file=file, field=f"bridge.{key}")

    left, right = edge("deck_left_y"), edge("deck_right_y")
    if left is not None and left > ys[0]:
        raise InputError(file, "bridge.deck_left_y", "a deck edge at or left of girder line 1",
                         b["deck_left_y"])
    if right is not None and right < ys[-1]:
        raise InputError(file, "bridge.deck_right_y",
                         "a deck edge at or right of the last girder line", b["deck_right_y"])

    diaphragms = []
    for i, d in enumerate(doc.get("diaphragms", [])):
        where = f"diaphragms[{i}]"
        _check_keys(d, {"x", "E", "I", "G", "J", "notes"}, file, where)
        x = parse_quantity(_req(d, "x", file, where), "length", file=file, field=f"{where}.x",
                           nonnegative=True)
        if x > span * (1 + 1e-9):
            raise InputError(file, f"{where}.x", "a position on the span", d["x"])
        E = parse_quantity(_req(d, "E", file, where), "modulus", file=file, field=f"{where}.E",
                           positive=True)
        I = parse_quantity(_req(d, "I", file, where), "inertia", file=file, field=f"{where}.I",
                           positive=True)
        J = parse_quantity(d.get("J", "0 m^4"), "inertia", file=file, field=f"{where}.J",
                           nonnegative=True)
        if J > 0 and "G" not in d:
            raise InputError(file, f"{where}.G", "a shear modulus for the diaphragm's torsion "
                             "constant J (or leave J out)")
        G = parse_quantity(d.get("G", "1 Pa"), "modulus", file=file, field=f"{where}.G",
                           positive=True)
        # a diaphragm acts at the nearest cross-section; one far from every cross-section
        # (more than a quarter of the local spacing) would be misplaced: ask for a node there
        i_near = int(np.argmin(np.abs(x_nodes - x)))
        local = np.min(np.diff(x_nodes)[max(i_near - 1, 0):i_near + 1])
        if abs(x_nodes[i_near] - x) > 0.25 * local:
            raise InputError(file, f"{where}.x", "a position at a cross-section of the mesh "
                             f"(nearest is {x_nodes[i_near]:.6g} m): add it to mesh.x_nodes",
                             d["x"])
        diaphragms.append(Diaphragm(x_m=x, EI_nm2=E * I, GJ_nm2=G * J))

    modifiers = []
    tmp = Bridge(name=name, span_m=span, girders=tuple(girders), x_nodes_m=x_nodes)
    sway = []
    fixed = sup.get("fixed_along_span", [])
    if not isinstance(fixed, list):
        raise InputError(file, "supports.fixed_along_span", "a list of girder names (the "
                         "bearings fixed along the span at the first bearing line)", fixed)
    for gname in fixed:
        try:
            gk = tmp.girder_index(gname)
        except KeyError as exc:
            raise InputError(file, "supports.fixed_along_span", str(exc)) from None
        if not (np.isfinite(girders[gk].z_na_m) and girders[gk].z_na_m > 0):
            raise InputError(file, f"girders[{gk}].z_na", "the neutral axis above the bottom "
                             "face of a girder in supports.fixed_along_span (the bearing's "
                             "height below it)")
        if gk in sway:
            raise InputError(file, "supports.fixed_along_span", "each girder once", gname)
        sway.append(gk)
    for i, m in enumerate(doc.get("modifiers", [])):
        where = f"modifiers[{i}]"
        _check_keys(m, {"girder", "x_start", "x_end", "stiffness_factor", "notes"}, file, where)
        try:
            gk = tmp.girder_index(_req(m, "girder", file, where))
        except KeyError as exc:
            raise InputError(file, f"{where}.girder", str(exc)) from None
        x0 = parse_quantity(_req(m, "x_start", file, where), "length", file=file,
                            field=f"{where}.x_start", nonnegative=True)
        x1 = parse_quantity(_req(m, "x_end", file, where), "length", file=file,
                            field=f"{where}.x_end", positive=True)
        if not x1 > x0:
            raise InputError(file, f"{where}.x_end", "a position beyond x_start", m["x_end"])
        f = parse_quantity(_req(m, "stiffness_factor", file, where), "ratio", file=file,
                           field=f"{where}.stiffness_factor", positive=True)
        modifiers.append(StiffnessModifier(gk, x0, x1, f))

    return Bridge(name=name, span_m=span, girders=tuple(girders), x_nodes_m=x_nodes,
                  skew_rad=skew, transverse=transverse, damping=damping, mass_model=mass_model,
                  deck_left_y_m=left, deck_right_y_m=right, bearing_rot_stiffness_nm_rad=k_rot,
                  sway_girders=tuple(sway), diaphragms=tuple(diaphragms),
                  modifiers=tuple(modifiers), form=form, membrane=membrane,
                  source=str(file or ""))


def _damping(d, file) -> Damping:
    _check_keys(d, _DAMPING_KEYS, file, "damping")
    model = d.get("model", "rayleigh")
    if model not in ("rayleigh", "modal", "stiffness", "caughey"):
        raise InputError(file, "damping.model", "rayleigh, modal, stiffness or caughey", model)
    ratio = parse_quantity(d.get("ratio", "2 %"), "ratio", file=file, field="damping.ratio",
                           nonnegative=True)
    if ratio >= 1:
        raise InputError(file, "damping.ratio", "a ratio below 100 % (underdamped)",
                         d.get("ratio"))
    modes = d.get("modes", [1, 2])
    if not isinstance(modes, list) or not all(isinstance(m, int) and not isinstance(m, bool)
                                              and m >= 1 for m in modes):
        raise InputError(file, "damping.modes", "a list of mode numbers >= 1", modes)
    if model == "rayleigh" and len(modes) != 2:
        raise InputError(file, "damping.modes", "two mode numbers for rayleigh damping", modes)
    if len(set(modes)) != len(modes):
        raise InputError(file, "damping.modes", "distinct mode numbers", modes)
    return Damping(model=model, ratio=ratio, modes=tuple(modes))
