"""``cuelearn simulate``: JSON Lines in (stdin), one JSON line out per input line.

The request/response format is a fixed contract (see ``cuelearn.physics.io``).
A bad line gets ``{"id": ..., "error": "..."}`` on its own output line; the
other lines are still simulated and the exit status is 1.

Answers stream: each is written as soon as its line is simulated (with
``--threads`` (old spelling ``--workers``), a group of lines at a time: every line read so far, at most
``CHUNK``, whenever reading more would wait), and memory stays bounded
whatever the input's length. Input is read as bytes; a line that is not
UTF-8, longer than ``MAX_LINE_BYTES`` or not strict JSON is answered with an
error. Output is ASCII.
"""

from __future__ import annotations

import argparse
import sys

from cuelearn.cli.arguments import bounded_int

MAX_LINE_BYTES = 1 << 20   # a 256-ball request is about 20 kB
CHUNK = 1024               # lines simulated together with --threads
MAX_WORKERS = 256
_READ = 1 << 16
# cuelearn.physics.engine's (importing it here would load numba for every command)
DEFAULT_MAX_EVENTS = 10_000
MAX_EVENTS_LIMIT = 1_000_000


def add_arguments(parser) -> None:
    parser.add_argument("--threads", type=bounded_int(0, MAX_WORKERS, "--threads"), default=0, metavar="N",
                        help="simulate the lines through simulate_batch on N threads (0: one by one)")
    # the old public spelling, still accepted (ladder's --workers are processes: a different thing)
    parser.add_argument("--workers", dest="threads", type=bounded_int(0, MAX_WORKERS, "--workers"),
                        default=argparse.SUPPRESS, help=argparse.SUPPRESS)
    parser.add_argument("--max-events", type=bounded_int(1, MAX_EVENTS_LIMIT, "--max-events"), default=None,
                        help=f"bound on events per shot, 1 to {MAX_EVENTS_LIMIT:,} (default {DEFAULT_MAX_EVENTS:,})")


def read_lines(stream, before_wait=lambda: None, would_wait=None):
    """Yield ``(line number, bytes or None)`` for each line of a binary stream;
    None stands for a line longer than ``MAX_LINE_BYTES`` (dropped unread).
    ``before_wait()`` runs whenever the next read may block (answers waiting
    to be written go out then): before every read, or where ``would_wait()``
    can tell, only before a read with nothing to read yet."""
    read = getattr(stream, "read1", stream.read)
    buf = bytearray()
    lineno = 0
    skipping = False  # inside an over-long line
    while True:
        if would_wait is None or would_wait():
            before_wait()
        chunk = read(_READ)
        if not chunk:
            break
        if isinstance(chunk, str):  # a text stream (tests, embedding)
            chunk = chunk.encode("utf-8", "surrogateescape")
        start = 0
        while True:
            nl = chunk.find(b"\n", start)
            if nl < 0:
                break
            lineno += 1
            if skipping:
                yield lineno, None
                skipping = False
            elif len(buf) + nl - start > MAX_LINE_BYTES:
                yield lineno, None
            elif not buf:  # (the common case: the whole line in this chunk, one copy)
                yield lineno, chunk[start:nl]
            else:
                buf += chunk[start:nl]
                yield lineno, bytes(buf)
            buf.clear()
            start = nl + 1
        if not skipping:
            buf += chunk[start:]
            if len(buf) > MAX_LINE_BYTES:
                buf.clear()
                skipping = True
    if skipping or buf:
        lineno += 1
        yield lineno, (None if skipping else bytes(buf))


def parse_line(lineno: int, data: bytes | None):
    """``(request, None)`` or ``(None, error answer)`` for one input line;
    ``(None, None)`` for a blank line."""
    from cuelearn.physics.io import RequestError, loads, parse_request, request_id

    where = f"line {lineno}"
    if data is None:
        return None, {"id": None, "error": f"{where} is longer than {MAX_LINE_BYTES:,} bytes"}
    if not data.strip():
        return None, None
    try:
        obj = loads(data, where)
    except RequestError as exc:
        return None, {"id": None, "error": str(exc)}
    try:
        return parse_request(obj), None
    except (RequestError, ValueError, OverflowError) as exc:
        return None, {"id": request_id(obj), "error": str(exc)}


class _Writer:
    def __init__(self, stream):
        self.stream = getattr(stream, "buffer", None)
        self.text = stream if self.stream is None else None
        self.failed = False

    def write(self, answer: dict) -> None:
        from cuelearn.physics.io import dumps

        self.failed |= "error" in answer
        line = dumps(answer) + "\n"
        if self.stream is not None:
            self.stream.write(line.encode("ascii"))
        else:
            self.text.write(line)

    def write_lines(self, lines: list[str]) -> None:
        """Answers already written as JSON (ASCII), one line each, in one write."""
        text = "".join(line + "\n" for line in lines)
        # an answer ends '"truncated": true}' or 'false}', an error line '"}'
        self.failed |= not all(line.endswith("e}") for line in lines)
        if self.stream is not None:
            self.stream.write(text.encode("ascii"))
        else:
            self.text.write(text)

    def flush(self) -> None:
        (self.stream or self.text).flush()


def run(args) -> int:
    from cuelearn.physics import simulate
    from cuelearn.physics.io import response

    max_events = args.max_events if args.max_events is not None else DEFAULT_MAX_EVENTS
    out = _Writer(sys.stdout)
    stdin = getattr(sys.stdin, "buffer", sys.stdin)
    if args.threads > 0:
        _run_pipelined(stdin, out, args.threads, max_events)
    else:
        for lineno, data in read_lines(stdin, out.flush):
            req, err = parse_line(lineno, data)
            if err is not None:
                out.write(err)
            elif req is not None:
                res = simulate(req.table, req.state, req.strike, models=req.models, max_events=max_events,
                               record=False, validate=False)
                out.write(response(req.id, res))
        out.flush()
    return 1 if out.failed else 0


def _would_wait(stream):
    """A function that says whether reading ``stream`` now might block: None
    (always assume so) unless it is a file descriptor select() can ask."""
    import select

    try:
        fd = stream.fileno()
        select.select([fd], [], [], 0)
    except (AttributeError, OSError, ValueError):
        return None
    return lambda: not select.select([fd], [], [], 0)[0]


def _run_pipelined(stdin, out: _Writer, workers: int, max_events: int) -> None:
    """``--workers``: the lines in groups of up to ``CHUNK``, each group read
    and checked (``_prepare``) while the one before it is simulated on a
    thread of its own (``_simulate``: numba's parallel loop lets the
    interpreter go on), and written (``_answers``) while the next one is. All
    that was read is answered whenever reading more would wait."""
    from concurrent.futures import ThreadPoolExecutor

    pending: list = []
    flight: list = []  # the group being simulated: (prepared, future)

    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="simulate") as pool:
        def submit() -> None:
            prepared = _prepare(pending)
            pending.clear()
            done = flight.pop() if flight else None
            if done is not None:
                batches = done[1].result()
            flight.append((prepared, pool.submit(_simulate, prepared[1], workers, max_events)))
            if done is not None:
                out.write_lines(_answers(done[0], batches))

        def drain() -> None:
            if pending:
                submit()
            if flight:
                prepared, future = flight.pop()
                out.write_lines(_answers(prepared, future.result()))
            out.flush()

        for lineno, data in read_lines(stdin, drain, _would_wait(stdin)):
            if data is not None and (not data or data.isspace()):  # a blank line (isspace: no copy)
                continue
            pending.append((lineno, data))
            if len(pending) >= CHUNK:
                submit()
        drain()


def _prepare(items):
    """The lines of ``items`` (``(line number, bytes or None)``) as groups to
    simulate and error answers: ``(answers, groups)``. Each line goes through
    the fast path (``physics.io.parse_fast``, ``check_rows``) and, where that
    has no verdict, the sentence-giving one (``parse_line``); the requests are
    grouped by table, models and ball ids, and ``answers`` holds the error
    line (JSON) of each refused line, None for the others."""
    import numpy as np

    from cuelearn.physics import BallState
    from cuelearn.physics.io import check_rows, dumps, parse_fast, row_from_request
    from cuelearn.physics.state import SLIDING, STATIONARY
    from cuelearn.physics.table import get_table

    answers: list = [None] * len(items)
    checked: set = set()  # items parse_request accepted already
    by_key: dict[tuple, list] = {}

    def slow(k: int):
        req, err = parse_line(*items[k])
        if err is not None:
            answers[k] = dumps(err)
            return None
        checked.add(k)
        return row_from_request(req)

    for k, (_, data) in enumerate(items):
        row = parse_fast(data) if data is not None else None
        if row is None:
            row = slow(k)
        if row is not None:
            by_key.setdefault((row.table, row.models, row.ids), []).append((k, row))
    groups = []
    for (table_name, models, ids), members in by_key.items():
        table = get_table(table_name)
        B, n = len(members), len(ids)
        xy = np.array([r.xy for _, r in members], dtype=np.float64).reshape(B, n, 2)
        moving = np.zeros((B, n, 5))
        strikes = np.zeros((B, 5))
        strike_ball = np.full(B, -1, dtype=np.int64)
        index = {bid: i for i, bid in enumerate(ids)}
        for b, (_, r) in enumerate(members):
            if r.motion is not None:
                moving[b] = np.array(r.motion, dtype=np.float64).reshape(n, 5)
            if r.strike is not None:
                strikes[b] = r.strike
                strike_ball[b] = index[r.strike_ball]
        keep = check_rows(table, xy, moving, strikes)
        for b in np.flatnonzero(~keep):
            k = members[b][0]
            keep[b] = k in checked or slow(k) is not None  # accepted: the same numbers
        if not keep.all():
            members = [m for m, kept in zip(members, keep) if kept]
            xy, moving, strikes, strike_ball = xy[keep], moving[keep], strikes[keep], strike_ball[keep]
        if members:
            motion = np.where((moving != 0).any(-1), SLIDING, STATIONARY).astype(np.int64)
            states = BallState(ids, xy, moving[:, :, 0:2], moving[:, :, 2:5], motion)
            groups.append(([k for k, _ in members], [r.id for _, r in members], table, models, states, strikes,
                           strike_ball))
    return answers, groups


def _simulate(groups, workers: int, max_events: int) -> list:
    """One ``simulate_batch`` per prepared group, on ``workers`` numba threads."""
    import numba

    from cuelearn.physics import simulate_batch

    numba.set_num_threads(min(workers, numba.config.NUMBA_NUM_THREADS))  # (per calling thread)
    # Tables handed to the threads one at a time as each finishes, not in fixed
    # halves: the reading thread takes turns on the same cores and slows one
    # half down (the results are the same bits; the env does the same).
    numba.set_parallel_chunksize(1)  # (per calling thread: this pool's own)
    return [simulate_batch(table, states, strikes, strike_ball, models=models, max_events=max_events,
                           validate=False)
            for _, _, table, models, states, strikes, strike_ball in groups]


def _answers(prepared, batches) -> list[str]:
    """Every answer line of a prepared chunk, in input order."""
    from cuelearn.physics.io import response_lines

    answers, groups = prepared
    for (rows, rids, *_), batch in zip(groups, batches):
        for k, line in zip(rows, response_lines(rids, batch)):
            answers[k] = line
    return answers
