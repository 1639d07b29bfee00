"""Rewrite the channel tables of docs/flightlog.md from the code's channel table.

``python tools/flightlog_docs.py`` replaces everything from the first channel heading to the
end of the last channel's table with :func:`rrtapf_flight.flightlog.channels.channels_markdown`
(tests/flightlog/test_flightlog_docs.py checks that the two agree).
"""

from __future__ import annotations

import sys
from pathlib import Path

from rrtapf_flight.flightlog.channels import CHANNELS, channels_markdown

DOC = Path(__file__).resolve().parents[1] / "docs" / "flightlog.md"


def main() -> int:
    text = DOC.read_text(encoding="utf-8")
    first = text.index(f"### `{CHANNELS[0].topic}`")
    last = text.index(f"### `{CHANNELS[-1].topic}`")
    lines = text[last:].split("\n")
    i = next(k for k, line in enumerate(lines) if line.startswith("| field"))
    while i < len(lines) and lines[i].startswith("|"):
        i += 1
    end = last + len("\n".join(lines[:i]))
    DOC.write_text(text[:first] + channels_markdown().rstrip("\n") + text[end:], encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
