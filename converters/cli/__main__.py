"""``python -m converters.cli``: the same as the ``bgconvert`` command."""

from converters.cli import run

run()
