"""Numeric command-line options that refuse bad numbers where they enter.

``Bounded(float, low=0.0, low_open=True)`` is an argparse ``type=``: it turns the option's text into an int or
a float and raises :class:`argparse.ArgumentTypeError` unless the number is finite (not NaN, not +-inf) and
inside its interval, so argparse itself exits with status 2 and a message naming the option, e.g.
``wrt-drake simulate: error: argument --target-success: must be in (0, 1], got 1.5``. No command starts on a
number it cannot use.

The ready-made domains below (:data:`PROBABILITY`, :data:`SEARCH_DEPTH`, :data:`SEED`, ...) are the ones the
commands share; each option that has no natural bound still gets a generous one (a week of robot time, a
million trials), so that a typo of a few orders of magnitude is an error instead of a run that never ends.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass

#: Seeds are non-negative and fit a signed 64-bit integer (the trial tables store them as int64).
MAX_SEED = 2 ** 63 - 1
#: The deepest lookahead a command accepts (the paper searches to depth 3; each level multiplies the cost).
MAX_SEARCH_DEPTH = 5


@dataclass(frozen=True)
class Bounded:
    """An argparse ``type``: a finite ``kind`` (int or float) in the interval from ``low`` to ``high``.

    ``None`` leaves that end open to infinity (the number must still be finite); ``low_open``/``high_open``
    exclude the end itself: ``Bounded(float, 0.0, 1.0, low_open=True)`` is the interval (0, 1]."""

    kind: type = float
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False

    @property
    def __name__(self) -> str:   # argparse names the type in its messages
        return self.kind.__name__

    def interval(self) -> str:
        """The domain as it reads in a message: ``(0, 1]``, ``[1, 5]``, ``[0, inf)``."""
        def show(end):
            return f"{end}" if self.kind is int else f"{end:g}"
        low = "-inf" if self.low is None else show(self.low)
        high = "inf" if self.high is None else show(self.high)
        return (f"{'(' if self.low_open or self.low is None else '['}{low}, "
                f"{high}{')' if self.high_open or self.high is None else ']'}")

    def problem(self, value) -> str | None:
        """Why ``value`` is refused, or None if it is in the domain."""
        if not math.isfinite(value):
            return "must be a finite number"
        too_low = self.low is not None and (value < self.low or (self.low_open and value == self.low))
        too_high = self.high is not None and (value > self.high or (self.high_open and value == self.high))
        return f"must be in {self.interval()}" if too_low or too_high else None

    def __call__(self, text: str):
        try:
            value = self.kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected {'a whole number' if self.kind is int else 'a number'}, got {text!r}") from None
        problem = self.problem(value)
        if problem:
            raise argparse.ArgumentTypeError(f"{problem}, got {text}")
        return value


#: A target success probability, in (0, 1].
PROBABILITY = Bounded(float, 0.0, 1.0, low_open=True)
#: A lookahead search depth, 1 to :data:`MAX_SEARCH_DEPTH`.
SEARCH_DEPTH = Bounded(int, 1, MAX_SEARCH_DEPTH)
#: A seed for every random draw.
SEED = Bounded(int, 0, MAX_SEED)
#: A finite number of either sign (e.g. an offset, checked against the scenario afterwards).
FINITE = Bounded(float)
