"""The package's layout holds: its imports go one way, floor by floor, and
each shared fact stands in one place.

- No module imports, directly or through others, a module that imports it
  back.  Every import statement counts, module-level and inside functions
  (a function-level import is a cycle waiting for the function to be
  called at import time).  The graph is read from the sources with ast, so
  the test needs nothing imported; `experiments/` must not reach `cli.py`
  at all.
- The floors (pyproject.toml's import-linter contracts): core < scenario <
  world | control | estimation < run < experiments < cli, the three in the
  middle independent of each other.
- No numeric slice into a state vector outside core/layouts.py, and each
  shared fact (sizes, GRAVITY, the robot's numbers) defined once."""

import ast
import re
import tomllib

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


# -- The floors (pyproject.toml's [tool.importlinter]) ----------------------

def _contracts():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    return config["tool"]["importlinter"]["contracts"]


def test_the_floors_and_sides_hold():
    """import-linter's contracts: core < scenario < world | control |
    estimation < run < experiments < cli, world, control and estimation
    independent of each other (the robot's side builds without the
    controller's and back), and no cycle among siblings.  Function-level
    imports count."""
    from importlinter.cli import lint_imports
    assert lint_imports(config_filename=str(ROOT / "pyproject.toml"),
                        no_cache=True, no_logo=True) == 0


def test_every_folder_is_on_a_floor():
    """The layers contract names every module and folder of the package,
    so that a new one cannot sit outside the floors."""
    (layers,) = [c["layers"] for c in _contracts() if c["type"] == "layers"]
    on_floors = {name.strip() for layer in layers
                 for name in layer.split("|")}
    top = {f"{PACKAGE}.{path.stem}" for path in (ROOT / PACKAGE).iterdir()
           if (path.suffix == ".py" and path.stem != "__init__")
           or (path / "__init__.py").is_file()}
    assert top == on_floors


# -- Each shared fact in one place (core/) ----------------------------------

# The vectors whose layout core/layouts.py holds, by the names the package
# gives them alone (a kernel's `x` may be the robot's state or a filter's).
STATE_VECTORS = {"x_robot", "x_ball", "ball", "robot_state", "ball_state"}
# Facts defined once: a module-level literal (number, array of numbers)
# of these names stands in one module only.
SHARED_FACTS = {"NQ", "NV", "NJ", "ROBOT_STATE_SIZE", "BALL_STATE_SIZE",
                "GRAVITY", "SAMPLE_LEAD", "STAGE_LEAD", "IMU_SIZE",
                "FRAME_SIZE", "EFFORT_LIMITS", "GEAR_RATIOS", "LEGS",
                "GROUND_SIZE", "GROUND_STIFFNESS", "GROUND_DISSIPATION",
                "BALL_COLOR", "SIDE_SIGN", "FOOT_RADIUS", "TOTAL_MASS"}
LAYOUTS = f"{PACKAGE}.core.layouts"


def _vector_name(node):
    """`x` of x[...] and of log["x"][...] (None otherwise)."""
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Subscript) and isinstance(
            node.slice, ast.Constant) and isinstance(node.slice.value, str):
        return node.slice.value
    return None


def _numeric_parts(index):
    """The int literals an index is made of: an index itself (ball[4]),
    the bounds of a slice, the terms of `4 + i`, the last element of a
    tuple (log[:, 4:7]); none for an offset from a named part
    (BALL_POSITION.start + i)."""
    if isinstance(index, ast.Tuple):
        index = index.elts[-1]
    if isinstance(index, ast.Constant):
        parts = [index]
    elif isinstance(index, ast.Slice):
        parts = [index.lower, index.upper]
    elif isinstance(index, ast.BinOp):
        parts = [index]
    else:
        return []
    if any(isinstance(n, ast.Attribute) for part in parts if part
           for n in ast.walk(part)):
        return []
    return [n.value for part in parts if part is not None
            for n in ast.walk(part) if isinstance(n, ast.Constant)
            and isinstance(n.value, int) and not isinstance(n.value, bool)]


def numeric_state_indices(modules):
    """(module, line, text) of each numeric slice or index arithmetic into
    a state vector (STATE_VECTORS) outside core/layouts.py."""
    found = []
    for module, path in modules.items():
        if module == LAYOUTS:
            continue
        text = path.read_text()
        for node in ast.walk(ast.parse(text)):
            if (isinstance(node, ast.Subscript)
                    and _vector_name(node.value) in STATE_VECTORS
                    and any(n not in (0,) for n in _numeric_parts(
                        node.slice))):
                found.append((module, node.lineno,
                              ast.get_source_segment(text, node)))
    return found


def test_no_numeric_slice_into_a_state_vector():
    """x[4:7], x[NQ + 3:NQ + 6], ball[10:13], log["ball_state"][:, 4:7]
    name their part (core/layouts.py) everywhere else."""
    assert numeric_state_indices(package_modules()) == []


def shared_fact_definitions(modules):
    """{name: [modules]} of SHARED_FACTS assigned a literal at module
    level."""
    def literal(value):
        if isinstance(value, ast.Constant):
            return True
        if isinstance(value, (ast.Tuple, ast.List)):
            return all(literal(e) for e in value.elts)
        if isinstance(value, ast.UnaryOp):
            return literal(value.operand)
        if isinstance(value, ast.BinOp):   # NQ + NV defines a fact too
            return all(literal(side) or isinstance(side, ast.Name)
                       for side in (value.left, value.right))
        if isinstance(value, ast.Call):   # np.array([...]), np.tile(...)
            return all(literal(a) for a in value.args)
        return False

    found = {}
    for module, path in modules.items():
        for node in ast.parse(path.read_text()).body:
            if not isinstance(node, ast.Assign) or not literal(node.value):
                continue
            for target in node.targets:
                names = (target.elts if isinstance(target, ast.Tuple)
                         else [target])
                for name in names:
                    if isinstance(name, ast.Name) and (
                            name.id in SHARED_FACTS):
                        found.setdefault(name.id, []).append(module)
    return found


def test_each_shared_fact_is_defined_once():
    found = shared_fact_definitions(package_modules())
    assert {n: m for n, m in found.items() if len(m) > 1} == {}
    assert set(found) == SHARED_FACTS
    # And 9.81 itself once: core/physics.py's GRAVITY.
    places = [module for module, path in package_modules().items()
              if re.search(r"(?<![\d.])9\.81(?!\d)", path.read_text())]
    assert places == [f"{PACKAGE}.core.physics"]


def test_the_checks_see_what_they_refuse(tmp_path):
    """The slice and the fact checks fail where they should."""
    (tmp_path / "m.py").write_text(
        "NV = 18\nGRAVITY = 9.81\ndef f(x_robot, ball, log):\n"
        "    a = x_robot[4:7]\n    b = x_robot[NQ + 3:NQ + 6]\n"
        "    c = log['ball_state'][:, 10:13]\n    d = ball[4 + i]\n"
        "    e = x_robot[X_POSITION]\n    g = other[4:7]\n"
        "    h = ball[BALL_POSITION.start + i]\n    k = x_ball[10]\n")
    modules = {"m": tmp_path / "m.py"}
    assert [line for _, line, _ in numeric_state_indices(modules)] == [
        4, 5, 6, 7, 11]
    assert shared_fact_definitions(modules) == {"NV": ["m"],
                                                "GRAVITY": ["m"]}
