"""bgconvert: a bond-graph interchange converter, analyser and code generator."""

__version__ = "0.1.0"
