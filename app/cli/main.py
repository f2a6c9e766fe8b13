"""The ``graspless`` command: a table of subcommands, each in its own module.

``graspless --version`` and ``graspless CMD --help`` import only this package's
light modules (argparse and the subcommands' ``configure``); a subcommand's
heavy imports (the solver, viser, Dask) happen inside its ``run``.  A command
line that starts with a subcommand's name builds that subcommand's parser
alone, and one that starts with ``--version`` none: the other modules' imports
are start-up the command would not use.
"""

from __future__ import annotations

import argparse
import importlib
import sys

#: Subcommand name -> module with ``HELP``, ``configure(parser)`` and ``run(args) -> int``.
COMMANDS: dict[str, str] = {
    "solve": "app.cli.solve",
    "serve": "app.cli.serve",
    "sweep": "app.cli.sweep",
    "map": "app.cli.map",
    "place": "app.cli.place",
    "batch": "app.cli.batch",
    "task": "app.cli.task",
    "simulate": "app.cli.simulate",
}


def package_version() -> str:
    """Return the one version string, ``solver/_version.py`` (pyproject.toml reads it too); imports no numpy."""
    from solver._version import __version__

    return __version__


def needed_commands(argv: list[str]) -> list[str]:
    """Return the subcommands whose parsers ``argv`` needs: its first word's alone, none for ``--version``, else all."""
    if argv and argv[0] in COMMANDS:
        return [argv[0]]
    if argv and argv[0] == "--version":  # argparse answers it before it looks at anything after
        return []
    return list(COMMANDS)


def build_parser(commands: list[str] | None = None) -> argparse.ArgumentParser:
    """Build the parser: one subparser per entry of ``COMMANDS`` (or of ``commands``, in that order).

    The usage line names every subcommand whichever are built, so messages are the same.
    """
    ap = argparse.ArgumentParser(
        prog="graspless",
        description="Finger control modes for graspless manipulation (Maeda & Arai).",
    )
    ap.add_argument("--version", action="version", version=f"graspless {package_version()}")
    names = list(COMMANDS) if commands is None else commands
    every = "{" + ",".join(COMMANDS) + "}"  # argparse's own usage text for all of them
    sub = ap.add_subparsers(dest="command", required=True, metavar=None if names == list(COMMANDS) else every)
    for name in names:
        module = importlib.import_module(COMMANDS[name])
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.configure(p)
        p.set_defaults(func=module.run)
    return ap


def main(argv: list[str] | None = None) -> int:
    """Run ``graspless ARGV``; the exit status."""
    try:
        args = build_parser(needed_commands(sys.argv[1:] if argv is None else argv)).parse_args(argv)
    except SystemExit as exc:  # --help, --version, or an argument refused while parsing (status 2)
        return exc.code if isinstance(exc.code, int) else 2
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
