"""Simulated Baxter right arm on the real robot's topics and behaviours, stepped at 1 kHz."""
