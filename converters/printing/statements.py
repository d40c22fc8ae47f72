"""Expressions lowered to statements, for interpreted targets (MATLAB and Octave).

An interpreter pays for every node it evaluates and for every call of a
user function, so the ``.m`` targets do not print each expression as one
tree.  :func:`lower` walks all the expressions of one generated function
once, post-order (linear in their size, no rebuilding of sympy trees), and
picks out:

* **constants**: the largest subtrees in parameters only (no ``t``, no
  state, input or unknown), and the parameter-only terms of a sum or
  factors of a product that also moves (``q*a/b`` reads the constant
  ``a/b``); they are computed once, with the parameters, instead of at
  every call.  On the VDI 6007 zone, whose loop solution is a sum of
  forty products of parameters and one state each, that cut Octave's time
  for the MATLAB target from 18.7 to 6.9 CPU-s;
* **temporaries**, in an order where each comes after those it uses:
  every ``Piecewise`` (so that it becomes an ``if`` block, which evaluates
  only the branch that holds and calls no function), every table lookup
  when the language needs statements for it, every other subtree that
  occurs more than once (common subexpressions), and every subtree that
  reaches ``max_height`` levels, so that no printed expression nests deeper
  than a parser accepts (CPython's stops at 200 parentheses), however deep
  the derivation made it.

A printer then prints each temporary's definition with the map of the
others, so nothing is printed twice.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import sympy
from sympy.functions.elementary.piecewise import ExprCondPair
from sympy.logic.boolalg import Boolean

_CONST, _MOVING = 1, 2


@dataclass
class Lowered:
    """The constants and temporaries of one group of expressions, in evaluation order."""

    constants: list[sympy.Basic] = field(default_factory=list)
    temps: list[sympy.Basic] = field(default_factory=list)
    #: The symbols the statements read (those only inside constants are not).
    symbols: set = field(default_factory=set)
    #: A moving sum or product -> (the constant of its parameter-only terms or factors,
    #: the other terms or factors): ``q*a*b`` is printed as ``q`` times the constant ``a*b``.
    regroups: dict = field(default_factory=dict)


def _trivial(node) -> bool:
    if not node.args:
        return True
    if isinstance(node, ExprCondPair):
        return True
    if node.is_Pow and node.exp.is_Rational and node.exp.is_negative:
        # Printers write a product's denominators from their bases: the power
        # itself is never printed, so a variable holding it would not be read.
        return True
    # -x and 2*x print as cheaply as a name.
    return node.is_Mul and len(node.args) == 2 and node.args[0].is_Number and not node.args[1].args


def lower(
    exprs: Iterable[sympy.Basic],
    moving: set,
    *,
    statements: tuple[type, ...] = (),
    constants: bool = True,
    shared: bool = True,
    branches: bool = True,
    max_height: int = 40,
) -> Lowered:
    """Return the constants and temporaries of ``exprs``.

    Parameters
    ----------
    exprs : iterable of sympy expressions
        Everything one generated function evaluates.
    moving : set of sympy.Symbol
        The symbols that change during a run (time, states, inputs, unknowns);
        every other symbol is a parameter.
    statements : tuple of classes
        Node classes that become temporaries wherever they occur (besides
        ``Piecewise``), e.g. table lookups printed as statements.
    constants : bool
        Collect parameter-only subtrees as constants; when False (the
        function that computes the parameters), every subtree may be a
        temporary.
    shared : bool
        Make subtrees that occur more than once temporaries.
    branches : bool
        Make every ``Piecewise`` a temporary (languages without a
        conditional expression).
    max_height : int
        The deepest a printed expression may nest.
    """
    flags: dict = {}
    count: dict = {}
    height: dict = {}
    tall: set = set()
    order: list = []
    roots = [sympy.sympify(e) for e in exprs]
    for root in roots:
        stack = [(root, False)]
        while stack:
            node, done = stack.pop()
            if node in flags:
                if not done:
                    count[node] = count.get(node, 0) + 1
                continue
            if not done:
                count[node] = count.get(node, 0) + 1
                stack.append((node, True))
                stack.extend((a, False) for a in reversed(node.args))
                continue
            if node.args:
                f = 0
                for a in node.args:
                    f |= flags[a]
                h = 1 + max(height[a] for a in node.args)
                if h >= max_height and not isinstance(node, ExprCondPair):
                    tall.add(node)
                    h = 1
                height[node] = h
            elif node in moving:
                f = _MOVING
            elif isinstance(node, sympy.Symbol):
                f = _CONST
            else:
                f = 0
            if not node.args:
                height[node] = 0
            flags[node] = f
            order.append(node)
    out = Lowered()
    hoisted: set = set()
    # A constant is a parameter-only subtree read by a moving parent (or a root).  One
    # moving parent is enough: a subtree that is also read inside a larger constant is
    # computed with it too, but where a moving expression reads it, it is not recomputed.
    read_moving: dict = {}
    for node in order:
        if flags[node] & _MOVING:
            for a in node.args:
                read_moving[a] = True
    for root in roots:
        read_moving[root] = True
    for node in order:
        f = flags[node]
        if (
            constants
            and f == _CONST
            and not _trivial(node)
            and read_moving.get(node, False)
            and not isinstance(node, sympy.logic.boolalg.Boolean)
        ):
            out.constants.append(node)
            hoisted.add(node)
    if constants:
        # sympy keeps sums and products flat, so the parameter-only factors of
        # q*a*b are no subtree of their own: they are gathered into one constant.
        for node in order:
            if not (flags[node] & _MOVING and (node.is_Add or node.is_Mul)):
                continue
            fixed = [a for a in node.args if not flags[a] & _MOVING]
            if len(fixed) < 2:
                continue
            constant = node.func(*fixed)
            if _trivial(constant) or isinstance(constant, Boolean):
                continue
            out.regroups[node] = (constant, [a for a in node.args if flags[a] & _MOVING])
            if constant not in hoisted:
                out.constants.append(constant)
                hoisted.add(constant)
    inside_constant: set = set()
    for node in reversed(order):  # parents first: mark everything below a constant
        if node in hoisted or node in inside_constant:
            inside_constant.update(node.args)
    seen: set = set()
    stack = list(roots)
    while stack:  # the symbols read outside the constants
        node = stack.pop()
        if node in seen or node in hoisted:
            continue
        seen.add(node)
        if isinstance(node, sympy.Symbol):
            out.symbols.add(node)
        regrouped = out.regroups.get(node)
        stack.extend(node.args if regrouped is None else regrouped[1])
    for node in order:
        if node in hoisted or node in inside_constant:
            continue
        if node in tall:
            out.temps.append(node)
            continue
        if constants and not flags[node] & _MOVING:
            continue
        if (
            (branches and isinstance(node, sympy.Piecewise))
            or isinstance(node, statements)
            or (shared and count.get(node, 0) > 1 and not _trivial(node))
        ):
            out.temps.append(node)
    return out


def deep_subtrees(exprs: Iterable[sympy.Basic], max_height: int = 40) -> list[sympy.Basic]:
    """Return the subtrees of ``exprs`` that reach ``max_height`` levels, each after those below.

    The temporaries :func:`lower` gives with no constants, sharing or
    branches (what a target that prints whole expressions needs so that none
    nests deeper than its parser accepts), from one post-order walk that
    keeps only each node's height: a model's thousands of shallow equations
    cost a dictionary entry per distinct node, not the bookkeeping of
    :func:`lower`.
    """
    height: dict = {}
    out: list = []
    for root in map(sympy.sympify, exprs):
        if root in height:
            continue
        stack = [(root, False)]
        while stack:
            node, done = stack.pop()
            if node in height:
                continue
            args = node.args
            if not args:
                height[node] = 0
                continue
            if not done:
                stack.append((node, True))
                stack.extend((a, False) for a in reversed(args) if a not in height)
                continue
            h = 1 + max(height[a] for a in args)
            if h >= max_height and not isinstance(node, ExprCondPair):
                out.append(node)
                h = 1
            height[node] = h
    return out


def shared_values(exprs: list[sympy.Basic], max_height: int) -> set[sympy.Basic]:
    """Return the value subtrees of ``exprs`` that are printed once, as a variable of their own.

    The temporaries of :func:`lower` (shared or too deep) that are values, not
    conditions: the targets that print whole expressions (the FMU's C, the
    compiled numeric model) name these and keep everything else inline.
    """
    low = lower(exprs, set(), constants=False, shared=True, branches=False, max_height=max_height)
    return {n for n in low.temps if isinstance(n, sympy.Expr) and not isinstance(n, Boolean)}


def first_uses(
    root: sympy.Basic, shared: set[sympy.Basic], seen: set[sympy.Basic]
) -> list[sympy.Basic]:
    """Return the nodes of ``shared`` in ``root`` not in ``seen``, each after those it reads.

    One iterative post-order walk; ``seen`` is updated, so walking the
    expressions of a function in order declares each shared value once,
    just before the first statement that reads it.
    """
    out = []
    stack = [(root, False)]
    while stack:
        node, done = stack.pop()
        if node in seen:
            continue
        if not done:
            stack.append((node, True))
            stack.extend((a, False) for a in reversed(node.args) if a not in seen)
            continue
        seen.add(node)
        if node in shared:
            out.append(node)
    return out
