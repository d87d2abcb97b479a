"""The package's imports go one way: no module imports, directly or through
others, a module that imports it back.  Every import statement counts,
module-level and inside functions (a function-level import is a cycle
waiting for the function to be called at import time).

The graph is read from the sources with ast, so the test needs nothing
imported; `experiments/` must not reach `cli.py` at all."""

import ast

from conftest import ROOT

PACKAGE = "drake_ballbot"


def package_modules(root=ROOT, package=PACKAGE):
    """{dotted module name: its file} for every module of the package."""
    modules = {}
    for path in sorted((root / package).rglob("*.py")):
        parts = list(path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        modules[".".join(parts)] = path
    return modules


def _resolve(name, modules):
    """The package module that importing `name` runs last: `name` itself,
    else its closest enclosing package module; None outside the
    package."""
    while name and name not in modules:
        name = name.rpartition(".")[0]
    return name or None


def _absolute(module, is_package, node):
    """The absolute module an ImportFrom names (relative imports too)."""
    if not node.level:
        return node.module or ""
    parts = module.split(".")
    if not is_package:
        parts = parts[:-1]
    parts = parts[:len(parts) - node.level + 1]
    return ".".join(parts + ([node.module] if node.module else []))


def import_graph(modules):
    """{module: set of package modules it imports} (all import statements,
    wherever they are in the file)."""
    graph = {}
    for module, path in modules.items():
        edges = set()
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = _absolute(module, path.name == "__init__.py", node)
                # `from pkg import sub` imports the submodule pkg.sub.
                targets = [f"{base}.{alias.name}"
                           if f"{base}.{alias.name}" in modules else base
                           for alias in node.names]
            else:
                continue
            edges.update(t for t in map(lambda n: _resolve(n, modules),
                                        targets) if t and t != module)
        graph[module] = edges
    return graph


def cycles(graph):
    """The strongly connected components with more than one module (each a
    set of modules that import each other, directly or not)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.add(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(component)

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def reaches(graph, start, goal):
    seen, todo = set(), [start]
    while todo:
        v = todo.pop()
        if v == goal:
            return True
        if v not in seen:
            seen.add(v)
            todo.extend(graph.get(v, ()))
    return False


def test_the_package_has_no_import_cycle():
    graph = import_graph(package_modules())
    assert len(graph) > 40  # the whole package was read
    assert cycles(graph) == []


def test_experiments_never_reach_the_command_line():
    graph = import_graph(package_modules())
    experiments = [m for m in graph if m.startswith(
        f"{PACKAGE}.experiments.")]
    assert experiments
    assert [m for m in experiments
            if reaches(graph, m, f"{PACKAGE}.cli")] == []
    assert not reaches(graph, f"{PACKAGE}.experiments.sweep_plots",
                       f"{PACKAGE}.experiments.sweep")


def test_the_walk_finds_cycles_and_function_level_imports(tmp_path):
    """The checks above can fail: a made-up package whose cycle goes
    through a relative import and a function-level one is caught."""
    package = tmp_path / "pkg"
    (package / "sub").mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "sub" / "__init__.py").write_text("")
    (package / "a.py").write_text("from pkg.sub import b\n")
    (package / "sub" / "b.py").write_text(
        "def late():\n    from .. import c\n")
    (package / "c.py").write_text("import pkg.a\n")
    (package / "d.py").write_text("from pkg import a\n")
    graph = import_graph(package_modules(tmp_path, "pkg"))
    assert graph["pkg.a"] == {"pkg.sub.b"}
    assert graph["pkg.sub.b"] == {"pkg.c"}
    assert cycles(graph) == [{"pkg.a", "pkg.sub.b", "pkg.c"}]
    assert reaches(graph, "pkg.d", "pkg.c")
