"""One ``__exit__`` for the objects that ``with`` closes (links, swarms, the flight log)."""

from __future__ import annotations

from types import TracebackType


class ClosedOnExit:
    """Leaving a ``with`` block calls :meth:`close` (the subclass defines ``__enter__`` and
    ``close``); exceptions propagate."""

    def close(self) -> None:
        raise NotImplementedError

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
