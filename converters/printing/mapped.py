"""What every bgconvert code printer shares: symbols only through a name map."""

from __future__ import annotations

import sympy


class MappedNamesMixin:
    """Print each symbol through ``names`` and numbers at full precision.

    A symbol missing from the map is a bug in the emitter: it raises rather
    than let a name from the file reach the generated code unmapped.
    Mix it in before a sympy code printer.
    """

    names: dict[sympy.Symbol, str]

    def _init_mapped(self, names: dict[sympy.Symbol, str]) -> None:
        self.names = names
        # doprint() creates these; print_expr() bypasses doprint for speed.
        self._not_supported = set()
        self._number_symbols = set()

    def print_expr(self, expr) -> str:
        """Return the text of one scalar expression."""
        text = self._print(sympy.sympify(expr))
        if self._not_supported:
            bad = ", ".join(sorted(str(e) for e in self._not_supported))
            self._not_supported.clear()
            raise ValueError(f"cannot print for {type(self).__name__}: {bad}")
        return text

    def _print_Symbol(self, expr):
        try:
            return self.names[expr]
        except KeyError:
            raise KeyError(f"symbol {expr.name!r} has no identifier") from None

    _print_Dummy = _print_Symbol

    def _print_Float(self, expr):
        # repr round-trips the double; sympy's default prints 15 digits only.
        return repr(float(expr))
