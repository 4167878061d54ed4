"""`apprentice station`'s argument checks; `apprentice chat --robot sim` on the MuJoCo iiwa."""

from __future__ import annotations

import pytest

from apprentice.app.cli import main


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--port", "70000"], "--port must be a port (0-65535), got 70000"),
        (["--rosbridge-port", "-1"], "--rosbridge-port must be a port"),
        (["--fps", "0"], "--fps must be in (0, 30]"),
        (["--memory", "--store", "x"], "--memory and --store exclude each other"),
        (["--connect", "tcp/127.0.0.1:7447", "--memory"], "--connect joins a running system"),
    ],
)
def test_station_refuses_bad_arguments_in_one_line(args, message, capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("APPRENTICE_HOME", str(tmp_path))
    assert main(["station", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_chat_sim_refuses_recorded_demonstrations(capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("APPRENTICE_HOME", str(tmp_path))
    script = tmp_path / "s.txt"
    script.write_text("hello\n")
    assert main(["chat", "--robot", "sim", "--memory", "--demos", str(tmp_path),
                 "--script", str(script)]) == 2  # fmt: skip
    assert "--demos is for --robot playback" in capsys.readouterr().err


@pytest.mark.slow
def test_chat_drives_the_simulated_arm(capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("APPRENTICE_HOME", str(tmp_path))
    script = tmp_path / "session.txt"
    script.write_text(
        "hello\nlet's glue the bear\nthe outline\na continuous bead\n20 mm/s\nyes\n"
        "stop teaching\nyes\nyes\n"
    )
    assert main(["chat", "--robot", "sim", "--memory", "--script", str(script)]) == 0
    out = capsys.readouterr().out
    assert "I have recorded" in out  # the virtual operator guided the simulated arm
    # the glue was laid by the simulated arm: the LAP controller reports what it used
    assert "I have glued the outline of the bear" in out and "millilitres of glue" in out
