"""The web server of ``cuelearn play``: FastAPI routes and the WebSocket game loop.

* ``GET /``: the page (``static/index.html``); ``/static/...``: its files.
* ``GET /api/health``: ``{"ok": true, "games": N, "learner": bool}``.
* ``GET /api/opponents``: ``{"opponents": [{"spec", "label"}, ...], "default": SPEC}``.
* ``GET /api/learner``: the learner's counters (shots learned, updates,
  confidence, ...), or 404 without one.
* ``WS /ws``: the game (``protocol``; docs/play.md).

A connection holds at most one game. Its messages are handled one at a
time in arrival order; the AI's visit is played by a task of its own, shot
by shot on the hub's game thread, so a message that arrives meanwhile is
answered at once (a shot then is out of turn). A bad message gets an
``error`` and changes nothing; an unexpected failure inside a shot is
logged and answered with an ``error`` too, and the server keeps serving. A
closed connection drops its game (an unfinished frame is abandoned): its
messages are read by a task of their own, so a close is seen at once, the
AI's visit stops after the shot in flight, and work it queued on the game
thread is skipped when its turn comes. A client that does not read what it
is sent is closed once ``MAX_BACKLOG_BYTES`` wait for it, or when one
message has not gone out in ``WRITE_TIMEOUT_S`` (a client that reads
nothing at all: the WebSocket layer's own ping cannot even be written to
it, so its ping timeout never fires).

Every request passes ``LocalOnly`` first (docs/play.md, "Security"): a
``Host`` the server does not listen as (DNS rebinding) is refused on every
route and on the upgrade, and a WebSocket handshake whose ``Origin`` is not
the server's own (or one given with ``--allow-origin``) is refused before
the upgrade; both answer HTTP 403.
"""

from __future__ import annotations

import asyncio
import ipaddress
import logging
import socket
import traceback
from pathlib import Path
from urllib.parse import urlsplit

from fastapi import FastAPI, WebSocket
from fastapi.responses import FileResponse, JSONResponse
from fastapi.staticfiles import StaticFiles

from .hub import Hub
from .protocol import ProtocolError, dumps, error, parse
from .session import AI, HUMAN, GameSession

__all__ = ["create_app", "STATIC", "WS_MAX_BYTES", "MAX_BACKLOG_BYTES", "INBOX_MESSAGES", "WRITE_TIMEOUT_S", "LocalOnly",
           "listen_names", "parse_origin"]

STATIC = Path(__file__).parent / "static"
WS_MAX_BYTES = 1 << 20  # frames past this are refused by the WebSocket layer itself (close 1009)
MAX_BACKLOG_BYTES = 16 << 20  # text waiting for a client that does not read (about 80 shots): then it is closed
INBOX_MESSAGES = 16  # messages read ahead of the one being handled; the rest wait in the client's socket
WRITE_TIMEOUT_S = 60.0  # one message not taken by the client in this long: it reads nothing, it is closed
LOOPBACK_NAMES = ("127.0.0.1", "localhost", "::1")
log = logging.getLogger("cuelearn.play")


def listen_names(*hosts: str) -> set[str]:
    """The host names (lower case, IPv6 without brackets) a server listening on ``hosts`` (the
    ``--host`` given, the address bound) answers to: the loopback names (127.0.0.1, localhost, ::1)
    and the hosts themselves; for a wildcard address (0.0.0.0, ::) also this machine's name and
    its addresses."""
    names = {n.lower() for n in LOOPBACK_NAMES} | {h.lower().strip("[]") for h in hosts}
    for host in hosts:
        try:
            wildcard = ipaddress.ip_address(host.strip("[]")).is_unspecified
        except ValueError:
            wildcard = False
        if wildcard:
            me = socket.gethostname()
            names |= {me.lower(), socket.getfqdn().lower()}
            try:
                names |= {info[4][0].lower() for info in socket.getaddrinfo(me, None)}
            except OSError:
                pass
    return names


def parse_origin(text: str) -> str:
    """``scheme://host[:port]`` (http or https, no path) in lower case; ValueError (one sentence) else."""
    try:
        u = urlsplit(text.strip())
        port = u.port
    except ValueError:
        u, port = None, None
    if u is None or u.scheme.lower() not in ("http", "https") or not u.hostname or u.path not in ("", "/") \
            or u.query or u.fragment or u.username or u.password:
        raise ValueError(f"{text!r} is not an origin: give scheme://host[:port], such as http://localhost:8000")
    host = f"[{u.hostname}]" if ":" in u.hostname else u.hostname
    return f"{u.scheme.lower()}://{host.lower()}" + (f":{port}" if port is not None else "")


def _split_host(value: str) -> tuple[str, int | None] | None:
    """A Host header's (name, port), or None when it is not one."""
    value = value.strip().lower()
    if value.startswith("["):
        end = value.find("]")
        if end < 0:
            return None
        name, rest = value[1:end], value[end + 1:]
    else:
        name, _, port = value.partition(":")
        rest = ":" + port if _ else ""
    if rest and (not rest.startswith(":") or not rest[1:].isdigit()):
        return None
    return name, int(rest[1:]) if rest else None


class LocalOnly:
    """ASGI middleware: refuse (HTTP 403) a request whose ``Host`` is not a name the server listens
    as on its port, and a WebSocket handshake whose ``Origin`` is not allowed (module docstring).

    A handshake without ``Origin`` is let through: browsers always send one, so it comes from a
    program on this machine (tests, scripts), not from a web page.
    """

    def __init__(self, app, port: int, hosts=("127.0.0.1",), allow_origins=()) -> None:
        self.app = app
        self.port = int(port)
        self.names = listen_names(*hosts)
        ports = [f":{self.port}"] + ([""] if self.port == 80 else [])
        own = {f"http://{f'[{n}]' if ':' in n else n}{p}" for n in self.names for p in ports}
        self.origins = own | {parse_origin(o) for o in allow_origins}

    def host_ok(self, value: str | None) -> bool:
        parts = _split_host(value) if value else None
        return parts is not None and parts[0] in self.names and (parts[1] or 80) == self.port

    def origin_ok(self, value: str | None) -> bool:
        if value is None:
            return True
        try:
            return parse_origin(value) in self.origins
        except ValueError:  # "null" and the like
            return False

    async def __call__(self, scope, receive, send):
        if scope["type"] not in ("http", "websocket"):
            return await self.app(scope, receive, send)
        headers = {}
        for k, v in scope.get("headers", ()):
            headers.setdefault(k.decode("latin-1").lower(), v.decode("latin-1"))
        why = None
        if not self.host_ok(headers.get("host")):
            why = "this server does not answer to that Host"
        elif scope["type"] == "websocket" and not self.origin_ok(headers.get("origin")):
            why = "this server does not accept WebSocket connections from that Origin"
        if why is None:
            return await self.app(scope, receive, send)
        log.info("cuelearn play: refused %s %s (Host %r, Origin %r): %s", scope["type"], scope.get("path"),
                 headers.get("host"), headers.get("origin"), why)
        if scope["type"] == "websocket":
            await receive()  # websocket.connect
            await send({"type": "websocket.close", "code": 1008})  # before accept: HTTP 403
            return
        body = (why + "\n").encode()
        await send({"type": "http.response.start", "status": 403,
                    "headers": [(b"content-type", b"text/plain; charset=utf-8"),
                                (b"content-length", str(len(body)).encode())]})
        await send({"type": "http.response.body", "body": body})


class Connection:
    """One WebSocket client and its game (module docstring)."""

    def __init__(self, hub: Hub, ws) -> None:
        self.hub = hub
        self.ws = ws
        self.loop = asyncio.get_running_loop()
        self.out: asyncio.Queue = asyncio.Queue()
        self.backlog = 0  # bytes of text queued and not yet written to the client
        self.gone = False  # the client closed, or was closed: nothing more is done for it
        self.session: GameSession | None = None
        self.ai_task: asyncio.Task | None = None
        self.frames_done = 0  # finished frames: the breaker alternates with them
        self._counted: set[str] = set()
        self._inbox: asyncio.Queue = asyncio.Queue(maxsize=INBOX_MESSAGES)

    def send(self, msg: dict) -> None:
        if self.gone:
            return
        text = dumps(msg)
        self.backlog += len(text)
        if self.backlog > MAX_BACKLOG_BYTES:
            log.warning("cuelearn play: closing a client that left %d bytes unread", self.backlog)
            self._leave()
            return
        self.out.put_nowait(text)

    def _leave(self) -> None:
        """Stop everything for this client (its close was seen, or it does not read)."""
        if self.gone:
            return
        self.gone = True
        if self.session is not None:
            self.session.closed = True  # the AI's visit stops after the shot in flight
        while not self.out.empty():  # what it did not read is dropped
            self.out.get_nowait()
        self.out.put_nowait(None)
        try:
            self._inbox.put_nowait(None)
        except asyncio.QueueFull:  # the handler is busy: it sees self.gone when it is done
            pass

    async def _writer(self) -> None:
        while True:
            text = await self.out.get()
            if text is None:
                return
            try:
                await asyncio.wait_for(self.ws.send_text(text), WRITE_TIMEOUT_S)
            except asyncio.TimeoutError:  # the client reads nothing: its socket stays full
                log.warning("cuelearn play: closing a client that read nothing for %g s", WRITE_TIMEOUT_S)
                self._leave()
                return
            self.backlog -= len(text)

    async def _reader(self) -> None:
        try:
            while True:
                message = await self.ws.receive()
                if message["type"] == "websocket.disconnect":
                    return
                await self._inbox.put(message)  # at most INBOX_MESSAGES ahead; then the socket holds them
        finally:
            self._leave()

    async def _on_game_thread(self, fn, *args):
        def job():
            if self.gone:  # queued before the close: not done
                raise ProtocolError("the connection was closed")
            return fn(*args)
        return await self.loop.run_in_executor(self.hub.executor, job)

    async def run(self) -> None:
        writer = asyncio.create_task(self._writer())
        self.send(await asyncio.wrap_future(self.hub.hello_future))
        reader = asyncio.create_task(self._reader())
        try:
            while not self.gone:
                message = await self._inbox.get()
                if message is None or self.gone:
                    break
                text = message.get("text")
                try:
                    msg = parse(text if text is not None else message.get("bytes") or b"")
                    if msg["type"] == "new_game":
                        await self._new_game(msg)
                    elif msg["type"] == "resume":
                        await self._resume(msg)
                    elif msg["type"] == "replay":
                        for m in await self._on_game_thread(self.hub.replay, msg["record"]):
                            self.send(m)
                    elif msg["type"] == "choice":
                        await self._choice(msg)
                    else:
                        await self._shot(msg)
                except ProtocolError as exc:
                    self.send(error(str(exc)))
                except Exception as exc:  # a bug or a failed save: say so, keep the connection and the server
                    log.error("cuelearn play: %s", "".join(traceback.format_exception(exc)))
                    self.send(error(f"the server failed on this message ({type(exc).__name__}: {exc})"))
        finally:
            self._leave()
            reader.cancel()
            s, self.session = self.session, None
            await self._stop_ai(s)
            if s is not None:
                await self.loop.run_in_executor(self.hub.executor, self.hub.drop, s)
            try:  # what was queued before the close goes out; a client that does not read gets 5 s
                await asyncio.wait_for(writer, 5.0)
            except (asyncio.TimeoutError, Exception):  # the socket is gone or stuck: nothing left to tell
                pass
            try:
                await reader
            except (asyncio.CancelledError, Exception):
                pass

    # ------------------------------------------------------------ messages
    async def _new_game(self, msg: dict) -> None:
        breaker = HUMAN if self.frames_done % 2 == 0 else AI
        # built first: a bad spec raises here and the game in progress stays as it was
        def start():
            s = self.hub.new_game(msg["opponent"], seed=msg["seed"], player=msg["player"], breaker=breaker,
                                  game=msg["game"], assist=msg["assist"], human_error=msg["human_error"])
            return s, s.state_message()

        await self._take(*(await self._on_game_thread(start)))

    async def _resume(self, msg: dict) -> None:
        """The name's frame in progress (this server's or a saved one), or ``no_frame``."""
        def find():
            s = self.hub.resume(msg["player"])
            return (s, {**s.state_message(), "resumed": True}) if s is not None else (None, None)

        session, state = await self._on_game_thread(find)
        if session is None:
            self.send({"type": "no_frame", "player": msg["player"]})
            return
        await self._take(session, state)

    async def _take(self, session: GameSession, state: dict) -> None:
        """Make ``session`` this connection's game (the previous one dropped) and show it."""
        old, self.session = self.session, session
        if self.gone:  # closed while the game was made: the finally of run drops it
            session.closed = True
        await self._stop_ai(old)
        if old is not None:
            await self.loop.run_in_executor(self.hub.executor, self.hub.drop, old)
        self.send(state)
        self._ai_if_due()

    async def _shot(self, msg: dict) -> None:
        s = self.session
        if s is None:
            raise ProtocolError("there is no game yet; send new_game first")
        if self.ai_task is not None and not self.ai_task.done() and not s.over:
            # sent while the AI's visit is played: out of turn, however the game thread's queue stands
            raise ProtocolError("it is the AI's visit; wait for its shots")
        # whose turn it is is checked on the game thread, after any AI shot queued before this one
        msgs = await self._on_game_thread(s.human_shot, msg["power"], msg["angle"], msg["a"], msg["b"], msg["theta"],
                                          msg["cue"], msg["push_out"], msg["called"])
        self._deliver(s, msgs)
        self._ai_if_due()

    async def _choice(self, msg: dict) -> None:
        """The human's answer to the AI's push out (nine-ball)."""
        s = self.session
        if s is None:
            raise ProtocolError("there is no game yet; send new_game first")
        if not hasattr(s, "human_choice"):
            raise ProtocolError("there is no push out to answer in the paper's game")
        self._deliver(s, await self._on_game_thread(s.human_choice, msg["option"]))
        self._ai_if_due()

    def _deliver(self, s: GameSession, msgs: list[dict]) -> None:
        for m in msgs:
            self.send(m)
        if s.finished and s.id not in self._counted:
            self._counted.add(s.id)
            self.frames_done += 1

    # ------------------------------------------------------------ the AI's visit
    def _ai_if_due(self) -> None:
        s = self.session
        if s is not None and not s.over and s.turn == "ai" and (self.ai_task is None or self.ai_task.done()):
            self.ai_task = asyncio.create_task(self._ai_visit(s))

    async def _ai_visit(self, s: GameSession) -> None:
        while self.session is s and not s.closed and not s.over and s.turn == "ai":
            try:
                msgs = await self._on_game_thread(s.ai_shot)
            except ProtocolError:
                return  # the game was closed meanwhile
            except Exception as exc:
                log.error("cuelearn play: %s", "".join(traceback.format_exception(exc)))
                if self.session is s:
                    self.send(error(f"the AI's shot failed ({type(exc).__name__}: {exc}); start a new game"))
                return
            if self.session is not s:  # replaced meanwhile: its messages are no one's
                return
            self._deliver(s, msgs)

    async def _stop_ai(self, s: GameSession | None) -> None:
        t, self.ai_task = self.ai_task, None
        if s is not None:
            s.closed = True  # a visit in progress stops after the shot on the game thread (if any)
        if t is not None and not t.done():
            try:
                await t
            except Exception:
                pass


def create_app(hub: Hub, *, port: int, hosts=("127.0.0.1",), allow_origins=()):
    """The app serving ``hub`` on ``port`` of ``hosts`` (the ``--host`` given and the address bound;
    module docstring): FastAPI behind ``LocalOnly``."""
    app = FastAPI(title="cuelearn play", docs_url=None, redoc_url=None, openapi_url=None)
    app.state.hub = hub

    @app.get("/")
    async def index():
        return FileResponse(STATIC / "index.html", media_type="text/html")

    @app.get("/api/health")
    async def health():
        return hub.health()

    @app.get("/api/opponents")
    async def opponents():
        return {"opponents": hub.opponents, "default": hub.opponents[0]["spec"] if hub.opponents else None}

    @app.get("/api/learner")
    async def learner():
        if hub.learner is None:
            return JSONResponse({"error": "this server has no learner"}, status_code=404)
        return await asyncio.get_running_loop().run_in_executor(hub.executor, hub.learner.info)

    @app.websocket("/ws")
    async def ws(websocket: WebSocket):
        await websocket.accept()
        await Connection(hub, websocket).run()

    app.mount("/static", StaticFiles(directory=STATIC), name="static")
    return LocalOnly(app, port, hosts, allow_origins)
