"""``on_tick`` callbacks for flights in tests."""

from __future__ import annotations

from collections.abc import Callable


def once_from(first_tick: int, action: Callable[[], None]) -> Callable[[int], None]:
    """An ``on_tick(tick)`` callback that runs ``action()`` once, at the first tick numbered
    ``first_tick`` or later. Not ``tick == first_tick``: a tick that overruns makes the
    schedule skip the numbers of the deadlines it missed (``RateSchedule``), so under load
    that very tick may never run and the fault would never be injected."""
    done = []

    def on_tick(tick: int) -> None:
        if tick >= first_tick and not done:
            done.append(tick)
            action()

    return on_tick
