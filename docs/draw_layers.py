"""Draw docs/layers.png: the layer packages of krlgen and verifier and the imports between them.

The layers and their order come from the import-linter contract in pyproject.toml, the imports
from the code itself (grimp's import graph, the one import-linter checks). Each arrow is one
package importing another and carries the number of module-to-module imports behind it.
Run from the repository root: `.venv/bin/python docs/draw_layers.py`.
"""

from __future__ import annotations

import sys
import tomllib
from collections import Counter
from pathlib import Path

import grimp
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.patches import FancyBboxPatch

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "docs" / "layers.png"

BOX_W, BOX_H = 3.0, 0.8  # a package's box, in plot units
ROW_GAP = 1.6  # from one layer's centre to the next one's
SIDE_BY_SIDE = 1.9  # half the distance between two independent packages of one layer
LANE_GAP = 0.5  # between the vertical lanes of the arrows that pass layers by
COLOURS = {"krlgen": "#dbe9f6", "verifier": "#fbe3cf"}


def contract_layers() -> tuple[list[list[str]], list[str]]:
    """The layers of pyproject.toml's contract, top first, each a list of packages; the roots."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    linter = config["tool"]["importlinter"]
    (contract,) = [c for c in linter["contracts"] if c["type"] == "layers"]
    layers = [[p.strip() for p in layer.split("|")] for layer in contract["layers"]]
    return layers, linter["root_packages"]


def package_imports(packages: list[str], roots: list[str]) -> tuple[Counter, Counter]:
    """Module imports between the packages, {(importer, imported): count}, and each package's
    number of modules."""
    sys.path.insert(0, str(ROOT))
    graph = grimp.build_graph(*roots)

    def owner(module: str) -> str | None:
        for package in packages:
            if module == package or module.startswith(package + "."):
                return package
        return None

    imports, modules = Counter(), Counter()
    for module in graph.modules:
        importer = owner(module)
        if importer is None:
            continue
        modules[importer] += 1
        for target in graph.find_modules_directly_imported_by(module):
            imported = owner(target)
            if imported is not None and imported != importer:
                imports[importer, imported] += 1
    return imports, modules


def place(layers: list[list[str]]) -> dict[str, tuple[float, float, int]]:
    """Each package's box centre (x, y) and its layer's index, the top layer highest."""
    where = {}
    for row, layer in enumerate(layers):
        y = -row * ROW_GAP
        for i, package in enumerate(layer):
            x = (i - (len(layer) - 1) / 2) * 2 * SIDE_BY_SIDE
            where[package] = (x, y, row)
    return where


def draw(layers, imports, modules, path: Path) -> None:
    """The boxes, one row per layer, and the arrows: straight between neighbouring layers,
    through a lane beside the stack when an arrow passes layers by."""
    where = place(layers)
    widest = max(abs(x) for x, _, _ in where.values()) + BOX_W / 2
    fig, ax = plt.subplots(figsize=(13, 10))
    ax.set_axis_off()
    ax.set_aspect("equal")

    for package, (x, y, _) in where.items():
        box = FancyBboxPatch(
            (x - BOX_W / 2, y - BOX_H / 2),
            BOX_W,
            BOX_H,
            boxstyle="round,pad=0.02,rounding_size=0.12",
            facecolor=COLOURS[package.split(".")[0]],
            edgecolor="#333333",
            linewidth=1.2,
            zorder=3,
        )
        ax.add_patch(box)
        ax.text(x, y + 0.1, package, ha="center", va="center", fontsize=13, weight="bold", zorder=4)
        n = modules[package]
        ax.text(x, y - 0.22, f"{n} module{'s' * (n != 1)}", ha="center", va="center", zorder=4)

    arrow = {"arrowstyle": "-|>", "color": "#444444", "lw": 1.3, "shrinkA": 0, "shrinkB": 0}
    label = {
        "ha": "center",
        "va": "center",
        "fontsize": 10,
        "zorder": 5,
        "bbox": {
            "boxstyle": "round,pad=0.15",
            "facecolor": "white",
            "edgecolor": "#999999",
            "lw": 0.6,
        },
    }
    passing = {"left": [], "right": []}
    centred = []
    for (importer, imported), count in sorted(imports.items()):
        xa, ya, ra = where[importer]
        xb, yb, rb = where[imported]
        if rb == ra + 1:  # neighbouring layers: straight down
            start, end = (xa, ya - BOX_H / 2), (xb, yb + BOX_H / 2)
            ax.annotate("", end, start, arrowprops=arrow, zorder=2)
            ax.text((start[0] + end[0]) / 2, (start[1] + end[1]) / 2, str(count), **label)
        elif xb != 0:  # to a package on one side: pass by on that side
            passing["left" if xb < 0 else "right"].append((rb - ra, importer, imported, count))
        else:
            centred.append((rb - ra, importer, imported, count))
    for edge in sorted(centred):  # the others where there are fewer lanes yet
        passing[min(passing, key=lambda side: len(passing[side]))].append(edge)

    routes = []  # (lane_x, x_from, y_from, x_to, y_to, count) of the arrows passing by
    for side, sign in (("left", -1), ("right", 1)):
        edges = sorted(passing[side])  # the shortest spans in the innermost lanes
        leaving = Counter(importer for _, importer, _, _ in edges)
        arriving = Counter(imported for _, _, imported, _ in edges)
        left_so_far, arrived_so_far = Counter(), Counter()
        for lane, (_, importer, imported, count) in enumerate(edges):
            xa, ya, _ = where[importer]
            xb, yb, _ = where[imported]
            # Spread the attachment points over the box's side: outer lanes leave higher and
            # arrive lower, so that the arrows of one box do not cross each other.
            k = left_so_far[importer]
            left_so_far[importer] += 1
            y_from = ya - BOX_H / 2 + BOX_H * (k + 1) / (leaving[importer] + 1)
            k = arrived_so_far[imported]
            arrived_so_far[imported] += 1
            y_to = yb + BOX_H / 2 - BOX_H * (k + 1) / (arriving[imported] + 1)
            lane_x = sign * (widest + LANE_GAP * (lane + 1))
            routes.append(
                (lane_x, xa + sign * BOX_W / 2, y_from, xb + sign * BOX_W / 2, y_to, count)
            )
    crossings = [(x, lane_x, y) for lane_x, x, y, *_ in routes]
    crossings += [(lane_x, x, y) for lane_x, _, _, x, y, _ in routes]
    for lane_x, x_from, y_from, x_to, y_to, count in routes:
        ax.plot([x_from, lane_x, lane_x], [y_from, y_from, y_to], color="#444444", lw=1.3)
        ax.annotate("", (x_to, y_to), (lane_x, y_to), arrowprops=arrow, zorder=2)
        ax.text(lane_x, _label_y(lane_x, y_from, y_to, crossings), str(count), **label)

    lanes = max(len(passing["left"]), len(passing["right"]))
    reach = widest + LANE_GAP * (lanes + 1)
    ax.set_xlim(-reach, reach)
    bottom = -(len(layers) - 1) * ROW_GAP
    ax.set_ylim(bottom - BOX_H, BOX_H + 0.5)
    ax.set_title(
        "krlgen's layers, top to bottom: every import points down\n"
        "(an arrow: one package imports another; its number: the module imports behind it)",
        fontsize=12,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _label_y(lane_x: float, y_from: float, y_to: float, crossings: list) -> float:
    """Where along its lane an arrow's number goes: near the middle, but off every horizontal
    stretch of an arrow that crosses the lane there."""
    across = [y for x1, x2, y in crossings if min(x1, x2) <= lane_x <= max(x1, x2)]
    for share in (0.5, 0.4, 0.6, 0.3, 0.7, 0.2, 0.8):
        y = y_from + (y_to - y_from) * share
        if all(abs(y - other) > 0.25 for other in across):
            return y
    return (y_from + y_to) / 2


def main() -> None:
    layers, roots = contract_layers()
    packages = [p for layer in layers for p in layer]
    imports, modules = package_imports(packages, roots)
    draw(layers, imports, modules, OUT)
    print(f"wrote {OUT.relative_to(ROOT)}: {len(packages)} packages, {len(imports)} arrows")


if __name__ == "__main__":
    main()
