"""The documentation: the node pages agree with the code, links resolve, the README is short.

The node pages' heads are generated from each node's ``PARAMETERS`` and ``TOPICS``
(:mod:`ptc_tools.node_docs`); a table changed without regenerating fails here.  The live
graph is checked against the same ``TOPICS`` tables by ``test_ros_nodes.py``.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from ptc_tools import node_docs

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
#: A markdown link's target: [text](target).
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
#: The README: what it is, the two commands, a picture, where to go next.
README_MAX_LINES = 250


def _pages() -> list[Path]:
    return [ROOT / "README.md", *sorted(DOCS.rglob("*.md"))]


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
