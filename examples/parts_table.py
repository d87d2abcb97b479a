"""Prints the README's table of the controller's parts (scenario.PARTS),
one row a part, with the scenario each switch is shown acting on
(tests/test_part_switches.py):

    python examples/parts_table.py
"""

from drake_ballbot.scenario import PARTS


def shown_on(part):
    scenario, overrides, seconds = part.shown_on
    words = [f"`{scenario}`", *(f"`{o}`" for o in overrides)]
    return f"{' '.join(words)}, {seconds:g} s"


def table():
    rows = ["| part | in the paper | on by default | switched off, the "
            "controller loses | where (`drake_ballbot/control/`) | shown on "
            "(tests/test_part_switches.py) |",
            "|---|---|---|---|---|---|"]
    for p in PARTS:
        rows.append(f"| `{p.name}` | {'yes' if p.in_paper else 'no'} | "
                    f"{'yes' if p.default else 'no'} | {p.removes} | "
                    f"`{p.where}` | {shown_on(p)} |")
    return "\n".join(rows)


if __name__ == "__main__":
    print(table())
