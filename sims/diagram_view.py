"""Draw a built Diagram: the paper's Figure 5 view (folded) or the whole graph.

The paper view is computed from the Diagram's own systems and `connection_map()`, so it
follows the wiring: each system is put into a group by the rules below, edges inside a group
are dropped and the remaining ones are labelled by the signal (the output port's name).

- hidden: loggers (`log.*`, `VectorLogSink`), probes (`probe.*`, `contact*`), views
  (`*_view`, `hud`, `visualizer`);
- `station`: `plant`, `scene_graph`, `gripper`, `holder`, frame positions (`tool_position`,
  `*_position*`) and any group of other systems wired only to the station (gravity
  compensation);
- `human_<name>`: `<name>_driver`, `<name>_tracker`, `<name>_geometry`;
- the paper's blocks (spatial reasoning, behaviours, executive, planner, time scaling,
  separation monitor) and every other system (anything new) are one node each.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

VIEWS = ("paper", "full")
STATION = "station"
STATION_MEMBERS = {"plant", "scene_graph", "gripper", "holder"}
HIDDEN_TYPES = {"VectorLogSink", "MeshcatVisualizer", "MeshcatVisualizer_"}
HUMAN = re.compile(r"^(?P<who>.+)_(driver|tracker|geometry)$")
GENERIC_PORTS = {"position", "y0", "y", "output"}  # labelled by their system's name instead
BEHAVIOR_PREFIX = "behavior_"
NEWLINE = "\\n"  # a line break inside a Graphviz label

# (fill colour, role) per kind of node, as in the paper's Figure 5 blocks.
STYLE = {
    "human": "#f6d8ae",
    "perception": "#cfe2f3",
    "behavior": "#d9ead3",
    "executive": "#fff2cc",
    "motion": "#e6d5f0",
    "safety": "#f4cccc",
    "station": "#dddddd",
    "other": "#ffffff",
}
# Left to right as the signals flow in one cycle: the world (humans, then the station),
# perception, attention, decision, motion; edges against this order are feedback (closed
# through state, one cycle late) and do not shape the layout.
RANK = {
    "station": 1,
    "spatial_reasoning": 2,
    "executive": 4,
    "planner": 5,
    "separation_monitor": 5,
    "time_scaling": 6,
}
KIND = {
    "spatial_reasoning": "perception",
    "executive": "executive",
    "planner": "motion",
    "time_scaling": "motion",
    "separation_monitor": "safety",
}


@dataclass
class Node:
    """One node of the folded view: its label and the systems folded into it."""

    label: str
    kind: str
    members: list[str] = field(default_factory=list)


@dataclass
class FoldedGraph:
    """The paper view: nodes by id and labelled edges (source, destination) -> signals."""

    nodes: dict[str, Node]
    edges: dict[tuple[str, str], list[str]]


def _hidden(system) -> bool:
    name, kind = system.get_name(), type(system).__name__
    return (
        kind in HIDDEN_TYPES
        or name.startswith(("log.", "probe.", "contact"))
        or name.endswith("_view")
        or name in ("hud", "visualizer")
    )


def _named_group(system) -> str | None:
    """The group a system's name or type puts it in; None when no rule applies."""
    name = system.get_name()
    if name in STATION_MEMBERS or "_position" in name or type(system).__name__ == "FramePosition":
        return STATION
    match = HUMAN.match(name)
    if match:
        return f"human_{match['who']}"
    if name in RANK or name.startswith(BEHAVIOR_PREFIX):
        return name  # a block of the paper's figure: always its own node
    return None


def _links(diagram) -> list[tuple[object, str, object, str]]:
    """(source system, output port name, destination system, input port name) per wire."""
    links = []
    for (dst, dst_port), (src, src_port) in diagram.connection_map().items():
        links.append(
            (
                src,
                src.get_output_port(src_port).get_name(),
                dst,
                dst.get_input_port(dst_port).get_name(),
            )
        )
    return links


def assign_groups(diagram) -> dict[str, str | None]:
    """System name -> group id of the paper view (None: folded away)."""
    systems = list(diagram.GetSystems())
    groups: dict[str, str | None] = {}
    for system in systems:
        name = system.get_name()
        groups[name] = None if _hidden(system) else _named_group(system)
    links = _links(diagram)
    # Connected groups of the other systems wired to nothing but the station are its parts.
    rest = {s.get_name() for s in systems if groups[s.get_name()] is None and not _hidden(s)}
    neighbours: dict[str, set[str]] = {name: set() for name in rest}
    for src, _, dst, _ in links:
        a, b = src.get_name(), dst.get_name()
        if a in rest:
            neighbours[a].add(b)
        if b in rest:
            neighbours[b].add(a)
    seen: set[str] = set()
    for start in sorted(rest):
        if start in seen:
            continue
        component, stack = set(), [start]
        while stack:
            name = stack.pop()
            if name in component:
                continue
            component.add(name)
            stack += [n for n in neighbours[name] if n in rest]
        seen |= component
        outside = {groups[n] for c in component for n in neighbours[c] if n not in rest}
        outside.discard(None)
        folded = outside == {STATION}
        for name in component:
            groups[name] = STATION if folded else name
    return groups


def _label(group: str) -> tuple[str, str]:
    """(label, kind) of a group id."""
    if group.startswith(BEHAVIOR_PREFIX):
        return group[len(BEHAVIOR_PREFIX) :].upper(), "behavior"
    if group.startswith("human_"):
        return f"human {group[len('human_') :]}", "human"
    if group == STATION:
        return "station (LWR arm + gripper)", "station"
    return group.replace("_", " "), KIND.get(group, "other")


def paper_graph(diagram) -> FoldedGraph:
    """The diagram folded into the paper's Figure 5 blocks (see the module docstring)."""
    groups = assign_groups(diagram)
    nodes: dict[str, Node] = {}
    for system in diagram.GetSystems():
        group = groups[system.get_name()]
        if group is None:
            continue
        if group not in nodes:
            nodes[group] = Node(*_label(group))
        nodes[group].members.append(system.get_name())
    edges: dict[tuple[str, str], list[str]] = {}
    for src, src_port, dst, _ in sorted(_links(diagram), key=lambda w: (w[0].get_name(), w[1])):
        a, b = groups[src.get_name()], groups[dst.get_name()]
        if a is None or b is None or a == b:
            continue
        signal = src.get_name() if src_port in GENERIC_PORTS else src_port
        labels = edges.setdefault((a, b), [])
        if signal not in labels:
            labels.append(signal)
    return FoldedGraph(nodes, edges)


def _rank(node_id: str, node: Node) -> int | None:
    """The node's column in the left-to-right flow; None for systems the view does not know."""
    if node.kind == "human":
        return 0
    if node.kind == "behavior":
        return 3
    return RANK.get(node_id)


def _quote(text: str) -> str:
    """A Graphviz string; `\\n` inside stays a line break."""
    return '"' + text.replace('"', '\\"') + '"'


def _members_line(node: Node) -> str:
    """The folded systems under a node's label, three per line (only for folded nodes)."""
    if len(node.members) < 2:
        return ""
    rows = [", ".join(node.members[i : i + 3]) for i in range(0, len(node.members), 3)]
    return NEWLINE + NEWLINE.join(rows)


def paper_dot(diagram) -> str:
    """Graphviz source of the paper view: behaviours in an "attentional system" cluster."""
    graph = paper_graph(diagram)
    lines = [
        "digraph attn_drake_paper {",
        '  rankdir=LR; newrank=true; nodesep=0.25; ranksep=0.6; fontname="Helvetica";',
        '  label="attentional architecture (Broquere et al. 2014, Fig. 5), '
        "from the diagram's wiring\"; labelloc=t; fontsize=16;",
        '  node [shape=box, style="rounded,filled", fontname="Helvetica", fontsize=12];',
        '  edge [fontname="Helvetica", fontsize=9, color="#555555"];',
    ]

    def node_line(node_id: str, node: Node) -> str:
        label = node.label + _members_line(node)
        return f"{_quote(node_id)} [label={_quote(label)}, fillcolor={_quote(STYLE[node.kind])}];"

    behaviors = {k: v for k, v in graph.nodes.items() if v.kind == "behavior"}
    if behaviors:
        lines.append("  subgraph cluster_attention {")
        lines.append('    label="attentional system (behaviours)"; style="rounded,dashed";')
        lines += [f"    {node_line(k, v)}" for k, v in behaviors.items()]
        lines.append("  }")
    lines += [f"  {node_line(k, v)}" for k, v in graph.nodes.items() if k not in behaviors]
    ranks = {k: _rank(k, v) for k, v in graph.nodes.items()}
    for rank in sorted({r for r in ranks.values() if r is not None}):
        same = " ".join(_quote(k) for k, r in ranks.items() if r == rank)
        lines.append(f"  {{rank=same; {same}}}")
    for (a, b), labels in graph.edges.items():
        attrs = f"label={_quote(NEWLINE.join(labels))}"
        if ranks[a] is not None and ranks[b] is not None and ranks[a] >= ranks[b]:
            attrs += ', constraint=false, color="#999999"'  # feedback: one cycle late
        lines.append(f"  {_quote(a)} -> {_quote(b)} [{attrs}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


def diagram_dot(diagram, view: str = "paper") -> str:
    """Graphviz source of `view`: "paper" (Figure 5, folded) or "full" (every system)."""
    if view == "paper":
        return paper_dot(diagram)
    if view == "full":
        return diagram.GetGraphvizString(max_depth=1)
    raise ValueError(f"unknown diagram view {view!r}; choose one of {', '.join(VIEWS)}")


def render(dot_text: str, out: Path) -> Path:
    """SVG at `out` through Graphviz's `dot`; the .dot source beside it when `dot` is missing
    or fails. Returns the path written."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    dot = shutil.which("dot")
    if dot is not None:
        try:
            subprocess.run(
                [dot, "-Tsvg", "-o", str(out)],
                input=dot_text.encode(),
                check=True,
                capture_output=True,
                timeout=60,
            )
            return out
        except (subprocess.CalledProcessError, subprocess.TimeoutExpired, OSError) as error:
            reason = getattr(error, "stderr", b"") or b""
            why = f"`dot` failed ({reason.decode(errors='replace').strip() or error})"
    else:
        why = "Graphviz `dot` not found"
    fallback = out.with_suffix(".dot")
    fallback.write_text(dot_text)
    print(f"attn-drake: {why}; wrote the .dot source", file=sys.stderr)
    return fallback
