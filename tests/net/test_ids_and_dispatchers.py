"""Command-line id sets and dispatcher lists: what people type, parsed exactly, and clear errors otherwise."""

from __future__ import annotations

import pytest

from agent.id_ranges import format_ids, parse_ids
from orchestrator.dispatch import parse_dispatchers
from swarical.errors import UserError


def test_id_ranges_parse_and_format_back():
    ids = parse_ids("0-3,7, 10-11,2")
    assert ids == (0, 1, 2, 3, 7, 10, 11)
    assert format_ids(ids) == "0-3,7,10-11"
    assert parse_ids(format_ids(range(0, 1412, 3))) == tuple(range(0, 1412, 3))


@pytest.mark.parametrize("text", ["", "a", "3-", "-3", "1,,2", "4-2", "1.5"])
def test_bad_id_ranges_are_user_errors(text):
    with pytest.raises(UserError, match="--ids"):
        parse_ids(text)


def test_dispatchers_parse_as_metres_and_reject_anything_else():
    assert parse_dispatchers("0,0,0;1.5,-2,0.25") == ((0.0, 0.0, 0.0), (1.5, -2.0, 0.25))
    for bad in ("0,0", "0,0,0;", "x,0,0", "0,0,nan"):
        with pytest.raises(UserError, match="--dispatchers"):
            parse_dispatchers(bad)
