"""Result writers: atomic, and a rerun that reproduces a file leaves it untouched."""
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

from grillage_lib.files.output import write_atomic  # noqa: E402
from thesis import ResultsFolder, repository_root  # noqa: E402


def test_repository_root_found_from_a_subfolder(tmp_path):
    (tmp_path / "pyproject.toml").write_text("")
    sub = tmp_path / "notebooks" / "deep"
    sub.mkdir(parents=True)
    assert repository_root(sub) == tmp_path.resolve()


def test_repository_root_missing_says_what_to_do(tmp_path):
    with pytest.raises(FileNotFoundError, match="pyproject.toml"):
        repository_root(tmp_path)


def test_table_rewritten_only_when_changed(tmp_path):
    out = ResultsFolder("res", root=tmp_path)
    df = pd.DataFrame({"span_ft": [29.0, 69.0], "deflection_in": [0.0233371234, 0.159295]})
    out.save_table(df, "t")
    path = tmp_path / "res" / "tables" / "t.csv"
    text = path.read_text()
    assert text.splitlines()[1] == "29,0.0233371"          # 6 significant digits
    os.utime(path, (1_000_000, 1_000_000))
    out.save_table(df.copy(), "t")                           # same content: untouched
    assert path.stat().st_mtime == 1_000_000
    out.save_table(df.assign(deflection_in=[0.1, 0.2]), "t")  # changed: rewritten
    assert path.stat().st_mtime != 1_000_000
    assert [p.name for p in path.parent.iterdir()] == ["t.csv"]   # no temporary file left


def test_identical_figures_are_identical_bytes(tmp_path):
    out = ResultsFolder("res", root=tmp_path)

    def draw():
        fig, ax = plt.subplots()
        ax.plot([0, 1, 2], [0, 1, 4])
        return fig

    out.save_figure(draw(), "f", show=False)
    first = (tmp_path / "res" / "figures" / "f.png").read_bytes()
    out.save_figure(draw(), "f", show=False)
    assert (tmp_path / "res" / "figures" / "f.png").read_bytes() == first
    plt.close("all")


def test_write_atomic_leaves_the_old_file_when_writing_fails(tmp_path):
    path = tmp_path / "a.txt"
    write_atomic(path, "old")
    with pytest.raises(TypeError):
        write_atomic(path, 12345)                 # not str/bytes: the write fails midway
    assert path.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]


def test_results_tables_do_not_carry_last_digit_noise(tmp_path):
    """A table whose values differ in the tenth significant digit (another machine's BLAS or
    thread count) is written as the same bytes by both writers of results tables, while a
    change in the fourth digit still shows; a user's time history keeps ten digits."""
    import numpy as np

    from grillage_lib.files.output import RESULTS_SIGNIFICANT_DIGITS, write_table_atomic

    rng = np.random.default_rng(3)
    # values well away from a rounding boundary at six digits
    base = np.round(rng.uniform(1.0, 9.0, 50), 6) + 1.3e-8
    texts = []
    for k, rel in enumerate((0.0, 3e-10, 2e-4)):
        df = pd.DataFrame({"deflection_in": -base * (1.0 + rel)})
        folder = ResultsFolder(f"res{k}", root=tmp_path)
        folder.save_table(df, "t")
        write_table_atomic(df, tmp_path / f"w{k}.csv", RESULTS_SIGNIFICANT_DIGITS)
        texts.append(((tmp_path / f"res{k}" / "tables" / "t.csv").read_text(),
                      (tmp_path / f"w{k}.csv").read_text()))
    assert texts[0] == texts[1]
    assert texts[0][0] != texts[2][0] and texts[0][1] != texts[2][1]
    write_table_atomic(pd.DataFrame({"x": [1.0 + 3e-9]}), tmp_path / "h.csv")
    assert (tmp_path / "h.csv").read_text().splitlines()[1] == "1.000000003"


def test_json_summaries_and_mixed_columns_are_rounded_too(tmp_path):
    """The JSON summaries (``ch5_summary.json``) and a table column mixing words and numbers
    carry the tables' significant digits: last-digit noise gives the same bytes, while
    strings, integers and NaN are kept as they are."""
    import json
    import math

    import numpy as np

    from grillage_lib.files.output import (RESULTS_SIGNIFICANT_DIGITS, round_significant,
                                           write_json_atomic, write_table_atomic)

    assert RESULTS_SIGNIFICANT_DIGITS == 6
    doc = {"ratio": 1.0000500395474667, "n": 29, "flag": True, "name": "ch5", "none": None,
           "nested": [{"x": np.float64(-0.023338167772919232), "y": np.float32(0.1)},
                      (0.7466666666666667, float("nan"))]}
    r = round_significant(doc)
    assert r["ratio"] == 1.00005 and r["n"] == 29 and type(r["n"]) is int
    assert r["flag"] is True and r["name"] == "ch5" and r["none"] is None
    assert r["nested"][0] == {"x": -0.0233382, "y": 0.1}
    assert r["nested"][1][0] == 0.746667 and math.isnan(r["nested"][1][1])
    texts = []
    for k, rel in enumerate((0.0, 4e-11)):
        d = {"a": [1.0000500395474667 * (1 + rel), 12345.678912 * (1 + rel)], "n": 5}
        write_json_atomic(tmp_path / f"s{k}.json", d)
        texts.append((tmp_path / f"s{k}.json").read_text())
    assert texts[0] == texts[1]
    assert json.loads(texts[0]) == {"a": [1.00005, 12345.7], "n": 5}
    # a column of words and numbers (object dtype): numbers to six digits, words untouched
    df = pd.DataFrame({"parameter": ["girder", "x_end_ft", "gain", "loss"],
                       "found": ["B8", 61.08333333333332, 0.8881913725076833, float("nan")]})
    out = ResultsFolder("res", root=tmp_path)
    out.save_table(df, "mixed")
    write_table_atomic(df, tmp_path / "mixed.csv", RESULTS_SIGNIFICANT_DIGITS)
    text = (tmp_path / "res" / "tables" / "mixed.csv").read_text()
    assert text == (tmp_path / "mixed.csv").read_text()
    assert text.splitlines()[1:] == ["girder,B8", "x_end_ft,61.0833", "gain,0.888191", "loss,"]
    assert df["found"].tolist()[1] == 61.08333333333332          # the input is not changed
