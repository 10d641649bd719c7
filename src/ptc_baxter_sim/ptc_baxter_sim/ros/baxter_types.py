"""Baxter's own message types (``baxter_core_msgs``), from the user's workspace."""

from __future__ import annotations

import importlib

from ptc_msgs_util.errors import ParameterError


def load_baxter_type(name: str):
    """``baxter_core_msgs.msg.<name>`` (from the user's workspace), or a clear error."""
    try:
        return getattr(importlib.import_module("baxter_core_msgs.msg"), name)
    except (ImportError, AttributeError) as error:
        raise ParameterError("command_type 'baxter_core_msgs' needs the baxter_core_msgs package "
                         f"with {name} (source its workspace first): {error}") from None
