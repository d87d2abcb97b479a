"""Sweep one scenario key over several runs and tabulate the results: the
paper's question "how light a ball can the controller balance on?".

    python examples/sweep_ball_mass.py [controller.kind=baseline]

Each run is a fresh simulation of diagrams/ball_hold.yaml for 10 s.
"""

import sys

from drake_ballbot.scenario import load_scenario, resolve_scenario_path
from drake_ballbot.run.simulation import simulate

MASSES = [4.0, 2.0, 1.0, 0.5]

print(f"{'ball mass (kg)':>14} {'on ball':>8} {'fell at (s)':>11} "
      f"{'drift rms (m)':>13}")
for mass in MASSES:
    scenario = load_scenario(resolve_scenario_path("ball_hold"),
                             [f"ball.mass={mass}", *sys.argv[1:]])
    s = simulate(scenario, duration=10.0).summary
    fell = f"{s['fall_time_s']:.2f}" if s["fell"] else "-"
    drift = s["ball_position_rmse_m"]
    print(f"{mass:14.2f} {str(s['on_ball']):>8} {fell:>11} "
          f"{drift if drift is None else round(drift, 3)!s:>13}")
