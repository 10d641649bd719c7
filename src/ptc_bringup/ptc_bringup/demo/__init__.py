"""``ptc demo``: the closed-loop pick-and-place over ROS 2, recorded and analysed.

command      the ``ptc demo`` command line: start the nodes, follow the run, stop them
nodes        the four nodes and their parameters (the launch file starts the same list)
live_status  the nodes' /diagnostics statuses while the demo runs, and its live line
report       the summary of the run and whether its loop held
"""
