"""Offline planning: RRT (eqs. 1-2) and Catmull-Rom smoothing (eq. 3), pure and seeded."""
