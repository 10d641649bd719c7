"""Shared Baxter description, arm model, message conversions, MCAP recording and offline analysis for the prescribed-time controller suite."""
