"""All cores by default (issue 13): the run commands use a process pool sized to the machine
unless ``--executor local`` or ``--workers`` say otherwise."""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor

import pytest

from tlac_core.cli import build_parser, main
from tlac_core.cli._common import executor_from_args, make_executor

RUN_COMMANDS = (["simulate"], ["report", "estimation"], ["report", "tlac"], ["sweep", "--grid", "g.toml"])


@pytest.mark.parametrize("argv", RUN_COMMANDS, ids=lambda a: " ".join(a[:2]))
def test_run_commands_default_to_a_pool_of_every_core(argv, monkeypatch):
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1, 2}, raising=False)  # a 3-core machine
    args = build_parser().parse_args(argv)
    assert args.executor == "process" and args.workers is None
    with executor_from_args(args) as ex:
        assert isinstance(ex, ProcessPoolExecutor) and ex._max_workers == 3


def test_local_and_explicit_workers():
    with make_executor("local", 4) as ex:
        assert ex is None
    with make_executor("process", 1) as ex:  # a pool of one gives the same numbers as in-process
        assert ex is None
    with make_executor("process", 3) as ex:
        assert isinstance(ex, ProcessPoolExecutor) and ex._max_workers == 3


@pytest.mark.parametrize("argv,flag", [
    (["simulate", "--workers", "0"], "--workers"),
    (["report", "estimation", "--executor", "threads"], "--executor"),
    (["sweep", "--grid", "g.toml", "--executor", "dask"], "--executor"),  # dask only for simulate
])
def test_bad_executor_options_name_the_flag(argv, flag, capsys, tmp_path):
    assert main([*argv, "--cache-dir", str(tmp_path)]) == 2
    assert flag in capsys.readouterr().err
