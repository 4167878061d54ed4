"""The station's web face (FastAPI): the two pages, the camera stream, speech in and out.

=============================  =================================================================
``GET  /``                     the operator page
``GET  /control``              the control interface
``GET  /static/...``           the pages' script and style
``GET  /config.json``          where the rosbridge endpoint is
``GET  /camera.mjpg``          the live cell, ``multipart/x-mixed-replace`` JPEG frames
``GET  /snapshot.jpg``         one frame
``POST /api/speech``           a WAV recorded by the page (bearer token): what was heard
``GET  /voice/{n}.wav``        a sentence of the robot, synthesised
=============================  =================================================================

Every request must name the loopback (or the address the station was bound to) in its Host
header, and a request carrying an Origin must come from the station's own pages: a web page of
another site cannot drive the robot through the operator's browser.
"""

from __future__ import annotations

import asyncio
from importlib import resources
from typing import Any

from fastapi import FastAPI, HTTPException, Request
from fastapi.responses import HTMLResponse, JSONResponse, Response, StreamingResponse
from fastapi.staticfiles import StaticFiles

from apprentice.auth import token_matches
from apprentice.station.camera import CameraStreamer
from apprentice.station.rosbridge import allowed_hosts
from apprentice.station.voice import BrowserSpeech, SpeechInputError

__all__ = ["create_app"]

BOUNDARY = "frame"


def _page(name: str) -> str:
    return resources.files("apprentice.station").joinpath("static", name).read_text("utf-8")


def create_app(
    camera: CameraStreamer | None,
    speech: BrowserSpeech | None,
    *,
    rosbridge_port: int | None,
    token: str | None,
    host: str = "127.0.0.1",
    allowed_origins: set[str] | None = None,
) -> FastAPI:
    """The station's FastAPI application.

    Parameters
    ----------
    camera : CameraStreamer or None
    speech : BrowserSpeech or None
    rosbridge_port : int or None
        Told to the pages (``/config.json``); None: the port of the page's own address.
    token : str or None
        The bearer token of the writing endpoints (None: no check, for tests of the protocol).
    host : str
        The address the station is bound to (for the Host check).
    allowed_origins : set of str, optional
        Origins allowed to send requests (the station's own, by default any on the hosts).
    """
    app = FastAPI(title="Apprentice operator station", docs_url=None, redoc_url=None)
    hosts = allowed_hosts(host)
    static = resources.files("apprentice.station").joinpath("static")
    app.mount("/static", StaticFiles(directory=str(static)), name="static")

    @app.middleware("http")
    async def guard(request: Request, call_next):
        name = (request.headers.get("host") or "").rsplit(":", 1)[0].strip("[]")
        if name not in hosts:
            return JSONResponse({"detail": f"host {name!r} is not served here"}, status_code=403)
        origin = request.headers.get("origin")
        if origin is not None and allowed_origins is not None and origin not in allowed_origins:
            return JSONResponse({"detail": f"origin {origin} is not allowed"}, status_code=403)
        return await call_next(request)

    @app.get("/", response_class=HTMLResponse)
    def operator() -> str:
        return _page("operator.html")

    @app.get("/control", response_class=HTMLResponse)
    def control() -> str:
        return _page("control.html")

    @app.get("/favicon.ico")
    def favicon() -> Response:
        return Response(content=_page("favicon.svg"), media_type="image/svg+xml")

    @app.get("/config.json")
    def config() -> dict[str, Any]:
        return {
            "rosbridge_port": rosbridge_port,
            "camera": camera is not None,
            "speech": speech is not None,
            "speech_refusal": speech.refusal if speech else None,
            "width": camera.width if camera else 0,
            "height": camera.height if camera else 0,
        }

    @app.get("/camera.mjpg")
    async def stream() -> StreamingResponse:
        if camera is None or not camera.running:
            raise HTTPException(503, "the camera is not running")
        return StreamingResponse(
            _mjpeg(camera), media_type=f"multipart/x-mixed-replace; boundary={BOUNDARY}"
        )

    @app.get("/snapshot.jpg")
    async def snapshot() -> Response:
        frame = await asyncio.to_thread(camera.snapshot) if camera else None
        if frame is None:
            raise HTTPException(503, "no camera frame")
        return Response(content=frame, media_type="image/jpeg")

    @app.post("/api/speech")
    async def hear(request: Request) -> dict:
        if token is not None and not token_matches(request.headers.get("authorization"), token):
            raise HTTPException(401, "speaking to the robot needs the station's token")
        if speech is None:
            raise HTTPException(503, "speech is off (apprentice station --no-speech)")
        try:
            return await speech.hear(await request.body())
        except SpeechInputError as exc:
            raise HTTPException(400, str(exc)) from None

    @app.get("/voice/{key}.wav")
    def voice(key: str) -> Response:
        wav = speech.wav(key) if speech else None
        if wav is None:
            raise HTTPException(404, "no such sentence (only the last ones are kept)")
        return Response(content=wav, media_type="audio/wav")

    return app


async def _mjpeg(camera: CameraStreamer):
    """The camera's frames as the parts of a ``multipart/x-mixed-replace`` body."""
    with camera.watching():
        seen = -1
        while True:
            got = await asyncio.to_thread(camera.wait_frame, seen)
            if got is None:
                return
            seen, frame = got
            head = (
                f"--{BOUNDARY}\r\nContent-Type: image/jpeg\r\nContent-Length: {len(frame)}\r\n\r\n"
            )
            yield head.encode() + frame + b"\r\n"
