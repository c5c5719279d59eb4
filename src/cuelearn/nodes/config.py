"""Zenoh configuration for cuelearn's nodes.

Defaults keep everything on this machine: peer mode, multicast scouting off,
listening on ``tcp/127.0.0.1`` only. Other machines are reached by naming
endpoints (``--listen`` / ``--connect``) or by a Zenoh JSON5 configuration
file (``--zenoh-config``) for real deployments with routers; see
``docs/nodes.md``.

Zenoh is imported inside the functions that need it, so importing this module
(for instance to build the command-line parser) costs nothing.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Sequence

#: Port a sim node listens on when it is given no endpoint at all (Zenoh's own default port).
DEFAULT_PORT = 7447
#: Where a sim node listens, and a player node connects, by default.
DEFAULT_ENDPOINT = f"tcp/127.0.0.1:{DEFAULT_PORT}"
#: A Zenoh configuration file is small; a larger one is not read.
MAX_CONFIG_BYTES = 1 << 20
#: Listening endpoint with a port picked by the system (loopback only).
ANY_PORT_ENDPOINT = "tcp/127.0.0.1:0"

# How often a node retries an endpoint it cannot reach (a sim node that is not up yet
# or has restarted): start fast, back off to a couple of seconds.
_CONNECT_RETRY = {"period_init_ms": 200, "period_max_ms": 2000, "period_increase_factor": 2}

_ENDPOINT_RE = re.compile(r"^[a-z0-9]+/[^\s/].*$")


class ZenohConfigError(ValueError):
    """A bad Zenoh endpoint or configuration file (the message is one sentence for the user); the
    typed configurations' error is ``cuelearn.configs.ConfigError``."""


def check_endpoint(endpoint: str) -> str:
    """Return ``endpoint`` stripped if it looks like ``<protocol>/<address>``, else raise ``ZenohConfigError``."""
    text = str(endpoint).strip()
    if not _ENDPOINT_RE.match(text):
        raise ZenohConfigError(f"endpoint {endpoint!r} must look like tcp/HOST:PORT, for example {DEFAULT_ENDPOINT}")
    return text


def split_endpoints(values: Iterable[str] | str | None) -> list[str]:
    """Endpoints from repeated and/or comma-separated option values, checked and de-duplicated."""
    if values is None:
        return []
    if isinstance(values, str):
        values = [values]
    out: list[str] = []
    for value in values:
        for part in str(value).split(","):
            if part.strip():
                ep = check_endpoint(part)
                if ep not in out:
                    out.append(ep)
    return out


@dataclass
class NodeConfig:
    """What a node needs to open its Zenoh session.

    listen / connect: endpoints such as ``tcp/127.0.0.1:7447``.
    config_file: a Zenoh JSON5 file; when given it is the base and its own settings (mode,
    scouting, endpoints) are kept, except that ``listen`` / ``connect`` given here replace its
    endpoints.
    """

    listen: list[str] = field(default_factory=list)
    connect: list[str] = field(default_factory=list)
    config_file: str | None = None

    def to_zenoh(self):
        """Build the ``zenoh.Config``."""
        return make_zenoh_config(listen=self.listen, connect=self.connect, config_file=self.config_file)

    def with_ports(self) -> "NodeConfig":
        """This configuration with every ``tcp/HOST:0`` listening endpoint given
        a free port now, so that logs name the port the node listens on."""
        return NodeConfig(listen=[_free_port_endpoint(e) for e in self.listen], connect=list(self.connect),
                          config_file=self.config_file)

    def describe(self) -> str:
        parts = []
        if self.config_file:
            parts.append(f"config {self.config_file}")
        if self.listen:
            parts.append("listening on " + ", ".join(self.listen))
        if self.connect:
            parts.append("connecting to " + ", ".join(self.connect))
        return "; ".join(parts) or "zenoh defaults"


def _free_port_endpoint(endpoint: str) -> str:
    """``tcp/HOST:0`` -> ``tcp/HOST:PORT`` with a port free now (others as they are)."""
    import socket

    m = re.match(r"^tcp/(.+):0$", endpoint)
    if not m:
        return endpoint
    host = m.group(1).strip("[]")
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as sock:
        sock.bind((host, 0))
        port = sock.getsockname()[1]
    return f"tcp/{m.group(1)}:{port}"


def sim_node_config(listen: Sequence[str] | None = None, connect: Sequence[str] | None = None,
                    config_file: str | None = None) -> NodeConfig:
    """A sim node's configuration: it serves, so by default it listens on ``DEFAULT_ENDPOINT``.

    With ``connect`` only (it joins a graph through a router or another peer) it listens on a
    loopback port the system picks, so several sim nodes on one machine do not collide.
    """
    listen = split_endpoints(listen)
    connect = split_endpoints(connect)
    if not config_file and not listen:
        listen = [ANY_PORT_ENDPOINT] if connect else [DEFAULT_ENDPOINT]
    return NodeConfig(listen=listen, connect=connect, config_file=config_file)


def client_config(listen: Sequence[str] | None = None, connect: Sequence[str] | None = None,
                  config_file: str | None = None) -> NodeConfig:
    """A client's (player node, test client, benchmark) configuration: by default it connects to
    ``DEFAULT_ENDPOINT`` and listens on a loopback port the system picks."""
    listen = split_endpoints(listen)
    connect = split_endpoints(connect)
    if not config_file:
        if not connect:
            connect = [DEFAULT_ENDPOINT]
        if not listen:
            listen = [ANY_PORT_ENDPOINT]
    return NodeConfig(listen=listen, connect=connect, config_file=config_file)


def default_settings(listen: Sequence[str], connect: Sequence[str]) -> dict[str, Any]:
    """The JSON settings cuelearn applies when there is no configuration file."""
    settings: dict[str, Any] = {
        "mode": "peer",
        "scouting/multicast/enabled": False,
        "listen/endpoints": list(listen) or [ANY_PORT_ENDPOINT],
        "connect/retry": dict(_CONNECT_RETRY),
    }
    if connect:
        settings["connect/endpoints"] = list(connect)
    return settings


def make_zenoh_config(listen: Sequence[str] = (), connect: Sequence[str] = (), config_file: str | None = None):
    """A ``zenoh.Config``: peer mode on loopback with multicast scouting off, or ``config_file``
    (JSON5) with ``listen`` / ``connect`` replacing its endpoints where given.

    Raises ``ZenohConfigError`` with one sentence for a missing or invalid file or endpoint.
    """
    import zenoh

    listen = [check_endpoint(e) for e in listen]
    connect = [check_endpoint(e) for e in connect]
    if config_file:
        path = Path(config_file)
        if path.is_dir():
            raise ZenohConfigError(f"zenoh configuration file {config_file} is a folder, not a file")
        if not path.is_file():
            raise ZenohConfigError(f"zenoh configuration file {config_file} does not exist")
        try:
            with open(path, "rb") as fh:
                data = fh.read(MAX_CONFIG_BYTES + 1)
            if len(data) > MAX_CONFIG_BYTES:
                raise ZenohConfigError(f"zenoh configuration file {config_file} is larger than {MAX_CONFIG_BYTES} bytes")
            text = data.decode("utf-8")
        except UnicodeDecodeError:
            raise ZenohConfigError(f"zenoh configuration file {config_file} is not UTF-8 text") from None
        except OSError as exc:
            raise ZenohConfigError(f"cannot read zenoh configuration file {config_file} ({exc.strerror})") from None
        try:
            conf = zenoh.Config.from_json5(text)
        except zenoh.ZError as exc:
            raise ZenohConfigError(f"zenoh configuration file {config_file} is not valid: {_first_line(exc)}") from None
        settings: dict[str, Any] = {}
        if listen:
            settings["listen/endpoints"] = listen
        if connect:
            settings["connect/endpoints"] = connect
    else:
        conf = zenoh.Config()
        settings = default_settings(listen, connect)
    for key, value in settings.items():
        try:
            conf.insert_json5(key, json.dumps(value))
        except zenoh.ZError as exc:
            raise ZenohConfigError(f"bad zenoh setting {key}={json.dumps(value)}: {_first_line(exc)}") from None
    return conf


def open_session(node_config: NodeConfig):
    """Open the Zenoh session (use it as a context manager so it is always closed).

    Raises ``ZenohConfigError`` when Zenoh refuses (for instance a port already in use).
    """
    import zenoh

    conf = node_config.to_zenoh()
    try:
        return zenoh.open(conf)
    except zenoh.ZError as exc:
        raise ZenohConfigError(f"cannot open the zenoh session ({node_config.describe()}): {_short_zenoh_error(exc)}") from None


def _first_line(exc: BaseException) -> str:
    return str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__


def _short_zenoh_error(exc: BaseException) -> str:
    """Zenoh errors carry Rust source locations (`` at /root/.cargo/...``); keep the message only."""
    text = _first_line(exc)
    text = re.sub(r"\s+at /\S+\.rs:\d+\.?", "", text)
    m = re.search(r"\[([^\[\]]*\(os error \d+\))", text)
    if m:  # e.g. "127.0.0.1:7447: Address already in use (os error 98)"
        return m.group(1)
    return text.rstrip(".")
