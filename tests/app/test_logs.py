"""The command's log goes to a file; stderr gets it only with --verbose."""

from __future__ import annotations

import logging

import pytest

from apprentice.app.cli import main
from apprentice.app.logs import configure_logging


@pytest.fixture
def root_logger():
    root = logging.getLogger()
    level, handlers = root.level, list(root.handlers)
    yield root
    for handler in [h for h in root.handlers if h not in handlers]:
        root.removeHandler(handler)
        handler.close()
    root.setLevel(level)


def _ours(root):
    return [h for h in root.handlers if getattr(h, "_apprentice", False)]


def test_the_log_goes_to_the_file_and_to_stderr_only_when_verbose(
    tmp_path, monkeypatch, capsys, root_logger
):
    log = tmp_path / "logs" / "apprentice.log"
    monkeypatch.setenv("APPRENTICE_LOG", str(log))
    logger = logging.getLogger("apprentice.test")
    assert configure_logging(verbose=False) == log
    logger.info("a quiet line")
    logger.debug("a debug line")
    assert "a quiet line" in log.read_text() and "a debug line" not in log.read_text()
    assert capsys.readouterr().err == ""
    configure_logging(verbose=True)
    configure_logging(verbose=True)  # again: the handlers are replaced, not added
    assert len(_ours(root_logger)) == 2
    logger.debug("a loud line")
    err = capsys.readouterr().err
    assert err.count("a loud line") == 1 and "DEBUG apprentice.test" in err
    assert log.read_text().count("a loud line") == 1


def test_a_service_logs_to_stderr_at_info_and_to_the_file(
    tmp_path, monkeypatch, capsys, root_logger
):
    log = tmp_path / "apprentice.log"
    monkeypatch.setenv("APPRENTICE_LOG", str(log))
    logger = logging.getLogger("apprentice.test")
    assert configure_logging(service=True) == log
    logger.info("produced the outline")
    logger.debug("a debug line")
    err = capsys.readouterr().err
    assert "produced the outline" in err and "a debug line" not in err
    assert "produced the outline" in log.read_text()


def test_the_services_commands_say_they_are_services():
    import importlib

    for name in ("serve", "ros_bridge", "station"):
        assert importlib.import_module(f"apprentice.app.commands.{name}").SERVICE is True
    assert not hasattr(importlib.import_module("apprentice.app.commands.chat"), "SERVICE")


def test_an_unwritable_log_file_says_so_and_warnings_reach_stderr(
    tmp_path, monkeypatch, capsys, root_logger
):
    (tmp_path / "file").write_text("")
    monkeypatch.setenv("APPRENTICE_LOG", str(tmp_path / "file" / "apprentice.log"))
    assert configure_logging() is None
    logging.getLogger("apprentice.test").warning("a warning")
    logging.getLogger("apprentice.test").info("an info line")
    err = capsys.readouterr().err
    assert "cannot write the log file" in err and "a warning" in err and "an info" not in err


def test_a_command_prints_its_result_only(tmp_path, monkeypatch, capsys, root_logger):
    log = tmp_path / "apprentice.log"
    monkeypatch.setenv("APPRENTICE_LOG", str(log))
    wav = tmp_path / "hello.wav"
    assert main(["say", "hello", "--out", str(wav)]) == 0
    out, err = capsys.readouterr()
    assert (out, err) == ("", "") and f"wrote {wav}" in log.read_text()
    assert main(["say", "--verbose", "hello", "--out", str(wav)]) == 0
    assert f"wrote {wav}" in capsys.readouterr().err
