"""The report's page (index.html) and its markdown (results.md, which
`ballbot report --readme` writes into docs/results.md between markers)."""

import html
from pathlib import Path

from drake_ballbot.experiments.sweep_cases import SweepError

README_BEGIN = "<!-- report:begin -->"
README_END = "<!-- report:end -->"


CSS = """
body { font-family: sans-serif; max-width: 1200px; margin: 2em auto;
       padding: 0 1em; color: #222; }
table { border-collapse: collapse; margin: 1em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.3em 0.6em; text-align: left;
         vertical-align: top; }
th { background: #f0f0f0; }
code { font-size: 0.85em; }
figure { margin: 1.5em 0; }
img { max-width: 100%; border: 1px solid #eee; }
.note { color: #555; font-size: 0.9em; }
"""

FIGURE_CAPTIONS = {
    "fig3_speed_ramp.png": "Fig. 3: ball speed (blue) against the step + "
    "ramp command (orange), proposed and baseline controllers.",
    "fig4_ball_torque.png": "Fig. 4: torque of the MPC's planned forces on "
    "the ball (blue) against the ball torque command τ_b,ref (orange), on "
    "the circle.",
    "fig5_contact_force_y.png": "Fig. 5: front-left leg's contact force in "
    "y: MPC plan (red), WBIC command (green), simulated (blue), on the "
    "circle.",
    "fig6_tracking_3d.png": "Fig. 6: trunk position against its reference "
    "in 3D (line, sinusoid, circle; red dot: the start) and the heading on "
    "a unit sphere while turning in place.",
    "fig7_circle_attitude_velocity.png": "Fig. 7: the circle: roll, pitch, "
    "yaw and trunk velocities (blue) against their references (orange).",
    "stabilization_map.png": "Stabilization map: ball mass x radius, each "
    "cell 'on' (held to the end) or the fall time.",
    "yoga_map.png": "The inflated 1 kg ball: radius x gauge pressure, each "
    "cell 'on' (held to the end) or the fall time.",
}


def _cell(text):
    text = str(text)
    if text.startswith("ballbot "):
        # Split before escaping: an escaped quote (&#x27;) ends in ";".
        return "<br>".join(f"<code>{html.escape(command)}</code>"
                           for command in text.split("; "))
    text = html.escape(text)
    if text.startswith("runs/"):
        return f'<a href="{text}">{text}</a>'
    return text


def _html_table(table):
    head = "".join(f"<th>{html.escape(h)}</th>" for h in table.header)
    body = "".join("<tr>" + "".join(f"<td>{_cell(c)}</td>" for c in row)
                   + "</tr>\n" for row in table.rows)
    note = (f'<p class="note">{html.escape(table.note)}</p>'
            if table.note else "")
    return (f"<h2>{html.escape(table.title)}</h2>\n<table><tr>{head}</tr>\n"
            f"{body}</table>{note}\n")


def page_html(tables, images, runs, meta, notes):
    """index.html: the meta line, the paper table, the figures, a replay
    link and the other tables."""
    by_key = {t.key: t for t in tables}
    parts = [f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset="
             f"\"utf-8\"><title>drake-ballbot report</title><style>{CSS}"
             "</style></head><body>",
             "<h1>drake-ballbot: the paper's experiments</h1>",
             f'<p class="note">{meta_text(meta)}</p>']
    parts += [f'<p class="note">{html.escape(n)}</p>' for n in notes]
    parts.append(_html_table(by_key["paper"]))
    parts.append("<h2>Figures</h2>")
    for image in images:
        caption = FIGURE_CAPTIONS.get(image.name, image.name)
        parts.append(f'<figure><img src="{image.name}" alt="'
                     f'{html.escape(caption)}"><figcaption>'
                     f"{html.escape(caption)}</figcaption></figure>")
    replay = runs.row("circle", kind="proposed")
    if replay is not None and (runs.folder("circle", replay)
                               / "replay.html").is_file():
        link = f"runs/circle/cases/{replay['case']}/replay.html"
        parts.append(f'<p>Replay of the proposed controller on the circle: '
                     f'<a href="{link}">{link}</a></p>')
    for key in ("force_mse", "stand", "map", "yoga_map", "ladder_paper",
                "ladder_greedy", "ladder_ours", "ladder_weight", "runs"):
        if key in by_key:
            parts.append(_html_table(by_key[key]))
    parts.append("</body></html>\n")
    return "\n".join(parts)


def meta_text(meta):
    """One line: what kind of report, when, how long, with what."""
    kind = "quick" if meta["quick"] else "full"
    if meta["smoke_duration"]:
        kind += (f" smoke test ({meta['smoke_duration']:g} s runs: the "
                 "numbers mean nothing)")
    cases = f"{meta['cases_run']} cases run"
    if meta["cases_resumed"]:
        cases += f", {meta['cases_resumed']} finished earlier and resumed"
    v = meta["versions"]
    dirty = " (with uncommitted changes)" if meta["git_dirty"] else ""
    command = "ballbot report" + (" --quick" if meta["quick"] else "") + (
        f" --ladder {meta['ladder']}" if meta.get("ladder") else "")
    return html.escape(
        f"{kind} report of {meta['date']}, wall time "
        f"{meta['wall_time_s']:g} s ({cases}); drake-ballbot "
        f"{v['drake-ballbot']}, drake {v['drake']}, Python {v['python']}, "
        f"dask {v['dask']}; git commit {meta['git_commit']}{dirty}. "
        f"Reproduce: {command}")


def markdown_table(table):
    def cell(text):
        text = str(text).replace("|", "\\|")
        if text.startswith("ballbot "):
            return "<br>".join(f"`{t}`" for t in text.split("; "))
        return text
    lines = [f"**{table.title}**", "",
             "| " + " | ".join(table.header) + " |",
             "|" + "---|" * len(table.header)]
    lines += ["| " + " | ".join(cell(c) for c in row) + " |"
              for row in table.rows]
    if table.note:
        lines += ["", table.note]
    return "\n".join(lines) + "\n"


def results_markdown(tables, meta, notes):
    """The results tables of docs/results.md (every table but the list of
    runs), after the report's provenance line (meta None: none, for a
    page of the docs: the report's folder keeps it)."""
    parts = [] if meta is None else [f"{html.unescape(meta_text(meta))}\n"]
    parts += [f"{n}\n" for n in notes]
    parts += [markdown_table(t) for t in tables if t.key != "runs"]
    return "\n".join(parts)


def update_readme(path, markdown):
    """Replaces the text between README_BEGIN and README_END in `path` by
    the report's tables."""
    text = check_readme(path)
    head, rest = text.split(README_BEGIN, 1)
    _, tail = rest.split(README_END, 1)
    Path(path).write_text(
        f"{head}{README_BEGIN}\n{markdown}\n{README_END}{tail}")


def check_readme(path):
    """The text of a --readme file, refused (one line) without the block
    to replace; checked before anything runs."""
    try:
        text = Path(path).read_text()
    except OSError as e:
        raise SweepError(f"ballbot: --readme {path}: {e.strerror}") from None
    if README_BEGIN not in text or README_END not in text:
        raise SweepError(f"ballbot: --readme {path}: no {README_BEGIN} ... "
                         f"{README_END} block to replace")
    return text
