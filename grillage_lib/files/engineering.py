"""The engineering form of a bridge file: what an engineer reads off the plans.

:func:`engineering_to_explicit` compiles it into the explicit form (the book's "Your own bridge file"; member
properties per girder line, every value a string with its unit), which
:mod:`grillage_lib.files.bridge_file` then parses like any explicit file.  The form is documented,
with a full example, in ``data/bridges/README.md``; the rules, briefly:

* every girder line is a composite T-beam (thesis 3.1.1): the steel section with the slab over
  its effective width, transformed by the modular ratio n = E_steel / E_deck
  (:func:`grillage_lib.sections.composite_section`);
* its torsion constant is J_girder + J_slab (thesis eq. 3.1), J_slab = b d^3/6 over the
  tributary width b (thesis eq. 3.2; Hambly), converted to steel units by G_deck / G_steel;
* its mass per length is the steel, the slab over the tributary width (between mid-spacings,
  out to the deck edge for the fascia lines), the haunch, the overlay over the part of the
  tributary width between the barriers' inner faces, and the barriers on its side
  (thesis 4.8 item 2);
* a barrier with ``acts = true`` adds its stiffness to the fascia girder linearly (thesis 4.8
  item 2): E_b I_b / E_steel about its own axis, or its composite contribution;
* the transverse slab strips have the deck's modulus and the deck thickness (with a composite
  overlay: the bending-equivalent thickness of deck + overlay, thesis 4.8 item 3).

Every problem raises one :class:`~grillage_lib.units.InputError` naming the file, the field and
what was expected.
"""
from __future__ import annotations

import math

from .. import sections as S
from ..units import G_ACC, InputError, parse_quantity, ureg
from .common import check_keys

_TOP = {"bridge", "materials", "deck", "composite", "sections", "girder_layout", "girder_lines",
        "barriers", "diaphragms", "mesh", "damping", "supports", "modifiers", "provenance"}
_BRIDGE = {"name", "span", "skew", "year_built", "notes"}
_MATERIALS = {"steel_E", "steel_poisson", "steel_density", "notes"}
_DECK = {"thickness", "haunch", "density", "fc", "E", "K1", "poisson", "overhang_left",
         "overhang_right", "overlay_thickness", "overlay_density", "overlay_composite",
         "overlay_E", "notes"}
_COMPOSITE = {"modular_ratio", "effective_width", "fraction", "notes"}
_PLATE = {"top_flange_width", "top_flange_thickness", "web_depth", "web_thickness",
          "bottom_flange_width", "bottom_flange_thickness", "density", "notes"}
_LAYOUT = {"spacings", "notes"}
_LINE = {"name", "y", "section", "haunch", "extra_mass", "I", "J", "mass", "z_na", "notes"}
_BARRIER = {"side", "profile", "area", "density", "mass", "width", "E", "I", "centroid_height",
            "acts", "stiffness_fraction", "composite", "notes"}
_DIAPHRAGM = {"x", "section", "E", "I", "G", "J", "notes"}
_MESH = {"n_long", "x_nodes", "mass", "form", "notes"}
_PASS_THROUGH = ("damping", "supports", "modifiers")

_MASS_EXAMPLE = ('a mass per length such as "305 lb/ft" or "450 kg/m", or a weight per length '
                 'such as "0.305 kip/ft"')
_DENSITY_EXAMPLE = ('a density such as "145 lb/ft^3" or "2320 kg/m^3", or a unit weight such '
                    'as "0.145 kip/ft^3"')


# ---- small validators ----------------------------------------------------------------------
def _table(value, file, where, allowed, required=True):
    if value is None:
        if required:
            raise InputError(file, where, "this required table")
        return {}
    return check_keys(value, allowed, file, where)


def _req(t, key, file, where):
    if key not in t:
        raise InputError(file, f"{where}.{key}", "this required key")
    return t[key]


def _q(t, key, family, file, where, default=None, **kw):
    """Parse t[key] (or ``default`` when absent; required when default is None)."""
    if key in t:
        val = t[key]
    elif default is not None:
        val = default
    else:
        raise InputError(file, f"{where}.{key}", "this required key")
    return parse_quantity(val, family, file=file, field=f"{where}.{key}", **kw)


def _bool(t, key, default, file, where):
    v = t.get(key, default)
    if not isinstance(v, bool):
        raise InputError(file, f"{where}.{key}", "true or false", v)
    return v


def _normalise_units(text: str) -> str:
    """pcf and kcf, common on plans, spelt out for pint."""
    return (text.replace("kcf", "kip/ft^3").replace("pcf", "lb/ft^3"))


def _mass_per_length(value, file, field):
    """A mass per length, or a weight per length converted with standard gravity."""
    if isinstance(value, str):
        value = _normalise_units(value)
    try:
        return parse_quantity(value, "mass_per_length", file=file, field=field,
                              nonnegative=True)
    except InputError as first:
        if "value >= 0" in first.expected:
            raise
        try:
            return parse_quantity(value, "force_per_length", file=file, field=field,
                                  nonnegative=True) / G_ACC
        except InputError as second:
            if "value >= 0" in second.expected:
                raise InputError(file, field, f"a value >= 0: {_MASS_EXAMPLE}", value) from None
            raise InputError(file, field, _MASS_EXAMPLE, value) from None


def _density(value, file, field):
    """A mass density, or a unit weight (force per volume) converted with standard gravity."""
    if isinstance(value, str):
        value = _normalise_units(value)
    try:
        return parse_quantity(value, "density", file=file, field=field, positive=True)
    except InputError as first:
        if "positive value" in first.expected or not isinstance(value, str):
            raise InputError(file, field, ("a positive value: " if "positive value"
                                           in first.expected else "") + _DENSITY_EXAMPLE,
                             value) from None
        try:
            q = ureg.Quantity(value.strip().replace("^", "**"))
            w = float(q.to("N/m**3").magnitude)
        except Exception:
            raise InputError(file, field, _DENSITY_EXAMPLE, value) from None
        if not (math.isfinite(w) and w > 0):
            raise InputError(file, field, f"a positive value: {_DENSITY_EXAMPLE}", value) from None
        return w / G_ACC


def _fmt(v: float, unit: str) -> str:
    return f"{v:.12g} {unit}"


# ---- sections ------------------------------------------------------------------------------
def _plate_section(t, file, where, name, steel_density):
    _table(t, file, where, _PLATE)
    dims = {k: _q(t, k, "length", file, where, positive=True)
            for k in ("top_flange_width", "top_flange_thickness", "web_depth", "web_thickness",
                      "bottom_flange_width", "bottom_flange_thickness")}
    rho = _density(t["density"], file, f"{where}.density") if "density" in t else steel_density
    for wk, tk in (("top_flange_width", "top_flange_thickness"),
                   ("bottom_flange_width", "bottom_flange_thickness")):
        if dims[tk] >= dims[wk]:
            raise InputError(file, f"{where}.{tk}", f"a flange thinner than it is wide "
                             f"({wk} = {t[wk]})", t[tk])
    if dims["web_thickness"] >= dims["web_depth"]:
        raise InputError(file, f"{where}.web_thickness", "a web thinner than it is deep",
                         t["web_thickness"])
    return S.plate_girder(dims["top_flange_width"], dims["top_flange_thickness"],
                          dims["web_depth"], dims["web_thickness"], dims["bottom_flange_width"],
                          dims["bottom_flange_thickness"], name=name, density=rho)


def _resolve_section(value, named, file, field, steel_density):
    """A section given as a [sections] name, an AISC W-shape name, or an inline plate table."""
    if isinstance(value, dict):
        return _plate_section(value, file, field, field, steel_density)
    if not isinstance(value, str) or not value.strip():
        raise InputError(file, field, "a section name: a [sections] table or an AISC W-shape "
                         "such as \"W36x150\"", value)
    if value in named:
        return named[value]
    try:
        return S.w_shape(value)
    except KeyError:
        hint = ", ".join(S.close_shape_names(value))
        extra = f"; [sections] tables: {', '.join(sorted(named))}" if named else ""
        raise InputError(file, field, "a [sections] table name or an AISC W-shape in the "
                         f"shipped table (closest: {hint}{extra})", value) from None


# ---- the compiler --------------------------------------------------------------------------
def engineering_to_explicit(doc: dict, file: str | None = None) -> dict:
    """Compile an engineering-form bridge document into the explicit form (a TOML-shaped dict
    whose values are strings with units, as in the book's "Your own bridge file")."""
    if not isinstance(doc, dict):
        raise InputError(file, "(file)", "a bridge document")
    if "girders" in doc or "transverse" in doc:
        key = "girders" if "girders" in doc else "transverse"
        raise InputError(file, key, "the engineering form ([deck], [[girder_lines]]) or the "
                         "explicit form ([[girders]], [transverse]), not both")
    _table(doc, file, "", _TOP)

    # [bridge]
    b = _table(doc.get("bridge"), file, "bridge", _BRIDGE)
    span = _q(b, "span", "length", file, "bridge", positive=True)
    skew = _q(b, "skew", "angle", file, "bridge", default="0 deg")
    if "year_built" in b and (isinstance(b["year_built"], bool)
                              or not isinstance(b["year_built"], int)):
        raise InputError(file, "bridge.year_built", "a year such as 1965", b["year_built"])

    # [materials]
    m = _table(doc.get("materials"), file, "materials", _MATERIALS, required=False)
    E_s = _q(m, "steel_E", "modulus", file, "materials", default="29000 ksi", positive=True)
    nu_s = _q(m, "steel_poisson", "ratio", file, "materials", default=S.STEEL_POISSON)
    if not 0 <= nu_s < 0.5:
        raise InputError(file, "materials.steel_poisson", "a Poisson's ratio in [0, 0.5)",
                         m.get("steel_poisson"))
    rho_s = (_density(m["steel_density"], file, "materials.steel_density")
             if "steel_density" in m else S.STEEL_DENSITY)
    G_s = E_s / (2.0 * (1.0 + nu_s))

    # [deck]
    d = _table(doc.get("deck"), file, "deck", _DECK)
    t = _q(d, "thickness", "length", file, "deck", positive=True)
    haunch = _q(d, "haunch", "length", file, "deck", default="0 m", nonnegative=True)
    rho_c = _density(_req(d, "density", file, "deck"), file, "deck.density")
    if ("fc" in d) == ("E" in d):
        raise InputError(file, "deck.fc", "exactly one of deck.fc (concrete strength, "
                         "E from AASHTO LRFD 5.4.2.4) and deck.E (modulus)",
                         "both" if "fc" in d else None)
    if "E" in d:
        E_c = _q(d, "E", "modulus", file, "deck", positive=True)
    else:
        fc = _q(d, "fc", "modulus", file, "deck", positive=True)
        K1 = _q(d, "K1", "ratio", file, "deck", default=1.0, positive=True)
        E_c = S.concrete_modulus(fc, rho_c, K1)
    nu_c = _q(d, "poisson", "ratio", file, "deck", default=0.2)
    if not 0 <= nu_c < 0.5:
        raise InputError(file, "deck.poisson", "a Poisson's ratio in [0, 0.5)", d.get("poisson"))
    G_c = E_c / (2.0 * (1.0 + nu_c))
    oh_left = _q(d, "overhang_left", "length", file, "deck", nonnegative=True)
    oh_right = _q(d, "overhang_right", "length", file, "deck", nonnegative=True)
    t_ov = _q(d, "overlay_thickness", "length", file, "deck", default="0 m", nonnegative=True)
    ov_comp = _bool(d, "overlay_composite", False, file, "deck")
    rho_ov = 0.0
    E_ov = E_c
    if t_ov > 0:
        rho_ov = _density(_req(d, "overlay_density", file, "deck"), file,
                          "deck.overlay_density")
        E_ov = _q(d, "overlay_E", "modulus", file, "deck", default=f"{E_c} Pa", positive=True)
    elif ov_comp:
        raise InputError(file, "deck.overlay_thickness", "a positive overlay thickness when "
                         "deck.overlay_composite = true", d.get("overlay_thickness"))

    # [composite]
    c = _table(doc.get("composite"), file, "composite", _COMPOSITE, required=False)
    if "modular_ratio" in c:
        n = c["modular_ratio"]
        if isinstance(n, bool) or not isinstance(n, (int, float)) or not n >= 1:
            raise InputError(file, "composite.modular_ratio", "a number >= 1 (E_steel / "
                             "E_deck), or omit it to compute it from the moduli", n)
        n = float(n)
    else:
        n = E_s / E_c
    rule = c.get("effective_width", "tributary")
    if rule not in S.EFFECTIVE_WIDTH_RULES:
        raise InputError(file, "composite.effective_width",
                         " or ".join(repr(r) for r in S.EFFECTIVE_WIDTH_RULES), rule)
    frac = _q(c, "fraction", "ratio", file, "composite", default="100 %", nonnegative=True)
    if frac > 1:
        raise InputError(file, "composite.fraction", "a composite fraction from 0 % "
                         "(non-composite) to 100 % (full composite action)", c.get("fraction"))

    # [sections.*]
    secs = doc.get("sections", {})
    if not isinstance(secs, dict):
        raise InputError(file, "sections", "[sections.NAME] tables of plate dimensions", secs)
    named = {}
    for key, st in secs.items():
        if not isinstance(st, dict):
            raise InputError(file, f"sections.{key}", "a table of plate dimensions", st)
        named[key] = _plate_section(st, file, f"sections.{key}", key, rho_s)

    # girder lines and their positions
    lines = doc.get("girder_lines")
    if not isinstance(lines, list) or not lines:
        raise InputError(file, "girder_lines", "one or more [[girder_lines]] tables, in order "
                         "of increasing y")
    layout = _table(doc.get("girder_layout"), file, "girder_layout", _LAYOUT, required=False)
    for k, g in enumerate(lines):
        _table(g, file, f"girder_lines[{k}]", _LINE)
    if "spacings" in layout:
        sp = layout["spacings"]
        if not isinstance(sp, list):
            raise InputError(file, "girder_layout.spacings", "a list of spacings with units, "
                             "from girder line 1", sp)
        if len(sp) != len(lines) - 1:
            raise InputError(file, "girder_layout.spacings", f"{len(lines) - 1} spacings for "
                             f"{len(lines)} [[girder_lines]]", f"{len(sp)} spacings")
        spacings = [parse_quantity(v, "length", file=file, field=f"girder_layout.spacings[{i}]",
                                   positive=True) for i, v in enumerate(sp)]
        for k, g in enumerate(lines):
            if "y" in g:
                raise InputError(file, f"girder_lines[{k}].y", "no y when girder_layout."
                                 "spacings gives the positions", g["y"])
        ys = [0.0]
        for s_ in spacings:
            ys.append(ys[-1] + s_)
    elif layout:
        raise InputError(file, "girder_layout.spacings", "this required key")
    else:
        ys = [_q(g, "y", "length", file, f"girder_lines[{k}]") for k, g in enumerate(lines)]
        for k in range(1, len(ys)):
            if not ys[k] > ys[k - 1]:
                raise InputError(file, f"girder_lines[{k}].y", "girder lines in order of "
                                 "increasing y with distinct positions", lines[k].get("y"))

    # barriers
    bars_doc = doc.get("barriers", [])
    if not isinstance(bars_doc, list):
        raise InputError(file, "barriers", "[[barriers]] tables", bars_doc)
    barriers = [_barrier(bd, file, f"barriers[{i}]", rho_c, E_c)
                for i, bd in enumerate(bars_doc)]

    left_edge, right_edge = ys[0] - oh_left, ys[-1] + oh_right
    ov_left = left_edge + sum(x["width"] for x in barriers if x["side"] == "left")
    ov_right = right_edge - sum(x["width"] for x in barriers if x["side"] == "right")
    if t_ov > 0 and not ov_right > ov_left:
        raise InputError(file, "barriers", "barrier widths that leave a roadway between them")
    t_eq = S.layered_slab_thickness(t, t_ov, E_ov / E_c) if ov_comp else t

    mesh = _table(doc.get("mesh"), file, "mesh", _MESH, required=False)
    downstand = mesh.get("form") == "downstand"
    if downstand:
        if frac < 1:
            raise InputError(file, "composite.fraction", "100 % in the downstand form (its "
                             "composite action comes from the geometry; partial interaction "
                             "is not modelled)", c.get("fraction"))
        if ov_comp:
            raise InputError(file, "deck.overlay_composite", "false in the downstand form (the "
                             "overlay counts as mass only)", d.get("overlay_composite"))
        for i, bar in enumerate(barriers):
            if bar["acts"] and bar["composite"]:
                raise InputError(file, f"barriers[{i}].composite", "false in the downstand "
                                 "form (a barrier acts there by its own bending only)", True)

    girders = []
    nl = len(lines)
    for k, g in enumerate(lines):
        where = f"girder_lines[{k}]"
        sec = _resolve_section(_req(g, "section", file, where), named, file, f"{where}.section",
                               rho_s)
        h_k = _q(g, "haunch", "length", file, where, default=f"{haunch} m", nonnegative=True)
        s_left = ys[k] - ys[k - 1] if k > 0 else None
        s_right = ys[k + 1] - ys[k] if k < nl - 1 else None
        a_left = s_left / 2.0 if s_left is not None else oh_left
        a_right = s_right / 2.0 if s_right is not None else oh_right
        b_trib = a_left + a_right
        y_lo, y_hi = ys[k] - a_left, ys[k] + a_right
        b_ov = max(0.0, min(y_hi, ov_right) - max(y_lo, ov_left)) if t_ov > 0 else 0.0

        b_eff = _effective_width(rule, span, t, s_left, s_right, oh_left, oh_right)
        comp = S.composite_section(sec, b_eff, t, n, h_k, overlay_t=t_ov,
                                   overlay_composite=ov_comp, overlay_width=min(b_eff, b_ov),
                                   overlay_modular_ratio=E_s / E_ov)
        I = sec.I_m4 + frac * (comp.I_m4 - sec.I_m4)
        z_na = sec.y_c_m + frac * (comp.z_na_m - sec.y_c_m)

        mass = (sec.mass_kg_m + rho_c * t * b_trib
                + rho_c * h_k * _flange_width(sec, file, f"{where}.section")
                + rho_ov * t_ov * b_ov)
        side = "left" if k == 0 else None
        side_r = "right" if k == nl - 1 else None
        for bar in barriers:
            if bar["side"] not in (side, side_r):
                continue
            mass += bar["mass"]
            if bar["acts"]:
                if bar["composite"]:
                    z_b = comp.slab_top_m + bar["centroid_height"]
                    n_b = E_s / bar["E"]
                    part = (bar["area"] / n_b, z_b, bar["I"] / n_b)
                    with_b = S.composite_section(
                        sec, b_eff, t, n, h_k, overlay_t=t_ov, overlay_composite=ov_comp,
                        overlay_width=min(b_eff, b_ov), overlay_modular_ratio=E_s / E_ov,
                        extra_parts=(part,))
                    I += bar["fraction"] * (with_b.I_m4 - comp.I_m4)
                    z_na += bar["fraction"] * (with_b.z_na_m - comp.z_na_m)
                else:
                    I += bar["fraction"] * bar["E"] * bar["I"] / E_s
        if "extra_mass" in g:
            mass += _mass_per_length(g["extra_mass"], file, f"{where}.extra_mass")
        J = sec.J_m4 + (G_c / G_s) * b_trib * t_eq**3 / 6.0

        if "I" in g:
            I = _q(g, "I", "inertia", file, where, positive=True)
        if "J" in g:
            J = _q(g, "J", "inertia", file, where, positive=True)
        if "mass" in g:
            mass = _mass_per_length(g["mass"], file, f"{where}.mass")
            if not mass > 0:
                raise InputError(file, f"{where}.mass", f"a positive value: {_MASS_EXAMPLE}",
                                 g["mass"])
        if "z_na" in g:
            z_na = _q(g, "z_na", "length", file, where)
        name = g.get("name", f"G{k + 1}")
        if not isinstance(name, str) or not name:
            raise InputError(file, f"{where}.name", "a name such as \"B8\"", name)
        girders.append({
            "name": name, "y": _fmt(ys[k], "m"), "E": _fmt(E_s, "Pa"), "I": _fmt(I, "m^4"),
            "G": _fmt(G_s, "Pa"), "J": _fmt(J, "m^4"), "mass": _fmt(mass, "kg/m"),
            "z_na": _fmt(z_na, "m"), "depth": _fmt(sec.depth_m, "m"),
        })
        if downstand:
            # the steel below the deck's mid-surface: half the slab, the haunch, and the
            # steel above its own centroid; the overhang (fascia lines) and the strip's own
            # plate bending at deck level, transformed to steel by E_deck / E_steel
            over = (oh_left if k == 0 else 0.0) + (oh_right if k == nl - 1 else 0.0)
            strip_I = (E_c / E_s) * b_trib * t**3 / 12.0
            for bar in barriers:
                if bar["acts"] and bar["side"] in (side, side_r):
                    strip_I += bar["fraction"] * bar["E"] * bar["I"] / E_s
            girders[-1].update({
                "steel_A": _fmt(sec.A_m2, "m^2"), "steel_I": _fmt(sec.I_m4, "m^4"),
                "steel_offset": _fmt(t / 2.0 + h_k + sec.depth_m - sec.y_c_m, "m"),
                "steel_zc": _fmt(sec.y_c_m, "m"), "steel_mass": _fmt(sec.mass_kg_m, "kg/m"),
                "strip_A": _fmt((E_c / E_s) * t * over, "m^2"),
                "strip_I": _fmt(strip_I, "m^4")})

    out = {
        "bridge": {"span": _fmt(span, "m"), "skew": _fmt(skew, "rad"),
                   "deck_left_y": _fmt(left_edge, "m"), "deck_right_y": _fmt(right_edge, "m")},
        "girders": girders,
    }
    if "name" in b:                      # else the explicit parser names it after the file
        out["bridge"]["name"] = str(b["name"])
    if nl > 1:
        out["transverse"] = {"E": _fmt(E_c, "Pa"), "thickness": _fmt(t_eq, "m"),
                             "G": _fmt(G_c, "Pa")}

    if downstand:
        out["membrane"] = {"E": _fmt(E_c, "Pa"), "poisson": nu_c, "thickness": _fmt(t, "m")}

    # [mesh]
    mesh_out = {k: v for k, v in mesh.items() if k != "notes"}
    if "n_long" not in mesh and "x_nodes" not in mesh:
        mesh_out["n_long"] = default_n_long(span, ys)
    out["mesh"] = mesh_out

    # diaphragms
    dias = doc.get("diaphragms", [])
    if not isinstance(dias, list):
        raise InputError(file, "diaphragms", "[[diaphragms]] tables", dias)
    dia_out = []
    for i, dd in enumerate(dias):
        dia_out.extend(_diaphragm(dd, file, f"diaphragms[{i}]", named, rho_s, E_s, nu_s))
    if dia_out:
        out["diaphragms"] = dia_out

    for key in _PASS_THROUGH:
        if key in doc:
            out[key] = doc[key]
    return out


def default_n_long(span: float, ys) -> int:
    """Longitudinal elements when [mesh] gives neither n_long nor x_nodes: the smallest even
    number >= 20 whose element length is at most 1.5 x the smallest girder spacing (thesis
    3.1, after West 1973: transverse beams at most 1.5 x the longitudinal spacing, at least 7
    of them).  Even, so that midspan is a cross-section."""
    n = 20
    if len(ys) > 1:
        s_min = min(b - a for a, b in zip(ys, ys[1:]))
        n = max(n, math.ceil(span / (1.5 * s_min)))
    return n + (n % 2)


def _effective_width(rule, span, t, s_left, s_right, oh_left, oh_right):
    if s_left is not None and s_right is not None:
        return S.effective_width(span, 0.5 * (s_left + s_right), t, rule)
    if s_left is None and s_right is None:        # a single girder line
        half = lambda oh: (oh if rule == "tributary"
                           else min(span / 12.0, 6.0 * t, oh))
        return half(oh_left) + half(oh_right)
    if s_left is None:
        return S.effective_width(span, s_right, t, rule, overhang=oh_left)
    return S.effective_width(span, s_left, t, rule, overhang=oh_right)


def _flange_width(sec, file, field):
    w = sec.top_flange_width_m
    if not (isinstance(w, float) and math.isfinite(w) and w > 0):
        raise InputError(file, field, "a section with a top flange width (for the haunch)")
    return w


def _barrier(bd, file, where, rho_c, E_c):
    _table(bd, file, where, _BARRIER)
    side = _req(bd, "side", file, where)
    if side not in ("left", "right"):
        raise InputError(file, f"{where}.side", "'left' (girder line 1) or 'right' (the last "
                         "line)", side)
    prof = None
    if "profile" in bd:
        if bd["profile"] not in S.BARRIER_PROFILES:
            raise InputError(file, f"{where}.profile",
                             " or ".join(repr(p) for p in S.BARRIER_PROFILES), bd["profile"])
        prof = S.BARRIER_PROFILES[bd["profile"]]()
    if "mass" in bd and "area" in bd:
        raise InputError(file, f"{where}.mass", "either mass or area (with density), not both",
                         bd["mass"])
    rho = _density(bd["density"], file, f"{where}.density") if "density" in bd else rho_c
    if "mass" in bd:
        mass = _mass_per_length(bd["mass"], file, f"{where}.mass")
        area = mass / rho
    elif "area" in bd:
        area = _q(bd, "area", "area", file, where, positive=True)
        mass = area * rho
    elif prof is not None:
        area = prof.A_m2
        mass = area * rho
    else:
        raise InputError(file, f"{where}.mass", "a barrier mass, area or profile")
    width = (_q(bd, "width", "length", file, where, nonnegative=True) if "width" in bd
             else (prof.base_width_m if prof is not None else 0.0))
    acts = _bool(bd, "acts", False, file, where)
    composite = _bool(bd, "composite", False, file, where)
    E = _q(bd, "E", "modulus", file, where, positive=True) if "E" in bd else E_c
    I = (_q(bd, "I", "inertia", file, where, positive=True) if "I" in bd
         else (prof.I_m4 if prof is not None else None))
    zc = (_q(bd, "centroid_height", "length", file, where, nonnegative=True)
          if "centroid_height" in bd else (prof.y_c_m if prof is not None else None))
    if acts and I is None:
        raise InputError(file, f"{where}.I", "the barrier's second moment about its own axis "
                         "(or a profile) when acts = true")
    if acts and composite and zc is None:
        raise InputError(file, f"{where}.centroid_height", "the barrier centroid's height above"
                         " the deck (or a profile) when composite = true")
    frac = _q(bd, "stiffness_fraction", "ratio", file, where, default="100 %",
              nonnegative=True)
    if frac > 1:
        raise InputError(file, f"{where}.stiffness_fraction", "a fraction from 0 % to 100 %",
                         bd.get("stiffness_fraction"))
    return {"side": side, "mass": mass, "area": area, "width": width, "acts": acts,
            "composite": composite, "E": E, "I": I, "centroid_height": zc, "fraction": frac}


def _diaphragm(dd, file, where, named, rho_s, E_s, nu_s):
    _table(dd, file, where, _DIAPHRAGM)
    xs = _req(dd, "x", file, where)
    xs = xs if isinstance(xs, list) else [xs]
    if not xs:
        raise InputError(file, f"{where}.x", "one or more positions with units")
    E = _q(dd, "E", "modulus", file, where, positive=True) if "E" in dd else E_s
    G = (_q(dd, "G", "modulus", file, where, positive=True) if "G" in dd
         else E / (2.0 * (1.0 + nu_s)))
    if "section" in dd:
        if "I" in dd:
            raise InputError(file, f"{where}.I", "either section or I, not both", dd["I"])
        sec = _resolve_section(dd["section"], named, file, f"{where}.section", rho_s)
        I, J = sec.I_m4, sec.J_m4
    else:
        I = _q(dd, "I", "inertia", file, where, positive=True)
        J = 0.0
    if "J" in dd:
        J = _q(dd, "J", "inertia", file, where, nonnegative=True)
    out = []
    for i, x in enumerate(xs):
        parse_quantity(x, "length", file=file, field=f"{where}.x[{i}]", nonnegative=True)
        out.append({"x": x, "E": _fmt(E, "Pa"), "I": _fmt(I, "m^4"), "G": _fmt(G, "Pa"),
                    "J": _fmt(J, "m^4")})
    return out
