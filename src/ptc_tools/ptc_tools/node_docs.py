"""``docs/nodes/<node>.md``: each node's page, generated from its parameter and topic tables.

A page's head (how to run it, its parameters, its topics and services, its input limits) is
generated from the node's ``PARAMETERS`` (:class:`~ptc_msgs_util.parameters.ParameterSpec`),
``TOPICS`` (:class:`~ptc_msgs_util.interfaces.TopicSpec`) and ``LIMITS``
(:class:`~ptc_msgs_util.boundary.Limits`); what follows the marker line is written by
hand (the node's behaviours) and kept as it is.  ``python -m ptc_tools.node_docs`` rewrites
the heads; ``--check`` says which pages differ from the code (the test suite runs it).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from dataclasses import dataclass
from pathlib import Path

from ptc_msgs_util.boundary import Limits
from ptc_msgs_util.interfaces import PUBLISHES, SERVES, SUBSCRIBES, TopicSpec
from ptc_msgs_util.parameters import ParameterSpec

#: Where the generated head of a page ends; below it, the page is written by hand.
HAND_WRITTEN_MARKER = "<!-- Generated above from the code (python -m ptc_tools.node_docs); " \
    "written by hand below. -->"
DOCS_NODES = Path(__file__).resolve().parents[3] / "docs" / "nodes"


@dataclass(frozen=True)
class NodeDoc:
    """A node the suite ships: where its tables and its source are."""

    name: str
    package: str
    executable: str
    tables: str  # module holding SUMMARY, PARAMETERS, TOPICS and LIMITS
    source: str  # the node's module, relative to the repository


NODES = (
    NodeDoc("baxter_sim", "ptc_baxter_sim", "baxter_sim", "ptc_baxter_sim.parameters",
            "src/ptc_baxter_sim/ptc_baxter_sim/node.py"),
    NodeDoc("pt_controller", "ptc_controller", "pt_controller", "ptc_controller.parameters",
            "src/ptc_controller/ptc_controller/node.py"),
    NodeDoc("pick_and_place", "ptc_trajectory", "pick_and_place", "ptc_trajectory.node",
            "src/ptc_trajectory/ptc_trajectory/node.py"),
    NodeDoc("recorder", "ptc_msgs_util", "recorder", "ptc_msgs_util.ros.recorder",
            "src/ptc_msgs_util/ptc_msgs_util/ros/recorder.py"),
    NodeDoc("live_view", "ptc_msgs_util", "live_view", "ptc_msgs_util.ros.live_view",
            "src/ptc_msgs_util/ptc_msgs_util/ros/live_view.py"),
)


def _cell(text: object) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _default(value: object) -> str:
    return "`\"\"`" if value == "" else f"`{value}`"


def _limits(spec: ParameterSpec) -> str:
    if spec.choices:
        return ", ".join(f"`{choice}`" for choice in spec.choices)
    if spec.minimum is None and spec.maximum is None:
        return ""
    low = "-inf" if spec.minimum is None else f"{spec.minimum:g}"
    high = "inf" if spec.maximum is None else f"{spec.maximum:g}"
    return f"[{low}, {high}]"


def _topic_rows(topics: tuple[TopicSpec, ...], role: str) -> list[str]:
    rows = []
    for topic in topics:
        if topic.role != role:
            continue
        kind = f"`{topic.type}`" + (f" (Baxter's types: `{topic.baxter_type}`)"
                                    if topic.baxter_type else "")
        when = f" Only with {topic.condition}." if topic.condition else ""
        rows.append(f"| `{topic.name}` | {kind} | {_cell(topic.description)}.{when} |")
    return rows


def generated_head(node: NodeDoc) -> str:
    """The generated part of a node's page, from its tables."""
    tables = importlib.import_module(node.tables)
    parameters: tuple[ParameterSpec, ...] = tables.PARAMETERS
    topics: tuple[TopicSpec, ...] = tables.TOPICS
    lines = [f"# `{node.name}`", "", tables.SUMMARY, "",
             "```bash", f"ros2 run {node.package} {node.executable} --ros-args -p name:=value",
             "```", "", f"Source: [`{node.source}`](../../{node.source}); tables: "
             f"`{node.tables}` (`PARAMETERS`, `TOPICS`, `LIMITS`).", "", "## Parameters", "",
             "| name | default | range | set | meaning |", "|---|---|---|---|---|"]
    for spec in parameters:
        lines.append(f"| `{spec.name}` | {_cell(_default(spec.default))} | {_limits(spec)} | "
                     f"{'start-up' if spec.read_only else 'any time'} | "
                     f"{_cell(spec.description)} |")
    for role, title in ((PUBLISHES, "Publishes"), (SUBSCRIBES, "Subscribes to"),
                        (SERVES, "Services")):
        rows = _topic_rows(topics, role)
        if rows:
            lines += ["", f"## {title}", "", "| name | type | what |", "|---|---|---|", *rows]
    lines += _limit_rows(tables.LIMITS)
    return "\n".join(lines) + "\n"


def _limit_rows(limits: Limits) -> list[str]:
    """The input limits: what each input may hold before it is read, and why."""
    lines = ["", "## Input limits", "",
             "What each input may hold, checked before it is read (the node's `LIMITS`): past "
             "a limit a message is refused, counted (`rejected_<input>` and `rejections` in "
             "the node's `/diagnostics` status), logged at most once a second, never applied "
             "([ros-nodes.md](../ros-nodes.md#what-the-nodes-refuse)).", "",
             "| input | limit | value | why |", "|---|---|---|---|"]
    for row in limits.table:
        value = f"{row.value:g}" if isinstance(row.value, float) else str(row.value)
        lines.append(f"| `{row.topic}` | {row.name} | {value} {row.unit} | "
                     f"{_cell(row.description)} |")
    return lines


def page(node: NodeDoc, existing: str | None) -> str:
    """The page: the generated head, the marker, and the hand-written part kept."""
    hand = ""
    if existing is not None and HAND_WRITTEN_MARKER in existing:
        hand = existing.split(HAND_WRITTEN_MARKER, 1)[1]
    return f"{generated_head(node)}\n{HAND_WRITTEN_MARKER}{hand or chr(10)}"


def stale_pages(directory: Path = DOCS_NODES) -> list[str]:
    """The pages whose generated part differs from the code (or that are missing)."""
    stale = []
    for node in NODES:
        path = directory / f"{node.name}.md"
        existing = path.read_text(encoding="utf-8") if path.exists() else None
        if existing != page(node, existing):
            stale.append(str(path))
    return stale


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ptc_tools.node_docs",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true",
                        help="only say which pages differ from the code (exit 1 if any)")
    parser.add_argument("--directory", type=Path, default=DOCS_NODES)
    args = parser.parse_args(argv)
    if args.check:
        stale = stale_pages(args.directory)
        for path in stale:
            print(f"{path}: differs from the code; run python -m ptc_tools.node_docs")
        return 1 if stale else 0
    args.directory.mkdir(parents=True, exist_ok=True)
    for node in NODES:
        path = args.directory / f"{node.name}.md"
        existing = path.read_text(encoding="utf-8") if path.exists() else None
        path.write_text(page(node, existing), encoding="utf-8")
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
