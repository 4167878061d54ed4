"""``apprentice station``: the whole system on the simulated iiwa, with its web station.

One process runs the bus, the knowledge base, the NLU and dialogue manager, the skill server,
the MuJoCo iiwa with its LAP controller (paced in real time), the robot unit and the watchdog,
the state publisher, speech (the browser's microphone through the system's recogniser, the
robot's voice synthesised for the browser), the operator's hand on the arm, the live figures,
the camera, and two servers on the loopback:

* the web face (``http://127.0.0.1:8080``): the operator page and ``/control``;
* the rosbridge v2 endpoint (``ws://127.0.0.1:9090``) through which the pages -- and any other
  rosbridge client -- talk to the system.

With ``connect`` (``apprentice station --connect ENDPOINT``) the station joins a system already
running in other processes (``apprentice serve ... --listen ENDPOINT``) over Zenoh instead: this
process holds only the station's own units -- the telemetry and the camera, fed by the arm's
state stream over the bus, speech, the control unit and the two servers
(:mod:`apprentice.station.remote`).
"""

from __future__ import annotations

import asyncio
import dataclasses
import importlib
import logging
import signal
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from apprentice.app.languages import OperatorLanguage, no_recogniser
from apprentice.bus import Bus
from apprentice.dialogue.frame import GUI_TOPIC, GuiCommand
from apprentice.messages import TOPIC_TYPES, TaskParameters, topics
from apprentice.skills.server import SkillServer
from apprentice.station.control import ControlUnit, LogRelay, Parameter
from apprentice.station.messages import HAND, TELEMETRY

if TYPE_CHECKING:
    from apprentice.app.session import Session
    from apprentice.knowledge.publisher import StatePublisher
    from apprentice.station.camera import CameraStreamer
    from apprentice.station.hand import HandGuiding
    from apprentice.station.remote import RemoteSystem
    from apprentice.station.rosbridge import RosbridgeServer
    from apprentice.station.voice import BrowserSpeech

__all__ = ["Station", "StationOptions"]

log = logging.getLogger(__name__)

#: The watchdog's heartbeat timeout at the station, s. The arm, the camera's feeding, both
#: servers and the dialogue share one process (and, here, two cores with other work); a pause of
#: the whole process longer than the chat's 0.5 s is not a fault of the arm.
HEARTBEAT_TIMEOUT_S = 1.0
#: A unit whose topic has been silent this long is reported failed on the control page, s.
HEARTBEATS = {"robot": (topics.ROBOT_STATE, 1.0), "telemetry": (TELEMETRY, 2.0)}
#: The modules the station is made of, imported in a worker thread before it starts (FastAPI
#: and pydantic's schemas, MuJoCo, the NLU's grammar: about a second of the loop otherwise).
PARTS = (
    "uvicorn",
    "apprentice.station.web",
    "apprentice.station.rosbridge",
    "apprentice.station.telemetry",
)
#: ... and those of the system in this process, or of the station joined to one elsewhere
EMBEDDED_PARTS = (
    "apprentice.app.session",
    "apprentice.app.sim",
    "apprentice.knowledge.publisher",
    "apprentice.robot.kinaesthetic",
    "apprentice.station.hand",
)
JOINED_PARTS = ("apprentice.station.remote", "apprentice.zenoh_transport")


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
    connect : list of str
        Zenoh endpoints of a system already running under ``apprentice serve ... --listen``:
        join it instead of starting one (empty: the whole system in this process).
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
    connect: list[str] = field(default_factory=list)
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
        self.session: Session | None = None
        self.remote: RemoteSystem | None = None
        self.hand: HandGuiding | None = None
        self.publisher: StatePublisher | None = None
        self.speech: BrowserSpeech | None = None
        self.camera: CameraStreamer | None = None
        self.rosbridge: RosbridgeServer | None = None
        self.control: ControlUnit | None = None
        self._advice_cache: tuple[str, list[str]] = ("", [])

    # ------------------------------------------------------------------ start
    async def __aenter__(self) -> Station:
        try:
            await self._start()
        except BaseException:
            await self.__aexit__(None, None, None)
            raise
        return self

    async def _start(self) -> None:
        from apprentice.auth import load_or_create_token

        o = self.options
        if o.teacher not in ("hand", "virtual"):
            raise ValueError(f"teacher must be 'hand' or 'virtual', got {o.teacher!r}")
        self.token = load_or_create_token(o.home) if o.auth else None
        # what blocks for long is done in worker threads, so that the loop (and with it the
        # bus: a stop, the watchdog's heartbeat) runs on while the station starts
        await asyncio.to_thread(_import, _parts(o))
        if o.connect:
            await self._join(o.connect)
        else:
            await self._embed()
        bus = self.bus
        self.speech = None
        if o.speech:
            from apprentice.station.voice import BrowserSpeech

            self.speech = BrowserSpeech(bus, **_speech_language(o.language))
            await self._enter(self.speech)
        self.camera = None
        if o.camera:
            from apprentice.station.camera import CameraStreamer

            self.camera = camera = CameraStreamer(
                self.telemetry.joints, self.telemetry.glue, fps=o.fps
            )
            camera.start()
            self._stack.append(lambda *_: camera.stop())
        self.control = ControlUnit(
            bus,
            units=self.units,
            parameters=self._parameters(),
            heartbeats=HEARTBEATS,
            dialogue=self._dialogue,
        )
        await self._enter(self.control)
        await self._serve()

    async def _embed(self) -> None:
        """The whole system in this process: the session (knowledge base, dialogue, skill
        server, the arm's unit and the watchdog), the operator's hand, the state publisher."""
        from apprentice.app.session import Session, SessionConfig, open_knowledge
        from apprentice.app.sim import sim_controller
        from apprentice.knowledge.publisher import StatePublisher
        from apprentice.robot.kinaesthetic import KinaestheticDemonstrations
        from apprentice.station.hand import HandGuiding
        from apprentice.station.telemetry import Telemetry
        from apprentice.watchdog import WatchdogConfig

        o = self.options
        # the knowledge base is opened here, closed after every unit that uses it: the arm
        # takes the workpieces' outlines from it, the session everything else
        kb = await asyncio.to_thread(open_knowledge, o.store)
        self._stack.append(lambda *_: kb.close())
        self.controller = controller = await asyncio.to_thread(sim_controller, 1.0, kb)
        forward = _Forward()
        virtual = KinaestheticDemonstrations(controller, seed=o.seed)
        config = SessionConfig(
            knowledge=kb,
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
        self.bus = bus = session.bus
        self._relay_logs()

        manager = session.dialogue.manager
        self.hand = hand = HandGuiding(
            bus,
            controller,
            teaching=lambda: session.state in ("teaching", "adapting", "recording"),
        )
        forward.source = hand
        self.publisher = StatePublisher(bus, session.kb)

        def status() -> tuple[str, float]:
            now = controller.status()
            return now.state, now.progress

        self.telemetry = Telemetry(
            bus,
            controller.kinematics,
            params=lambda: manager.params,
            partials=lambda: [
                d
                for d in (hand.recorded if o.teacher == "hand" else virtual.recorded)
                if "/" in d.label
            ],
            model=self._embedded_skills()._model,
            status=status,
        )
        for unit in (self.hand, self.publisher, self.telemetry):
            await self._enter(unit)

    def _embedded_skills(self) -> SkillServer:
        """The embedded session's skill server: in this process, never a remote one."""
        assert self.session is not None and isinstance(self.session.skills, SkillServer)
        return self.session.skills

    async def _join(self, connect: list[str]) -> None:
        """Join a system running in other processes (``apprentice serve ... --listen``): the
        station's own units on a Zenoh bus; the arm is seen through its state stream."""
        from apprentice.station.remote import RemoteSystem
        from apprentice.station.telemetry import Telemetry
        from apprentice.zenoh_transport import ZenohTransport

        self.bus = bus = Bus(ZenohTransport(connect=connect, name="station"))
        await bus.start()
        self._stack.append(lambda *_: bus.stop())
        self._relay_logs()
        self.remote = remote = RemoteSystem(bus, connect)
        await self._enter(remote)
        self.telemetry = Telemetry(
            bus, remote.kinematics, params=remote.params, partials=list, model=None, status=None
        )
        await self._enter(self.telemetry)
        await self._enter(remote.robot)

    def _relay_logs(self) -> None:
        self.relay = relay = LogRelay(self.bus)
        logging.getLogger("apprentice").addHandler(relay)
        self._stack.append(lambda *_: logging.getLogger("apprentice").removeHandler(relay))

    def _dialogue(self) -> tuple[str, dict, list[str]]:
        """The dialogue's state, its task's parameters and the knowledge base's advice."""
        if self.session is None:
            assert self.remote is not None
            params = self.remote.params()
            return "in another process", params.model_dump(exclude_none=True), []
        manager = self.session.dialogue.manager
        return (
            self.session.state,
            manager.params.model_dump(exclude_none=True),
            self._advice(manager.params),
        )

    def _advice(self, params: TaskParameters) -> list[str]:
        """The knowledge base's word on the dialogue's task: violations, recommendations."""
        key = params.to_json()
        if key == self._advice_cache[0]:
            return self._advice_cache[1]
        assert self.session is not None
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
        self._advice_cache = (key, text)
        return text

    async def _enter(self, unit) -> None:
        await unit.__aenter__()
        self._stack.append(unit.__aexit__)

    def units(self) -> list:
        """Every unit of the system in this process (and, joined to a system, the robot seen
        through its state stream), for the control page."""
        s = self.session
        system: list = [self.remote.robot] if self.remote is not None else []
        if s is not None:
            system = [s.nlu_unit, s.dialogue, *s.arm_units, self.hand, self.publisher]
        units = [*system, self.telemetry, self.speech, self.camera, self.rosbridge, self.control]
        return [u for u in units if u is not None]

    # ------------------------------------------------------------------ the servers
    async def _serve(self) -> None:
        import uvicorn

        from apprentice.station.rosbridge import RosbridgeServer, default_topics
        from apprentice.station.web import create_app

        o = self.options
        self.rosbridge = RosbridgeServer(
            self.bus,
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
        app = await asyncio.to_thread(  # FastAPI makes the routes' models: a worker thread
            create_app,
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

        reason = "the operator pressed STOP"

        def stop(_args: dict) -> dict:  # synchronous: the arm holds at its next cycle
            assert self.session is not None
            self.session.skills.stop(reason)
            self.bus.publish(GUI_TOPIC, GuiCommand(command="stop", urgent=True))
            return {"success": True, "message": "stopping at the next control cycle"}

        async def stop_remote(_args: dict) -> dict:
            assert self.remote is not None
            return {"success": True, "message": await self.remote.stop_robot(reason)}

        def set_parameter(args: dict) -> dict:
            assert self.control is not None
            value = self.control.set_parameter(
                str(args.get("unit", "")), str(args.get("name", "")), args.get("value")
            )
            return {"success": True, "message": f"{args.get('unit')}.{args.get('name')} = {value}"}

        async def status(_args: dict) -> dict:
            assert self.control is not None
            return (await self.control.publish_once()).model_dump(mode="json")

        def logs(_args: dict) -> dict:
            return {"records": [r.model_dump(mode="json") for r in self.relay.recent]}

        async def tasks(_args: dict) -> dict:
            from apprentice.skills.recorded import workpiece_outline
            from apprentice.station.telemetry import path_points

            if self.session is None:
                assert self.remote is not None
                kb, figurines, learned = await self.remote.tasks()
            else:
                skills = self._embedded_skills()
                kb, figurines, learned = skills.kb, skills.figurines(), skills.learned_tasks()
            outlines = {}
            for name in figurines:
                try:
                    outlines[name] = path_points(workpiece_outline(kb, name).path_3d("outline"))
                except (KeyError, ValueError):  # a workpiece stored without an outline
                    continue
            return {
                "outlines": outlines,
                "learned": learned,
                "figurines": figurines,
                "topics": {ros_name(t): c.__name__ for t, c in sorted(TOPIC_TYPES.items())},
            }

        def paths(_args: dict) -> dict:
            last = self.telemetry.last_paths
            return last.model_dump(mode="json") if last else {}

        return [
            Service(
                "/apprentice/stop",
                "std_srvs/Trigger",
                stop if self.session is not None else stop_remote,
                public=True,
            ),
            Service(
                "/apprentice/station/set_parameter", "apprentice_srvs/SetParameter", set_parameter
            ),
            Service("/apprentice/station/status", "apprentice_srvs/Status", status, public=True),
            Service("/apprentice/station/logs", "apprentice_srvs/Logs", logs, public=True),
            Service("/apprentice/station/tasks", "apprentice_srvs/Tasks", tasks, public=True),
            Service("/apprentice/station/paths", "apprentice_srvs/Paths", paths, public=True),
        ]

    def _parameters(self) -> list[Parameter]:
        params = self._system_parameters() if self.session is not None else []
        speech, camera = self.speech, self.camera
        if speech is not None:
            params.append(
                Parameter("speech", "beam", "int", lambda: speech.beam,
                          lambda v: setattr(speech, "beam", v), 1, 16,
                          "the recogniser's beam width (and n-best length): wider finds more, "
                          "slower")
            )  # fmt: skip
        if camera is not None:

            def camera_setter(name: str) -> Callable[[Any], None]:
                return lambda value: setattr(camera, name, value)

            params += [
                Parameter("camera", "fps", "float", lambda: camera.fps,
                          camera_setter("fps"), 1.0, 30.0, "most frames per second"),
                Parameter("camera", "shadows", "bool", lambda: camera.shadows,
                          camera_setter("shadows"), doc="cast shadows (slow with OSMesa)"),
            ]  # fmt: skip
        return params

    def _system_parameters(self) -> list[Parameter]:
        """The parameters of the units of a system in this process."""
        s, hand, publisher = self.session, self.hand, self.publisher
        assert s is not None and hand is not None and publisher is not None
        watchdog = s.watchdog
        assert watchdog is not None

        def watchdog_setter(name: str) -> Callable[[Any], None]:
            def set_(value: Any) -> None:
                watchdog.config = dataclasses.replace(watchdog.config, **{name: value})

            return set_

        def publisher_period(value: float) -> None:
            publisher.period_s = value
            self._restarting = asyncio.ensure_future(_restart(publisher))

        return [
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
            Parameter("state_publisher", "period_s", "float", lambda: publisher.period_s,
                      publisher_period, 0.1, 60.0, "time between two task-parameter snapshots, s"),
            Parameter("hand", "stiffness", "float", lambda: hand.hand.stiffness,
                      lambda v: setattr(hand.hand, "stiffness", v), 100.0, 5000.0,
                      "stiffness of the operator's pull on the glue head, N/m"),
        ]  # fmt: skip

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


def _parts(options: StationOptions) -> list[str]:
    """The modules a station started with ``options`` is made of (see :data:`PARTS`)."""
    parts = [*PARTS, *(JOINED_PARTS if options.connect else EMBEDDED_PARTS)]
    if options.speech:
        parts += ["apprentice.station.voice", "apprentice.speech.whisper"]
    if options.camera:
        parts.append("apprentice.station.camera")
    return parts


def _import(modules: list[str]) -> None:
    """Import ``modules`` (in a worker thread: the import lock makes that safe)."""
    for name in modules:
        importlib.import_module(name)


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
