"""`python -m krlgen.cli`: the same as the `krlgen` command."""

from krlgen.cli import main

main()
