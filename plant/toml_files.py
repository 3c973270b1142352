"""Reading the toolkit's TOML files (parameter sets, settings, mission plans, campaigns) with one
set of error messages naming the file."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from plant.errors import ParameterError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib  # type: ignore[import-not-found, unused-ignore]  # 3.10 backport, absent on 3.11+

__all__ = ["read_toml", "tomllib"]


def read_toml(path: str | Path, what: str) -> dict[str, Any]:
    """The parsed contents of the TOML file at ``path``.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.
    what : str
        What the file is, for the messages (e.g. ``"mission plan"``).

    Raises
    ------
    ParameterError
        If the file does not exist, cannot be read as UTF-8 text, or is not valid TOML.
    """
    p = Path(path)
    if not p.is_file():
        raise ParameterError(f"{what} '{p}' does not exist")
    try:
        return tomllib.loads(p.read_text("utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f"{p}: cannot read the {what}: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{p}: not valid TOML: {exc}") from None
