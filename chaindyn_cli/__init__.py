"""chaindyn: equations of motion of robot linkages, derived, checked and published."""

from __future__ import annotations

__version__ = "0.1.0"

from chaindyn_cli.engine.derivation import Derivation, derive
from chaindyn_cli.errors import ChaindynError, SpecError
from chaindyn_cli.model.spec import ChainSpec, LinkSpec, load_spec

__all__ = ["ChainSpec", "ChaindynError", "Derivation", "LinkSpec", "SpecError", "__version__", "derive", "load_spec"]
