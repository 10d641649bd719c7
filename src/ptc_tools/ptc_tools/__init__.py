"""Tools that load, flood and measure the suite: apart from what a user's robot needs.

- :mod:`ptc_tools.visitors`: traffic generators standing in for people and their tools on
  the suite's graph (readers, commanders, floods), for the tests and ``ptc bench loop``.
- :mod:`ptc_tools.naive_echo`: the baselines a loop is measured against (a naive rclpy echo,
  the suite's own path with no work, a bare UDP echo).
- :mod:`ptc_tools.bench`: the ``ptc bench`` command (offline, loop, sweep), added to ``ptc``
  through the ``ptc.commands`` entry point (the product's command line imports no tool).
- :mod:`ptc_tools.process_cpu`, :mod:`ptc_tools.timing`: CPU per process, time per call.

This package sits above ``ptc_bringup``: it may import every package of the suite, and none
imports it.
"""
