"""One trial: a program run in a cell (`krlgen run`, `krlgen verify`), its verdict, faults,
coverage and report."""
