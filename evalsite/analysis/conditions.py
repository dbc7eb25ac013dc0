"""A study's conditions as analysis sees them: names in order, display names, roles, and the pairs compared.

The shared contract (docs/own-study.md): a condition is ``{name, display, order, role}``, role one of
ROLES. Given a list (the study file's), analysis uses its order and
display names; without one it derives the list from the data (first appearance, display = name). Labels that
are all the paper's eight codes or names make the paper preset (its order, names and named comparisons).
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Iterable, Sequence

from evalsite.studies.kinds.base import ROLES   # the study file's roles: one list for both

from . import paper_preset

__all__ = ["ROLES", "Condition", "ConditionSet", "condition_set"]


@dataclass(frozen=True)
class Condition:
    name: str
    display: str
    order: int
    role: str = ""


def _squash(text):
    return re.sub(r"[\s_\-]+", "", str(text)).lower()


class ConditionSet:
    """The ordered conditions of one analysis, and the preference pairs as the study lists them."""

    def __init__(self, conditions: Sequence[Condition], pairs: Sequence[Sequence[str]] | None = None,
                 paper: bool = False):
        self.conditions = sorted(conditions, key=lambda c: c.order)
        self.paper = paper
        self.pairs = [tuple(p) for p in pairs] if pairs else []
        self._by_name = {c.name: c for c in self.conditions}
        self._lookup = {}
        for c in self.conditions:
            for label in (c.display, c.name):
                self._lookup.setdefault(_squash(label), c.name)
        self._exact = {c.name: c.name for c in self.conditions} | {c.display: c.name for c in self.conditions}

    @property
    def names(self) -> list[str]:
        return [c.name for c in self.conditions]

    def display(self, name: str) -> str:
        c = self._by_name.get(name)
        return c.display if c else str(name)

    def role(self, name: str) -> str:
        c = self._by_name.get(name)
        return c.role if c else ""

    def with_role(self, role: str) -> list[str]:
        return [c.name for c in self.conditions if c.role == role]

    def resolve(self, label) -> str | None:
        """A label from the data (name, display name, or a spelling variant of either) -> the name."""
        text = str(label).strip()
        if text in self._exact:
            return self._exact[text]
        found = self._lookup.get(_squash(text))
        if found is None and self.paper:
            found = paper_preset.code(text)
        return found if found in self._by_name else None

    def levels(self, values: Iterable) -> list[str]:
        """The conditions present in ``values``, in this set's order."""
        seen = set(values)
        return [n for n in self.names if n in seen]

    def rank(self) -> dict[str, int]:
        return {n: i for i, n in enumerate(self.names)}

    def orient(self, a: str, b: str) -> tuple[str, str]:
        """(first, second) of a preference pair; the proportion reported is the share choosing ``first``.

        Paper preset: the paper's orientation. A pair the study lists as [a, b]: a first. Otherwise the later
        condition in this set's order first (a model against the reference listed before it)."""
        if self.paper:
            return paper_preset.orient(a, b)
        for first, second in self.pairs:
            if {first, second} == {a, b}:
                return first, second
        rank = self.rank()
        return (a, b) if rank.get(a, 0) > rank.get(b, 0) else (b, a)

    def pair_order(self, pairs: Iterable[tuple[str, str]]) -> list[tuple[str, str]]:
        """Oriented pairs sorted as the study lists them, else by (earlier, later) condition rank."""
        # The paper preset keeps Fig. 9's order whatever order its study file lists the pairs in.
        listed = {} if self.paper else {frozenset(p): i for i, p in enumerate(self.pairs)}
        rank = self.rank()

        def key(pair):
            ranks = sorted(rank.get(c, len(rank)) for c in pair)
            return (listed.get(frozenset(pair), len(listed)), ranks)
        return sorted(set(pairs), key=key)

    def as_list(self) -> list[dict]:
        return [{"name": c.name, "display": c.display, "order": c.order, "role": c.role} for c in self.conditions]


def condition_set(spec: Sequence | None = None, labels: Iterable = (), pairs=None, preset: str = "") -> ConditionSet:
    """The condition set from a study's list (``spec``: dicts, Conditions or names) or else from the data labels
    (first appearance). ``preset == "paper"`` or labels that are all paper codes/names give the paper preset."""
    if spec:
        items = []
        for i, c in enumerate(spec):
            if isinstance(c, Condition):
                items.append(c)
                continue
            c = {"name": c} if isinstance(c, str) else dict(c)
            role = c.get("role") or ""
            if role not in ROLES:
                raise ValueError(f"condition {c.get('name')!r}: role {role!r} is not one of {ROLES}")
            items.append(Condition(str(c["name"]), str(c.get("display") or c["name"]),
                                   int(c.get("order", i)), role))
        names = [c.name for c in items]
        paper = preset == "paper" or (set(names) <= set(paper_preset.CODES))
        if paper and all(c.display == c.name for c in items):
            items = [Condition(c.name, paper_preset.CONDITION_NAMES.get(c.name, c.name), c.order, c.role)
                     for c in items]
        return ConditionSet(items, pairs, paper)
    seen = []
    for label in labels:
        text = str(label).strip()
        if text and text not in seen:
            seen.append(text)
    if preset == "paper" or paper_preset.is_paper(seen):
        return ConditionSet([Condition(**c) for c in paper_preset.conditions()], pairs, paper=True)
    return ConditionSet([Condition(n, n, i) for i, n in enumerate(seen)], pairs, paper=False)
