"""Where a server listens: the ``connection.json`` that powderdemd writes into its data directory.

The server binds ``tcp://127.0.0.1:*`` (free ports) and records the endpoints it actually got,
so clients read this file instead of guessing ports.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Union

import zmq

PathLike = Union[str, os.PathLike]


@dataclass(frozen=True)
class ConnectionInfo:
    """The endpoints and identity of one running server."""

    endpoint: str  # the request/reply (ROUTER) endpoint
    pub_endpoint: str  # the stream (PUB) endpoint
    pid: int = 0
    protocol_version: str = ""
    server_version: str = ""
    curve_server_key: Optional[str] = None  # Z85 public key when the server runs CURVE
    data_dir: Optional[Path] = None  # where the server writes run files and checkpoints

    @classmethod
    def load(cls, path: PathLike) -> "ConnectionInfo":
        """Read a connection file; ``path`` may also be the data directory holding it."""
        path = Path(path)
        if path.is_dir():
            path = path / "connection.json"
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
        try:
            return cls(
                endpoint=data["endpoint"],
                pub_endpoint=data["pub_endpoint"],
                pid=int(data.get("pid", 0)),
                protocol_version=str(data.get("protocol_version", "")),
                server_version=str(data.get("server_version", "")),
                curve_server_key=data.get("curve_server_key") or None,
                data_dir=Path(data.get("data_dir") or path.resolve().parent),
            )
        except KeyError as missing:
            raise ValueError(f"{path}: connection file lacks {missing}") from None


KeyLike = Union[str, bytes, PathLike]
_Z85_KEY_LENGTH = 40


def read_key(key: KeyLike, which: str = "public") -> bytes:
    """A CURVE key as Z85 bytes, given the 40-character key itself or a file holding it.

    Key files are Z85 text, one key on a line (what ``powderdemd keygen`` writes); ZeroMQ
    certificate files (``public-key = "..."``, ``secret-key = "..."``) are read too.
    """
    if isinstance(key, bytes) and len(key) == _Z85_KEY_LENGTH:
        return key
    if isinstance(key, str) and len(key) == _Z85_KEY_LENGTH and not os.path.exists(key):
        return key.encode("ascii")
    path = Path(os.fsdecode(key))
    for line in path.read_text(encoding="ascii").splitlines():
        line = line.strip()
        if len(line) == _Z85_KEY_LENGTH and " " not in line:
            return line.encode("ascii")
        name, _, value = line.partition("=")
        if name.strip() == f"{which}-key":
            return value.strip().strip('"').encode("ascii")
    raise ValueError(f"{path}: no Z85 {which} key found")


def configure_curve(
    socket: zmq.Socket,
    server_key: KeyLike,
    public_key: Optional[KeyLike],
    secret_key: Optional[KeyLike],
) -> None:
    """Make ``socket`` a CURVE client of the server whose public key is ``server_key``.

    Without a keypair of our own an ephemeral one is made: the traffic is still encrypted, but a
    server with an allow-list will (rightly) not answer it.
    """
    if (public_key is None) != (secret_key is None):
        raise ValueError("give both curve_public_key and curve_secret_key, or neither")
    if public_key is None:
        public, secret = zmq.curve_keypair()
    else:
        public, secret = read_key(public_key, "public"), read_key(secret_key, "secret")
    socket.curve_serverkey = read_key(server_key, "public")
    socket.curve_publickey = public
    socket.curve_secretkey = secret
