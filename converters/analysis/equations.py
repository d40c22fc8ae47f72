"""Derive state equations in Cauchy form from a causally augmented graph.

Every bond variable is defined by exactly one element: the effort by the
element that imposes it, the flow by the element at the stroke end.  The
definitions are evaluated depth-first with memoisation, so each bond costs
a constant amount of work.  A definition that comes back to a variable
still being evaluated is an algebraic loop: the variable is torn (kept as
an unknown) and solved afterwards, symbolically when the loop is linear.
Derivative-causal storage elements get an unknown rate that is eliminated
by differentiating their constraint along the trajectories.

A junction's sum is kept as a list of signed terms (:class:`_Sum`) until an
element or an equation needs it as an expression, and then built as one
``Add``: along a chain of same-kind junctions each sum holds the next one,
and building each as it comes would flatten the whole rest of the chain
again at every junction (quadratic in the chain's length).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from functools import lru_cache

import sympy

from converters.analysis.canonical import add, mul, neg
from converters.analysis.causality import Causality
from converters.analysis.derivative import derivative
from converters.analysis.flatten import (
    FlatBond,
    FlatElement,
    FlatGraph,
    bond_symbol,
    input_symbol,
    local_symbol,
    signal_symbol,
)
from converters.analysis.linsolve import BLOCK_LIMIT, linear_parts, solve_linear
from converters.analysis.model import TIME
from converters.analysis.subs import Replacer, replace
from converters.analysis.symbolic import LocalSymbol
from converters.core.deep import run_deep
from converters.core.errors import AnalysisError, Problem
from converters.core.kinds import (
    INPUT_KINDS,
    JUNCTION_KINDS,
    STATE_LETTER,
    TWO_PORT_KINDS,
    law_sign,
)


class AlgSymbol(sympy.Symbol):
    """An algebraic unknown: a torn loop variable or a dependent storage rate."""


class _Sum:
    """A junction's sum of signed terms, each an expression or another junction's sum.

    Built once, as one flat ``Add``, when something needs it as an expression
    (:meth:`expr`); the same canonical ``Add`` as building every nested sum in
    turn, at the cost of its number of terms.
    """

    __slots__ = ("terms", "built")

    def __init__(self, terms: list[tuple[int, object]]):
        self.terms = terms
        self.built: sympy.Expr | None = None

    def expr(self) -> sympy.Expr:
        """Return the sum as one sympy ``Add`` (built on the first call)."""
        if self.built is None and not any(isinstance(t, _Sum) for _, t in self.terms):
            self.built = add(*[_signed(s, t) for s, t in self.terms])
        if self.built is None:
            leaves = []
            pending = [(1, self)]  # iterative: a chain of junctions nests deeply
            while pending:
                sign, item = pending.pop()
                if isinstance(item, _Sum):
                    if item.built is None:
                        pending.extend((sign * s, t) for s, t in reversed(item.terms))
                        continue
                    item = item.built
                leaves.append(_signed(sign, item))
            self.built = add(*leaves)
        return self.built


def _built(value):
    """Return a bond's value as an expression, building a junction's sum."""
    return value.expr() if isinstance(value, _Sum) else value


class BondValues(Mapping):
    """Every bond variable's expression, by ``(kind, bond id)``; ``sig``/``det`` too.

    A junction sum that the derivation did not need as an expression is built
    on first access, with every substitution made since (:meth:`apply`), so
    that a long chain of junctions costs its length, not its square, unless
    every partial sum along it is asked for.
    """

    def __init__(self, values: dict):
        # Every junction's sum by the first key it is the value of: linear() names it there.
        self._sums = {key: value for key, value in values.items() if isinstance(value, _Sum)}
        self._owner: dict[int, tuple[str, str]] = {}
        for key, value in self._sums.items():
            self._owner.setdefault(id(value), key)
        # A sum built by now is an expression like any other; the rest stay lazy.
        self._values = {
            key: value.built if isinstance(value, _Sum) and value.built is not None else value
            for key, value in values.items()
        }
        # One replacer per substitution, kept: the values share their terms, each is
        # substituted once however many sums hold it.
        self._subs: list[Replacer] = []

    def __getitem__(self, key) -> sympy.Expr:
        value = self._values[key]
        if isinstance(value, _Sum):
            value = value.expr()
            for subs in self._subs:
                value = subs(value)
            self._values[key] = value
        return value

    def __contains__(self, key) -> bool:
        return key in self._values  # without building the sum, as Mapping's would

    def __iter__(self) -> Iterator:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def linear(self, key, name) -> sympy.Expr:
        """Return the value of ``key`` with the other junctions' sums in it as ``name(their key)``.

        A junction's sum is its own terms plus ``name(k)`` for each sum it
        holds (``k`` the key that sum is the value of), and a key whose value is
        another key's sum is ``name`` of that key: O(1) per bond where the
        expanded values along a chain of junctions are as long as the chain.
        """
        value = self._sums.get(key)
        if value is None:
            return self[key]
        owner = self._owner[id(value)]
        if owner != key:
            return name(owner)
        terms = [_signed(sign, self._named(t, name)) for sign, t in value.terms]
        value = add(*terms)
        for subs in self._subs:
            value = subs(value)
        return value

    def _named(self, term, name):
        """A term of a sum: ``name`` of the key whose value it is if it is a sum, else itself."""
        if not isinstance(term, _Sum):
            return term
        owner = self._owner.get(id(term))
        return term.expr() if owner is None else name(owner)

    def apply(self, subs: dict, replacer: Replacer | None = None) -> None:
        """Substitute ``subs`` in every value: now where built, else when it is built.

        ``replacer``, a :class:`Replacer` of ``subs`` already used on other
        expressions, shares what it found with the bond values.
        """
        replacer = replacer or Replacer(subs)
        for key, value in self._values.items():
            if not isinstance(value, _Sum):
                self._values[key] = replacer(value)
        self._subs.append(replacer)


@dataclass
class Derivation:
    """Raw equations before they are packaged as an EquationModel."""

    states: list[tuple[str, sympy.Symbol, str, sympy.Expr, str | None, str | None]]
    rates: list[sympy.Expr]
    outputs: list[tuple[object, sympy.Expr]]
    algebraics: list[tuple[AlgSymbol, sympy.Expr, str, tuple[str, ...]]]
    dependent_states: dict[sympy.Symbol, sympy.Expr] = field(default_factory=dict)
    loops: list[tuple[str, ...]] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    bond_values: Mapping[tuple[str, str], sympy.Expr] = field(
        default_factory=lambda: BondValues({})
    )
    #: Input symbol -> the placeholder standing for its time derivative.
    input_rates: dict[sympy.Symbol, sympy.Symbol] = field(default_factory=dict)


def _div(num, den):
    """``num / den`` as sympy builds it (``Mul(num, den**-1)``), directly when it can."""
    inverse = _inverse(den)
    return inverse if num is sympy.S.One else mul(num, inverse)


@lru_cache(maxsize=4096)
def _inverse(den):
    """``den**-1``: every cell of a chain divides by the same ``m`` and ``c``."""
    return sympy.Pow(den, sympy.S.NegativeOne)


def _signed(sign: int, expr):
    """``sign * expr`` for sign +-1, without building a product for +1."""
    return expr if sign == 1 else neg(expr)


def law_orientation(el: FlatElement, b: FlatBond) -> int:
    """+1 when bond ``b`` points the way ``el``'s law is oriented, else -1."""
    return law_sign(el.kind, b.to_element == el.id)


def _port_of(el: FlatElement, b: FlatBond) -> str | None:
    return b.from_port if b.from_element == el.id else b.to_port


#: More torn loop variables than this: the derivation restarts with one unknown and one
#: local equation per bond variable, and keeps large loops implicit (a sparse numeric solve
#: in the targets) instead of substituting each loop's whole rest into every equation.
LOCAL_LOOP_LIMIT = 8


class _ManyLoops(Exception):
    """The depth-first tearing met more loops than :data:`LOCAL_LOOP_LIMIT`."""


class _Deriver:
    def __init__(self, flat: FlatGraph, caus: Causality, local: bool = False):
        self.flat = flat
        self.caus = caus
        #: Local mode: every bond variable is an unknown with its own defining equation.
        self.local = local
        self.local_eqs: list[tuple[tuple[str, str], AlgSymbol, sympy.Expr]] = []
        self.local_symbols: dict[tuple[str, str], AlgSymbol] = {}
        self.bonds_of: dict[str, list[FlatBond]] = {e: [] for e in flat.elements}
        for b in flat.bonds.values():
            self.bonds_of[b.from_element].append(b)
            self.bonds_of[b.to_element].append(b)
        self.memo: dict[tuple[str, str], sympy.Expr] = {}
        self.stack: list[tuple[str, str]] = []
        self.on_stack: dict[tuple[str, str], int] = {}
        self.torn: dict[tuple[str, str], AlgSymbol] = {}
        self.tear_eqs: list[tuple[AlgSymbol, sympy.Expr, tuple[str, ...]]] = []
        self.loop_elements: dict[tuple[str, str], tuple[str, ...]] = {}
        self.derivative = set(caus.derivative)
        self.rate_symbols: dict[str, AlgSymbol] = {}
        self.dependent: dict[str, sympy.Expr] = {}  # element -> dependent state expr
        # Bond variables are looked up by name when an expression names one (few do):
        # building 2 symbols per bond up front costs more than the whole chain derivation.
        self.var_of_symbol: dict[sympy.Symbol, tuple[str, str] | None] = {}
        for name in flat.signals:
            self.var_of_symbol[signal_symbol(name)] = ("sig", name)
        for el in flat.elements.values():
            if el.kind in ("De", "Df"):
                self.var_of_symbol[signal_symbol(el.id)] = ("det", el.id)
        self.dependent_symbols: dict[sympy.Symbol, str] = {}
        self.state_symbols: dict[tuple[str, str], sympy.Symbol] = {}
        self.junction_shapes: dict[str, tuple[str, list[tuple[int, str]]]] = {}

    def state_symbol(self, kind: str, bond_id: str) -> sympy.Symbol:
        """Return the state ``pN``/``qN`` of a bond: one object, so that lookups are by identity."""
        sym = self.state_symbols.get((kind, bond_id))
        if sym is None:
            sym = self.state_symbols[kind, bond_id] = bond_symbol(kind, bond_id)
        return sym

    # ------------------------------------------------------------ evaluation

    def value(self, var: tuple[str, str]) -> sympy.Expr:
        """Return the expression of ``var`` in states, inputs, parameters and unknowns."""
        return _built(self.raw(var))

    def raw(self, var: tuple[str, str]):
        """Return the value of ``var``: an expression, or a junction's unbuilt :class:`_Sum`."""
        found = self.memo.get(var)
        if found is not None:
            return found
        if self.local and var[0] in ("e", "f"):
            return self._local_value(var)
        if var in self.on_stack:
            return self._tear(var)
        expr = self._define_on_stack(var)
        if var in self.torn:
            sym = self.torn[var]
            self.tear_eqs.append((sym, _built(expr), self.loop_elements[var]))
            expr = sym
        self.memo[var] = expr
        return expr

    def _local_value(self, var) -> AlgSymbol:
        sym = self.local_symbols.get(var)
        if sym is None:
            sym = self.local_symbols[var] = AlgSymbol(str(bond_symbol(*var)), real=True)
        if var in self.on_stack:
            return sym
        expr = self._define_on_stack(var)
        self.local_eqs.append((var, sym, _built(expr)))
        self.memo[var] = sym
        return sym

    def _define_on_stack(self, var):
        """Define ``var`` with it on the evaluation stack (where a loop back to it is found)."""
        self.on_stack[var] = len(self.stack)
        self.stack.append(var)
        try:
            return self._define(var)
        finally:
            self.stack.pop()
            del self.on_stack[var]

    def _tear(self, var):
        sym = self.torn.get(var)
        if sym is None:
            if not self.local and len(self.torn) >= LOCAL_LOOP_LIMIT:
                raise _ManyLoops
            kind, name = var
            label = f"{name}" if kind in ("sig", "det") else str(bond_symbol(kind, name))
            sym = AlgSymbol(label, real=True)
            self.torn[var] = sym
            cycle = self.stack[self.on_stack[var] :]
            definers = (self._definer(v) for v in cycle)
            self.loop_elements[var] = tuple(dict.fromkeys(e for e in definers if e is not None))
        return sym

    def _definer(self, var) -> str | None:
        kind, name = var
        if kind in ("sig",):
            return None
        if kind == "det":
            return name
        b = self.flat.bonds[name]
        at_stroke = b.from_element if self.caus.stroke[b.id] == "from" else b.to_element
        other = b.to_element if at_stroke == b.from_element else b.from_element
        return other if kind == "e" else at_stroke

    def _var_of(self, sym) -> tuple[str, str] | None:
        """Return the variable a symbol of an expression stands for (a bond's e or f), or None."""
        if sym in self.var_of_symbol:
            return self.var_of_symbol[sym]
        var = None
        if type(sym) is sympy.Symbol:
            head, _, last = sym.name.rpartition(".")
            bid = f"{head}.{last[1:]}" if head else last[1:]
            if (
                last[:1] in ("e", "f")
                and bid in self.flat.bonds
                and sym == bond_symbol(last[0], bid)
            ):
                var = (last[0], bid)
        self.var_of_symbol[sym] = var
        return var

    def resolve(self, expr: sympy.Expr) -> sympy.Expr:
        """Substitute bond variables, signals and detectors in ``expr`` by their values."""
        if not isinstance(expr, sympy.Basic):
            return expr
        subs = {}
        for sym in expr.free_symbols:
            var = self._var_of(sym)
            if var is not None:
                subs[sym] = self.value(var)
            elif sym in self.dependent_symbols:
                subs[sym] = self.dependent_state(self.dependent_symbols[sym])
        if not subs:
            return expr
        return replace(expr, subs)

    def _define(self, var) -> sympy.Expr:
        kind, name = var
        if kind == "sig":
            return self.resolve(self.flat.signals[name])
        if kind == "det":
            el = self.flat.elements[name]
            (b,) = self.bonds_of[name]
            if el.kind == "De":
                return self.value(("e", b.id))
            return _signed(law_orientation(el, b), self.value(("f", b.id)))
        b = self.flat.bonds[name]
        el = self.flat.elements[self._definer(var)]
        return self._element_defines(el, b, kind)

    def _element_defines(self, el: FlatElement, b: FlatBond, kind: str) -> sympy.Expr:
        k = el.kind
        if k in JUNCTION_KINDS:
            return self._junction(el, b, kind)
        if k in TWO_PORT_KINDS:
            return self._two_port(el, b, kind)
        if el.ports:
            return self._field(el, b, kind)
        sgn = law_orientation(el, b)
        if k in ("Se", "Sf"):
            return _signed(sgn if k == "Sf" else 1, input_symbol(el.id))
        if k in ("MSe", "MSf"):
            value = self.resolve(el.attrs["value"])
            return _signed(sgn if k == "MSf" else 1, value)
        if k == "De":
            return sympy.Integer(0)
        if k == "Df":
            return sympy.Integer(0)
        if k == "C":
            if kind == "e":
                q = self.state_symbol("q", b.id)
                return self._law(el, "e", {"q": q}, lambda: _div(q, el.attrs["c"]))
            rate = self._rate_symbol(el, b, "q")
            return _signed(sgn, rate)
        if k == "I":
            if kind == "f":
                p = self.state_symbol("p", b.id)
                return _signed(sgn, self._law(el, "f", {"p": p}, lambda: _div(p, el.attrs["i"])))
            return self._rate_symbol(el, b, "p")
        if k == "R":
            if kind == "e":
                f_seen = _signed(sgn, self.value(("f", b.id)))
                return self._law(el, "e", {"f": f_seen}, lambda: mul(el.attrs["r"], f_seen))
            e_in = self.value(("e", b.id))
            return _signed(sgn, self._law(el, "f", {"e": e_in}, lambda: _div(e_in, el.attrs["r"])))
        raise AnalysisError(
            Problem(f"element {el.id!r} of kind {k} cannot define {kind}{b.id}", el.loc)
        )

    def _law(self, el: FlatElement, out: str, inputs: dict[str, sympy.Expr], default):
        """Evaluate a one-port law for ``out`` given its inputs, inverting it if needed."""
        if not el.laws:
            return default()
        lhs, rhs, text = el.laws[0]
        out_sym = local_symbol(out)
        local = {local_symbol(k): v for k, v in inputs.items()}
        if lhs == out_sym and out_sym not in rhs.free_symbols:
            expr = rhs
        else:
            expr = _solve_for(lhs - rhs, out_sym, el, text)
        expr = self.resolve(replace(expr, local))
        leftover = [s for s in expr.free_symbols if isinstance(s, LocalSymbol)]
        if leftover:
            raise AnalysisError(
                Problem(
                    f"element {el.id!r}: its law {text!r} uses {leftover[0]}, which this element "
                    f"does not know in its causality (it computes {out} from "
                    f"{', '.join(inputs) or 'nothing'})",
                    el.loc,
                )
            )
        return expr

    def _rate_symbol(self, el: FlatElement, b: FlatBond, state: str) -> AlgSymbol:
        sym = self.rate_symbols.get(el.id)
        if sym is None:
            sym = AlgSymbol(f"der({bond_symbol(state, b.id)})", real=True)
            self.rate_symbols[el.id] = sym
            self.dependent_symbols[self.state_symbol(state, b.id)] = el.id
        return sym

    def dependent_state(self, el_id: str) -> sympy.Expr:
        """Return the state of a derivative-causal element as a function of the others."""
        found = self.dependent.get(el_id)
        if found is not None:
            return found
        el = self.flat.elements[el_id]
        (b,) = self.bonds_of[el_id]
        sgn = law_orientation(el, b)
        if el.kind == "C":
            e_in = self.value(("e", b.id))
            q = local_symbol("q")
            if el.laws:
                lhs, rhs, text = el.laws[0]
                expr = _solve_for(lhs - rhs, q, el, text)
                expr = self.resolve(replace(expr, {local_symbol("e"): e_in}))
            else:
                expr = el.attrs["c"] * e_in
        else:
            f_in = _signed(sgn, self.value(("f", b.id)))
            p = local_symbol("p")
            if el.laws:
                lhs, rhs, text = el.laws[0]
                expr = _solve_for(lhs - rhs, p, el, text)
                expr = self.resolve(replace(expr, {local_symbol("f"): f_in}))
            else:
                expr = el.attrs["i"] * f_in
        self.dependent[el_id] = expr
        return expr

    def _junction(self, el: FlatElement, b: FlatBond, kind: str):
        """The common variable passes through as it is; the sum stays a list of terms."""
        special, others = self._junction_shape(el)
        if (kind == "e") == (el.kind == "J0"):
            return self.raw((kind, special))
        return _Sum([(sign, self.raw((kind, x))) for sign, x in others])

    def _junction_shape(self, el: FlatElement) -> tuple[str, list[tuple[int, str]]]:
        """The bond that sets a junction's common variable, and the others with their signs.

        Found once per junction: each of its bonds asks for the common variable.
        """
        found = self.junction_shapes.get(el.id)
        if found is None:
            bonds = self.bonds_of[el.id]

            def direction(x: FlatBond) -> int:
                return 1 if x.to_element == el.id else -1

            # A 0-junction's effort comes in on one bond, a 1-junction's flow on one.
            sets_common = el.kind == "J0"
            special = next(x for x in bonds if self.caus.receives_effort(x, el.id) == sets_common)
            found = (
                special.id,
                [(-direction(special) * direction(x), x.id) for x in bonds if x is not special],
            )
            self.junction_shapes[el.id] = found
        return found

    def _two_port(self, el: FlatElement, b: FlatBond, kind: str) -> sympy.Expr:
        b1, b2 = self.bonds_of[el.id]
        if _port_of(el, b1) != "p1":
            b1, b2 = b2, b1
        s1 = 1 if b1.to_element == el.id else -1
        s2 = 1 if b2.from_element == el.id else -1
        gyr = el.kind in ("GY", "MGY")
        ratio = self.resolve(el.attrs["r" if gyr else "n"])
        me = b is b1
        if not gyr:
            # e1 = n e2 ; f2 = n f1  (port flows oriented: into p1, out of p2)
            if kind == "e":
                return ratio * self.value(("e", b2.id)) if me else self.value(("e", b1.id)) / ratio
            if me:
                return s1 * (s2 * self.value(("f", b2.id))) / ratio
            return s2 * ratio * s1 * self.value(("f", b1.id))
        # e1 = r f2 ; e2 = r f1
        if kind == "e":
            if me:
                return ratio * s2 * self.value(("f", b2.id))
            return ratio * s1 * self.value(("f", b1.id))
        if me:
            return s1 * self.value(("e", b2.id)) / ratio
        return s2 * self.value(("e", b1.id)) / ratio

    def _field(self, el: FlatElement, b: FlatBond, kind: str) -> sympy.Expr:
        port = _port_of(el, b)
        sgn = law_orientation(el, b)
        state = {"C": "q", "I": "p"}.get(el.kind)
        if el.id in self.derivative:
            raise AnalysisError(
                Problem(
                    f"field {el.id!r} is forced into derivative causality on port(s) "
                    f"{', '.join(self.caus.derivative_ports.get(el.id, []))}; bgconvert handles "
                    f"fields only in integral causality: add compliance or change the graph",
                    el.loc,
                )
            )
        known: dict[sympy.Symbol, sympy.Expr] = {}
        outputs: list[sympy.Symbol] = []
        for x in self.bonds_of[el.id]:
            xp = _port_of(el, x)
            xs = law_orientation(el, x)
            if state:
                known[local_symbol(f"{state}_{xp}")] = self.state_symbol(state, x.id)
                outputs.append(local_symbol(f"{'e' if el.kind == 'C' else 'f'}_{xp}"))
                continue
            if self.caus.receives_effort(x, el.id):
                outputs.append(local_symbol(f"f_{xp}"))
            else:
                outputs.append(local_symbol(f"e_{xp}"))
        want = local_symbol(f"{kind}_{port}")
        solved = {}
        for lhs, rhs, _text in el.laws:
            if lhs in outputs and not (rhs.free_symbols & set(outputs)):
                solved[lhs] = rhs
        if want not in solved:
            eqs = [lhs - rhs for lhs, rhs, _ in el.laws]
            _refuse_high_powers(eqs, outputs, el, "; ".join(t for _, _, t in el.laws))
            sols = sympy.solve(eqs, outputs, dict=True)
            if len(sols) != 1 or want not in sols[0]:
                raise AnalysisError(
                    Problem(
                        f"field {el.id!r}: cannot solve its laws for {want} in the assigned "
                        f"causality ({'no' if not sols else 'several'} solutions)",
                        el.loc,
                    )
                )
            solved = sols[0]
        expr = solved[want]
        inputs = {}
        for x in self.bonds_of[el.id]:
            xp = _port_of(el, x)
            xs = law_orientation(el, x)
            if state:
                continue
            if self.caus.receives_effort(x, el.id):
                inputs[local_symbol(f"e_{xp}")] = ("e", x)
            else:
                inputs[local_symbol(f"f_{xp}")] = ("f", x, xs)
        subs = dict(known)
        for sym in expr.free_symbols:
            if sym in inputs:
                spec = inputs[sym]
                if spec[0] == "e":
                    subs[sym] = self.value(("e", spec[1].id))
                else:
                    subs[sym] = spec[2] * self.value(("f", spec[1].id))
        expr = self.resolve(replace(expr, subs))
        if kind == "f":
            expr = sgn * expr
        return expr


#: Laws are inverted only up to this power of the unknown: above it, solving takes minutes
#: and yields as many branches as the power.
MAX_INVERT_POWER = 64


def _law_loc(el: FlatElement, text: str):
    """Where law ``text`` of ``el`` stands in the file (the element's place if unknown)."""
    laws = el.source.laws
    return el.loc.at(f"laws[{laws.index(text)}]") if el.loc and text in laws else el.loc


def _refuse_high_powers(residuals, syms, el: FlatElement, text: str) -> None:
    for residual in residuals:
        for power in residual.atoms(sympy.Pow):
            if (
                power.exp.is_Number
                and abs(power.exp) > MAX_INVERT_POWER
                and power.base.free_symbols & set(syms)
            ):
                raise AnalysisError(
                    Problem(
                        f"element {el.id!r}: its law {text!r} must be solved for "
                        f"{', '.join(map(str, syms))} (its causality needs that as the output), but "
                        f"it holds the power {power}; laws are inverted only up to the power "
                        f"{MAX_INVERT_POWER}: write the law in the form the causality needs",
                        _law_loc(el, text),
                    )
                )


def _solve_for(residual: sympy.Expr, sym: sympy.Symbol, el: FlatElement, text: str):
    """Solve ``residual = 0`` for ``sym``, refusing several branches."""
    _refuse_high_powers([residual], [sym], el, text)
    try:
        sols = sympy.solve(residual, sym, dict=False)
    except NotImplementedError:
        sols = []
    if not sols:
        raise AnalysisError(
            Problem(
                f"element {el.id!r}: its law {text!r} cannot be inverted for {sym} "
                f"(the causality needs {sym} as the output)",
                _law_loc(el, text),
            )
        )
    if len(sols) > 1:
        raise AnalysisError(
            Problem(
                f"element {el.id!r}: inverting its law {text!r} for {sym} gives "
                f"{len(sols)} branches ({', '.join(map(str, sols[:3]))}); write the law in the "
                f"form the causality needs",
                _law_loc(el, text),
            )
        )
    return sols[0]


def derive(flat: FlatGraph, caus: Causality) -> Derivation:
    """Derive rates, outputs and algebraic equations of ``flat`` under ``caus``."""
    return run_deep(_derive, flat, caus)


def _derive(flat: FlatGraph, caus: Causality) -> Derivation:
    try:
        d = _Deriver(flat, caus)
        deriv = _evaluate(d)
    except _ManyLoops:
        d = _Deriver(flat, caus, local=True)
        deriv = _evaluate(d)
        _solve_local(d, deriv)
    _solve_loops(d, deriv)
    _eliminate_derivative(d, deriv)
    return deriv


def _evaluate(d: _Deriver) -> Derivation:
    flat = d.flat
    states = []
    rates = []
    for el in flat.elements.values():
        if el.kind not in STATE_LETTER or el.id in d.derivative:
            continue
        bonds = d.bonds_of[el.id]
        if el.ports:
            order = {p: i for i, p in enumerate(el.ports)}
            bonds = sorted(bonds, key=lambda x: order.get(_port_of(el, x), 0))
        for b in bonds:
            kind = STATE_LETTER[el.kind]
            sym = d.state_symbol(kind, b.id)
            port = _port_of(el, b) if el.ports else None
            idx = el.ports.index(port) if port in el.ports else 0
            init = el.initial[idx] if el.initial else sympy.Integer(0)
            if kind == "q":
                rate = _signed(law_orientation(el, b), d.value(("f", b.id)))
            else:
                rate = d.value(("e", b.id))
            states.append((sym.name, sym, kind, init, el.id, b.id))
            rates.append(rate)
    # Every bond variable, so that loops anywhere are found and the rates of
    # derivative-causal elements exist before outputs refer to their states
    # (a junction's sum is not built for that).
    for b in flat.bonds.values():
        d.raw(("e", b.id))
        d.raw(("f", b.id))
    for name, (rate_expr, init, _src) in flat.integrators.items():
        sym = signal_symbol(name)
        states.append((name, sym, "integrator", init, None, None))
        rates.append(d.resolve(rate_expr))
    outputs = [(out, d.resolve(value)) for out, value in flat.outputs]
    deriv = Derivation(states, rates, outputs, [])
    deriv.bond_values = BondValues(dict(d.memo))
    return deriv


def _solve_local(d: _Deriver, deriv: Derivation) -> None:
    """Solve the local equations block by block; keep large loops implicit.

    The bond-variable unknowns are ordered by Tarjan's strongly connected
    components: a variable outside every loop is substituted (as the
    depth-first derivation would), a small loop is solved symbolically, and a
    large one stays a set of local residuals, O(1) each, for the targets'
    sparse numeric solve.  Total work is linear in the number of bonds.
    """
    import networkx as nx

    defs = {sym: expr for _var, sym, expr in d.local_eqs}
    defs_order = {sym: k for k, sym in enumerate(defs)}
    owner = {sym: var for var, sym, _expr in d.local_eqs}
    graph = nx.DiGraph()
    graph.add_nodes_from(defs)
    graph.add_edges_from(
        (used, sym) for sym, expr in defs.items() for used in expr.free_symbols if used in defs
    )
    condensed = nx.condensation(graph)
    solution: dict = {}

    def known(expr):
        return replace(expr, {s: solution[s] for s in expr.free_symbols if s in solution})

    implicit = []
    for block_id in nx.topological_sort(condensed):
        members = sorted(condensed.nodes[block_id]["members"], key=lambda m: defs_order[m])
        if len(members) == 1 and not graph.has_edge(members[0], members[0]):
            solution[members[0]] = known(defs[members[0]])
            continue
        eqs = [_residual(m, known(defs[m])) for m in members]
        # A dict as an ordered set: a ladder's one loop holds every element.
        definers = (d._definer(owner[m]) for m in members)
        elements = tuple(dict.fromkeys(el for el in definers if el is not None))
        deriv.loops.append(elements)
        sol = _linear_solve(eqs, members) if len(members) <= BLOCK_LIMIT else None
        if sol is not None:
            solution.update(sol)
        else:
            implicit.extend((m, eq, elements) for m, eq in zip(members, eqs))
    d.tear_eqs = [(sym, known(e), els) for sym, e, els in d.tear_eqs]
    _apply(deriv, solution, d)
    if implicit:
        deriv.warnings.append(
            f"{len(implicit)} bond variable(s) of large algebraic loops kept as local "
            f"equations (a sparse numeric solve in the targets)"
        )
        deriv.algebraics.extend((m, eq, "loop", els) for m, eq, els in implicit)


def _residual(unknown: sympy.Expr, value: sympy.Expr) -> sympy.Expr:
    """Return ``unknown - value``, built as sympy builds it but without ``Add.flatten``.

    A large loop has one residual per bond variable, and sympy's subtraction
    of a junction's short sum costs a tenth of a millisecond.
    """
    if value.is_Add:
        return add(unknown, *[neg(t) for t in value.args])
    return add(unknown, neg(value))


def _linear_solve(eqs, unknowns):
    """Solve linear ``eqs`` (= 0) for ``unknowns``, or return None when not linear."""
    return solve_linear(eqs, unknowns)


#: A solved rate or output is put over a common denominator (``cancel``) below this many
#: operations (``sympy.count_ops``).
_TIDY_OPS = 150


def _ops_at_least(expr: sympy.Expr, limit: int) -> bool:
    """``sympy.count_ops(expr) >= limit``, without counting when the sums alone reach it.

    ``count_ops`` visits every sum inside sums, products and powers and counts
    ``k - 1`` operations for a sum of ``k`` terms; the distinct sums' terms are
    a lower bound found in one walk that stops at the limit.  Counting the
    6,400-term rate of a flow source's instances fully took two CPU-seconds.
    """
    bound = 0
    seen: set = set()
    pending = [expr]
    while pending:
        node = pending.pop()
        if node in seen:
            continue
        seen.add(node)
        if node.is_Add:
            bound += len(node.args) - 1
            if bound >= limit:
                return True
        if node.is_Add or node.is_Mul or node.is_Pow:
            pending.extend(node.args)
    return sympy.count_ops(expr) >= limit


def _apply(deriv: Derivation, subs: dict, d: _Deriver) -> None:
    touched = set(subs)

    def tidy(old, new):
        if (
            old.free_symbols & touched
            and not _ops_at_least(new, _TIDY_OPS)
            and not new.has(sympy.Piecewise)
        ):
            return sympy.cancel(new)
        return new

    sub = Replacer(subs)  # one memo for all: the equations share their terms
    deriv.rates = [tidy(r, sub(r)) for r in deriv.rates]
    deriv.outputs = [(o, tidy(v, sub(v))) for o, v in deriv.outputs]
    deriv.algebraics = [(s, sub(g), o, els) for s, g, o, els in deriv.algebraics]
    for k in list(d.dependent):
        d.dependent[k] = sub(d.dependent[k])
    deriv.bond_values.apply(subs, sub)


def _solve_loops(d: _Deriver, deriv: Derivation) -> None:
    if not d.tear_eqs:
        return
    syms = [s for s, _, _ in d.tear_eqs]
    deriv.loops.extend(_merge_loops([els for _s, _e, els in d.tear_eqs]))
    # Tear equations may mention each other's unknowns: solve them together.
    eqs = [s - e for s, e, _ in d.tear_eqs]
    sol = _linear_solve(eqs, syms)
    if sol is not None:
        _apply(deriv, sol, d)
        return
    deriv.warnings.append(
        f"{len(syms)} algebraic loop variable(s) kept implicit: the loop is nonlinear"
    )
    deriv.algebraics = [(s, s - e, "loop", els) for s, e, els in d.tear_eqs]


def _merge_loops(cycles: list[tuple[str, ...]]) -> list[tuple[str, ...]]:
    """Merge torn cycles that share elements: one loop per strongly coupled group."""
    groups: list[list[str]] = []
    for cycle in cycles:
        merged = [g for g in groups if set(g) & set(cycle)]
        keep = [g for g in groups if not (set(g) & set(cycle))]
        combined: list[str] = []
        for g in merged + [list(cycle)]:
            combined.extend(e for e in g if e not in combined)
        groups = keep + [combined]
    return [tuple(g) for g in groups]


#: Up to this many followed states, the dependent rates are substituted and the followed
#: rates solved for (small dense blocks); above it, both are solved by sparse elimination.
_FEW_FOLLOWED = 4


def _eliminate_derivative(d: _Deriver, deriv: Derivation) -> None:
    """Collapse the dependent storages into the independent states in one pass.

    A derivative-causal element's state is a function of the independent
    states and inputs, so its rate is, by the chain rule, linear in the
    rates of the states it follows.  Those rates (not the dependent ones) are
    the unknowns: a 1,000-capacitor junction is one equation in one unknown,
    a chain of inertias under a flow source no equation at all.
    """
    if not d.rate_symbols:
        return
    state_syms = [s[1] for s in deriv.states]
    rate_of = dict(zip(state_syms, deriv.rates))
    # A source's value is its time course; the packager substitutes du/dt.
    inputs = {input_symbol(el.id) for el in d.flat.elements.values() if el.kind in INPUT_KINDS}
    alg_syms = {s for s, *_ in deriv.algebraics}
    if alg_syms:
        raise AnalysisError(
            Problem(
                "derivative causality together with a nonlinear algebraic loop is not supported: "
                f"elements {', '.join(d.rate_symbols)}"
            )
        )
    followed: dict[sympy.Symbol, AlgSymbol] = {}  # independent state -> its rate, unknown
    z_value: dict[AlgSymbol, sympy.Expr] = {}
    for el_id, z in d.rate_symbols.items():
        q_dep = d.dependent_state(el_id)
        terms = [derivative(q_dep, TIME)]
        for x, slope in _slopes(q_dep, rate_of, inputs):
            if x in rate_of:
                r = followed.get(x)
                if r is None:
                    r = followed[x] = AlgSymbol(f"der({x})", real=True)
                terms.append(slope * r)
            else:
                terms.append(slope * _input_rate_symbol(deriv, x))
        z_value[z] = sympy.Add(*terms)
    # Each element's first symbol, from one pass (a search per element was quadratic).
    symbol_of: dict[str, sympy.Symbol] = {}
    for sym, owner in d.dependent_symbols.items():
        symbol_of.setdefault(owner, sym)
    for el_id, q_dep in d.dependent.items():
        deriv.dependent_states[symbol_of[el_id]] = q_dep
    unknowns = list(followed.values())
    if len(unknowns) <= _FEW_FOLLOWED:
        eqs = [r - replace(rate_of[x], z_value) for x, r in followed.items()]
        sol = _linear_solve(eqs, unknowns) if unknowns else {}
        dependent_rates = (
            {z: replace(v, sol) for z, v in z_value.items()} if sol is not None else {}
        )
    elif len(unknowns) <= BLOCK_LIMIT:
        # The dependent rates stay unknowns beside the followed ones: each followed rate
        # holds them, each dependent rate sums the followed ones (a hub and its leaves),
        # and the sparse elimination solves that in its nonzeros.  Substituting them first
        # would put every followed rate in every equation: N squared terms.
        eqs = [r - rate_of[x] for x, r in followed.items()]
        eqs += [z - value for z, value in z_value.items()]
        sol = solve_linear(eqs, unknowns + list(z_value), sparse_limit=len(eqs))
        dependent_rates = {z: sol[z] for z in z_value} if sol is not None else {}
    else:
        sol = None
    if sol is not None:
        _apply(deriv, dependent_rates, d)
        # A followed state's rate is its unknown's solution: the same value as the
        # substituted expression, without the dependent rates nested inside it.
        position = {sym: k for k, sym in enumerate(state_syms)}
        for x, r in followed.items():
            deriv.rates[position[x]] = sol[r]
        return
    if len(unknowns) > BLOCK_LIMIT:
        # Many states follow one constraint (a flow source into N parallel branches): the
        # explicit rates would each hold the sum over all N branches (N squared terms).
        # The dependent rates stay algebraic unknowns, and so does every large sum that
        # many rates share, each solved once per evaluation: linear in N.
        _name_shared_sums(d, deriv, state_syms)
        rate_of = dict(zip(state_syms, deriv.rates))
        deriv.warnings.append(
            f"derivative-causal storage kept as a semi-explicit DAE: {len(unknowns)} states "
            f"follow its constraint (more than {BLOCK_LIMIT} are not solved symbolically)"
        )
    else:
        deriv.warnings.append(
            "derivative-causal storage kept as a semi-explicit DAE: its constraint is "
            "nonlinear in the dependent rates"
        )
    followed_rate = Replacer({r: rate_of[x] for x, r in followed.items()})
    eqs = [z - followed_rate(value) for z, value in z_value.items()]
    deriv.algebraics.extend(
        (z, eq, "derivative", (el_id,)) for (el_id, z), eq in zip(d.rate_symbols.items(), eqs)
    )


def _slopes(q_dep, rate_of, inputs):
    """``(x, d q_dep / d x)`` for every state and input ``q_dep`` depends on.

    A dependent state is usually linear in the states it follows (a flow
    source's flow less the others'): then the slopes come from one walk
    (:func:`linear_parts`), not one derivative per state, which would be
    quadratic in their number.
    """
    wanted = sorted((x for x in q_dep.free_symbols if x in rate_of or x in inputs), key=str)
    if len(wanted) > _FEW_FOLLOWED:
        variables = frozenset(wanted)
        parts = linear_parts(q_dep, variables)
        if parts is not None and not any(
            c.free_symbols & variables for k, c in parts.items() if k != 1
        ):
            return [(x, parts[x]) for x in wanted if x in parts]
    return [(x, derivative(q_dep, x)) for x in wanted]


#: A sum of at least this many terms, held by at least two expressions, is named by
#: :func:`_name_shared_sums`.
_SHARED_TERMS = 16


class _NodeReplacer(Replacer):
    """A :class:`Replacer` whose keys are subexpressions (sums), not only symbols."""

    def _hit(self, node) -> bool:
        found = self._hits.get(node)
        if found is None:
            found = node in self.mapping or any(self._hit(a) for a in node.args)
            self._hits[node] = found
        return found


def _name_shared_sums(d: _Deriver, deriv: Derivation, state_syms) -> None:
    """Make every large sum shared by several rates an algebraic unknown of its own.

    A walk of the rates as a graph (each subexpression once) counts the
    expressions that hold each node; a product or sum of at least
    :data:`_SHARED_TERMS` terms held by two or more becomes an unknown
    ``w`` with the residual ``w - sum``, and the rates hold ``w``.
    """
    holders: dict = {}
    stack = list(deriv.rates)
    seen: set = set()
    order = []  # parents before their arguments
    for r in deriv.rates:
        holders[r] = holders.get(r, 0) + 1
    while stack:
        node = stack.pop()
        if node in seen or not node.args:
            continue
        seen.add(node)
        order.append(node)
        for a in node.args:
            if a.args:
                holders[a] = holders.get(a, 0) + 1
                stack.append(a)
    named: dict = {}
    for node in order:
        big = (node.is_Add and len(node.args) >= _SHARED_TERMS) or (
            node.is_Mul and any(a.is_Add and len(a.args) >= _SHARED_TERMS for a in node.args)
        )
        if big and holders.get(node, 0) >= 2:
            named[node] = AlgSymbol(f"w{len(named) + 1}", real=True)
    if not named:
        return
    rename = _NodeReplacer(named)
    deriv.rates = [rename(r) for r in deriv.rates]
    for node, w in named.items():
        deriv.algebraics.append((w, w - node, "derivative", ()))


def _input_rate_symbol(deriv: Derivation, u: sympy.Symbol) -> sympy.Symbol:
    """A placeholder for du/dt; the packager replaces it by the derivative of u's course."""
    sym = deriv.input_rates.get(u)
    if sym is None:
        sym = AlgSymbol(f"der({u})", real=True)
        deriv.input_rates[u] = sym
    return sym


def solve_law(residual: sympy.Expr, sym: sympy.Symbol, el: FlatElement, text: str):
    """Solve a law ``residual = 0`` for ``sym``, as a causality needs it (one branch), or raise."""
    return _solve_for(residual, sym, el, text)
