import os

import pytest

from apprentice.fileio import replacing, save_figure, write_text_atomic


def test_write_text_atomic_keeps_the_old_file_when_writing_fails(tmp_path):
    path = tmp_path / "report.md"
    path.write_text("good")
    with pytest.raises(TypeError):
        write_text_atomic(path, 42)  # not text: fails while writing
    assert path.read_text() == "good"
    assert list(tmp_path.iterdir()) == [path]


def test_replacing_moves_the_file_into_place_only_when_the_block_succeeds(tmp_path):
    path = tmp_path / "data.wav"
    path.write_text("old")
    with pytest.raises(RuntimeError), replacing(path) as tmp:
        assert tmp.suffix == ".wav" and tmp.parent == tmp_path  # writers see the extension
        tmp.write_text("half")
        raise RuntimeError("crash")
    assert path.read_text() == "old"
    assert list(tmp_path.iterdir()) == [path]
    with replacing(path) as tmp:
        tmp.write_text("new")
    assert path.read_text() == "new"
    assert oct(os.stat(path).st_mode & 0o777) == oct(0o644)


def test_save_figure_writes_a_png(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure()
    out = save_figure(fig, tmp_path / "f.png", dpi=50)
    plt.close(fig)
    assert out.read_bytes()[:4] == b"\x89PNG"
    assert list(tmp_path.iterdir()) == [out]
