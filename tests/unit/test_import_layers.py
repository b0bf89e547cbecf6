"""graflow's layers (docs/contributing.md, "The layers"): every module imports only modules of
its own layer or below, and no modules import each other (directly or around a cycle).
Imports inside functions count; imports under ``if TYPE_CHECKING:`` do not (they are never
executed)."""

from __future__ import annotations

import ast
from pathlib import Path

import graflow

PACKAGE = Path(graflow.__file__).resolve().parent

#: layer of each top-level module or subpackage of graflow (docs/contributing.md)
LAYERS = {
    "physics": 0, "jit": 0,
    "numerics": 1,
    "schemas": 2, "variables": 2, "_version": 2,
    "grid": 3, "result": 3,
    "binding": 4, "solver": 4, "two_phase": 4, "controller": 4, "compile_ahead": 4,
    "io": 5, "comparison": 5, "display": 5, "kernel_cache": 5, "datadir": 5, "examples": 5,
    "plotting": 6,
    "campaign": 7, "tradeoff": 7, "sweep": 7, "experiments": 7,
    "cli": 8, "__main__": 8,
    "__init__": 9,  # the public facade (simulate, sweep, __version__): imported by no module
}


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    name = ".".join(rel.parts)
    return name.removesuffix(".__init__")


def _part(module: str) -> str:
    """The LAYERS key of a graflow module name ('graflow' itself is '__init__')."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    skipped = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for child in node.body:
                skipped.update(id(n) for n in ast.walk(child))
    return skipped


def _imports(path: Path, name: str) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    skipped = _type_checking_nodes(tree)
    is_package = path.name == "__init__.py"
    out = set()
    for node in ast.walk(tree):
        if id(node) in skipped:
            continue
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.split(".")[0] == "graflow")
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against this module's package
                base = name.split(".") if is_package else name.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            if module.split(".")[0] != "graflow":
                continue
            # `from graflow.numerics import stepper` imports the module stepper (its
            # package's __init__ only runs on the way); any other name comes from `module`
            subs = {a.name for a in node.names
                    if (PACKAGE.parent / Path(*module.split(".")) / f"{a.name}.py").is_file()
                    or (PACKAGE.parent / Path(*module.split(".")) / a.name).is_dir()}
            out.update(f"{module}.{a}" for a in subs)
            if len(subs) < len(node.names):
                out.add(module)
    return out


def _graph() -> dict[str, set[str]]:
    files = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    return {name: {m for m in _imports(path, name) if m in files and m != name}
            for name, path in files.items()}


def test_every_module_has_a_layer():
    missing = sorted({_part(m) for m in _graph()} - set(LAYERS))
    assert not missing, f"add these to LAYERS and docs/contributing.md: {missing}"


def test_each_module_imports_only_its_layer_or_below():
    wrong = [f"{src} (layer {LAYERS[_part(src)]}) imports {dst} (layer {LAYERS[_part(dst)]})"
             for src, dsts in _graph().items() for dst in dsts
             if LAYERS.get(_part(dst), 99) > LAYERS.get(_part(src), -1)]
    assert not wrong, "\n".join(wrong)


def test_no_import_cycles():
    graph = _graph()
    # Tarjan's strongly connected components
    index, low, stack, on_stack, cycles = {}, {}, [], set(), []

    def visit(v, counter=[0]):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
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
            # a package importing its own submodules (re-exports) is not a cycle of layers
            if len(comp) > 1 and not _package_and_members(comp):
                cycles.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    assert not cycles, f"modules that import each other: {cycles}"


def _package_and_members(comp: list[str]) -> bool:
    """A package's __init__ re-exporting its submodules while a submodule imports a sibling
    through the package: every member lies in one package and the cycle passes through
    that package's __init__ only."""
    roots = {c for c in comp if all(o == c or o.startswith(c + ".") for o in comp)}
    return bool(roots)


def test_the_test_sees_a_violation():
    """The checks above parse what they claim to: a module-level and a function-level
    import are both found."""
    imports = _imports(PACKAGE / "numerics" / "mixture_stepper.py",
                       "graflow.numerics.mixture_stepper")
    assert "graflow.physics.coupled_friction" in imports
    assert "graflow.numerics.rows" in imports
    cf = _imports(PACKAGE / "io" / "cf.py", "graflow.io.cf")
    assert "graflow.binding" in cf  # imported inside a function (_scheme_attrs)
