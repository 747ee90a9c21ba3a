"""chaindyn: equations of motion of robot linkages, derived, checked and published.

The public names are imported on first use, so that a command with nothing to derive (`chaindyn regenerate`
with everything in the cache) does not pay for importing sympy.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

_LAZY = {
    "Derivation": "chaindyn_cli.engine.derivation",
    "derive": "chaindyn_cli.engine.derivation",
    "ChaindynError": "chaindyn_cli.errors",
    "SpecError": "chaindyn_cli.errors",
    "ChainSpec": "chaindyn_cli.model.spec",
    "LinkSpec": "chaindyn_cli.model.spec",
    "load_spec": "chaindyn_cli.model.spec",
}

if TYPE_CHECKING:
    from chaindyn_cli.engine.derivation import Derivation, derive
    from chaindyn_cli.errors import ChaindynError, SpecError
    from chaindyn_cli.model.spec import ChainSpec, LinkSpec, load_spec


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'chaindyn_cli' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_LAZY])


__all__ = ["ChainSpec", "ChaindynError", "Derivation", "LinkSpec", "SpecError", "__version__", "derive", "load_spec"]
