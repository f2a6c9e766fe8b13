"""The bounds of the command line's numbers, checked while the arguments are parsed.

Each bounded option's ``type`` is a ``Bounded`` (``--samples``,
``--budget``, ``--workers``, ``--seed``, ``--max-sessions``): a value
outside its range ends the command at once with exit status 2 and a message
that names the option and the limit in words (``argument --samples: at most
100000 points, got 10000000``), before any file is read or any process
started.  Each option's ``--help`` states its range.  Light on purpose
(``--help`` imports it): the standard library only.
"""

from __future__ import annotations

import argparse
import os
from dataclasses import dataclass

#: Points of ``graspless map`` (each a search of its own; 10 million took 4.7 GB in 10 s).
MAX_SAMPLES = 100_000
#: Solves ``graspless place`` may spend (the default is 2000).
MAX_BUDGET = 100_000
#: Local Dask worker processes: twice the cores, at least 4 (each process holds its own solver and memory).
MAX_WORKERS = max(4, 2 * (os.cpu_count() or 1))
#: Ports a server may listen on (0: any free one).
MAX_PORT = 65535
#: Seeds: what numpy's and pycma's generators take alike (32 bits, unsigned).
MAX_SEED = 2**32 - 1


@dataclass(frozen=True)
class Bounded:
    """An argparse ``type``: a whole number from ``lo`` to ``hi``, ``unit`` naming what it counts."""

    lo: int
    hi: int
    unit: str

    def __call__(self, text: str) -> int:
        """Return the number ``text`` spells, or raise ``argparse.ArgumentTypeError`` saying the limit."""
        try:
            value = int(text.strip(), 10)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a whole number, got {text[:40]!r}") from None
        if value < self.lo:
            raise argparse.ArgumentTypeError(f"must be {self.lo} or more, got {value}")
        if value > self.hi:
            raise argparse.ArgumentTypeError(f"at most {self.hi} {self.unit}, got {value}")
        return value


SAMPLES = Bounded(1, MAX_SAMPLES, "points")
BUDGET = Bounded(1, MAX_BUDGET, "solves")
WORKERS = Bounded(0, MAX_WORKERS, "worker processes (twice the cores, at least 4)")
SEED = Bounded(0, MAX_SEED, "as a seed (32 bits)")
PORT = Bounded(0, MAX_PORT, "as a port")


def workers_help(default: str = "one per core") -> str:
    """Return the help of ``--workers``: what it does, its default and its range."""
    return f"local worker processes (default: {default}; 0: in this process; at most {MAX_WORKERS})"


__all__ = [
    "BUDGET",
    "MAX_BUDGET",
    "MAX_PORT",
    "MAX_SAMPLES",
    "MAX_SEED",
    "MAX_WORKERS",
    "PORT",
    "SAMPLES",
    "SEED",
    "WORKERS",
    "Bounded",
]
