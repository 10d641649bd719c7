"""Clipped prescribed-time trajectory-tracking controller node for Baxter's right arm (Pinocchio dynamics)."""
