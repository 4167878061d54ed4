"""Screenshots of the station's two pages for the docs (docs/station-operator.png and
docs/station-control.png), taken in Debian's Chromium while the arm glues the bear.

    .venv/bin/python scripts/station_screenshots.py [--out docs]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # for the tests' helpers

from tests.station.browser import chromium
from tests.station.conftest import GLUE_THE_BEAR, learned_bear_home
from tests.station.server import StationProcess


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("docs"))
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        home = Path(tmp)
        store = learned_bear_home(home)
        with StationProcess(home, "--store", str(store)) as station, chromium() as browser:
            page = browser.new_page(viewport={"width": 1400, "height": 1000})
            page.goto(station.page("/"))
            page.wait_for_selector("#connection.ok")
            page.fill("#text", "hello")
            page.press("#text", "Enter")
            page.wait_for_timeout(1500)
            page.fill("#text", GLUE_THE_BEAR)
            page.press("#text", "Enter")
            page.wait_for_selector("#transcript .robot:has-text('Shall I glue')", timeout=20_000)
            page.fill("#text", "yes")
            page.press("#text", "Enter")
            page.wait_for_function(
                "() => parseInt((document.querySelector('#status dd[data-key=progress]')"
                " || {}).textContent) >= 30",
                timeout=120_000,
            )
            page.screenshot(path=str(args.out / "station-operator.png"))
            page.click("#stop")
            page.wait_for_timeout(1500)
            page.goto(station.page("/control"))
            page.wait_for_selector("#units tbody tr")
            page.wait_for_timeout(2500)
            page.screenshot(path=str(args.out / "station-control.png"))
    print(f"wrote {args.out / 'station-operator.png'} and {args.out / 'station-control.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
