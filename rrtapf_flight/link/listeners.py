"""A set of callbacks that one thread adds to while another calls them.

The tuple is replaced whole on every change, so the calling thread (cflib's receive thread, a
link's watchdog) iterates a stable one without a lock. A listener that raises is counted (and
the first one logged); it never stops the others.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

logger = logging.getLogger(__name__)


class Listeners:
    def __init__(self, what: str) -> None:
        self.what = what
        """Named in the log line of the first failure."""
        self._items: tuple[Callable[..., Any], ...] = ()
        self.errors = 0

    @property
    def empty(self) -> bool:
        """No listener registered (a caller may skip preparing what nobody would receive)."""
        return not self._items

    def add(self, listener: Callable[..., Any]) -> None:
        self._items = (*self._items, listener)

    def remove(self, listener: Callable[..., Any]) -> None:
        self._items = tuple(x for x in self._items if x != listener)

    def __call__(self, *args: Any) -> None:
        for listener in self._items:
            try:
                listener(*args)
            except Exception:  # one bad listener must not starve the others or the link
                self.errors += 1
                if self.errors == 1:
                    logger.exception("%s listener failed", self.what)
