"""Ground floor of the suite: Baxter description, arm model, conversions, recording, analysis."""
