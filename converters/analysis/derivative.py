"""Partial derivatives that keep conditionals as they are.

``sympy.diff`` rebuilds every ``Piecewise`` it differentiates through its
evaluating constructor, which rewrites conditions that hold another
Piecewise (a table lookup in a valve law) and solves them as sets: minutes
on an engine model.  This walk differentiates branch by branch, builds the
result unevaluated, and gives the almost-everywhere derivative of the
step-like functions (floor, ceiling, sign, Heaviside: 0; Mod: that of its
first argument), so Jacobians never hold unevaluated ``Derivative``
objects.  The kinks are built unevaluated too: ``abs(a)`` gives
``sign(a)*a'`` and ``min(a, b)`` the derivative of the argument that is
smaller (``a'`` at a tie), as a conditional: sympy's own rules go through
``Heaviside`` and assumption queries that take seconds on large laws.
Table lookups differentiate to their slope lookup
(:mod:`converters.analysis.lookup`).
"""

from __future__ import annotations

import sympy
from sympy.core.relational import Relational
from sympy.logic.boolalg import Boolean

from converters.analysis.subs import piecewise

_FLAT = (sympy.floor, sympy.ceiling, sympy.sign, sympy.Heaviside)


def derivative(expr, x: sympy.Symbol):
    """Return d(expr)/dx."""
    memo: dict = {}
    holds: dict = {}

    def has_x(e) -> bool:
        # ``x in e.free_symbols``, each subexpression once: free_symbols is not cached, and
        # asking it at every node walks each subtree again per level (a sum shared by many
        # terms, or a long residual, made that quadratic).
        found = holds.get(e)
        if found is None:
            if e.is_Symbol:
                found = e == x
            elif not e.args:
                found = False
            elif e.is_Add or e.is_Mul or e.is_Pow or isinstance(e, sympy.Function):
                found = any(has_x(a) for a in e.args)
            else:
                found = x in e.free_symbols
            holds[e] = found
        return found

    def d(e):
        if not has_x(e):
            return sympy.Integer(0)
        found = memo.get(e)
        if found is not None:
            return found
        if e == x:
            out = sympy.Integer(1)
        elif isinstance(e, sympy.Piecewise):
            branches = [d(p.expr) for p in e.args]
            # A step's derivative is 0 on every branch: no conditional is left to print.
            out = (
                branches[0]
                if all(b == branches[0] for b in branches)
                else piecewise(list(zip(branches, (p.cond for p in e.args))))
            )
        elif e.is_Add:
            out = sympy.Add(*[d(a) for a in e.args])
        elif e.is_Mul:
            args = e.args
            terms = []
            for i, a in enumerate(args):
                da = d(a)
                if da != 0:
                    terms.append(_with_factor(args, i, da))
            out = _sum(terms)
        elif e.is_Pow:
            base, exp = e.args
            if x not in exp.free_symbols:
                out = exp * base ** (exp - 1) * d(base)
            else:
                out = e * (d(exp) * sympy.log(base) + exp * d(base) / base)
        elif isinstance(e, _FLAT):
            out = sympy.Integer(0)
        elif isinstance(e, sympy.Mod):
            a, b = e.args
            out = d(a) - sympy.floor(a / b) * d(b)
        elif isinstance(e, (Relational, Boolean)) and not isinstance(e, sympy.Expr):
            out = sympy.Integer(0)
        elif isinstance(e, sympy.Abs):
            out = sympy.sign(e.args[0], evaluate=False) * d(e.args[0])
        elif isinstance(e, (sympy.Min, sympy.Max)):
            out = _select(e, d)
        elif isinstance(e, sympy.Function):
            terms = []
            for i, a in enumerate(e.args):
                da = d(a)
                if da != 0:
                    terms.append(e.fdiff(i + 1) * da)
            out = sympy.Add(*terms)
        else:
            out = sympy.diff(e, x)
        memo[e] = out
        return out

    return d(sympy.sympify(expr))


def _select(e, d):
    """The derivative of ``Min``/``Max``: that of the argument the function selects."""
    first, rest = e.args[0], e.args[1:]
    other = rest[0] if len(rest) == 1 else type(e)(*rest, evaluate=False)
    rel = sympy.LessThan if isinstance(e, sympy.Min) else sympy.GreaterThan
    da, db = d(first), d(other)
    if da == db:
        return da
    return piecewise([(da, rel(first, other, evaluate=False)), (db, sympy.true)])


def _sum(terms: list) -> sympy.Expr:
    """``sympy.Add(*terms)``; one term as it is (most partials of a sum have one)."""
    return terms[0] if len(terms) == 1 else sympy.Add(*terms)


def _with_factor(args: tuple, i: int, factor) -> sympy.Expr:
    """``sympy.Mul`` of ``args`` with ``args[i]`` replaced by ``factor``.

    The partial of a two-factor product by its variable (``R*f2``, ``e4/R``)
    is the other factor, as it is: no constructor call per entry of a large
    Jacobian.
    """
    if factor is sympy.S.One and len(args) == 2:
        return args[1 - i]
    return sympy.Mul(*(args[:i] + (factor,) + args[i + 1 :]))


def gradient(expr, variables) -> dict:
    """Return ``{v: d(expr)/dv}`` for every ``v`` of ``variables`` that ``expr`` holds.

    The same partial derivatives as :func:`derivative` (the same rules,
    built the same way, so the same expressions), from one walk of the
    expression for all the variables at once: a residual that sums the rates
    of N states is walked once, not once per state (N squared).  Nodes
    without a rule here (Min, Max, other functions of several variables)
    are differentiated by :func:`derivative`, per variable they hold.
    """
    # A set or a dict is used as it is: copying a model's 8,000 unknowns for each of its
    # 8,000 residuals was quadratic.
    wanted = variables if isinstance(variables, (set, frozenset, dict)) else frozenset(variables)
    memo: dict = {}

    def g(e) -> dict:
        found = memo.get(e)
        if found is not None:
            return found
        if e.is_Symbol:
            out = {e: sympy.Integer(1)} if e in wanted else {}
        elif not e.args:
            out = {}
        elif e.is_Add:
            collected: dict = {}
            for a in e.args:
                for v, da in g(a).items():
                    collected.setdefault(v, []).append(da)
            out = {v: _sum(terms) for v, terms in collected.items()}
        elif e.is_Mul:
            args = e.args
            collected = {}
            for i, a in enumerate(args):
                for v, da in g(a).items():
                    if da != 0:
                        collected.setdefault(v, []).append(_with_factor(args, i, da))
            out = {v: _sum(terms) for v, terms in collected.items()}
        elif e.is_Pow:
            base, exp = e.args
            gb, ge = g(base), g(exp)
            out = {}
            for v in {**gb, **ge}:
                db = gb.get(v, sympy.Integer(0))
                if v not in ge:
                    out[v] = exp * base ** (exp - 1) * db
                else:
                    out[v] = e * (ge[v] * sympy.log(base) + exp * db / base)
        elif isinstance(e, sympy.Piecewise):
            grads = [g(p.expr) for p in e.args]
            out = {}
            for v in {k: None for gr in grads for k in gr}:
                branches = [gr.get(v, sympy.Integer(0)) for gr in grads]
                out[v] = (
                    branches[0]
                    if all(b == branches[0] for b in branches)
                    else piecewise(list(zip(branches, (p.cond for p in e.args))))
                )
        elif isinstance(e, _FLAT) or (
            isinstance(e, (Relational, Boolean)) and not isinstance(e, sympy.Expr)
        ):
            out = {}
        elif isinstance(e, sympy.Abs):
            out = {v: sympy.sign(e.args[0], evaluate=False) * da for v, da in g(e.args[0]).items()}
        elif isinstance(e, sympy.Function) and not isinstance(e, (sympy.Min, sympy.Max, sympy.Mod)):
            collected = {}
            for i, a in enumerate(e.args):
                for v, da in g(a).items():
                    if da != 0:
                        collected.setdefault(v, []).append(e.fdiff(i + 1) * da)
            out = {v: sympy.Add(*terms) for v, terms in collected.items()}
        else:
            out = {
                v: derivative(e, v)
                for v in sorted((s for s in e.free_symbols if s in wanted), key=str)
            }
        memo[e] = out
        return out

    return g(sympy.sympify(expr))
