"""Nodes and members of the grillage (thesis section 3.1).

One node per girder line at each cross-section; a girder member between consecutive
cross-sections of a line, and a massless transverse slab member between neighbouring lines at
every cross-section (strip width half the sum of the two neighbouring cross-section spacings,
half a spacing at the bearing lines; I = b d^3/12, J = b d^3/6, thesis eqs. 3.6-3.7). With skew
the cross-sections run parallel to the bearing lines (an oblique mesh): node (i, k) sits at
``x = s_i + y_k tan(skew)``, ``y = y_k``, where ``s_i`` is the cross-section's position along
the span measured on girder line 1's bearing-line origin.

Node numbering follows the thesis's table after Figure 4.17: cross-section major,
``node = i * n_girders + k`` (0-based).

**The downstand form** (``bridge.form == "downstand"``; Hambly 1991, ch. 5): the nodes lie on
the deck's mid-surface and carry, after the plane grillage's ``3 n_nodes`` DOFs, the deck's
in-plane displacements ``u`` (along x) and ``v`` (along y), at ``3 n_nodes + 2 node`` and ``+ 1``.
Each girder member is the steel section ``steel_offset`` below the deck on rigid offsets, with
the deck strip outside the panels (the overhang) and the strip's own bending at deck level
(:func:`grillage_lib.elements.eccentric_beam_stiffness`); the deck between neighbouring girder
lines is a plane-stress panel per mesh cell (:func:`grillage_lib.elements.membrane_stiffness`).
Composite action then comes from the geometry: the girders' bending strains the deck in its
plane, and unequal bending of neighbouring girders shears the panel between them, which a
plane grillage of transformed sections cannot represent. The transverse members are the
plane form's.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bridge import Bridge

GIRDER, TRANSVERSE = 0, 1


@dataclass(frozen=True)
class Grid:
    bridge: Bridge
    s_m: np.ndarray          # cross-section positions along the span (n_sections,)
    y_m: np.ndarray          # girder line positions (n_girders,)
    node_xy: np.ndarray      # (n_nodes, 2)
    mem_nodes: np.ndarray    # (n_members, 2) int
    mem_kind: np.ndarray     # GIRDER | TRANSVERSE
    mem_line: np.ndarray     # girder line (girder members) or left line (transverse)
    mem_section: np.ndarray  # cross-section index i (left end for girder members)
    mem_L: np.ndarray
    mem_alpha: np.ndarray    # angle from global x (rad)
    mem_EI: np.ndarray
    mem_GJ: np.ndarray
    mem_m: np.ndarray        # mass per length (kg/m)
    mem_I0: np.ndarray       # torsional mass per length (kg m^2/m)
    # the downstand form (zeros / empty in the plane form)
    downstand: bool = False
    mem_EA: np.ndarray | None = None    # axial rigidity at deck level (N)
    mem_ES: np.ndarray | None = None    # first moment sum EA_j e_j about the deck (N m)
    mem_me: np.ndarray | None = None    # sum m_j e_j (kg), parts below the deck
    mem_me2: np.ndarray | None = None   # sum m_j e_j^2 (kg m)
    panel_nodes: np.ndarray | None = None   # (n_panels, 4) counter-clockwise
    panel_Et: np.ndarray | None = None      # E t of each panel (N/m)
    panel_nu: float = 0.2

    @property
    def n_sections(self) -> int:
        return len(self.s_m)

    @property
    def n_girders(self) -> int:
        return len(self.y_m)

    @property
    def n_nodes(self) -> int:
        return self.node_xy.shape[0]

    @property
    def n_dof(self) -> int:
        return (5 if self.downstand else 3) * self.n_nodes

    def u_dof(self, node):
        """The in-plane DOF along x of ``node`` (downstand form); ``+ 1`` is along y."""
        return 3 * self.n_nodes + 2 * np.asarray(node)

    def node(self, i: int, k: int) -> int:
        """Node id of cross-section i on girder line k (both 0-based)."""
        return i * self.n_girders + k

    def girder_member(self, k: int, i: int) -> int:
        """Member id of the girder member of line k from cross-section i to i+1."""
        return k * (self.n_sections - 1) + i


def build_grid(bridge: Bridge) -> Grid:
    """Nodes and members of ``bridge``'s grillage."""
    s = np.asarray(bridge.x_nodes_m, dtype=float)
    y = bridge.girder_y_m
    ns, ng = len(s), len(y)
    tan = np.tan(bridge.skew_rad)
    ii, kk = np.meshgrid(np.arange(ns), np.arange(ng), indexing="ij")
    node_xy = np.column_stack([(s[ii] + y[kk] * tan).ravel(), y[kk].ravel()])

    down = bridge.form == "downstand"
    if down:
        check_downstand(bridge)
    nodes, kind, line, sec, L, alpha, EI, GJ, m, I0 = ([] for _ in range(10))
    EA, ES, me, me2 = ([] for _ in range(4))
    ds = np.diff(s)
    for k, g in enumerate(bridge.girders):
        for i in range(ns - 1):
            nodes.append((i * ng + k, (i + 1) * ng + k))
            kind.append(GIRDER); line.append(k); sec.append(i)
            L.append(ds[i]); alpha.append(0.0)
            mid = 0.5 * (s[i] + s[i + 1])
            factor = 1.0
            for mod in bridge.modifiers:
                if mod.girder == k and mod.x_start_m <= mid <= mod.x_end_m:
                    factor *= mod.factor
            GJ.append(g.G_pa * g.J_m4)
            m.append(g.mass_kg_m); I0.append(g.polar_mass_kg_m)
            if down:        # a modifier scales the steel section (area and inertia alike)
                e, E, f = g.steel_offset_m, g.E_pa, factor
                EA.append(E * (f * g.steel_A_m2 + g.strip_A_m2))
                ES.append(E * f * g.steel_A_m2 * e)
                EI.append(E * (f * (g.steel_I_m4 + g.steel_A_m2 * e**2) + g.strip_I_m4))
                me.append(g.steel_mass_kg_m * e); me2.append(g.steel_mass_kg_m * e**2)
            else:
                EI.append(g.E_pa * g.I_m4 * factor)

    if ng > 1:
        t = bridge.transverse
        width = np.empty(ns)
        width[0], width[-1] = ds[0] / 2, ds[-1] / 2
        width[1:-1] = (ds[:-1] + ds[1:]) / 2
        d = t.thickness_m
        cos = np.cos(bridge.skew_rad)
        extra_EI = np.zeros(ns)
        extra_GJ = np.zeros(ns)
        for dia in bridge.diaphragms:
            i = int(np.argmin(np.abs(s - dia.x_m)))
            extra_EI[i] += dia.EI_nm2
            extra_GJ[i] += dia.GJ_nm2
        for i in range(ns):
            b = width[i]
            for k in range(ng - 1):
                dy = y[k + 1] - y[k]
                nodes.append((i * ng + k, i * ng + k + 1))
                kind.append(TRANSVERSE); line.append(k); sec.append(i)
                L.append(dy / cos)
                alpha.append(np.arctan2(dy, dy * tan))
                EI.append(t.stiffness_factor * t.E_pa * b * d**3 / 12 + extra_EI[i])
                GJ.append(t.stiffness_factor * t.G_pa * b * d**3 / 6 + extra_GJ[i])
                m.append(0.0); I0.append(0.0)
                if down:
                    EA.append(0.0); ES.append(0.0); me.append(0.0); me2.append(0.0)

    arr = lambda v, dt=float: np.asarray(v, dtype=dt)  # noqa: E731
    extra = {}
    if down:
        mb = bridge.membrane
        panels = [(i * ng + k, (i + 1) * ng + k, (i + 1) * ng + k + 1, i * ng + k + 1)
                  for i in range(ns - 1) for k in range(ng - 1)]
        extra = dict(downstand=True, mem_EA=arr(EA), mem_ES=arr(ES), mem_me=arr(me),
                     mem_me2=arr(me2), panel_nodes=arr(panels, np.int64).reshape(-1, 4),
                     panel_Et=np.full(len(panels), mb.E_pa * mb.thickness_m),
                     panel_nu=mb.poisson)
    return Grid(bridge=bridge, s_m=s, y_m=y, node_xy=node_xy,
                mem_nodes=arr(nodes, np.int64).reshape(-1, 2), mem_kind=arr(kind, np.int64),
                mem_line=arr(line, np.int64), mem_section=arr(sec, np.int64), mem_L=arr(L),
                mem_alpha=arr(alpha), mem_EI=arr(EI), mem_GJ=arr(GJ), mem_m=arr(m),
                mem_I0=arr(I0), **extra)


def check_downstand(bridge: Bridge) -> None:
    """The downstand form's data are complete: a membrane, and every girder's steel section
    below the deck. Raises ValueError naming what is missing."""
    if bridge.membrane is None:
        raise ValueError(f"{bridge.source or bridge.name}: the downstand form needs the deck's "
                         "membrane ([membrane] E, poisson, thickness)")
    for g in bridge.girders:
        vals = (g.steel_A_m2, g.steel_I_m4, g.steel_offset_m, g.steel_zc_m)
        if not all(np.isfinite(v) and v > 0 for v in vals):
            raise ValueError(f"{bridge.source or bridge.name}: girder {g.name}: the downstand "
                             "form needs steel_A, steel_I, steel_offset and steel_zc, all > 0")
