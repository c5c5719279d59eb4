"""The player node: one player playing several tables through the Zenoh graph.

The node keeps every table busy: each table is reset, then shot after shot, with all the
tables that are waiting for a shot served by one batched call to the player. Requests go
out asynchronously (``session.get`` with a callback), so while one sim node simulates,
the player already plays the other tables; tables spread over several sim nodes (several
machines) all run at once.

A sim node that disappears (the query ends with no reply: the node is gone, or no reply
within ``timeout``) puts its tables in *waiting*: the node probes them with a reset, with
backoff, and when the sim node answers again a new game starts on that table (the game
that was interrupted is dropped, not counted). A dead player does not affect a sim node.

With a learning brain (``--learn``) every shot reply is a training signal and the brain
checkpoints as it goes (see ``brain``).
"""

from __future__ import annotations

import json
import logging
import queue
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

from . import contract as C
from .brain import Brain, Decision
from .contract import ContractError, ResetRequest, ShotRequest

log = logging.getLogger("cuelearn.nodes.player")

DEFAULT_TIMEOUT = 30.0   # s without a reply before a query counts as lost
BACKOFF_START = 0.2      # s before the first probe of a table that stopped answering
BACKOFF_MAX = 2.0        # s between probes at most


class NodeUnavailable(Exception):
    """No reply: no sim node serves the key, it went away, or it did not answer in time."""


class RequestRejected(Exception):
    """The sim node answered with an error reply; ``str(exc)`` is its sentence."""


def request(session, key: str, payload: bytes | None, timeout: float) -> dict[str, Any]:
    """One query, blocking: the decoded JSON reply, or ``NodeUnavailable`` / ``RequestRejected``."""
    import zenoh

    # No consolidation: a reply is handed over the moment it arrives, not held back until the
    # query's final message (what AUTO consolidation waits for).
    replies = session.get(key, payload=payload, timeout=timeout, express=True,
                          consolidation=zenoh.ConsolidationMode.NONE)
    for reply in replies:
        if reply.ok is not None:
            return C.loads(reply.ok.payload.to_bytes(), "reply")
        try:
            raise RequestRejected(C.decode_error(reply.err.payload.to_bytes()))
        except ContractError as exc:
            raise RequestRejected(f"malformed error reply ({exc})") from None
    raise NodeUnavailable(f"no reply on {key}")


class TableClient:
    """Blocking shot/reset calls on one table (tests, benchmarks, simple clients)."""

    def __init__(self, session, table_id: str, timeout: float = DEFAULT_TIMEOUT):
        self.session = session
        self.table_id = C.check_table_id(table_id)
        self.timeout = timeout

    def shot(self, power: float, angle: float, **spin) -> dict[str, Any]:
        return C.check_shot_reply(request(self.session, C.shot_key(self.table_id),
                                          ShotRequest(power, angle, **spin).encode(), self.timeout))

    def reset(self, layout: str | None = None, seed: int | None = None) -> dict[str, Any]:
        return C.check_balls_message(request(self.session, C.reset_key(self.table_id),
                                             ResetRequest(layout, seed).encode(), self.timeout))


# ---------------------------------------------------------------- the async player loop

IDLE, RESETTING, READY, SHOOTING, WAITING, DONE = "idle", "resetting", "ready", "shooting", "waiting", "done"


@dataclass
class GameRecord:
    """One finished game on one table."""

    table: str
    game: int
    shots: int = 0
    total: float = 0.0
    reds_potted: int = 0
    white_potted: int = 0
    hit_red: int = 0
    seconds: float = 0.0
    cleared: bool = False
    first_shot: int = 0       # the node's shot counter when the game started
    rules: dict[str, Any] | None = None   # a rule game's: its name, fouls, winner, outcome

    def to_json(self) -> dict[str, Any]:
        out = {"table": self.table, "game": self.game, "shots": self.shots, "total": self.total,
               "reds_potted": self.reds_potted, "white_potted": self.white_potted, "hit_red": self.hit_red,
               "cleared": self.cleared, "seconds": round(self.seconds, 3)}
        if self.rules is not None:
            out.update(self.rules)
        return out


@dataclass
class _Table:
    table_id: str
    state: str = IDLE
    balls: dict[str, Any] | None = None
    decision: Decision | None = None
    record: GameRecord | None = None
    started: float = 0.0
    retry_at: float = 0.0
    backoff: float = BACKOFF_START
    waiting_since: float | None = None
    claimed: bool = False       # holds one of the --games slots
    seq: int = -1


@dataclass
class PlayerStats:
    games: list[GameRecord] = field(default_factory=list)
    shots: int = 0
    interrupted: int = 0
    rejected: int = 0
    waits: int = 0
    seconds: float = 0.0

    def summary(self) -> dict[str, Any]:
        n = len(self.games)
        total = sum(g.total for g in self.games)
        shots_in_games = sum(g.shots for g in self.games)
        return {
            "games": n, "shots": self.shots, "interrupted_games": self.interrupted, "rejected": self.rejected,
            "waits": self.waits, "seconds": round(self.seconds, 3),
            "shots_per_s": round(self.shots / self.seconds, 2) if self.seconds > 0 else 0.0,
            "mean_total": round(total / n, 3) if n else None,
            "white_potted_rate": round(sum(g.white_potted for g in self.games) / shots_in_games, 4)
            if shots_in_games else None,
        }


class PlayerNode:
    """Plays ``table_ids`` with ``brain`` on an open session until ``games`` games are finished
    (``None``: until stopped).

    on_game: called with each finished ``GameRecord``. reset: the reset request that starts
    every game. checkpoint_every: shots between the brain's checkpoints (learning brains).
    """

    def __init__(self, session, table_ids: Sequence[str], brain: Brain, *, games: int | None = None,
                 timeout: float = DEFAULT_TIMEOUT, reset: ResetRequest = ResetRequest(),
                 on_game: Callable[[GameRecord], None] | None = None, checkpoint_every: int = 1000,
                 backoff_max: float = BACKOFF_MAX, game: str = "paper"):
        import zenoh
        from zenoh.handlers import Callback

        self._Callback = Callback
        self._no_consolidation = zenoh.ConsolidationMode.NONE
        self.session = session
        self.brain = brain
        self.tables = [_Table(t) for t in C.parse_table_ids(list(table_ids))]
        self.games = games
        self.timeout = float(timeout)
        self.reset_request = reset
        self.on_game = on_game
        self.checkpoint_every = int(checkpoint_every)
        self.backoff_max = float(backoff_max)
        self.stats = PlayerStats()
        self.game_name = game  # "paper", or a rule game: contract version 2's messages
        self._events: queue.Queue = queue.Queue()
        self._claimed = 0
        self._game_no = 0
        self._since_checkpoint = 0

    # -- requests (asynchronous)
    def _send(self, tab: _Table, kind: str, payload: bytes) -> None:
        box: dict[str, Any] = {}
        lock = threading.Lock()

        def deliver(value) -> None:
            with lock:  # exactly one event per request: the first reply, or None at the end
                if "done" in box:
                    return
                box["done"] = True
            self._events.put((tab, kind, value))

        def on_reply(reply) -> None:
            try:
                if reply.ok is not None:
                    deliver(("ok", reply.ok.payload.to_bytes()))
                else:
                    deliver(("err", reply.err.payload.to_bytes()))
            except Exception as exc:  # pragma: no cover - defensive
                deliver(("err", C.dumps(C.error_message(f"unreadable reply ({exc})"))))

        def on_done() -> None:
            deliver(None)  # no effect when a reply came first

        try:
            # no consolidation: the reply is handed over as it arrives, not at the query's end
            self.session.get(C.key(tab.table_id, kind), self._Callback(on_reply, on_done), payload=payload,
                             timeout=self.timeout, express=True, consolidation=self._no_consolidation)
        except Exception as exc:  # the session refused (closing): same as no reply
            log.debug("table %s: %s query failed to start: %s", tab.table_id, kind, exc)
            self._events.put((tab, kind, None))

    def _start_game(self, tab: _Table) -> None:
        tab.state = RESETTING
        self._send(tab, C.RESET, self.reset_request.encode())

    # -- the loop
    def run(self, stop: threading.Event | None = None) -> PlayerStats:
        stop = stop or threading.Event()
        t0 = time.perf_counter()
        try:
            while not stop.is_set():
                now = time.monotonic()
                for tab in self.tables:
                    if tab.state == IDLE:
                        if not tab.claimed:
                            if self.games is not None and self._claimed >= self.games:
                                tab.state = DONE
                                continue
                            tab.claimed = True
                            self._claimed += 1
                        self._start_game(tab)
                    elif tab.state == WAITING and now >= tab.retry_at:
                        self._start_game(tab)
                ready = [tab for tab in self.tables if tab.state == READY]
                if ready:
                    decisions = self.brain.act([tab.balls for tab in ready], [tab.table_id for tab in ready])
                    for tab, decision in zip(ready, decisions):
                        tab.decision = decision
                        tab.state = SHOOTING
                        self._send(tab, C.SHOT, decision.request.encode())
                if all(tab.state == DONE for tab in self.tables):
                    break
                try:
                    event = self._events.get(timeout=0.05)
                except queue.Empty:
                    continue
                self._handle(*event)
                while True:  # take everything that has arrived, then act on all ready tables at once
                    try:
                        event = self._events.get_nowait()
                    except queue.Empty:
                        break
                    self._handle(*event)
        finally:
            self.stats.seconds = time.perf_counter() - t0
            self._drain_in_flight()
            path = self.brain.checkpoint(final=True)
            if path:
                log.info("checkpoint written to %s", path)
        return self.stats

    def _drain_in_flight(self, wait: float = 2.0) -> None:
        """Wait briefly for queries still in flight so no callback outlives the session."""
        deadline = time.monotonic() + wait
        in_flight = sum(1 for tab in self.tables if tab.state in (RESETTING, SHOOTING))
        while in_flight and time.monotonic() < deadline:
            try:
                tab, kind, _ = self._events.get(timeout=0.05)
            except queue.Empty:
                continue
            in_flight -= 1

    def _handle(self, tab: _Table, kind: str, reply) -> None:
        if reply is None:
            self._lost(tab, kind, "no reply (sim node gone or not answering)")
            return
        status, payload = reply
        if status == "err":
            try:
                message = C.decode_error(payload)
            except ContractError as exc:
                message = f"malformed error reply ({exc})"
            self.stats.rejected += 1
            log.warning("table %s: %s rejected: %s", tab.table_id, kind, message)
            self._lost(tab, kind, f"error reply: {message}")
            return
        try:
            if self.game_name != "paper":
                msg = (C.decode_rule_balls_message(payload, self.game_name) if kind == C.RESET
                       else C.decode_rule_shot_reply(payload, self.game_name))
            elif kind == C.RESET:
                msg = C.decode_balls_message(payload)
            else:
                msg = C.decode_shot_reply(payload)
        except ContractError as exc:
            self.stats.rejected += 1
            self._lost(tab, kind, f"reply breaks the contract ({exc})")
            return
        if tab.waiting_since is not None:
            log.info("table %s: sim node answers again after %.1f s; starting a new game", tab.table_id,
                     time.monotonic() - tab.waiting_since)
            tab.waiting_since = None
        tab.backoff = BACKOFF_START
        if kind == C.RESET:
            self.brain.new_game(tab.table_id)
            tab.balls = msg
            tab.seq = msg["seq"]
            self._game_no += 1
            tab.record = GameRecord(tab.table_id, self._game_no, first_shot=self.stats.shots)
            if self.game_name != "paper":
                tab.record.rules = {"ruleset": self.game_name, "fouls": 0, "winner": None, "outcome": None}
            tab.started = time.perf_counter()
            tab.state = READY
            return
        if msg["seq"] <= tab.seq or msg["shots"] != tab.record.shots + 1:
            # seq went back (the sim node restarted between two shots) or another client played
            # this game in between: the shot was not played on the table the player saw
            log.warning("table %s: the game changed under the player (seq %d after %d, shot %d after %d); "
                        "starting a new game", tab.table_id, msg["seq"], tab.seq, msg["shots"], tab.record.shots)
            if tab.record.shots > 0:
                self.stats.interrupted += 1
            tab.record = None
            tab.decision = None
            tab.state = IDLE
            return
        self._shot_done(tab, msg)

    def _shot_done(self, tab: _Table, reply: dict[str, Any]) -> None:
        self.stats.shots += 1
        rec = tab.record
        rec.shots += 1
        if rec.rules is not None:  # a rule game: object balls for reds, a legal first hit for hit_red
            objects = [b for b in reply["potted"] if b != "cue"]
            rec.total += len(objects) if reply["legal"] else 0
            rec.reds_potted += len(objects)
            rec.white_potted += int("cue" in reply["potted"])
            rec.hit_red += int(reply["first_hit"] is not None)
            rec.rules["fouls"] += int(bool(reply["fouls"]))
            rec.rules["winner"] = reply["rules"]["winner"]
            rec.rules["outcome"] = reply["rules"]["outcome"]
        else:
            rec.total += reply["reward"]
            rec.reds_potted += len(reply["potted"])
            rec.white_potted += int(reply["white_potted"])
            rec.hit_red += int(reply["hit_red"])
        if tab.decision is not None:
            self.brain.learn(tab.decision, reply, rec)
            tab.decision = None
        self._since_checkpoint += 1
        if self.brain.learning and self._since_checkpoint >= self.checkpoint_every:
            self._since_checkpoint = 0
            path = self.brain.checkpoint()
            if path:
                log.info("checkpoint written to %s", path)
        tab.balls = C.rule_balls_of_reply(reply) if rec.rules is not None else C.balls_of_reply(reply)
        tab.seq = reply["seq"]
        if reply["game_over"]:
            rec.seconds = time.perf_counter() - tab.started
            if rec.rules is not None:  # a rule game: cleared when the frame was won (not cut by the shot limit)
                rec.cleared = reply["rules"]["winner"] is not None
            else:
                rec.cleared = all(b["potted"] for b in reply["balls"] if b["id"] != C.BALL_IDS[0])
            self.brain.game_over(rec, rec.cleared)
            self.stats.games.append(rec)
            tab.record = None
            tab.claimed = False
            tab.state = IDLE
            if self.on_game is not None:
                self.on_game(rec)
        else:
            tab.state = READY

    def _lost(self, tab: _Table, kind: str, why: str) -> None:
        if tab.record is not None and tab.record.shots > 0:
            self.stats.interrupted += 1
        tab.record = None
        tab.decision = None
        tab.state = WAITING
        now = time.monotonic()
        if tab.waiting_since is None:
            tab.waiting_since = now
            self.stats.waits += 1
            log.warning("table %s: %s on %s; waiting for the sim node", tab.table_id, why, kind)
        tab.retry_at = now + tab.backoff
        tab.backoff = min(self.backoff_max, tab.backoff * 2)


def run_player_node(node_config, table_ids: Sequence[str], brain: Brain, stop: threading.Event, *,
                    out=None, **options) -> PlayerStats:
    """Open a session, play until done or ``stop``; each finished game is written to ``out``
    (a text stream) as one JSON line."""
    from .config import open_session

    def on_game(rec: GameRecord) -> None:
        if out is not None:
            out.write(json.dumps(rec.to_json()) + "\n")
            out.flush()

    with open_session(node_config) as session:
        node = PlayerNode(session, table_ids, brain, on_game=on_game, **options)
        stats = node.run(stop)
    return stats
