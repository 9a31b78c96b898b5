"""Writing results atomically: a file is either complete or absent, never half-written.

The book's chapter writers (figures, the repository's ``results/`` folder) are
:class:`thesis.ResultsFolder`, built on :class:`TableFolder`.
"""
from __future__ import annotations

import json
import math
import numbers
import os
import tempfile
from pathlib import Path


def _atomic(path, write):
    """Call ``write(tmp_path)`` on a temporary file beside ``path``, then rename it into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def write_atomic(path, data, mode: str = "w"):
    """Write ``data`` (str or bytes) to ``path`` through a temporary file and a rename."""
    binary = "b" in mode or isinstance(data, bytes)

    def write(tmp):
        with open(tmp, "wb" if binary else "w", encoding=None if binary else "utf-8") as fh:
            fh.write(data)

    _atomic(path, write)


#: Significant digits of every table under ``results/`` (the book's tables). Six digits carry
#: every comparison the book makes (the thesis quotes three or four) and stay the same from
#: one machine, BLAS build or thread count to another, whose results differ near the tenth.
RESULTS_SIGNIFICANT_DIGITS = 6


def write_table_atomic(df, path, significant_digits: int = 10):
    """Write a pandas table as CSV, or Parquet for a ``.parquet`` path, atomically.

    Parameters
    ----------
    df : pandas.DataFrame
        The table.
    path : str or Path
        Where to write it; ``.parquet`` writes Parquet (full precision), anything else CSV.
    significant_digits : int, optional
        Significant digits of floats in a CSV, in float columns and in columns mixing words
        and numbers alike (default 10, for time histories a user asked for; the book's tables
        use :data:`RESULTS_SIGNIFICANT_DIGITS`).

    Returns
    -------
    None
    """
    if Path(path).suffix == ".parquet":
        _atomic(path, lambda tmp: df.to_parquet(tmp, index=False))
    else:
        fmt = f"%.{int(significant_digits)}g"
        out = _object_floats_formatted(df, fmt)
        _atomic(path, lambda tmp: out.to_csv(tmp, index=False, float_format=fmt))


def _is_float(v) -> bool:
    """A real number that is not an integer (Python or NumPy float; not bool or int)."""
    return isinstance(v, numbers.Real) and not isinstance(v, numbers.Integral)


def _object_floats_formatted(df, fmt: str):
    """``df`` with the finite floats of its object columns as text in ``fmt``.

    pandas's ``float_format`` reaches float columns only; a float in a mixed column (numbers
    beside words) would print every digit. Strings, integers and NaN are left as they are.
    """
    cols = [c for c in df.columns if df[c].dtype == object
            and any(_is_float(v) and math.isfinite(v) for v in df[c])]
    if not cols:
        return df
    out = df.copy()
    for c in cols:
        out[c] = [fmt % v if _is_float(v) and math.isfinite(v) else v for v in df[c]]
    return out


def round_significant(obj, significant_digits: int = RESULTS_SIGNIFICANT_DIGITS):
    """``obj`` with every float rounded to ``significant_digits`` significant digits.

    Parameters
    ----------
    obj : object
        A float, or dicts, lists and tuples of them (recursively), as written to JSON.
        Integers, bools, strings, None and non-finite floats are returned unchanged.
    significant_digits : int, optional
        Significant digits (default :data:`RESULTS_SIGNIFICANT_DIGITS`).

    Returns
    -------
    object
        The same structure (tuples as lists), each finite float replaced by the nearest
        float to its value printed with ``significant_digits`` digits.
    """
    if isinstance(obj, dict):
        return {k: round_significant(v, significant_digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [round_significant(v, significant_digits) for v in obj]
    if _is_float(obj) and math.isfinite(obj):
        return float(f"{float(obj):.{int(significant_digits)}g}")
    return obj


def write_json_atomic(path, obj, significant_digits: int = RESULTS_SIGNIFICANT_DIGITS,
                      indent: int = 2):
    """Write ``obj`` as JSON with its floats to ``significant_digits`` digits, atomically.

    Parameters
    ----------
    path : str or Path
        Where to write it.
    obj : object
        Dicts, lists, numbers and strings (NumPy scalars are written as floats).
    significant_digits : int, optional
        Significant digits of floats (default :data:`RESULTS_SIGNIFICANT_DIGITS`, the
        book's tables).
    indent : int, optional
        JSON indentation (default 2).

    Returns
    -------
    None
    """
    write_atomic(path, json.dumps(round_significant(obj, significant_digits), indent=indent,
                                  default=float))


class TableFolder:
    """A folder of result tables, each written only when its content changed.

    Each table is ``<tables>/<name>.csv`` at :data:`RESULTS_SIGNIFICANT_DIGITS` significant
    digits (floats in mixed columns too; JSON summaries: :func:`write_json_atomic`), written atomically and only when its text changed, so a rerun that reproduces a
    table leaves it (and its time stamp) alone and a rebuild stays incremental.

    Parameters
    ----------
    tables : str or Path
        The folder of the tables.
    """

    def __init__(self, tables):
        self.tables = Path(tables)

    def save_table(self, df, name):
        """Write a table if its content changed.

        Parameters
        ----------
        df : pandas.DataFrame
            The table.
        name : str
            Its file name without ``.csv``.

        Returns
        -------
        pandas.DataFrame
            ``df`` itself.
        """
        fmt = f"%.{RESULTS_SIGNIFICANT_DIGITS}g"
        text = _object_floats_formatted(df, fmt).to_csv(index=False, float_format=fmt)
        path = self.tables / f"{name}.csv"
        if not (path.exists() and path.read_text() == text):
            write_atomic(path, text)
        return df
