"""Benchmark: syntax-only checking throughput on a large generated KRL tree (goal ≥ 30,000 lines/s).

Run by hand: `.venv/bin/python bench/check_throughput.py [lines]`. Writes a varied tree of about
`lines` lines (bench/krl_corpus.py) into a temporary folder, then times, in this one process:
parsing every file (what `krlgen check --syntax-only` does per file), and the static checks on
top. Prints lines per second for each and the share of the time the Lark parser itself takes.
"""

from __future__ import annotations

import cProfile
import pstats
import shutil
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from krl_corpus import corpus

from verifier.krl.checks import check_tree
from verifier.krl.parser import krl_parser, parse_file
from verifier.krl.program_tree import load_tree

GOAL = 30_000


def main() -> None:
    total = int(sys.argv[1]) if len(sys.argv) > 1 else 40_000
    folder = Path(tempfile.mkdtemp(prefix="krlgen-corpus-"))
    try:
        lines = 0
        for rel, data in corpus(total):
            path = folder / rel
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(data)
            lines += data.count(b"\n")
        files = sorted(folder.rglob("*.*"))
        start = time.perf_counter()
        krl_parser()
        build_s = time.perf_counter() - start

        start = time.perf_counter()
        for path in files:
            parse_file(path)
        parse_s = time.perf_counter() - start

        start = time.perf_counter()
        tree = load_tree([folder])
        findings = check_tree(tree, "krc1")
        check_s = time.perf_counter() - start
        assert not tree.syntax_errors, tree.syntax_errors[0]

        profile = cProfile.Profile()
        profile.enable()
        for path in files[:20]:
            parse_file(path)
        profile.disable()
        stats = pstats.Stats(profile)
        lark_s = sum(v[2] for k, v in stats.stats.items() if "lark" in k[0])
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    rate = lines / parse_s
    print(f"tree: {len(files)} files, {lines} lines")
    print(f"grammar build (once per process): {build_s:.3f} s")
    print(
        f"syntax only: {parse_s:.2f} s, {rate:,.0f} lines/s on one core "
        f"(goal {GOAL:,}: ratio {rate / GOAL:.2f})"
    )
    print(
        f"parse + static checks: {check_s:.2f} s, {lines / check_s:,.0f} lines/s, "
        f"{len(findings)} findings"
    )
    print(f"share of parse time inside lark: {lark_s / max(stats.total_tt, 1e-9):.0%}")


if __name__ == "__main__":
    main()
