"""Tests of the UJI Pen Characters parser and loader."""

from collections import Counter

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from apprentice.experiments import uji

GOOD = """\
.LEXICON "a" "b"
.HIERARCHY CHARACTER

.SEGMENT CHARACTER 0 ? "a"
.COMMENT Class [A]

.PEN_DOWN
 10  20
 30  40
 50  10
.PEN_UP
.DT 100

.SEGMENT CHARACTER 1-2 ? "b"
.COMMENT Class [B]
.PEN_DOWN
 1 2
.PEN_UP
.DT 100
.PEN_DOWN
 3 4
 5 6
.PEN_UP
.DT 100
"""


def parse(text, source="UJIpenchars-w03"):
    return uji.parse_uji(text.splitlines(), source=source)


def test_parse_good_file():
    chars = parse(GOOD)
    assert [c.label for c in chars] == ["a", "b"]
    assert [len(c.strokes) for c in chars] == [1, 2]
    assert chars[0].writer == 3 and chars[0].session == 1
    assert chars[0].class_name == "A" and chars[0].line == 4
    np.testing.assert_array_equal(chars[0].strokes[0], [[10, 20], [30, 40], [50, 10]])
    assert chars[0].key == "w03-s1-a"


def test_crlf_line_endings_are_accepted():
    chars = uji.parse_uji(GOOD.replace("\n", "\r\n").splitlines(keepends=True))
    assert len(chars) == 2


def damage(line_no, new):
    lines = GOOD.splitlines()
    if new is None:
        del lines[line_no - 1]
    else:
        lines[line_no - 1] = new
    return "\n".join(lines)


@pytest.mark.parametrize(
    ("text", "line", "why"),
    [
        (damage(8, " 30 x"), 8, "expected a point"),
        (damage(7, None), 7, "point outside a stroke"),  # .PEN_DOWN removed
        (damage(11, None), 11, ".DT inside a stroke"),  # .PEN_UP removed
        (damage(4, '.SEGMENT CHARACTER 0 ? "z"'), 4, "not in the .LEXICON"),
        (damage(4, ".SEGMENT CHARACTER 0 a"), 4, "malformed .SEGMENT"),
        (damage(14, '.SEGMENT CHARACTER 2-3 ? "b"'), 14, "do not follow on"),
        (damage(14, '.SEGMENT CHARACTER 1-3 ? "b"'), 14, r"declares strokes 1-3 \(3\) but has 2"),
        (damage(12, ".DT soon"), 12, "malformed .DT"),
        (damage(12, ".PEN_TILT 3"), 12, "unknown directive"),
        (GOOD.rsplit(".PEN_UP", 1)[0], 22, "file ends inside the stroke opened"),
        ('.LEXICON "a"\n', 1, "no .SEGMENT"),
        (damage(17, ".PEN_UP"), 17, "empty stroke"),
        (damage(20, ".PEN_UP"), 20, ".PEN_UP without a .PEN_DOWN"),
    ],
)
def test_damaged_input_names_file_and_line(text, line, why):
    with pytest.raises(uji.UJIFormatError, match=why) as info:
        parse(text, source="damaged.txt")
    assert info.value.line == line
    assert str(info.value).startswith(f"damaged.txt:{line}: ")
    assert isinstance(info.value, ValueError)


def test_label_more_than_twice_is_rejected():
    third = GOOD + '.SEGMENT CHARACTER 3 ? "a"\n.PEN_DOWN\n1 1\n.PEN_UP\n'
    third = third + '.SEGMENT CHARACTER 4 ? "a"\n.PEN_DOWN\n1 1\n.PEN_UP\n'
    with pytest.raises(uji.UJIFormatError, match="occurs 3 times") as info:
        parse(third)
    assert info.value.line == 29


def test_damaged_file_on_disk(tmp_path):
    path = tmp_path / "UJIpenchars-w01"
    path.write_text(damage(9, "50 10 7"))
    with pytest.raises(uji.UJIFormatError, match=rf"{path}:9: expected a point"):
        uji.read_uji_file(path)
    with pytest.raises(uji.UJIFormatError, match="w01:9"):
        uji.load_uji(tmp_path)


def test_non_ascii_file_is_rejected(tmp_path):
    path = tmp_path / "UJIpenchars-w02"
    path.write_bytes(GOOD.encode() + b"\xff\n")
    with pytest.raises(uji.UJIFormatError, match="not ASCII"):
        uji.read_uji_file(path)


def test_missing_directory(tmp_path):
    with pytest.raises(FileNotFoundError, match="no UJIpenchars"):
        uji.load_uji(tmp_path)


@pytest.fixture(scope="module")
def dataset():
    return uji.load_uji()


def test_dataset_counts(dataset):
    assert len(dataset) == 1364
    assert Counter(c.writer for c in dataset) == {w: 124 for w in range(1, 12)}
    assert Counter(len(c.strokes) for c in dataset) == {1: 925, 2: 388, 3: 51}
    assert Counter(c.session for c in dataset) == {1: 682, 2: 682}
    assert len({c.key for c in dataset}) == 1364
    assert len(Counter(c.label for c in dataset)) == 62


def test_single_stroke_demos(dataset):
    demos = uji.single_stroke_demos(dataset, rate_hz=100.0)
    assert len(demos) == 925
    for d in demos:
        span = d.y.max(axis=0) - d.y.min(axis=0)
        assert span.max() == pytest.approx(uji.CHARACTER_SIZE_M)
        np.testing.assert_allclose(d.y.min(axis=0), 0.0, atol=1e-15)
        np.testing.assert_allclose(np.diff(d.t), 0.01)
        assert d.t[0] == 0 and d.y.shape == (d.t.size, 2)


def test_to_demo_keeps_aspect_and_flips_y():
    t, y = uji.to_demo(np.array([[0, 0], [100, 0], [100, 50]]), rate_hz=50.0, size=0.02)
    np.testing.assert_allclose(y, [[0, 0.01], [0.02, 0.01], [0.02, 0.0]])
    np.testing.assert_allclose(t, [0, 0.02, 0.04])


@pytest.mark.parametrize(
    ("points", "kwargs", "match"),
    [
        (np.zeros((5, 2)), {}, "do not move"),
        (np.zeros((2, 2)), {}, "n >= 3"),
        (np.eye(3, 2), {"rate_hz": 0}, "rate_hz"),
        (np.eye(3, 2), {"size": -1}, "size"),
    ],
)
def test_to_demo_bad_input(points, kwargs, match):
    with pytest.raises(ValueError, match=match):
        uji.to_demo(points, **kwargs)


# -- property-based: any well-formed file parses back, any broken point line is named ----------

LABELS = "abcXYZ019"
strokes_st = st.lists(
    st.lists(st.tuples(st.integers(-5000, 5000), st.integers(-5000, 5000)), min_size=1, max_size=6),
    min_size=1,
    max_size=3,
)
file_st = st.lists(st.tuples(st.sampled_from(LABELS), strokes_st), min_size=1, max_size=5)


def write_uji(chars):
    """UJI text for [(label, strokes)]; returns the lines and the line numbers of point lines."""
    lines = [".LEXICON " + " ".join(f'"{c}"' for c in LABELS), ".HIERARCHY CHARACTER", ""]
    points = []
    stroke = 0
    for label, strokes in chars:
        last = stroke + len(strokes) - 1
        rng = f"{stroke}" if last == stroke else f"{stroke}-{last}"
        lines += [f'.SEGMENT CHARACTER {rng} ? "{label}"', f".COMMENT Class [{label.upper()}]", ""]
        for s in strokes:
            lines.append(".PEN_DOWN")
            for x, y in s:
                lines.append(f" {x} {y}")
                points.append(len(lines))
            lines += [".PEN_UP", ".DT 100", ""]
        stroke = last + 1
    return lines, points


def at_most_twice(chars):
    return all(n <= 2 for n in Counter(label for label, _ in chars).values())


@settings(max_examples=40, deadline=None)
@given(file_st.filter(at_most_twice))
def test_round_trip(chars):
    lines, _ = write_uji(chars)
    parsed = uji.parse_uji(lines, source="UJIpenchars-w05")
    assert [c.label for c in parsed] == [label for label, _ in chars]
    for c, (label, strokes) in zip(parsed, chars, strict=True):
        assert [s.tolist() for s in c.strokes] == [[list(p) for p in s] for s in strokes]
        assert c.writer == 5 and c.class_name == label.upper()
    assert [c.session for c in parsed] == [
        sum(1 for lab, _ in chars[: i + 1] if lab == label) for i, (label, _) in enumerate(chars)
    ]


@settings(max_examples=40, deadline=None)
@given(file_st.filter(at_most_twice), st.data())
def test_a_broken_point_line_is_named(chars, data):
    lines, points = write_uji(chars)
    bad = data.draw(st.sampled_from(points))
    lines[bad - 1] = data.draw(st.sampled_from(["1 2 3", "x 4", "7", "1.5 2"]))
    with pytest.raises(uji.UJIFormatError) as info:
        uji.parse_uji(lines, source="f")
    assert info.value.line == bad
