"""`ballbot diagram`: the closed-loop Diagram of a scenario, drawn from the
code that builds it.

    ballbot diagram SCENARIO [--set KEY=VALUE ...] [--output FILE]
                    [--ports FILE] [--max-depth N]

writes Drake's Graphviz text of the Diagram (`GetGraphvizString`) as
FILE.dot and, when Graphviz's `dot` is installed, FILE.svg (without it the
.dot alone, and one line saying so); with --ports, a markdown table of
every system's ports (name, direction, size) and the names of the parts
that `simulate(replace=...)` and `make_controller(replace=...)` swap.
docs/diagram.svg and docs/ports.md are its output (`make diagram`).
"""

from pathlib import Path
import shlex
import shutil
import subprocess
import sys

from drake_ballbot.run.logs import add_verbose_option
from drake_ballbot.run.scenarios import load_scenario
from drake_ballbot.scenario import resolve_scenario_path

DEFAULT_MAX_DEPTH = 2      # the closed loop and the controller's parts


class DiagramError(ValueError):
    """Bad `ballbot diagram` input; one line for the user (exit 2)."""
DOT_TIMEOUT_S = 120


def add_command(subparsers):
    """Adds `ballbot diagram` to the `ballbot` parser."""
    parser = subparsers.add_parser(
        "diagram", help="draw a scenario's closed-loop diagram (Graphviz) "
        "and list its systems' ports",
        description="Build a scenario's closed-loop Diagram and write "
        "Drake's Graphviz text of it (and the SVG when Graphviz's dot is "
        "installed), and a markdown table of every system's ports.")
    parser.add_argument("scenario", help="scenario YAML file (or the name "
                        "of one in diagrams/)")
    parser.add_argument("--set", dest="overrides", action="append",
                        default=[], metavar="KEY=VALUE",
                        help="override a scenario key")
    parser.add_argument("--output", type=Path, default=None,
                        metavar="FILE",
                        help="FILE.dot and FILE.svg (default: "
                        "runs/<scenario name>/diagram)")
    parser.add_argument("--ports", type=Path, default=None, metavar="FILE",
                        help="also write the ports table (markdown)")
    parser.add_argument("--max-depth", type=int, default=DEFAULT_MAX_DEPTH,
                        help="levels of sub-diagrams drawn open (default "
                        f"{DEFAULT_MAX_DEPTH}: the controller's parts)")
    add_verbose_option(parser)
    parser.set_defaults(handler=command)


def command(args):
    """`ballbot diagram`: exit 0 once the files are written."""
    from drake_ballbot.run.simulation import build_simulation
    if args.max_depth < 1:
        raise DiagramError(f"ballbot: --max-depth {args.max_depth}: must "
                           "be at least 1")
    scenario = load_scenario(resolve_scenario_path(args.scenario),
                             args.overrides)
    base = args.output or Path("runs") / scenario.name / "diagram"
    if base.suffix in (".dot", ".svg"):
        base = base.with_suffix("")
    for path in (base, args.ports):
        if path is None:
            continue
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise DiagramError(f"ballbot: {path.parent}: "
                               f"{e.strerror}") from None
    sim = build_simulation(scenario)
    made_by = _command_line(args)
    dot_path, svg_path = write_graph(sim.diagram, base, args.max_depth)
    print(f"wrote {dot_path}" + (f" and {svg_path}" if svg_path else ""))
    if svg_path is None:
        print(f"ballbot: Graphviz's dot is not installed: wrote {dot_path} "
              "only (apt-get install graphviz, or `make diagram`, for the "
              "SVG)", file=sys.stderr)
    if args.ports is not None:
        args.ports.write_text(ports_markdown(sim, made_by))
        print(f"wrote {args.ports}")
    return 0


def write_graph(diagram, base, max_depth=DEFAULT_MAX_DEPTH):
    """Writes base.dot (Drake's Graphviz text) and, with `dot` installed,
    base.svg.  Returns (dot path, svg path or None)."""
    dot_path = base.with_suffix(".dot")
    dot_path.write_text(diagram.GetGraphvizString(max_depth=max_depth))
    dot = shutil.which("dot")
    if dot is None:
        return dot_path, None
    svg_path = base.with_suffix(".svg")
    subprocess.run([dot, "-Tsvg", str(dot_path), "-o", str(svg_path)],
                   check=True, capture_output=True, timeout=DOT_TIMEOUT_S)
    return dot_path, svg_path


def _command_line(args):
    """The command that remakes these files, as typed from the checkout."""
    words = ["ballbot", "diagram", args.scenario]
    for override in args.overrides:
        words += ["--set", override]
    if args.output is not None:
        words += ["--output", str(args.output)]
    if args.ports is not None:
        words += ["--ports", str(args.ports)]
    if args.max_depth != DEFAULT_MAX_DEPTH:
        words += ["--max-depth", str(args.max_depth)]
    return shlex.join(words)


def systems(diagram):
    """(path, system) of `diagram` and every system inside it, depth
    first in the order the builder added them (path: names joined by
    '/', from the top diagram's)."""
    from pydrake.systems.framework import Diagram
    out = []

    def walk(system, path):
        out.append((path, system))
        if isinstance(system, Diagram):
            for child in system.GetSystems():
                walk(child, f"{path}/{child.get_name()}")
    walk(diagram, diagram.get_name())
    return out


def port_rows(system):
    """[(direction, name, size)] of a system's ports: size is the vector's
    length, or `abstract` (a value of a C++/Python type)."""
    from pydrake.systems.framework import PortDataType
    rows = []
    for direction, count, get in (
            ("input", system.num_input_ports(), system.get_input_port),
            ("output", system.num_output_ports(), system.get_output_port)):
        for i in range(count):
            port = get(i)
            size = (str(port.size()) if port.get_data_type()
                    == PortDataType.kVectorValued else "abstract")
            rows.append((direction, port.get_name(), size))
    return rows


def replaceable_parts(sim):
    """The names `simulate(replace=...)` / `make_controller(replace=...)`
    take for this scenario: the controller's parts (ControllerParts.
    systems; the stand controller has none that can be swapped)."""
    if sim.scenario.controller.kind == "stand":
        return []
    return list(sim.controller.systems)


def ports_markdown(sim, made_by):
    """The ports page: the parts `replace` swaps, then for every system
    (the diagrams first as they contain the rest) its class and a table
    of its ports."""
    scenario = sim.scenario
    parts = replaceable_parts(sim)
    lines = [
        "# The closed loop's systems and their ports", "",
        f"Made by `{made_by}` from the code that builds the diagram "
        "(`drake_ballbot/run/diagram.py`; `make diagram` remakes this page "
        "and [the picture](diagram.svg)), for the scenario `"
        f"{scenario.name}`: {scenario.description.rstrip('.')}.  Sizes are "
        "vector lengths; `abstract` ports carry a value of a type "
        "(contact results, spatial forces).", "",
        "## The parts a caller can swap", "",
        "`simulate(scenario, replace={name: system})` (drake_ballbot/run/"
        "simulation.py) and `make_controller(scenario, ..., replace={name: "
        "system})` (drake_ballbot/control/controller.py) take these names: "
        + ", ".join(f"`{p}`" for p in parts) + ".  The replacement "
        "needs the named ports of the part it replaces (ports it lacks are "
        "left unconnected); their ports are listed under `ballbot/"
        "controller/<name>` below.  The stand controller has no parts to "
        "swap.", "",
        "## Systems", ""]
    for path, system in systems(sim.diagram):
        rows = port_rows(system)
        lines.append(f"### `{path}` ({type(system).__name__})")
        lines.append("")
        if not rows:
            lines += ["No ports.", ""]
            continue
        lines += ["| direction | port | size |", "|---|---|---|"]
        lines += [f"| {d} | `{n}` | {s} |" for d, n, s in rows]
        lines.append("")
    return "\n".join(lines)


__all__ = ["DiagramError", "add_command", "command", "port_rows",
           "ports_markdown", "replaceable_parts", "systems", "write_graph"]

