"""The live cell: MuJoCo offscreen pictures of the arm, JPEG-encoded for the page.

A thread of its own asks a renderer process (a GL context of its own, off the interpreter lock
of the control loop) for a picture of the cell at the arm's latest measured joints with the glue
laid so far, at up to ``fps`` frames per second; the process renders and encodes it as JPEG.
The web face streams the frames (:meth:`CameraStreamer.wait_frame`) as
``multipart/x-mixed-replace`` (MJPEG), which an ``<img>`` element shows as video.

What a frame costs (OSMesa's llvmpipe, 640 x 480, one idle core): about 55 ms of CPU with the
model's 4x multisampling, 15 ms without it, and a bead of 400 capsules 70 ms more at the model's
tessellation, 9 ms at 8 slices and 4 stacks (:class:`~apprentice.robot.render.SceneRenderer`'s
``fast``, the camera's default); 1-2 ms of JPEG. llvmpipe's own rasteriser threads
are turned off in the renderer's process (``LP_NUM_THREADS=0``): on two busy cores handing a
frame between threads cost more wall time than it saved. Shadows are off by default: with
OSMesa they cost ten times the rest of a frame.
"""

from __future__ import annotations

import io
import logging
import os
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from apprentice.robot.render import Backend

__all__ = ["CameraStreamer", "encode_jpeg"]

log = logging.getLogger(__name__)

#: Joints closer than this to the last frame's, rad, are the same picture (0.1 mrad: about
#: 0.1 mm at the nozzle).
SAME_JOINTS_RAD = 1e-4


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
    backend : {"auto", "mujoco", "matplotlib"}
        As :class:`~apprentice.robot.render.SceneRenderer`'s.
    fast : bool
        Draw for speed (:class:`~apprentice.robot.render.SceneRenderer`'s ``fast``).

    Attributes
    ----------
    rendered : int
        Frames rendered so far (a frame of an unchanged scene is sent again, not rendered).
    render_seconds, encode_seconds : collections.deque
        Render and JPEG-encode time of the last frames in the renderer's process, s.
    cpu_seconds : collections.deque
        CPU time the renderer's process spent on each of the last frames, s (what a frame costs
        whatever the machine's load).
    frame_seconds : collections.deque
        Request-to-frame time of the last frames (render, encode and both hand-overs), s.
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
        backend: Backend = "auto",
        fast: bool = True,
    ) -> None:
        if not 0 < fps <= 60:
            raise ValueError(f"fps must be in (0, 60], got {fps!r}")
        self.name = "camera"
        self.joints, self.glue = joints, glue
        self.width, self.height = int(width), int(height)
        self.fps = float(fps)
        self.camera = camera
        self.shadows = bool(shadows)
        self.backend: Backend = backend
        self.fast = bool(fast)
        self.rendered = 0
        self.render_seconds: deque[float] = deque(maxlen=100)
        self.encode_seconds: deque[float] = deque(maxlen=100)
        self.frame_seconds: deque[float] = deque(maxlen=100)
        self.cpu_seconds: deque[float] = deque(maxlen=100)
        self._frame: bytes | None = None
        self._last_scene: tuple | None = None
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
            args=(theirs, self.width, self.height, self.backend, self.fast),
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
        """Have the renderer's process draw and encode one frame now (in the camera's thread).

        A scene the same as the last one's (joints within :data:`SAME_JOINTS_RAD`, the same
        glue, camera and shadows) is not drawn again: its frame is sent once more.
        """
        q = self.joints()
        if q is None:
            return None
        q = np.asarray(q, dtype=float)
        glue = _thin(self.glue())
        scene = (_glue_key(glue), self.camera, self.shadows)
        last = self._last_scene
        if self._frame is not None and last is not None and last[1:] == scene:
            if np.allclose(last[0], q, rtol=0.0, atol=SAME_JOINTS_RAD):
                return self._publish_frame(self._frame)
        start = time.perf_counter()
        renderer.send((q, glue, self.camera, self.shadows))
        reply = renderer.recv()
        if isinstance(reply, str):
            raise RuntimeError(reply)
        frame, render_s, encode_s, cpu_s = reply
        self.frame_seconds.append(time.perf_counter() - start)
        self.render_seconds.append(render_s)
        self.encode_seconds.append(encode_s)
        self.cpu_seconds.append(cpu_s)
        self._last_scene = (q, *scene)
        self.rendered += 1
        return self._publish_frame(frame)

    def _publish_frame(self, frame: bytes) -> bytes:
        with self._cond:
            self._frame = frame
            self._seq += 1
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
            frame = self._frame
            if not fresh or self._halt.is_set() or frame is None:
                return None
            return self._seq, frame

    def snapshot(self, timeout: float = 5.0) -> bytes | None:
        """One fresh frame (None if none comes within ``timeout``)."""
        with self.watching():
            with self._cond:
                seen = self._seq
            got = self.wait_frame(seen, timeout)
        return None if got is None else got[1]


def _glue_key(glue) -> tuple:
    """What tells one glue deposit from another for the camera: its size, points and ends."""
    if glue is None:
        return ()
    ends = tuple(float(v) for b in glue.beads if len(b) for v in b[-1])
    return (glue.glue_type, len(glue.beads), sum(len(b) for b in glue.beads), len(glue.dots), ends)


def _thin(glue):
    """The glue with its beads thinned to what the renderer draws (it caps a polyline)."""
    if glue is None:
        return None
    from apprentice.robot.glue import GlueDeposit

    beads = [b[:: max(1, len(b) // 400)] if len(b) > 800 else b for b in glue.beads]
    return GlueDeposit(glue.glue_type, beads=beads, dots=glue.dots, volume_ml=glue.volume_ml)


def _render_worker(conn, width: int, height: int, backend: Backend, fast: bool) -> None:
    """The renderer's process: a GL context of its own, frames on request until None comes.

    Rendering holds Python's interpreter lock; in a process of its own it neither slows the
    50 Hz control loop nor the event loop of the bus, and uses the second core. Each reply is
    ``(jpeg, render_s, encode_s, cpu_s)``, or the error's text.
    """
    os.environ.setdefault("LP_NUM_THREADS", "0")  # llvmpipe renders in this thread
    try:
        from apprentice.robot.render import SceneRenderer

        renderer = SceneRenderer(width=width, height=height, backend=backend, fast=fast)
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
                start, cpu = time.perf_counter(), time.process_time()
                image = renderer.render(q, glue=glue, camera=camera, shadows=shadows)
                rendered = time.perf_counter()
                jpeg = encode_jpeg(image)
                done = time.perf_counter()
                conn.send((jpeg, rendered - start, done - rendered, time.process_time() - cpu))
            except Exception as exc:
                conn.send(f"{type(exc).__name__}: {exc}")
    except (EOFError, OSError, KeyboardInterrupt):
        return
    finally:
        renderer.close()
