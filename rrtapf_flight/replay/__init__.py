"""Log replay (issue 5): the flight report, metrics, re-run, export of a flight log.

See docs/replay.md."""
