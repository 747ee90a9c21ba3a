"""The family's chains: every distinct linkage of n links the family's rules admit, with its name.

The rules (the source document's): link 1 turns about the base z axis; every further joint is parallel (par),
perpendicular and offset by its parent's link (perp), or perpendicular and on the link line (perpz) to its
parent's joint; a link may carry several children, and the children of a link are unordered (two children of
one link, swapped, are the same linkage). So a chain is a rooted tree with a relation on every edge, up to
reordering children - 3 chains of two links, 15 of three (9 unbranched, 6 branched), 82 of four.

Links are numbered depth-first, parents first, bigger subtrees before smaller ones and otherwise in the order
par < perp < perpz, which gives the published names and link orders for two and three links. Names:

- unbranched: ``dne`` + the relations of links 2..n (par, perp, perz) + n, e.g. ``dneperppar3``; the
  published ``dneplanar3`` for par par;
- three links, branched: ``dnebr`` + the two relations + 3, e.g. ``dnebrparperp3``; the published
  ``dnetypeA3`` for par par;
- four links, branched: ``dnestar`` (three branches on link 1), ``dnefork`` (two branches on link 2) or
  ``dnehook`` (link 1 carries link 2, which carries link 3, and link 4) + the relations of links 2..4 + 4;
- more links, branched: ``dnetree<n>_<parents of links 2..n, joined by ->_<relations>``.
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

from chaindyn_cli.model import dates
from chaindyn_cli.model.inputs import read_bytes
from chaindyn_cli.model.spec import MAX_SPEC_BYTES

RELATIONS: tuple[str, ...] = ("par", "perp", "perpz")
CODES = {"par": "par", "perp": "perp", "perpz": "perz"}
_WORDS = {1: "One", 2: "Two", 3: "Three", 4: "Four", 5: "Five", 6: "Six", 7: "Seven", 8: "Eight", 9: "Nine"}
_PUBLISHED_NAMES = {((0, 1, 2), (None, "par", "par")): "dneplanar3", ((0, 1, 1), (None, "par", "par")): "dnetypeA3"}


@dataclass(frozen=True)
class Tree:
    """A relation and the subtrees its joint carries (children in canonical order)."""

    relation: str | None
    children: tuple[Tree, ...] = ()

    @property
    def size(self) -> int:
        return 1 + sum(child.size for child in self.children)

    def key(self) -> tuple:
        """Bigger subtrees first, then by relation, then by the children's keys."""
        rank = -1 if self.relation is None else RELATIONS.index(self.relation)
        return (-self.size, rank, tuple(child.key() for child in self.children))


@dataclass(frozen=True)
class FamilyChain:
    """One member of the family: its name and, per link (1-based), parent (0: the base) and relation."""

    name: str
    parents: tuple[int, ...]
    relations: tuple[str | None, ...]

    @property
    def numlinks(self) -> int:
        return len(self.parents)

    @property
    def is_branched(self) -> bool:
        return any(parent != index for index, parent in enumerate(self.parents))


def canonical(tree: Tree) -> Tree:
    children = tuple(sorted((canonical(child) for child in tree.children), key=Tree.key))
    return Tree(tree.relation, children)


def numbered(tree: Tree) -> tuple[tuple[int, ...], tuple[str | None, ...], list[Tree]]:
    """(parents, relations, the subtree of each link) in depth-first order of a canonical tree."""
    parents: list[int] = []
    relations: list[str | None] = []
    nodes: list[Tree] = []

    def visit(node: Tree, parent: int) -> None:
        parents.append(parent)
        relations.append(node.relation)
        nodes.append(node)
        me = len(parents)
        for child in node.children:
            visit(child, me)

    visit(tree, 0)
    return tuple(parents), tuple(relations), nodes


def tree_of(parents: Sequence[int], relations: Sequence[str | None]) -> Tree:
    """The tree of a spec's links (parents 1-based, 0 for the base; link 1 first)."""

    def build(index: int) -> Tree:
        kids = [i + 1 for i, p in enumerate(parents) if p == index]
        return Tree(relations[index - 1] if index > 1 else None, tuple(build(k) for k in kids))

    return build(1)


def chain_name(parents: Sequence[int], relations: Sequence[str | None]) -> str:
    """The family name of a canonically numbered chain (see the module docstring)."""
    n = len(parents)
    key = (tuple(parents), tuple(relations))
    if key in _PUBLISHED_NAMES:
        return _PUBLISHED_NAMES[key]
    codes = "".join(CODES[r] for r in relations[1:] if r is not None)
    if all(p == i for i, p in enumerate(parents)):
        return f"dne{codes}{n}"
    if n == 3:
        return f"dnebr{codes}3"
    if n == 4:
        shape = {(0, 1, 1, 1): "star", (0, 1, 2, 2): "fork", (0, 1, 2, 1): "hook"}[tuple(parents)]
        return f"dne{shape}{codes}4"
    return f"dnetree{n}_{'-'.join(str(p) for p in parents[1:])}_{codes}"


def identify(parents: Sequence[int], relations: Sequence[str | None]) -> tuple[FamilyChain, tuple[int, ...]]:
    """The family chain a tree is, and where each of its links goes: order[i] is the family link of link i+1."""
    original = tree_of(parents, relations)
    family_parents, family_relations, nodes = numbered(canonical(original))
    chain = FamilyChain(chain_name(family_parents, family_relations), family_parents, family_relations)
    # match the original links to the canonical ones, subtree by subtree
    order = [0] * len(parents)

    def match(index: int, family_index: int) -> None:
        order[index - 1] = family_index
        kids = [i + 1 for i, p in enumerate(parents) if p == index]
        slots = [i + 1 for i, p in enumerate(family_parents) if p == family_index]
        used: set[int] = set()
        for kid in sorted(kids, key=lambda k: canonical(_subtree(parents, relations, k)).key()):
            want = canonical(_subtree(parents, relations, kid))
            slot = next(s for s in slots if s not in used and nodes[s - 1] == want)
            used.add(slot)
            match(kid, slot)

    match(1, 1)
    return chain, tuple(order)


def _subtree(parents: Sequence[int], relations: Sequence[str | None], index: int) -> Tree:
    kids = [i + 1 for i, p in enumerate(parents) if p == index]
    return Tree(relations[index - 1] if index > 1 else None, tuple(_subtree(parents, relations, k) for k in kids))


def _forests(size: int) -> Iterator[tuple[Tree, ...]]:
    """Every multiset of edge-labelled trees with `size` nodes in all (canonical, each once)."""
    if size == 0:
        yield ()
        return
    seen: set[tuple[Tree, ...]] = set()
    for first in range(1, size + 1):
        for subtree in _trees(first):
            for relation in RELATIONS:
                head = Tree(relation, subtree.children)
                for rest in _forests(size - first):
                    forest = tuple(sorted((head, *rest), key=Tree.key))
                    if forest not in seen:
                        seen.add(forest)
                        yield forest


def _trees(size: int) -> Iterator[Tree]:
    """Every rooted tree of `size` nodes with relations on its edges (the root's own relation left None)."""
    for forest in _forests(size - 1):
        yield Tree(None, forest)


def family(links: int) -> list[FamilyChain]:
    """Every distinct chain of the family with that many links: unbranched ones first, then by name."""
    if links < 1:
        raise ValueError("a chain has at least one link")
    chains = []
    for tree in _trees(links):
        parents, relations, _ = numbered(canonical(tree))
        chains.append(FamilyChain(chain_name(parents, relations), parents, relations))
    return sorted(chains, key=lambda c: (c.is_branched, c.name))


# -- spec files --------------------------------------------------------------------------------------

_SAYS = {
    "par": "joint {i} parallel to joint {p}",
    "perp": "joint {i} perpendicular to joint {p}, offset by link {p}",
    "perpz": "joint {i} perpendicular to joint {p}, along link {p} (axes intersect)",
}


def _branch_points(chain: FamilyChain) -> list[tuple[int, list[int]]]:
    """Each link that carries more than one child, or a child that is not the next link, with those children
    (every other link sits on the link before it)."""
    groups: dict[int, list[int]] = {}
    for index, parent in enumerate(chain.parents[1:], start=2):
        groups.setdefault(parent, []).append(index)
    return [(parent, kids) for parent, kids in groups.items() if len(kids) > 1 or parent != kids[0] - 1]


def _tree_note(chain: FamilyChain) -> str:
    parts = []
    for parent, kids in _branch_points(chain):
        noun = "joints" if len(kids) > 1 else "joint"
        joined = " and ".join(map(str, kids)) if len(kids) == 2 else ", ".join(map(str, kids))
        each = "both " if len(kids) == 2 else "all " if len(kids) > 2 else ""
        parts.append(f"{noun} {joined} {each}on link {parent}")
    return "; ".join(parts)


def _branches(chain: FamilyChain) -> str:
    """Where a tree branches, short enough for a heading: "links 3, 4 on link 2"."""
    return "; ".join(
        f"link{'s' if len(kids) > 1 else ''} {', '.join(map(str, kids))} on link {parent}"
        for parent, kids in _branch_points(chain)
    )


def _today() -> str:
    """The day at midnight UTC, like 14-Dec-2026 00:00:00 (English month names whatever the locale): today,
    or SOURCE_DATE_EPOCH's day where it is set, as the chain files' stamps follow it (a reproducible build)."""
    stamp = dates.source_date_epoch() or dates.now()
    return f"{stamp.split(' ')[0]} 00:00:00"


_STAMP = re.compile(r"^  datetime: (.+)$", re.MULTILINE)


def stamp_of(path: Path) -> str | None:
    """The meta.datetime of a spec file that `spec_text` wrote, or None (no file, none in it, or one that is
    no date: --force then replaces it with a good one, not keeps what the spec cannot load)."""
    try:
        found = _STAMP.search(read_bytes(path, MAX_SPEC_BYTES, pipes=False).decode("utf-8"))
    except (OSError, UnicodeDecodeError):
        return None
    stamp = found.group(1).strip() if found else None
    return stamp if stamp is not None and dates.datetime_problem(stamp) is None else None


def spec_text(chain: FamilyChain, datetime: str | None = None) -> str:
    """The spec file of a family chain, in the layout of the committed ones."""
    n = chain.numlinks
    words = _WORDS.get(n, str(n))
    relations = [r for r in chain.relations[1:] if r is not None]
    kind = " ".join(relations)
    if n == 1:  # no relation to name: the one joint on the base (its title was empty, which no spec may be)
        first = "# One-link chain: one joint, on the base."
        title = "one link"
    elif n == 2:
        first = f"# Two-link open chain, type {kind}: {_SAYS[relations[0]].format(i=2, p=1)}."
        title = kind
    elif chain.is_branched:
        first = f"# {words}-link branched chain, {_tree_note(chain)}, type {kind}."
        # three links have one tree, and the published titles; beyond, trees of one kind differ in their shape
        title = f"branched {kind}" if n == 3 else f"branched {kind}, {_branches(chain)}"
    else:
        first = f"# {words}-link unbranched chain, type {kind}."
        title = kind
    lines = [first, f"name: {chain.name}", f"title: {title}", "links:"]
    seen_parent: set[int] = set()
    for index in range(1, n + 1):
        parent, relation = chain.parents[index - 1], chain.relations[index - 1]
        if index == 1:
            lines.append("  - {}  # joint 1 turns about the base z axis")
            continue
        says = _SAYS[relation].format(i=index, p=parent)  # type: ignore[index]
        if chain.is_branched:
            also = "also " if parent in seen_parent else ""
            seen_parent.add(parent)
            lines.append(f"  - {{parent: {parent}, relation: {relation}}}  # {says}; {also}on link {parent}")
        else:
            lines.append(f"  - {{relation: {relation}}}  # {says}")
    stamp = datetime or _today()
    lines += ["cog: 0", "inertia: 0", "gravity: all", "meta:", f"  datetime: {stamp}"]
    return "\n".join(lines) + "\n"
