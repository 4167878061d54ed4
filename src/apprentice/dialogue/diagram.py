"""Draw the dialogue manager's state diagram from its transition table.

``python -m apprentice.dialogue.diagram [DIR]`` writes, from
:data:`apprentice.dialogue.states.TRANSITIONS` and nothing else:

* ``dialogue_states.dot`` -- the diagram in Graphviz's language;
* ``dialogue_states.svg`` and ``dialogue_states.png`` -- rendered by Graphviz's ``dot`` if it is
  installed (``apt-get install graphviz``), else drawn with matplotlib on a circle;
* ``dialogue_transitions.md`` -- the table itself, one row per transition.

Edges that only stay in their state (``"="``) are left out of the picture (they are in the
table). To keep the picture readable, three groups are drawn once: the five slot-filling states
form a cluster; a transition that may lead to any configuration step (the next missing slot, the
proposal, teaching, or an error) goes to the diamond "next step", which fans out to them; and a
transition possible from every "ready" state (greeting, filling, confirm, repeat_or_finish,
stopped) leaves from the note "any ready state".
"""

from __future__ import annotations

import argparse
import logging
import os
import shutil
import subprocess
from collections import defaultdict
from pathlib import Path

from apprentice.dialogue.states import (
    CONFIGURE,
    FILLING,
    READY,
    START,
    STATES,
    STAY,
    TRANSITIONS,
)
from apprentice.fileio import replacing, save_figure, write_text_atomic

__all__ = ["edges", "main", "to_dot", "transitions_markdown", "write"]

log = logging.getLogger(__name__)

_CLUSTER = "cluster_filling"
_ANY = "any state"
_READY = "any ready state"
_NEXT = "next step"


def _label(triggers: set[str]) -> str:
    if not triggers:
        return ""
    shown = sorted(t for t in triggers if t != "*") or ["anything else"]
    return "\\n".join(shown[:4] + (["..."] if len(shown) > 4 else []))


def edges() -> dict[tuple[str, str], set[str]]:
    """(source, target) -> triggers, with the filling states collapsed into their cluster
    where a transition may lead to all of them and ``"*"`` sources as one pseudo-state."""
    out: dict[tuple[str, str], set[str]] = defaultdict(set)
    for target in CONFIGURE:
        out[(_NEXT, _CLUSTER if target in FILLING else target)] = set()
    for row in TRANSITIONS:
        targets = [t for t in row.targets if t != STAY]
        if set(CONFIGURE) <= set(targets):
            targets = [t for t in targets if t not in CONFIGURE] + [_NEXT]
        if set(FILLING) <= set(targets):
            targets = [t for t in targets if t not in FILLING] + [_CLUSTER]
        sources = [_ANY] if "*" in row.source else list(row.source)
        if set(READY) <= set(sources):
            sources = [s for s in sources if s not in READY] + [_READY]
        if set(FILLING) <= set(sources):
            sources = [s for s in sources if s not in FILLING] + [_CLUSTER]
        for s in sources:
            for t in targets:
                inside = s == _CLUSTER and t in FILLING  # drawn as the cluster itself
                if s != t and not inside:
                    out[(s, t)].update(row.triggers)
    return dict(out)


def _node(name: str) -> str:
    return f'"{name}"'


def to_dot() -> str:
    """The state diagram in the DOT language."""
    lines = [
        "digraph dialogue {",
        "  rankdir=LR; compound=true; newrank=true;",
        '  node [shape=box, style="rounded,filled", fillcolor="#eef3fb", fontname="Helvetica",'
        " fontsize=11];",
        '  edge [fontname="Helvetica", fontsize=8, color="#555555"];',
        '  "start" [shape=point, width=0.15];',
        f'  "start" -> {_node(START)};',
        f'  {_node(_ANY)} [shape=note, fillcolor="#fff4e0"];',
        f'  {_node(_READY)} [shape=note, fillcolor="#fff4e0", tooltip="' + ", ".join(READY) + '"];',
        f'  {_node(_NEXT)} [shape=diamond, fillcolor="#fffbd0", tooltip="the manager asks '
        'for the next missing slot, or validates and proposes the task"];',
    ]
    lines.append(f"  subgraph {_CLUSTER} {{")
    lines.append('    label="filling the task frame"; style="rounded,dashed"; color="#8899bb";')
    for state in FILLING:
        lines.append(f"    {_node(state)} [tooltip={_node(STATES[state])}];")
    lines.append("  }")
    for state in STATES:
        if state not in FILLING:
            colour = {"executing": "#e3f5e1", "stopped": "#fbe3e3", "finished": "#dddddd"}.get(
                state, "#eef3fb"
            )
            lines.append(
                f'  {_node(state)} [fillcolor="{colour}", tooltip={_node(STATES[state])}];'
            )
    for (s, t), triggers in sorted(edges().items()):
        attrs = [f'label="{_label(triggers)}"']
        src, dst = s, t
        if s == _CLUSTER:
            src, attrs = FILLING[0], [*attrs, f"ltail={_CLUSTER}"]
        if t == _CLUSTER:
            dst, attrs = FILLING[0], [*attrs, f"lhead={_CLUSTER}"]
        if s in (_ANY, _READY):
            attrs.append('style=dashed, color="#cc6600"')
        if s == _NEXT:
            attrs.append('color="#b8a000"')
        lines.append(f"  {_node(src)} -> {_node(dst)} [{', '.join(attrs)}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


def transitions_markdown() -> str:
    """The transition table as a Markdown table."""
    rows = ["| from | on | action | to |", "|---|---|---|---|"]
    for row in TRANSITIONS:
        source = "any" if "*" in row.source else ", ".join(row.source)
        trigger = "anything else" if "*" in row.triggers else ", ".join(row.triggers)
        targets = ", ".join("(stays)" if t == STAY else t for t in row.targets)
        rows.append(f"| {source} | {trigger} | `on_{row.action}` | {targets} |")
    header = (
        "<!-- generated by `python -m apprentice.dialogue.diagram docs` from "
        "apprentice.dialogue.states.TRANSITIONS; do not edit -->\n\n"
        "# Dialogue manager: transition table\n\n"
        "Rows are tried in order: first those naming the current state, then those for any "
        "state.\n\n"
    )
    return header + "\n".join(rows) + "\n"


def _render_dot(dot: str, out: Path, fmt: str) -> None:
    with replacing(out) as tmp:
        subprocess.run(
            ["dot", f"-T{fmt}", "-Gdpi=60" if fmt == "png" else "-Gdpi=72", "-o", str(tmp)],
            input=dot.encode(),
            check=True,
            timeout=60,
        )


def _render_matplotlib(directory: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    names = [*STATES, _ANY]
    angle = np.linspace(0, 2 * np.pi, len(names), endpoint=False)
    names = [*names, _READY, _NEXT]
    angle = np.linspace(0, 2 * np.pi, len(names), endpoint=False)
    pos = {n: (np.cos(a), np.sin(a)) for n, a in zip(names, angle, strict=True)}
    pos[_CLUSTER] = pos[FILLING[0]]
    fig, ax = plt.subplots(figsize=(12, 12))
    for s, t in edges():
        (x0, y0), (x1, y1) = pos[s], pos[t]
        ax.annotate(
            "",
            (x1, y1),
            (x0, y0),
            arrowprops={"arrowstyle": "->", "alpha": 0.4, "connectionstyle": "arc3,rad=0.1"},
        )
    for n in names:
        ax.text(
            *pos[n],
            n,
            ha="center",
            va="center",
            fontsize=9,
            bbox={"boxstyle": "round", "fc": "#eef3fb"},
        )
    ax.set_axis_off()
    ax.set_title("dialogue manager states (drawn by matplotlib: Graphviz is not installed)")
    for fmt in ("svg", "png"):
        save_figure(fig, directory / f"dialogue_states.{fmt}", format=fmt, dpi=100)
    plt.close(fig)


def write(directory: str | os.PathLike) -> list[Path]:
    """Write the DOT source, the SVG and PNG pictures and the Markdown table into ``directory``.

    Returns
    -------
    list of Path
        The files written.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    dot = to_dot()
    write_text_atomic(directory / "dialogue_states.dot", dot)
    write_text_atomic(directory / "dialogue_transitions.md", transitions_markdown())
    if shutil.which("dot"):
        for fmt in ("svg", "png"):
            _render_dot(dot, directory / f"dialogue_states.{fmt}", fmt)
    else:
        log.warning("Graphviz 'dot' not found; drawing the diagram with matplotlib instead")
        _render_matplotlib(directory)
    return [
        directory / n
        for n in (
            "dialogue_states.dot",
            "dialogue_states.svg",
            "dialogue_states.png",
            "dialogue_transitions.md",
        )
    ]


def main(argv: list[str] | None = None) -> int:
    """Command line: ``python -m apprentice.dialogue.diagram [DIR]`` (default ``docs``)."""
    parser = argparse.ArgumentParser(
        prog="python -m apprentice.dialogue.diagram",
        description="Write the dialogue manager's state diagram (DOT, SVG, PNG) and transition "
        "table (Markdown), generated from the transition table in the code.",
    )
    parser.add_argument("directory", nargs="?", default="docs", help="output directory")
    args = parser.parse_args(argv)
    for path in write(args.directory):
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
