"""What every rule family shares: where problems go, the names in scope, and wording helpers."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import NamedTuple

from converters.core.errors import Problem
from converters.core.ir import Element, Loc


@dataclass
class Context:
    """The problems found so far in one file."""

    file: str
    problems: list[Problem] = field(default_factory=list)

    def add(self, message: str, loc: Where) -> None:
        """Record one problem at ``loc`` (the file itself when unknown)."""
        if isinstance(loc, Field):
            loc = loc.resolve()
        self.problems.append(Problem(message, loc or Loc(self.file)))


@dataclass
class Scope:
    """The names visible to the expressions of one model or sub-model."""

    name: str | None = None  # None for the root model
    parameters: set[str] = field(default_factory=set)
    tables: set[str] = field(default_factory=set)
    dynamic: dict[str, str] = field(default_factory=dict)  # name -> what it is
    bond_ids: set[int] = field(default_factory=set)
    storage: dict[int, str] = field(default_factory=dict)  # bond id -> "p" or "q"
    elements: dict[str, Element] = field(default_factory=dict)
    #: bond id -> the elements at its two ends
    ends: dict[int, tuple[str, str]] = field(default_factory=dict)
    #: element id -> the bonds attached to it, in file order
    bonds_of: dict[str, list[int]] = field(default_factory=dict)
    #: the ids of the instances placed in this body (``c1`` of ``c1.p_cyl``)
    instances: set[str] = field(default_factory=set)
    #: (text, context) -> AST of each expression found clean here: a chain's elements
    #: all say "m" or "1/k", and the answer depends only on the text and the scope
    clean: dict[tuple[str, str], object] = field(default_factory=dict)

    @property
    def where(self) -> str:
        """``" in sub-model 'X'"`` inside a sub-model, else nothing."""
        return "" if self.name is None else f" in sub-model {q(self.name)}"


def q(name: str) -> str:
    """Quote a name for a message, shortening hostile lengths."""
    shown = name if len(name) <= 40 else name[:37] + "..."
    return repr(shown)


def show(text: str) -> str:
    """Quote an expression for a message, shortening long ones."""
    return repr(text) if len(text) <= 60 else repr(text[:57] + "...")


class Field(NamedTuple):
    """Field ``key`` of the node at ``loc``, found only if a problem is reported there.

    Finding the column of an XML attribute scans its tag; deferring it keeps
    a valid 100,000-element file from paying for columns nobody reads.
    """

    loc: Loc
    key: str

    def resolve(self) -> Loc:
        """Return the field's own location."""
        return self.loc.at(self.key)


#: Where a problem is: a node's location, one field of it, or unknown.
Where = Loc | Field | None


def sub(loc: Loc | None, key: str) -> Field | None:
    """Return the location of field ``key`` of the node at ``loc``."""
    return None if loc is None else Field(loc, key)


def id_list(ids: Iterable[int], limit: int = 12) -> str:
    """Return bond ids as ``1-4, 7, 9-12``, shortened when there are many runs."""
    ids = sorted(set(ids))
    runs: list[str] = []
    start = prev = None
    for n in ids + [None]:
        if prev is not None and n == prev + 1:
            prev = n
            continue
        if start is not None:
            runs.append(str(start) if start == prev else f"{start}-{prev}")
        start = prev = n
    if len(runs) > limit:
        runs = runs[:limit] + [f"... ({len(ids)} bonds)"]
    return ", ".join(runs) or "none"
