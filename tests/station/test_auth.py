"""The station's token: made once, private, the same on every start; bearer checks."""

from __future__ import annotations

import stat

import pytest

from apprentice.station.auth import TOKEN_FILE, bearer_ok, load_token


def test_the_token_is_made_once_readable_by_its_owner_only(tmp_path):
    token = load_token(tmp_path)
    path = tmp_path / TOKEN_FILE
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert len(token) >= 16 and load_token(tmp_path) == token
    assert list(tmp_path.iterdir()) == [path]  # no temporary file left


def test_an_empty_token_file_is_refused(tmp_path):
    (tmp_path / TOKEN_FILE).write_text("\n")
    with pytest.raises(ValueError, match="is empty"):
        load_token(tmp_path)


def test_bearer_checks():
    assert bearer_ok("Bearer abc", "abc")
    assert not bearer_ok("Bearer abd", "abc")
    assert not bearer_ok("abc", "abc")
    assert not bearer_ok(None, "abc")
    assert bearer_ok(None, None)
