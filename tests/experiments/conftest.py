"""Shared fixtures: a handful of real single-stroke characters."""

import pytest

from apprentice.experiments import uji


@pytest.fixture(scope="session")
def demos():
    """Eight single-stroke characters spread over the writers, at 100 Hz."""
    all_demos = uji.single_stroke_demos()
    return all_demos[:: len(all_demos) // 8][:8]
