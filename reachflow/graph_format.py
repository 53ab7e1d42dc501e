"""How ``reachflow graph`` shows a run graph: a text listing, JSON, or Graphviz ``dot``.

The dot form is what docs/architecture.md's picture is rendered from. Events are drawn
through one ``event bus`` node (that is how they travel: one ordered stream), every
other stream as an edge from the node producing it to each node consuming it.
"""

from __future__ import annotations

import json
from collections.abc import Sequence

from reachflow.graph import Node

_EVENT = "event:"


def format_text(name: str, nodes: Sequence[Node]) -> str:
    lines = [f"run graph of {name!r}, in the order a hand sample meets it:"]
    for node in nodes:
        lines.append(f"{node.name}: {node.type}")
        for label, values in (
            ("consumes", node.consumes),
            ("produces", node.produces),
            ("provides", node.provides),
            ("needs", node.needs),
            ("wants", node.wants),
        ):
            if values:
                lines.append(f"  {label:<9} {', '.join(values)}")
    return "\n".join(lines)


def format_json(name: str, nodes: Sequence[Node]) -> str:
    return json.dumps({"workcell": name, "nodes": [n.as_dict() for n in nodes]}, indent=2)


def format_dot(name: str, nodes: Sequence[Node]) -> str:
    """A left-to-right Graphviz digraph: data edges solid, service edges dashed."""
    lines = [
        f'digraph "{name}" {{',
        "  rankdir=LR;",
        '  node [shape=box, style="rounded,filled", fillcolor="#eef3fb", fontname="Helvetica"];',
        '  edge [fontname="Helvetica", fontsize=10];',
        '  bus [label="event bus", shape=cds, fillcolor="#fff4d6"];',
    ]
    for node in nodes:
        label = node.name if node.type == "core" else f"{node.name}\\n({node.type})"
        fill = ', fillcolor="#f2f2f2"' if node.type == "core" else ""
        lines.append(f'  "{node.name}" [label="{label}"{fill}];')
    for producer in nodes:
        events = [p.removeprefix(_EVENT) for p in producer.produces if p.startswith(_EVENT)]
        if events:
            lines.append(f'  "{producer.name}" -> bus [label="{", ".join(events)}"];')
        for stream in producer.produces:
            if stream.startswith(_EVENT):
                continue
            for consumer in nodes:
                if consumer is not producer and stream in consumer.consumes:
                    lines.append(f'  "{producer.name}" -> "{consumer.name}" [label="{stream}"];')
    for consumer in nodes:
        events = [c.removeprefix(_EVENT) for c in consumer.consumes if c.startswith(_EVENT)]
        if events:
            lines.append(f'  bus -> "{consumer.name}" [label="{", ".join(events)}"];')
    for consumer in nodes:
        for service in (*consumer.needs, *consumer.wants):
            for provider in nodes:
                if service in provider.provides:
                    lines.append(
                        f'  "{provider.name}" -> "{consumer.name}" '
                        f'[label="{service}", style=dashed];'
                    )
    lines.append("}")
    return "\n".join(lines) + "\n"
