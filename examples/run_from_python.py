"""Build and run a scenario from Python, with overrides, and read the result.

    python examples/run_from_python.py
"""

from pathlib import Path

from drake_ballbot.run.plots import write_plots
from drake_ballbot.scenario import load_scenario, resolve_scenario_path
from drake_ballbot.run.simulation import simulate


scenario = load_scenario(resolve_scenario_path("ball_line"),
                         ["reference.speed=0.4", "ball.mass=3.0"])
result = simulate(scenario, duration=8.0)

print("fell:", result.fell, result.fall_reason or "")
for key in ("ball_position_rmse_m", "ball_speed_max_mps", "pitch_mean_rad",
            "real_time_factor"):
    print(f"{key:24} {result.summary[key]:.3f}")

# The log: one array per signal, one row per sample, with column names.
ball = result.log["ball_state"]
names = result.labels["ball_state"]
print("ball x at the end:", ball[-1, names.index("ball_x")])

out = Path("runs/example_line")
out.mkdir(parents=True, exist_ok=True)
print("plots:", [p.name for p in write_plots(result, out)])
