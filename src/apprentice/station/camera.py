"""The live cell: MuJoCo offscreen pictures of the arm, JPEG-encoded for the page.

A thread of its own renders the cell (OSMesa, or EGL with ``MUJOCO_GL=egl``) at the arm's latest
measured joints with the glue laid so far, at up to ``fps`` frames per second, and encodes each
frame as JPEG. A GL context belongs to the thread that made it, so the renderer is made and used
in that thread only. The web face streams :meth:`CameraStreamer.frames` as
``multipart/x-mixed-replace`` (MJPEG), which an ``<img>`` element shows as video.

Shadows are off by default: with OSMesa they cost ten times the rest of a frame (about 200 ms
against 20 ms at 640 x 480 here).
"""

from __future__ import annotations

import io
import logging
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import numpy as np

__all__ = ["CameraStreamer", "encode_jpeg"]

log = logging.getLogger(__name__)


def encode_jpeg(image: np.ndarray, quality: int = 80) -> bytes:
    """An RGB image (shape (height, width, 3), uint8) as JPEG bytes."""
    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(image).save(buffer, format="JPEG", quality=int(quality))
    return buffer.getvalue()


class CameraStreamer:
    """Renders and encodes frames of the cell in a thread.

    Parameters
    ----------
    joints : callable
        ``joints() -> array (7,) or None``: the arm's latest measured joints.
    glue : callable
        ``glue() -> GlueDeposit or None``: the glue to draw.
    width, height : int
    fps : float
        Most frames per second (a frame is rendered only when someone watches).
    camera : str
        ``"overview"``, ``"closeup"`` or ``"top"``.
    shadows : bool
    backend : str
        As :class:`~apprentice.robot.render.SceneRenderer`'s.

    Attributes
    ----------
    rendered : int
        Frames rendered so far.
    render_seconds : collections.deque
        Render + encode time of the last frames, s.
    """

    def __init__(
        self,
        joints: Callable[[], np.ndarray | None],
        glue: Callable[[], object] = lambda: None,
        width: int = 640,
        height: int = 480,
        fps: float = 15.0,
        camera: str = "overview",
        shadows: bool = False,
        backend: str = "auto",
    ) -> None:
        if not 0 < fps <= 60:
            raise ValueError(f"fps must be in (0, 60], got {fps!r}")
        self.name = "camera"
        self.joints, self.glue = joints, glue
        self.width, self.height = int(width), int(height)
        self.fps = float(fps)
        self.camera = camera
        self.shadows = bool(shadows)
        self.backend = backend
        self.rendered = 0
        self.render_seconds: deque[float] = deque(maxlen=100)
        self._frame: bytes | None = None
        self._seq = 0
        self._cond = threading.Condition()
        self._halt = threading.Event()
        self._watchers = 0
        self._thread: threading.Thread | None = None
        self.failed: str | None = None

    # -- life
    def start(self) -> None:
        """Start the rendering thread."""
        self._halt.clear()
        self._thread = threading.Thread(target=self._run, name="camera", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Stop the rendering thread and free the GL context."""
        self._halt.set()
        with self._cond:
            self._cond.notify_all()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def _run(self) -> None:
        import multiprocessing

        context = multiprocessing.get_context("spawn")
        ours, theirs = context.Pipe()
        worker = context.Process(
            target=_render_worker,
            args=(theirs, self.width, self.height, self.backend),
            name="camera-renderer",
            daemon=True,
        )
        worker.start()
        theirs.close()
        try:
            ready = ours.recv() if ours.poll(60.0) else "the renderer did not start in 60 s"
            if ready != "ready":
                raise RuntimeError(ready)
            log.info("camera: %dx%d at up to %.0f fps, rendered in a process of its own",
                     self.width, self.height, self.fps)  # fmt: skip
            due = time.perf_counter()
            while not self._halt.is_set():
                with self._cond:
                    while self._watchers == 0 and not self._halt.is_set():
                        self._cond.wait(0.5)
                if self._halt.is_set():
                    break
                self.render_once(ours)
                due = max(due + 1.0 / self.fps, time.perf_counter())
                self._halt.wait(max(0.0, due - time.perf_counter()))
        except (RuntimeError, EOFError, OSError) as exc:
            self.failed = f"the camera cannot render: {exc}"
            log.error(self.failed)
        finally:
            try:
                ours.send(None)
            except OSError:
                pass
            worker.join(timeout=5.0)
            if worker.is_alive():
                worker.kill()
            ours.close()

    def render_once(self, renderer) -> bytes | None:
        """Have the renderer's process draw and encode one frame now (in the camera's thread)."""
        q = self.joints()
        if q is None:
            return None
        start = time.perf_counter()
        renderer.send((np.asarray(q, dtype=float), _thin(self.glue()), self.camera, self.shadows))
        frame = renderer.recv()
        if isinstance(frame, str):
            raise RuntimeError(frame)
        self.render_seconds.append(time.perf_counter() - start)
        with self._cond:
            self._frame = frame
            self._seq += 1
            self.rendered += 1
            self._cond.notify_all()
        return frame

    # -- watchers
    @contextmanager
    def watching(self) -> Iterator[None]:
        """Frames are rendered while at least one watcher is in this block."""
        with self._cond:
            self._watchers += 1
            self._cond.notify_all()
        try:
            yield
        finally:
            with self._cond:
                self._watchers -= 1

    def wait_frame(self, seen: int, timeout: float = 5.0) -> tuple[int, bytes] | None:
        """The first frame newer than number ``seen``, as ``(number, jpeg)`` (blocking).

        None when the streamer stops or no frame comes within ``timeout`` seconds.
        """
        with self._cond:
            fresh = self._cond.wait_for(
                lambda: (self._seq != seen and self._frame is not None) or self._halt.is_set(),
                timeout,
            )
            if not fresh or self._halt.is_set():
                return None
            return self._seq, self._frame

    def snapshot(self, timeout: float = 5.0) -> bytes | None:
        """One fresh frame (None if none comes within ``timeout``)."""
        with self.watching():
            with self._cond:
                seen = self._seq
            got = self.wait_frame(seen, timeout)
        return None if got is None else got[1]


def _thin(glue):
    """The glue with its beads thinned to what the renderer draws (it caps a polyline)."""
    if glue is None:
        return None
    from apprentice.robot.glue import GlueDeposit

    beads = [b[:: max(1, len(b) // 400)] if len(b) > 800 else b for b in glue.beads]
    return GlueDeposit(glue.glue_type, beads=beads, dots=glue.dots, volume_ml=glue.volume_ml)


def _render_worker(conn, width: int, height: int, backend: str) -> None:
    """The renderer's process: a GL context of its own, frames on request until None comes.

    Rendering holds Python's interpreter lock; in a process of its own it neither slows the
    50 Hz control loop nor the event loop of the bus, and uses the second core.
    """
    try:
        from apprentice.robot.render import SceneRenderer

        renderer = SceneRenderer(width=width, height=height, backend=backend)
    except Exception as exc:
        conn.send(f"{type(exc).__name__}: {exc}")
        return
    conn.send("ready")
    try:
        while True:
            request = conn.recv()
            if request is None:
                return
            q, glue, camera, shadows = request
            try:
                image = renderer.render(q, glue=glue, camera=camera, shadows=shadows)
                conn.send(encode_jpeg(image))
            except Exception as exc:
                conn.send(f"{type(exc).__name__}: {exc}")
    except (EOFError, OSError, KeyboardInterrupt):
        return
    finally:
        renderer.close()
