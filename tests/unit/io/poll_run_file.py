"""Polls a powderdem run file with h5py while another process writes it, as a live reader should:
taking only the `committed` snapshots and rows of /snapshots, /series and /events.

usage: poll_run_file.py RUN.h5 SECONDS -- reads the file again and again for SECONDS, and on
until a read succeeds, for at most ten times SECONDS; exits non-zero with a message when a
committed part is incomplete or inconsistent or no read succeeded, 77 (skip) when h5py is not
installed. Prints how many reads succeeded and how many met the file mid-write.
"""
import sys
import time

try:
    import h5py
except ImportError:
    sys.exit(77)


def check(condition: bool, message: str) -> None:
    if not condition:
        sys.exit(f"poll_run_file.py: {message}")


def read_committed(run: "h5py.File") -> tuple[int, int]:
    rows = int(run["series"].attrs["committed"])
    lengths = {name: column.shape[0] for name, column in run["series"].items()}
    short = {name: n for name, n in lengths.items() if n < rows}
    check(not short, f"{rows} rows committed, columns shorter: {short}")
    columns = {name: column[:rows] for name, column in run["series"].items()}
    check(len({len(c) for c in columns.values()}) <= 1, "committed columns of different lengths")
    times = columns["time"]
    check(all(a < b for a, b in zip(times, times[1:])), "series times not increasing")

    snapshots = int(run["snapshots"].attrs["committed"])
    for k in range(snapshots):
        group = run["snapshots"][f"{k:06d}"]
        bodies = group["id"].shape[0]
        check(group["position"][:].shape == (bodies, 3), f"snapshot {k} position")
        check(group["velocity"].shape == (bodies, 3), f"snapshot {k} velocity")
    events = int(run["events"].attrs["committed"])
    kinds = run["events/kind"][:events]
    check(len(kinds) == events, "events shorter than committed")
    return rows, snapshots


def main() -> None:
    path, seconds = sys.argv[1], float(sys.argv[2])
    reads = mid_write = 0
    last = (0, 0)
    start = time.monotonic()
    # A loaded machine (the suite runs tests side by side) can slow the reader until every open in
    # SECONDS meets a write: it goes on, as a live reader would, until one read has succeeded.
    while time.monotonic() < start + (seconds if reads > 0 else 10 * seconds):
        try:
            with h5py.File(path, "r") as run:
                committed = read_committed(run)
        except (OSError, KeyError, RuntimeError):
            # The file met mid-write (HDF5 metadata being replaced): a reader opens it again.
            mid_write += 1
            continue
        check(committed >= last, f"committed went back from {last} to {committed}")
        last = committed
        reads += 1
    check(reads > 0, f"no read succeeded in {10 * seconds} s ({mid_write} met a write)")
    check(last[0] > 1, f"the writer committed only {last[0]} rows")
    print(f"{reads} reads, {mid_write} met a write; last: {last[0]} rows, {last[1]} snapshots")


if __name__ == "__main__":
    main()
