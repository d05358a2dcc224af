"""The command line, the top layer: the `krlgen` click group, one module per command
(build, check, run, verify with its sweeps, falsify, tune), the options they share and how they end."""

from __future__ import annotations

import click

from krlgen import __version__
from krlgen.cli import build, check, falsify, run, tune, verify


class _Krlgen(click.Group):
    """The command group; Ctrl-C of a command ends it with one line and exit 130 (128 + SIGINT,
    as a shell reports it), not click's `Aborted!` and exit 1, which reads as a refusal. The
    sweeps say more (how far they got, how to resume: verify's sweeps.interrupted)."""

    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except KeyboardInterrupt:
            name = ctx.invoked_subcommand or ctx.info_name
            click.echo(f"krlgen {name}: interrupted", err=True)
            raise click.exceptions.Exit(130) from None


@click.group(cls=_Krlgen, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="krlgen")
def main() -> None:
    """Generate KUKA KRL for picking up hanging cables, and verify it in simulation."""


for _module in (build, check, run, verify, falsify, tune):
    main.add_command(_module.command)

__all__ = ["main"]
