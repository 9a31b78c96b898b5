"""Make the four small recordings of tests/test_diagnosis_budget.py (committed under
tests/data/budget_cases/; run ``python tests/budget_cases_make.py`` to remake them, about
3 minutes).

The truth is made by another route than the model under test: the OpenSees grillage of the
benchmark generator (generators/benchmark_cases.py: lumped mass, its own Newmark
integration) on **twice the engineer's mesh** along the span, so that the recordings differ
from the engineer's model by a mesh and a mass-form gap. On the 69 ft five-girder bridge,
three runs (paths 1-3) and a fourth on path 2 (held out by the diagnosis's default), ten
sensors:

* ``null``: nothing concealed;
* ``added_mass``: 3 % of the bridge's mass added (``added_mass_psf`` over the deck between the
  fascia girders, the generator's realisation);
* ``frequency``: every girder line's mass divided by 1.005^2, so that the first frequency is
  0.5 % above the engineer's and nothing else changes (no static effect);
* ``damping``: the damping ratio 1.5 times the engineer's (2 % -> 3 %);
* ``heavy_added_mass``: 35 % of the bridge's mass added (a heavy overlay and utilities; the
  first frequency 13.5 % low, four frequency-budget SDs);
* ``gain``: one strain gauge reading 6 % high (``GAIN``), about one SD of a grillage's 5 %
  strain allowance but four and a half of what these records, a mesh and mass-form gap from
  the model, show of the idealisation (budget.data_scale's floor, 1 %, and the measured
  discretisation part, 0.3 %).
"""
from __future__ import annotations

import math
import sys
from dataclasses import replace as dcr
from pathlib import Path

import numpy as np
from conftest import generator_module

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "tests" / "data" / "budget_cases"
RUNS = ((1, 15.0, 1), (2, 35.0, 1), (3, 25.0, 1))
KINDS = ("null", "added_mass", "frequency", "damping", "heavy_added_mass", "gain")
GAIN = 0.06                   # a gauge reading 6 % high: about one SD of the 5 % allowance
HEAVY_MASS_FRACTION = 0.35    # a heavy overlay and utilities: the first frequency 13.5 % low


def site(gen):
    """The 69 ft benchmark bridge and its 16 sensors."""
    return gen.S069


def refined(bridge):
    x = np.asarray(bridge.x_nodes_m, float)
    return bridge.replace(x_nodes_m=np.sort(np.concatenate([x, 0.5 * (x[1:] + x[:-1])])))


def make(kind, out=OUT, seed=21):
    gen = generator_module("benchmark_cases")
    st = site(gen)
    spec = gen.CaseSpec(f"t_{kind}", st.key, (), seed=seed, runs=RUNS)
    tr = gen.build_truth(spec)
    tr.bridge = refined(tr.bridge)
    params = []
    b = tr.bridge
    if kind in ("added_mass", "heavy_added_mass"):
        m = sum(g.mass_kg_m for g in b.girders)
        w = b.girder_y_m[-1] - b.girder_y_m[0]
        frac = 0.03 if kind == "added_mass" else HEAVY_MASS_FRACTION
        psf = frac * m / (gen.PSF_KG_M2 * w)
        p = gen.apply_effect(tr, gen.Effect("added_mass", 0.0, amplitude=psf), psf, 1)
        params.append({"id": "added_mass", "parameters": p})
    elif kind == "frequency":
        tr.bridge = b.replace(girders=tuple(dcr(g, mass_kg_m=g.mass_kg_m / 1.005 ** 2)
                                            for g in b.girders))
    elif kind == "damping":
        p = gen.apply_effect(tr, gen.Effect("damping", 0.0), math.log(1.5), 1)
        params.append({"id": "damping", "parameters": p})
    elif kind == "gain":
        p = gen.apply_effect(tr, gen.Effect("sensor_gain", 0.0, amplitude=GAIN), GAIN, 1)
        params.append({"id": "sensor_gain", "parameters": p})
    elif kind != "null":
        raise ValueError(kind)
    rng = np.random.default_rng(seed + 7)
    return gen.write_case(tr, Path(out) / kind, params, [], rng, 0.0)


if __name__ == "__main__":
    for k in (sys.argv[1:] or KINDS):
        print(k, make(k), flush=True)
