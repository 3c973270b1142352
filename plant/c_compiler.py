"""The system C compiler, for the generated C of the plant FMU and the controller core."""

from __future__ import annotations

import os
import shutil

from plant.errors import HtauvError


class CompilerNotFound(HtauvError, RuntimeError):
    """No C compiler is on PATH (nor named by the caller or ``$CC``)."""


def find_compiler(compiler: str | None = None) -> str:
    """Path of the C compiler: ``compiler``, else ``$CC``, else the first of cc, gcc, clang on PATH.

    Raises
    ------
    CompilerNotFound
        If no C compiler is found.
    """
    candidates = [compiler] if compiler else ([os.environ["CC"]] if os.environ.get("CC") else ["cc", "gcc", "clang"])
    for name in candidates:
        path = shutil.which(name)
        if path:
            return path
    raise CompilerNotFound(f"no C compiler found (looked for {', '.join(candidates)} on PATH); install one "
                           "(e.g. 'apt-get install gcc'), name one (compiler=..., or --cc on the command line) "
                           "or set CC")
