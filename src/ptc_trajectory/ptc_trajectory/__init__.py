"""Pick-and-place joint reference for Baxter's right arm, as C2 piecewise quintics."""
