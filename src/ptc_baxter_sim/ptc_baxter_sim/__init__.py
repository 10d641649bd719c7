"""Simulated Baxter right arm with the real robot's joint-command topics and behaviours, stepped at 1 kHz."""
