"""CURVE and binding: with keys, only clients on the allow-list get answers; without keys the
server refuses to bind beyond loopback, and any refusal to start says why."""

import socket
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

import zmq

import powderdem
import small_scenes
from free_port import free_endpoint
from server_fixture import ServerProcess, find_binary


def temp_dir(test: unittest.TestCase, prefix: str) -> Path:
    """A temporary directory removed when the test ends."""
    holder = tempfile.TemporaryDirectory(prefix=prefix)
    test.addCleanup(holder.cleanup)
    return Path(holder.name)


def write_key(path: Path, key: bytes) -> Path:
    """A key file in the server's format: the Z85 key alone on its line."""
    path.write_text(key.decode("ascii") + "\n")
    return path


class CurveTest(unittest.TestCase):
    def setUp(self):
        self.keys = temp_dir(self, "powderdem-curve-")
        self.server_public, server_secret = zmq.curve_keypair()
        self.client_public, self.client_secret = zmq.curve_keypair()
        allowed = self.keys / "allowed_clients"
        allowed.write_text(f"# the one client allowed in\n{self.client_public.decode()}\n")
        self.server = ServerProcess(
            curve_secret_key=write_key(self.keys / "server.secret", server_secret),
            curve_public_key=write_key(self.keys / "server.public", self.server_public),
            curve_allowed_clients=allowed,
        )
        self.addCleanup(self.server.stop)
        self.server.start()

    def client(self, **keys):
        client = powderdem.Client(
            self.server.info.endpoint, timeout_s=2, curve_server_key=self.server_public, **keys
        )
        self.addCleanup(client.close)
        return client

    def test_allowed_client_is_answered(self):
        allowed = self.client(
            curve_public_key=self.client_public, curve_secret_key=self.client_secret
        )
        self.assertGreater(allowed.ping().server_time_s, 0)
        run = allowed.create_run(small_scenes.settle((4, 4, 2)))
        self.assertEqual(allowed.step(run.run_id, 5).run.step, 5)

    def test_connection_file_supplies_the_server_key(self):
        public = write_key(self.keys / "client.public", self.client_public)
        secret = write_key(self.keys / "client.secret", self.client_secret)
        self.assertEqual(self.server.info.curve_server_key, self.server_public.decode())
        with powderdem.Client(
            connection_file=self.server.connection_file,
            timeout_s=2,
            curve_public_key=public,
            curve_secret_key=secret,
        ) as client:
            self.assertEqual(client.version().protocol_version[0], powderdem.PROTOCOL_VERSION[0])
        cli = subprocess.run(
            [
                sys.executable,
                "-m",
                "powderdem.cli",
                "--connection",
                str(self.server.connection_file),
                "--timeout",
                "2",
                "--curve-public-key",
                str(public),
                "--curve-secret-key",
                str(secret),
                "status",
            ],
            capture_output=True,
            text=True,
            timeout=30,
        )
        self.assertEqual(cli.returncode, 0, cli.stderr)
        self.assertIn("runs      0", cli.stdout)

    def test_unknown_key_and_plain_clients_get_no_reply(self):
        stranger_public, stranger_secret = zmq.curve_keypair()
        stranger = self.client(curve_public_key=stranger_public, curve_secret_key=stranger_secret)
        with self.assertRaises(powderdem.TimeoutError):
            stranger.ping()
        with powderdem.Client(self.server.info.endpoint, timeout_s=1) as plain:
            with self.assertRaises(powderdem.TimeoutError):
                plain.ping()
        self.assertIn(
            stranger_public.decode(), self.server.log_tail(200), "the refusal should be logged"
        )
        allowed = self.client(
            curve_public_key=self.client_public, curve_secret_key=self.client_secret
        )
        allowed.ping()
        self.assertTrue(self.server.running)

    def test_stream_needs_an_allowed_key_too(self):
        allowed = self.client(
            curve_public_key=self.client_public, curve_secret_key=self.client_secret
        )
        run = allowed.create_run(small_scenes.settle((4, 4, 2)))
        allowed.configure_stream(run.run_id, diagnostics_interval_s=2 * run.dt_s)
        keys = {"curve_public_key": self.client_public, "curve_secret_key": self.client_secret}
        with powderdem.subscribe(
            self.server.info.pub_endpoint,
            run.run_id,
            ("diagnostics",),
            curve_server_key=self.server_public,
            **keys,
        ) as frames:
            for _ in range(200):
                allowed.step(run.run_id, 4)
                try:
                    frame = frames.receive(timeout_s=0.05)
                    break
                except powderdem.TimeoutError:
                    continue
            else:
                self.fail("an allowed subscriber received no frame")
            self.assertEqual(frame.run_id, run.run_id)
        stranger_public, stranger_secret = zmq.curve_keypair()
        with powderdem.subscribe(
            self.server.info.pub_endpoint,
            run.run_id,
            ("diagnostics",),
            curve_server_key=self.server_public,
            curve_public_key=stranger_public,
            curve_secret_key=stranger_secret,
        ) as frames:
            allowed.step(run.run_id, 100)
            with self.assertRaises(powderdem.TimeoutError):
                frames.receive(timeout_s=1)


class KeygenTest(unittest.TestCase):
    def test_keygen_pair_serves_curve(self):
        keys = temp_dir(self, "powderdem-keygen-")
        binary = find_binary()
        for name in ("server", "client"):
            done = subprocess.run(
                [binary, "keygen", str(keys / name)], capture_output=True, timeout=10
            )
            self.assertEqual(done.returncode, 0, done.stderr)
        for suffix in ("public", "secret"):
            self.assertEqual(len((keys / f"server.{suffix}").read_text().strip()), 40)
        again = subprocess.run(
            [binary, "keygen", str(keys / "server")], capture_output=True, timeout=10
        )
        self.assertNotEqual(again.returncode, 0, "keygen must not overwrite keys")

        (keys / "allowed").write_text((keys / "client.public").read_text())
        server = ServerProcess(
            curve_secret_key=keys / "server.secret",
            curve_public_key=keys / "server.public",
            curve_allowed_clients=keys / "allowed",
        )
        self.addCleanup(server.stop)
        server.start()
        with powderdem.Client(
            server.info.endpoint,
            timeout_s=2,
            curve_server_key=keys / "server.public",
            curve_public_key=keys / "client.public",
            curve_secret_key=keys / "client.secret",
        ) as client:
            client.ping()


class BindingTest(unittest.TestCase):
    """Where powderdemd binds, and the reasons it gives when it will not start."""

    def test_explicit_free_ports(self):
        endpoint, pub = free_endpoint(), free_endpoint()
        server = ServerProcess(bind=endpoint, pub=pub)
        self.addCleanup(server.stop)
        server.start()
        self.assertEqual((server.info.endpoint, server.info.pub_endpoint), (endpoint, pub))
        with server.client(timeout_s=5) as client:
            client.ping()

    def test_endpoint_in_use_exits_with_a_reason(self):
        with socket.socket() as taken:
            taken.bind(("127.0.0.1", 0))
            taken.listen()
            endpoint = "tcp://127.0.0.1:%d" % taken.getsockname()[1]
            reason = self.refused("--bind", endpoint, "--pub", "tcp://127.0.0.1:*", status=1)
        self.assertIn("in use", reason)

    def refused(self, *args: str, status: int = 2) -> str:
        """Start powderdemd with ``args``; it must exit with ``status`` (2: a bad or unsafe
        configuration, 1: it cannot run) without writing connection.json. Its output."""
        data_dir = temp_dir(self, "powderdem-refuse-")
        done = subprocess.run(
            [find_binary(), "--data-dir", str(data_dir), *args],
            capture_output=True,
            text=True,
            timeout=10,
        )
        self.assertEqual(done.returncode, status, f"powderdemd {args}: {done.stderr}")
        self.assertFalse((data_dir / "connection.json").exists())
        return done.stdout + done.stderr

    def test_non_loopback_bind_without_keys_exits_with_a_reason(self):
        reason = self.refused("--bind", "tcp://0.0.0.0:*", "--pub", "tcp://127.0.0.1:*")
        self.assertIn("tcp://0.0.0.0:*", reason)
        self.assertIn("CURVE", reason)

    def test_non_loopback_pub_without_keys_exits(self):
        self.assertIn(
            "CURVE", self.refused("--bind", "tcp://127.0.0.1:*", "--pub", "tcp://0.0.0.0:*")
        )

    def test_half_a_curve_configuration_exits(self):
        secret = temp_dir(self, "powderdem-half-") / "only.secret"
        write_key(secret, zmq.curve_keypair()[1])
        self.assertIn(
            "curve",
            self.refused("--bind", "tcp://127.0.0.1:*", "--curve-secret-key", str(secret)).lower(),
        )


if __name__ == "__main__":
    unittest.main()
