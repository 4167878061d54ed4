import numpy as np

from apprentice.experiments import continuous


def test_step_ratios_and_end_figures_on_real_characters(demos):
    ratios = continuous.step_ratios(demos, 10)
    assert set(ratios) == set(continuous.FRACTIONS)
    assert all(0.5 < r < 1.5 for r in ratios.values())
    end = continuous.end_figures(demos, 10)
    assert end["cut"] > 0
    assert 0 <= end["distance"] < 0.2
    assert 0 < end["acceleration"] < 4.0


def test_the_section_reports_both_measurements_and_the_figures_before(demos):
    ticks = []
    section = continuous.continuous_section(demos[:4], tick=lambda: ticks.append(1))
    assert len(ticks) == 5
    assert len(section.tables) == 2
    assert "Before dmpplus 1.0" in section.verdict
    assert np.isfinite(section.numbers["step_ratios"]["10"]["0.25"])
    assert section.numbers["before"] == continuous.BEFORE
