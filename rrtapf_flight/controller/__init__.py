"""Turns APF forces into a speed- and acceleration-limited reference per UAV (design.md 4)."""
