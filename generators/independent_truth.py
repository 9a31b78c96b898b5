"""An independent, higher-fidelity truth for the diagnosis: recordings of a shell-deck bridge.

The benchmark cases of ``generators/benchmark_cases.py`` are realised on the exported grillage
itself; a real bridge differs from a grillage in its model form. The recordings made here come
from a model of another form, built in OpenSeesPy from the bridge's *drawings* (the dimensions
of the engineering-form files in ``data/independent_truth/``; never from the engineer's
compiled member properties):

* **deck**: ShellMITC4 elements with an elastic membrane-plate section (the slab's E, Poisson's
  ratio, thickness and density: the shell's own mass), over the full deck width, overhangs
  included, on an oblique mesh where the bridge is skewed;
* **girders**: elastic beam elements at the steel section's centroid, *below* the deck
  (slab mid-surface + haunch + steel above the centroid), tied to the deck nodes above by rigid
  links (``rigidLink beam`` down to the centroid, then a stiff connection in every DOF but the
  rotation about the vertical), so that composite action comes from the geometry; the steel's
  own mass and the haunch concrete on the girder. The plan rotation is left free because
  ShellMITC4's drilling rotation is a penalty variable, not the slab's rotation: a girder tied
  to it bends about its weak axis against it, a stiffness that grows as the mesh is refined
  (version 1.2 did so: its torsional modes rose 3.41 -> 3.56 -> 3.65 Hz at 1.2, 0.6 and 0.4 m
  elements on the 80 ft bridge, while this version's stay at 3.280, 3.278, 3.278 Hz;
  ``benchmarks/truth_model_form.py``, section 5);
* **bearings** at the bottom flange (a stiff stool from the girder end node down to a bearing
  node), free to rotate: at the first bearing line the middle girder's bearing is fixed along
  the span and the others slide, at the second line every bearing slides; at each line only
  the middle girder's bearing is guided across (one lateral restraint per support, the rule of
  good articulation: SCI Guidance Note 1.04, "Bridge articulation"; the others slide both
  ways), and all carry vertical load; end diaphragms (C15x33) along the bearing lines.
  (Version 1.3 guided every bearing across: on the 25 deg skew the bottom-flange guides, the
  end diaphragms and the deck then formed a frame that put +12 microstrain into the fascia
  girder under the far lane, against -4.7 in any grillage, and 9-13 microstrain into the gauge
  36 in from the bearing where the grillage has -1..4; ``Options(guided="all")`` keeps that
  variant. On the square bridges it moves strains by under 0.2 %.) (With every
  bearing of the first line fixed along the span, the deck's in-plane stiffness and the
  bottom-flange pins form a frame that restrains each girder's end rotation against the
  others': on the 45 ft bridge the grillage's static strains then differ by 16-20 % and a
  strain gauge 36 in from the bearing changes sign. ``Options(fixed_x="all")`` keeps that
  variant.)
* **barriers** as lumped masses on the deck's edge nodes (their stiffness is the
  ``barrier_participation`` mechanism);
* **wheel loads** as tire patches (20 in across by 10 in along, AASHTO LRFD 3.6.1.2.5), each
  sampled at 4 x 2 points and spread to the shell's nodes by its bilinear shape functions at
  the wheel's true position; a patch point off the deck (before a bearing line) carries nothing,
  so a wheel ramps on over its patch length;
* **damping**: Rayleigh, with the ratio at the truth's own first two modes.

**Dynamics** are the truth's own: modal superposition of the truth's modes (all modes to
``F_MAX_HZ``) with the mode-acceleration (static) correction, whose static part is the
truth's own influence surface of each sensor (by reciprocity: one static solve per sensor
with the sensor's gauge functional as load). A sprung vehicle (quarter-cars: sprung body,
unsprung mass, suspension and tire per axle) is integrated *together* with the truth's modal
equations (Newmark average acceleration on the coupled system, the wheel-deck contact through
the same tire-patch operator). Nothing of the grillage's coupling is used; the grillage is run
only to *measure* the null case's model-form gap (:func:`null_gap_table`).

**Sensors**: a strain gauge reads the girder element's axial strain and curvature from its
end displacements (the element's own Hermite interpolation: ``eps = du/dx - (z - z_c) w''``,
z above the bottom face); checked against OpenSees's element forces by :func:`verify`. A
deflection or acceleration channel reads the girder's vertical displacement at the node.

**Acquisition**: 1 ms internal histories; each channel gets a zero offset and noise (70 % of
the variance before a 4-pole Butterworth anti-alias filter at 40 Hz, 30 % after), is sampled at
200 Hz with the vehicle arriving 1-2.5 s into the record, quantised, a few missing samples.

**Mechanisms** realised in the truth (``apply_effect``); where the truth has no one-to-one
counterpart of the grillage mechanism's parameter the id alone is scored
(``truth.json`` says so under ``scored``): composite loss as slip links of finite shear
stiffness, barrier participation as edge beams on the deck, diaphragm stiffness as
intermediate cross-frames (transverse beams between the girders). The others carry values:
bearing rotational springs, loss of a girder's section (the value: the loss of that girder's
composite E I by the engineer's transformed section), added mass, damping, gauges, speed,
path, joint bump, body frequency.

**Severity** (``severity_target``): each case's effect is sized on the truth itself (truth with
against truth without, anti-alias filtered, best common arrival shift), in noise SD of its most
affected sensor: weak 6.5, strong 18, but never under 2.2 x the null case's model-form gap on
that sensor (engineer's grillage against the null truth, :func:`null_gap`), and a strong case at
least 2.5 x its weak counterpart. The search runs on a coarse mesh (``SEARCH_DX``); the
severity written to ``truth.json`` is measured again on the case's own mesh, with the gap, the
target and whether the 5-8 / >= 15 SD band and the twice-the-gap rule hold.

Run ``python generators/independent_truth.py --out results/benchmark_cases_independent``
(``--only ind_01``; ``--verify`` prints the truth model's own checks). Version and seed of
every case are in its ``truth.json``.
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import copy
import gzip
import json
import math
import shutil
import sys
import time
import tomllib
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import scipy.signal as ss

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from grillage_lib.files.output import write_atomic          # noqa: E402
from grillage_lib.sections import new_jersey_barrier, plate_girder, w_shape, w_shape_table  # noqa: E402
from grillage_lib.units import parse_quantity                # noqa: E402

VERSION = "1.4"                # 1.4: one bearing per line guided across (1.3 guided all); 1.3: the
                               # girders' plan rotation no longer tied to the shell's drilling DOF
IN, FT, MPH, KIP = 0.0254, 0.3048, 0.44704, 4448.2216152605
PSF_KG_M2 = 4.882427636
G_ACC = 9.80665
DT_S = 1e-3                     # internal time step (s)
FS_HZ = 200.0                   # acquisition
AA_HZ = 40.0                    # anti-alias corner
F_MAX_HZ = 60.0                 # modes kept in the superposition (the rest: static correction)
N_MODES_MAX = 40
PATCH_ACROSS, PATCH_ALONG = 20 * IN, 10 * IN     # AASHTO LRFD 3.6.1.2.5 tire contact area
UNITS = {"strain": ("microstrain", 1e-6), "accel": ("in/s^2", IN), "disp": ("in", IN)}
NOISE = {"strain": (0.5, 1.0), "accel": (0.2, 0.5), "disp": (0.001, 0.003)}
ZERO = {"strain": 40.0, "accel": 0.3, "disp": 0.05}
QUANTUM = {"strain": 0.01, "accel": 0.001, "disp": 1e-5}
DECIMALS = {"strain": 2, "accel": 3, "disp": 5}
RIGID = 1.0e3                   # stool and link stiffness multiplier (of the girder's)
MECHANISM_IDS = ("bearing_restraint", "barrier_participation", "composite_loss", "girder_damage",
                 "added_mass", "diaphragm_stiffness", "damping", "lateral_offset", "speed_error",
                 "joint_bump", "vehicle_interaction", "sensor_drift", "sensor_gain")
ID_ONLY = {"composite_loss": "slip links of finite shear stiffness between slab and girder (no "
                             "one-to-one composite fraction)",
           "barrier_participation": "barriers as edge beams on the deck (no one-to-one "
                                    "stiffness fraction)",
           "diaphragm_stiffness": "cross-frames as transverse beams between the girders (no "
                                  "one-to-one transverse stiffness factor)"}


# ------------------------------------------------------------------------------- drawings
@dataclass(frozen=True)
class Steel:
    A: float
    I: float            # strong axis
    Iy: float           # weak axis
    J: float
    y_c: float          # centroid above the bottom face
    depth: float
    mass: float         # kg/m
    flange_w: float     # top flange width (haunch)


@dataclass(frozen=True)
class Drawings:
    name: str
    span: float
    skew: float
    t: float
    haunch: float
    rho_c: float
    E_c: float
    nu_c: float
    E_s: float
    nu_s: float
    ys: tuple
    names: tuple
    oh_left: float
    oh_right: float
    steel: tuple
    barrier_mass: float         # kg/m per barrier (0: none)
    barriers: tuple             # sides present


def read_drawings(path) -> Drawings:
    """The dimensions of the bridge from an engineering-form file (what the drawings show);
    none of the engineer's compiled properties (transformed I, effective width, tributary
    masses) is read."""
    path = Path(path)
    d = tomllib.loads(path.read_text(encoding="utf-8"))
    f = str(path)

    def q(t, k, fam, default=None):
        v = t.get(k, default)
        return parse_quantity(v, fam, file=f, field=k)

    b, dk, m = d["bridge"], d["deck"], d.get("materials", {})
    E_s = q(m, "steel_E", "modulus", "29000 ksi")
    nu_s = float(m.get("steel_poisson", 0.3))
    rho_s = q(m, "steel_density", "density", "490 lb/ft^3")
    rho_c = q(dk, "density", "density")
    if "E" in dk:
        E_c = q(dk, "E", "modulus")
    else:   # AASHTO LRFD eq. 5.4.2.4-1 (the drawings give f'c)
        fc_ksi = q(dk, "fc", "modulus") / 6.894757e6
        wc_kcf = rho_c / 16018.46
        E_c = 33000 * float(dk.get("K1", 1.0)) * wc_kcf ** 1.5 * math.sqrt(fc_ksi) * 6.894757e6
    spac = [q({"s": s}, "s", "length") for s in d["girder_layout"]["spacings"]]
    ys = tuple(np.concatenate([[0.0], np.cumsum(spac)]).tolist())
    named = d.get("sections", {})
    steel = []
    for gl in d["girder_lines"]:
        sname = gl["section"]
        if sname in named:
            s = named[sname]
            L = {k: q(s, k, "length") for k in ("top_flange_width", "top_flange_thickness",
                                                "web_depth", "web_thickness",
                                                "bottom_flange_width", "bottom_flange_thickness")}
            sec = plate_girder(L["top_flange_width"], L["top_flange_thickness"], L["web_depth"],
                               L["web_thickness"], L["bottom_flange_width"],
                               L["bottom_flange_thickness"], density=rho_s)
            Iy = (L["top_flange_thickness"] * L["top_flange_width"] ** 3
                  + L["bottom_flange_thickness"] * L["bottom_flange_width"] ** 3
                  + L["web_depth"] * L["web_thickness"] ** 3) / 12
            fw = L["top_flange_width"]
        else:
            sec = w_shape(sname)
            Iy = w_shape_table()[sec.name]["Iy_in4"] * IN ** 4
            fw = sec.top_flange_width_m
        steel.append(Steel(A=sec.A_m2, I=sec.I_m4, Iy=Iy, J=sec.J_m4, y_c=sec.y_c_m,
                           depth=sec.depth_m, mass=sec.mass_kg_m, flange_w=fw))
    bars = tuple(bb["side"] for bb in d.get("barriers", []))
    bm = new_jersey_barrier().A_m2 * rho_c if bars else 0.0
    return Drawings(name=b.get("name", path.stem), span=q(b, "span", "length"),
                    skew=q(b, "skew", "angle", "0 deg"), t=q(dk, "thickness", "length"),
                    haunch=q(dk, "haunch", "length", "0 in"), rho_c=rho_c, E_c=E_c,
                    nu_c=float(dk.get("poisson", 0.2)), E_s=E_s, nu_s=nu_s, ys=ys,
                    names=tuple(gl.get("name", f"G{i + 1}") for i, gl in enumerate(d["girder_lines"])),
                    oh_left=q(dk, "overhang_left", "length"), oh_right=q(dk, "overhang_right", "length"),
                    steel=tuple(steel), barrier_mass=bm, barriers=bars)


# ------------------------------------------------------------------------------- truth options
@dataclass(frozen=True)
class Options:
    """What the truth has beyond the drawings (the concealed physics)."""
    bearing_k_rot: float = 0.0          # N m / rad at every girder end (about the bearing axis)
    damage: tuple | None = None         # (girder index, x0, x1, E factor of the steel)
    added_psf: float = 0.0              # over the deck between the fascia girders
    slip_k: float | None = None         # N/m per m of girder: slab-girder shear connection
    barrier_edge: float = 0.0           # fraction of the barrier's E I acting as edge beams
    crossframes: tuple = ()             # x fractions of the span with transverse beams
    crossframe_I: float = 0.0           # their I (m^4)
    damping_ratio: float = 0.02         # Rayleigh at the truth's modes 1 and 2
    soft_kv: float = 0.0                # vertical stiffness of soft bearings (N/m), decoy
    soft_girders: tuple = ()            # which girders' bearings are soft (empty: all)
    fixed_x: str = "middle"             # bearings fixed along the span at the first line:
                                        # the "middle" girder's only (default), or "all"
    guided: str = "middle"              # bearings guided across (y held) at each line: the
                                        # "middle" girder's only (default), or "all" (v1.3)
    tie_plan_rotation: bool = False     # version 1.2's links: the girders' rotation about the
                                        # vertical tied to the shell's drilling rotation (kept
                                        # to measure it: benchmarks/truth_model_form.py)


@dataclass
class Mesh:
    xi: np.ndarray          # along-span node positions (0..L) of every line
    yd: np.ndarray          # deck node y positions
    jg: tuple               # index into yd of each girder line
    z_g: tuple              # girder centroid heights (deck mid-surface z = 0)
    z_b: tuple              # bearing heights


def make_mesh(dr: Drawings, dx_target: float) -> Mesh:
    n_x = max(8, int(round(dr.span / dx_target / 4)) * 4)       # midspan and quarter points
    xi = np.linspace(0.0, dr.span, n_x + 1)
    yd = [-dr.oh_left]
    n_oh_l = max(1, round(dr.oh_left / (0.6 * FT * 2)))
    yd = list(np.linspace(-dr.oh_left, 0.0, n_oh_l + 1))
    jg = [len(yd) - 1]
    for a, b in zip(dr.ys, dr.ys[1:]):
        n = max(2, int(round((b - a) / (2.2 * FT))))
        yd += list(np.linspace(a, b, n + 1)[1:])
        jg.append(len(yd) - 1)
    n_oh_r = max(1, round(dr.oh_right / (0.6 * FT * 2)))
    yd += list(np.linspace(dr.ys[-1], dr.ys[-1] + dr.oh_right, n_oh_r + 1)[1:])
    z_g = tuple(-(0.5 * dr.t + dr.haunch + s.depth - s.y_c) for s in dr.steel)
    z_b = tuple(-(0.5 * dr.t + dr.haunch + s.depth) for s in dr.steel)
    return Mesh(np.asarray(xi), np.asarray(yd), tuple(jg), z_g, z_b)


# ------------------------------------------------------------------------------- OpenSees model
@dataclass
class Built:
    dr: Drawings
    opt: Options
    mesh: Mesh
    deck: np.ndarray            # (n_x+1, n_y) node tags
    girder: np.ndarray          # (n_girders, n_x+1) node tags
    xy_deck: np.ndarray         # (n_deck, 2) plan positions, ravel order of deck
    mass: dict                  # node tag -> translational mass (kg), lumped
    girder_elem: dict = field(default_factory=dict)   # (k, i) -> element tag (node i to i+1)


def _tan(dr):
    return math.tan(dr.skew)


def build_opensees(dr: Drawings, opt: Options, dx_target: float) -> Built:
    """Build the truth model in the OpenSees domain (wiped first)."""
    import openseespy.opensees as ops
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    mesh = make_mesh(dr, dx_target)
    tn = _tan(dr)
    nx, ny = len(mesh.xi), len(mesh.yd)
    deck = np.zeros((nx, ny), dtype=int)
    mass: dict = {}
    tag = 1
    for i in range(nx):
        for j in range(ny):
            y = mesh.yd[j]
            ops.node(tag, float(mesh.xi[i] + y * tn), float(y), 0.0)
            deck[i, j] = tag
            mass[tag] = 0.0
            tag += 1
    # shell deck: the slab's own mass through the section density
    ops.section("ElasticMembranePlateSection", 1, dr.E_c, dr.nu_c, dr.t, dr.rho_c)
    et = 1
    cell = float(mesh.xi[1] - mesh.xi[0])
    for i in range(nx - 1):
        for j in range(ny - 1):
            ops.element("ShellMITC4", et, int(deck[i, j]), int(deck[i + 1, j]),
                        int(deck[i + 1, j + 1]), int(deck[i, j + 1]), 1)
            a = cell * float(mesh.yd[j + 1] - mesh.yd[j])      # parallelogram area
            for n in (deck[i, j], deck[i + 1, j], deck[i + 1, j + 1], deck[i, j + 1]):
                mass[int(n)] += 0.25 * dr.rho_c * dr.t * a
            et += 1
    # girders below the deck, rigid links up to the deck nodes
    ops.geomTransf("Linear", 1, 0.0, 1.0, 0.0)          # along x: local z = global Y
    ops.geomTransf("Linear", 2, 0.0, 1.0, 0.0)          # vertical stools
    ops.geomTransf("Linear", 3, 0.0, 0.0, 1.0)          # across (diaphragms): local z = Z
    G_s = dr.E_s / (2 * (1 + dr.nu_s))
    girder = np.zeros((len(dr.ys), nx), dtype=int)
    built = Built(dr, opt, mesh, deck, girder, np.zeros((0, 2)), mass)
    for k, (y, s) in enumerate(zip(dr.ys, dr.steel)):
        for i in range(nx):
            ops.node(tag, float(mesh.xi[i] + y * tn), float(y), float(mesh.z_g[k]))
            girder[k, i] = tag
            mass[tag] = 0.0
            tag += 1
        m_line = s.mass + dr.rho_c * dr.haunch * s.flange_w          # steel + haunch concrete
        for i in range(nx - 1):
            Ef = dr.E_s
            if opt.damage is not None and opt.damage[0] == k:
                xm = 0.5 * (mesh.xi[i] + mesh.xi[i + 1])
                if opt.damage[1] <= xm <= opt.damage[2]:
                    Ef = dr.E_s * opt.damage[3]
            ops.element("elasticBeamColumn", et, int(girder[k, i]), int(girder[k, i + 1]),
                        s.A, Ef, G_s, s.J, s.Iy, s.I, 1)
            built.girder_elem[(k, i)] = et
            Le = float(mesh.xi[i + 1] - mesh.xi[i])
            mass[int(girder[k, i])] += 0.5 * m_line * Le
            mass[int(girder[k, i + 1])] += 0.5 * m_line * Le
            et += 1
        # composite: a rigid link from the deck node down to the girder's centroid, then a
        # stiff connection to the girder node in every DOF but the rotation about the vertical
        # (or slip links of finite shear stiffness along the span). The plan rotation is left
        # free: ShellMITC4's drilling rotation is a penalty variable, not the rotation of the
        # slab, and a girder tied to it bends laterally against it, a stiffness that grows
        # without bound as the mesh is refined (benchmarks/truth_model_form.py, section 5)
        for i in range(nx):
            dn, gn = int(deck[i, mesh.jg[k]]), int(girder[k, i])
            ops.node(tag, *ops.nodeCoord(gn))
            mass[tag] = 0.0
            ops.rigidLink("beam", dn, tag)
            dxe = mesh.xi[1] - mesh.xi[0]
            trib = dxe * (0.5 if i in (0, nx - 1) else 1.0)
            big = RIGID * dr.E_s * s.A / dxe
            bigr = RIGID * dr.E_s * s.I / dxe
            ks = big if opt.slip_k is None else opt.slip_k * trib
            mt = 100 + 10 * (k * nx + i)
            ops.uniaxialMaterial("Elastic", mt, ks)
            ops.uniaxialMaterial("Elastic", mt + 1, big)
            ops.uniaxialMaterial("Elastic", mt + 2, bigr)
            tie = ([mt + 2], [6]) if opt.tie_plan_rotation else ([], [])
            ops.element("zeroLength", et, tag, gn, "-mat", mt, mt + 1, mt + 1, mt + 2, mt + 2,
                        *tie[0], "-dir", 1, 2, 3, 4, 5, *tie[1])
            et += 1
            tag += 1
    # bearings at the bottom flange: stool, bearing node, supports
    bear = []
    for k, s in enumerate(built.dr.steel):
        for i, end in ((0, 0), (nx - 1, 1)):
            gn = int(girder[k, i])
            x, y, _ = ops.nodeCoord(gn)
            ops.node(tag, x, y, float(mesh.z_b[k]))
            mass[tag] = 0.0
            ops.element("elasticBeamColumn", et, tag, gn, RIGID * s.A, dr.E_s, G_s, RIGID * s.J,
                        RIGID * s.I, RIGID * s.I, 2)
            et += 1
            soft = opt.soft_kv > 0 and (not opt.soft_girders or k in opt.soft_girders)
            fz = 0 if soft else 1
            fx = end == 0 and (opt.fixed_x == "all" or k == len(dr.ys) // 2)
            fy = opt.guided == "all" or k == len(dr.ys) // 2
            ops.fix(tag, 1 if fx else 0, 1 if fy else 0, fz, 0, 0, 0)
            if soft:
                ops.node(tag + 1, x, y, float(mesh.z_b[k]))
                ops.fix(tag + 1, 1, 1, 1, 1, 1, 1)
                ops.uniaxialMaterial("Elastic", 90000 + len(bear), opt.soft_kv)
                ops.element("zeroLength", et, tag + 1, tag, "-mat", 90000 + len(bear), "-dir", 3)
                et += 1
            if opt.bearing_k_rot > 0:
                ops.node(tag + 2, x, y, float(mesh.z_b[k]))
                ops.fix(tag + 2, 1, 1, 1, 1, 1, 1)
                ops.uniaxialMaterial("Elastic", 80000 + len(bear), opt.bearing_k_rot)
                ops.element("zeroLength", et, tag + 2, tag, "-mat", 80000 + len(bear), "-dir", 5)
                et += 1
            bear.append(tag)
            tag += 3
    # end diaphragms (C15x33, drawings) between girder end nodes; cross-frames if any
    A_d, I_d, J_d = 9.96 * IN ** 2, 315 * IN ** 4, 1.01 * IN ** 4
    rows = [(0, A_d, I_d), (nx - 1, A_d, I_d)]
    for xf in opt.crossframes:
        rows.append((int(round(xf * (nx - 1))), A_d, opt.crossframe_I))
    for i, A, I in rows:
        for k in range(len(dr.ys) - 1):
            ops.element("elasticBeamColumn", et, int(girder[k, i]), int(girder[k + 1, i]),
                        A, dr.E_s, G_s, J_d, I, 0.1 * I + 1e-8, 3)
            et += 1
    # barriers: lumped mass on the edge rows (and edge beams when they participate)
    bar = new_jersey_barrier()
    for side in dr.barriers:
        j = 0 if side == "left" else ny - 1
        for i in range(nx):
            Le = (mesh.xi[1] - mesh.xi[0]) * (0.5 if i in (0, nx - 1) else 1.0)
            mass[int(deck[i, j])] += dr.barrier_mass * Le
        if opt.barrier_edge > 0:
            zc = 0.5 * dr.t + bar.y_c_m
            nodes = []
            for i in range(nx):           # linked as the girders are (plan rotation free)
                x, y, _ = ops.nodeCoord(int(deck[i, j]))
                ops.node(tag, x, y, zc)
                mass[tag] = 0.0
                ops.rigidLink("beam", int(deck[i, j]), tag)
                ops.node(tag + 1, x, y, zc)
                mass[tag + 1] = 0.0
                dxe = mesh.xi[1] - mesh.xi[0]
                mt = 200000 + 10 * ((0 if side == "left" else 1) * nx + i)
                ops.uniaxialMaterial("Elastic", mt, RIGID * dr.E_c * bar.A_m2 / dxe)
                ops.uniaxialMaterial("Elastic", mt + 1, RIGID * dr.E_c * bar.I_m4 / dxe)
                tie = ([mt + 1], [6]) if opt.tie_plan_rotation else ([], [])
                ops.element("zeroLength", et, tag, tag + 1, "-mat", mt, mt, mt, mt + 1, mt + 1,
                            *tie[0], "-dir", 1, 2, 3, 4, 5, *tie[1])
                et += 1
                nodes.append(tag + 1)
                tag += 2
            Gc = dr.E_c / (2 * (1 + dr.nu_c))
            for a, b_ in zip(nodes, nodes[1:]):
                ops.element("elasticBeamColumn", et, a, b_, bar.A_m2 * opt.barrier_edge, dr.E_c,
                            Gc, 1e-6, bar.I_m4, bar.I_m4 * opt.barrier_edge, 1)
                et += 1
    # added mass between the fascia girders
    if opt.added_psf > 0:
        j0, j1 = mesh.jg[0], mesh.jg[-1]
        for i in range(nx):
            for j in range(j0, j1 + 1):
                wy = 0.5 * ((mesh.yd[min(j + 1, j1)] - mesh.yd[j]) + (mesh.yd[j] - mesh.yd[max(j - 1, j0)]))
                wx = (mesh.xi[1] - mesh.xi[0]) * (0.5 if i in (0, nx - 1) else 1.0)
                mass[int(deck[i, j])] += opt.added_psf * PSF_KG_M2 * wx * wy
    built.xy_deck = np.array([[mesh.xi[i] + mesh.yd[j] * tn, mesh.yd[j]]
                              for i in range(nx) for j in range(ny)])
    # nodal masses: the shell's own mass comes from its section density (ShellMITC4 lumps it);
    # girder, haunch, barrier and added masses as nodal masses
    shell_lump = {}
    for i in range(nx - 1):
        for j in range(ny - 1):
            a = cell * float(mesh.yd[j + 1] - mesh.yd[j])
            for n in (deck[i, j], deck[i + 1, j], deck[i + 1, j + 1], deck[i, j + 1]):
                shell_lump[int(n)] = shell_lump.get(int(n), 0.0) + 0.25 * dr.rho_c * dr.t * a
    for n, mval in mass.items():
        extra = mval - shell_lump.get(n, 0.0)
        if extra > 1e-9:
            ops.mass(n, extra, extra, extra, 0.0, 0.0, 0.0)
    built.mass = mass
    return built


def _analysis_setup(kind="static"):
    import openseespy.opensees as ops
    ops.constraints("Transformation")
    ops.numberer("RCM")
    ops.system("UmfPack")
    ops.test("NormDispIncr", 1e-12, 5, 0)
    ops.algorithm("Linear")
    ops.integrator("LoadControl", 1.0)
    ops.analysis("Static")


# ------------------------------------------------------------------------------- gauges
@dataclass(frozen=True)
class Sensor:
    id: str
    kind: str
    k: int              # girder index
    x: float            # along the girder from its bearing (m)
    z: float            # above the bottom face (m)
    face: str
    sigma: float        # noise SD (sensor units)


def gauge_functional(b: Built, s: Sensor):
    """The sensor as a linear functional of nodal DOFs: [(node, dof 1..6, coefficient)] giving
    SI strain (positive in tension) or vertical displacement (m, up)."""
    xi = b.mesh.xi
    nx = len(xi)
    i = int(np.clip(np.searchsorted(xi, s.x) - 1, 0, nx - 2))
    if s.kind != "strain":
        L = xi[i + 1] - xi[i]
        r = (s.x - xi[i]) / L
        return [(int(b.girder[s.k, i]), 3, 1 - r), (int(b.girder[s.k, i + 1]), 3, r)]
    st = b.dr.steel[s.k]
    zc = st.y_c

    def elem_terms(i, xl):
        # Hermite w'' at xl in element i (nodes a, b): w' = -theta_y
        L = xi[i + 1] - xi[i]
        a, bb = int(b.girder[s.k, i]), int(b.girder[s.k, i + 1])
        r = xl / L
        # second derivatives of the cubic shape functions
        d2 = [(-6 + 12 * r) / L ** 2, (-4 + 6 * r) / L, (6 - 12 * r) / L ** 2, (-2 + 6 * r) / L]
        lev = -(s.z - zc)            # eps = du/dx + lev * w''
        return [(a, 1, -1.0 / L), (bb, 1, 1.0 / L),
                (a, 3, lev * d2[0]), (a, 5, -lev * d2[1]),
                (bb, 3, lev * d2[2]), (bb, 5, -lev * d2[3])]

    # at a node: the mean of the two elements' end values (moment is continuous there except
    # for the link's concentrated couple)
    on_node = np.isclose(xi, s.x, atol=1e-6)
    if on_node.any():
        n = int(np.flatnonzero(on_node)[0])
        terms = []
        if n > 0:
            terms += [(a, d, 0.5 * c) for a, d, c in elem_terms(n - 1, xi[n] - xi[n - 1])]
        if n < nx - 1:
            terms += [(a, d, 0.5 * c) for a, d, c in elem_terms(n, 0.0)]
        if n in (0, nx - 1):
            terms = [(a, d, 2 * c) for a, d, c in terms]
        return terms
    return elem_terms(i, s.x - xi[i])


def read_functional(terms, disp):
    """Value of a functional given ``disp(node, dof)``."""
    return sum(c * disp(n, d) for n, d, c in terms)


# ------------------------------------------------------------------------------- the solved truth
@dataclass
class TruthModel:
    built: Built
    omega: np.ndarray           # rad/s
    zeta: np.ndarray
    phi_deck: np.ndarray        # (n_deck, n_modes) vertical, mass-normalised
    phi_sens: np.ndarray        # (n_sensors, n_modes)
    G: np.ndarray               # (n_sensors, n_deck): response to a unit downward load (SI)
    sensors: list
    rayleigh: tuple
    wall_s: float = 0.0

    @property
    def freqs_hz(self):
        return self.omega / (2 * math.pi)


def solve_truth(dr: Drawings, opt: Options, sensors, dx_target=0.6, verbose=False) -> TruthModel:
    """Build the truth, its modes (to F_MAX_HZ) and its sensors' influence surfaces."""
    import openseespy.opensees as ops
    t0 = time.perf_counter()
    b = build_opensees(dr, opt, dx_target)
    _analysis_setup()
    deck_nodes = b.deck.ravel()
    n_modes = N_MODES_MAX
    with warnings.catch_warnings():
        lam = np.array(ops.eigen("-genBandArpack", n_modes))
    omega = np.sqrt(lam)
    keep = omega / (2 * math.pi) <= F_MAX_HZ
    keep[:4] = True
    idx = np.flatnonzero(keep)
    funcs = [gauge_functional(b, s) for s in sensors]
    need = sorted({n for f in funcs for n, _, _ in f})
    phi_deck = np.zeros((len(deck_nodes), len(idx)))
    phi_sens = np.zeros((len(sensors), len(idx)))
    for c, m in enumerate(idx):
        mode = int(m) + 1
        sc = 1.0        # OpenSees's eigenvectors are mass-normalised with its own M (verify)
        phi_deck[:, c] = [ops.nodeEigenvector(int(n), mode, 3) * sc for n in deck_nodes]
        cache = {n: ops.nodeEigenvector(n, mode) for n in need}
        phi_sens[:, c] = [read_functional(f, lambda n, d: cache[n][d - 1] * sc) for f in funcs]
    omega = omega[idx]
    # Rayleigh damping at the truth's own modes 1 and 2
    w1, w2 = omega[0], omega[1]
    z = opt.damping_ratio
    a0, a1 = 2 * z * w1 * w2 / (w1 + w2), 2 * z / (w1 + w2)
    zeta = a0 / (2 * omega) + a1 * omega / 2
    # influence surfaces by reciprocity: the gauge functional as a load, deck w read back
    G = np.zeros((len(sensors), len(deck_nodes)))
    ops.timeSeries("Constant", 1)
    for si, f in enumerate(funcs):
        ops.pattern("Plain", 1000 + si, 1)
        for n, d, c in f:
            comp = [0.0] * 6
            comp[d - 1] = c
            ops.load(n, *comp)
        ok = ops.analyze(1)
        if ok != 0:
            raise RuntimeError("truth static solve failed")
        w = np.array([ops.nodeDisp(int(n), 3) for n in deck_nodes])
        G[si] = -w                   # a downward unit load at node j
        ops.remove("loadPattern", 1000 + si)
    tm = TruthModel(b, omega, zeta, phi_deck, phi_sens, G, list(sensors), (a0, a1),
                    time.perf_counter() - t0)
    if verbose:
        print(f"truth {dr.name}: {len(deck_nodes)} deck nodes, {len(omega)} modes to "
              f"{omega[-1] / 2 / math.pi:.1f} Hz, f1..3 = {np.round(tm.freqs_hz[:3], 3)} Hz, "
              f"{tm.wall_s:.1f} s", flush=True)
    return tm


# ------------------------------------------------------------------------------- tire patches
_PATCH = [((a - 1.5) / 4.0 * PATCH_ACROSS * 1.0, (c - 0.5) / 2.0 * PATCH_ALONG * 1.0)
          for a in range(4) for c in range(2)]


def patch_weights(b: Built, X, Y):
    """Weights (n_points, n_deck) spreading a unit wheel load at plan positions X, Y over its
    tire patch to the deck nodes (bilinear shape functions of the oblique mesh); points off
    the deck carry nothing."""
    mesh = b.mesh
    tn = _tan(b.dr)
    nx, ny = len(mesh.xi), len(mesh.yd)
    X = np.atleast_1d(X)
    Y = np.atleast_1d(Y)
    rows, cols, vals = [], [], []
    for dy, dx in _PATCH:
        px, py = X + dx, Y + dy
        xi = px - py * tn
        ok = (xi >= 0) & (xi <= mesh.xi[-1]) & (py >= mesh.yd[0]) & (py <= mesh.yd[-1])
        i = np.clip(np.searchsorted(mesh.xi, xi) - 1, 0, nx - 2)
        j = np.clip(np.searchsorted(mesh.yd, py) - 1, 0, ny - 2)
        r = (xi - mesh.xi[i]) / (mesh.xi[i + 1] - mesh.xi[i])
        s = (py - mesh.yd[j]) / (mesh.yd[j + 1] - mesh.yd[j])
        for di, dj, w in ((0, 0, (1 - r) * (1 - s)), (1, 0, r * (1 - s)), (1, 1, r * s),
                          (0, 1, (1 - r) * s)):
            rows.append(np.arange(len(X)))
            cols.append((i + di) * ny + (j + dj))
            vals.append(np.where(ok, w, 0.0) / len(_PATCH))
    import scipy.sparse as sp
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(len(X), nx * ny))


# ------------------------------------------------------------------------------- vehicles
@dataclass(frozen=True)
class Axle:
    x: float            # behind the front axle
    load: float         # N
    gauge: float
    ms: float = 0.0     # sprung mass (0: moving force)
    mu: float = 0.0
    ks: float = 0.0
    cs: float = 0.0
    kt: float = 0.0


def read_vehicle(path) -> tuple:
    d = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    out = []
    for a in d["axles"]:
        q = lambda k, fam, dft=None: parse_quantity(a.get(k, dft), fam, file=str(path), field=k)
        if "sprung_mass" in a:
            ms, mu = q("sprung_mass", "mass"), q("unsprung_mass", "mass", "0 kg")
            out.append(Axle(q("x", "length"), (ms + mu) * G_ACC, q("gauge", "length"), ms, mu,
                            q("suspension_k", "stiffness"), q("suspension_c", "damping"),
                            q("tire_k", "stiffness")))
        else:
            out.append(Axle(q("x", "length"), q("load", "force"), q("gauge", "length")))
    return tuple(out)


def sprung_version(axles, f_body_hz, unsprung_frac, tire_defl_m, zeta_body):
    """Quarter-cars with the moving-force axles: body bounce at ``f_body_hz`` (suspension and
    tire in series), tire stiffness from a static tire deflection."""
    out = []
    for a in axles:
        mt = a.load / G_ACC
        mu = unsprung_frac * mt
        ms = mt - mu
        kt = a.load / tire_defl_m
        keff = ms * (2 * math.pi * f_body_hz) ** 2
        ks = 1.0 / (1.0 / keff - 1.0 / kt)
        out.append(replace(a, ms=ms, mu=mu, ks=ks, cs=2 * zeta_body * math.sqrt(keff * ms), kt=kt))
    return tuple(out)


def body_frequencies(axles):
    """Body-bounce frequency of each quarter-car (the lower root of its 2-DOF system)."""
    fr = []
    for a in axles:
        if a.ms <= 0:
            continue
        M = np.diag([a.ms, a.mu])
        K = np.array([[a.ks, -a.ks], [-a.ks, a.ks + a.kt]])
        w2 = np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real)
        fr.append(math.sqrt(w2[0]) / (2 * math.pi))
    return fr


# ------------------------------------------------------------------------------- a run
@dataclass
class Run:
    id: str
    path: int
    direction: int
    speed_logged: float
    lane_logged: float
    speed: float
    lane: float
    t_pre: float
    t_post: float


def wheel_layout(axles):
    wx, wy, P, ax = [], [], [], []
    for j, a in enumerate(axles):
        if a.gauge > 0:
            for s in (-0.5, 0.5):
                wx.append(a.x); wy.append(s * a.gauge); P.append(0.5 * a.load); ax.append(j)
        else:
            wx.append(a.x); wy.append(0.0); P.append(a.load); ax.append(j)
    return np.array(wx), np.array(wy), np.array(P), np.array(ax)


def t_cross(dr, axles, run):
    wx, wy, _, _ = wheel_layout(axles)
    y_far = abs(run.lane) + float(np.max(np.abs(wy)))
    return (dr.span + y_far * abs(_tan(dr)) + float(wx.max()) + PATCH_ALONG) / run.speed


def wheel_positions(dr, axles, run, tau):
    wx, wy, _, _ = wheel_layout(axles)
    if run.direction == 1:
        X = run.speed * tau[:, None] - wx[None, :]
        Y = np.broadcast_to(run.lane + wy, X.shape)
    else:
        X = dr.span + run.lane * _tan(dr) - run.speed * tau[:, None] + wx[None, :]
        Y = np.broadcast_to(run.lane - wy, X.shape)
    return X, Y


def joint_profile(h, ramp):
    """Road elevation r(x) (m) of a smooth step of height h over ``ramp`` at the joint x = 0."""
    def r(x):
        s = np.clip((x + 0.5 * ramp) / ramp, 0.0, 1.0)
        return h * (3 * s ** 2 - 2 * s ** 3)
    return r


def simulate_run(tm: TruthModel, axles, run: Run, road=None, approach_s=0.6):
    """Sensor histories (tau, Y (n_t, n_sensors) SI) of one run on the truth: modal
    superposition of the truth's modes with the mode-acceleration correction; quarter-cars
    integrated together with the modal equations (Newmark, average acceleration)."""
    b = tm.built
    dr = b.dr
    T = t_cross(dr, axles, run) + run.t_post
    tau = np.arange(-int(round(approach_s / DT_S)), int(math.ceil(T / DT_S)) + 1) * DT_S
    X, Y = wheel_positions(dr, axles, run, tau)
    n_t, n_w = X.shape
    _, _, P0, wax = wheel_layout(axles)
    W = patch_weights(b, X.ravel(), Y.ravel())            # (n_t n_w, n_deck)
    Phi_c = (W @ tm.phi_deck).reshape(n_t, n_w, -1)       # modal displacement under each wheel
    Gc = (W @ tm.G.T).reshape(n_t, n_w, -1)               # static sensor response per wheel
    om, ze = tm.omega, tm.zeta
    nm = len(om)
    dyn = [j for j, a in enumerate(axles) if a.ms > 0]
    dt = DT_S
    q = np.zeros((n_t, nm)); qd = np.zeros(nm); qa = np.zeros(nm)
    P = np.broadcast_to(P0, (n_t, n_w)).copy()            # contact forces (compressive +)
    if not dyn:
        # decoupled modal equations, Newmark average acceleration
        F = np.einsum("tw,twm->tm", -P, Phi_c)           # upward modal force
        keff = om ** 2 + 2 * ze * om * 2 / dt + 4 / dt ** 2
        qq = np.zeros(nm)
        qa = F[0] - om ** 2 * qq
        for n in range(1, n_t):
            rhs = F[n] + (4 / dt ** 2) * qq + (4 / dt) * qd + qa + 2 * ze * om * (2 / dt * qq + qd)
            qn = rhs / keff
            qdn = 2 / dt * (qn - qq) - qd
            qa = F[n] - 2 * ze * om * qdn - om ** 2 * qn
            qq, qd = qn, qdn
            q[n] = qq
    else:
        # coupled: z = [q (nm), z_s, z_u per dynamic axle]
        na = len(dyn)
        N = nm + 2 * na
        Mv = np.ones(N)
        Cb = np.zeros((N, N)); Kb = np.zeros((N, N))
        Cb[:nm, :nm] = np.diag(2 * ze * om); Kb[:nm, :nm] = np.diag(om ** 2)
        for c, j in enumerate(dyn):
            a = axles[j]
            s_, u_ = nm + 2 * c, nm + 2 * c + 1
            Mv[s_], Mv[u_] = a.ms, a.mu
            for (r1, r2, k, cc) in ((s_, u_, a.ks, a.cs),):
                Kb[r1, r1] += k; Kb[r2, r2] += k; Kb[r1, r2] -= k; Kb[r2, r1] -= k
                Cb[r1, r1] += cc; Cb[r2, r2] += cc; Cb[r1, r2] -= cc; Cb[r2, r1] -= cc
        rfun = road if road is not None else (lambda x: np.zeros_like(x))
        xroad = X if run.direction == 1 else dr.span - X   # the joint at the entry
        R = rfun(xroad)                                    # (n_t, n_w)
        kt_w = np.array([axles[j].kt * (0.5 if axles[j].gauge > 0 else 1.0) for j in wax])
        u_of_w = np.array([nm + 2 * dyn.index(j) + 1 if j in dyn else -1 for j in wax])
        # static equilibrium of the vehicle on the deck at t0: start from rest on rigid ground
        zc = np.zeros(N); vc = np.zeros(N); ac = np.zeros(N)

        def system(n):
            K = Kb.copy()
            f = np.zeros(N)
            Ph = Phi_c[n]                                  # (n_w, nm)
            for w in range(n_w):
                u = u_of_w[w]
                if u < 0:                                  # a moving-force axle of the vehicle
                    f[:nm] -= P0[w] * Ph[w]
                    continue
                kt = kt_w[w]
                # contact P = P0 - kt (z_u - phi.q - r); deck gets -P phi; unsprung gets P - P0
                K[:nm, :nm] += kt * np.outer(Ph[w], Ph[w])
                K[:nm, u] -= kt * Ph[w]
                K[u, :nm] -= kt * Ph[w]
                K[u, u] += kt
                f[:nm] -= P0[w] * Ph[w] + kt * R[n, w] * Ph[w]
                f[u] += kt * R[n, w]
            return K, f

        K0, f0 = system(0)
        Mm = np.diag(Mv)
        ac = np.linalg.solve(Mm, f0 - K0 @ zc)
        for n in range(1, n_t):
            K, f = system(n)
            A = K + (2 / dt) * Cb + (4 / dt ** 2) * Mm
            rhs = f + Mm @ ((4 / dt ** 2) * zc + (4 / dt) * vc + ac) + Cb @ ((2 / dt) * zc + vc)
            zn = np.linalg.solve(A, rhs)
            vn = 2 / dt * (zn - zc) - vc
            an = 4 / dt ** 2 * (zn - zc) - 4 / dt * vc - ac
            zc, vc, ac = zn, vn, an
            q[n] = zc[:nm]
            for w in range(n_w):
                u = u_of_w[w]
                if u >= 0:
                    P[n, w] = P0[w] - kt_w[w] * (zc[u] - Phi_c[n, w] @ zc[:nm] - R[n, w])
        if (P < 0).any():
            warnings.warn("a wheel lost contact in the truth run (contact force < 0)")
    # mode acceleration: y = G f - sum phi_s (q'' + 2 zeta w q') / w^2
    qdot = np.gradient(q, dt, axis=0)
    qdd = np.gradient(qdot, dt, axis=0)
    static = np.einsum("tw,tws->ts", P, Gc)               # downward loads -> SI response
    Y = static - (qdd + 2 * ze * om * qdot) / om ** 2 @ tm.phi_sens.T
    acc = np.zeros_like(Y)
    acc[1:-1] = (Y[2:] - 2 * Y[1:-1] + Y[:-2]) / dt ** 2
    kinds = np.array([s.kind for s in tm.sensors])
    Y[:, kinds == "accel"] = acc[:, kinds == "accel"]
    return tau, Y, P


# ------------------------------------------------------------------------------- bridges and cases
@dataclass(frozen=True)
class Site:
    key: str
    file: str
    paths_in: tuple
    damage: tuple           # (girder index, x0 fraction, x1 fraction)
    gain_sensor: int
    drift_sensor: int
    soft_girders: tuple = ()


SITES = {
    "ind045": Site("ind045", "data/independent_truth/ind_045ft.toml", (72.0, 144.0, 216.0),
                   (1, 0.3, 0.5), 1, 6),
    "ind080k": Site("ind080k", "data/independent_truth/ind_080ft_skew.toml", (96.0, 204.0, 312.0),
                    (3, 0.4, 0.6), 2, 7),
    "ind120p": Site("ind120p", "data/independent_truth/ind_120ft_plate.toml", (100.0, 216.0, 332.0),
                    (1, 0.45, 0.65), 3, 8, soft_girders=(4,)),
}
VEHICLE, VEHICLE_SPRUNG = "hs20", "hs20_sprung"
RUNS = ((1, 10.0, 1), (1, 35.0, 1), (2, 25.0, 1), (3, 15.0, 1), (3, 40.0, 1), (2, 30.0, -1))


def site_sensors(site: Site, dr: Drawings, seed: int) -> list:
    """Sensors of a bridge (fixed per bridge; ids and noise levels from the bridge's seed):
    strain at midspan of every girder (bottom flange), at quarter span of girder 2, near the
    first bearing of girder 1 and on the web of an interior girder; accelerations at midspan
    of girders 2 and n-1 and at quarter span; deflections at midspan of girder 1 and the
    middle girder."""
    rng = np.random.default_rng(seed)
    n = len(dr.ys)
    L = dr.span
    mid = n // 2
    plan = [("strain", k, 0.5 * L, "bottom_flange") for k in range(n)]
    plan += [("strain", 1, 0.25 * L, "bottom_flange"), ("strain", 0, 36 * IN, "bottom_flange"),
             ("strain", mid, 0.5 * L, "web")]
    plan += [("accel", 1, 0.5 * L, "bottom_flange"), ("accel", n - 2, 0.5 * L, "bottom_flange"),
             ("accel", mid, 0.25 * L, "bottom_flange")]
    plan += [("disp", 0, 0.5 * L, "bottom_flange"), ("disp", mid, 0.5 * L, "bottom_flange")]
    out, used = [], set()
    for kind, k, x, face in plan:
        while True:
            sid = {"strain": "B", "accel": "A", "disp": "D"}[kind] + str(int(rng.integers(1000, 9999)))
            if sid not in used:
                used.add(sid)
                break
        z = 0.5 * dr.steel[k].depth if face == "web" else 0.0
        lo, hi = NOISE[kind]
        out.append(Sensor(sid, kind, k, float(x), float(z), face, float(rng.uniform(lo, hi))))
    return out


def run_plan(site: Site, seed: int, blank: str = "") -> list:
    rng = np.random.default_rng(seed)
    blank_run = int(rng.integers(0, len(RUNS))) if blank else -1
    runs = []
    for i, (p, mph, d) in enumerate(RUNS):
        lane = site.paths_in[p - 1] * IN
        v = mph * MPH
        r = Run(id=f"1_{i + 1}", path=p, direction=d, speed_logged=round(mph, 1) * MPH,
                lane_logged=round(lane / IN) * IN,
                speed=v + float(rng.uniform(-0.05, 0.05)) * MPH,
                lane=lane + float(rng.uniform(-0.5, 0.5)) * IN,
                t_pre=float(rng.uniform(1.0, 2.5)), t_post=float(rng.uniform(2.0, 3.0)))
        if i == blank_run and blank == "speed":
            r.speed_logged = float("nan")
        if i == blank_run and blank == "offset":
            r.lane_logged = float("nan")
        runs.append(r)
    return runs


@dataclass(frozen=True)
class Effect:
    id: str
    sigma: float            # target severity (noise SD of the most affected sensor)
    sign: int = 1


@dataclass(frozen=True)
class CaseSpec:
    name: str
    site: str
    effects: tuple = ()
    decoy: str | None = None            # "soft_bearings" | "soft_bearing_line"
    decoy_sigma: float = 7.0
    seed: int = 0
    blank: str = ""


SEARCH_DX = 1.5                        # the severity search's mesh (the case's own: 0.6 m)
WEAK, STRONG = 6.5, 18.0               # severity targets (noise SD): weak 5-8, strong >= 15


def independent_cases() -> list[CaseSpec]:
    """The ``independent`` set: every mechanism twice (weak and strong, on two of the three
    bridges), three more on the skewed bridge, two pairs, one null case per bridge and two
    decoys outside the library (soft bearings under every girder; one fascia girder's soft
    bearings): 36 cases."""
    sites = ("ind045", "ind080k", "ind120p")
    cases, n = [], 0
    for i, mid in enumerate(MECHANISM_IDS):
        for j, sev in enumerate((WEAK, STRONG)):
            n += 1
            site = sites[(i + j) % 3]
            blank = ("", "speed", "offset")[(i + 2 * j) % 3]
            if mid in ("speed_error", "lateral_offset"):
                blank = ""
            cases.append(CaseSpec(f"ind_{n:02d}", site, (Effect(mid, sev, 1 if j == 0 else -1),),
                                  seed=7000 + 17 * n, blank=blank))
    for mid in ("bearing_restraint", "girder_damage", "added_mass"):
        n += 1
        cases.append(CaseSpec(f"ind_{n:02d}", "ind080k", (Effect(mid, WEAK),), seed=7000 + 17 * n))
    n += 1
    cases.append(CaseSpec(f"ind_{n:02d}", "ind045", (Effect("bearing_restraint", WEAK),
                                                     Effect("sensor_gain", WEAK)),
                          seed=7000 + 17 * n, blank="offset"))
    n += 1
    cases.append(CaseSpec(f"ind_{n:02d}", "ind120p", (Effect("added_mass", WEAK),
                                                      Effect("lateral_offset", WEAK, -1)),
                          seed=7000 + 17 * n))
    for site in sites:
        n += 1
        cases.append(CaseSpec(f"ind_{n:02d}", site, (), seed=7000 + 17 * n, blank="speed"))
    n += 1
    cases.append(CaseSpec(f"ind_{n:02d}", "ind045", (), decoy="soft_bearings", seed=7000 + 17 * n))
    n += 1
    cases.append(CaseSpec(f"ind_{n:02d}", "ind120p", (), decoy="soft_bearing_line",
                          seed=7000 + 17 * n))
    return cases


def null_case(site: str) -> CaseSpec:
    return next(c for c in independent_cases() if c.site == site and not c.effects and not c.decoy)


# ------------------------------------------------------------------------------- the truth of a case
@dataclass
class Truth:
    spec: CaseSpec
    site: Site
    dr: Drawings
    sensors: list
    runs: list
    opt: Options
    axles: tuple                    # the true vehicle
    vehicle_file: str               # what runs.csv names
    road: object = None
    gains: dict = field(default_factory=dict)
    drifts: dict = field(default_factory=dict)
    dx: float = 0.6


BRIDGE_SEEDS = {"ind045": 4568, "ind080k": 4674, "ind120p": 4675}   # sensors' ids and noise


def bridge_seed(site: Site) -> int:
    return BRIDGE_SEEDS[site.key]


def build_case_truth(spec: CaseSpec, dx=0.6) -> Truth:
    site = SITES[spec.site]
    dr = read_drawings(ROOT / site.file)
    ids = {e.id for e in spec.effects}
    vfile = VEHICLE_SPRUNG if "joint_bump" in ids else VEHICLE
    axles = read_vehicle(ROOT / "data" / "vehicles" / f"{vfile}.toml")
    return Truth(spec, site, dr, site_sensors(site, dr, bridge_seed(site)),
                 run_plan(site, spec.seed, spec.blank), Options(), axles, vfile, dx=dx)


_MODELS: dict = {}


def truth_model(tr: Truth) -> TruthModel:
    key = (tr.site.key, tr.opt, tr.dx)
    if key not in _MODELS:
        if len(_MODELS) > 6:
            _MODELS.pop(next(iter(_MODELS)))
        _MODELS[key] = solve_truth(tr.dr, tr.opt, tr.sensors, dx_target=tr.dx)
    return _MODELS[key]


def truth_histories(tr: Truth, runs=None):
    tm = truth_model(tr)
    return [simulate_run(tm, tr.axles, r, tr.road)[:2] for r in (runs or tr.runs)]


def composite_EI(dr: Drawings, k: int, steel_E_factor=1.0):
    """The engineer's transformed composite section of girder k (tributary width, modular
    ratio from the moduli): E I in N m^2 (used to state a damage case's loss of composite
    E I, the grillage mechanism's parameter)."""
    s = dr.steel[k]
    ys = dr.ys
    left = 0.5 * (ys[k] - ys[k - 1]) if k > 0 else dr.oh_left
    right = 0.5 * (ys[k + 1] - ys[k]) if k < len(ys) - 1 else dr.oh_right
    b = left + right
    Es = dr.E_s * steel_E_factor
    Ac, Ic = b * dr.t, b * dr.t ** 3 / 12
    zc_c = s.depth + dr.haunch + 0.5 * dr.t
    EA = Es * s.A + dr.E_c * Ac
    zna = (Es * s.A * s.y_c + dr.E_c * Ac * zc_c) / EA
    return Es * (s.I + s.A * (s.y_c - zna) ** 2) + dr.E_c * (Ic + Ac * (zc_c - zna) ** 2)


def apply_effect(tr: Truth, eff: Effect, a: float, rng_seed: int) -> dict:
    """Realise ``eff`` at amplitude ``a`` on the truth; returns the parameters to score (in the
    report's names and units; for id-only mechanisms the truth's own parameter, unscored)."""
    rng = np.random.default_rng(rng_seed)
    dr, sgn = tr.dr, eff.sign
    if eff.id == "bearing_restraint":
        tr.opt = replace(tr.opt, bearing_k_rot=a * KIP * IN)
        return {"rotational_stiffness_kip_in_per_rad": a}
    if eff.id == "barrier_participation":
        f = min(a, 1.0)
        tr.opt = replace(tr.opt, barrier_edge=f)
        return {"truth_edge_beam_fraction": f}
    if eff.id == "composite_loss":
        tr.opt = replace(tr.opt, slip_k=a)
        return {"truth_slip_stiffness_kip_in_per_in": a / (KIP / IN / IN)}
    if eff.id == "girder_damage":
        k, f0, f1 = tr.site.damage
        loss_E = min(a, 0.9)
        tr.opt = replace(tr.opt, damage=(k, f0 * dr.span, f1 * dr.span, 1 - loss_E))
        loss = 1 - composite_EI(dr, k, 1 - loss_E) / composite_EI(dr, k)
        tol = 0.1 * dr.span / FT
        return {"girder": dr.names[k], "x_start_ft": {"value": f0 * dr.span / FT, "abs_tol": tol},
                "x_end_ft": {"value": f1 * dr.span / FT, "abs_tol": tol}, "stiffness_loss": loss}
    if eff.id == "added_mass":
        tr.opt = replace(tr.opt, added_psf=a)
        return {"added_mass_psf": a}
    if eff.id == "diaphragm_stiffness":
        tr.opt = replace(tr.opt, crossframes=(1 / 3, 2 / 3), crossframe_I=a * IN ** 4)
        return {"truth_crossframe_I_in4": a}
    if eff.id == "damping":
        z = 0.02 * math.exp(sgn * a)
        tr.opt = replace(tr.opt, damping_ratio=z)
        return {"damping_ratio": z}
    if eff.id == "lateral_offset":
        for r in tr.runs:
            r.lane += sgn * a * IN
        return {"offset_in": sgn * a}
    if eff.id == "speed_error":
        f = 1 + sgn * a
        for r in tr.runs:
            r.speed *= f
        return {"speed_factor": {"value": f, "abs_tol": 0.25 * abs(f - 1)}}
    if eff.id == "joint_bump":
        h = sgn * a * IN
        tr.road = joint_profile(h, float(rng.uniform(2.0, 6.0)) * IN)
        # simulate_run puts the step at each run's entry: the deck stands h above both
        # approaches when the runs go both ways (the exit's step loads the deck no more)
        both = {r.direction for r in tr.runs} == {1, -1}
        return {"bump_height_in": sgn * a, **({"joint": "both"} if both else
                {"joint": "x0", "joint_x_ft": {"value": 0.0, "abs_tol": 0.1 * dr.span / FT}})}
    if eff.id == "vehicle_interaction":
        tr.axles = sprung_version(tr.axles, a, float(rng.uniform(0.08, 0.12)),
                                  float(rng.uniform(0.8, 1.1)) * IN, float(rng.uniform(0.05, 0.1)))
        return {"body_frequency_hz": float(np.mean(body_frequencies(tr.axles)))}
    if eff.id == "sensor_gain":
        i = tr.site.gain_sensor
        g = 1 + sgn * a
        tr.gains[i] = g
        return {"sensor": tr.sensors[i].id, "gain": {"value": g, "abs_tol": 0.25 * abs(g - 1)}}
    if eff.id == "sensor_drift":
        i = tr.site.drift_sensor
        tr.drifts[i] = sgn * a
        return {"sensor": tr.sensors[i].id, "drift_per_s": sgn * a}
    raise ValueError(eff.id)


A_START = {"bearing_restraint": 2e5, "barrier_participation": 0.3, "composite_loss": 2e9,
           "girder_damage": 0.3, "added_mass": 5.0, "diaphragm_stiffness": 300.0, "damping": 0.4,
           "lateral_offset": 6.0, "speed_error": 0.03, "joint_bump": 0.3,
           "vehicle_interaction": 1.7, "sensor_gain": 0.05, "sensor_drift": 0.5}
A_MAX = {"barrier_participation": 1.0, "girder_damage": 0.9, "damping": 1.6,
         "vehicle_interaction": 2.6, "added_mass": 60.0}   # 60 psf: a heavy overlay and utilities
A_MIN = {"vehicle_interaction": 1.2}
DECREASING = {"composite_loss"}       # a larger slip stiffness is a smaller effect


# ------------------------------------------------------------------------------- severity
_AA = {}


def aa_sos():
    if "sos" not in _AA:
        _AA["sos"] = ss.butter(4, AA_HZ, fs=1 / DT_S, output="sos")
    return _AA["sos"]


def _sig(tr):
    return np.array([s.sigma * UNITS[s.kind][1] for s in tr.sensors])


def aligned_change(t0, Y0, t1, Y1, sig, max_shift=0.1, step=5e-3):
    """Per sensor, the largest change (noise SD) after the common time shift that minimises
    the largest change over all sensors (an arrival time is a nuisance)."""
    def per_sensor(dt):
        Y1i = np.column_stack([np.interp(t0, t1 - dt, Y1[:, i], left=0.0, right=Y1[-1, i])
                               for i in range(Y1.shape[1])])
        return (np.abs(Y1i - Y0) / sig).max(axis=0)
    grid = np.arange(-max_shift, max_shift + step / 2, step)
    vals = [per_sensor(d) for d in grid]
    k = int(np.argmin([v.max() for v in vals]))
    best = vals[k]
    for d in np.arange(grid[k] - step, grid[k] + step + 1e-9, step / 5):
        v = per_sensor(d)
        if v.max() < best.max():
            best = v
    return best


def filtered(hist):
    return [(t, ss.sosfilt(aa_sos(), Y, axis=0)) for t, Y in hist]


def change_per_sensor(tr, base, new):
    sig = _sig(tr)
    worst = np.zeros(len(tr.sensors))
    for (t0, Y0), (t1, Y1) in zip(base, new):
        worst = np.maximum(worst, aligned_change(t0[::4], Y0[::4], t1, Y1, sig))
    return worst


def severity_target(nominal: float, gap: float) -> float:
    """The severity a case is made at (noise SD of its most affected sensor): weak 6.5, strong
    18, but never under 2.2 x the null case's model-form gap ``gap`` on that sensor (the
    issue's rule: each at least twice the gap); a strong case stays 2.5 x its weak
    counterpart. Where the gap is over 3.6 SD the weak case leaves the 5-8 SD band (truth.json
    says so: ``severity[].in_band``)."""
    weak = max(WEAK, 2.2 * gap)
    return weak if nominal < 15 else max(STRONG, 2.5 * weak)


def choose_amplitudes(tr: Truth, gap_sigma=None, log=print, search_dx=None):
    """For each effect the amplitude at which its largest change, sensor by sensor against that
    sensor's target (:func:`severity_target` with the null case's model-form gap there,
    ``gap_sigma``, noise SD), reaches 1: ``max_i change_i(a) / T_i = 1``, by secant steps on
    log a. The search may run on a coarser mesh (``search_dx``); the severity written to
    truth.json is measured again on the case's own mesh."""
    params, sev = [], []
    for n, eff in enumerate(tr.spec.effects):
        seed = tr.spec.seed + 101 * (n + 1)
        T_i = np.array([severity_target(eff.sigma, float(g)) for g in
                        (gap_sigma if gap_sigma is not None else np.zeros(len(tr.sensors)))])
        trs = copy.copy(tr)
        if search_dx is not None:
            trs.dx = search_dx

        def change_at(t_, a, base):
            t2 = copy.copy(t_)
            t2.runs = [copy.copy(r) for r in t_.runs]
            t2.gains, t2.drifts = dict(t_.gains), dict(t_.drifts)
            apply_effect(t2, eff, a, seed)
            sig = _sig(t_)
            if eff.id == "sensor_gain":
                i = t_.site.gain_sensor
                v = np.zeros(len(sig))
                v[i] = max(float(np.abs(Y[:, i]).max()) for _, Y in base) * a / sig[i]
                return v
            if eff.id == "sensor_drift":
                i = t_.site.drift_sensor
                v = np.zeros(len(sig))
                T = max(r.t_pre + t_cross(t_.dr, t_.axles, r) + r.t_post for r in t_.runs)
                v[i] = a * (T - 0.5 * min(r.t_pre for r in t_.runs)) / t_.sensors[i].sigma
                return v
            return change_per_sensor(t_, base, filtered(truth_histories(t2)))

        base_s = filtered(truth_histories(trs))
        a = A_START[eff.id]
        h = lambda v: float((v / T_i).max())
        v = change_at(trs, a, base_s)
        prev = None
        for it in range(8):
            i_max = int(np.argmax(v / T_i))
            log(f"    {eff.id}: a = {a:.4g} -> {v[i_max]:.2f} SD on {tr.sensors[i_max].id} "
                f"(target {T_i[i_max]:.1f})")
            if abs(math.log(h(v))) < 0.05:
                break
            slope = -1.0 if eff.id in DECREASING else 1.0
            if prev is not None and abs(math.log(prev[0] / a)) > 1e-6 and prev[1] != h(v):
                slope = math.log(prev[1] / h(v)) / math.log(prev[0] / a)
                slope = math.copysign(min(max(abs(slope), 0.3), 3.0), slope)
            a_new = min(a * (1.0 / h(v)) ** (1.0 / slope), A_MAX.get(eff.id, 1e15))
            a_new = max(a_new, A_MIN.get(eff.id, 0.0))
            if a_new == a:
                break
            prev, a = (a, h(v)), a_new
            v = change_at(trs, a, base_s)
        if search_dx is not None and search_dx != tr.dx:          # measured on the case's mesh
            v = change_at(tr, a, filtered(truth_histories(tr)))
        p = apply_effect(tr, eff, a, seed)
        i_max = int(np.argmax(v / T_i))
        s_ = float(v[i_max])
        params.append({"id": eff.id, "parameters": p})
        sev.append({"sigma": round(s_, 2), "sensor": tr.sensors[i_max].id,
                    "null_gap_sigma": (None if gap_sigma is None
                                       else round(float(gap_sigma[i_max]), 2)),
                    "target": round(float(T_i[i_max]), 2),
                    "in_band": bool((5 <= s_ <= 8) if eff.sigma < 15 else s_ >= 15),
                    "at_least_twice_gap": (None if gap_sigma is None
                                           else bool(s_ >= 2 * gap_sigma[i_max]))})
    return params, sev


def apply_decoy(tr: Truth, gap_sigma=None, log=print, search_dx=None):
    """Soft bearings (every girder) or one fascia girder's soft bearings, sized as a mechanism
    is (:func:`choose_amplitudes`: the largest change against each sensor's target reaches 1;
    severity ~ 1 / stiffness), searched on ``search_dx`` and measured on the case's mesh."""
    spec = tr.spec
    girders = () if spec.decoy == "soft_bearings" else tr.site.soft_girders
    T_i = np.array([severity_target(spec.decoy_sigma, float(g)) for g in
                    (gap_sigma if gap_sigma is not None else np.zeros(len(tr.sensors)))])
    trs = copy.copy(tr)
    if search_dx is not None:
        trs.dx = search_dx

    def change_at(t_, kv, base):
        t2 = copy.copy(t_)
        t2.opt = replace(t_.opt, soft_kv=kv, soft_girders=girders)
        return change_per_sensor(t_, base, filtered(truth_histories(t2)))

    base = filtered(truth_histories(trs))
    kv = 2e9
    for _ in range(6):
        v = change_at(trs, kv, base)
        h = float((v / T_i).max())
        i = int(np.argmax(v / T_i))
        log(f"    {spec.decoy}: kv = {kv:.3g} N/m -> {v[i]:.2f} SD on {tr.sensors[i].id} "
            f"(target {T_i[i]:.1f})")
        if abs(math.log(h)) < 0.06:
            break
        kv *= h
    if search_dx is not None and search_dx != tr.dx:
        v = change_at(tr, kv, filtered(truth_histories(tr)))
    i = int(np.argmax(v / T_i))
    tr.opt = replace(tr.opt, soft_kv=kv, soft_girders=girders)
    s_ = float(v[i])
    sev = [{"sigma": round(s_, 2), "sensor": tr.sensors[i].id,
            "null_gap_sigma": None if gap_sigma is None else round(float(gap_sigma[i]), 2),
            "target": round(float(T_i[i]), 2), "in_band": bool(5 <= s_ <= 8),
            "at_least_twice_gap": None if gap_sigma is None else bool(s_ >= 2 * gap_sigma[i])}]
    what = ("every girder" if not girders else ", ".join(tr.dr.names[k] for k in girders))
    return [{"id": f"{spec.decoy} (decoy)", "parameters": {
        "vertical_stiffness_kip_in_per_bearing": kv / (KIP / IN), "girders": what}}], sev


# ------------------------------------------------------------------------------- acquisition
def acquire(tr: Truth, run: Run, tau, Ys, rng):
    """Records as the acquisition writes them (sensor units, record time)."""
    T = run.t_pre + t_cross(tr.dr, tr.axles, run) + run.t_post
    n_rec = int(T * FS_HZ)
    t_rec = np.arange(n_rec) / FS_HZ
    t_int = np.arange(-0.5, T + 0.05, DT_S)
    sos = aa_sos()
    imp = np.zeros(2000)
    imp[0] = 1.0
    h2 = float(np.sum(ss.sosfilt(sos, imp) ** 2))
    out = np.empty((n_rec, len(tr.sensors)))
    for i, s in enumerate(tr.sensors):
        y = np.interp(t_int - run.t_pre, tau, Ys[:, i], left=0.0, right=Ys[-1, i]) / UNITS[s.kind][1]
        y = y * tr.gains.get(i, 1.0)
        analog = rng.standard_normal(len(t_int)) * math.sqrt(0.7) * s.sigma / math.sqrt(h2)
        yk = np.interp(t_rec, t_int, ss.sosfilt(sos, y + analog))
        yk += rng.standard_normal(n_rec) * math.sqrt(0.3) * s.sigma
        yk += rng.uniform(-1, 1) * ZERO[s.kind]
        yk += tr.drifts.get(i, 0.0) * t_rec
        q = QUANTUM[s.kind]
        out[:, i] = np.round(yk / q) * q
    return t_rec, out


def run_csv(tr: Truth, t_rec, Yr) -> bytes:
    cols = ["time_s"] + [s.id for s in tr.sensors]
    fmts = [DECIMALS[s.kind] for s in tr.sensors]
    body = [",".join(cols)]
    for k in range(len(t_rec)):
        body.append(",".join([f"{t_rec[k]:.5f}"] + ["" if np.isnan(v) else f"{v:.{d}f}"
                                                      for v, d in zip(Yr[k], fmts)]))
    return ("\n".join(body) + "\n").encode()


def record_run(tr: Truth, run: Run, rng) -> bytes:
    tau, Ys = simulate_run(truth_model(tr), tr.axles, run, tr.road)[:2]
    t_rec, Yr = acquire(tr, run, tau, Ys, rng)
    if rng.uniform() < 0.25:                        # a few missing samples
        i = int(rng.integers(0, Yr.shape[1]))
        j = int(rng.integers(0, Yr.shape[0] - 20))
        Yr[j:j + int(rng.integers(3, 15)), i] = np.nan
    return run_csv(tr, t_rec, Yr)


def _len(m):
    return f"{m / IN:.2f} in"


def write_case(tr: Truth, out_dir: Path, params, sev, decoy_params, wall_s) -> Path:
    out_dir = Path(out_dir)
    tmp = out_dir.with_name(out_dir.name + ".tmp")
    if tmp.exists():
        shutil.rmtree(tmp)
    (tmp / "runs").mkdir(parents=True)
    (tmp / "vehicles").mkdir()
    shutil.copy(ROOT / tr.site.file, tmp / "bridge.toml")
    shutil.copy(ROOT / "data" / "vehicles" / f"{tr.vehicle_file}.toml",
                tmp / "vehicles" / f"{tr.vehicle_file}.toml")
    tn = _tan(tr.dr)
    lines = ["sensor_id,kind,girder,x,y,z,face,units,notes"]
    for s in tr.sensors:
        y = tr.dr.ys[s.k]
        lines.append(f"{s.id},{s.kind},{tr.dr.names[s.k]},{_len(s.x + y * tn)},{_len(y)},"
                     f"{_len(s.z)},{s.face},{UNITS[s.kind][0]},")
    write_atomic(tmp / "sensors.csv", "\n".join(lines) + "\n")
    rng = np.random.default_rng(tr.spec.seed + 7)
    rl = ["run_id,vehicle,speed,lane_offset,direction,fs_hz,file,notes,antialias_hz"]
    for r in tr.runs:
        fname = f"runs/{r.id}.csv.gz"
        write_atomic(tmp / fname, gzip.compress(record_run(tr, r, rng), mtime=0))
        speed = "" if np.isnan(r.speed_logged) else f"{r.speed_logged / MPH:.1f} mph"
        lane = "" if np.isnan(r.lane_logged) else f"{r.lane_logged / IN:.0f} in"
        note = f"path {r.path}" + ("" if speed else "; speed not recorded") + \
            ("" if lane else "; path offset not recorded")
        rl.append(f"{r.id},{tr.vehicle_file},{speed},{lane},{'+x' if r.direction > 0 else '-x'},"
                  f"{FS_HZ:g},{fname},{note},{AA_HZ:g}")
    write_atomic(tmp / "runs.csv", "\n".join(rl) + "\n")
    write_atomic(tmp / "README.md", f"""# Independent-truth case {tr.spec.name}

A diagnostic load test of the bridge of `bridge.toml` ({tr.dr.name}), recorded as a
data-acquisition export. Made by `generators/independent_truth.py` (version {VERSION}, seed
{tr.spec.seed}) on a shell-deck model of the bridge (not the grillage). The physics of the test
may differ from `bridge.toml` in a way that is concealed (in the sealed `truth.json`, read by the
scorer only).

* sensors: {len(tr.sensors)} (strain in microstrain, acceleration in in/s^2, deflection in in),
  positions in `sensors.csv` (deck coordinates);
* runs: {len(tr.runs)} passes of the test vehicle (`vehicles/`), speeds and paths as the field
  notes give them (`runs.csv`; blank where not recorded);
* acquisition: {FS_HZ:g} Hz after a {AA_HZ:g} Hz anti-alias low-pass filter, each record starting
  before the vehicle arrives; missing samples are empty cells.
""")
    scored = {}
    for m in params:
        scored[m["id"]] = ("id only: " + ID_ONLY[m["id"]]) if m["id"] in ID_ONLY else "id and values"
    mech = [{"id": m["id"], "parameters": ({} if m["id"] in ID_ONLY else m["parameters"]),
             **({"truth_parameters": m["parameters"]} if m["id"] in ID_ONLY else {})}
            for m in params]
    truth = {
        "verdict": ("unexplained" if tr.spec.decoy else
                    "missing_physics" if params else "no_missing_physics"),
        "mechanisms": mech if not tr.spec.decoy else [],
        "scored": scored,
        "severity": sev,
        "severity_sigma": [s["sigma"] for s in sev],
        "decoy": tr.spec.decoy,
        "decoy_parameters": decoy_params,
        "bridge": tr.site.file,
        "generator": "generators/independent_truth.py",
        "version": VERSION,
        "seed": tr.spec.seed,
        "mesh_dx_m": tr.dx,
        "generation_s": round(wall_s, 1),
    }
    write_atomic(tmp / "truth.json", json.dumps(truth, indent=2) + "\n")
    os.chmod(tmp / "truth.json", 0o444)
    if out_dir.exists():
        shutil.rmtree(out_dir)
    tmp.rename(out_dir)
    return out_dir


def generate_case(spec: CaseSpec, out_root, gap_sigma=None, dx=0.6, log=print,
                  search_dx=SEARCH_DX) -> Path:
    t0 = time.perf_counter()
    tr = build_case_truth(spec, dx=dx)
    decoy = []
    if spec.decoy:
        decoy, sev = apply_decoy(tr, gap_sigma, log, search_dx=search_dx)
        params = []
    else:
        params, sev = choose_amplitudes(tr, gap_sigma, log, search_dx=search_dx)
    out = write_case(tr, Path(out_root) / spec.name, params, sev, decoy, time.perf_counter() - t0)
    what = spec.decoy or ", ".join(e.id for e in spec.effects) or "null"
    log(f"{spec.name}: {what} ({spec.site}) severity {[s['sigma'] for s in sev]} SD, "
        f"{time.perf_counter() - t0:.0f} s")
    return out


# ------------------------------------------------------------------------------- verification
def verify(site_key: str, dx=0.6, log=print) -> dict:
    """Checks of the truth model by other routes: (1) midspan deflection under a line load
    across the deck at midspan against P L^3 / (48 E I) of the whole cross-section as one
    transformed composite beam (hand formula from the drawings); (2) the first frequency
    against the simply supported beam's (pi / 2 L^2) sqrt(E I / m); (3) the influence surface
    (reciprocity) against a direct static solve; (4) the gauge functional against the element
    forces OpenSees reports; (5) OpenSees's mass normalisation against the lumped masses."""
    import openseespy.opensees as ops
    site = SITES[site_key]
    dr = read_drawings(ROOT / site.file)
    sensors = site_sensors(site, dr, bridge_seed(site))
    tm = solve_truth(dr, Options(), sensors, dx_target=dx)
    _MODELS[(site_key, Options(), dx)] = tm           # the null truth of this mesh, reusable
    b = tm.built
    out = {"bridge": site_key, "deck_nodes": int(b.deck.size), "modes": len(tm.omega),
           "f_hz": [round(float(f), 4) for f in tm.freqs_hz[:4]], "build_s": round(tm.wall_s, 1)}
    # whole-section transformed beam (hand): steel girders + the full slab width
    W = dr.ys[-1] - dr.ys[0] + dr.oh_left + dr.oh_right
    # heights above the slab mid-surface (z = 0): girder centroid at z_g
    EA = sum(dr.E_s * s.A for s in dr.steel) + dr.E_c * W * dr.t
    zna = sum(dr.E_s * s.A * zg for s, zg in zip(dr.steel, b.mesh.z_g)) / EA
    EI = (sum(dr.E_s * (s.I + s.A * (zg - zna) ** 2) for s, zg in zip(dr.steel, b.mesh.z_g))
          + dr.E_c * (W * dr.t ** 3 / 12 + W * dr.t * zna ** 2))
    m_len = (dr.rho_c * dr.t * W + sum(s.mass + dr.rho_c * dr.haunch * s.flange_w for s in dr.steel)
             + dr.barrier_mass * len(dr.barriers))
    L = dr.span
    f_beam = math.pi / (2 * L ** 2) * math.sqrt(EI / m_len)
    out["f1_beam_hz"] = round(f_beam, 4)
    out["f1_ratio_truth_over_beam"] = round(float(tm.freqs_hz[0]) / f_beam, 4)
    # static line load across the deck at midspan (the analysis of solve_truth)
    ops.timeSeries("Constant", 7)
    ops.pattern("Plain", 7, 7)
    imid = len(b.mesh.xi) // 2
    yd = b.mesh.yd
    wts = np.array([0.5 * ((yd[min(j + 1, len(yd) - 1)] - yd[j]) + (yd[j] - yd[max(j - 1, 0)]))
                    for j in range(len(yd))])
    P = 100e3
    for j, wj in enumerate(wts):
        ops.load(int(b.deck[imid, j]), 0, 0, -P * wj / W, 0, 0, 0)
    ops.analyze(1)
    wg = np.array([ops.nodeDisp(int(b.girder[k, imid]), 3) for k in range(len(dr.ys))])
    w_hand = P * L ** 3 / (48 * EI)
    out["static_mean_girder_deflection_mm"] = round(-1e3 * float(wg.mean()), 4)
    out["static_hand_deflection_mm"] = round(1e3 * w_hand, 4)
    out["static_ratio_truth_over_hand"] = round(float(-wg.mean()) / w_hand, 4)
    # gauge functional vs element forces (midspan strain of girder 2 under the same load)
    s = next(x for x in sensors if x.kind == "strain" and abs(x.x - 0.5 * L) < 1e-6 and x.k == 1)
    eps_f = read_functional(gauge_functional(b, s), lambda n, d: ops.nodeDisp(n, d))
    st = dr.steel[s.k]
    e_l = b.girder_elem[(s.k, imid - 1)]
    e_r = b.girder_elem[(s.k, imid)]
    fl, fr = ops.eleResponse(e_l, "localForce"), ops.eleResponse(e_r, "localForce")
    N = 0.5 * (fl[6] - fr[0])                      # tension positive
    Mz = 0.5 * (fl[11] - fr[5])                    # end moments at the shared node
    eps_elem = [N / (dr.E_s * st.A) + sgn * Mz * st.y_c / (dr.E_s * st.I) for sgn in (1, -1)]
    out["gauge_functional_ue"] = round(1e6 * eps_f, 4)
    out["gauge_element_force_ue"] = round(1e6 * min(eps_elem, key=lambda e: abs(e - eps_f)), 4)
    ops.remove("loadPattern", 7)
    # reciprocity: G against a direct solve for a unit load at a deck node near midspan
    jn = b.mesh.jg[1]
    ops.pattern("Plain", 8, 7)
    ops.load(int(b.deck[imid, jn]), 0, 0, -1.0, 0, 0, 0)
    ops.analyze(1)
    direct = read_functional(gauge_functional(b, s), lambda n, d: ops.nodeDisp(n, d))
    recip = tm.G[sensors.index(s), imid * len(yd) + jn]
    out["reciprocity_rel_err"] = float(abs(direct - recip) / abs(direct))
    ops.remove("loadPattern", 8)
    # OpenSees's eigenvector normalisation (phi' M phi = 1 with its M) against the masses this
    # module lumps by hand (shell rho t area / 4 per node, line masses, barriers): 1 when the
    # mass bookkeeping agrees
    ops.eigen("-genBandArpack", 2)
    mm = sum(b.mass[n] * sum(v ** 2 for v in ops.nodeEigenvector(n, 1)[:3])
             for n in b.mass if b.mass[n] > 0)
    out["modal_mass_mode1_with_lumped_masses"] = round(mm, 6)
    for k_, v in out.items():
        log(f"  {k_}: {v}")
    return out


# ------------------------------------------------------------------------------- the engineer's model
def _benchmark_module():
    import importlib.util
    if "benchmark_cases" in sys.modules:
        return sys.modules["benchmark_cases"]
    spec = importlib.util.spec_from_file_location("benchmark_cases", ROOT / "generators" / "benchmark_cases.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["benchmark_cases"] = mod
    spec.loader.exec_module(mod)
    return mod


def _engineer_sensors(dr, sensors):
    tn = _tan(dr)
    return [{"id": s.id, "kind": s.kind, "k": s.k, "x_span": s.x, "x": s.x + dr.ys[s.k] * tn,
             "y": dr.ys[s.k], "z": s.z} for s in sensors]


def engineer_static(site: Site, dr, sensors, axles, X, Y):
    """The engineer's grillage (the committed bridge file) under static wheel loads at X, Y
    (n_pos, n_wheels): sensor values (n_pos, n_sensors) SI."""
    import scipy.sparse.linalg as spla
    from grillage_lib.files.bridge_file import load_bridge
    bc = _benchmark_module()

    class _T:
        pass
    t = _T()
    t.sensors = _engineer_sensors(dr, sensors)
    b0 = load_bridge(ROOT / site.file)
    model, R = bc._output_rows(t, b0)
    _, _, P0, _ = wheel_layout(axles)
    F = bc._loads_history(model.grid, X, np.ascontiguousarray(Y), np.broadcast_to(P0, X.shape))
    lu = spla.splu(model.K.tocsc())
    U = np.zeros_like(F)
    U[:, model.free] = lu.solve(np.ascontiguousarray(F[:, model.free].T)).T
    return U @ R.T


def engineer_histories(site: Site, dr, sensors, axles_file, runs, dt=2e-3):
    """The engineer's grillage, moving force, each run (public simulate): (tau, Y) SI."""
    from grillage_lib.assembly import assemble
    from grillage_lib.dynamics import sensor_outputs, simulate
    from grillage_lib.files.bridge_file import load_bridge
    from grillage_lib.files.vehicle_file import load_vehicle
    b0 = load_bridge(ROOT / site.file)
    model = assemble(b0)
    specs = [(s["id"], s["kind"], s["k"], s["x_span"], s["y"], s["z"]) for s in _engineer_sensors(dr, sensors)]
    out = sensor_outputs(model, specs)
    veh = load_vehicle(ROOT / "data" / "vehicles" / f"{axles_file}.toml")
    res = []
    for r in runs:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sim = simulate(model, veh, r.speed, lane_offset_m=r.lane, dt_s=dt, method="full",
                           free_vibration_s=r.t_post, outputs=out, direction=r.direction,
                           approach_m=100 * IN)
        Y = np.column_stack([sim.acc[s.id] if s.kind == "accel" else sim.disp[s.id] for s in sensors])
        res.append((sim.time_s, Y))
    return res


def engineer_modes(site: Site, n=4):
    from grillage_lib.assembly import assemble
    from grillage_lib.files.bridge_file import load_bridge
    from grillage_lib.modal import solve_modes
    return np.asarray(solve_modes(assemble(load_bridge(ROOT / site.file)), n).frequencies_hz)


def null_gap(site_key: str, dx=0.6, log=print) -> dict:
    """The null case's model-form gap between the engineer's grillage and the truth: first
    frequencies; static strain and deflection per sensor (the test vehicle crawling each path,
    the peak of each sensor); and the dynamic gap per sensor in noise SD over the null case's
    runs (filtered, best common arrival shift within 1 s)."""
    site = SITES[site_key]
    spec = null_case(site_key)
    tr = build_case_truth(spec, dx=dx)
    tm = truth_model(tr)
    f_t = tm.freqs_hz[:4]
    f_e = engineer_modes(site, 4)
    rows = []
    for j in range(3):
        rows.append({"bridge": site_key, "quantity": f"frequency_mode{j + 1}", "sensor": "",
                     "kind": "frequency", "girder": "", "unit": "Hz", "truth": float(f_t[j]),
                     "model": float(f_e[j]), "gap_pct": 100 * float(f_e[j] / f_t[j] - 1)})
    # static crawl on each path
    dr = tr.dr
    xs = np.arange(-1.0, dr.span + 30 * FT, 0.25)
    peak_t = np.zeros(len(tr.sensors)); peak_e = np.zeros(len(tr.sensors))
    lane_t, lane_e = [], []             # each path's signed peaks: the gap anywhere
    for p in tr.site.paths_in:
        r = Run("s", 1, 1, 1.0, p * IN, 1.0, p * IN, 0, 0)
        X, Y = wheel_positions(dr, tr.axles, r, xs)
        _, _, P0, _ = wheel_layout(tr.axles)
        Wm = patch_weights(tm.built, X.ravel(), Y.ravel())
        Yt = np.einsum("w,pws->ps", P0, (Wm @ tm.G.T).reshape(X.shape[0], X.shape[1], -1))
        Ye = engineer_static(tr.site, dr, tr.sensors, tr.axles, X, Y)
        lane_t.append(_signed_peak(Yt)); lane_e.append(_signed_peak(Ye))
        larger = np.abs(lane_t[-1]) > np.abs(peak_t)      # each sensor's path of largest response
        peak_t[larger], peak_e[larger] = lane_t[-1][larger], lane_e[-1][larger]
    # the gap anywhere: on each path, the model's peak against the truth's, as a share of the
    # sensor's largest response (a gauge under the far lane errs by a share of its own peak)
    rel = np.abs(np.array(lane_e) - np.array(lane_t)) / np.maximum(np.abs(peak_t), 1e-30)
    gap_any, path_any = 100 * rel.max(axis=0), rel.argmax(axis=0)
    for i, s in enumerate(tr.sensors):
        if s.kind == "accel":
            continue
        u, f = UNITS[s.kind]
        rows.append({"bridge": site_key, "quantity": f"static_{s.kind}", "sensor": s.id,
                     "kind": s.kind, "girder": dr.names[s.k],
                     "unit": u, "truth": peak_t[i] / f, "model": peak_e[i] / f,
                     "gap_pct": 100 * float(peak_e[i] / peak_t[i] - 1),
                     "gap_any_pct": float(gap_any[i]), "gap_any_path": int(path_any[i]) + 1})
    # dynamic gap in noise SD, per sensor (for the severity rule)
    th = filtered(truth_histories(tr))
    eh = filtered([(t, Y) for t, Y in engineer_histories(tr.site, dr, tr.sensors, tr.vehicle_file, tr.runs)])
    sig = _sig(tr)
    gap = np.zeros(len(tr.sensors))
    for (t0, Y0), (t1, Y1) in zip(th, eh):
        gap = np.maximum(gap, aligned_change(t0[::4], Y0[::4], t1, Y1, sig, max_shift=1.0, step=0.01))
    for i, s in enumerate(tr.sensors):
        rows.append({"bridge": site_key, "quantity": "dynamic_gap_noise_sd", "sensor": s.id,
                     "kind": s.kind, "girder": dr.names[s.k], "unit": "noise SD",
                     "truth": float("nan"), "model": float("nan"), "gap_pct": float("nan"),
                     "gap_sd": float(gap[i])})
    return {"rows": rows, "gap_sigma": gap.tolist(), "sensors": [s.id for s in tr.sensors],
            "version": VERSION}


def _signed_peak(Y):
    """Each column's value of largest magnitude (with its sign)."""
    return Y[np.argmax(np.abs(Y), axis=0), np.arange(Y.shape[1])]


def write_null_gap_table(gaps: dict, path=ROOT / "results" / "tables" / "independent_null_gap.csv"):
    """``results/tables/independent_null_gap.csv`` from :func:`null_gap` results (one per
    bridge): frequencies, static strains and deflections per sensor, dynamic gap in noise SD."""
    import pandas as pd
    rows = [r for g in gaps.values() for r in g["rows"]]
    df = pd.DataFrame(rows)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, df.to_csv(index=False, float_format="%.6g"))
    return df


def null_gap_table(out_root=ROOT / "results" / "benchmark_cases_independent", dx=0.6,
                   path=ROOT / "results" / "tables" / "independent_null_gap.csv", log=print):
    """The null cases' measured model-form gap of the three bridges as a table (computed once,
    cached next to the cases; minutes the first time): what the book shows."""
    return write_null_gap_table({k: gap_cache(out_root, k, dx, log) for k in SITES}, path)


def gap_cache(out_root, site_key, dx=0.6, log=print):
    p = Path(out_root) / f"_null_gap_{site_key}.json"
    if p.exists():
        g = json.loads(p.read_text())
        if g.get("version") == VERSION:
            return g
    t0 = time.perf_counter()
    g = null_gap(site_key, dx=dx, log=log)
    p.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(p, json.dumps(g, indent=1) + "\n")
    log(f"null gap {site_key}: {time.perf_counter() - t0:.0f} s")
    return g


# ------------------------------------------------------------------------------- committed runs
def committed_run(site_key: str, dx: float, run_index: int = 0):
    """One run of a bridge's null case on a given mesh, as the acquisition writes it (bytes of
    the CSV): what ``data/independent_truth/committed/`` keeps and the test regenerates."""
    spec = null_case(site_key)
    tr = build_case_truth(spec, dx=dx)
    rng = np.random.default_rng(spec.seed + 7)
    return record_run(tr, tr.runs[run_index], rng)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default=str(ROOT / "results" / "benchmark_cases_independent"))
    p.add_argument("--only", nargs="*", default=None)
    p.add_argument("--verify", action="store_true", help="the truth model's own checks")
    p.add_argument("--gap", action="store_true", help="write results/tables/independent_null_gap.csv")
    p.add_argument("--dx", type=float, default=0.6, help="shell element target size (m)")
    a = p.parse_args(argv)
    if a.verify:
        res = {k: verify(k, a.dx) for k in SITES}
        print(json.dumps(res, indent=1))
        return
    cases = [c for c in independent_cases() if not a.only or c.name in a.only]
    need = SITES if a.gap else sorted({c.site for c in cases
                                       if not (Path(a.out) / c.name / "truth.json").exists()})
    gaps = {k: gap_cache(a.out, k, a.dx) for k in need}
    if a.gap:
        print(write_null_gap_table(gaps).to_string())
    failed = []
    for c in cases:
        if (Path(a.out) / c.name / "truth.json").exists():
            continue
        try:
            generate_case(c, a.out, np.array(gaps[c.site]["gap_sigma"]), dx=a.dx)
        except Exception:
            import traceback
            print(f"{c.name}: FAILED\n{traceback.format_exc()}", flush=True)
            failed.append(c.name)
    if failed:
        raise SystemExit(f"failed: {failed}")


if __name__ == "__main__":
    main()
