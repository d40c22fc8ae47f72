"""A Modelica expression printer in the style of sympy's code printers.

Every symbol is printed through a caller-supplied map to a Modelica
component reference (``symbols``), so no name from a file ever reaches the
output unmapped; the time symbol prints as ``time``.  Constructs print in
forms that Modelica tools turn into events: ``Piecewise`` becomes
``if ... then ... elseif ... else ...`` and ``Mod``/``floor``/``ceiling``
become the event-generating built-ins ``mod``/``floor``/``ceil``.
"""

from __future__ import annotations

import math

import sympy
from sympy.printing.codeprinter import CodePrinter
from sympy.printing.precedence import PRECEDENCE, precedence

from converters.analysis.model import TIME

#: sympy function name -> Modelica built-in.
KNOWN_FUNCTIONS = {
    "sin": "sin", "cos": "cos", "tan": "tan", "asin": "asin", "acos": "acos",
    "atan": "atan", "atan2": "atan2", "sinh": "sinh", "cosh": "cosh", "tanh": "tanh",
    "exp": "exp", "log": "log", "Abs": "abs", "sign": "sign", "floor": "floor",
    "ceiling": "ceil",
}


class ModelicaCodePrinter(CodePrinter):
    """Print sympy expressions as Modelica 3 expressions.

    Parameters
    ----------
    settings : dict, optional
        ``symbols`` maps each sympy Symbol to the Modelica text of its
        reference (an identifier or a dotted component reference); a symbol
        missing from it is an error, never printed raw.
    """

    printmethod = "_modelica"
    language = "Modelica"
    _default_settings = dict(CodePrinter._default_settings, symbols=None, strict=False)

    def __init__(self, settings=None):
        super().__init__(settings)
        self._symbols = dict(self._settings.get("symbols") or {})
        self.known_functions = dict(KNOWN_FUNCTIONS)

    # ------------------------------------------------ CodePrinter plumbing
    def _rate_index_position(self, p):
        return p * 5

    def _get_statement(self, codestring):
        return f"{codestring};"

    def _get_comment(self, text):
        return f"// {text}"

    def _declare_number_const(self, name, value):
        return f"constant Real {name} = {value};"

    def _format_code(self, lines):
        return lines

    def _traverse_matrix_indices(self, mat):
        rows, cols = mat.shape
        return ((i, j) for i in range(rows) for j in range(cols))

    # ------------------------------------------------------------- atoms
    def _print_Symbol(self, expr):
        if expr == TIME:
            return "time"
        try:
            return self._symbols[expr]
        except KeyError:
            raise ValueError(f"no Modelica name for symbol {expr.name!r}") from None

    _print_Dummy = _print_Symbol

    def _print_Integer(self, expr):
        return str(int(expr))

    def _print_Rational(self, expr):
        # Modelica's '/' is real division even on integer literals.
        return f"{expr.p}/{expr.q}"

    def _print_Float(self, expr):
        value = float(expr)
        if not math.isfinite(value):
            raise ValueError(f"non-finite number {value} in a Modelica expression")
        return repr(value)

    def _print_Pi(self, expr):
        return repr(math.pi)

    def _print_Exp1(self, expr):
        return "exp(1)"

    def _print_BooleanTrue(self, expr):
        return "true"

    def _print_BooleanFalse(self, expr):
        return "false"

    def _print_NaN(self, expr):
        raise ValueError("NaN in a Modelica expression")

    _print_Infinity = _print_NaN
    _print_NegativeInfinity = _print_NaN
    _print_ComplexInfinity = _print_NaN

    # -------------------------------------------------------- arithmetic
    def _print_Pow(self, expr):
        base, exp = expr.as_base_exp()
        prec = PRECEDENCE["Pow"]
        if exp == sympy.S.Half:
            return f"sqrt({self._print(base)})"
        if exp == -sympy.S.Half:
            return f"1/sqrt({self._print(base)})"
        if exp == -1:
            return f"1/{self.parenthesize(base, PRECEDENCE['Mul'], strict=True)}"
        if (exp.is_Integer and exp >= 0) or exp.is_Symbol:
            exp_text = self._print(exp)
        else:
            exp_text = f"({self._print(exp)})"

        return f"{self.parenthesize(base, prec, strict=True)}^{exp_text}"

    def _print_Mod(self, expr):
        x, y = expr.args
        return f"mod({self._print(x)}, {self._print(y)})"

    def _print_MinMaxBase(self, expr, fn):
        args = list(expr.args)
        text = self._print(args[-1])
        for arg in reversed(args[:-1]):
            text = f"{fn}({self._print(arg)}, {text})"
        return text

    def _print_Min(self, expr):
        return self._print_MinMaxBase(expr, "min")

    def _print_Max(self, expr):
        return self._print_MinMaxBase(expr, "max")

    def _print_Function(self, expr):
        name = expr.func.__name__
        if name in self.known_functions:
            args = ", ".join(self._print(a) for a in expr.args)
            return f"{self.known_functions[name]}({args})"
        raise ValueError(f"function {name!r} has no Modelica equivalent")

    # ------------------------------------------------ logic and branches
    def _print_Relational(self, expr):
        lhs = self.parenthesize(expr.lhs, PRECEDENCE["Add"] - 1)
        rhs = self.parenthesize(expr.rhs, PRECEDENCE["Add"] - 1)
        op = expr.rel_op
        # Modelica forbids == and <> on Reals outside functions.
        if op == "==":
            return f"({lhs} >= {rhs} and {lhs} <= {rhs})"
        if op == "!=":
            return f"({lhs} < {rhs} or {lhs} > {rhs})"
        return f"{lhs} {op} {rhs}"

    def _print_And(self, expr):
        return " and ".join(self._print_logic_arg(a) for a in expr.args)

    def _print_Or(self, expr):
        return " or ".join(self._print_logic_arg(a) for a in expr.args)

    def _print_Not(self, expr):
        return f"not {self._print_logic_arg(expr.args[0])}"

    def _print_logic_arg(self, arg):
        text = self._print(arg)
        if isinstance(arg, (sympy.And, sympy.Or, sympy.Not)):
            return f"({text})"
        return text

    def _print_Piecewise(self, expr):
        # The analysis builds exhaustive chains, so the last value is the else branch.
        pieces = list(expr.args)
        if len(pieces) == 1:
            return self._print(pieces[0].expr)
        parts = [f"if {self._print(pieces[0].cond)} then {self._print(pieces[0].expr)}"]
        for piece in pieces[1:-1]:
            parts.append(f"elseif {self._print(piece.cond)} then {self._print(piece.expr)}")
        parts.append(f"else {self._print(pieces[-1].expr)}")
        # Always parenthesised: an if-expression binds looser than any operator.
        return "(" + " ".join(parts) + ")"

    def _print_ITE(self, expr):
        return self._print(expr.rewrite(sympy.Piecewise))

    def emptyPrinter(self, expr):
        raise ValueError(f"cannot print {type(expr).__name__} as Modelica")


def modelica_code(expr, symbols: dict) -> str:
    """Return ``expr`` printed as a Modelica expression.

    Parameters
    ----------
    expr : sympy.Basic
        The expression.
    symbols : dict
        Each free symbol mapped to its Modelica reference text.
    """
    return ModelicaCodePrinter({"symbols": symbols}).doprint(expr)


__all__ = ["ModelicaCodePrinter", "modelica_code", "precedence"]
