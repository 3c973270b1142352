"""The file a campaign's controller flies (a controller FMU): checked before any run, hashed for the rows.

A controller kind that flies a file (:attr:`controller.kinds.ControllerKind.file`) takes it from the
campaign's ``[controllers.NAME] file`` key. :func:`controller_file` builds the controller once on the
campaign's parameter set with the controller's settings, so a file the runs cannot fly (no such file, no
controller FMU, one measuring other signals or sampling at another rate) is refused naming the key;
its SHA-256 enters the campaign's fingerprint, so rows of another build are never mixed with its own.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from controller.campaign.quantities import Quantity
from controller.settings import Settings
from plant.errors import HtauvError, ParameterError
from plant.model import GliderModel
from plant.params import Params

if TYPE_CHECKING:
    from controller.campaign.spec import ControllerSpec
    from controller.kinds import ControllerKind


def controller_file(kind: ControllerKind, key: str, path: str | Path | None, params: Params,
                    settings: Settings) -> tuple[str | None, str | None]:
    """The absolute path and SHA-256 of the file ``path`` (an existing file, or None where the key is absent)
    a controller of ``kind`` flies; (None, None) for a kind that flies none.

    Raises
    ------
    ParameterError
        Naming ``<key>.file``: a file given to a kind that flies none, none given to one that does, or a
        file whose controller cannot be built on ``params`` with ``settings`` (the builder's reason).
    """
    if kind.file is None:
        if path is not None:
            raise ParameterError(f"The '{key}.file' key applies to a kind that flies a file. Got kind "
                                 f"'{kind.name}', which is built from its settings alone.")
        return None, None
    if path is None:
        raise ParameterError(f"missing key '{key}.file': the {kind.file} the kind '{kind.name}' flies")
    try:
        ctrl = kind.make(GliderModel(params), settings, None, path)
    except HtauvError as exc:
        raise ParameterError(f"The '{key}.file' key must name a {kind.file} for the parameter set "
                             f"'{params.name}' and this controller's settings. Got '{path}': {exc}") from None
    close = getattr(ctrl, "close", None)
    if callable(close):
        close()
    return str(Path(path).resolve()), hashlib.sha256(Path(path).read_bytes()).hexdigest()


def check_baked(controllers: Sequence[ControllerSpec], quantities: Sequence[Quantity], where: str) -> None:
    """Refuse a quantity known to the controllers when one of them flies a file: its model is baked in.

    Raises
    ------
    ParameterError
        Naming the quantity's key and the controller's ``<where>.<name>.file`` key.
    """
    baked = [c for c in controllers if c.file is not None]
    known = [q for q in quantities if q.is_parameter and q.known_to_controller]
    if baked and known:
        raise ParameterError(f"The '{known[0].key}' quantity is known_to_controller, but controller "
                             f"'{baked[0].name}' flies the file '{where}.{baked[0].name}.file', its model baked "
                             f"in: expected no quantity known to the controllers, got {len(known)}")
