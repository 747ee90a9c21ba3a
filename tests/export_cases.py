"""The chains every export test runs, with their derivations: the 18 family chains, random trees up to six
links with inertia, chains using the spec features the family does not, and long chains (no closed form)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from conftest import REPO_ROOT, rational_chain, spec_files
from export_harness import State, mixed_chain, random_states, unique
from pin_engine import random_trees

from chaindyn_cli import ChainSpec, Derivation, load_spec
from chaindyn_cli.engine.routines import ChainRoutines, build_routines
from chaindyn_cli.model.spec import parse_spec

TREE_SEED = 20251210
LONG_CHAIN_LINKS = (6, 12)


@dataclass(frozen=True)
class Case:
    spec: ChainSpec
    closed_form: bool

    @property
    def name(self) -> str:
        return self.spec.name


def cases() -> list[Case]:
    family = [Case(load_spec(path), True) for path in spec_files()]
    trees = [Case(t, True) for t in unique(random_trees(seed=TREE_SEED, count=8, max_links=6))]
    # every spec option the family does not use: offsets, zero angles, reversed axes, COGs anywhere, joints
    # anywhere (at), full inertia, numbers for parameters
    features = [
        Case(t, True)
        for t in unique(random_trees(seed=TREE_SEED + 1, count=6, max_links=5, inertia="full", extended=True))
    ]
    features.append(Case(rational_chain(), True))  # a base parameter rational in the lengths
    rotors = replace(load_spec(REPO_ROOT / "specs" / "threelink" / "dneperppar3.yaml"), armature=1)
    features.append(Case(replace(rotors, name="dneperppar3_rotors"), True))  # armature: 1
    vector = parse_spec(  # cog: vector for every link (code export once failed on it)
        "name: vector3\nlinks: [{}, {relation: perp, axis: -1}, {relation: par, zero: 90}]\ncog: vector\ninertia: 1\n",
        "vector3.yaml",
    )
    features.append(Case(vector, True))
    fixed = parse_spec(  # every parameter a number: p and k are empty (C takes p[1], k[1]: no arrays of size 0)
        "name: fixed3\nlinks: [{}, {relation: perpz}, {relation: par}]\ninertia: 1\nvalues: {L_1: 0.3, Lcog1: 0.1,"
        " m_1: 2, Izz1: 0.01, L_2: 0.5, Lcog2: 0.2, m_2: 1.5, Ixx2: 0.02, Iyy2: 0.03, Izz2: 0.04, Lcog3: 0.25,"
        " m_3: 0.75, Ixx3: 0.005, Iyy3: 0.006, Izz3: 0.007}\n",
        "fixed3.yaml",
    )
    features.append(Case(fixed, True))
    long = [Case(mixed_chain(n), False) for n in LONG_CHAIN_LINKS]
    return family + trees + features + long


@dataclass(frozen=True)
class Prepared:
    case: Case
    chain: ChainRoutines
    states: list[State]


def prepare(all_cases: list[Case], derived: Callable[[ChainSpec], Derivation]) -> dict[str, Prepared]:
    """Routines and random states (seeded per chain) for every case."""
    out = {}
    for k, case in enumerate(all_cases):
        derivation = derived(case.spec) if case.closed_form else None
        chain = build_routines(case.spec, derivation)
        states = random_states(case.spec, np.random.default_rng(1000 + k))
        out[case.name] = Prepared(case, chain, states)
    return out
