"""Which keys each kind uses: ball.kind, reference.kind, estimation.kind
and controller.kind each leave some keys unread.

    unused_keys(scenario) -> [Unused(key, kind_key, kind, uses)]
    check_used(data, scenario, origin)   a key set that its kind does not
                                         use: one-line ScenarioError

Only keys that are certainly unread by the kind are listed (the schema's
docstrings and the code that reads them agree): a run's scenario.yaml
leaves them out (scenario/writing.py), and a scenario that sets one is
refused, since the value would change nothing.
"""

import typing

from drake_ballbot.scenario.controller import CONTROLLER_KINDS
from drake_ballbot.scenario.schema import (
    BallConfig,
    EstimationConfig,
    ReferenceConfig,
    ScenarioError,
    schema_fields,
)

# ball.kind: what every ball reads, then each kind's own keys
# (world/balls/: rigid._ball_properties, deformable.add_fem_ball,
# inflated.contact; run/simulation.py: the inflated ball's spin friction).
BALL_COMMON_KEYS = ("kind", "radius", "mass", "friction", "shell",
                    "initial_position")
BALL_KIND_KEYS = {
    "rigid": ("hydroelastic_modulus", "resolution_hint", "dissipation"),
    "inflated": ("pressure", "damping_ratio", "spin_friction"),
    # pressure: the modulus's source when youngs_modulus is 0.
    "deformable": ("youngs_modulus", "poissons_ratio", "resolution_hint",
                   "pressure"),
}
# reference.kind: flat ground's velocity command (VelocityReference) and
# the ball's paths (BallReference, paths_kernels.path_point).
FLAT_REFERENCE_KEYS = ("kind", "vx", "vy", "yaw_rate", "ramp_time",
                       "profile")
BALL_REFERENCE_KEYS = ("kind", "start_time", "ramp_time", "gains",
                       "kd_velocity_schedule", "lean")
BALL_PATH_KEYS = {
    "hold": (),
    "line": ("speed", "heading"),
    "sinusoid": ("speed", "heading", "amplitude", "wavelength"),
    "circle": ("speed", "radius"),
    "turn": ("yaw_rate",),
    "ramp": ("speed", "heading", "acceleration", "top_speed"),
    "waypoints": ("waypoints_file",),
}
# controller.kind: the stand controller is a joint PD (its gait still
# sets the fall monitor's off-ball time and the loaded ball's radii); the
# locomotion controllers never read the stand's gains.
STAND_UNUSED = ("mpc", "swing", "foot_placement", "ablate", "add",
                "moving_support")
LOCOMOTION_UNUSED = ("stand",)


class Unused(typing.NamedTuple):
    """A key its kind does not read.

    key: the dotted key (a section stands for every key in it);
    kind_key, kind: the kind that decides it (`ball.kind`, `rigid`);
    uses: what that kind reads instead, for the message."""
    key: str
    kind_key: str
    kind: str
    uses: str


class Kinds(typing.NamedTuple):
    """The kinds that decide which keys are read (ball_kind None: flat
    ground)."""
    ball_kind: typing.Optional[str]
    reference_kind: str
    estimation_kind: str
    controller_kind: str


def scenario_kinds(scenario):
    """The Kinds of a typed Scenario."""
    return Kinds(scenario.ball.kind if scenario.ball is not None else None,
                 scenario.reference.kind, scenario.estimation.kind,
                 scenario.controller.kind)


def data_kinds(data):
    """The Kinds of parsed scenario data, the schema's defaults where it
    sets none (ball.kind rigid; reference.kind hold on the ball, velocity
    on flat ground).  A kind that is not a string is left for validation
    (it leaves its keys alone here)."""
    def get(section, default):
        node = data.get(section)
        value = node.get("kind", default) if isinstance(node, dict) else (
            default)
        return value if isinstance(value, str) else None
    has_ball = data.get("ball") is not None
    reference = get("reference", "") or ("hold" if has_ball else "velocity")
    return Kinds(get("ball", "rigid") if has_ball else None, reference,
                 get("estimation", "true_state"),
                 get("controller", "proposed"))


def unused_keys(scenario):
    """The keys the scenario's kinds do not use."""
    return unused_for(scenario_kinds(scenario))


def unused_for(kinds):
    """The keys that `kinds` do not use (kinds not known here, which
    validation refuses, leave their keys alone)."""
    out = []
    ball_kind, kind = kinds.ball_kind, kinds.reference_kind
    if ball_kind in BALL_KIND_KEYS:
        used = BALL_COMMON_KEYS + BALL_KIND_KEYS[ball_kind]
        out += _others("ball", BallConfig, used, "ball.kind", ball_kind)
    if ball_kind is None and kind == "velocity":
        out += _others("reference", ReferenceConfig, FLAT_REFERENCE_KEYS,
                       "reference.kind", kind)
    elif ball_kind is not None and kind in BALL_PATH_KEYS:
        out += _others("reference", ReferenceConfig,
                       BALL_REFERENCE_KEYS + BALL_PATH_KEYS[kind],
                       "reference.kind", kind)
    if kinds.estimation_kind == "true_state":
        uses = ("kind only: the controller reads the plant's state; "
                "estimation.kind: estimator uses the rest")
        out += [Unused(f"estimation.{name}", "estimation.kind", "true_state",
                       uses)
                for name in schema_fields(EstimationConfig) if name != "kind"]
        out.append(Unused("sensors", "estimation.kind", "true_state",
                          "no sensors: the controller reads the plant's "
                          "state; estimation.kind: estimator reads them"))
    controller = kinds.controller_kind
    if controller == "stand":
        unused, uses = STAND_UNUSED, "its joint PD (controller.stand), gait"
    elif controller in CONTROLLER_KINDS:
        unused, uses = LOCOMOTION_UNUSED, (
            "controller.mpc, swing, wbic, foot_placement; controller.stand "
            "is the stand controller's")
    else:
        unused, uses = (), ""
    out += [Unused(f"controller.{name}", "controller.kind", controller,
                   uses)
            for name in unused]
    return out


def drop_left_behind(data, given, overrides):
    """Removes from `data` (the file's keys with --set applied) the keys of
    the file, `given`, that its own kinds use but the kinds after --set do
    not: `--set ball.kind=rigid` on an inflated ball's file drops the
    file's ball.pressure rather than refusing it.  Keys --set gave stay
    (and are refused when unused)."""
    before = unused_for(data_kinds(given))
    after = unused_for(data_kinds(data))
    set_keys = [o.split("=", 1)[0].strip() for o in overrides]
    for key in list(_leaf_keys(given)):
        if (is_unused(key, after) is None or is_unused(key, before)
                is not None or any(key == k or key.startswith(k + ".")
                                   or k.startswith(key + ".")
                                   for k in set_keys)):
            continue
        _remove(data, key)


def _remove(data, dotted):
    """Deletes the dotted key from parsed `data` where it is there."""
    *sections, leaf = dotted.split(".")
    node = data
    for section in sections:
        node = node.get(section) if isinstance(node, dict) else None
        if not isinstance(node, dict):
            return
    node.pop(leaf, None)


def _others(section, schema, used, kind_key, kind):
    """Unused entries for the fields of `schema` (at `section`) that are
    not in `used`."""
    uses = ", ".join(used)
    return [Unused(f"{section}.{name}", kind_key, kind, uses)
            for name in schema_fields(schema) if name not in used]


def is_unused(key, unused):
    """The Unused entry covering dotted `key`, or None."""
    for entry in unused:
        if key == entry.key or key.startswith(entry.key + "."):
            return entry
    return None


def check_used(data, scenario, origin):
    """Refuses a key set in `data` (the parsed file with its overrides,
    before any default is filled in) that the scenario's kinds do not use,
    with one line naming the key, the kind and what the kind uses."""
    unused = unused_keys(scenario)
    for key in _leaf_keys(data):
        entry = is_unused(key, unused)
        if entry is None:
            continue
        kind_key, kind = entry.kind_key, entry.kind
        default = "" if _is_set(data, kind_key) else " (the default)"
        raise ScenarioError(
            f"{origin}: {key} is not used by {kind_key} {kind}{default} "
            f"(it uses: {entry.uses}); remove it, or choose the kind that "
            "uses it")


def _leaf_keys(data, prefix=""):
    """The dotted keys of `data`'s values, sections walked into (an empty
    section sets nothing)."""
    for key, value in data.items():
        if isinstance(value, dict):
            yield from _leaf_keys(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}"


def _is_set(data, dotted):
    """Whether parsed `data` sets the dotted key (its default otherwise)."""
    node = data
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return False
        node = node[part]
    return True
