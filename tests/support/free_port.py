"""A free TCP port on loopback, for tests that must name a port up front.

powderdemd itself binds ``tcp://127.0.0.1:*`` and reports the port it got, which has no race;
this is for the few cases that need a concrete address before the server starts (the port is
free when returned, but another process may take it before it is used).
"""

import socket


def free_port(host: str = "127.0.0.1") -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return s.getsockname()[1]


def free_endpoint(host: str = "127.0.0.1") -> str:
    """``tcp://host:port`` with a currently free port."""
    return f"tcp://{host}:{free_port(host)}"
