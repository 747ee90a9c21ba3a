"""chaindyn: equations of motion of robot linkages, derived, checked and published."""

from __future__ import annotations

__version__ = "0.1.0"

from chaindyn_cli.errors import ChaindynError, SpecError  # noqa: E402
from chaindyn_cli.spec import ChainSpec, LinkSpec, load_spec  # noqa: E402
from chaindyn_cli.derivation import Derivation, derive  # noqa: E402

__all__ = ["ChaindynError", "SpecError", "ChainSpec", "LinkSpec", "load_spec", "Derivation", "derive", "__version__"]
