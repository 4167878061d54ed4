"""Debian's Chromium driven by Playwright, with a fake microphone that plays a WAV file."""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"


@contextmanager
def chromium(microphone_wav: Path | None = None):
    """A headless Chromium (Playwright's ``Browser``); the microphone plays ``microphone_wav``."""
    with chromiums(microphone_wav) as (browser,):
        yield browser


@contextmanager
def chromiums(*microphone_wavs: Path | None):
    """One headless Chromium per WAV (None: no fake microphone), each playing its own file."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browsers = []
        try:
            for wav in microphone_wavs:
                browsers.append(p.chromium.launch(executable_path=CHROMIUM, args=_args(wav)))
            yield tuple(browsers)
        finally:
            for browser in browsers:
                browser.close()


def _args(microphone_wav: Path | None) -> list[str]:
    args = ["--no-sandbox", "--autoplay-policy=no-user-gesture-required"]
    if microphone_wav is not None:
        args += [
            "--use-fake-device-for-media-stream",
            "--use-fake-ui-for-media-stream",
            f"--use-file-for-fake-audio-capture={microphone_wav}",
        ]
    return args


class Console:
    """Every console error and uncaught exception of a page."""

    def __init__(self, page) -> None:
        self.errors: list[str] = []
        page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: self.errors.append(f"uncaught: {e}"))
