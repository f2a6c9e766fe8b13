"""Task functions for the executor tests, in a light module: Dask workers import it without the test stack."""

from __future__ import annotations

from pathlib import Path


def square(x: int) -> int:
    """x^2; an odd x raises (an error of that item alone)."""
    if x % 2:
        raise ValueError(f"odd item {x}")
    return x * x


def marked_square(item: tuple[int, str, str]) -> int:
    """x^2 once the test lets it finish.

    First marks ``DIR/x.WORKERNAME.start`` (where it began) and sets the Dask event
    ``TOKEN-started-WORKERNAME``; then waits for the event ``TOKEN-release``, so the test decides
    whether its worker is killed in the middle of it, however fast or slow the machine.
    """
    from distributed import Event, get_worker

    x, folder, token = item
    name = get_worker().name
    (Path(folder) / f"{x}.{name}.start").touch()
    Event(f"{token}-started-{name}").set()
    if not Event(f"{token}-release").wait(300):
        raise TimeoutError("the test never released the task")
    return x * x
