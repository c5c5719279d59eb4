"""Helpers of the ``cuelearn play`` tests: a real server subprocess and a scripted WebSocket client."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def train_tiny_learner(out: Path, shots: int = 32) -> Path:
    """A learner run of ``shots`` shots (the cuelearn preset, a small replay buffer)."""
    from cuelearn.experiments.train import TrainConfig, Trainer

    config = TrainConfig.preset("cuelearn", shots=shots, replay_size=500, seed=0, checkpoint_every=shots)
    Trainer(config, out).run(progress=False)
    return out


def play_env() -> dict:
    env = dict(os.environ)
    src = str(ROOT / "src")
    env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env.setdefault("OMP_WAIT_POLICY", "passive")
    return env


def run_cli(*args, timeout: float = 120) -> subprocess.CompletedProcess:
    """``cuelearn play ARGS`` to its end (for the commands that must fail fast); on any free port
    unless ARGS give ``--port`` (the last one counts)."""
    return subprocess.run([sys.executable, "-m", "cuelearn", "play", "--no-browser", "--port", "0", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, env=play_env(), stdin=subprocess.DEVNULL)


class PlayServer:
    """``cuelearn play --no-browser`` on 127.0.0.1 and a free port, in a subprocess."""

    def __init__(self, data: Path, *args, port: int | None = None, timeout: float = 180) -> None:
        self.data = Path(data)
        self.port = port or free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.ws_url = f"ws://127.0.0.1:{self.port}/ws"
        self.log = open(self.data.parent / f"server-{self.port}.log", "w+")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "cuelearn", "play", "--no-browser", "--port", str(self.port), "--data",
             str(self.data), *map(str, args)],
            stdout=self.log, stderr=subprocess.STDOUT, env=play_env(), stdin=subprocess.DEVNULL)
        deadline = time.monotonic() + timeout
        while True:
            if self.proc.poll() is not None:
                raise RuntimeError(f"cuelearn play exited with {self.proc.returncode}: {self.output()}")
            try:
                if self.get("/api/health").get("ok"):
                    break
            except OSError:
                pass
            if time.monotonic() > deadline:
                self.kill()
                raise RuntimeError(f"cuelearn play did not start in {timeout} s: {self.output()}")
            time.sleep(0.2)

    def output(self) -> str:
        self.log.flush()
        self.log.seek(0)
        return self.log.read()

    def get(self, path: str, timeout: float = 30):
        with urllib.request.urlopen(self.url + path, timeout=timeout) as r:
            return json.loads(r.read().decode("utf-8"))

    def kill(self) -> None:
        """SIGKILL: nothing gets to clean up."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGKILL)
        self.proc.wait(timeout=30)

    def stop(self) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.kill()
        self.log.close()
        return self.proc.returncode


class Client:
    """A scripted player on the WebSocket: JSON in, JSON out."""

    def __init__(self, url: str, timeout: float = 120) -> None:
        from websockets.sync.client import connect

        self._connect = connect(url, max_size=None, open_timeout=timeout, close_timeout=5)
        self.ws = self._connect.__enter__()
        self.timeout = timeout
        self.hello = self.recv()
        assert self.hello["type"] == "hello", self.hello

    def send(self, msg) -> None:
        self.ws.send(msg if isinstance(msg, (str, bytes)) else json.dumps(msg))

    def recv(self, timeout: float | None = None) -> dict:
        return json.loads(self.ws.recv(timeout=self.timeout if timeout is None else timeout))

    def until_human(self) -> list[dict]:
        """Messages up to the state that hands the table to the human (or ends the frame)."""
        out = []
        while True:
            m = self.recv()
            out.append(m)
            if m["type"] == "error":
                return out
            if m["type"] == "state" and (m["over"] or m["turn"] == "human"):
                return out

    def new_game(self, opponent: str, seed: int | None = 0, **extra) -> list[dict]:
        msg = {"type": "new_game", "opponent": opponent, **extra}
        if seed is not None:
            msg["seed"] = seed
        self.send(msg)
        return self.until_human()

    def shot(self, power: float, angle: float) -> list[dict]:
        self.send({"type": "shot", "power": power, "angle": angle})
        return self.until_human()

    def close(self) -> None:
        self.ws.close()


def expert_shot(state: dict, table: str = "pool-7ft") -> tuple[float, float]:
    """The noiseless expert's (power, angle) from a state message's balls."""
    import numpy as np

    from cuelearn.agents import Expert
    from cuelearn.encodings import Balls, decode_actions
    from cuelearn.game import RED_IDS
    from cuelearn.physics import get_table

    t = get_table(table)
    b = state["balls"]
    reds = np.array([b[r] if b[r] is not None else (0.0, 0.0) for r in RED_IDS], dtype=np.float64)
    on = np.array([b[r] is not None for r in RED_IDS])
    act = Expert().action(Balls(b["white"], reds, on, t.width, t.length), "angle")
    p, a = decode_actions(np.asarray(act)[None], "angle")
    return float(p[0]), float(a[0])
