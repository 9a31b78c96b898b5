"""How many modes the independent null cases' records identify: the free vibration after each
crossing (the accelerometers, the window the diagnosis's modal data use) fitted with one, two
and three damped modes sharing their frequencies across channels
(:func:`grillage_lib.diagnosis.locate.free_decay_modes`, the engineer's model's frequencies as
starting values), per run; printed as the mean and the SD over the six runs, beside the shell
truth's frequencies (``results/benchmarks/truth_model_form.txt``).

Run: ``python benchmarks/independent_record_modes.py`` (about 2 min: each committed null case
is diagnosed blind first, for its located arrivals). Prints; writes nothing.
"""
from __future__ import annotations

import shutil
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from grillage_lib.assembly import assemble  # noqa: E402
from grillage_lib.diagnosis import diagnose  # noqa: E402
from grillage_lib.diagnosis.locate import free_decay_modes  # noqa: E402
from grillage_lib.modal import solve_modes  # noqa: E402

CASES = ROOT / "data" / "independent_truth" / "committed" / "cases"
TRUTH_F_HZ = {"ind_32": (6.259, 6.426, 9.820), "ind_33": (3.034, 3.270, 5.491),
              "ind_34": (2.772, 2.860, 4.637)}      # truth_model_form.txt, truth 1.3


def main():
    warnings.simplefilter("ignore")
    for case, f_truth in TRUTH_F_HZ.items():
        with tempfile.TemporaryDirectory() as tmp:
            blind = Path(tmp) / case
            shutil.copytree(CASES / case, blind, ignore=shutil.ignore_patterns("truth.json"))
            res = diagnose(blind / "bridge.toml", blind)
        f_model = solve_modes(assemble(res.bridge), 3).frequencies_hz
        acc = [j for j, s in enumerate(res.sensors) if s.kind == "accel"]
        fits = {1: [], 2: [], 3: []}
        window = []
        for r in res.runs:
            m = r.t > r.arrival + r.t_cross + 0.05
            X = (r.Y[m][:, acc] - r.zero[acc]) / res.noise.sigma[acc]
            window.append(r.t[m][-1] - r.t[m][0])
            for n in fits:
                out = free_decay_modes(r.t[m], X, list(f_model[:n]), n_modes=n)
                if out is not None:
                    fits[n].append(np.sort(out[0]))
        print(f"{case}: truth f1-3 {f_truth} Hz, engineer's model {np.round(f_model, 3)} Hz, "
              f"free vibration {min(window):.1f}-{max(window):.1f} s")
        for n, rows in fits.items():
            a = np.array(rows)
            print(f"  {n} mode(s): mean {np.round(a.mean(axis=0), 3)} Hz, SD over {len(a)} runs "
                  f"{np.round(a.std(axis=0, ddof=1), 3)} Hz "
                  f"({np.round(100 * a.std(axis=0, ddof=1) / a.mean(axis=0), 1)} %)")


if __name__ == "__main__":
    main()
