"""Independent check: OpenSeesPy running the exported script builds the identical grillage."""
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, grid_doc
from grillage_lib.assembly import assemble
from grillage_lib.files.bridge_file import bridge_from_dict, load_bridge
from grillage_lib.loads import point_vector
from grillage_lib.modal import solve_modes
from grillage_lib.opensees_export import opensees_frequencies, opensees_static
from grillage_lib.response import static_solve

pytest.importorskip("openseespy.opensees")

SHIPPED = sorted((ROOT / "data" / "bridges").glob("*.toml"))
TOL = 1e-3   # 0.1 %, the acceptance figure; the two codes agree to round-off in practice


def check_against_opensees(bridge):
    lumped = assemble(bridge, mass="lumped")
    ours = solve_modes(lumped, 6).frequencies_hz
    theirs = opensees_frequencies(bridge, 6)
    assert np.max(np.abs(theirs / ours - 1)) < TOL, (ours, theirs)
    # static deflection under a point load at the node nearest the middle of the deck
    g = lumped.grid
    i, k = g.n_sections // 2, g.n_girders // 2
    f = -1.0e5 * point_vector(g, *g.node_xy[g.node(i, k)])
    u = static_solve(lumped, f)
    u_os = opensees_static(bridge, f)
    w, w_os = u[0::3], u_os[0::3]
    assert np.max(np.abs(w_os - w)) < TOL * np.max(np.abs(w))
    return ours, theirs


@pytest.mark.parametrize("skew,spring,polar", [(0.0, None, None), (30.0, "2e8 N*m", 150.0)])
def test_synthetic_grid_matches_opensees(skew, spring, polar):
    check_against_opensees(bridge_from_dict(grid_doc(skew_deg=skew, rot_spring=spring,
                                                      polar=polar)))


@pytest.mark.skipif(not SHIPPED, reason="no shipped bridges yet")
@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_bridge_matches_opensees(path):
    check_against_opensees(load_bridge(path))


def test_sway_inertia_reaches_opensees():
    # the sway about a fixed bottom-flange bearing is a rotary mass on one end rotation: the
    # exported model carries it, and both codes agree with it as without it; it moves the
    # first frequency by more than the tolerance, so the agreement is not by omission
    # (every girder held: the first frequency drops 0.84 %, Rayleigh's hand estimate 0.80 %)
    doc = grid_doc(skew_deg=30.0)
    doc["supports"] = {"fixed_along_span": ["G1", "G2", "G3", "G4", "G5"]}
    with_sway = bridge_from_dict(doc)
    ours, theirs = check_against_opensees(with_sway)
    plain = solve_modes(assemble(with_sway.replace(sway_girders=()), mass="lumped"), 1)
    assert plain.frequencies_hz[0] / ours[0] - 1 > 5 * TOL
