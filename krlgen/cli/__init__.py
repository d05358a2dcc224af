"""The command line, the top layer: one click group over the generator and the verifier."""

from krlgen.cli.commands import main

__all__ = ["main"]
