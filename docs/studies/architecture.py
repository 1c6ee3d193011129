"""Draw pdsim's layers and the imports between them, from the code itself.

    .venv/bin/python docs/studies/architecture.py

writes docs/results/figures/architecture.png and prints the arrows between layers; exits 1 if an
import runs up a floor, two layers import each other, or modules import each other in a circle, even
by an import inside a function (the test suite checks the same).
"""

from __future__ import annotations

import ast
import sys
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "pdsim"

FLOORS = [
    ("cli", "the command line: one thin module per command"),
    ("studies", "many runs read together: crossval, calibration, the paper's report"),
    ("design", "m and eta to the response: surfaces, harmonic balance, optimiser"),
    ("campaign", "many runs from one file: plan, execute, record, collect"),
    ("run", "one run: simulate, load, seeds pooled (pdsim/run.py)"),
    ("engines", "the registry, LIGGGHTS (deck, launcher, output) and native (numba)"),
    ("analysis", "Fourier fundamentals, m and eta, errors, stopping rules, Eq. (12)"),
    ("rundir", "a run's directory: layout, time series, particle output"),
    ("model", "the configuration and the engine-neutral setup"),
    ("ground", "errors, reading files, signals, progress, version"),
]
"""Top to bottom; engines and analysis share a floor and do not import each other, nor do studies and
design."""
SAME_FLOOR = {("engines", "analysis"), ("studies", "design")}
FLOOR_OF = {"cli": 7, "studies": 6, "design": 6, "campaign": 5, "run": 4, "engines": 3, "analysis": 3, "rundir": 2,
            "model": 1, "ground": 0, "facade": 8}


def layer_of(module: str) -> str:
    parts = module.split(".")
    if parts[0] != "pdsim":
        return ""
    if len(parts) == 1 or parts[1] == "__init__":
        return "facade"
    name = parts[1]
    if name in ("errors", "files", "signals", "progress", "version", "templates"):
        return "ground"
    return name


def imports(path: Path) -> list[str]:
    module = ".".join(path.relative_to(ROOT).with_suffix("").parts)
    tree = ast.parse(path.read_text())
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module == "pdsim":
                out += [f"pdsim.{a.name}" for a in node.names if not a.name.startswith("__")]
            else:
                out.append(node.module)
        elif isinstance(node, ast.Import):
            out += [a.name for a in node.names]
    return [m for m in out if m.startswith("pdsim")] if module else []


def module_name(path: Path, root: Path = ROOT) -> str:
    """The dotted name of the module at ``path`` (a package is its folder's name)."""
    parts = path.relative_to(root).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def module_graph(package: Path = PACKAGE) -> dict[str, set[str]]:
    """module -> the modules of ``package`` it imports, wherever the import stands: a lazy import inside a
    function ties two modules as much as one at the top (only the order in which they load differs)."""
    root = package.parent
    paths = {module_name(path, root): path for path in package.rglob("*.py")}
    graph = {}
    for name, path in paths.items():
        here = name if path.name == "__init__.py" else name.rpartition(".")[0]
        out = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:  # relative: from the module's own package, up level - 1
                    up = here.split(".")[: len(here.split(".")) - node.level + 1]
                    base = ".".join(up + ([node.module] if node.module else []))
                # a name of the module may be a module itself (``from pdsim.model import drive``)
                targets = [f"{base}.{a.name}" for a in node.names]
            else:
                continue
            for target in targets:
                while target and target not in paths:  # the nearest module the dotted name lies in
                    target = target.rpartition(".")[0]
                if target and target != name:
                    out.add(target)
        graph[name] = out
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The groups of modules that import each other in a loop, each group sorted: modules of which each
    reaches every other through the imports."""
    reach = {}
    for start in graph:
        seen, todo = set(), list(graph[start])
        while todo:
            module = todo.pop()
            if module not in seen:
                seen.add(module)
                todo += graph.get(module, ())
        reach[start] = seen
    groups = {tuple(sorted({start} | {m for m in reach[start] if start in reach.get(m, ())}))
              for start in graph if start in reach[start]}
    return sorted(list(group) for group in groups)


def arrows() -> Counter:
    found = Counter()
    for path in PACKAGE.rglob("*.py"):
        if path.name == "__init__.py" and path.parent == PACKAGE:
            continue  # the package's lazy facade of the public API
        src = layer_of(".".join(path.relative_to(ROOT).with_suffix("").parts))
        for target in imports(path):
            dst = layer_of(target)
            if dst and dst != src:
                found[(src, dst)] += 1
    return found


def problems(found: Counter) -> list[str]:
    bad = []
    for (src, dst), n in sorted(found.items()):
        if FLOOR_OF[dst] > FLOOR_OF[src] or (FLOOR_OF[dst] == FLOOR_OF[src]):
            bad.append(f"{src} -> {dst} ({n} imports) runs up or across a floor")
        if (dst, src) in found:
            bad.append(f"{src} <-> {dst}: a circle")
    return bad


def draw(found: Counter, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyBboxPatch

    fig, ax = plt.subplots(figsize=(10, 8.5))
    ax.set_xlim(0, 10)
    ax.set_ylim(-0.6, 8.6)
    ax.axis("off")
    boxes = {}
    for name, what in FLOORS:
        y = FLOOR_OF[name]
        if name in ("engines", "studies"):
            x0, w = 0.3, 4.6
        elif name in ("analysis", "design"):
            x0, w = 5.1, 4.6
        else:
            x0, w = 0.3, 9.4
        boxes[name] = (x0, y, w)
        ax.add_patch(FancyBboxPatch((x0, y), w, 0.62, boxstyle="round,pad=0.02", fc="#dde8f3", ec="#335"))
        ax.text(x0 + 0.12, y + 0.40, name + ("/" if name not in ("run", "ground") else ""), fontsize=12,
                weight="bold", va="center")
        ax.text(x0 + 0.12, y + 0.15, what, fontsize=8, va="center", color="#333")
    for (src, dst), n in sorted(found.items()):
        if src not in boxes or dst not in boxes:
            continue
        xs, ys, ws = boxes[src]
        xd, yd, wd = boxes[dst]
        shift = (hash((src, dst)) % 7 - 3) * 0.25
        x1 = xs + ws / 2 + shift if ws > 5 else xs + ws / 2
        x2 = xd + wd / 2 + shift if wd > 5 else xd + wd / 2
        ax.annotate("", xy=(x2, yd + 0.62), xytext=(x1, ys), arrowprops=dict(arrowstyle="->", color="#777",
                    lw=0.6 + 0.15 * min(n, 12), alpha=0.7, connectionstyle="arc3,rad=0.08"))
    ax.set_title("pdsim's layers: every import points down (arrow width: number of imports)", fontsize=11)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)


def main() -> int:
    found = arrows()
    for (src, dst), n in sorted(found.items(), key=lambda kv: (-FLOOR_OF[kv[0][0]], kv[0])):
        print(f"{src:>9} -> {dst:<9} {n}")
    bad = problems(found) + [f"{' <-> '.join(group)}: modules in a circle of imports"
                             for group in circles(module_graph())]
    for line in bad:
        print("PROBLEM:", line)
    draw(found, ROOT / "docs" / "results" / "figures" / "architecture.png")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
