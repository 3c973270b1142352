"""CSV tables: one writer of time histories (a ``name [unit]`` header, full precision)."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Callable, Union

import numpy as np


def write_columns_csv(path: Union[str, Path], columns: list[tuple[str, str]],
                      get: Callable[[str], np.ndarray]) -> Path:
    """Write columns ``get(name)`` (each shape (n,)) as CSV with a ``name [unit]`` header, full precision."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = np.column_stack([get(name) for name, _ in columns])
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow([f"{n} [{u or '-'}]" for n, u in columns])
        writer.writerows([[repr(float(v)) for v in row] for row in data])
    return path
