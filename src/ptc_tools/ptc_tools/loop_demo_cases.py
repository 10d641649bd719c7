"""``ptc bench loop``'s suite cases: one ``ptc demo`` run, alone, recorded, in company, flooded.

The visitors of "in company" and the flood are :mod:`ptc_tools.visitors`; a demo that fails
still gives the loop statistics its bag recorded.
"""

from __future__ import annotations

import json
import random
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from ptc_bringup import launcher
from ptc_msgs_util.loop_summary import LoopSummary
from ptc_tools import visitors
from ptc_tools.foxglove_client import FoxgloveClient, free_port
from ptc_tools.process_cpu import CPU_WARMUP_S, cores_of

#: Wall-clock allowance of one suite run beyond its duration (start-up, analysis).
RUN_ALLOWANCE_S = 180.0


def lost_total(lost_messages: dict | None) -> int | None:
    """The suite's publishers' messages lost over every topic (None: not recorded)."""
    return None if not lost_messages else int(sum(lost_messages.values()))


def suite_loop(seconds: float, record: bool, company: bool = False,
               flood: bool = False, lockstep: bool = False, live: bool = False) -> dict:
    """One ``ptc demo`` run, with the visitors of "in company" or the malformed flood.

    Live: ``--live``, and a Foxglove client that subscribes to every channel and reads all
    it gets from the loop's start (:class:`LiveClient`; its counts in ``visitors``).

    Company: a best-effort reader of states and commands and a graph visitor (a new
    participant a second) from start-up, and a slow reliable reader (10 ms per message)
    joining twice once the loop runs.  Flood: ~4000 malformed messages a second from the
    moment the loop runs to the end.  A demo that fails (its analysis included) still gives
    the loop statistics its bag recorded, with the reason in ``failed``.
    """
    with tempfile.TemporaryDirectory() as directory:
        domain = random.randint(1, 101)
        env = launcher.ros_environment(domain, localhost_only=True)
        logs = Path(directory) / "visitors"
        summary = Path(directory) / "summary.json"
        command = [sys.executable, "-m", "ptc_bringup.cli", "demo", "--duration", str(seconds),
                   "--no-plots", "--output", str(Path(directory) / "run"), "--json",
                   str(summary), "--domain-id", str(domain)]
        if not record:
            command.append("--no-record")
        if lockstep:
            command.append("--lockstep")
        port = free_port()
        if live:
            command += ["--live", "--live-port", str(port)]
        lifetime = seconds + RUN_ALLOWANCE_S  # stopped when the demo is done
        started: dict[str, subprocess.Popen] = {}
        demo = None
        client = LiveClient(port) if live else None
        try:
            if company:
                for kind in ("best-effort-reader", "graph-visitor"):
                    started[kind] = visitors.start_visitor(kind, env, logs / f"{kind}.log",
                                                           duration=lifetime)
            demo = launcher.DemoProcess(command)
            running = demo.wait_running(RUN_ALLOWANCE_S)
            if client is not None and running:
                client.start()
            if (company or flood) and running:
                if company:
                    visit = max(1.0, (seconds - 4.0) / 2)
                    started["slow-reader"] = visitors.start_visitor(
                        "slow-reader", env, logs / "slow-reader.log", callback_s=0.010,
                        join_after=1.0, duration=visit, repeat=2, gap=1.0)
                if flood:
                    started["malformed-flood"] = visitors.start_visitor(
                        "malformed-flood", env, logs / "malformed-flood.log",
                        duration=lifetime, rate=FLOOD_RATE)
            cpu = {}
            if running:
                time.sleep(CPU_WARMUP_S)
                cpu = cores_of(launcher.child_pids(demo.process.pid), seconds)
            code = demo.finish(lifetime)
        finally:
            for process in started.values():
                visitors.stop_visitor(process)
            if demo is not None:
                demo.stop()
            if client is not None:
                client.stop()
        reports = {kind: visitors.final_report(logs / f"{kind}.log") for kind in started}
        if client is not None:
            reports["foxglove-client"] = client.report()
        if code == 0 and summary.is_file():
            result = json.loads(summary.read_text())
            return {"loop": result["loop"], "lost": lost_total(result.get("lost_messages")),
                    "visitors": reports, "scheduling": scheduling_of(result.get("statuses")),
                    "cpu": cpu}
        failure = {"failed": f"ptc demo exited with {code}: {demo.tail()}", "visitors": reports}
        robot_log = Path(directory) / "run" / "logs" / "baxter_sim.log"
        if robot_log.is_file():
            failure["failed"] += f" | baxter_sim: {_last_line(robot_log)}"
        statuses = _recorded_statuses(Path(directory) / "run" / "bag") if record else {}
        if statuses:
            failure["loop"] = LoopSummary.from_statuses(statuses).to_dict()
            failure["scheduling"] = scheduling_of(statuses)
        return failure


class LiveClient:
    """A Foxglove client in a thread: every channel subscribed, every message read."""

    def __init__(self, port: int) -> None:
        self.port = port
        self.messages = 0
        self.error: str | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._follow, daemon=True)

    def start(self) -> None:
        self._thread.start()

    def _follow(self) -> None:
        try:
            client = FoxgloveClient.connect(self.port, timeout_s=30.0, wanted=8)
            client.subscribe_all()
            while not self._stop.is_set():
                self.messages += len(client.collect(0.5))
            client.close()
        except Exception as error:  # a report, not a crash of the benchmark
            self.error = f"{type(error).__name__}: {error}"

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=10.0)

    def report(self) -> dict:
        return {"messages": self.messages, **({"error": self.error} if self.error else {})}


def _last_line(path: Path) -> str:
    lines = path.read_text(errors="replace").strip().splitlines()
    return lines[-1][:300] if lines else "(empty log)"


def _recorded_statuses(bag: Path) -> dict[str, dict[str, str]]:
    """The last /diagnostics status of each reporter in a bag ({} if there is none)."""
    from ptc_msgs_util import baxter
    from ptc_msgs_util.bag import BagReadError
    from ptc_msgs_util.bag.source import open_bag

    try:
        opened = open_bag(bag)
    except (BagReadError, OSError):
        return {}
    recorded = opened.messages(baxter.TOPIC_DIAGNOSTICS)
    if recorded is None:
        return {}
    latest: dict[str, dict[str, str]] = {}
    for raw in recorded.raw:
        for status in opened.deserialize(raw, recorded.msgtype).status:
            latest[status.name] = {pair.key: pair.value for pair in status.values}
    return latest


def scheduling_of(statuses: dict | None) -> str:
    """What the loop processes ran with, as their statuses say ('' if they do not)."""
    found = [f"{name.split(':')[0]} {values['scheduling']}"
             for name, values in (statuses or {}).items()
             if isinstance(values, dict) and values.get("scheduling")]
    return ", ".join(found)


#: Malformed messages a second of the flood case.
FLOOD_RATE = 4000.0
