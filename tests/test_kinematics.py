"""Forward kinematics of the engine's linkage (frames and COGs) against Pinocchio's, for every family chain and
random trees."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pinocchio as pin
import pytest
from pin_engine import build_model, random_configuration, random_parameters, random_trees

from chaindyn_cli import ChainSpec
from chaindyn_cli.engine.kinematics import frames
from chaindyn_cli.model import symbols
from chaindyn_cli.model.linkage import linkage_from_spec
from chaindyn_cli.model.spec import LinkSpec

TREES = random_trees(seed=11, count=12, max_links=5)
# offsets, zero angles, axis flips, COGs anywhere, joints placed anywhere on their parent: every new option
EXTENDED = random_trees(seed=12, count=12, max_links=5, inertia="full", extended=True)


def check_frames(spec: ChainSpec, seed: int) -> None:
    rng = np.random.default_rng(seed)
    values = random_parameters(spec, rng)
    q, _ = random_configuration(spec, rng)
    chain = build_model(spec, values)
    pin.forwardKinematics(chain.model, chain.data, chain._q(q))
    ours = frames(linkage_from_spec(spec), values, q)
    for frame in ours:
        placement = chain.data.oMi[chain.model.getJointId(f"joint{frame.index}")]
        np.testing.assert_allclose(frame.origin, placement.translation, atol=1e-12, err_msg=f"{spec.name} {frame}")
        np.testing.assert_allclose(frame.rotation, placement.rotation, atol=1e-12, err_msg=f"{spec.name} {frame}")
        # the COG: Pinocchio's body lever (read from the spec by check.independent), carried to the base
        lever = chain.model.inertias[chain.model.getJointId(f"joint{frame.index}")].lever
        cog = placement.rotation @ lever + placement.translation
        np.testing.assert_allclose(frame.cog, cog, atol=1e-12, err_msg=f"{spec.name} COG of link {frame.index}")


def test_family_frames(spec: ChainSpec) -> None:
    check_frames(spec, seed=3)


@pytest.mark.parametrize("tree", TREES + EXTENDED, ids=[t.name for t in TREES + EXTENDED])
def test_random_tree_frames(tree: ChainSpec) -> None:
    check_frames(tree, seed=5)


def test_zero_configuration_of_a_planar_chain() -> None:
    """At zero every joint of a par-par chain lies on the base x axis, at the sums of the lengths."""
    links = tuple(LinkSpec(i, i - 1, None if i == 1 else "par", cog=Fraction(1, 2)) for i in (1, 2, 3))
    spec = ChainSpec(name="p3", title="p3", links=links)
    values = {symbols.length(1): 1.0, symbols.length(2): 2.0, symbols.length(3): 4.0}
    origins = [f.origin for f in frames(linkage_from_spec(spec), values)]
    cogs = [f.cog for f in frames(linkage_from_spec(spec), values)]
    assert origins == [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (3.0, 0.0, 0.0)]
    assert cogs == [(0.5, 0.0, 0.0), (2.0, 0.0, 0.0), (5.0, 0.0, 0.0)]
