"""The Dask cluster of a sweep: a LocalCluster started here, or a scheduler checked before Dask connects to it."""

from __future__ import annotations

import os
import signal

from quadawc.campaign.spec import SweepError

__all__ = ["probe_scheduler", "open_dask", "close_dask"]


def probe_scheduler(address: str, timeout_s: float) -> None:
    """Check that a ``tcp://`` address answers as a Dask scheduler within ``timeout_s``, before Dask connects.

    A Dask listener writes its handshake as soon as a connection is accepted, a frame led by
    its length as 8 little-endian bytes. A peer that accepts and stays silent would make
    Dask wait for good, and one that speaks another protocol first (an SSH banner, an HTTP
    reply) would be read as a length of exabytes: both are refused here, in one line.
    """
    import socket
    import struct
    from urllib.parse import urlsplit

    scheme, _, rest = address.rpartition("://")
    if scheme not in ("", "tcp"):
        return  # TLS and other transports do not speak first: left to Dask's own timeout
    try:
        parts = urlsplit("//" + rest)
        host, port = parts.hostname, parts.port
    except ValueError:  # a malformed IPv6 address, a port out of range
        host = port = None
    if not host or port is None:
        raise SweepError(f"--dask {address}: expected HOST:PORT, tcp://HOST:PORT or 'local'")
    try:
        with socket.create_connection((host, port), timeout=timeout_s) as connection:
            connection.settimeout(timeout_s)
            header = b""
            while len(header) < 8:
                chunk = connection.recv(8 - len(header))
                if not chunk:
                    raise SweepError(f"--dask {address}: the peer closed the connection without a Dask handshake")
                header += chunk
    except socket.timeout:
        raise SweepError(f"--dask {address}: no Dask scheduler answered within {timeout_s:g} s") from None
    except OSError as error:
        raise SweepError(f"--dask {address}: cannot connect: {error.strerror or error}") from None
    (length,) = struct.unpack("<Q", header)
    if not 0 < length <= 2**20:
        raise SweepError(f"--dask {address}: not a Dask scheduler (it sent {header!r})")


def open_dask(address: str | None, workers: int | None, timeout_s: float = 5.0):
    """A Dask client, and the LocalCluster it runs on (None for a scheduler at ``address``).

    ``address`` None or "local" starts a LocalCluster on 127.0.0.1 with ``workers``
    single-threaded worker processes (default: one per core).

    Raises
    ------
    SweepError
        If distributed is not installed, or the scheduler does not answer as one.
    """
    try:
        from distributed import Client, LocalCluster
    except ImportError:  # pragma: no cover
        raise SweepError("--dask needs the distributed package: pip install 'quadawc[dask]'") from None
    import logging

    if address in (None, "local"):
        # Worker processes start with SIGINT ignored (and keep it so): a Ctrl-C in the terminal
        # reaches the whole process group, and only this process should decide what it means.
        try:
            previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
        except ValueError:  # not the main thread
            previous = None
        try:
            cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                                   host="127.0.0.1", dashboard_address=None, silence_logs=logging.ERROR)
        finally:
            if previous is not None:
                signal.signal(signal.SIGINT, previous)
        return Client(cluster), cluster
    probe_scheduler(address, timeout_s)
    try:
        return Client(address, timeout=timeout_s), None
    except Exception as error:  # noqa: BLE001 -- whatever the client raises becomes one line
        raise SweepError(f"--dask {address}: cannot connect to the scheduler: {type(error).__name__}: {error}") from None


def close_dask(client, cluster) -> None:
    """Close what :func:`open_dask` opened (nothing if ``client`` is None), quietly."""
    if client is None:
        return
    try:
        client.close()
        if cluster is not None:
            cluster.close()
    except Exception:  # pragma: no cover - shutting down after an interrupt
        pass
