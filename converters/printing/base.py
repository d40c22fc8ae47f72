"""What every bgconvert expression printer shares: the symbol map and the piecewise fold.

A printer is given the text of every symbol an expression may hold (an
identifier, an array slot, a component reference).  A symbol missing from
that map is a bug in the emitter, so it raises instead of letting a name from
the file reach the generated code unmapped.  ``Piecewise`` is folded here,
once, into the language's conditional expression: each printer only says how
one conditional and the no-branch value are spelt.  Numbers print at full
double precision.

A table lookup (``Interp(data, u)`` and its slope ``InterpSlope(data, u)``,
see ``converters.analysis.lookup``) is printed as a call on the arrays the
emitter declared for ``data``: the map ``tables`` gives their identifier,
and each printer says how a lookup is spelt (:meth:`MappedPrinter.lookup`).

Mix :class:`MappedPrinter` in before a sympy printer class.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import sympy

if TYPE_CHECKING:
    # A mixin put before a sympy printer class: typed as the printer it is mixed into.
    from sympy.printing.printer import Printer as _PrinterBase
else:
    _PrinterBase = object


class MappedPrinter(_PrinterBase):
    """Symbols through a map, floats round-tripping, ``Piecewise`` as nested conditionals.

    Subclasses set :attr:`no_branch` (the value where no branch of a
    Piecewise holds) and implement :meth:`conditional`.
    """

    #: The text of the value where no branch holds (the analysis builds
    #: exhaustive chains, so it is only reached through a bug or a NaN).
    no_branch = "nan"

    def init_names(
        self,
        names: Mapping[sympy.Symbol, str] | None,
        tables: Mapping[sympy.Basic, str] | None = None,
    ) -> None:
        """Set the symbol map (None prints every symbol under its own name) and the table map."""
        self.names = names
        self.tables = dict(tables or {})
        #: Subexpressions already held by a variable of the generated code
        #: (:mod:`converters.printing.statements`): printed as that variable.
        self.shared: dict[sympy.Basic, str] = {}
        #: Sums and products printed as another expression of the same value and kind:
        #: their moving terms or factors and the variable of their constant ones.
        self.regroup: dict[sympy.Basic, sympy.Basic] = {}
        # doprint() creates these; print_expr() bypasses doprint for speed.
        self._not_supported: set[sympy.Basic] = set()
        self._number_symbols: set[sympy.Basic] = set()

    def _print(self, expr, **kwargs):
        if self.shared:
            name = self.shared.get(expr)
            if name is not None:
                return name
        if self.regroup:
            other = self.regroup.get(expr)
            if other is not None:
                return super()._print(other, **kwargs)
        return super()._print(expr, **kwargs)

    def print_expr(self, expr) -> str:
        """Return the text of one scalar expression."""
        text = self._print(sympy.sympify(expr))
        if self._not_supported:
            bad = ", ".join(sorted(str(e) for e in self._not_supported))
            self._not_supported.clear()
            raise ValueError(f"cannot print for {type(self).__name__}: {bad}")
        return text

    def _print_Symbol(self, expr):
        if self.names is None:
            return expr.name
        try:
            return self.names[expr]
        except KeyError:
            raise KeyError(
                f"symbol {expr.name!r} has no identifier in the generated code"
            ) from None

    def _print_Dummy(self, expr):
        # Without a map (lambdify's dummified arguments), the spelling sympy gives them.
        return f"_{expr.name}" if self.names is None else self._print_Symbol(expr)

    def _print_Float(self, expr):
        # repr round-trips the double; sympy's default prints 15 digits only.
        return repr(float(expr))

    # ---------------------------------------------------------- tables
    def lookup(self, table: str, arg: str, slope: bool) -> str:
        """Return the language's lookup of the arrays ``table`` at ``arg`` (value or slope)."""
        raise NotImplementedError(f"{type(self).__name__} cannot print table lookups")

    def _table(self, expr, slope: bool) -> str:
        data, arg = expr.args
        name = self.tables.get(data)
        if name is None:
            # A printer whose emitter declares no arrays prints the segments as branches.
            return self._print(expr.as_piecewise())
        return self.lookup(name, self._print(arg), slope)

    def _print_Interp(self, expr):
        return self._table(expr, slope=False)

    def _print_InterpSlope(self, expr):
        return self._table(expr, slope=True)

    # ---------------------------------------------------------- branches
    def conditional(self, cond: str, then: str, otherwise: str) -> str:
        """Return the language's conditional expression ``cond ? then : otherwise``."""
        raise NotImplementedError

    def otherwise(self, value: str) -> str:
        """Return the text of a last branch that holds unconditionally."""
        return value

    def piecewise_text(self, pieces: list[tuple[str, str | None]]) -> str:
        """Return the text of ``[(value, condition or None for 'otherwise'), ...]``.

        The default nests :meth:`conditional` from the last piece outwards;
        a language with an ``elseif`` chain overrides this.
        """
        value, cond = pieces[-1]
        text = (
            self.otherwise(value) if cond is None else self.conditional(cond, value, self.no_branch)
        )
        for value, other in reversed(pieces[:-1]):
            assert other is not None, "only the last branch holds unconditionally"
            text = self.conditional(other, value, text)
        return text

    def _print_Piecewise(self, expr):
        # Printed as it stands: sympy's own printers first fold conditions that
        # hold a Piecewise (ITE) with simplify_logic, minutes on an engine model.
        pieces = [
            (self._print(p.expr), None if p.cond == sympy.true else self._print(p.cond))
            for p in expr.args
        ]
        return self.piecewise_text(pieces)

    def _print_ITE(self, expr):
        cond, a, b = (self._print(arg) for arg in expr.args)
        return self.conditional(cond, a, b)
