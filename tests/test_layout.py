"""The package's layout: imports run one way along the pipeline (docs/design.md).

sky -> daylight -> pov -> bake -> compose -> report -> api -> cli, with the shared helpers
(``errors``, ``atomic``, ``signals``, ``progress``, ``resources``, ``images``, ``metrics``)
usable from every stage that needs them.  The command line reaches the library only through
its public API (:mod:`povsky.api`).
The graph is read from the source with :mod:`ast` (every import, also those inside functions,
except ``if TYPE_CHECKING:`` blocks, which only annotate).
"""

from __future__ import annotations

import ast
from collections.abc import Iterable, Mapping
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "povsky"

#: Importable from anywhere: errors, atomic writes, stop signals, progress events, povsky's own
#: data files (and the root's ``__version__``).
BASE = ("povsky.errors", "povsky.atomic", "povsky.signals", "povsky.progress",
        "povsky.resources")
#: Shared file and number helpers (no stage of their own).
SHARED = ("povsky.images", "povsky.metrics")

#: What each stage may import directly (module prefixes; itself is always allowed).
ALLOWED: dict[str, tuple[str, ...]] = {
    "povsky.errors": (),
    "povsky.atomic": ("povsky.errors",),
    "povsky.signals": (),
    "povsky.progress": (),
    "povsky.resources": (),
    "povsky.images": BASE,
    "povsky.metrics": BASE,
    "povsky.sky": BASE,
    "povsky.daylight": BASE,
    #: sensor points, work planes, their rays and the annual daylight metrics: pure
    "povsky.sensors": (*BASE, "povsky.sky", "povsky.daylight"),
    "povsky.pov": (*BASE, "povsky.sky", "povsky.daylight", "povsky.sensors"),
    "povsky.bake": (*BASE, *SHARED, "povsky.sky", "povsky.daylight", "povsky.sensors",
                    "povsky.pov"),
    "povsky.compose": (*BASE, *SHARED, "povsky.sky", "povsky.daylight", "povsky.sensors",
                       "povsky.bake.bakedir",
                       # the key times' record and weights: read side, numpy only
                       "povsky.bake.keyrecord", "povsky.bake.tileweights"),
    "povsky.report": (*BASE, *SHARED, "povsky.sky", "povsky.daylight", "povsky.sensors",
                      "povsky.pov",
                      "povsky.bake", "povsky.compose"),
    "povsky.view": (*BASE, *SHARED, "povsky.sky", "povsky.daylight", "povsky.bake.bakedir",
                    "povsky.compose"),
    "povsky.api": (*BASE, *SHARED, "povsky.sky", "povsky.daylight", "povsky.sensors",
                   "povsky.pov", "povsky.bake",
                   "povsky.compose", "povsky.report", "povsky.view"),
    #: the command line parses, calls one job of the public API, prints
    "povsky.cli": (*BASE, "povsky.api"),
}
#: Never reachable, even through other modules, from these stages.
NEVER_REACHES: dict[str, tuple[str, ...]] = {
    "povsky.sky": ("povsky.pov", "povsky.bake", "povsky.compose", "povsky.report"),
    "povsky.daylight": ("povsky.pov", "povsky.bake", "povsky.compose", "povsky.report"),
    "povsky.sensors": ("povsky.pov", "povsky.bake", "povsky.compose", "povsky.report"),
    "povsky.pov": ("povsky.compose", "povsky.bake", "povsky.report"),
    "povsky.compose": ("povsky.pov",),
}


def _module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def imports_of(source: str, module: str, is_package: bool = False) -> set[str]:
    """The povsky modules that ``source`` (the text of ``module``) imports, anywhere in it."""
    found: set[str] = set()
    package = module if is_package else module.rpartition(".")[0]

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node):
            for sub in node.orelse:
                visit(sub)
            return
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.split(".")[0] == "povsky")
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] == "povsky":
                found.add(target)
                # ``from povsky.sky import fit`` imports the submodule povsky.sky.fit
                found.update(f"{target}.{a.name}" for a in node.names)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(ast.parse(source))
    return found


def import_graph(root: Path = PACKAGE) -> dict[str, set[str]]:
    """Module -> the povsky modules it imports (only names that are modules of the tree)."""
    sources = {_module_name(p, root): p for p in sorted(root.rglob("*.py"))}
    graph = {}
    for name, path in sources.items():
        raw = imports_of(path.read_text(), name, path.name == "__init__.py")
        graph[name] = {m for m in raw if m in sources and m != name}
    return graph


def _stage(module: str, stages: Iterable[str]) -> str | None:
    best = None
    for s in stages:
        if (module == s or module.startswith(s + ".")) and (best is None or len(s) > len(best)):
            best = s
    return best


def _within(module: str, prefixes: Iterable[str]) -> bool:
    return any(module == p or module.startswith(p + ".") for p in prefixes)


def violations(graph: Mapping[str, set[str]]) -> list[str]:
    """Every import that breaks :data:`ALLOWED` or :data:`NEVER_REACHES`, as text."""
    out = []
    for module, targets in sorted(graph.items()):
        if module == "povsky":  # the package root holds ``__version__`` and imports nothing
            out.extend(f"povsky/__init__.py imports {t}" for t in sorted(targets))
            continue
        stage = _stage(module, ALLOWED)
        if stage is None:
            out.append(f"{module}: not in any stage of the layout (add it to ALLOWED)")
            continue
        for t in sorted(targets):
            if t == "povsky" and module != "povsky":
                continue
            if not _within(t, (stage, *ALLOWED[stage])):
                out.append(f"{module} imports {t}, outside what {stage} may import")
    for module in sorted(graph):
        stage = _stage(module, NEVER_REACHES)
        if stage is None:
            continue
        seen, todo = set(), [module]
        while todo:
            m = todo.pop()
            for t in graph.get(m, ()):
                if t not in seen:
                    seen.add(t)
                    todo.append(t)
        for t in sorted(seen):
            if _within(t, NEVER_REACHES[stage]):
                out.append(f"{module} reaches {t} (through its imports): {stage} must not")
    return out


def cycles(graph: Mapping[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def strong(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            strong(v)
    return out


def test_imports_run_one_way():
    graph = import_graph()
    assert "povsky.sky.weights" in graph and "povsky.compose.compositor" in graph
    assert violations(graph) == []


def test_no_import_cycles():
    graph = import_graph()
    # package __init__ modules re-export nothing, so a cycle is always between real modules
    assert cycles(graph) == []


def test_every_stage_says_its_job_and_direction():
    for stage in ("sky", "daylight", "sensors", "pov", "bake", "compose", "report"):
        doc = ast.get_docstring(ast.parse((PACKAGE / stage / "__init__.py").read_text()))
        assert doc and "imports" in doc.lower(), f"povsky/{stage}/__init__.py: say its imports"


def test_no_module_outgrows_one_job():
    long = {p.relative_to(PACKAGE.parent).as_posix(): n for p in PACKAGE.rglob("*.py")
            if (n := len(p.read_text().splitlines())) > 800}
    assert long == {}


@pytest.mark.parametrize(("module", "source", "needle"), [
    ("povsky.sky.fit", "from povsky.pov.scene import analyze\n", "outside what povsky.sky"),
    ("povsky.daylight.sun", "def f():\n    import povsky.compose.video\n", "outside"),
    ("povsky.pov.rewrite", "from povsky.compose import tonemap\n", "outside what povsky.pov"),
    ("povsky.compose.video", "from povsky.bake.baker import bake\n", "outside"),
    ("povsky.compose.video", "from ..bake import baker\n", "outside"),
])
def test_the_checker_catches_a_wrong_import(module, source, needle):
    graph = import_graph()
    fake = imports_of(source, module)
    graph[module] = graph.get(module, set()) | {m for m in fake if m in graph}
    found = violations(graph)
    assert any(module in v and needle in v for v in found), found


def test_the_cli_uses_only_the_public_api():
    graph = import_graph()
    assert "povsky.api" in graph["povsky.cli"]
    graph["povsky.cli"] = graph["povsky.cli"] | {"povsky.bake.plan"}
    assert any(v.startswith("povsky.cli imports povsky.bake.plan") for v in violations(graph))


def test_the_checker_catches_an_indirect_reach_and_a_cycle():
    graph = import_graph()
    # compose may read the bake directory, but if that reader pulled in POV-Ray code...
    graph["povsky.bake.bakedir"] = graph["povsky.bake.bakedir"] | {"povsky.pov.runner"}
    assert any("povsky.compose" in v and "reaches povsky.pov.runner" in v
               for v in violations(graph))
    graph = import_graph()
    graph["povsky.sky.keysuns"] = graph["povsky.sky.keysuns"] | {"povsky.sky.weights"}
    assert ["povsky.sky.keysuns", "povsky.sky.weights"] in cycles(graph)


def test_type_checking_imports_are_not_counted():
    src = ("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
           "    from povsky.pov.scene import X\nelse:\n    from povsky.sky import fit\n")
    assert imports_of(src, "povsky.sky.models") == {"povsky.sky", "povsky.sky.fit"}


#: The one frame model (docs/design.md): what a key-time day composes is answered by its frame
#: source (povsky/compose/keybake.py) through povsky/compose/frame.py, never by a type fork;
#: the view (povsky/view/) takes its layers and weights from there too (layer_roles,
#: layer_weights: no weights assembled of its own, :func:`view_weight_assembly`).
#: (compose/keyweights.py is the key-time day's weights table: its "basis" is the table's.)
FRAME_MODEL = ("compose/frame.py", "compose/keybake.py", "compose/keyweights.py")
KEYTIME_TYPES = {"KeyTimeBake", "KeyTimeLayer"}


def type_uses_and_comparisons(source: str, types: set[str], names: set[str], *,
                              equality_only: bool = False) -> list[str]:
    """``line: what`` for each use of one of ``types`` in ``source`` (a name, an attribute, an
    import) and each comparison with a string in ``names`` (with ``equality_only`` only ==
    and !=; else any comparison, a tuple, list or set side's strings included)."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Name) and node.id in types \
                or isinstance(node, ast.Attribute) and node.attr in types:
            found.append(f"{node.lineno}: names {getattr(node, 'id', None) or node.attr}")
        elif isinstance(node, ast.ImportFrom):
            found += [f"{node.lineno}: imports {a.name}" for a in node.names if a.name in types]
        elif isinstance(node, ast.Compare) and not (equality_only and not any(
                isinstance(op, ast.Eq | ast.NotEq) for op in node.ops)):
            sides = [node.left, *node.comparators]
            if not equality_only:
                sides = [v for side in sides for v in (
                    side.elts if isinstance(side, ast.Tuple | ast.List | ast.Set) else [side])]
            found += [f"{node.lineno}: compares with {v.value!r}" for v in sides
                      if isinstance(v, ast.Constant) and v.value in names]
    return found


def keytime_forks(source: str) -> list[str]:
    """``line: what`` for each use of the key-time bake's types (a name, an attribute, an
    import) and each comparison with ``"keytimes"`` (a fork on the basis) in ``source``."""
    return type_uses_and_comparisons(source, KEYTIME_TYPES, {"keytimes"}, equality_only=True)


def test_compose_report_and_view_take_frames_from_the_one_frame_model():
    bad = []
    for stage in ("compose", "report", "view"):
        for path in sorted((PACKAGE / stage).rglob("*.py")):
            rel = path.relative_to(PACKAGE).as_posix()
            if rel not in FRAME_MODEL:
                bad += [f"povsky/{rel}:{hit}" for hit in keytime_forks(path.read_text())]
    assert not bad, "\n".join(bad)


#: A bake's weight methods: the view takes weights from compose/frame.py's layer_weights
#: and beam colours from its frame source, never from the bake itself.
BAKE_WEIGHTS = {"weights", "colour_weights", "sun_weights", "frame_sky_weights",
                "beam_colours"}


def view_weight_assembly(source: str) -> list[str]:
    """``line: what`` for each call of a bake's weight method (:data:`BAKE_WEIGHTS`) in
    ``source``, but ``frame_source(...).beam_colours(...)`` (the frame model's)."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) \
                and node.func.attr in BAKE_WEIGHTS:
            on = node.func.value
            if isinstance(on, ast.Call) and getattr(on.func, "id", None) == "frame_source":
                continue
            found.append(f"{node.lineno}: calls .{node.func.attr}()")
    return found


def test_the_view_takes_its_weights_from_the_frame_model():
    bad = []
    for path in sorted((PACKAGE / "view").rglob("*.py")):
        rel = path.relative_to(PACKAGE).as_posix()
        bad += [f"povsky/{rel}:{hit}" for hit in view_weight_assembly(path.read_text())]
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("source", [
    "w = bake.colour_weights(suns, b, check=False)\n",
    "sw = self.bake.sun_weights(suns, b, sky_colour)\n",
    "c = bake.beam_colours(suns, b, sky_colour)\n",
])
def test_the_view_weights_checker_catches_an_assembly(source):
    assert view_weight_assembly(source)
    assert not view_weight_assembly("c = frame_source(bake).beam_colours(suns, b)\n"
                                    "w, image_w = layer_weights(bake, suns, b)\n")


@pytest.mark.parametrize("source", [
    "from povsky.compose.keybake import KeyTimeBake\n",
    "if isinstance(bake, keybake.KeyTimeLayer):\n    pass\n",
    "if manifest.get('basis') == 'keytimes':\n    pass\n",
    "x = 'keytimes' != getattr(bake, 'basis', None)\n",
])
def test_the_frame_model_checker_catches_a_fork(source):
    assert keytime_forks(source)
    assert not keytime_forks("basis = {'keytimes': 1}\nname = 'keytimes'\n")


#: The basis seam (docs/design.md): the steerable basis and key times are two implementations
#: of one protocol (povsky/bake/basis/); what a basis is or cannot do is answered there, and
#: callers use a plan through its interface and a frame source through its capabilities.
#: (The manifest, the bake directory's reader and the key times' record read the stored
#: ``basis``; the frame model and the key-time day's weights table name their own.)
BASIS_SEAM = ("bake/basis/", "bake/manifest.py", "bake/bakedir.py", "bake/keyrecord.py",
              "compose/frame.py", "compose/keybake.py", "compose/keyweights.py")
BASIS_NAMES = {"keytimes", "steerable"}
PLAN_TYPES = {"KeyTimePlan"}


def basis_forks(source: str) -> list[str]:
    """``line: what`` for each use of a basis's plan type (a name, an attribute, an import)
    and each comparison (==, !=, is, in) with the string ``"keytimes"`` or ``"steerable"``
    (a fork on the basis) in ``source``."""
    return type_uses_and_comparisons(source, PLAN_TYPES, BASIS_NAMES)


def test_the_bases_are_one_protocol_used_only_through_the_seam():
    bad = []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE).as_posix()
        if not any(rel == s or (s.endswith("/") and rel.startswith(s)) for s in BASIS_SEAM):
            bad += [f"povsky/{rel}:{hit}" for hit in basis_forks(path.read_text())]
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("source", [
    "from povsky.bake.keyplan import KeyTimePlan\n",
    "if isinstance(plan, keyplan.KeyTimePlan):\n    pass\n",
    "if getattr(plan, 'basis', None) == 'keytimes':\n    pass\n",
    "x = plan.basis != 'steerable'\n",
    "x = chosen in ('auto', 'steerable')\n",
])
def test_the_basis_checker_catches_a_fork(source):
    assert basis_forks(source)
    assert not basis_forks("basis = {'keytimes': 1}\nname = 'steerable'\nf(basis='keytimes')\n")
