"""Safe identifiers and comments for every target language.

Names in a bond-graph file are data.  Before any of them reaches generated
code it is mapped to an identifier that is legal in the target, is none of
the target's reserved words or built-ins, and collides with nothing else
in the file.  The original name stays visible in comments and strings.
"""

from __future__ import annotations

import builtins
import keyword
import re
import unicodedata

_PYTHON = set(keyword.kwlist) | set(getattr(keyword, "softkwlist", ())) | set(dir(builtins)) | {
    "np", "numpy", "scipy", "sp", "math", "sys", "csv", "argparse", "solve_ivp", "t", "x", "p",
    "u", "z", "y", "dx", "PARAMS", "STATE_NAMES", "INPUT_NAMES", "OUTPUT_NAMES", "rhs",
    "outputs", "jacobian", "simulate", "main", "inputs", "params",
}
_MATLAB = {
    "break", "case", "catch", "classdef", "continue", "else", "elseif", "end", "for",
    "function", "global", "if", "otherwise", "parfor", "persistent", "return", "spmd",
    "switch", "try", "while", "ans", "pi", "eps", "inf", "Inf", "nan", "NaN", "i", "j", "e",
    "true", "false", "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh",
    "tanh", "exp", "log", "log10", "sqrt", "abs", "sign", "min", "max", "floor", "ceil", "mod",
    "rem", "zeros", "ones", "eye", "size", "numel", "length", "disp", "fprintf", "sprintf",
    "error", "struct", "cell", "double", "sparse", "ode45", "ode15s", "odeset", "lsode",
    "interp1", "linspace", "fopen", "fclose", "exist", "nargin", "nargout", "varargin",
    "varargout", "input", "isempty", "any", "all", "sum", "prod", "diag", "ss", "tf", "t",
    "x", "p", "u", "z", "y", "dx", "xs", "tt", "fid", "opts", "k", "int", "real", "image",
    "plot", "figure", "clear", "load", "save", "who", "path", "cd", "dir", "ls", "type",
    "which", "exit", "quit", "keyboard", "function_handle", "feval", "eval", "evalin",
    "assignin", "unwind_protect", "unwind_protect_cleanup", "end_try_catch", "endfor",
    "endfunction", "endif", "endwhile", "endswitch", "do", "until", "printf", "puts",
}
_MODELICA = {
    "algorithm", "and", "annotation", "block", "break", "class", "connect", "connector",
    "constant", "constrainedby", "der", "discrete", "each", "else", "elseif", "elsewhen",
    "encapsulated", "end", "enumeration", "equation", "expandable", "extends", "external",
    "false", "final", "flow", "for", "function", "if", "import", "impure", "in", "initial",
    "inner", "input", "loop", "model", "not", "operator", "or", "outer", "output", "package",
    "parameter", "partial", "protected", "public", "pure", "record", "redeclare",
    "replaceable", "return", "stream", "then", "true", "type", "when", "while", "within",
    "time", "abs", "sign", "sqrt", "div", "mod", "rem", "ceil", "floor", "integer", "min",
    "max", "sum", "product", "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh",
    "cosh", "tanh", "exp", "log", "log10", "pre", "edge", "change", "reinit", "sample",
    "noEvent", "smooth", "delay", "cardinality", "homotopy", "semiLinear", "assert",
    "terminate", "terminal", "Real", "Integer", "Boolean", "String", "size",
    "ndims", "zeros", "ones", "fill", "identity", "diagonal", "linspace", "transpose",
    "cross", "skew", "scalar", "vector", "matrix", "cat", "array", "Modelica", "BondLib",
    "pi", "e",
}
_C = {
    "auto", "break", "case", "char", "const", "continue", "default", "do", "double", "else",
    "enum", "extern", "float", "for", "goto", "if", "inline", "int", "long", "register",
    "restrict", "return", "short", "signed", "sizeof", "static", "struct", "switch",
    "typedef", "union", "unsigned", "void", "volatile", "while", "_Bool", "_Complex",
    "_Imaginary", "bool", "true", "false", "NULL", "main", "errno", "sin", "cos", "tan",
    "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "exp", "log", "log10", "sqrt",
    "fabs", "abs", "floor", "ceil", "fmod", "pow", "fmin", "fmax", "M_PI", "t", "x", "p",
    "u", "z", "y", "dx", "comp", "memcpy", "malloc", "free", "calloc", "printf",
}

#: Reserved words and built-ins that a mapped identifier must avoid, per target.
RESERVED: dict[str, frozenset[str]] = {
    "python": frozenset(_PYTHON),
    "matlab": frozenset(_MATLAB),
    "octave": frozenset(_MATLAB),
    "modelica": frozenset(_MODELICA),
    "c": frozenset(_C),
}
#: Longest identifier each target accepts (MATLAB's namelengthmax is 63).
MAX_LENGTH = {"python": 200, "matlab": 63, "octave": 63, "modelica": 200, "c": 200}

_NON_IDENT = re.compile(r"[^A-Za-z0-9_]")


class NameMap:
    """A deterministic map from file names to safe, unique target identifiers.

    Names are mapped in the order they are added; adding the same
    (namespace, name) twice returns the same identifier.

    Parameters
    ----------
    target : str
        A key of :data:`RESERVED`.
    avoid : iterable of str, optional
        Extra identifiers the emitter itself uses.
    prefix : str, optional
        Prepended to every identifier (e.g. a model-name prefix for MATLAB files).
    """

    def __init__(self, target: str, avoid=(), prefix: str = ""):
        self.target = target
        self.reserved = RESERVED[target] | frozenset(avoid)
        self.prefix = prefix
        self._by_key: dict[tuple[str, str], str] = {}
        self._used: set[str] = set()

    def add(self, name: str, namespace: str = "") -> str:
        """Return the identifier for ``name`` in ``namespace``, mapping it on first use."""
        key = (namespace, name)
        found = self._by_key.get(key)
        if found is not None:
            return found
        base = self.prefix + _NON_IDENT.sub("_", name.replace(".", "_"))
        if not base or not (base[0].isalpha()):
            base = "v_" + base
        limit = MAX_LENGTH[self.target]
        base = base[: limit - 6]
        candidate = base
        if self._taken(candidate):
            candidate = base + "_"
            n = 1
            while self._taken(candidate):
                n += 1
                candidate = f"{base}_{n}"
        self._by_key[key] = candidate
        self._used.add(candidate)
        return candidate

    def __getitem__(self, key: tuple[str, str] | str) -> str:
        if isinstance(key, tuple):
            return self._by_key[key]
        return self._by_key[("", key)]

    def _taken(self, ident: str) -> bool:
        folded = ident.lower() if self.target == "c" else ident
        return folded in self.reserved or ident in self.reserved or ident in self._used

    def items(self):
        """Return ((namespace, name), identifier) pairs in insertion order."""
        return self._by_key.items()


def one_line(text: str | None, limit: int = 400) -> str:
    """Return ``text`` as one printable line: control characters and newlines become spaces."""
    if not text:
        return ""
    out = []
    for ch in text:
        cat = unicodedata.category(ch)
        if ch in "\r\n\t\v\f\u2028\u2029\x85" or cat in ("Cc", "Cf", "Zl", "Zp", "Cs", "Co", "Cn"):
            out.append(" ")
        else:
            out.append(ch)
    line = re.sub(r"\s+", " ", "".join(out)).strip()
    return line if len(line) <= limit else line[: limit - 3] + "..."


def comment_text(text: str | None, target: str, limit: int = 400) -> str:
    """Return ``text`` safe to place after a line-comment marker of ``target``.

    The text is made one line, and any sequence that could end or open a
    comment in the target (``*/``, ``/*``, ``%{``, ``%}``, ``#{``) is broken.
    """
    line = one_line(text, limit)
    for seq, repl in (("*/", "* /"), ("/*", "/ *"), ("%{", "% {"), ("%}", "% }"),
                      ("#{", "# {"), ("#}", "# }"), ("??/", "?? /")):
        line = line.replace(seq, repl)
    if target == "c":
        # A trailing backslash would splice the next line into a // comment.
        line = line.replace("\\", "/")
    return line


def modelica_string(text: str | None, limit: int = 400) -> str:
    """Return ``text`` as the body of a Modelica string literal (quotes escaped)."""
    line = one_line(text, limit)
    return line.replace("\\", "\\\\").replace('"', '\\"')


def c_string(text: str | None, limit: int = 400) -> str:
    """Return ``text`` as the body of a C string literal (ASCII, escaped)."""
    line = one_line(text, limit)
    out = []
    for ch in line:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ch == "?":
            out.append("\\?")  # no trigraphs
        elif 32 <= ord(ch) < 127:
            out.append(ch)
        else:
            out.append("?")
    return "".join(out)


def xml_text(text: str | None, limit: int = 2000) -> str:
    """Return ``text`` with characters XML 1.0 cannot hold removed."""
    if not text:
        return ""
    return "".join(
        ch for ch in text[:limit]
        if ch in "\t\n\r" or (0x20 <= ord(ch) <= 0xD7FF) or (0xE000 <= ord(ch) <= 0xFFFD)
        or ord(ch) >= 0x10000
    )
