"""--dask pointed at what is not a Dask scheduler: one line and exit 2, never a hang or a traceback."""

import socket
import subprocess
import sys
import threading
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SPEC = 'base = "paper"\n[set]\n"simulation.duration_s" = 0.1\n'


def peer(reply: bytes | None):
    """A server on 127.0.0.1 that accepts connections and sends ``reply`` (None: says nothing); returns its port."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    held = []

    def serve():
        while True:
            try:
                connection, _ = server.accept()
            except OSError:
                return
            held.append(connection)
            if reply is not None:
                connection.sendall(reply)

    threading.Thread(target=serve, daemon=True).start()
    return server, server.getsockname()[1]


def sweep(tmp_path, *options):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    # A liveness bound, not a timing assert: a hang fails the test instead of the suite.
    return subprocess.run([sys.executable, "-m", "quadawc.cli", "sweep", str(spec), "--out", str(tmp_path / "out"),
                           "--quiet", *options], capture_output=True, text=True, timeout=120, cwd=ROOT)


@pytest.mark.parametrize("reply, message", [
    (None, "no Dask scheduler answered within 1 s"),
    (b"SSH-2.0-OpenSSH_9.6\r\n", "not a Dask scheduler (it sent b'SSH-2.0-')"),
    (b"HTTP/1.1 400 Bad Request\r\n\r\n", "not a Dask scheduler (it sent b'HTTP/1.1')"),
])
def test_a_peer_that_is_not_a_scheduler_is_refused_in_one_line(tmp_path, reply, message):
    server, port = peer(reply)
    try:
        done = sweep(tmp_path, "--dask", f"tcp://127.0.0.1:{port}", "--dask-timeout", "1")
    finally:
        server.close()
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in done.stderr, done.stderr
    assert not (tmp_path / "out" / "runs").exists() or not list((tmp_path / "out" / "runs").iterdir())


def test_a_refused_port_and_bad_options_are_one_line(tmp_path):
    closed = socket.socket()
    closed.bind(("127.0.0.1", 0))
    port = closed.getsockname()[1]
    closed.close()  # nothing listens there any more
    for options, message in ((["--dask", f"127.0.0.1:{port}"], "cannot connect"),
                             (["--dask", "local", "--workers", "-1"], "workers: must be an integer >= 1, got -1"),
                             (["--dask", ""], "--dask: expected a scheduler address or 'local'"),
                             (["--dask", "no-port-here"], "expected HOST:PORT"),
                             (["--dask", "local", "--dask-timeout", "0"], "dask_timeout_s: must be > 0")):
        done = sweep(tmp_path, *options)
        lines = done.stderr.strip().splitlines()
        assert done.returncode == 2 and len(lines) == 1 and message in lines[0], (options, done.stderr)


def test_a_real_scheduler_passes_the_check(tmp_path):
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp", host="127.0.0.1",
                      dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        done = sweep(tmp_path, "--dask", cluster.scheduler_address, "--dask-timeout", "10")
    assert done.returncode == 0, done.stderr[-2000:]
    assert len(list((tmp_path / "out" / "runs").glob("part-*.parquet"))) == 1
