"""Writing a parameter set as a TOML file that :func:`plant.params.load_params` reads back exactly.

The file has the layout of the presets: a header comment, ``kind`` and ``name``, then one table per
section with every key (defaults included) and a comment beside each value giving its unit and
meaning from the field metadata; optional comment lines above a key say where its value came from.
Numbers are written with ``repr`` (the shortest text that reads back to the same double), so
``load_params(save_params(p, path)) == p``.
"""

from __future__ import annotations

import dataclasses
import json
import textwrap
from collections.abc import Mapping
from pathlib import Path

from plant.files import atomic_file
from plant.params.fields import OPTION, TABLE, kind_of, unit_of
from plant.params.sections import Params
from plant.params.specs import coefficient_unit, options
from plant.params.vehicles import present_sections


def _string(text: str) -> str:
    """A TOML basic string of ``text`` (JSON's escapes, which TOML shares, and DEL escaped too)."""
    return json.dumps(text, ensure_ascii=False).replace("\x7f", "\\u007f")


def _comment(text: str) -> str:
    """``text`` fit for a TOML comment: control characters (but tab) written as escapes."""
    return "".join(c if c == "\t" or (ord(c) >= 0x20 and ord(c) != 0x7f) else f"\\x{ord(c):02x}" for c in text)


def _float(value: float) -> str:
    text = repr(float(value))
    return text if any(c in text for c in ".en") else text + ".0"


def _above(text: str) -> list[str]:
    """Comment lines written above a key: ``text`` wrapped at 100 characters, its own line breaks kept."""
    return [f"# {_comment(part)}".rstrip() for line in text.splitlines()
            for part in (textwrap.wrap(line, 98) or [""])]


def params_to_toml(params: Params, header: str = "", comments: Mapping[str, str] | None = None) -> str:
    """The text of :func:`save_params`.

    Parameters
    ----------
    params : HtauvParams or SlocumParams
    header : str
        Comment lines written first (without the ``#``), e.g. where the set came from.
    comments : mapping of str to str, optional
        ``{"section.key": text}``: comment lines written above a key (where its value came from, why it
        was chosen), beside the unit and description every value has.
    """
    comments = comments or {}
    opts = options(params)
    form = opts.get("hydrodynamics.form", "dimensional")
    lines = [f"# {_comment(line)}".rstrip() for line in header.splitlines()]
    lines += [f"# Parameter set {_string(params.name)} of kind '{params.kind}'. SI units throughout; angles in rad.",
              f"kind = {_string(params.kind)}", f"name = {_string(params.name)}"]
    for sec in present_sections(params):
        section = getattr(params, sec)
        lines += ["", f"[{sec}]"]
        for f in dataclasses.fields(section):
            value = getattr(section, f.name)
            m = f.metadata
            lines += _above(comments.get(f"{sec}.{f.name}", ""))
            kind = kind_of(f)
            if kind == OPTION:
                lines.append(f"{f.name} = {_string(value)}  # one of {', '.join(m['choices'])}: {m['doc']}")
            elif kind == TABLE:
                rows = ", ".join("[" + ", ".join(_float(v) for v in row) + "]" for row in value)
                cols = ", ".join(f"{c.name} {c.unit}" for c in m["columns"])
                lines.append(f"{f.name} = [{rows}]  # rows [{cols}]: {m['doc']}")
            else:
                unit = unit_of(f, opts)
                if m["role"]:
                    unit = coefficient_unit(unit, m["force"], form)
                lines.append(f"{f.name} = {_float(value)}  # {unit or 'dimensionless'}: {m['doc']}")
    return "\n".join(lines) + "\n"


def save_params(params: Params, path: str | Path, header: str = "",
                comments: Mapping[str, str] | None = None) -> Path:
    """Write a parameter set to a TOML file (atomically); ``load_params(path)`` gives it back exactly.

    Parameters
    ----------
    params : HtauvParams or SlocumParams
    path : str or Path
        The file to write; missing directories are created.
    header : str
        Comment lines written first.
    comments : mapping of str to str, optional
        Comment lines above a key, ``{"section.key": text}`` (:func:`params_to_toml`).

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    OutputError
        If the file cannot be written there.
    """
    path = Path(path)
    with atomic_file(path, encoding="utf-8") as fh:
        fh.write(params_to_toml(params, header, comments))
    return path
