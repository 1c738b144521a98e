"""Shared test fixtures."""

from __future__ import annotations

import json

import pytest

from shipcast.cli import main


@pytest.fixture
def cli_json(capsys):
    """Run ``shipcast ARGV`` in-process, check exit status 0 and return its JSON output."""

    def run(argv: list[str]):
        assert main(argv) == 0
        return json.loads(capsys.readouterr().out)

    return run
