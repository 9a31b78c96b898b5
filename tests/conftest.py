import importlib.util
import os
import sys

# One BLAS thread: the library's small banded factorisations stall for seconds with OpenBLAS
# threads fighting over the two cores of this machine (measured in the field-data tests).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from pathlib import Path  # noqa: E402

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"

# Keep numba's on-disk cache inside the repo's ignored folder when tests run from a clean clone.
os.environ.setdefault("NUMBA_CACHE_DIR", str(ROOT / ".cache" / "numba"))


def generator_module(name: str = "benchmark_cases"):
    """The truth generator ``generators/<name>.py`` as a module (the generators are scripts,
    not a package: loaded from their file, once per process, under ``sys.modules[name]`` so
    that their dataclasses pickle).

    Parameters
    ----------
    name : str
        The generator's file name without ``.py``.

    Returns
    -------
    module
        The loaded generator.
    """
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, ROOT / "generators" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture
def beam_doc():
    """The interfaces page's single beam line as a parsed document."""
    return {
        "bridge": {"name": "beam", "span": "25 m"},
        "girders": [{"y": "0 m", "E": "29.43 GPa", "I": "2.9 m^4", "G": "11.3 GPa",
                     "J": "0.05 m^4", "mass": "2303 kg/m", "z_na": "30 in"}],
        "mesh": {"n_long": 28},
    }


def grid_doc(skew_deg=0.0, n_long=20, ys=(0.0, 2.5, 5.0, 7.5, 8.5), rot_spring=None,
             polar=None, edges=("-1.0 m", "9.7 m")):
    """A five-line grillage with unequal spacings, overhangs and optional skew."""
    g = []
    for k, y in enumerate(ys):
        d = {"y": f"{y} m", "E": "200 GPa", "I": f"{0.05 * (1 + 0.1 * k)} m^4", "G": "77 GPa",
             "J": "2e-5 m^4", "mass": f"{3000 + 100 * k} kg/m", "z_na": "0.8 m"}
        if polar:
            d["polar_mass"] = f"{polar} kg*m"
        g.append(d)
    doc = {"bridge": {"name": "grid", "span": "28 m", "skew": f"{skew_deg} deg",
                      "deck_left_y": edges[0], "deck_right_y": edges[1]},
           "girders": g, "transverse": {"E": "25 GPa", "thickness": "0.2 m"},
           "mesh": {"n_long": n_long}}
    if rot_spring:
        doc["supports"] = {"rotational_stiffness": rot_spring}
    return doc
