"""The whole experiment as one dataclass tree, loaded from YAML.

`load_scenario(path, overrides)` reads a scenario file (a name such as
`ball_line` resolves to the one shipped in diagrams/ with
`resolve_scenario_path`), applies dotted overrides (``ball.mass=0.5``),
checks every key, type and value, and returns a `Scenario`.  Any problem
raises `ScenarioError` whose message is one line naming the file, the key
and what is allowed; the `ballbot` command prints it and exits with status
2.

The package, one idea a module:

    schema       the dataclass tree (every field documented) and its choices
    controller   the controllers' parameters, defaults and the baseline's
                 own gains
    validation   key, type and value checks
    overrides    --set KEY=VALUE into parsed YAML
    loading      load_scenario, scenario_from_data, dump_scenario
    names        scenario names and files (diagrams/, waypoints files)
    yaml_text    the YAML reader (1e-4 is a number)

Every public name is importable from `drake_ballbot.scenario` itself.
"""

from drake_ballbot.scenario.controller import (
    ABLATIONS,
    BALL_CONTACT_MODES,
    BASELINE_DEFAULTS,
    BASELINE_TASK_DEFAULTS,
    BASELINE_PARTS,
    CONTROLLER_KINDS,
    DEFAULT_PARTS,
    GAITS,
    PAPER_DEFAULTS,
    PAPER_PARTS,
    PART_GROUPS,
    PART_NAMES,
    PARTS,
    REFERENCE_PARTS,
    PROPOSED_SMALL_INFLATED_BALL_DEFAULTS,
    SMALL_INFLATED_BALL_DEFAULTS,
    SMALL_SOFT_BALL_DEFAULTS,
    SMALL_SOFT_BALL_RADIUS,
    SOFT_BALL_DEFAULTS,
    ControllerConfig,
    FootPlacementConfig,
    MpcConfig,
    StandConfig,
    SwingConfig,
    WbicConfig,
    baseline_defaults,
    expand_parts,
    with_kind_defaults,
)
from drake_ballbot.scenario.loading import (
    dump_scenario,
    load_scenario,
    scenario_from_data,
)
from drake_ballbot.scenario.names import (
    diagrams_dir,
    resolve_scenario_path,
    scenario_files,
    waypoints_path,
)
from drake_ballbot.scenario.schema import (
    BALL_REFERENCES,
    CONTACT_APPROXIMATIONS,
    ESTIMATION_KINDS,
    FEET_CONTACT_MODES,
    FLAT_REFERENCES,
    KD_VELOCITY_SCHEDULES,
    LEAN_MODES,
    PUSH_BODIES,
    ActuatorsConfig,
    BallConfig,
    BallPdGains,
    BallSensorConfig,
    EstimationConfig,
    FallConfig,
    FaultsConfig,
    GroundConfig,
    ImuConfig,
    InitialConfig,
    JointSensorsConfig,
    MetricsConfig,
    OutputConfig,
    PlantConfig,
    Push,
    ReferenceConfig,
    Scenario,
    ScenarioError,
    SensorsConfig,
)
from drake_ballbot.scenario.validation import validate
from drake_ballbot.scenario.yaml_text import parse_yaml

__all__ = [
    "ABLATIONS", "BALL_CONTACT_MODES", "BALL_REFERENCES", "BASELINE_DEFAULTS",
    "BASELINE_TASK_DEFAULTS", "BASELINE_PARTS", "DEFAULT_PARTS",
    "PAPER_DEFAULTS", "PAPER_PARTS", "PART_GROUPS", "PART_NAMES", "PARTS",
    "PROPOSED_SMALL_INFLATED_BALL_DEFAULTS", "REFERENCE_PARTS",
    "SMALL_INFLATED_BALL_DEFAULTS",
    "SMALL_SOFT_BALL_DEFAULTS", "SMALL_SOFT_BALL_RADIUS",
    "SOFT_BALL_DEFAULTS",
    "CONTACT_APPROXIMATIONS", "CONTROLLER_KINDS", "ESTIMATION_KINDS",
    "FEET_CONTACT_MODES", "FLAT_REFERENCES", "GAITS",
    "KD_VELOCITY_SCHEDULES", "LEAN_MODES", "PUSH_BODIES",
    "ActuatorsConfig", "BallConfig", "BallPdGains", "BallSensorConfig",
    "ControllerConfig", "EstimationConfig", "FallConfig", "FaultsConfig",
    "FootPlacementConfig", "GroundConfig", "ImuConfig", "InitialConfig",
    "JointSensorsConfig", "MetricsConfig", "MpcConfig", "OutputConfig",
    "PlantConfig", "Push", "ReferenceConfig", "Scenario", "ScenarioError",
    "SensorsConfig", "StandConfig", "SwingConfig", "WbicConfig",
    "baseline_defaults", "diagrams_dir", "dump_scenario", "expand_parts",
    "load_scenario", "parse_yaml",
    "resolve_scenario_path", "scenario_files", "scenario_from_data",
    "validate", "waypoints_path", "with_kind_defaults",
]
