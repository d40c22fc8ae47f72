"""Shared builder of the MATLAB and Octave targets: a directory of function files.

Both dialects emit the same entry points (``<name>_simulate``, ``_rhs``,
``_params``, ``_outputs``, ``_inputs``, ``_bonds``, ``_jacobian``,
``_initial``, ``_nominal``, ``_breakpoints``, ``_ss`` when linear,
``_algebraics``/``_residual`` for a DAE, and ``Contents.m``) from the plan
(:mod:`converters.plan`).  :class:`MFiles` builds them; a dialect class says
how blocks end, how comments start, how a table is searched and how one
piece between breakpoints is integrated: :class:`MatlabFiles` (syntax MATLAB
accepts; ode45, ode15s when stiff or large) and :class:`OctaveFiles`
(Octave's block terminators; lsode, ode15s when large).

Every function body is lowered to statements
(:mod:`converters.printing.statements`): parameter-only subexpressions are
computed once by ``_params`` into ``p.bg_c``, conditionals become ``if``
blocks that evaluate only the branch that holds, common subexpressions are
computed once, and no user function is called inside an expression.
"""

from __future__ import annotations

from typing import Any

import sympy

from converters import __version__
from converters.analysis.lookup import LOOKUPS, Interp
from converters.analysis.model import SPARSE_STATES, TIME
from converters.core.deep import run_deep
from converters.emitters.header import generated_header
from converters.plan import STIFF_RATIO, csv_header
from converters.plan import algebraic as newton
from converters.plan.job import EmitJob
from converters.printing.naming import NameMap, comment_text
from converters.printing.octave import NAMING, BgMatlabPrinter, BgOctavePrinter
from converters.printing.statements import lower

#: Local names the generated functions use; model identifiers must avoid them.
LOCALS = (
    "given",
    "tt",
    "xs",
    "ys",
    "x0",
    "n",
    "cuts",
    "k",
    "a",
    "b",
    "mask",
    "te",
    "d",
    "lo",
    "hi",
    "f",
    "jf",
    "uf",
    "tspan",
    "keep",
    "xk",
    "fid",
    "fmt",
    "opts",
    "method",
    "J",
    "ev",
    "A",
    "B",
    "C",
    "D",
    "sys",
    "G",
    "dx",
    "y",
    "u",
    "z",
    "zlast",
    "g",
    "Gz",
    "dz",
    "it",
    "starts",
    "s",
    "header",
    "csvpath",
    "istate",
    "msg",
    "w",
    "per",
    "t0",
    "t1",
    "npts",
    "rtol",
    "atol",
    "names",
    "unknown",
    "fields",
    "fx",
    "fz",
    "gx",
    "gz",
    "bg_field",
    "bg_periodic",
    "zz",
    "bg_if",
    "NaN",
    "bg_c",
    "bg_u",
    "bg_k",
    "bg_inputs",
    "bg_fix_columns",
    "bg_expand",
    "bg_knots",
    "bg_v",
    "inputs",
    "bonds",
    "nominal",
    "lam",
    "norm0",
    "trial",
    "gtrial",
    "Gtrial",
    "half",
    "ok",
    "nz",
    "Bm",
    "span",
    "mid",
    "default",
    "name",
    "out",
    "width",
    "period",
    "ny",
    "control",
    "isoctave",
    "OCTAVE_VERSION",
    "pkg",
    "warning",
    "odeget",
    "strcmp",
    "repmat",
    "unique",
    "sort",
    "isfield",
    "fieldnames",
    "setdiff",
    "ismember",
    "full",
    "issparse",
    "eig",
    "real",
    "isfinite",
    "norm",
    "sprintf",
    "strjoin",
    "num2str",
    "rmfield",
    "nnz",
    "ceil",
    "char",
    "numel",
    "iscell",
    "class",
    "isstruct",
    "stiff",
    "o",
    "true",
    "size",
    "lsode_options",
    "err",
    "ode23s",
    "near",
    "xr",
    "native2unicode",
    "uint8",
    "ode45",
    "ode15s",
    "odeset",
    "linspace",
    "fprintf",
    "fopen",
    "fclose",
    "lookup",
    "find",
    "isa",
    "function_handle",
    "column",
    "step",
    "h",
    "f0",
    "trialf",
    "j",
    "bad",
    "vals",
    "nargout",
)

_SUFFIXES = (
    "simulate",
    "rhs",
    "params",
    "outputs",
    "inputs",
    "bonds",
    "jacobian",
    "initial",
    "nominal",
    "breakpoints",
    "ss",
    "algebraics",
    "residual",
)


def mstring(text: str) -> str:
    """Return a MATLAB/Octave expression whose value is the char array ``text``.

    Printable ASCII goes in a single-quoted literal (quotes doubled); ASCII
    control characters become ``char(N)``; other characters are decoded from
    their UTF-8 bytes with ``native2unicode`` (right in MATLAB's UTF-16 chars
    and in Octave's UTF-8 ones).  No file content can end the literal.
    """
    parts: list[str] = []
    run = ""
    wide: list[int] = []

    def flush():
        nonlocal run
        if run:
            parts.append(f"'{run}'")
            run = ""
        if wide:
            parts.append(f"native2unicode(uint8([{' '.join(map(str, wide))}]), 'UTF-8')")
            wide.clear()

    for ch in text:
        if 32 <= ord(ch) < 127:
            if wide:
                flush()
            run += "''" if ch == "'" else ch
        elif ord(ch) < 128:
            flush()
            parts.append(f"char({ord(ch)})")
        else:
            if run:
                flush()
            wide.extend(ch.encode("utf-8", "replace"))
    flush()
    if not parts:
        parts.append("''")
    return parts[0] if len(parts) == 1 else "[" + " ".join(parts) + "]"


def _numbers(values, per_line: int = 8) -> list[str]:
    """Lines of a column vector's entries (inside brackets a new line is a new row too)."""
    items = [repr(float(v)) for v in values]
    return ["; ".join(items[k : k + per_line]) for k in range(0, len(items), per_line)]


class MFiles:
    """Build the function files of one model; a dialect subclass fills in the hooks."""

    dialect = ""
    tool = ""
    comment_mark = "%"
    printer_class = BgMatlabPrinter

    def __init__(self, job: EmitJob):
        model = self.m = job.model
        self.src = job.source
        plan = self.s = job.plan
        base = NameMap(NAMING).add(model.name)[:40]
        self.base = base
        self.fn = {k: f"{base}_{k}" for k in _SUFFIXES}
        self.table_ids = {data: f"bgtab{k + 1}" for k, data in enumerate(plan.tables)}
        table_fields = [f"{t}_{part}" for t in self.table_ids.values() for part in "xys"]
        _, ids = job.identifiers(
            NAMING, avoid=LOCALS + tuple(self.fn.values()) + tuple(table_fields)
        )
        self.ids: dict[sympy.Symbol, str] = {TIME: "t", **ids}
        self.uinfo = {i.symbol: i for i in model.inputs}
        self.moving = {TIME, *plan.x, *plan.u, *plan.z}
        self.constants: dict[sympy.Basic, int] = {}
        self.temps = 0

    # -- dialect hooks ----------------------------------------------------
    def end(self, kind: str) -> str:
        """Return the terminator of a block (``function``, ``if``, ``for``, ``while``, ``try``)."""
        return "end"

    def search(self, table: str, arg: str) -> str:
        """Return the index k of the segment x(k) <= arg < x(k+1) (0 below, n above)."""
        raise NotImplementedError

    def integrate(self) -> list[str]:
        """Return the lines that integrate one piece [a, b] into xk (states at te)."""
        raise NotImplementedError

    def method_choice(self) -> list[str]:
        """Return the lines that choose the solver before the loop over the pieces."""
        return []

    def title(self) -> str:
        raise NotImplementedError

    # -- printing -----------------------------------------------------------
    def printer(self):
        pr = self.printer_class(self.ids)
        pr.tables = {d: f"{t}" for d, t in self.table_ids.items()}
        return pr

    def comment(self, text: str | None) -> str:
        return f"{self.comment_mark} {comment_text(text, self.dialect)}".rstrip()

    def header(self, fname: str, summary: str) -> list[str]:
        # The first comment line is the function's H1 line, which help and lookfor show.
        return [f"{self.comment_mark} {fname.upper()} {summary}"] + [
            f"{self.comment_mark} {line}"
            for line in generated_header(self.m, self.src, self.dialect)
        ]

    def constant_index(self, node) -> int:
        """Return the position of a parameter-only subexpression in ``p.bg_c`` (1-based)."""
        if node not in self.constants:
            self.constants[node] = len(self.constants) + 1
        return self.constants[node]

    def body(
        self,
        assignments: list[tuple[str, sympy.Basic]],
        *,
        z: bool,
        hoist: bool = True,
        names: dict | None = None,
    ) -> list[str]:
        """Statements that bind what the expressions use, then assign each of them.

        ``assignments`` are (target, expression) pairs; ``hoist`` moves the
        parameter-only subexpressions into ``p.bg_c`` (off in ``_params``,
        which computes them); ``names`` maps further symbols that change during
        a run to their text (the bond values' slots).
        """
        exprs = [e for _, e in assignments]
        names = names or {}
        low = lower(
            exprs,
            (self.moving if hoist else {TIME}) | set(names),
            statements=LOOKUPS,
            constants=hoist,
        )
        pr = self.printer()
        pr.names = {**pr.names, **names} if names else pr.names
        for node in low.constants:
            pr.shared[node] = f"bg_c({self.constant_index(node)})"
        for node, (constant, rest) in low.regroups.items():
            held = sympy.Dummy()
            pr.shared[held] = pr.shared[constant]
            pr.regroup[node] = node.func(*rest, held)
        # In _params (no hoisting) the parameters are its own local variables already.
        used = low.symbols if hoist else low.symbols - set(self.s.p)
        lines = self.unpack(used, z=z)
        if low.constants:
            lines.append("bg_c = p.bg_c;")
        looked_up = {node.args[0] for node in low.temps if isinstance(node, LOOKUPS)}
        for data in sorted(looked_up, key=lambda d: self.table_ids[d]):
            t = self.table_ids[data]
            lines += [f"{t}_{part} = p.{t}_{part};" for part in "xys"]
        lines += [ln for node in low.temps for ln in self.temp(pr, node)]
        for target, e in assignments:
            lines.append(f"{target} = {pr.print_expr(e)};")
        return lines

    def temp(self, pr, node) -> list[str]:
        """The statements that define the temporary of ``node`` (and add it to the printer)."""
        self.temps += 1
        name = f"bg_{self.temps}"
        if isinstance(node, sympy.Piecewise):
            lines = []
            for k, piece in enumerate(node.args):
                value = f"  {name} = {pr.print_expr(piece.expr)};"
                if piece.cond == sympy.true:
                    lines += (["else"] if k else []) + [value]
                    break
                head = "if" if k == 0 else "elseif"
                lines += [f"{head} {pr.print_expr(piece.cond)}", value]
            else:
                lines += ["else", f"  {name} = NaN;"]
            lines.append(self.end("if"))
            if len(node.args) == 1 and node.args[0].cond == sympy.true:
                lines = [f"{name} = {pr.print_expr(node.args[0].expr)};"]
        elif isinstance(node, LOOKUPS):
            data, arg = node.args
            t = self.table_ids[data]
            n = len(data.x)
            lines = [f"bg_u = {pr.print_expr(arg)};", f"bg_k = {self.search(t, 'bg_u')};"]
            if isinstance(node, Interp):
                lines += [
                    "if bg_k < 1",
                    f"  {name} = {t}_y(1);",
                    f"elseif bg_k >= {n}",
                    f"  {name} = {t}_y({n});",
                    "else",
                    f"  {name} = {t}_y(bg_k) + {t}_s(bg_k) * (bg_u - {t}_x(bg_k));",
                    self.end("if"),
                ]
            else:
                lines += [
                    f"if bg_k < 1 || bg_k >= {n}",
                    f"  {name} = 0;",
                    "else",
                    f"  {name} = {t}_s(bg_k);",
                    self.end("if"),
                ]
        else:
            lines = [f"{name} = {pr.print_expr(node)};"]
        pr.shared[node] = name
        return lines

    def unpack(self, used: set, *, z: bool) -> list[str]:
        s = self.s
        # From the vector p.bg_v: a field of a large struct costs ~15 times an index.
        lines = [f"{self.ids[q]} = bg_v({k + 1});" for k, q in enumerate(s.p) if q in used]
        if lines:
            lines.insert(0, "bg_v = p.bg_v;")
        lines += [f"{self.ids[v]} = x({k + 1});" for k, v in enumerate(s.x) if v in used]
        lines += [f"{self.ids[v]} = u({k + 1});" for k, v in enumerate(s.u) if v in used]
        if z and s.z and (used & set(s.z)):
            lines.append(f"z = {self.fn['algebraics']}(t, x, p, u);")
            lines += [f"{self.ids[v]} = z({k + 1});" for k, v in enumerate(s.z)]
        return lines

    def function(self, key, sig, summary, body, extra=()) -> tuple[str, str]:
        name = self.fn[key]
        lines = self.header(name, summary) + [f"function {sig.format(name=name)}"]
        lines += ["  " + ln if ln else "" for ln in body]
        lines += [self.end("function")]
        for sub in extra:
            lines += [""] + list(sub)
        if any("bg_if(" in ln for ln in lines):  # a conditional the lowering left inline
            lines += [
                "",
                "function v = bg_if(c, a, b)",
                "  if c",
                "    v = a;",
                "  else",
                "    v = b;",
                "  " + self.end("if"),
                self.end("function"),
            ]
        return f"{name}.m", "\n".join(lines) + "\n"

    def defaults(self, p: int | None = None, u: int | None = None) -> list[str]:
        """Lines filling in p (argument number ``p``) and u (number ``u``) when omitted."""
        out = []
        if p is not None:
            out += [f"if nargin < {p}", f"  p = {self.fn['params']}();", self.end("if")]
        if u is not None:
            out += [f"if nargin < {u}", f"  u = {self.fn['inputs']}(t, p);", self.end("if")]
        return out

    def vector(self, name: str, exprs, *, z: bool) -> list[str]:
        assignments = [(f"{name}({k + 1})", e) for k, e in enumerate(exprs)]
        return [f"{name} = zeros({len(exprs)}, 1);"] + self.body(assignments, z=z)

    # -- files ----------------------------------------------------------------
    def build(self) -> dict[str, str]:
        files = dict(
            [
                self.initial(),
                self.inputs(),
                self.rhs(),
                self.outputs(),
                self.bonds(),
                self.jacobian(),
                self.breakpoints(),
                self.simulate(),
                self.nominal(),
            ]
        )
        if self.s.z:
            files.update([self.algebraics(), self.residual()])
        if self.s.linear:
            files.update([self.ss()])
        files.update([self.params()])  # last: it computes the constants the others use
        files["Contents.m"] = self.contents(sorted(files))
        return dict(sorted(files.items()))

    def params(self):
        body = [
            "if nargin < 1",
            "  given = struct();",
            self.end("if"),
            "unknown = setdiff(fieldnames(given), {",
        ]
        body += [f"  '{self.ids[q.symbol]}'" for q in self.m.parameters]
        body += [
            "});",
            "if ~isempty(unknown)",
            "  error('bgconvert:params', 'unknown parameter field: %s', unknown{1});",
            self.end("if"),
            "p = struct();",
        ]
        for q in self.m.parameters:
            ident = self.ids[q.symbol]
            note = " ".join(
                x
                for x in (
                    q.name,
                    f"[{q.unit}]" if q.unit else "",
                    "" if q.is_literal else "(dependent)",
                    q.description or "",
                )
                if x
            )
            body.append(self.comment(note))
            if q.is_literal:
                body.append(f"{ident} = bg_field(given, '{ident}', {float(q.value)!r});")
            else:
                body += [f"if isfield(given, '{ident}')", f"  {ident} = given.{ident};", "else"]
                body += ["  " + ln for ln in self.body([(ident, q.expr)], z=False, hoist=False)]
                body += [self.end("if")]
            body.append(f"p.{ident} = {ident};")
        idents = "; ".join(self.ids[q.symbol] for q in self.m.parameters)
        body += [
            self.comment("The values as one vector, which the other functions index."),
            f"p.bg_v = [{idents}];",
        ]
        for data, t in self.table_ids.items():
            body.append(self.comment(f"table {data.table_name}: points and slopes"))
            for part, values in (("x", data.x), ("y", data.y), ("s", data.slopes or (0.0,))):
                body += [f"p.{t}_{part} = [", *("  " + row for row in _numbers(values)), "];"]
        if self.constants:
            body.append(self.comment("Parameter-only subexpressions, computed once."))
            order = sorted(self.constants, key=lambda c: self.constants[c])
            body.append(f"bg_c = zeros({len(order)}, 1);")
            body += self.body(
                [(f"bg_c({self.constants[node]})", node) for node in order], z=False, hoist=False
            )
            body.append("p.bg_c = bg_c;")
        sub = [
            "function v = bg_field(s, name, default)",
            "  if isfield(s, name)",
            "    v = s.(name);",
            "  else",
            "    v = default;",
            "  " + self.end("if"),
            self.end("function"),
        ]
        name = self.fn["params"]
        lines = self.header(
            name, "Parameter struct; fields of GIVEN override, dependent ones are recomputed."
        )
        lines += [f"function p = {name}(given)"] + ["  " + ln if ln else "" for ln in body]
        lines += [self.end("function"), ""] + sub
        return f"{name}.m", "\n".join(lines) + "\n"

    def nominal(self):
        body = ["v = [", *("  " + row for row in _numbers(self.s.nominal)), "];", "v = v(:);"]
        return self.function(
            "nominal",
            "v = {name}()",
            "Nominal magnitude of every state: the absolute tolerances are atol times these.",
            body,
        )

    def initial(self):
        init = [st.initial for st in self.m.states]
        body = self.defaults(p=1) + self.vector("x0", init, z=False)
        return self.function(
            "initial", "x0 = {name}(p)", "Initial state vector (order: see Contents.m).", body
        )

    def inputs(self):
        vals = [i.value for i in self.m.inputs]
        body = self.defaults(p=2) + self.vector("u", vals, z=False)
        return self.function(
            "inputs",
            "u = {name}(t, p)",
            "Input values at time T (the test signal of a free input).",
            body,
        )

    def rhs(self):
        f = list(self.m.derivatives)
        body = self.defaults(p=3, u=4) + self.vector("dx", f, z=True)
        return self.function("rhs", "dx = {name}(t, x, p, u)", "State derivatives dx/dt.", body)

    def outputs(self):
        y = [o.expr for o in self.m.outputs]
        body = self.defaults(p=3, u=4) + self.vector("y", y, z=True)
        return self.function("outputs", "y = {name}(t, x, p, u)", "Outputs at time T.", body)

    def bonds(self):
        rec = self.s.bonds
        # Each value after the ones it names (a junction's sum holds its neighbours' values).
        body = (
            self.defaults(p=3, u=4)
            + [f"y = zeros({len(rec.names)}, 1);"]
            + self.body(
                [(f"y({k + 1})", v) for k, v in rec.steps],
                z=True,
                names=rec.symbols(lambda k: f"y({k + 1})"),
            )
        )
        return self.function(
            "bonds",
            "y = {name}(t, x, p, u)",
            "Effort and flow of every bond (order: see Contents.m).",
            body,
        )

    def dense(self, name, entries, shape) -> tuple[list[str], list[tuple[str, sympy.Basic]]]:
        return (
            [f"{name} = zeros({shape[0]}, {shape[1]});"],
            [(f"{name}({i + 1}, {j + 1})", e) for i, j, e in entries],
        )

    def sparse(self, name, entries, shape) -> tuple[list[str], list[tuple[str, sympy.Basic]]]:
        """A sparse matrix: its values in a vector, then one call of sparse()."""
        vals = f"{name}_v"
        head = [f"{vals} = zeros({len(entries)}, 1);"]
        assign = [(f"{vals}({k + 1})", e) for k, (_, _, e) in enumerate(entries)]
        tail = [
            f"{name} = sparse([",
            *(str(i + 1) for i, _, _ in entries),
            "], [",
            *(str(j + 1) for _, j, _ in entries),
            f"], {vals}, {shape[0]}, {shape[1]});",
        ]
        return head + ["%%TAIL%%"] + tail, assign

    def matrices(self, specs, *, z: bool, also: list | None = None) -> list[str]:
        """Lines building several matrices (name, entries, shape, sparse) in one lowering,
        with the (target, expression) assignments ``also`` before them in it."""
        heads, tails, assignments = [], [], list(also or [])
        for name, entries, shape, sparse in specs:
            lines, assign = (self.sparse if sparse else self.dense)(name, entries, shape)
            if "%%TAIL%%" in lines:
                k = lines.index("%%TAIL%%")
                heads += lines[:k]
                tails += lines[k + 1 :]
            else:
                heads += lines
            assignments += assign
        return heads + self.body(assignments, z=z) + tails

    def jacobian(self):
        s = self.s
        n = s.n
        fix = (
            f"J = bg_fix_columns(J, @(xx) {self.fn['rhs']}(t, xx, p, u), x, "
            f"{self.fn['nominal']}());"
        )
        if s.linear:
            body = self.defaults(p=3) + [f"J = {self.fn['ss']}(p);"]
            extra = []
        elif s.z:
            nz = len(s.z)
            body = self.defaults(p=3, u=4) + self.matrices(
                [
                    ("fx", s.fx, (n, n), False),
                    ("fz", s.fz, (n, nz), False),
                    ("gx", s.gx, (nz, n), False),
                    ("gz", s.gz, (nz, nz), False),
                ],
                z=True,
            )
            body += [
                self.comment("Reduced ODE: dz/dx = -gz \\ gx (implicit function theorem)."),
                "J = fx - fz * (gz \\ gx);",
                fix,
            ]
            extra = [self.fix_columns_function()]
        else:
            body = (
                self.defaults(p=3, u=4)
                + self.matrices([("J", s.fx, (n, n), s.large)], z=False)
                + [fix]
            )
            extra = [self.fix_columns_function()]
        return self.function(
            "jacobian",
            "J = {name}(t, x, p, u)",
            "Analytic Jacobian d(rhs)/dx (sparse when large); non-finite columns differenced.",
            body,
            extra,
        )

    def fix_columns_function(self) -> list[str]:
        e = self.end
        return [
            "function J = bg_fix_columns(J, f, x, nominal)",
            "  "
            + self.comment(
                "At a law's singular point (sqrt, abs, a fractional power at 0) the analytic"
            ),
            "  "
            + self.comment("derivative is not finite: that column becomes a one-sided difference."),
            "  bad = find(~all(isfinite(J), 1));",
            "  if isempty(bad)",
            "    return;",
            "  " + e("if"),
            "  f0 = f(x);",
            "  for j = bad",
            "    column = zeros(size(J, 1), 1);",
            "    h = 2^-26 * max(abs(x(j)), nominal(j));",
            "    for step = [h, -h]",
            "      xs = x;",
            "      xs(j) = xs(j) + step;",
            "      trialf = (f(xs) - f0) / step;",
            "      if all(isfinite(trialf))",
            "        column = trialf;",
            "        break;",
            "      " + e("if"),
            "    " + e("for"),
            "    J(:, j) = column;",
            "  " + e("for"),
            e("function"),
        ]

    def ss(self):
        s = self.s
        n, nu, ny = s.n, len(s.u), len(self.m.outputs)
        body = self.defaults(p=1) + self.matrices(
            [
                (name, entries, shape, s.large)
                for name, entries, shape in (
                    ("A", s.a, (n, n)),
                    ("B", s.b, (n, nu)),
                    ("C", s.c, (ny, n)),
                    ("D", s.d, (ny, nu)),
                )
            ],
            z=False,
        )
        body += ["sys = [];", "G = [];", "if nargout > 4"] + self.control() + [self.end("if")]
        return self.function(
            "ss",
            "[A, B, C, D, sys, G] = {name}(p)",
            "State-space matrices (sparse when large); SYS = ss(...), G = tf(SYS) if available.",
            body,
        )

    def control(self) -> list[str]:
        raise NotImplementedError

    def algebraics(self):
        alg = self.s.algebraic
        e = self.end
        body = self.defaults(p=3, u=4) + [
            "persistent zlast",
            self.comment("Warm start from the last converged solution, then from the guess."),
        ]
        body += self.vector("zz", alg.guesses, z=False)
        failure = mstring(alg.failure())
        body += [
            "if isempty(zlast)",
            "  starts = {zz};",
            "else",
            "  starts = {zlast, zz};",
            e("if"),
            "for k = 1:numel(starts)",
            "  z = starts{k};",
            f"  [g, Gz] = {self.fn['residual']}(t, x, z, p, u);",
            f"  for it = 1:{newton.MAX_ITERATIONS}",
            "    dz = -(Gz \\ g);",
            "    norm0 = max(abs(g));",
            "    lam = 1;",
            f"    for half = 1:{newton.BACKTRACK}",
            "      trial = z + lam * dz;",
            f"      [gtrial, Gtrial] = {self.fn['residual']}(t, x, trial, p, u);",
            "      if max(abs(gtrial)) < norm0",
            "        break;",
            "      " + e("if"),
            "      lam = lam / 2;",
            "    " + e("for"),
            "    z = trial;",
            "    g = gtrial;",
            "    Gz = Gtrial;",
            "    if ~all(isfinite(z))",
            "      break;",
            "    " + e("if"),
            f"    if all(abs(lam * dz) <= {newton.STEP_TOL!r} * (1 + abs(z))) || ~any(g)",
            "      zlast = z;",
            "      return;",
            "    " + e("if"),
            "  " + e("for"),
            e("for"),
            f"error('bgconvert:newton', '%s', [{failure} sprintf('%.17g', t)]);",
        ]
        return self.function(
            "algebraics",
            "z = {name}(t, x, p, u)",
            "Algebraic unknowns by Newton iteration (no toolbox needed).",
            body,
        )

    def residual(self):
        s = self.s
        nz = len(s.z)
        body = self.defaults(p=4, u=5)
        body += [f"{self.ids[v]} = z({k + 1});" for k, v in enumerate(s.z)]
        assign = [(f"g({k + 1})", r) for k, r in enumerate(s.algebraic.residuals)]
        # Sparse when large, as the rates' Jacobian: a loop of 8,000 unknowns (a ladder of
        # 2,000 R) is a 512 MB dense matrix, factored at every Newton step.
        body += [f"g = zeros({nz}, 1);"]
        body += self.matrices([("Gz", s.gz, (nz, nz), nz > SPARSE_STATES)], z=False, also=assign)
        body += [
            f"Gz = bg_fix_columns(Gz, @(zz) {self.fn['residual']}(t, x, zz, p, u), z, "
            f"ones({nz}, 1));"
        ]
        return self.function(
            "residual",
            "[g, Gz] = {name}(t, x, z, p, u)",
            "Algebraic residuals and their Jacobian dg/dz.",
            body,
            [self.fix_columns_function()],
        )

    def breakpoints(self):
        events = self.s.events
        assign = []
        at, periodic, knots = [], [], []
        for k, ev in enumerate(events):
            assign.append((f"ev({k + 1}, 1)", ev.time))
            if ev.kind == "at":
                at.append(k + 1)
            elif ev.kind == "periodic":
                assign.append((f"ev({k + 1}, 2)", ev.period))
                periodic.append(k + 1)
            else:
                assign.append((f"ev({k + 1}, 2)", ev.scale))
                assert ev.table is not None, "a knots event has its table"
                knots.append((k + 1, self.table_ids[ev.table]))
        body = self.defaults(p=1) + [f"ev = zeros({len(events)}, 2);"]
        body += self.body(assign, z=False) + ["b = zeros(0, 1);"]
        if at:
            body.append(f"b = [b; ev([{' '.join(map(str, at))}], 1)];")
        for k in periodic:
            body.append(f"b = [b; bg_periodic(ev({k}, 1), ev({k}, 2), t0, t1)];")
        for k, t in knots:
            body.append(f"b = [b; (p.{t}_x(:) - ev({k}, 1)) / ev({k}, 2)];")
        body += [
            "b = unique(b(b > t0 & b < t1));",
            "b = b(:);",
            self.comment("Instants within round-off of the one before are the same instant."),
            "if numel(b) > 1",
            "  b = b([true; diff(b) > 1e-12 * max(1, abs(b(2:end)))]);",
            self.end("if"),
            "if numel(b) > 1000000",
            "  error('bgconvert:events', 'more than 1000000 breakpoints between %g and "
            "%g', t0, t1);",
            self.end("if"),
        ]
        e = self.end
        sub = [
            "function b = bg_periodic(start, period, t0, t1)",
            "  " + self.comment("start + k*period for every integer k, inside [t0, t1]."),
            "  if ~(period > 0 && isfinite(period))",
            "    error('bgconvert:events', 'a period of %g must be a positive number', period);",
            f"  {e('if')}",
            "  if (t1 - t0) / period > 1000000",
            "    error('bgconvert:events', 'a period of %g gives more than 1000000 "
            "breakpoints', period);",
            f"  {e('if')}",
            "  k = (floor((t0 - start) / period):ceil((t1 - start) / period)).';",
            "  b = start + k * period;",
            e("function"),
        ]
        return self.function(
            "breakpoints",
            "b = {name}(p, t0, t1)",
            "Sorted instants in (T0, T1) where an input or law jumps.",
            body,
            [sub],
        )

    # -- simulate, in pieces --------------------------------------------------
    def simulate(self):
        fn, e = self.fn, self.end
        body = (
            self.sim_arguments()
            + self.sim_setup()
            + self.method_choice()
            + [
                f"cuts = [t0; {fn['breakpoints']}(p, t0, t1); t1];",
                "xs = zeros(npts, n);",
                "xs(tt <= t0, :) = repmat(x0.', nnz(tt <= t0), 1);",
                "for k = 1:numel(cuts) - 1",
                "  a = cuts(k);",
                "  b = cuts(k + 1);",
                "  if ~(b > a) || n == 0",
                "    continue;",
                "  " + e("if"),
                "  mask = tt > a & tt <= b;",
                "  te = tt(mask);",
                "  if isempty(te) || te(end) ~= b",
                "    te = [te; b];",
                "  " + e("if"),
                "  "
                + self.comment(
                    "Inside [a, b] the solver sees the value that holds inside the piece."
                ),
                "  d = min(1e-9 * max([1, abs(a), abs(b)]), (b - a) / 4);",
                "  lo = a + d;",
                "  hi = b - d;",
                *("  " + ln for ln in self.piece_functions()),
                *("  " + ln for ln in self.integrate()),
                "  xs(mask, :) = xk(1:nnz(mask), :);",
                "  x0 = xk(end, :).';",
                e("for"),
            ]
            + self.sim_results()
        )
        return self.function(
            "simulate",
            "[tt, xs, ys] = {name}(csvpath, p, inputs, bonds)",
            "Simulate the experiment; outputs at TT in YS (with BONDS, every bond's effort and "
            "flow after them); CSV to CSVPATH, or to the screen when no output is taken.",
            body,
            [self.inputs_function()],
        )

    def sim_arguments(self) -> list[str]:
        e = self.end
        return [
            "if nargin < 1",
            "  csvpath = '';",
            e("if"),
            "if nargin < 2 || isempty(p)",
            f"  p = {self.fn['params']}();",
            e("if"),
            "if nargin < 3 || isempty(inputs)",
            "  inputs = struct();",
            e("if"),
            "if nargin < 4",
            "  bonds = false;",
            e("if"),
        ]

    def sim_setup(self) -> list[str]:
        exp, fn, s = self.m.experiment, self.fn, self.s
        names = " ".join(f"'{self.ids[u]}'" for u in s.u)
        lines = [
            f"t0 = {float(exp.start)!r};",
            f"t1 = {float(exp.stop)!r};",
            f"npts = {int(exp.points)};",
            f"rtol = {float(exp.rtol)!r};",
            self.comment("The experiment's atol is relative to each state's nominal magnitude."),
            f"atol = {float(exp.atol)!r} * {fn['nominal']}();",
            self.comment(
                "The grid as numpy.linspace builds it, so every target samples the same instants."
            ),
            "tt = t0 + (0:npts - 1).' * ((t1 - t0) / max(npts - 1, 1));",
            "tt(end) = t1;",
            f"x0 = {fn['initial']}(p);",
            "n = numel(x0);",
            self.comment(
                "Inputs: a field of INPUTS (a function of t, or a number) replaces "
                "that input's time course."
            ),
            f"names = {{{names}}};",
            "unknown = setdiff(fieldnames(inputs), names);",
            "if ~isempty(unknown)",
            "  error('bgconvert:inputs', 'unknown input field: %s', unknown{1});",
            self.end("if"),
            "if isempty(fieldnames(inputs))",
            f"  uf = @(t) {fn['inputs']}(t, p);",
            "  given = false;",
            "else",
            "  uf = @(t) bg_inputs(t, p, inputs, names);",
            "  given = true;",
            self.end("if"),
        ]
        if s.linear:
            lines += [
                f"[A, Bm] = {fn['ss']}(p);",
                "f = @(t, x) A * x + Bm * uf(t);",
                "jf = @(t, x) A;",
            ]
        else:
            lines += [
                f"f = @(t, x) {fn['rhs']}(t, x, p, uf(t));",
                f"jf = @(t, x) {fn['jacobian']}(t, x, p, uf(t));",
            ]
        return lines

    def piece_functions(self) -> list[str]:
        """``fk`` and ``jk``: the rates and their Jacobian that the solver calls inside a piece,
        at the time clamped into it.  Without given inputs each is one anonymous function
        around the generated one (which computes the inputs itself), not three nested ones:
        Octave pays for every call of an anonymous function at every evaluation."""
        return self.clamped_handles("fk", "jk", "t, x")

    def clamped_handles(self, rates: str, jacobian: str, arguments: str) -> list[str]:
        """Define ``rates`` and ``jacobian`` as functions of ``arguments`` ("t, x" or "x, t")."""
        fn, e = self.fn, self.end
        clamped = "min(max(t, lo), hi)"
        if self.s.linear:
            direct = [
                f"  {rates} = @({arguments}) A * x + Bm * {fn['inputs']}({clamped}, p);",
                f"  {jacobian} = @({arguments}) A;",
            ]
        else:
            direct = [
                f"  {rates} = @({arguments}) {fn['rhs']}({clamped}, x, p);",
                f"  {jacobian} = @({arguments}) {fn['jacobian']}({clamped}, x, p);",
            ]
        return [
            "if given",
            f"  {rates} = @({arguments}) f({clamped}, x);",
            f"  {jacobian} = @({arguments}) jf({clamped}, x);",
            "else",
            *direct,
            e("if"),
        ]

    def sim_results(self) -> list[str]:
        fn, e = self.fn, self.end
        ny = len(self.m.outputs)
        bonds = list(self.s.bonds.names)
        header = csv_header(self.m)
        extra = csv_header(self.m, tuple(bonds))[len(header) :]
        return [
            f"ys = zeros(npts, {ny} + bonds * {len(bonds)});",
            "for k = 1:npts",
            "  u = uf(tt(k));",
            f"  y = {fn['outputs']}(tt(k), xs(k, :).', p, u);",
            "  if bonds",
            f"    y = [y; {fn['bonds']}(tt(k), xs(k, :).', p, u)];",
            "  " + e("if"),
            "  ys(k, :) = y.';",
            e("for"),
            self.comment("The trajectory goes to the screen only when no output is taken."),
            "if isempty(csvpath) && nargout > 0",
            "  return;",
            e("if"),
            f"header = {mstring(header)};",
            "if bonds",
            f"  header = [header {mstring(extra)}];",
            e("if"),
            "if isempty(csvpath)",
            "  fid = 1;",
            "else",
            "  fid = fopen(csvpath, 'w', 'n', 'UTF-8');",
            "  if fid < 0",
            "    error('bgconvert:csv', 'cannot open %s for writing', csvpath);",
            "  " + e("if"),
            e("if"),
            "fprintf(fid, '%s\\n', header);",
            "fmt = [repmat('%.17g,', 1, size(ys, 2)), '%.17g\\n'];",
            "fprintf(fid, fmt, [tt, ys].');",
            "if fid ~= 1",
            "  fclose(fid);",
            e("if"),
        ]

    def inputs_function(self) -> list[str]:
        e = self.end
        return [
            "function u = bg_inputs(t, p, given, names)",
            f"  u = {self.fn['inputs']}(t, p);",
            "  fields = fieldnames(given);",
            "  for k = 1:numel(fields)",
            "    j = find(strcmp(names, fields{k}));",
            "    v = given.(fields{k});",
            "    if isa(v, 'function_handle')",
            "      u(j) = v(t);",
            "    else",
            "      u(j) = v;",
            "    " + e("if"),
            "  " + e("for"),
            e("function"),
        ]

    def contents(self, files) -> str:
        c = self.comment_mark
        lines = [
            f"{c} {comment_text(self.m.name, self.dialect)} - bond-graph model for "
            f"{self.title()}, generated by bgconvert {__version__}",
            self.comment(
                f"Description: {comment_text(self.m.description, self.dialect) or '(none)'}"
            ),
            self.comment(
                f"Generated from {self.src}; regenerate with: "
                f"bgconvert {self.src} --to {self.dialect}"
            ),
            f"{c}",
            f"{c} Functions:",
        ]
        for f in files:
            lines.append(f"{c}   {f[:-2]}")
        lines += [
            f"{c}",
            self.comment(
                f"Usage: [tt, xs, ys] = {self.fn['simulate']}('', p, inputs, bonds): p from "
                f"{self.fn['params']}(struct(...)),"
            ),
            self.comment(
                "inputs a struct of functions of t by input identifier, bonds true to record "
                "every bond."
            ),
        ]
        bonds = [(f"e{b.id}, f{b.id}", None) for b in self.s.bonds.bonds]
        groups: tuple[tuple[str, tuple[Any, ...]], ...] = (
            ("States", self.m.states),
            ("Inputs", self.m.inputs),
            ("Outputs", self.m.outputs),
            ("Algebraic unknowns", self.m.algebraics),
            ("Parameters", self.m.parameters),
        )
        for label, items in groups:
            if not items:
                continue
            lines += [f"{c}", f"{c} {label} (identifier <- name in the source file):"]
            for k, it in enumerate(items):
                ident = self.ids.get(getattr(it, "symbol", None), "")
                free = " (free input)" if getattr(it, "external", False) else ""
                lines.append(self.comment(f"  {k + 1}: {ident} <- {it.name}{free}"))
        if bonds:
            lines += [f"{c}", f"{c} Bonds recorded with bonds = true (effort, flow):"]
            lines += [self.comment(f"  {k + 1}: {text}") for k, (text, _) in enumerate(bonds)]
        return "\n".join(lines) + "\n"


class MatlabFiles(MFiles):
    """The MATLAB dialect: ``end`` blocks, ``%`` comments, ode45 or ode15s."""

    dialect = "matlab"
    comment_mark = "%"
    printer_class = BgMatlabPrinter

    def title(self) -> str:
        return "MATLAB"

    def search(self, table: str, arg: str) -> str:
        return f"sum({table}_x <= {arg})"

    def method_choice(self) -> list[str]:
        e = self.end
        return [
            self.comment(
                f"Stiff when large (> {SPARSE_STATES} states) or max|Re(eig(J))|*span > "
                f"{STIFF_RATIO:g}; same rule as the Python target."
            ),
            f"stiff = n > {SPARSE_STATES};",
            "if ~stiff && n > 0",
            "  J = full(jf(t0, x0));",
            "  ev = eig(J);",
            f"  stiff = ~all(isfinite(ev)) || max(abs(real(ev))) * (t1 - t0) > {STIFF_RATIO!r};",
            e("if"),
            "opts = odeset('RelTol', rtol, 'AbsTol', atol);",
        ]

    def integrate(self) -> list[str]:
        e = self.end
        return [
            "tspan = [a; te];",
            "keep = [false; true(numel(te), 1)];",
            "if numel(tspan) == 2",
            "  tspan = [a; (a + b) / 2; b];",
            "  keep = [false; false; true];",
            e("if"),
            "if stiff",
            "  "
            + self.comment(
                "A tiny first step: Octave's ode15s (IDA) fails on fast "
                "initial transients otherwise."
            ),
            "  o = odeset(opts, 'InitialStep', 1e-10 * (b - a), 'Jacobian', jk);",
            "  try",
            "    [~, xk] = ode15s(fk, tspan, x0, o);",
            "  catch err",
            "    " + self.comment("Octave's ode15s (IDA) can fail where MATLAB's does not."),
            "    warning('bgconvert:ode15s', 'ode15s failed (%s); retrying with ode23s', "
            "err.message);",
            "    [~, xk] = ode23s(fk, tspan, x0, o);",
            "  " + e("try"),
            "else",
            "  [~, xk] = ode45(fk, tspan, x0, opts);",
            e("if"),
            "if size(xk, 1) ~= numel(tspan)",
            "  error('bgconvert:ode', 'integration failed on [%g, %g]', a, b);",
            e("if"),
            "xk = xk(keep, :);",
        ]

    def control(self) -> list[str]:
        return [
            "  if exist('ss') == 0",
            "    warning('bgconvert:control', 'ss/tf need the Control System Toolbox');",
            "  else",
            "    sys = ss(full(A), full(B), full(C), full(D));",
            "    if nargout > 5",
            "      G = tf(sys);",
            "    end",
            "  end",
        ]


class OctaveFiles(MFiles):
    """The Octave dialect: ``endif``-style blocks, ``##`` comments, lsode (ode15s when large)."""

    dialect = "octave"
    comment_mark = "##"
    printer_class = BgOctavePrinter

    def title(self) -> str:
        return "GNU Octave"

    def end(self, kind: str) -> str:
        return "end_try_catch" if kind == "try" else f"end{kind}"

    def piece_functions(self) -> list[str]:
        """``fk`` and ``jk`` for ode15s, and ``xf`` and ``xj`` for lsode, which passes (x, t)."""
        return super().piece_functions() + self.clamped_handles("xf", "xj", "x, t")

    def search(self, table: str, arg: str) -> str:
        return f"lookup({table}_x, {arg})"  # Octave's built-in binary search

    def method_choice(self) -> list[str]:
        return [
            "lsode_options('relative tolerance', rtol);",
            "lsode_options('absolute tolerance', atol);",
            "lsode_options('integration method', 'stiff');",
        ]

    def integrate(self) -> list[str]:
        e = self.end
        return [
            f"if n > {SPARSE_STATES}",
            "  tspan = [a; te];",
            "  keep = [false; true(numel(te), 1)];",
            "  if numel(tspan) == 2",
            "    tspan = [a; (a + b) / 2; b];",
            "    keep = [false; false; true];",
            "  " + e("if"),
            "  opts = odeset('RelTol', rtol, 'AbsTol', atol, 'InitialStep', 1e-10 * (b - a), "
            "'Jacobian', jk);",
            "  [~, xk] = ode15s(fk, tspan, x0, opts);",
            "  xk = xk(keep, :);",
            "else",
            "  " + self.comment("lsode refuses output times within round-off of the start."),
            "  near = (te - a) <= 1e-12 * max(1, abs(a));",
            "  xk = repmat(x0.', numel(te), 1);",
            "  if any(~near)",
            "    [xr, istate, msg] = lsode({xf, @(x, t) full(xj(x, t))}, x0, [a; te(~near)]);",
            "    if istate ~= 2",
            "      error('bgconvert:lsode', 'lsode failed on [%g, %g]: %s', a, b, msg);",
            "    " + e("if"),
            "    xk(~near, :) = xr(2:end, :);",
            "  " + e("if"),
            e("if"),
        ]

    def control(self) -> list[str]:
        return [
            "  if isempty(pkg('list', 'control'))",
            "    warning('bgconvert:control', "
            "'ss/tf need the control package: pkg install -forge control');",
            "  else",
            "    pkg('load', 'control');",
            "    sys = ss(full(A), full(B), full(C), full(D));",
            "    if nargout > 5",
            "      G = tf(sys);",
            "    endif",
            "  endif",
        ]


DIALECTS = {"matlab": MatlabFiles, "octave": OctaveFiles}


def emit_mfiles(job: EmitJob, dialect: str) -> dict[str, str | bytes]:
    """Return ``{file name: text}`` of the ``dialect`` function files of the job's model."""
    # On a big stack: printing recurses as deep as the expressions are.
    return dict(run_deep(lambda: DIALECTS[dialect](job).build()))
