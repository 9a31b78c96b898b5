"""The bridge as the model sees it: explicit member properties in SI units.

A :class:`Bridge` is what a bridge file (explicit or engineering form) becomes once it is read
and validated. Every length is in m, modulus in Pa, inertia in m^4, mass per length in kg/m,
rotational stiffness in N m/rad. The grid (nodes and members) is built from it by
:func:`grillage_lib.grid.build_grid`.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class GirderLine:
    """One longitudinal grillage line (a girder with its share of the deck)."""

    name: str
    y_m: float            # transverse position, from girder line 1
    E_pa: float
    I_m4: float           # flexural inertia (composite where the deck acts with it)
    G_pa: float
    J_m4: float           # St Venant torsion constant
    mass_kg_m: float      # mass per length carried by the line
    polar_mass_kg_m: float = 0.0   # torsional mass moment of inertia per length (kg m^2/m)
    z_na_m: float = float("nan")   # neutral axis above the bottom face (strain output)
    depth_m: float = float("nan")  # girder depth (information only)
    # the downstand form (Bridge.form == "downstand"): the steel on its own, below the deck
    steel_A_m2: float = float("nan")       # steel section area
    steel_I_m4: float = float("nan")       # steel's second moment about its own centroid
    steel_offset_m: float = float("nan")   # deck mid-surface to the steel centroid (down)
    steel_zc_m: float = float("nan")       # steel centroid above the bottom face
    steel_mass_kg_m: float = 0.0           # the part of mass_kg_m at the steel centroid
    strip_A_m2: float = 0.0                # deck outside the membrane panels (the overhang),
                                           # at deck level, transformed to E_pa
    strip_I_m4: float = 0.0                # own bending of the deck strip (and of barriers
                                           # acting non-compositely), transformed to E_pa


@dataclass(frozen=True)
class TransverseSlab:
    """Equivalent transverse slab strips between neighbouring girder lines (massless)."""

    E_pa: float
    thickness_m: float
    G_pa: float
    stiffness_factor: float = 1.0   # multiplies EI and GJ (diaphragms, cross-frames)


@dataclass(frozen=True)
class Membrane:
    """The deck's in-plane (membrane) stiffness in the downstand form: plane-stress panels
    between neighbouring girder lines at the deck's mid-surface."""

    E_pa: float
    poisson: float
    thickness_m: float


@dataclass(frozen=True)
class Diaphragm:
    """A diaphragm line: extra transverse bending and torsion stiffness at one cross-section."""

    x_m: float
    EI_nm2: float
    GJ_nm2: float


@dataclass(frozen=True)
class StiffnessModifier:
    """Bending stiffness of one girder line scaled by ``factor`` between x_start and x_end."""

    girder: int           # 0-based girder line index
    x_start_m: float
    x_end_m: float
    factor: float


@dataclass(frozen=True)
class Damping:
    model: str = "rayleigh"        # rayleigh | modal | stiffness | caughey
    ratio: float = 0.02
    modes: tuple[int, ...] = (1, 2)


@dataclass(frozen=True)
class Bridge:
    name: str
    span_m: float
    girders: tuple[GirderLine, ...]
    x_nodes_m: np.ndarray                     # cross-section positions along the span, 0..span
    skew_rad: float = 0.0
    transverse: TransverseSlab | None = None
    damping: Damping = field(default_factory=Damping)
    mass_model: str = "consistent"            # consistent | lumped
    deck_left_y_m: float | None = None        # deck edges, for wheels on overhangs
    deck_right_y_m: float | None = None
    bearing_rot_stiffness_nm_rad: float = 0.0 # rotational spring at every girder end (bending)
    sway_girders: tuple[int, ...] = ()        # girders fixed along the span at the first
                                              # bearing line, on bearings at their bottom face
                                              # (the superstructure sways with their end
                                              # rotation: assembly.sway_inertia)
    diaphragms: tuple[Diaphragm, ...] = ()
    modifiers: tuple[StiffnessModifier, ...] = ()
    source: str = ""                          # the file it came from
    form: str = "plane"                       # plane | downstand (grid.build_grid)
    membrane: Membrane | None = None          # the deck's membrane (downstand form)

    @property
    def n_girders(self) -> int:
        return len(self.girders)

    @property
    def girder_y_m(self) -> np.ndarray:
        return np.array([g.y_m for g in self.girders])

    @property
    def left_edge_m(self) -> float:
        return self.girder_y_m[0] if self.deck_left_y_m is None else self.deck_left_y_m

    @property
    def right_edge_m(self) -> float:
        return self.girder_y_m[-1] if self.deck_right_y_m is None else self.deck_right_y_m

    @property
    def centre_y_m(self) -> float:
        """Default lane offset: midway between the deck edges."""
        return 0.5 * (self.left_edge_m + self.right_edge_m)

    def girder_index(self, name_or_number) -> int:
        """0-based index of a girder given by its name or its 1-based line number."""
        for k, g in enumerate(self.girders):
            if str(name_or_number) == g.name:
                return k
        try:
            k = int(str(name_or_number)) - 1
        except ValueError:
            raise KeyError(f"no girder named {name_or_number!r}; girders are "
                           f"{[g.name for g in self.girders]}") from None
        if not 0 <= k < self.n_girders:
            raise KeyError(f"girder line {name_or_number} outside 1..{self.n_girders}")
        return k

    def replace(self, **changes) -> "Bridge":
        """A copy with some fields changed (the bridge itself is immutable)."""
        return dataclasses.replace(self, **changes)

    def with_girder(self, k: int, **changes) -> "Bridge":
        gs = list(self.girders)
        gs[k] = dataclasses.replace(gs[k], **changes)
        return self.replace(girders=tuple(gs))
