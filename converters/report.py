"""Human and JSON reports of an analysis (``bgconvert analyze`` and ``tf``).

Sizes (documented in docs/format.md's analysis section):

* up to :data:`~converters.analysis.model.SPARSE_STATES` states, the JSON
  matrices are dense lists of rows; past it, every matrix (symbolic and
  numeric) is a coordinate list ``{"shape": [r, c], "rows": [...],
  "cols": [...], "values": [...]}`` holding the nonzero entries only;
* eigenvalues, modes and transfer functions stop at
  :data:`~converters.linear.EIGEN_LIMIT` states;
* ``analyze`` includes transfer functions up to
  :data:`~converters.linear.TF_AUTO_LIMIT` states, past that only
  with ``--tf`` (``bgconvert tf`` always computes the ones it is asked for).

Every figure comes from the model's :class:`~converters.linear.LinearSystem`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from converters.analysis.model import SPARSE_STATES
from converters.analysis.units import input_units
from converters.core.errors import AnalysisError, BgError, Problem
from converters.core.ir import Loc
from converters.linear import (
    EIGEN_LIMIT,
    SYMBOLIC_TF_LIMIT,
    TF_AUTO_LIMIT,
    LinearSystem,
    OperatingPoint,
    TransferFunction,
    coefficients,
    eigenvalues,
    linear_system,
    modes_of,
)
from converters.pipeline import CheckedModel
from converters.printing.bgexpr import bgexpr


class _Texts:
    """bgexpr with a memo: the entries of a large model's matrices repeat."""

    def __init__(self):
        self.memo: dict = {}

    def __call__(self, expr) -> str:
        found = self.memo.get(expr)
        if found is None:
            found = self.memo[expr] = bgexpr(expr)
        return found


def _number(v: float):
    v = float(v)
    return v if math.isfinite(v) else None  # JSON has no inf/nan


def _matrix_json(entries: dict, shape: tuple[int, int], sparse: bool, fmt, zero):
    """Dense rows, or past the size threshold a coordinate list of the nonzeros."""
    if sparse:
        items = sorted(entries.items())
        return {
            "shape": list(shape),
            "rows": [i for (i, _), _ in items],
            "cols": [j for (_, j), _ in items],
            "values": [fmt(v) for _, v in items],
        }
    rows = [[zero] * shape[1] for _ in range(shape[0])]
    for (i, j), v in entries.items():
        rows[i][j] = fmt(v)
    return rows


def _numeric_entries(mat) -> dict:
    if hasattr(mat, "tocoo"):
        coo = mat.tocoo()
        return {(int(i), int(j)): float(v) for i, j, v in zip(coo.row, coo.col, coo.data) if v != 0}
    mat = np.asarray(mat)
    return {(int(i), int(j)): float(mat[i, j]) for i, j in zip(*np.nonzero(mat))}


def operating_point_of(checked: CheckedModel, at=None) -> LinearSystem:
    """Return the linear system shown by ``analyze``: exact, or linearised at ``at``.

    Raises BgError (exit 2) when the point cannot be found.
    """
    try:
        return linear_system(checked, at=at)
    except AnalysisError as err:
        where = _file_loc(checked)
        raise BgError(
            [p if p.loc is not None else Problem(p.message, where) for p in err.problems]
        ) from None


def shown_linearisation(checked: CheckedModel, at=None) -> tuple[LinearSystem | None, str | None]:
    """Return ``(linear model, None)``, or ``(None, why)`` where the default point has none.

    ``analyze`` shows the linearisation at the initial state unless told
    where: when that default point has none (a law with an infinite slope
    there), the report says why instead of failing; a point the user asked
    for (``at``) that has none is an error (BgError, exit 2).
    """
    if at is not None or checked.state_space is not None:
        return operating_point_of(checked, at), None
    try:
        return operating_point_of(checked, None), None
    except BgError as err:
        return None, "; ".join(p.message for p in err.problems)


def _file_loc(checked: CheckedModel) -> Loc:
    return Loc(checked.model.source or "<input>")


def _point_json(lin: LinearSystem) -> dict | None:
    pt: OperatingPoint | None = lin.point
    if pt is None:
        return None
    return {
        "at": pt.kind,
        "time": pt.time,
        "description": pt.describe(),
        "note": pt.note,
        "states": dict(zip(lin.states, map(_number, pt.states), strict=True)),
        "inputs": dict(zip(lin.inputs, map(_number, pt.inputs), strict=True)),
    }


def _complex_json(z: complex) -> list:
    return [_number(z.real), _number(z.imag)]


def _tf_json(tf: TransferFunction, texts: _Texts) -> dict:
    entry = {
        "output": tf.output,
        "input": tf.input,
        "symbolic": tf.symbolic,
        "num": texts(tf.num),
        "den": texts(tf.den),
        "num_coeffs": [_number(c) for c in tf.num_coeffs],
        "den_coeffs": [_number(c) for c in tf.den_coeffs],
        "poles": [_complex_json(z) for z in tf.poles],
        "zeros": [_complex_json(z) for z in tf.zeros],
    }
    if tf.symbolic:
        entry["num_terms"] = [texts(c) for c in coefficients(tf.num)]
        entry["den_terms"] = [texts(c) for c in coefficients(tf.den)]
    return entry


def analysis_json(checked: CheckedModel, with_tf: bool | None = None, at=None) -> dict:
    """Return the ``bgconvert analyze --json`` object of ``analysis``.

    ``with_tf`` None means: up to :data:`TF_AUTO_LIMIT` states.  ``at`` is the
    operating point of a linearisation (None: exact if linear, else initial).
    """
    model = checked.model
    texts = _Texts()
    ss = checked.state_space
    n = len(model.states)
    sparse = n > SPARSE_STATES
    out = {
        "name": model.name,
        "states": [s.name for s in model.states],
        "inputs": [u.name for u in model.inputs],
        "external_inputs": [u.name for u in model.inputs if u.external],
        "outputs": [o.name for o in model.outputs],
        "causality": dict(sorted(checked.analysis.causality.stroke.items(), key=_bond_key)),
        "equations": {s.name: texts(r) for s, r in zip(model.states, model.derivatives)},
        "output_equations": {o.name: texts(o.expr) for o in model.outputs},
        "linear": ss is not None,
        "matrix_format": "coordinate" if sparse else "dense",
    }
    if ss is not None:
        for key, mat in (("A", ss.A), ("B", ss.B), ("C", ss.C), ("D", ss.D)):
            out[key] = _matrix_json(dict(mat.todok()), mat.shape, sparse, texts, "0")
        # The linear system's inputs: the sources, then the functions of time inside.
        out["linear_inputs"] = list(ss.inputs)
        out["time_inputs"] = {name: texts(course) for name, course in ss.time_inputs}
        out["offsets"] = {
            "f0": {ss.states[i]: texts(e) for i, e in ss.offsets[0].items()},
            "y0": {ss.outputs[i]: texts(e) for i, e in ss.offsets[1].items()},
        }
    lin, why = shown_linearisation(checked, at)
    if lin is None:
        out.update(
            {
                "linearization": None,
                "linearization_note": why,
                "numeric": None,
                "eigenvalues": None,
                "modes": None,
                "dc_gains": None,
                "transfer_functions": None,
                "transfer_functions_note": why,
                "derivative_causality": list(model.derivative_causality),
                "algebraic_loops": [list(loop) for loop in model.algebraic_loops],
            }
        )
        return out
    out["linearization"] = _point_json(lin)
    out["numeric"] = {
        key: _matrix_json(_numeric_entries(mat), mat.shape, sparse, _number, 0.0)
        for key, mat in zip("ABCD", (lin.A, lin.B, lin.C, lin.D))
    }
    if n <= EIGEN_LIMIT:
        ms = modes_of(eigenvalues(lin.A))  # all of them, sparse or not
        out["eigenvalues"] = [_complex_json(m.eigenvalue) for m in ms]
        out["modes"] = [
            {
                "eigenvalue": _complex_json(m.eigenvalue),
                "omega": _number(m.omega),
                "hz": _number(m.hz),
                "damping": None if m.damping is None else _number(m.damping),
            }
            for m in ms
        ]
    else:
        out["eigenvalues"] = out["modes"] = None
        out["eigen_note"] = f"{n} states: eigenvalues stop at {EIGEN_LIMIT} states"
    out["dc_gains"] = [
        {
            "output": g.output,
            "input": g.input,
            "gain": _number(g.value) if g.finite else None,
            "infinite": not g.finite,
            "integrating": list(g.integrating),
        }
        for g in sorted(lin.dc_gains(), key=lambda g: (g.output_index, g.input_index))
    ]
    if with_tf is None:
        with_tf = n <= TF_AUTO_LIMIT
    if with_tf and n <= EIGEN_LIMIT:
        tfs = lin.transfer_functions()
        out["transfer_functions"] = [_tf_json(tf, texts) for tf in tfs]
    else:
        out["transfer_functions"] = None
        out["transfer_functions_note"] = (
            f"{n} states: transfer functions are computed on request above {TF_AUTO_LIMIT} "
            f"states (analyze --tf, or bgconvert tf)"
            if n <= EIGEN_LIMIT
            else f"{n} states: transfer functions stop at {EIGEN_LIMIT} states"
        )
    out["derivative_causality"] = list(model.derivative_causality)
    out["algebraic_loops"] = [list(loop) for loop in model.algebraic_loops]
    return out


def _bond_key(item):
    key = item[0]
    head, _, tail = key.rpartition(".")
    return (head, int(tail) if tail.isdigit() else 0, key)


def _g(v: float) -> str:
    return f"{v:.6g}"


def _complex_text(z: complex) -> str:
    if z.imag == 0:
        return _g(z.real)
    return f"{_g(z.real)}{'+' if z.imag > 0 else '-'}{_g(abs(z.imag))}j"


def _roots_text(roots) -> str:
    """Return roots as a person writes them: a conjugate pair as ``a±bj``, ``±bj`` on the axis."""
    roots = [complex(z) for z in roots]
    if not roots:
        return "none"
    scale = max(abs(z) for z in roots) or 1.0
    parts: list[str] = []
    used = [False] * len(roots)
    for k, z in enumerate(roots):
        if used[k]:
            continue
        used[k] = True
        if abs(z.imag) <= 1e-12 * scale:
            parts.append(_g(z.real + 0.0))
            continue
        mate = next(
            (
                m
                for m in range(k + 1, len(roots))
                if not used[m] and abs(roots[m] - z.conjugate()) <= 1e-9 * scale
            ),
            None,
        )
        if mate is None:
            parts.append(_complex_text(z))
            continue
        used[mate] = True
        imag = _g(abs(z.imag))
        parts.append(f"±{imag}j" if abs(z.real) <= 1e-12 * scale else f"{_g(z.real)}±{imag}j")
    return ", ".join(parts)


def _matrix_text(name: str, mat, row_names, col_names, limit: int = 12) -> list[str]:
    rows, cols = mat.shape
    if rows == 0 or cols == 0:
        return [f"  {name}: {rows} x {cols}"]
    if rows > limit or cols > limit:
        nnz = len(_numeric_entries(mat))
        return [f"  {name}: {rows} x {cols}, {nnz} nonzero entries (all of them in --json)"]
    dense = np.asarray(mat.toarray() if hasattr(mat, "toarray") else mat, dtype=float)
    cells = [[_g(v + 0.0) for v in row] for row in dense]  # + 0.0: no "-0"
    # Every column at least two spaces wider than its widest entry: readable and copyable.
    width = 2 + max(
        max((len(c) for c in col_names), default=0),
        max((len(v) for row in cells for v in row), default=0),
    )
    head = max(len(r) for r in row_names)
    lines = [f"  {name}:", "    " + " " * head + "".join(f"{c:>{width}}" for c in col_names)]
    for r, row in zip(row_names, cells):
        lines.append(f"    {r:<{head}}" + "".join(f"{v:>{width}}" for v in row))
    return lines


def linear_text(checked: CheckedModel, at=None) -> list[str]:
    """Return the numeric A-D, eigenvalues, modes and DC gains as report lines."""
    lin, why = shown_linearisation(checked, at)
    if lin is None:
        return [f"linearisation: none shown: {why}"]
    lines = []
    if lin.exact:
        lines.append("linear model at the parameter values:")
    else:
        lines.append(f"linearisation at {lin.point.describe()}:")
        if lin.point.note:
            lines.append(f"  note: {lin.point.note}")
        for nm, v in zip(lin.states, lin.point.states, strict=True):
            lines.append(f"    {nm} = {_g(v)}")
    lines += _matrix_text("A", lin.A, lin.states, lin.states)
    lines += _matrix_text("B", lin.B, lin.states, lin.inputs)
    lines += _matrix_text("C", lin.C, lin.outputs, lin.states)
    lines += _matrix_text("D", lin.D, lin.outputs, lin.inputs)
    if lin.affine:
        # Constant terms: dx/dt = A x + B u + f0, y = C x + D u + y0.
        lines += _matrix_text("f0", lin.rate_offset()[:, None], lin.states, ["constant"])
        lines += _matrix_text("y0", lin.output_offset()[:, None], lin.outputs, ["constant"])
    own = {u.name for u in lin.model.inputs} if lin.model is not None else set()
    timed = [name for name in lin.inputs if name not in own]
    if timed and lin.symbolic is not None:
        courses = dict(lin.symbolic.time_inputs)
        texts = _Texts()
        lines.append("inputs that are functions of time inside the model (simulated as written):")
        lines += [f"    {name}(t) = {texts(courses[name])}" for name in timed]
    n = lin.n
    if n > EIGEN_LIMIT:
        lines.append(f"eigenvalues: not computed ({n} states; the limit is {EIGEN_LIMIT})")
    elif n:
        lines.append("modes:")
        lines.append(f"    {'eigenvalue':>28} {'omega [rad/s]':>14} {'f [Hz]':>12} {'damping':>10}")
        for m in modes_of(eigenvalues(lin.A)):
            damping = "-" if m.damping is None else _g(m.damping)
            lines.append(
                f"    {_complex_text(m.eigenvalue):>28} {_g(m.omega):>14} "
                f"{_g(m.hz):>12} {damping:>10}"
            )
    gains = sorted(lin.dc_gains(), key=lambda g: (g.output_index, g.input_index))
    if gains:
        lines.append("DC gains (output <- input):")
        for g in gains:
            unit = _gain_unit(lin, g)
            if g.finite:
                lines.append(f"    {g.output} <- {g.input}: {_g(g.value)}{unit}")
            else:
                what = ", ".join(g.integrating) or "a state"
                lines.append(f"    {g.output} <- {g.input}: infinite (integrates: {what})")
    return lines


def _gain_unit(lin, g) -> str:
    """Return `` unit`` of a gain: the output's unit per the input's, where both are known."""
    units = dict(zip(lin.outputs, lin.units or (), strict=False))
    out_unit = units.get(g.output)
    model = lin.model
    in_unit = None
    if model is not None:
        in_unit = input_units(model).get(g.input)
    if out_unit and in_unit:

        def grouped(unit: str) -> str:
            return f"({unit})" if "/" in unit or " " in unit else unit

        return f" {grouped(out_unit)}/{grouped(in_unit)}"
    return ""


#: An implicit equation names up to this many of the elements it comes from.  Every equation
#: of a large loop comes from the whole loop, listed once under "algebraic loop through": a
#: 2,000-R ladder's 8,000 equations naming its 4,000 elements each made 200 MB of text.
ELEMENTS_SHOWN = 8


def _elements_text(elements: Sequence[str]) -> str:
    if len(elements) <= ELEMENTS_SHOWN:
        return ", ".join(elements)
    return f"{', '.join(elements[:ELEMENTS_SHOWN])} and {len(elements) - ELEMENTS_SHOWN} more"


def analysis_text(checked: CheckedModel, at=None) -> str:
    """Return a human summary: causality, states, equations, loops, linear model, warnings."""
    model = checked.model
    flat = checked.analysis.flat
    texts = _Texts()
    lines = [f"model {model.name}"]
    if model.description:
        lines.append(f"  {model.description}")
    lines.append("")
    lines.append("causality (stroke end; the element there receives effort):")
    for bid, end in sorted(checked.analysis.causality.stroke.items(), key=_bond_key):
        b = flat.bonds[bid]
        at_el = b.from_element if end == "from" else b.to_element
        lines.append(f"  bond {bid:>6}: {b.from_element} -> {b.to_element}   stroke at {at_el}")
    lines.append("")
    lines.append(f"states ({len(model.states)}): " + ", ".join(s.name for s in model.states))
    lines.append(
        f"inputs ({len(model.inputs)}): "
        + ", ".join(u.name + (" (external)" if u.external else "") for u in model.inputs)
    )
    lines.append(f"outputs ({len(model.outputs)}): " + ", ".join(o.name for o in model.outputs))
    lines.append("")
    lines.append("state equations:")
    for s, r in zip(model.states, model.derivatives):
        lines.append(f"  d{s.name}/dt = {texts(r)}")
    lines.append("output equations:")
    for o in model.outputs:
        lines.append(f"  {o.name} = {texts(o.expr)}")
    if model.algebraics:
        lines.append("implicit algebraic equations (semi-explicit DAE):")
        for a in model.algebraics:
            lines.append(f"  0 = {texts(a.residual)}    [{a.origin}: {_elements_text(a.elements)}]")
    lines.append("")
    lines.append("derivative causality: " + (", ".join(model.derivative_causality) or "none"))
    if model.algebraic_loops:
        for loop in model.algebraic_loops:
            lines.append("algebraic loop through: " + ", ".join(loop))
    else:
        lines.append("algebraic loops: none")
    ss = checked.state_space
    lines.append(f"linear: {'yes' if ss is not None else 'no'}")
    for w in model.warnings:
        lines.append(f"warning: {w}")
    lines.append("")
    lines += linear_text(checked, at)
    return "\n".join(lines) + "\n"


def _listed(names: str | Sequence[str] | None) -> list[str] | None:
    return [names] if isinstance(names, str) else None if names is None else list(names)


def check_pair(
    checked: CheckedModel, output: str | Sequence[str] | None, input: str | Sequence[str] | None
) -> None:
    """Raise BgError (exit 2) when an ``output`` or ``input`` names nothing, listing the names."""
    model = checked.model
    for what, given, names in (
        ("output", output, [o.name for o in model.outputs]),
        ("input", input, [u.name for u in model.inputs]),
    ):
        for name in _listed(given) or ():
            if name not in names:
                listed = ", ".join(names) if names else "none"
                raise BgError(
                    Problem(
                        f"--{what} {name!r} names no {what} of model "
                        f"{model.name!r}; its {what}s are: {listed}",
                        _file_loc(checked),
                    )
                )


def _poly_text(coeffs, texts) -> str:
    """``c_n*s^n + ... + c_0``, highest power first, zero terms left out."""
    n = len(coeffs) - 1
    terms = []
    for k, c in enumerate(coeffs):
        power = n - k
        text = texts(c) if not isinstance(c, float) else _g(c)
        if text in ("0", "0.0"):
            continue
        s = "" if power == 0 else ("s" if power == 1 else f"s^{power}")
        if not s:
            terms.append(f"({text})" if _needs_parens(text) else text)
        elif text in ("1", "1.0"):
            terms.append(s)
        else:
            terms.append(f"({text})*{s}" if _needs_parens(text) else f"{text}*{s}")
    if not terms:
        return "0"
    text = terms[0]
    for term in terms[1:]:
        text += f" - {term[1:]}" if term.startswith("-") else f" + {term}"
    return text


def _needs_parens(text: str) -> bool:
    try:
        float(text)
        return False
    except ValueError:
        pass
    body = text[1:] if text.startswith("-") else text
    return any(op in body for op in ("+", "-", " "))


def tf_text(
    checked: CheckedModel,
    output: str | Sequence[str] | None = None,
    input: str | Sequence[str] | None = None,
    at=None,
) -> str:
    """Return the transfer functions as text: sorted polynomials, numbers, poles, zeros.

    ``output`` and ``input`` select pairs: a name, names, or None for all.
    """
    check_pair(checked, output, input)
    model = checked.model
    ss = checked.state_space
    lin = operating_point_of(checked, at)
    texts = _Texts()
    lines = []
    if not lin.exact:
        lines.append(
            f"# {model.name} is not linear: transfer functions of its linearisation at "
            f"{lin.point.describe()}"
        )
    elif ss is not None and ss.shapes[0][0] > SYMBOLIC_TF_LIMIT:
        lines.append(
            f"# {ss.shapes[0][0]} states: numeric coefficients only (symbolic transfer "
            f"functions stop at {SYMBOLIC_TF_LIMIT} states)"
        )
    n = len(model.states)
    if n > EIGEN_LIMIT:
        raise BgError(
            Problem(
                f"model {model.name!r} has {n} states: transfer functions stop at "
                f"{EIGEN_LIMIT} states",
                _file_loc(checked),
            )
        )
    outputs, inputs = _listed(output), _listed(input)
    one = [
        names[0] if names is not None and len(names) == 1 else None for names in (outputs, inputs)
    ]
    tfs = [
        tf
        for tf in lin.transfer_functions(*one)
        if (outputs is None or tf.output in outputs) and (inputs is None or tf.input in inputs)
    ]
    for tf in tfs:
        lines.append(f"H[{tf.output} <- {tf.input}](s) = num(s) / den(s)")
        if tf.symbolic:
            lines.append(f"  num(s) = {_poly_text(coefficients(tf.num), texts)}")
            lines.append(f"         = {_poly_text(list(tf.num_coeffs), texts)}")
            lines.append(f"  den(s) = {_poly_text(coefficients(tf.den), texts)}")
            lines.append(f"         = {_poly_text(list(tf.den_coeffs), texts)}")
        else:
            lines.append(f"  num(s) = {_poly_text(list(tf.num_coeffs), texts)}")
            lines.append(f"  den(s) = {_poly_text(list(tf.den_coeffs), texts)}")
        lines.append(f"  zeros: {_roots_text(tf.zeros)}")
        lines.append(f"  poles: {_roots_text(tf.poles)}")
    if not tfs:
        lines.append(f"model {model.name} has no input/output pair")
    return "\n".join(lines) + "\n"
