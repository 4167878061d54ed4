"""The user's token (``apprentice.auth``): made once, private, the same on every start, shared
by the knowledge base's REST face and the station; bearer checks."""

from __future__ import annotations

import stat
import threading

import pytest

from apprentice.auth import auth_header, load_or_create_token, token_matches, token_path


def test_the_token_is_made_once_readable_by_its_owner_only(tmp_path):
    token = load_or_create_token(tmp_path)
    path = token_path(tmp_path)
    assert path == tmp_path / "token"
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert len(token) >= 40 and load_or_create_token(tmp_path) == token
    assert [p.name for p in tmp_path.iterdir()] == ["token"]  # no temporary file left


def test_the_default_home_is_apprentice_home(tmp_path, monkeypatch):
    monkeypatch.setenv("APPRENTICE_HOME", str(tmp_path / "home"))
    token = load_or_create_token()
    assert (tmp_path / "home" / "token").read_text().strip() == token


def test_servers_starting_at_once_agree_on_one_token(tmp_path):
    tokens: list[str] = []
    threads = [
        threading.Thread(target=lambda: tokens.append(load_or_create_token(tmp_path)))
        for _ in range(8)
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(set(tokens)) == 1 and len(tokens) == 8


def test_a_token_file_open_to_others_or_empty_is_refused(tmp_path):
    path = token_path(tmp_path)
    load_or_create_token(tmp_path)
    path.chmod(0o644)
    with pytest.raises(PermissionError, match="chmod 600"):
        load_or_create_token(tmp_path)
    path.write_text("\n")
    path.chmod(0o600)
    with pytest.raises(ValueError, match="does not hold a token"):
        load_or_create_token(tmp_path)


def test_bearer_checks():
    token = "abc" * 10
    assert token_matches(auth_header(token)["Authorization"], token)
    assert token_matches("bearer " + token, token)
    assert not token_matches("Bearer " + token[:-1] + "x", token)
    assert not token_matches(token, token)
    assert not token_matches("Basic " + token, token)
    assert not token_matches(None, token)
    assert not token_matches("", token)
