"""The ptc command line: offline closed loop, demo launcher, bag analysis."""
