"""One client's request cannot take powderdemd down for the others, nor make it hold unbounded
memory (docs/protocol.md, "Limits").

One test per class of abuse, against the real server: work that used to run on the request
thread or never end (a creation that cannot finish, a tiny stream interval), memory one peer
could pin (a request of many frames, replies it never reads, a stream it never reads, a flood of
subscriptions), a run too large for the server's memory limit, and stopping: SIGTERM ends the
process in time whatever the runs do. Memory is the server's peak resident set (VmHWM in
/proc/<pid>/status), compared before and after the abuse with a stated bound.
"""

import contextlib
import copy
import os
import signal
import threading
import time
import unittest

from pathlib import Path

import h5py
import zmq

import powderdem
import small_scenes
from powderdem._proto import service_pb2
from server_fixture import ServerProcess, ServerTestCase, poll_until
from test_robustness import RawPeer, request

MIB = 1 << 20
MAX_MESSAGE_BYTES = 1 * MIB
PEER_BACKLOG_BYTES = 16 * MIB
MAX_SUBSCRIPTIONS = 16
# The attempts of a random box that cannot reach its target: far more than a test waits for
# (about 10^7 attempts a second), within the scene rules' bound on max_attempts.
ENDLESS_ATTEMPTS = 100_000_000


def peak_resident_bytes(pid: int) -> int:
    """The process's peak resident set size so far."""
    with open(f"/proc/{pid}/status") as status:
        for line in status:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    raise AssertionError("no VmHWM in /proc/<pid>/status")


def endless_creation_scene() -> dict:
    """A scene whose random box asks for far more volume than its region holds: its insertion
    tries ENDLESS_ATTEMPTS times, so the run stays CREATING for as long as a test cares."""
    scene = small_scenes.settle()
    region = copy.deepcopy(scene["insertions"][0]["lattice"]["region"])
    diameter = small_scenes.DIAMETER_M
    region["upper_m"] = {
        axis: region["lower_m"][axis] + 3 * diameter for axis in ("x", "y", "z")
    }
    sphere_volume = 3.14159 / 6 * diameter**3
    scene["insertions"] = [
        {
            "random_box": {
                "region": region,
                "target_volume_m3": 200 * sphere_volume,
                "max_attempts": ENDLESS_ATTEMPTS,
                "seed": 3,
            }
        }
    ]
    return scene


def create_request(scene: dict, run_id: str, request_id: str) -> service_pb2.Request:
    message = service_pb2.CreateRunRequest(run_id=run_id)
    message.scene.CopyFrom(powderdem.load_scene(scene))
    return request("create_run", message, request_id=request_id)


class LimitsTestCase(ServerTestCase):
    server_options = {"max_message_bytes": MAX_MESSAGE_BYTES, "max_particles": 1000}
    server_args = (
        "--max-peer-backlog",
        str(PEER_BACKLOG_BYTES),
        "--max-subscriptions",
        str(MAX_SUBSCRIPTIONS),
    )

    def raw_peer(self) -> RawPeer:
        peer = RawPeer(self.server.info.endpoint)
        self.addCleanup(peer.close)
        return peer

    def assert_ping_within(self, seconds: float, times: int = 5) -> None:
        for _ in range(times):
            began = time.monotonic()
            self.client.ping()
            self.assertLess(time.monotonic() - began, seconds)

    def assert_logged(self, text: str, timeout_s: float = 10.0) -> None:
        poll_until(lambda: text in self.server.log_tail(400), timeout_s, what=repr(text))

    def subscriber(self, topic: bytes, *, rcvhwm: int, rcvbuf: int) -> zmq.Socket:
        """A SUB of the server's stream with small buffers, its subscription arrived."""
        subscriber = zmq.Context.instance().socket(zmq.SUB)
        subscriber.linger = 0
        self.addCleanup(subscriber.close, 0)
        subscriber.rcvhwm = rcvhwm
        subscriber.rcvbuf = rcvbuf
        subscriber.connect(self.server.info.pub_endpoint)
        subscriber.subscribe(topic)
        time.sleep(0.2)  # for the subscription to arrive
        return subscriber

    def start_creating(self, run_id: str) -> RawPeer:
        creator = self.raw_peer()
        creator.send(create_request(endless_creation_scene(), run_id, "create").SerializeToString())
        poll_until(
            lambda: any(r.run_id == run_id for r in self.client.list_runs()),
            10.0,
            what=f"run {run_id} listed",
        )
        return creator


class UnboundedWork(LimitsTestCase):
    def test_ping_is_answered_while_a_creation_that_cannot_finish_runs(self):
        self.start_creating("endless")
        self.assert_ping_within(1.0)
        (run,) = self.client.list_runs()
        self.assertEqual(run.state, "CREATING")

    def test_delete_run_cancels_a_run_stuck_creating(self):
        creator = self.start_creating("endless")
        began = time.monotonic()
        self.assertEqual(self.client.delete_run("endless"), "endless")
        self.assertLess(time.monotonic() - began, 2.0)
        reply = creator.receive(5.0)
        self.assertEqual(reply.status, service_pb2.STATUS_CODE_FAILED_PRECONDITION)
        self.assertIn("stopped while being created", reply.error.message)
        self.assertEqual(self.client.list_runs(), [])
        # Nothing of the cancelled run is left on disk, so its id is free again.
        self.assertFalse((self.server.data_dir / "runs" / "endless").exists())

    def test_a_stream_interval_under_the_time_step_is_refused(self):
        with self.assertRaises(powderdem.ServerError) as refused:
            self.client.create_run(
                small_scenes.settle(), stream={"temperature_interval_s": 1e-300}
            )
        self.assertEqual(refused.exception.field_path, "create_run.stream.temperature_interval_s")
        self.assertIn("time step", str(refused.exception))
        run = self.client.create_run(small_scenes.settle())
        with self.assertRaises(powderdem.ServerError) as refused:
            self.client.configure_stream(run.run_id, diagnostics_interval_s=1e-300)
        self.assertEqual(
            refused.exception.field_path, "configure_stream.settings.diagnostics_interval_s"
        )
        # An interval of one time step publishes every step, and the run stays responsive.
        self.client.configure_stream(run.run_id, diagnostics_interval_s=run.dt_s)
        self.assertTrue(self.client.step(run.run_id, 50).target_reached)
        self.assert_ping_within(1.0)

    def test_a_run_over_the_memory_limit_is_refused_with_the_estimate(self):
        server = ServerProcess("--max-run-memory", "64KiB")
        self.addCleanup(server.stop)
        server.start()
        with server.client(timeout_s=10) as client:
            with self.assertRaises(powderdem.ServerError) as refused:
                client.create_run(small_scenes.settle())
        self.assertEqual(refused.exception.status, "RESOURCE_EXHAUSTED")
        self.assertEqual(refused.exception.field_path, "scene.insertions")
        self.assertIn("--max-run-memory", str(refused.exception))
        self.assertIn("estimated", str(refused.exception))


def run_file_writer_pid(run_file: str) -> int:
    """The pid of the writer process (powderdemd --run-file-writer FILE) of one run file."""
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/cmdline", "rb") as cmdline:
                argv = cmdline.read().split(b"\0")
        except OSError:
            continue
        if b"--run-file-writer" in argv and argv[argv.index(b"--run-file-writer") + 1] == run_file.encode():
            return int(entry)
    raise AssertionError(f"no writer process for {run_file}")


def committed_snapshots(run_file: Path) -> int:
    with h5py.File(run_file, "r") as f:
        return int(f["snapshots"].attrs["committed"])


class SeparateOutput(LimitsTestCase):
    """Each run writes its files from its own process: a run stuck in a write holds up no other."""

    def create(self, run_id: str):
        scene = small_scenes.settle((4, 4, 2))
        scene["output"] = {"snapshot_interval_s": 1e-5, "series_interval_s": 1e-5}
        run = self.client.create_run(scene, run_id=run_id)
        path = self.server.data_dir / run.output_file
        return run, path, run_file_writer_pid(str(path))

    def test_a_run_whose_writer_is_stuck_holds_up_no_other_run(self):
        stuck, _, stuck_writer = self.create("stuck")
        free, free_file, free_writer = self.create("free")
        self.assertNotEqual(stuck_writer, free_writer)
        os.kill(stuck_writer, signal.SIGSTOP)  # as a hung disk would leave it
        try:
            # The stuck run's next snapshot waits on its writer, so its Step cannot finish.
            self.client.step(stuck.run_id, 200, wait=False)
            time.sleep(0.5)
            before = committed_snapshots(free_file)
            began = time.monotonic()
            self.client.step(free.run_id, 200)
            self.assertLess(time.monotonic() - began, 5.0)
            self.assertGreater(committed_snapshots(free_file), before)
            self.assert_ping_within(1.0)
            self.assertEqual(
                {r.run_id: r.state for r in self.client.list_runs()}[stuck.run_id],
                "STEPPING",
            )
        finally:
            os.kill(stuck_writer, signal.SIGCONT)
        poll_until(
            lambda: self.client.query(stuck.run_id).run.state == "IDLE",
            10.0,
            what="the stuck run's step finished once its writer went on",
        )

    def test_a_run_whose_writer_is_stuck_is_deleted_within_the_grace(self):
        stuck, _, writer = self.create("stuck")
        os.kill(writer, signal.SIGSTOP)
        try:
            self.client.step(stuck.run_id, 200, wait=False)
            time.sleep(0.5)
            began = time.monotonic()
            self.client.delete_run(stuck.run_id)
            # The writer's grace (RunFileWriter::kStoppedWriterGrace, 5 s) and a poll interval.
            self.assertLess(time.monotonic() - began, 7.0)
        finally:
            with contextlib.suppress(ProcessLookupError):
                os.kill(writer, signal.SIGCONT)
        self.assertEqual(
            {r.run_id: r.state for r in self.client.list_runs()}[stuck.run_id], "STOPPED"
        )
        self.assert_logged("had not answered 5 s after its run was stopped and was killed")
        poll_until(lambda: not os.path.exists(f"/proc/{writer}"), 5.0, what="the writer reaped")
        self.assert_ping_within(1.0)

    def test_a_run_whose_writer_died_fails_with_the_reason(self):
        run, _, writer = self.create("orphan")
        os.kill(writer, signal.SIGKILL)
        self.client.step(run.run_id, 200)
        info = self.client.query(run.run_id).run
        self.assertEqual(info.state, "FAILED")
        self.assertIn("run file writer", info.failure)
        self.assertIn("Killed", info.failure)
        self.client.ping()


class UnboundedMemory(LimitsTestCase):
    def test_a_request_of_many_frames_is_cut_off_while_it_arrives(self):
        before = peak_resident_bytes(self.server.process.pid)
        frames = 1024  # 1 GiB in all, a thousand times --max-message-bytes
        frame = b"\0" * MAX_MESSAGE_BYTES
        sender = zmq.Context.instance().socket(zmq.DEALER)
        sender.linger = 0
        self.addCleanup(sender.close, 0)
        sender.connect(self.server.info.endpoint)
        for _ in range(frames - 1):
            sender.send(frame, zmq.SNDMORE, copy=False)
        sender.send(frame, copy=False)
        self.assert_logged("disconnected: it sent", timeout_s=60.0)
        growth = peak_resident_bytes(self.server.process.pid) - before
        # Twice the limit, the socket's receive buffer and 10 ms of loopback traffic.
        self.assertLess(growth, 200 * MIB, f"the server grew by {growth / MIB:.0f} MiB")
        self.assert_ping_within(1.0)

    def test_a_client_that_waits_for_each_reply_is_never_cut_off(self):
        # Requests sent one at a time, each after the reply to the one before, adding up to far
        # more than the unfinished-bytes limit and the largest socket receive buffer: each is
        # taken whole, so none of it counts as unfinished.
        with open("/proc/sys/net/ipv4/tcp_rmem") as tcp_rmem:
            largest_receive_buffer = int(tcp_rmem.read().split()[2])
        size = MAX_MESSAGE_BYTES // 2
        count = (2 * MAX_MESSAGE_BYTES + largest_receive_buffer) // size + 16
        peer = self.raw_peer()
        for n in range(count):
            peer.send(b"\xff" * size)  # not a Request: answered INVALID_ARGUMENT at once
            reply = peer.receive(timeout_s=10.0)
            self.assertEqual(reply.status, service_pb2.STATUS_CODE_INVALID_ARGUMENT, f"request {n}")
        self.assertNotIn("disconnected", self.server.log_tail(400))

    def test_a_client_that_never_reads_its_replies_is_disconnected(self):
        run = self.client.create_run(small_scenes.settle())
        before = peak_resident_bytes(self.server.process.pid)
        sluggard = self.raw_peer()
        sluggard.socket.rcvhwm = 1
        sluggard.socket.rcvbuf = 4096
        query = service_pb2.QueryRequest(run_id=run.run_id)
        query.temperature_grid.nx = 1024  # a reply of about 9 MiB
        query.temperature_grid.nz = 1024
        for n in range(120):  # about 1 GiB of replies
            sluggard.send(request("query", query, request_id=f"q{n}").SerializeToString())
        self.assert_logged("bytes unread, over the limit", timeout_s=60.0)
        growth = peak_resident_bytes(self.server.process.pid) - before
        self.assertLess(growth, 300 * MIB, f"the server grew by {growth / MIB:.0f} MiB")
        self.assert_ping_within(1.0)

    def test_a_subscriber_that_never_reads_is_disconnected(self):
        run = self.client.create_run(small_scenes.settle())
        self.subscriber(b"run/", rcvhwm=1, rcvbuf=4096)
        before = peak_resident_bytes(self.server.process.pid)
        # A temperature frame of about 8 MiB at every step.
        self.client.configure_stream(
            run.run_id,
            temperature_interval_s=run.dt_s,
            grid=(1024, 1024),
        )
        self.client.step(run.run_id, 1_000_000, wait=False)
        self.assert_logged("bytes unread, over the limit", timeout_s=60.0)
        self.client.pause(run.run_id)
        growth = peak_resident_bytes(self.server.process.pid) - before
        self.assertLess(growth, 300 * MIB, f"the server grew by {growth / MIB:.0f} MiB")
        self.assert_ping_within(1.0)

    def test_a_subscriber_that_falls_behind_and_catches_up_misses_no_frame(self):
        # Each round queues 20,000 diagnostics frames (161 bytes in two parts; about 6 MiB with
        # what ZeroMQ holds for each part) for a subscriber that is not reading: far past ZeroMQ's
        # default high-water mark (1000 messages) and the kernel's buffers, within
        # --max-peer-backlog. Then it reads them all.
        run = self.client.create_run(small_scenes.settle(end_time_s=1.0))
        subscriber = self.subscriber(
            f"run/{run.run_id}/diagnostics".encode(), rcvhwm=50, rcvbuf=8192
        )
        self.client.configure_stream(run.run_id, diagnostics_interval_s=run.dt_s)
        steps_per_round = 20000
        seq = []
        for _ in range(3):
            self.client.step(run.run_id, steps_per_round)
            while subscriber.poll(500):
                seq.append(powderdem.decode_frame(subscriber.recv_multipart()).seq)
        self.assertEqual(len(seq), 3 * steps_per_round)
        self.assertEqual(seq, list(range(seq[0], seq[0] + len(seq))), "a gap in seq")
        self.assertNotIn("disconnected", self.server.log_tail(400))

    def test_a_flood_of_subscriptions_is_disconnected(self):
        subscriber = zmq.Context.instance().socket(zmq.SUB)
        subscriber.linger = 0
        self.addCleanup(subscriber.close, 0)
        subscriber.connect(self.server.info.pub_endpoint)
        for n in range(MAX_SUBSCRIPTIONS + 1):
            subscriber.subscribe(f"run/flood-{n}/".encode())
        self.assert_logged(f"more than {MAX_SUBSCRIPTIONS} subscriptions")
        self.assert_ping_within(1.0)


class Stopping(unittest.TestCase):
    """SIGTERM ends the process within the stated time (--stop-timeout, 10 s by default), with
    what can be finished finished."""

    def start_server(self, *args: str) -> ServerProcess:
        server = ServerProcess(*args)
        self.addCleanup(server.stop)
        server.start()
        client = server.client(timeout_s=10)
        self.addCleanup(client.close)
        return server, client

    def assert_terminates(self, server: ServerProcess, within_s: float, status: int = 0) -> None:
        began = time.monotonic()
        server.process.send_signal(signal.SIGTERM)
        exit_status = server.wait_exit(timeout_s=within_s + 5.0)
        elapsed = time.monotonic() - began
        self.assertLess(elapsed, within_s, server.log_tail())
        self.assertEqual(exit_status, status, server.log_tail())
        self.assertFalse(server.connection_file.exists())

    def test_sigterm_with_a_run_stepping(self):
        server, client = self.start_server()
        run = client.create_run(small_scenes.settle())
        client.step(run.run_id, 10_000_000, wait=False)
        poll_until(lambda: client.list_runs()[0].step > 10, 10.0, what="the run stepping")
        self.assert_terminates(server, within_s=3.0)
        self.assertIn(f"run {run.run_id} stopped", server.log_tail(100))

    def test_sigterm_with_a_run_stuck_creating(self):
        server, client = self.start_server()
        creator = RawPeer(server.info.endpoint)
        self.addCleanup(creator.close)
        creator.send(create_request(endless_creation_scene(), "endless", "c").SerializeToString())
        poll_until(lambda: client.list_runs(), 10.0, what="the run CREATING")
        self.assert_terminates(server, within_s=3.0)
        self.assertIn("creation cancelled", server.log_tail(100))

    def test_sigterm_with_a_run_whose_writer_is_stuck(self):
        # The writer gets its grace (5 s) and is then killed: a clean stop within the timeout.
        server, client = self.start_server()
        scene = small_scenes.settle((4, 4, 2))
        scene["output"] = {"snapshot_interval_s": 1e-5, "series_interval_s": 1e-5}
        run = client.create_run(scene)
        writer = run_file_writer_pid(str(server.data_dir / run.output_file))
        os.kill(writer, signal.SIGSTOP)
        try:
            client.step(run.run_id, 200, wait=False)
            time.sleep(0.5)
            self.assert_terminates(server, within_s=8.0)
        finally:
            with contextlib.suppress(ProcessLookupError):
                os.kill(writer, signal.SIGCONT)
        self.assertIn("was killed", server.log_tail(100))

    def test_runs_still_busy_at_the_stop_timeout_are_left_unfinished(self):
        # With no time to wait, the stepping run cannot have finished its file: the process
        # exits at once with status 3, leaving the file as it stands (flushed after each write).
        server, client = self.start_server("--stop-timeout", "0")
        run = client.create_run(small_scenes.settle())
        client.step(run.run_id, 10_000_000, wait=False)
        poll_until(lambda: client.list_runs()[0].step > 10, 10.0, what="the run stepping")
        self.assert_terminates(server, within_s=1.0, status=3)
        self.assertIn("exiting without finishing them", server.log_tail(100))
        self.assertTrue((server.data_dir / run.output_file).is_file())


if __name__ == "__main__":
    unittest.main()
