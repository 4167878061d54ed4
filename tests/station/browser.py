"""Debian's Chromium driven by Playwright, with a fake microphone that plays a WAV file."""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"


@contextmanager
def chromium(microphone_wav: Path | None = None):
    """A headless Chromium (Playwright's ``Browser``); the microphone plays ``microphone_wav``."""
    from playwright.sync_api import sync_playwright

    args = ["--no-sandbox", "--autoplay-policy=no-user-gesture-required"]
    if microphone_wav is not None:
        args += [
            "--use-fake-device-for-media-stream",
            "--use-fake-ui-for-media-stream",
            f"--use-file-for-fake-audio-capture={microphone_wav}",
        ]
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=args)
        try:
            yield browser
        finally:
            browser.close()


class Console:
    """Every console error and uncaught exception of a page."""

    def __init__(self, page) -> None:
        self.errors: list[str] = []
        page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: self.errors.append(f"uncaught: {e}"))
