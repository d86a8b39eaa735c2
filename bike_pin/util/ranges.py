"""Valid ranges of numeric options: the check and its text, written once.

:class:`Range` is used by the scenario options (:class:`bike_pin.scenarios.Option`)
and by every numeric command-line flag (:func:`number`, an argparse ``type=``);
the ranges of the study commands' flags are the constants below.  Below both
the CLI and the studies (standard library only), so each imports it without
importing the other, nor Dask.
"""
from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass


@dataclass(frozen=True)
class Range:
    """A set of valid values: finite, between two optional bounds, optionally not 0.

    Attributes
    ----------
    low, high : float or None
        Bounds, inclusive unless ``low_open`` / ``high_open``; ``None`` for no bound.
    low_open, high_open : bool
        The bound itself is excluded.
    nonzero : bool
        Zero is excluded.
    integer : bool
        The values are integers: the text shows the bounds as integers
        (``4294967295``, not ``4.29497e+09``).  :meth:`contains` does not test
        it; the caller converts first (:func:`number` with ``integer=True``).
    """

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    nonzero: bool = False
    integer: bool = False

    def contains(self, v: float) -> bool:
        """Whether ``v`` is valid: finite, not a denormal, within the bounds and, with ``nonzero``, not 0.

        A denormal (``0 < |v| < 2.2e-308``, e.g. ``1e-320``) is never a value anyone means.
        """
        return not (not math.isfinite(v) or (v != 0 and abs(v) < sys.float_info.min)
                    or (self.low is not None and (v < self.low or (self.low_open and v == self.low)))
                    or (self.high is not None and (v > self.high or (self.high_open and v == self.high)))
                    or (self.nonzero and v == 0))

    def text(self) -> str:
        """The range in words, e.g. ``"> 0 and <= 1000"``; ``"any finite number"`` without bounds."""
        parts = []
        if self.low is not None:
            parts.append(f"{'>' if self.low_open else '>='} {self._show(self.low)}")
        if self.high is not None:
            parts.append(f"{'<' if self.high_open else '<='} {self._show(self.high)}")
        if self.nonzero:
            parts.append("not 0")
        return " and ".join(parts) or ("any integer" if self.integer else "any finite number")

    def requirement(self, v: float, unit: str = "") -> str:
        """What ``v`` (rejected by :meth:`contains`) must be.

        :meth:`text` (with ``unit``), and, for a denormal, that it must not be one (``1e-320`` is
        rejected although it lies within ``>= -20 and <= 20``).
        """
        text = self.text() + (" " + unit if unit else "")
        if math.isfinite(v) and v != 0 and abs(v) < sys.float_info.min:
            text += f", and not a denormal (0 < |v| < {sys.float_info.min:.3g})"
        return text

    def _show(self, x: float) -> str:
        return str(int(x)) if self.integer else f"{x:g}"


def number(low: float | None = None, high: float | None = None, *, low_open: bool = False,
           high_open: bool = False, unit: str = "", integer: bool = False):
    """Argparse ``type=`` for a finite float (``integer``: an int) in a range (``low_open``: ``low`` excluded).

    The one helper for every numeric flag: its error names the valid range.
    """
    return in_range(Range(low, high, low_open=low_open, high_open=high_open, integer=integer), unit=unit)


def in_range(rng: Range, unit: str = ""):
    """Argparse ``type=`` for a value of ``rng`` (an int if ``rng.integer``), ``unit`` shown in its error.

    Its ``range_text`` attribute is ``rng.text()``.
    """
    text_of_range = rng.text()

    def conv(text: str):
        v = _integer(text) if rng.integer else finite_float(text)
        if not rng.contains(v):
            raise argparse.ArgumentTypeError(f"must be {rng.requirement(v, unit)}, got {text!r}")
        return v

    conv.range_text = text_of_range
    conv.__name__ = "integer" if rng.integer else "number"
    return conv


def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None


def finite_float(text: str) -> float:
    """Argparse ``type=`` for any finite float."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"must be finite: {text!r}")
    return v


#: Forward speeds every public function accepts [m/s] (the CLI's ``--speed`` range too): beyond
#: every bicycle, and far inside the range where the linear model's ``v**2`` terms overflow.
SPEED_LIMIT = 100.0

#: Ranges of the study commands' numeric options (checked before any work).
#: Local Dask worker processes: more than any one machine's cores.
WORKERS_MAX = 256
#: Collocation intervals of the gait optimization: 300 is the docs' setting; beyond a few
#: thousand, IPOPT's memory and time grow out of a command-line run.
NODES_RANGE = (2, 2000)
#: IPOPT iterations (and iterations per progress line).
MAX_ITER_RANGE = (1, 100_000)
#: Grid points per axis of the gait maps (20: the 400-point maps of the docs).
RESOLUTION_RANGE = (2, 200)
#: Seeds of Latin-hypercube samples (NumPy's ``default_rng`` takes non-negative integers).
SEED_RANGE = (0, 2 ** 32 - 1)
#: Largest number of points of one sweep (:data:`bike_pin.studies.sweep.MAX_POINTS`), here for
#: ``sweep --samples`` without importing Dask.
SWEEP_MAX_POINTS = 1_000_000
