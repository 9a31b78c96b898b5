"""Reading and validating vehicle files (TOML), as the book's user guide describes them.

::

    [vehicle]
    name = "HS20"
    model = "moving_force"        # moving_force | sprung_mass | tractor_semitrailer
    source = "AASHTO Standard Specifications, 3.7.4"   # optional provenance text
    gauge = "6 ft"                # optional default for axles that give none

    [[axles]]                     # any number for moving_force / sprung_mass; three sets for
    x = "0 ft"                    #   tractor_semitrailer (steer, tractor drive, trailer)
    load = "8 kip"                # static axle load
    gauge = "6 ft"                # "0 ft" = one load on the path line

* ``moving_force`` axle: ``x``, ``load``, ``gauge``.
* ``sprung_mass`` axle (one bounce body per axle, wheels sharing equally): ``sprung_mass``,
  ``suspension_k``, ``suspension_c`` and optionally ``unsprung_mass``, ``tire_k``, ``tire_c``
  (axle totals); ``load`` optional and checked against ``(sprung + unsprung) g`` within 0.5 %;
  ``sprung_mass`` may be left out when ``load`` is given. Without ``tire_k`` the contact is rigid.
  Optional ``suspension_fc`` (force, or a fraction of the static spring load such as "12 %")
  and ``suspension_beta`` make the suspension a Fancher leaf spring (needs ``tire_k``).
* ``tractor_semitrailer``: three ``[[axles]]`` sets with ``unsprung_mass``, ``tire_k``,
  ``suspension_k`` (leaf envelope slope), ``suspension_fc`` (half-band, force or "% of static
  spring load"), ``suspension_beta``, optional ``suspension_c``, ``tire_c``,
  ``suspension_spread`` (distance between the set's two springs, default the gauge),
  ``roll_inertia`` (default m gauge^2/6), ``name``; all stiffness, damping and friction values are
  the set's totals, each side taking half. ``[tractor]`` and ``[trailer]``: ``mass``, ``cg_x``
  (behind the first axle), ``pitch_inertia``, ``roll_inertia`` or ``width`` and ``overhang``
  (thesis eqs 3.62-3.68). ``[pivot] x``. Either both c.g. positions are given (the loads follow;
  a ``load`` given too must agree within 0.5 %), or neither: then every set's ``load`` and one of
  the two body masses are given and the rest is solved from statics.

Every problem raises one :class:`~grillage_lib.units.InputError` naming the file, the field and
what was expected.
"""
from __future__ import annotations

from pathlib import Path

from ..units import InputError, parse_quantity
from ..vehicles import (AxleSet, AxleSpec, Body, TractorSemitrailerParams, Vehicle, moving_force,
                        sprung_mass, tractor_semitrailer)
from .common import check_keys, closest, read_toml

MODELS = ("moving_force", "sprung_mass", "tractor_semitrailer")
_TOP_KEYS = {"vehicle", "axles", "tractor", "trailer", "pivot", "provenance", "notes"}
_VEHICLE_KEYS = {"name", "model", "source", "notes", "gauge", "description"}
_COMMON_AXLE = {"x", "load", "gauge", "name", "notes"}
_AXLE_KEYS = {
    "moving_force": _COMMON_AXLE,
    "sprung_mass": _COMMON_AXLE | {"sprung_mass", "suspension_k", "suspension_c", "unsprung_mass",
                                   "tire_k", "tire_c", "suspension_fc", "suspension_beta"},
    "tractor_semitrailer": _COMMON_AXLE | {"unsprung_mass", "roll_inertia", "tire_k", "tire_c",
                                           "suspension_k", "suspension_fc", "suspension_beta",
                                           "suspension_c", "suspension_spread"},
}
_BODY_KEYS = {"mass", "cg_x", "pitch_inertia", "roll_inertia", "width", "overhang", "notes"}
_PIVOT_KEYS = {"x", "notes"}
_TS_NAMES = ("steer_axle", "drive_axle", "trailer_axle")


def _check_keys(table, allowed, file, where, what="table"):
    def axle_hint(key):
        others = [m for m, ks in _AXLE_KEYS.items() if key in ks]
        if others and what.endswith("axle"):
            return f"; '{key}' is a key of a {' / '.join(others)} axle"
        return None

    return check_keys(table, allowed, file, where, what=what, hint=axle_hint)


def load_vehicle(path) -> Vehicle:
    """Read a vehicle file and return a validated :class:`~grillage_lib.vehicles.Vehicle`.

    Parameters
    ----------
    path : str or path
        A TOML vehicle file.

    Returns
    -------
    Vehicle
        The validated vehicle.
    """
    doc = read_toml(path)
    return vehicle_from_dict(doc, file=str(path))


def vehicle_from_dict(doc: dict, file: str | None = None) -> Vehicle:
    """Build a :class:`Vehicle` from a parsed vehicle document.

    Parameters
    ----------
    doc : dict
        The parsed document.
    file : str, optional
        The file named in errors.

    Returns
    -------
    Vehicle
        The validated vehicle.
    """
    try:
        return _build(doc, file)
    except InputError as exc:
        if exc.file is None and file is not None:
            raise InputError(file, exc.field, exc.expected, exc.got) from None
        raise


def _build(doc, file):
    if not isinstance(doc, dict) or not doc:
        raise InputError(file, "(file)", "a vehicle document with a [vehicle] table")
    _check_keys(doc, _TOP_KEYS, file, "", "vehicle file")
    if "vehicle" not in doc:
        raise InputError(file, "vehicle", "a [vehicle] table with name and model")
    v = doc["vehicle"]
    _check_keys(v, _VEHICLE_KEYS, file, "vehicle")
    model = v.get("model")
    if model is None:
        raise InputError(file, "vehicle.model", f"one of {', '.join(MODELS)}")
    if model not in MODELS:
        close = closest(model, MODELS)
        raise InputError(file, "vehicle.model", f"one of {', '.join(MODELS)} (did you mean "
                         f"'{close}'?)", model)
    name = str(v.get("name", Path(file).stem if file else "vehicle"))
    source = str(v.get("source", ""))
    if "gauge" in v:
        parse_quantity(v["gauge"], "length", file=file, field="vehicle.gauge", nonnegative=True)
    axles_doc = doc.get("axles")
    if axles_doc is None:
        raise InputError(file, "axles", "one or more [[axles]] tables")
    if not isinstance(axles_doc, list) or not axles_doc:
        raise InputError(file, "axles", "one or more [[axles]] tables", axles_doc)
    for nm in ("tractor", "trailer", "pivot"):
        if nm in doc and model != "tractor_semitrailer":
            raise InputError(file, nm, f"no [{nm}] table in a {model} file (it belongs to "
                             "model = \"tractor_semitrailer\")")
    rows = []
    for k, a in enumerate(axles_doc):
        where = f"axles[{k}]"
        _check_keys(a, _AXLE_KEYS[model], file, where, f"{model} axle")
        rows.append(_Axle(a, v, file, where))
    # x: the first axle at 0, increasing
    xs = [r.q("x", "length") for r in rows]
    if abs(xs[0]) > 1e-9:
        raise InputError(file, "axles[0].x", "\"0 ft\": x is the distance behind the first axle",
                         axles_doc[0].get("x"))
    for k in range(1, len(xs)):
        if not xs[k] > xs[k - 1]:
            raise InputError(file, f"axles[{k}].x", "an x larger than the previous axle's (axles "
                             "listed front to back, distinct positions)", axles_doc[k].get("x"))
    if model == "moving_force":
        specs = [AxleSpec(x_m=x, load_n=r.q("load", "force", positive=True), gauge_m=r.gauge())
                 for x, r in zip(xs, rows)]
        return moving_force(specs, name=name, source=source)
    if model == "sprung_mass":
        specs = []
        for x, r in zip(xs, rows):
            specs.append(AxleSpec(
                x_m=x, gauge_m=r.gauge(),
                load_n=r.opt("load", "force", positive=True),
                sprung_mass_kg=r.opt("sprung_mass", "mass", positive=True),
                suspension_k=r.q("suspension_k", "stiffness", positive=True),
                suspension_c=r.q("suspension_c", "damping", nonnegative=True),
                unsprung_mass_kg=r.opt("unsprung_mass", "mass", nonnegative=True) or 0.0,
                tire_k=r.opt("tire_k", "stiffness", positive=True),
                tire_c=r.opt("tire_c", "damping", nonnegative=True) or 0.0,
                suspension_fc=r.fc()[0] or 0.0, suspension_fc_ratio=r.fc()[1],
                suspension_beta=r.opt("suspension_beta", "length", positive=True)))
        return sprung_mass(specs, name=name, source=source)
    # ---- tractor_semitrailer
    if len(rows) != 3:
        raise InputError(file, "axles", "three [[axles]] tire-axle sets for a tractor_semitrailer "
                         "(steer, tractor drive, trailer; a tandem is one set)", len(rows))
    sets = []
    for k, (x, r) in enumerate(zip(xs, rows)):
        fc, fc_ratio = r.fc()
        sets.append(AxleSet(
            name=str(r.doc.get("name", _TS_NAMES[k])).replace(" ", "_"),
            x_m=x, gauge_m=r.gauge(positive=True),
            unsprung_mass_kg=r.q("unsprung_mass", "mass", positive=True),
            tire_k=r.q("tire_k", "stiffness", positive=True),
            tire_c=r.opt("tire_c", "damping", nonnegative=True) or 0.0,
            suspension_k=r.q("suspension_k", "stiffness", positive=True),
            suspension_fc=fc, suspension_fc_ratio=fc_ratio,
            suspension_beta=(r.q("suspension_beta", "length", positive=True)
                             if (fc or fc_ratio) else
                             r.opt("suspension_beta", "length", positive=True) or 0.003),
            suspension_c=r.opt("suspension_c", "damping", nonnegative=True) or 0.0,
            spread_m=r.opt("suspension_spread", "length", positive=True),
            roll_inertia_kgm2=r.opt("roll_inertia", "mass_inertia", positive=True),
            load_n=r.opt("load", "force", positive=True)))
    bodies = {}
    for nm in ("tractor", "trailer"):
        if nm not in doc:
            raise InputError(file, nm, f"a [{nm}] table (mass, cg_x, inertias or width/overhang)")
        b = doc[nm]
        _check_keys(b, _BODY_KEYS, file, nm)

        def bq(key, fam, **kw):
            return (parse_quantity(b[key], fam, file=file, field=f"{nm}.{key}", **kw)
                    if key in b else None)

        bodies[nm] = Body(mass_kg=bq("mass", "mass", positive=True),
                          cg_x_m=bq("cg_x", "length"),
                          pitch_inertia_kgm2=bq("pitch_inertia", "mass_inertia", positive=True),
                          roll_inertia_kgm2=bq("roll_inertia", "mass_inertia", positive=True),
                          width_m=bq("width", "length", positive=True),
                          overhang_m=bq("overhang", "length", nonnegative=True))
    if "pivot" not in doc:
        raise InputError(file, "pivot", "a [pivot] table with x, the fifth wheel behind the "
                         "first axle")
    _check_keys(doc["pivot"], _PIVOT_KEYS, file, "pivot")
    if "x" not in doc["pivot"]:
        raise InputError(file, "pivot.x", "this required key (the fifth wheel behind the first axle)")
    pivot = parse_quantity(doc["pivot"]["x"], "length", file=file, field="pivot.x")
    params = TractorSemitrailerParams(axles=tuple(sets), tractor=bodies["tractor"],
                                      trailer=bodies["trailer"], pivot_x_m=pivot, name=name,
                                      source=source)
    return tractor_semitrailer(params)


class _Axle:
    def __init__(self, doc, vdoc, file, where):
        self.doc, self.vdoc, self.file, self.where = doc, vdoc, file, where

    def q(self, key, fam, **kw):
        if key not in self.doc:
            raise InputError(self.file, f"{self.where}.{key}", "this required key")
        return parse_quantity(self.doc[key], fam, file=self.file, field=f"{self.where}.{key}", **kw)

    def opt(self, key, fam, **kw):
        return self.q(key, fam, **kw) if key in self.doc else None

    def gauge(self, positive=False):
        if "gauge" in self.doc:
            val, fld = self.doc["gauge"], f"{self.where}.gauge"
        elif "gauge" in self.vdoc:
            val, fld = self.vdoc["gauge"], "vehicle.gauge"
        else:
            raise InputError(self.file, f"{self.where}.gauge", "this required key (distance "
                             "between the two wheels, \"0 ft\" for one load on the path line)")
        g = parse_quantity(val, "length", file=self.file, field=fld, nonnegative=True)
        if positive and not g > 0:
            raise InputError(self.file, fld, "a positive gauge: the tractor-semitrailer's roll "
                             "needs two wheels per axle set", val)
        return g

    def fc(self):
        """suspension_fc as (force N, None) or (None, ratio of the static spring load)."""
        key = "suspension_fc"
        if key not in self.doc:
            return None, None
        val, fld = self.doc[key], f"{self.where}.{key}"
        expected = ("a friction half-band: a force such as \"0.8 kip\" or a fraction of the "
                    "static spring load such as \"12 %\"")
        try:
            return parse_quantity(val, "force", file=self.file, field=fld, nonnegative=True), None
        except InputError:
            pass
        try:
            r = parse_quantity(val, "ratio", file=self.file, field=fld, nonnegative=True)
        except InputError:
            raise InputError(self.file, fld, expected, val) from None
        if not r < 1:
            raise InputError(self.file, fld, "a fraction of the static spring load below 100 %", val)
        return None, r
