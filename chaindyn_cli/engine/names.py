"""The names of a chain's routines and its code identifier, without sympy: what the pipeline needs to know
which files a run will write (and whether two chains would write the same one) before deriving anything."""

from __future__ import annotations

from chaindyn_cli.model.code_names import identifier

ROUTINE_NAMES: tuple[str, ...] = (
    "mass_matrix",
    "gravity",
    "velocity_terms",
    "inverse_dynamics",
    "forward_dynamics",
    "B",
    "C",
    "coriolis_matrix",
    "kinetic_energy",
    "potential_energy",
    "regressor",
    "standard_parameters",
    "base_regressor",
    "base_parameters",
    "floor_base_regressor",
    "floor_base_parameters",
)
#: Routines an earlier chaindyn wrote and this one no longer does (none yet): their .m files are still the
#: set's, for --prune to remove (writer.written_by_chaindyn); a .m named after no routine is a user's copy.
RETIRED_ROUTINE_NAMES: tuple[str, ...] = ()
#: Routines of the parameters alone: no state, so no <routine>_many.
OF_PARAMETERS_ONLY: tuple[str, ...] = ("standard_parameters", "base_parameters", "floor_base_parameters")
#: Routines that need the exact regressor, derived with the closed form.
WITH_CLOSED_FORM_ONLY: tuple[str, ...] = (
    "base_regressor",
    "base_parameters",
    "floor_base_regressor",
    "floor_base_parameters",
)


#: The macros a chain's C header defines, each <ID>_<suffix> with ID its identifier in capitals: the sizes (N
#: links, P parameters, K kinematic parameters, NPI standard, NBETA base and NFLOOR floor base parameters,
#: the last two only where the chain has such) and H, its include guard.
C_MACRO_SUFFIXES: tuple[str, ...] = ("N", "P", "K", "NPI", "NBETA", "NFLOOR", "H")


def c_macro(stem: str, suffix: str) -> str:
    """One of the header's macros (C_MACRO_SUFFIXES) for the chain of identifier stem: ARM_N, ARM_H."""
    return f"{stem.upper()}_{suffix}"


def c_symbols(name: str, numlinks: int, closed_form: bool) -> list[str]:
    """The names a chain's C code gives every program that links or includes it, known before it is derived:
    its functions <id>_<routine> and its header's macros (NBETA and NFLOOR counted whether or not the chain
    has such parameters). Two chains with a name in common cannot be linked into one program (arm's
    base_regressor is arm_base's regressor) or included into one file (arm's and ARM's guard is ARM_H)."""
    stem = identifier(name)
    functions = [f"{stem}_{routine}" for routine in routine_names(numlinks, closed_form)]
    return list(dict.fromkeys([*functions, *(c_macro(stem, suffix) for suffix in C_MACRO_SUFFIXES)]))


def routine_names(numlinks: int, closed_form: bool) -> tuple[str, ...]:
    """The routines a chain gets, in order: B only with two links or more (one link has no products of
    rates), the base parameters only with the closed form."""
    return tuple(
        name
        for name in ROUTINE_NAMES
        if not (name == "B" and numlinks < 2) and (closed_form or name not in WITH_CLOSED_FORM_ONLY)
    )
