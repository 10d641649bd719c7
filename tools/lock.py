"""Write requirements.lock: every distribution pip installed in the venv, pinned exactly.

`pip freeze` is not usable here: the ROS wheels carry the egg-info of their own ROS build
(action_msgs, rclpy, ...), which freeze lists as distributions no index has.  Usage:
    .venv/bin/python tools/lock.py > requirements.lock
"""

import importlib.metadata

pins = set()
for distribution in importlib.metadata.distributions():
    name = distribution.metadata["Name"]
    installed_by_pip = (distribution.read_text("INSTALLER") or "").strip() == "pip"
    editable = "editable" in (distribution.read_text("direct_url.json") or "")
    if installed_by_pip and not editable and not name.lower().startswith("ptc"):
        pins.add(f"{name}=={distribution.version}")
print("\n".join(sorted(pins, key=str.lower)))
