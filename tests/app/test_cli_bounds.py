"""The command line's numbers are bounded while parsing: a value beyond its limit ends the command at once
(status 2, the option and the limit named in words), before any file is read or any process started.
"""

from __future__ import annotations

import pytest

from app.cli.bounds import MAX_BUDGET, MAX_SAMPLES, MAX_SEED, MAX_WORKERS
from app.cli.main import build_parser, main
from app.web.admission import MAX_SESSIONS_LIMIT

PINCH = "ex1-pinch"


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["map", PINCH, "--finger", "0", "--samples", "10000000"], f"--samples: at most {MAX_SAMPLES} points"),
        (["map", PINCH, "--finger", "0", "--samples", "0"], "--samples: must be 1 or more"),
        (["map", PINCH, "--finger", "0", "--workers", "10000"], f"--workers: at most {MAX_WORKERS} worker"),
        (["map", PINCH, "--finger", "0", "--workers", "64"], f"--workers: at most {MAX_WORKERS} worker"),
        (["map", PINCH, "--finger", "0", "--seed", "-1"], "--seed: must be 0 or more, got -1"),
        (["map", PINCH, "--finger", "0", "--seed", str(2**32)], f"--seed: at most {MAX_SEED}"),
        (["map", PINCH, "--finger", "0", "--seed", "x"], "--seed: must be a whole number"),
        (["place", PINCH, "--budget", "1000000000"], f"--budget: at most {MAX_BUDGET} solves"),
        (["place", PINCH, "--workers", "-1"], "--workers: must be 0 or more"),
        (["sweep", "ex2-tumble", "--workers", "10000"], "--workers: at most"),
        (["batch", "x.json", "--workers", "10000"], "--workers: at most"),
        (["simulate", PINCH, "--seed", "-1"], "--seed: must be 0 or more"),
    ],
)
def test_a_number_beyond_its_limit_is_refused_while_parsing(tmp_path, capsys, argv, words):
    out = tmp_path / "out.json"
    assert main([*argv, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err, err
    assert list(tmp_path.iterdir()) == []


def test_serve_bounds_its_port_and_its_sessions(capsys):
    assert main(["serve", "--max-sessions", "0"]) == 2
    assert "--max-sessions: must be 1 or more" in capsys.readouterr().err
    assert main(["serve", "--max-sessions", str(MAX_SESSIONS_LIMIT + 1)]) == 2
    assert f"--max-sessions: at most {MAX_SESSIONS_LIMIT} browsers" in capsys.readouterr().err
    assert main(["serve", "--port", "70000"]) == 2
    assert "--port: at most 65535" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("command", "option", "limit"),
    [
        ("map", "--samples", MAX_SAMPLES),
        ("map", "--workers", MAX_WORKERS),
        ("map", "--seed", MAX_SEED),
        ("place", "--budget", MAX_BUDGET),
        ("batch", "--workers", MAX_WORKERS),
        ("serve", "--max-sessions", MAX_SESSIONS_LIMIT),
    ],
)
def test_every_limit_is_in_the_help(command, option, limit):
    actions = build_parser()._subparsers._group_actions  # type: ignore[union-attr]
    sub = actions[0].choices[command]  # type: ignore[index]
    (action,) = [a for a in sub._actions if option in a.option_strings]
    assert str(limit) in (action.help or ""), action.help


def test_values_within_the_limits_parse():
    args = build_parser().parse_args(["map", PINCH, "--finger", "0", "--samples", str(MAX_SAMPLES), "-o", "m.json"])
    assert args.samples == MAX_SAMPLES and args.seed == 0
    args = build_parser().parse_args(["place", PINCH, "--budget", "5", "--seed", str(MAX_SEED), "-o", "p.json"])
    assert args.budget == 5 and args.seed == MAX_SEED
