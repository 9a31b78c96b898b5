"""The public API: every name in ``grillage_lib.__all__`` resolves, and importing the package
loads none of the heavy modules until a name is used (the command line starts fast)."""
import subprocess
import sys

import grillage_lib


def test_every_public_name_resolves_and_is_documented():
    for name in grillage_lib.__all__:
        obj = getattr(grillage_lib, name)
        if name != "__version__":
            assert obj.__doc__ and obj.__doc__.strip(), f"{name} has no docstring"
    assert grillage_lib.__version__.count(".") >= 2


def test_unknown_name_says_where_the_names_are():
    try:
        grillage_lib.simulat  # noqa: B018
    except AttributeError as exc:
        assert "__all__" in str(exc)
    else:  # pragma: no cover
        raise AssertionError("a misspelt name must raise AttributeError")


def test_import_is_lazy():
    code = ("import sys, grillage_lib; "
            "heavy = [m for m in ('grillage_lib.dynamics', 'grillage_lib.diagnosis.pipeline', "
            "'numba', 'scipy.sparse') if m in sys.modules]; print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_readme_python_example_runs_on_the_public_api():
    # the README's Python example imports nothing but the package and runs as written
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    blocks = re.findall(r"```python\n(.*?)```", (root / "README.md").read_text(), re.S)
    assert blocks, "the README has a Python example"
    for code in blocks:
        imports = re.findall(r"^\s*(?:from|import)\s+([\w.]+)", code, re.M)
        assert set(imports) == {"grillage_lib"}, imports
        out = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True,
                             text=True, check=True)
        freqs = [float(v) for v in re.findall(r"\d+\.\d+", out.stdout.splitlines()[0])]
        assert len(freqs) == 3 and freqs == sorted(freqs) and freqs[0] > 1.0
        assert "deflection of girder 3: -" in out.stdout     # downward under the truck


def test_packages_read_no_repository_file_relative_to_their_source(tmp_path):
    # both packages copied alone, as a wheel installs them, run from another repository: the
    # library needs nothing outside itself, and the thesis finds data/ and results/ from the
    # working directory's repository root (its transcribed tables are package data)
    import shutil
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    site, repo = tmp_path / "site", tmp_path / "repo"
    for pkg in ("grillage_lib", "thesis"):
        shutil.copytree(root / pkg, site / pkg, ignore=shutil.ignore_patterns("__pycache__"))
    (repo / "sub").mkdir(parents=True)
    (repo / "pyproject.toml").write_text("")
    code = ("import sys; sys.path.insert(0, sys.argv[1]); import grillage_lib.sweep as S, thesis; "
            "from thesis import calibration as C; assert S.__file__.startswith(sys.argv[1]); "
            "assert str(thesis.TABLES_DIR).startswith(sys.argv[1]); "
            "print(len(S.engine_digest()), thesis.thesis_table('5.3').shape[0]); "
            "print(C.BRIDGE_FILE); print(C.TABLES)")
    out = subprocess.run([sys.executable, "-c", code, str(site)], cwd=repo / "sub",
                         capture_output=True, text=True, check=True).stdout.splitlines()
    assert out[0] == "64 4"
    assert Path(out[1]) == repo.resolve() / "data" / "bridges" / "i287_span_092ft.toml"
    assert Path(out[2]) == repo.resolve() / "results" / "tables"


# ---- numpydoc: Parameters and Returns on every public function --------------------------------
# The checks (numpydoc.validate): PR01 a parameter left undocumented, PR02 a documented parameter
# the signature does not have, RT01 a function without a Returns section. Public: the names in
# grillage_lib.__all__, thesis.__all__ and grillage_lib.sweep.__all__.
DOC_CHECKS = {"PR01", "PR02", "RT01"}
# public names whose modules are being rebuilt by others (diagnosis, files.recordings, modal,
# kernels, vehicles) and have not had their Parameters/Returns written yet: each must leave this
# list when its docstring is done (the test fails on a listed name that passes, so the list only
# shrinks)
DOC_PENDING = {
    "grillage_lib.diagnosis.pipeline.diagnose",
    "grillage_lib.files.recordings.Recordings",
    "grillage_lib.files.recordings.load_recordings",
    "grillage_lib.kernels.leaf_spring_force",
    "grillage_lib.modal.Modes",
    "grillage_lib.modal.solve_modes",
    "grillage_lib.vehicles.Vehicle",
    "grillage_lib.vehicles.moving_force",
    "grillage_lib.vehicles.natural_frequencies",
    "grillage_lib.vehicles.sprung_mass",
    "grillage_lib.vehicles.tractor_semitrailer",
}


def _public_objects():
    import importlib
    import inspect

    import thesis
    from grillage_lib import sweep
    for mod, names in (("grillage_lib", grillage_lib.__all__), ("thesis", thesis.__all__),
                       ("grillage_lib.sweep", sweep.__all__)):
        for name in names:
            obj = getattr(importlib.import_module(mod), name)
            obj = getattr(obj, "py_func", obj)            # a numba kernel: its Python function
            if inspect.isfunction(obj) or inspect.isclass(obj):
                yield f"{obj.__module__}.{obj.__qualname__}"


def test_public_functions_document_parameters_and_returns():
    import numpydoc.validate

    failing = {}
    for qual in sorted(set(_public_objects())):
        errors = [c for c, _ in numpydoc.validate.validate(qual)["errors"] if c in DOC_CHECKS]
        if errors:
            failing[qual] = errors
    assert set(failing) - DOC_PENDING == set(), {k: failing[k] for k in set(failing) - DOC_PENDING}
    assert DOC_PENDING - set(failing) == set(), "documented now: remove from DOC_PENDING"
