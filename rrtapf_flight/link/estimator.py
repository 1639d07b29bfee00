"""The bounded wait for the Kalman estimator to settle after a reset.

Same criterion as cflib's ``utils/reset_estimator.py``: over the last ``window`` samples of
``kalman.varPX``, ``varPY`` and ``varPZ``, max - min < ``threshold`` for all three. cflib's loop has
no timeout and reports by ``print``; this one gives up after ``timeout_s`` with a
:class:`LinkError` that says what it saw.
"""

from __future__ import annotations

import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

from rrtapf_flight.errors import LinkError

VARIANCE_VARIABLES = ("kalman.varPX", "kalman.varPY", "kalman.varPZ")


@dataclass(frozen=True)
class Convergence:
    samples: int
    variance: tuple[float, float, float]


def spans(history: deque[tuple[float, float, float]]) -> tuple[float, float, float]:
    """max - min of each axis over the history."""
    xs, ys, zs = zip(*history, strict=True)
    return (max(xs) - min(xs), max(ys) - min(ys), max(zs) - min(zs))


def wait_for_variance_convergence(
    *,
    start_block: Callable[[Callable], None],
    window: int,
    threshold: float,
    deadline_s: float,
    timeout_s: float,
    clock: Callable[[], float],
    who: str,
) -> Convergence:
    """Start the variance block with ``start_block(on_data)`` and wait until the last ``window``
    samples have settled, or raise :class:`LinkError` at ``deadline_s`` (``clock`` time; the
    message calls it ``timeout_s`` after the reset)."""
    if window < 2:
        raise LinkError(f"{who}: variance window must be >= 2 samples, got {window}")
    history: deque[tuple[float, float, float]] = deque(maxlen=window)
    cond = threading.Condition()
    count = [0]

    def on_data(_timestamp_ms: int, data: dict, _conf: object) -> None:
        sample = tuple(float(data[name]) for name in VARIANCE_VARIABLES)
        with cond:
            history.append(sample)  # type: ignore[arg-type]
            count[0] += 1
            cond.notify_all()

    def settled() -> bool:
        return len(history) == window and max(spans(history)) < threshold

    start_block(on_data)
    with cond:
        while not settled():
            remaining_s = deadline_s - clock()
            if remaining_s <= 0:
                break
            cond.wait(remaining_s)
        if settled():
            return Convergence(samples=count[0], variance=history[-1])
        if not history:
            raise LinkError(
                f"{who}: estimator reset: no kalman.varP* samples within {timeout_s:.1f} s"
            )
        sx, sy, sz = spans(history)
        last = history[-1]
        raise LinkError(
            f"{who}: estimator did not converge within {timeout_s:.1f} s "
            f"({count[0]} samples; spread over the last {len(history)} of varPX/PY/PZ "
            f"{sx:.2g}/{sy:.2g}/{sz:.2g}, needs < {threshold:g}; last {last[0]:.2g}/"
            f"{last[1]:.2g}/{last[2]:.2g})"
        )
