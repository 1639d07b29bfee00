"""Turns APF forces into a speed- and acceleration-limited reference per UAV.

The control structure of docs/architecture.md."""
