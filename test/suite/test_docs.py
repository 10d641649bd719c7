"""The documentation: the node pages agree with the code, links resolve, the README is short.

The node pages' heads are generated from each node's ``PARAMETERS`` and ``TOPICS``
(:mod:`ptc_tools.node_docs`); a table changed without regenerating fails here.  The live
graph is checked against the same ``TOPICS`` tables by ``test_ros_nodes.py``.  The file
formats' examples (a task's waypoints, a sweep's spec) are taken from their pages and run
through the tools, so that a page cannot drift from what the tools accept.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from types import SimpleNamespace

import pyarrow.parquet as pq
import pytest
import yaml

from ptc_bringup.cli import main
from ptc_bringup.scenario_args import task_from_args
from ptc_msgs_util.arm_model import ArmModel
from ptc_msgs_util.gripper import GRIP, RELEASE
from ptc_tools import node_docs

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
#: A markdown link's target: [text](target).
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
#: The README: what it is, the two commands, a picture, where to go next.
README_MAX_LINES = 250
#: A fenced code block: its language and its text.
FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.S | re.M)


def _pages() -> list[Path]:
    return [ROOT / "README.md", *sorted(DOCS.rglob("*.md"))]


def code_blocks(page: Path, language: str) -> list[str]:
    """The text of each fenced block of ``page`` in ``language``, in order."""
    return [text for lang, text in FENCE.findall(page.read_text(encoding="utf-8"))
            if lang == language]


def page_example(page: Path, key: str) -> str:
    """The one YAML block of ``page`` that has a top-level ``key``."""
    found = [text for text in code_blocks(page, "yaml")
             if re.search(rf"^{re.escape(key)}:", text, re.M)]
    assert len(found) == 1, f"{page.relative_to(ROOT)}: {len(found)} YAML blocks with {key}:"
    return found[0]


def test_the_node_pages_match_the_code():
    assert node_docs.stale_pages() == [], "run: python -m ptc_tools.node_docs"


def test_a_changed_table_makes_its_page_stale(tmp_path, monkeypatch):
    for node in node_docs.NODES:
        source = DOCS / "nodes" / f"{node.name}.md"
        (tmp_path / source.name).write_text(source.read_text(encoding="utf-8"),
                                            encoding="utf-8")
    assert node_docs.stale_pages(tmp_path) == []
    tables = __import__(node_docs.NODES[0].tables, fromlist=["PARAMETERS"])
    first = tables.PARAMETERS[0]
    changed = type(first)(first.name, first.default, first.description + " (changed)")
    monkeypatch.setattr(tables, "PARAMETERS", (changed, *tables.PARAMETERS[1:]))
    assert node_docs.stale_pages(tmp_path) == [str(tmp_path / f"{node_docs.NODES[0].name}.md")]


def test_regenerating_keeps_what_was_written_by_hand(tmp_path):
    node = node_docs.NODES[0]
    existing = (DOCS / "nodes" / f"{node.name}.md").read_text(encoding="utf-8")
    hand = existing.split(node_docs.HAND_WRITTEN_MARKER, 1)[1]
    assert "## Behaviours" in hand
    stale = "# old head\n\n" + node_docs.HAND_WRITTEN_MARKER + hand
    assert node_docs.page(node, stale) == existing


def test_every_node_has_a_page_that_lists_all_its_parameters_and_topics():
    for node in node_docs.NODES:
        text = (DOCS / "nodes" / f"{node.name}.md").read_text(encoding="utf-8")
        tables = __import__(node.tables, fromlist=["PARAMETERS", "TOPICS"])
        for spec in tables.PARAMETERS:
            assert f"| `{spec.name}` |" in text, (node.name, spec.name)
        for topic in tables.TOPICS:
            assert f"| `{topic.name}` |" in text, (node.name, topic.name)


@pytest.mark.parametrize("page", _pages(), ids=lambda path: str(path.relative_to(ROOT)))
def test_relative_links_resolve(page):
    text = page.read_text(encoding="utf-8")
    for target in LINK.findall(text):
        if re.match(r"[a-z]+://|#|mailto:", target):
            continue
        path = (page.parent / target.split("#")[0]).resolve()
        assert path.exists(), f"{page.relative_to(ROOT)}: broken link {target}"


def test_the_readme_is_short_and_leads_to_every_page():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert readme.count("\n") <= README_MAX_LINES
    assert "make demo" in readme and "make test" in readme
    linked = {(ROOT / target).resolve() for target in LINK.findall(readme)}
    for page in sorted(DOCS.rglob("*.md")):
        assert page.resolve() in linked, f"the README does not lead to {page.relative_to(ROOT)}"


def test_a_newcomer_reaches_the_law_the_robots_loop_and_the_recorder_in_two_links():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    for page, code in (("docs/law.md", "src/ptc_controller/ptc_controller/law.py"),
                       ("docs/nodes/baxter_sim.md", "src/ptc_baxter_sim/ptc_baxter_sim/node.py"),
                       ("docs/nodes/recorder.md",
                        "src/ptc_msgs_util/ptc_msgs_util/ros/recorder.py")):
        assert f"]({page})" in readme, page
        text = (ROOT / page).read_text(encoding="utf-8")
        targets = {(ROOT / page).parent.joinpath(t).resolve() for t in LINK.findall(text)}
        assert (ROOT / code).resolve() in targets, (page, code)


def test_the_task_pages_example_passes_the_tools_torque_rule_and_runs(tmp_path, capsys):
    """docs/task-and-payload.md's waypoint file: no warning of any command, and it runs."""
    text = page_example(DOCS / "task-and-payload.md", "waypoints")
    path = tmp_path / "my_task.yaml"
    path.write_text(text, encoding="utf-8")
    model = ArmModel()
    task, warnings = task_from_args(SimpleNamespace(waypoints=str(path)), model)
    assert warnings == []  # limits, the 80 % torque margin, events while moving
    assert [event.action for event in task.gripper_events] == [GRIP, RELEASE]
    assert any((a == b).all() for a, b in zip(task.reference.positions,
                                              task.reference.positions[1:], strict=False))
    # The same check refuses the upper arm held out (the page's old example): it bites.
    held_out = text.replace("[0.092, -1.381, 0.038, 1.731, -0.008, 1.221, 0.132]",
                            "[0.0, -0.55, 0.0, 1.2, 0.0, 0.9, 0.0]")
    assert held_out != text
    path.write_text(held_out, encoding="utf-8")
    assert any("right_s1 needs" in warning for warning in
               task_from_args(SimpleNamespace(waypoints=str(path)), model)[1])
    path.write_text(text, encoding="utf-8")
    assert main(["simulate", "--waypoints", str(path), "--payload-kg", "0.5"]) == 0
    printed = capsys.readouterr()
    assert "warning" not in printed.err and "note:" not in printed.out


def test_the_sweep_pages_example_spec_runs_through_ptc_sweep(tmp_path, capsys):
    """docs/simulate-and-sweep.md's spec: ``ptc sweep`` runs it, as many runs as it says."""
    page = DOCS / "simulate-and-sweep.md"
    text = page_example(page, "grid")
    document = yaml.safe_load(text)
    runs = document.get("samples", 1) * math.prod(len(values) for values in
                                                  document.get("grid", {}).values())
    assert f"= {runs} runs" in page.read_text(encoding="utf-8")  # what the page promises
    spec = tmp_path / "my_sweep.yaml"
    spec.write_text(text, encoding="utf-8")
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "-o", str(out), "--workers", "1", "--no-figures"]) == 0
    printed = capsys.readouterr()
    assert f"({runs} runs)" in printed.out and "warning" not in printed.err
    table = pq.read_table(out / "runs.parquet")
    assert table.num_rows == runs
    assert set(table.column("gain_schedule").to_pylist()) == {"clipped", "fixed"}
    assert table.column("problems").to_pylist() == [""] * runs
    after_t = table.column("max_abs_error_after_T_deg").to_pylist()
    assert not any(math.isnan(value) for value in after_t)  # the runs pass T
