"""Hostile inputs, run through the real CLI: each is refused with exit 2, a short message,
no traceback, no output file and no side effect."""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import DC_MOTOR_XML, run_cli

HEAD = '<?xml version="1.0" encoding="UTF-8"?>\n'
ROOT_OPEN = '<bondgraph xmlns="urn:bgconvert:bondgraph" version="1" name="m">'

XXE = (HEAD + '<!DOCTYPE bondgraph [<!ENTITY x SYSTEM "file:///etc/passwd">]>\n' + ROOT_OPEN
       + "<description>&x;</description></bondgraph>\n")
LAUGHS = HEAD + "<!DOCTYPE lolz [\n" + '<!ENTITY lol "lol">\n' + "".join(
    f'<!ENTITY lol{n} "{("&lol%s;" % ("" if n == 1 else n - 1)) * 10}">\n' for n in range(1, 10)
) + "]>\n" + ROOT_OPEN + "<description>&lol9;</description></bondgraph>\n"
DTD_HTTP = (HEAD + '<!DOCTYPE bondgraph SYSTEM "http://127.0.0.1:9/evil.dtd">\n' + ROOT_OPEN
            + "</bondgraph>\n")
DTD_FILE = (HEAD + '<!DOCTYPE bondgraph SYSTEM "file:///etc/passwd">\n' + ROOT_OPEN
            + "</bondgraph>\n")
PARAM_ENTITY = (HEAD + '<!DOCTYPE bondgraph [<!ENTITY % p SYSTEM "file:///etc/passwd"> %p;]>\n'
                + ROOT_OPEN + "</bondgraph>\n")


def _with_value(expression: str) -> str:
    return DC_MOTOR_XML.replace('value="12"', f'value="{expression}"')


def _json_param(name: str) -> str:
    return ('{"bondgraph": 1, "name": "m", "parameters": [{"name": "' + name
            + '", "value": 1}]}')


HOSTILE = {
    "xxe-local-file": ("x.xml", XXE, "DOCTYPE declarations are not allowed"),
    "billion-laughs": ("x.xml", LAUGHS, "DOCTYPE declarations are not allowed"),
    "external-dtd-http": ("x.xml", DTD_HTTP, "DOCTYPE declarations are not allowed"),
    "external-dtd-file": ("x.xml", DTD_FILE, "DOCTYPE declarations are not allowed"),
    "parameter-entity": ("x.xml", PARAM_ENTITY, "DOCTYPE declarations are not allowed"),
    "entity-without-doctype": ("x.xml", HEAD + ROOT_OPEN + '<!ENTITY a "b"></bondgraph>',
                               "ENTITY declarations are not allowed"),
    "dunder-import": ("x.xml", _with_value("__import__(&apos;os&apos;).system(&apos;touch "
                                           "PWNED&apos;)"), "names must start with a letter"),
    "import-via-json": ("x.json", _json_param("V").replace(
        '"value": 1', '"value": "__import__(\'os\').system(\'touch PWNED\')"'),
        "names must start with a letter"),
    "class-bases": ("x.xml", _with_value("().__class__.__bases__"), "parameter 'V'"),
    "attribute-access": ("x.xml", _with_value("x.__class__"), "attribute access is not allowed"),
    "indexing": ("x.xml", _with_value("e[0]"), "indexing is not allowed"),
    "lambda": ("x.xml", _with_value("lambda"), "unknown name 'lambda'"),
    "lambda-colon": ("x.xml", _with_value("lambda x: x"), "lambdas and slices"),
    "string-literal": ("x.xml", _with_value("&quot;rm -rf&quot;"), "strings are not allowed"),
    "control-char-xml": ("x.xml", DC_MOTOR_XML.replace('name="V"', 'name="V&#1;"'),
                         "not well-formed XML"),
    "control-char-json": ("x.json", _json_param("a\\u0007b"), "contains a control character"),
    "long-name": ("x.json", _json_param("A" * 10_000), "10000 characters long"),
    "long-name-xml": ("x.xml", DC_MOTOR_XML.replace('"Ra"', '"' + "R" * 10_000 + '"'),
                      "10000 characters long"),
    "deep-json": ("x.json", "[" * 100_000 + "]" * 100_000, ""),
    "deep-expression": ("x.xml", _with_value("(" * 5000 + "1" + ")" * 5000), "nested deeper"),
    "not-utf8-json": ("x.json", None, "not UTF-8"),
}


def _check_refused(result, tmp_path: Path, out: Path) -> str:
    err = result.stderr.decode("utf-8", "replace")
    assert result.returncode == 2, err
    assert "Traceback" not in err
    assert err.strip(), "a message is expected"
    assert len(err) < 20_000
    assert all(len(line) < 1000 for line in err.splitlines())
    assert not out.exists()
    assert not (tmp_path / "PWNED").exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")], "temporary files left"
    assert result.stdout == b""
    return err


@pytest.mark.parametrize(("name", "text", "fragment"),
                         [pytest.param(*v, id=k) for k, v in HOSTILE.items()])
def test_hostile_input_is_refused(tmp_path: Path, name: str, text: str | None,
                                  fragment: str) -> None:
    src = tmp_path / name
    if text is None:
        src.write_bytes(b'{"bondgraph": 1, "name": "\xff\xfe"}')
    else:
        src.write_text(text, encoding="utf-8")
    out = tmp_path / "out.json"
    result = run_cli(src, "--to", "json", "-o", out, cwd=tmp_path)
    err = _check_refused(result, tmp_path, out)
    assert fragment in err
    assert "root:" not in err  # nothing of /etc/passwd leaks into the message


def test_validate_refuses_hostile_input(tmp_path: Path) -> None:
    src = tmp_path / "x.xml"
    src.write_text(XXE, encoding="utf-8")
    result = run_cli("validate", src, cwd=tmp_path)
    assert result.returncode == 2
    assert "DOCTYPE declarations are not allowed" in result.stdout.decode()
    assert "Traceback" not in result.stderr.decode()


def test_200_megabyte_file_is_refused_before_parsing(tmp_path: Path) -> None:
    src = tmp_path / "big.xml"
    with open(src, "wb") as fh:
        fh.write((HEAD + ROOT_OPEN + "<description>").encode())
        fh.truncate(200 * 1024 * 1024)  # sparse: instant, no disk space used
    out = tmp_path / "out.json"
    result = run_cli(src, "--to", "json", "-o", out, cwd=tmp_path, timeout=30)
    err = _check_refused(result, tmp_path, out)
    assert "larger than the limit of 50 MB" in err


def test_big_stdin_is_refused(tmp_path: Path) -> None:
    data = (HEAD + ROOT_OPEN + "<description>").encode() + b" " * (51 * 1024 * 1024)
    result = run_cli("-", "--to", "json", stdin=data, cwd=tmp_path)
    assert result.returncode == 2
    assert "larger than the limit" in result.stderr.decode()
