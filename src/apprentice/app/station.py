"""``apprentice station``: the whole system on the simulated iiwa, with its web station.

One process runs the bus, the knowledge base, the NLU and dialogue manager, the skill server,
the MuJoCo iiwa with its LAP controller (paced in real time), the robot unit and the watchdog,
the state publisher, speech (the browser's microphone through the system's recogniser, the
robot's voice synthesised for the browser), the operator's hand on the arm, the live figures,
the camera, and two servers on the loopback:

* the web face (``http://127.0.0.1:8080``): the operator page and ``/control``;
* the rosbridge v2 endpoint (``ws://127.0.0.1:9090``) through which the pages -- and any other
  rosbridge client -- talk to the system.
"""

from __future__ import annotations

import asyncio
import dataclasses
import logging
import signal
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from apprentice.app.languages import OperatorLanguage, no_recogniser
from apprentice.dialogue.frame import GUI_TOPIC, GuiCommand
from apprentice.messages import TOPIC_TYPES
from apprentice.station.control import ControlUnit, LogRelay, Parameter
from apprentice.station.messages import HAND

__all__ = ["Station", "StationOptions"]

log = logging.getLogger(__name__)

#: The watchdog's heartbeat timeout at the station, s. The arm, the camera's feeding, both
#: servers and the dialogue share one process (and, here, two cores with other work); a pause of
#: the whole process longer than the chat's 0.5 s is not a fault of the arm.
HEARTBEAT_TIMEOUT_S = 1.0


@dataclass
class StationOptions:
    """How to start the station.

    Attributes
    ----------
    host : str
        Address both servers bind to.
    port, rosbridge_port : int
        0 picks free ports.
    home : Path
        ``$APPRENTICE_HOME``: the token, and by default the knowledge base and models.
    store : Path or None
        Knowledge-base directory; None for an in-memory one.
    models_dir : Path
    teacher : {"hand", "virtual"}
        Who guides the arm in teaching mode: the operator at the station (dragging the glue
        head), or the virtual operator tracing the figurine (as in ``apprentice demo``).
    speech, camera : bool
    fps : float
    auth : bool
        Require the token for writes.
    language : OperatorLanguage or None
        The operator's language (``--lang``): the dialogue's NLU and NLG, the robot's voice, and
        whether the page's push-to-talk can be understood; None: English.
    """

    host: str = "127.0.0.1"
    port: int = 8080
    rosbridge_port: int = 9090
    home: Path = field(default_factory=Path)
    store: Path | None = None
    models_dir: Path = field(default_factory=lambda: Path("models"))
    teacher: str = "hand"
    speech: bool = True
    camera: bool = True
    fps: float = 15.0
    auth: bool = True
    seed: int = 0
    language: OperatorLanguage | None = None


class _Forward:
    """A demonstration source that forwards to one made once the session's bus exists."""

    def __init__(self) -> None:
        self.source: Any = None

    def record(self, label: str):
        return self.source.record(label)


class Station:
    """The running station (``async with Station(options) as station``).

    Attributes
    ----------
    url, rosbridge_url : str
        Where the page and the rosbridge endpoint are, once started.
    token : str or None
    session : Session
    controller : LAPController
    """

    def __init__(self, options: StationOptions) -> None:
        self.options = options
        self.token: str | None = None
        self.url = self.rosbridge_url = ""
        self._stack: list[Callable] = []

    # ------------------------------------------------------------------ start
    async def __aenter__(self) -> Station:
        try:
            await self._start()
        except BaseException:
            await self.__aexit__(None, None, None)
            raise
        return self

    async def _start(self) -> None:
        from apprentice.app.session import Session, SessionConfig
        from apprentice.app.sim import sim_controller
        from apprentice.auth import load_or_create_token
        from apprentice.knowledge.publisher import StatePublisher
        from apprentice.robot.kinaesthetic import KinaestheticDemonstrations
        from apprentice.station.hand import HandGuiding
        from apprentice.station.telemetry import Telemetry
        from apprentice.watchdog import WatchdogConfig

        o = self.options
        if o.teacher not in ("hand", "virtual"):
            raise ValueError(f"teacher must be 'hand' or 'virtual', got {o.teacher!r}")
        self.token = load_or_create_token(o.home) if o.auth else None
        self.controller = controller = sim_controller(time_scale=1.0)
        forward = _Forward()
        virtual = KinaestheticDemonstrations(controller, seed=o.seed)
        config = SessionConfig(
            store=o.store,
            models_dir=o.models_dir,
            demonstrations=forward if o.teacher == "hand" else virtual,
            controller=controller,
            seed=o.seed,
            watchdog=WatchdogConfig(heartbeat_timeout_s=HEARTBEAT_TIMEOUT_S),
            nlu=o.language.nlu if o.language else None,
            nlg=o.language.nlg if o.language else None,
        )
        self.session = session = Session(config)  # with the arm's unit and the watchdog
        await session.__aenter__()
        self._stack.append(session.__aexit__)
        bus = session.bus
        self.relay = LogRelay(bus)
        logging.getLogger("apprentice").addHandler(self.relay)
        self._stack.append(lambda *_: logging.getLogger("apprentice").removeHandler(self.relay))

        manager = session.dialogue.manager
        self.hand = HandGuiding(
            bus,
            controller,
            teaching=lambda: session.state in ("teaching", "adapting", "recording"),
        )
        forward.source = self.hand
        self.publisher = StatePublisher(bus, session.kb)
        self.telemetry = Telemetry(
            bus,
            controller,
            session.skills,
            params=lambda: manager.params,
            partials=lambda: [
                d
                for d in (self.hand.recorded if o.teacher == "hand" else virtual.recorded)
                if "/" in d.label
            ],
        )
        self.speech = None
        if o.speech:
            from apprentice.station.voice import BrowserSpeech

            self.speech = BrowserSpeech(bus, **_speech_language(o.language))
        self.camera = None
        if o.camera:
            from apprentice.station.camera import CameraStreamer

            self.camera = CameraStreamer(self.telemetry.joints, self.telemetry.glue, fps=o.fps)
        for unit in (self.hand, self.publisher, self.telemetry, self.speech):
            if unit is not None:
                await self._enter(unit)
        if self.camera is not None:
            self.camera.start()
            self._stack.append(lambda *_: self.camera.stop())
        self.control = ControlUnit(
            bus,
            units=self.units,
            parameters=self._parameters(),
            dialogue=lambda: (
                session.state,
                manager.params.model_dump(exclude_none=True),
                self._advice(manager.params),
            ),
        )
        await self._enter(self.control)
        await self._serve()

    def _advice(self, params) -> list[str]:
        """The knowledge base's word on the dialogue's task: violations, recommendations."""
        key = params.to_json()
        if key == getattr(self, "_advice_key", None):
            return self._advice_text
        skills = self.session.skills
        text: list[str] = []
        try:
            report = skills.validate(params, complete=False)
            text += [v.text for v in report.violations] or (
                ["The task's parameters are valid."] if params.figurine else []
            )
            if params.glue_type:
                for r in skills.recommend(params.glue_type, params.figurine):
                    text.append(
                        f"Recommended {r.parameter.replace('_mm_s', '').replace('_mm', '')} for "
                        f"{r.glue_type} glue: {r.value:g} {r.unit}"
                        + (
                            f" (range {r.minimum:g}-{r.maximum:g})"
                            if r.minimum is not None and r.maximum is not None
                            else ""
                        )
                    )
        except Exception as exc:  # the page shows it; the status goes on
            text.append(f"The knowledge base could not check the task: {exc}")
        self._advice_key, self._advice_text = key, text
        return text

    async def _enter(self, unit) -> None:
        await unit.__aenter__()
        self._stack.append(unit.__aexit__)

    def units(self) -> list:
        """Every unit of the system, for the control page."""
        s = self.session
        units = [s.nlu_unit, s.dialogue, *s.arm_units, self.hand, self.publisher,
                 self.telemetry, self.speech, self.camera, getattr(self, "rosbridge", None),
                 getattr(self, "control", None)]  # fmt: skip
        return [u for u in units if u is not None]

    # ------------------------------------------------------------------ the servers
    async def _serve(self) -> None:
        import uvicorn

        from apprentice.station.rosbridge import RosbridgeServer, default_topics
        from apprentice.station.web import create_app

        o = self.options
        self.rosbridge = RosbridgeServer(
            self.session.bus,
            default_topics(writable=[GUI_TOPIC, HAND]),
            self._services(),
            host=o.host,
            port=o.rosbridge_port,
            token=self.token,
            allowed_origins=None,  # set below, once the web port is known
        )
        app_port = o.port
        sock = _bind(o.host, app_port)
        app_port = sock.getsockname()[1]
        origins = {f"http://{h}:{app_port}" for h in ("127.0.0.1", "localhost", o.host)}
        self.rosbridge.allowed_origins = origins
        await self._enter(self.rosbridge)
        app = create_app(
            self.camera,
            self.speech,
            rosbridge_port=self.rosbridge.port,
            token=self.token,
            host=o.host,
            allowed_origins=origins,
        )
        config = uvicorn.Config(app, log_level="warning", lifespan="off", access_log=False)
        self._web = uvicorn.Server(config)
        self._web_task = asyncio.ensure_future(self._web.serve(sockets=[sock]))
        while not self._web.started:
            if self._web_task.done():
                self._web_task.result()
                raise RuntimeError("the web server did not start")
            await asyncio.sleep(0.02)
        self._stack.append(self._stop_web)
        shown = "127.0.0.1" if o.host in ("0.0.0.0", "") else o.host
        self.url = f"http://{shown}:{app_port}/"
        self.rosbridge_url = f"ws://{shown}:{self.rosbridge.port}"

    async def _stop_web(self, *_: object) -> None:
        self._web.should_exit = True
        await self._web_task

    def _services(self) -> list:
        from apprentice.station.rosbridge import Service, ros_name

        def stop(_args: dict) -> dict:
            self.session.skills.stop("the operator pressed STOP")
            self.session.bus.publish(GUI_TOPIC, GuiCommand(command="stop", urgent=True))
            return {"success": True, "message": "stopping at the next control cycle"}

        def set_parameter(args: dict) -> dict:
            value = self.control.set_parameter(
                str(args.get("unit", "")), str(args.get("name", "")), args.get("value")
            )
            return {"success": True, "message": f"{args.get('unit')}.{args.get('name')} = {value}"}

        async def status(_args: dict) -> dict:
            return (await self.control.publish_once()).model_dump(mode="json")

        def logs(_args: dict) -> dict:
            return {"records": [r.model_dump(mode="json") for r in self.relay.recent]}

        def tasks(_args: dict) -> dict:
            from apprentice.skills.recorded import workpiece_outline
            from apprentice.station.telemetry import path_points

            kb = self.session.skills.kb
            figurines = self.session.skills.figurines()
            outlines = {}
            for name in figurines:
                try:
                    outlines[name] = path_points(workpiece_outline(kb, name).path_3d("outline"))
                except (KeyError, ValueError):  # a workpiece stored without an outline
                    continue
            return {
                "outlines": outlines,
                "learned": self.session.skills.learned_tasks(),
                "figurines": figurines,
                "topics": {ros_name(t): c.__name__ for t, c in sorted(TOPIC_TYPES.items())},
            }

        def paths(_args: dict) -> dict:
            last = self.telemetry.last_paths
            return last.model_dump(mode="json") if last else {}

        return [
            Service("/apprentice/stop", "std_srvs/Trigger", stop, public=True),
            Service(
                "/apprentice/station/set_parameter", "apprentice_srvs/SetParameter", set_parameter
            ),
            Service("/apprentice/station/status", "apprentice_srvs/Status", status, public=True),
            Service("/apprentice/station/logs", "apprentice_srvs/Logs", logs, public=True),
            Service("/apprentice/station/tasks", "apprentice_srvs/Tasks", tasks, public=True),
            Service("/apprentice/station/paths", "apprentice_srvs/Paths", paths, public=True),
        ]

    def _parameters(self) -> list[Parameter]:
        s = self.session
        watchdog = s.watchdog

        def watchdog_setter(name: str) -> Callable[[Any], None]:
            def set_(value: Any) -> None:
                watchdog.config = dataclasses.replace(watchdog.config, **{name: value})

            return set_

        def camera_setter(name: str) -> Callable[[Any], None]:
            return lambda value: setattr(self.camera, name, value)

        def publisher_period(value: float) -> None:
            self.publisher.period_s = value
            self._restarting = asyncio.ensure_future(_restart(self.publisher))

        params = [
            Parameter("nlu", "threshold", "float", lambda: s.nlu_unit.nlu.threshold,
                      lambda v: setattr(s.nlu_unit.nlu, "threshold", v), 0.0, 1.0,
                      "posterior the statistical fallback needs to decide an intent"),
            Parameter("watchdog", "heartbeat_timeout_s", "float",
                      lambda: watchdog.config.heartbeat_timeout_s,
                      watchdog_setter("heartbeat_timeout_s"), 0.02, 5.0,
                      "longest pause of the robot's state stream before the alarm, s"),
            Parameter("watchdog", "min_glue_ml", "float", lambda: watchdog.config.min_glue_ml,
                      watchdog_setter("min_glue_ml"), 0.0, 50.0,
                      "glue level below which the process stops, ml"),
            Parameter("state_publisher", "period_s", "float", lambda: self.publisher.period_s,
                      publisher_period, 0.1, 60.0, "time between two task-parameter snapshots, s"),
            Parameter("hand", "stiffness", "float", lambda: self.hand.hand.stiffness,
                      lambda v: setattr(self.hand.hand, "stiffness", v), 100.0, 5000.0,
                      "stiffness of the operator's pull on the glue head, N/m"),
        ]  # fmt: skip
        if self.camera is not None:
            params += [
                Parameter("camera", "fps", "float", lambda: self.camera.fps,
                          camera_setter("fps"), 1.0, 30.0, "most frames per second"),
                Parameter("camera", "shadows", "bool", lambda: self.camera.shadows,
                          camera_setter("shadows"), doc="cast shadows (slow with OSMesa)"),
            ]  # fmt: skip
        return params

    # ------------------------------------------------------------------ stop
    async def __aexit__(self, *exc: object) -> None:
        while self._stack:
            undo = self._stack.pop()
            try:
                result = undo(None, None, None)
                if asyncio.iscoroutine(result):
                    await result
            except Exception:
                log.exception("stopping the station: a part failed to stop")

    async def run_until_signalled(self) -> None:
        """Serve until SIGINT or SIGTERM."""
        done = asyncio.Event()
        loop = asyncio.get_running_loop()
        for sig in (signal.SIGINT, signal.SIGTERM):
            loop.add_signal_handler(sig, done.set)
        await done.wait()


def _speech_language(language: OperatorLanguage | None) -> dict[str, Any]:
    """The station's speech in the operator's language: the robot's voice, and the refusal of
    the page's recordings when no recogniser understands the language."""
    if language is None:
        return {}
    refusal = None if language.recognised else no_recogniser(language.code)
    return {"synthesiser": language.synthesiser(), "refusal": refusal}


async def _restart(unit) -> None:
    await unit.stop()
    await unit.start()


def _bind(host: str, port: int):
    import socket

    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except OSError as exc:
        sock.close()
        raise OSError(f"cannot serve the station on {host}:{port}: {exc.strerror}") from None
    sock.listen(64)
    sock.setblocking(False)
    return sock
