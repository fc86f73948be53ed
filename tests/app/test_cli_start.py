"""``tlac app``'s start: the imports run without the cyclic garbage collector, which is on again
(and leaves the imported objects frozen) before the server is built, whatever the imports do."""

import argparse
import gc
import sys
import types

import pytest

from app import cli


class _Built(Exception):
    pass


def _args(tmp_path):
    parser = argparse.ArgumentParser()
    cli.add_parser(parser.add_subparsers())
    return parser.parse_args(["app", "--cache-dir", str(tmp_path)])


@pytest.fixture
def restore_gc():
    yield
    gc.unfreeze()
    gc.enable()


def test_the_server_is_built_with_the_collector_on_and_the_imports_frozen(tmp_path, monkeypatch, restore_gc):
    seen = {}

    def create_app(settings):
        seen.update(enabled=gc.isenabled(), frozen=gc.get_freeze_count())
        raise _Built

    monkeypatch.setitem(sys.modules, "app.main", types.SimpleNamespace(create_app=create_app))
    gc.unfreeze()
    with pytest.raises(_Built):
        cli.run(_args(tmp_path))
    assert seen["enabled"] and seen["frozen"] > 0


def test_a_failing_import_leaves_the_collector_on(tmp_path, monkeypatch, restore_gc):
    monkeypatch.setitem(sys.modules, "app.main", types.SimpleNamespace())  # no create_app: ImportError
    with pytest.raises(ImportError):
        cli.run(_args(tmp_path))
    assert gc.isenabled()
