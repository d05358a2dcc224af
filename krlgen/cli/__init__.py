"""The command line, the top layer: the `krlgen` click group, one module per command
(build, check, run, verify with its sweeps, tune), the options they share and how they end."""

from __future__ import annotations

import click

from krlgen import __version__
from krlgen.cli import build, check, run, tune, verify


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="krlgen")
def main() -> None:
    """Generate KUKA KRL for picking up hanging cables, and verify it in simulation."""


for _module in (build, check, run, verify, tune):
    main.add_command(_module.command)

__all__ = ["main"]
