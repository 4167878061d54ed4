"""``apprentice station --lang es``: a Spanish line typed in the page gets a Spanish answer, on
the page and in espeak-ng's Spanish voice; the push-to-talk says that spoken Spanish cannot be
recognised offline, and the server refuses a recording without recognising it."""

from __future__ import annotations

import io
import shutil

import httpx
import numpy as np
import pytest
import soundfile as sf

from apprentice.app.languages import robot_synthesiser
from tests.station.browser import CHROMIUM, Console, chromium
from tests.station.conftest import learned_bear_home
from tests.station.server import StationProcess

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(shutil.which(CHROMIUM) is None, reason="no /usr/bin/chromium"),
]

#: every parameter of gluing the learned bear, in Spanish, and the proposal that states them
GLUE_THE_BEAR_ES = "pega el contorno del oso a veinte milímetros por segundo con cola continua"
PROPOSAL_ES = (
    "¿Pego el contorno del oso a 20 milímetros por segundo con un cordón continuo de cola?"
)


@pytest.fixture(scope="module")
def spanish_station(tmp_path_factory):
    home = tmp_path_factory.mktemp("station-es")
    store = learned_bear_home(home)
    with StationProcess(home, "--store", str(store), "--no-camera", "--lang", "es") as station:
        yield station


def _wav(text: str, lang: str) -> bytes:
    """``text`` synthesised in ``lang`` as the station serves it (16-bit WAV)."""
    samples, rate = robot_synthesiser(lang).synthesise(text)
    buffer = io.BytesIO()
    sf.write(buffer, samples, rate, subtype="PCM_16", format="WAV")
    return buffer.getvalue()


def test_a_spanish_line_gets_a_spanish_answer_in_text_and_voice(spanish_station):
    station = spanish_station
    with chromium() as browser:
        page = browser.new_page(viewport={"width": 1400, "height": 900})
        console = Console(page)
        voices: list[str] = []
        page.on("request", lambda r: voices.append(r.url) if "/voice/" in r.url else None)
        page.goto(station.page())
        page.wait_for_selector("#connection.ok")
        # the push-to-talk says why it is off, before anything is recorded
        assert page.is_disabled("#talk")
        assert "needs a Spanish recogniser" in page.inner_text("#heard")

        page.fill("#text", "hola")
        page.press("#text", "Enter")
        page.wait_for_selector("#transcript .robot:has-text('¡Hola!')", timeout=60_000)
        page.fill("#text", GLUE_THE_BEAR_ES)
        page.press("#text", "Enter")
        page.wait_for_selector(f"#transcript .robot:has-text('{PROPOSAL_ES}')", timeout=60_000)
        assert "operator: hola" in page.inner_text("#transcript")
        page.wait_for_timeout(3000)
        assert voices, "the robot's Spanish sentences were not fetched as speech"
        assert not console.errors, console.errors

        said = [t.removeprefix("robot:").strip()
                for t in page.locator("#transcript .robot").all_inner_texts()]  # fmt: skip

    # the voice is espeak-ng's Spanish one: each WAV is the Spanish synthesis of a sentence
    fetched = [httpx.get(url).content for url in voices]
    assert all(wav in {_wav(text, "es") for text in said} for wav in fetched)
    assert not {_wav(text, "en") for text in said} & set(fetched)


def test_a_recording_is_refused_with_the_reason_without_recognition(spanish_station):
    station = spanish_station
    config = httpx.get(f"{station.url}/config.json").json()
    assert "needs a Spanish recogniser" in config["speech_refusal"]
    buffer = io.BytesIO()
    sf.write(buffer, np.zeros(16000, dtype=np.float32), 16000, format="WAV")
    answer = httpx.post(
        f"{station.url}/api/speech",
        content=buffer.getvalue(),
        headers={"Authorization": f"Bearer {station.token}"},
    )
    assert answer.status_code == 400
    assert "needs a Spanish recogniser" in answer.json()["detail"]
