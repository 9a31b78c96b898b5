"""The independent truth generator (generators/independent_truth.py): a committed run is
reproduced, and the shell-deck truth agrees with hand formulas by another route.

They use coarse meshes (shell elements 0.9-1.5 m) so that they take seconds.
"""
import gzip
import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
COMMITTED = ROOT / "data" / "independent_truth" / "committed"

pytest.importorskip("openseespy.opensees")


def _gen():
    if "independent_truth" in sys.modules:
        return sys.modules["independent_truth"]
    spec = importlib.util.spec_from_file_location("independent_truth",
                                                  ROOT / "generators" / "independent_truth.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["independent_truth"] = mod
    spec.loader.exec_module(mod)
    return mod


def _table(raw: bytes):
    lines = raw.decode().strip().splitlines()
    cols = lines[0].split(",")
    vals = np.array([[float(v) if v else np.nan for v in ln.split(",")] for ln in lines[1:]])
    return cols, vals


def test_truth_against_hand_formulas():
    """Coarse truth of the 45 ft bridge: midspan deflection under a line load across the deck
    within 5 % of P L^3 / (48 E I) of the whole transformed cross-section (shear lag, shear
    deformation and Poisson's ratio make the shell model differ by a few per cent); first
    frequency within 8 % of the beam formula; the strain gauge's functional equal to the strain
    from OpenSees's own element forces (1e-6); the influence surface by reciprocity equal to a
    direct solve (1e-5); OpenSees's mass normalisation consistent with the masses lumped by hand
    (3 %)."""
    gen = _gen()
    v = gen.verify("ind045", dx=1.5, log=lambda *a: None)
    assert abs(v["static_ratio_truth_over_hand"] - 1) < 0.05
    assert abs(v["f1_ratio_truth_over_beam"] - 1) < 0.08
    assert v["gauge_functional_ue"] == pytest.approx(v["gauge_element_force_ue"], rel=1e-6)
    assert v["reciprocity_rel_err"] < 1e-5
    # OpenSees's mass-normalised mode 1 against the masses lumped by hand: 1.7 % on this
    # coarse mesh, 0.2 % on the production mesh
    assert v["modal_mass_mode1_with_lumped_masses"] == pytest.approx(1.0, abs=0.03)


def test_committed_run_is_reproduced():
    """The committed coarse-mesh run of the 45 ft null case is regenerated from its seed and
    version: same columns and samples, every value within two quanta of the acquisition's
    resolution (ARPACK and BLAS may differ in the last digits between machines)."""
    gen = _gen()
    meta = (COMMITTED / "README.md").read_text()
    assert f"version {gen.VERSION}" in meta
    path = COMMITTED / "ind045_null_run5_dx1.5.csv.gz"
    cols0, ref = _table(gzip.decompress(path.read_bytes()))
    cols1, new = _table(gen.committed_run("ind045", dx=1.5, run_index=4))
    assert cols1 == cols0
    assert new.shape == ref.shape
    kinds = {s.id: s.kind for s in gen.site_sensors(gen.SITES["ind045"],
                                                    gen.read_drawings(ROOT / gen.SITES["ind045"].file),
                                                    gen.bridge_seed(gen.SITES["ind045"]))}
    for j, c in enumerate(cols0[1:], start=1):
        q = gen.QUANTUM[kinds[c]]
        both = ~np.isnan(ref[:, j])
        assert (np.isnan(new[:, j]) == ~both).all()
        assert np.max(np.abs(new[both, j] - ref[both, j])) <= 2 * q + 1e-12, c


def test_torsional_modes_converge_with_the_mesh():
    """A model form converges as the shell mesh is refined; a penalty artifact grows with it.
    On the 45 ft bridge, from 1.5 m to 0.9 m elements, the truth's torsional f2 and transverse
    f3 must move by less than 0.5 % (measured -0.30 and -0.09 %), while version 1.2's links (the
    girders' plan rotation tied to ShellMITC4's drilling rotation, ``tie_plan_rotation=True``)
    move them by more than 1 % (measured +1.89 and +3.44 %; 3.6 and 5.8 % from 1.2 to 0.6 m:
    benchmarks/truth_model_form.py, section 5). About 15 s."""
    gen = _gen()
    dr = gen.read_drawings(ROOT / gen.SITES["ind045"].file)

    def change(tie):
        f = [gen.solve_truth(dr, gen.Options(tie_plan_rotation=tie), [], dx).freqs_hz[1:3]
             for dx in (1.5, 0.9)]
        return np.abs(f[1] / f[0] - 1)

    assert np.all(change(False) < 0.005), change(False)
    assert np.any(change(True) > 0.01), change(True)
