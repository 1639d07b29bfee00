"""The improved artificial potential field (eqs. 4-11), vectorised over all robots."""
