"""A Ray cluster on the loopback interface for the tests and ``benches/ray_overhead.py``: one
head node with the machine's CPUs, token authentication with a fresh random token, started
with ``ray start --block`` and stopped by its process id (``ray stop`` would end every Ray
process on the machine).

Ray listens on every interface whatever ``--node-ip-address`` says, so the cluster only starts
in a private network namespace whose one interface is ``lo``: ``scripts/test`` runs the tests
under ``unshare -n`` with ``lo`` up.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

#: Seconds the head may take to come up.
START_TIMEOUT = 90.0
#: CPUs of the head node: the machine's, so that the cluster can use what local processes can.
CPUS = os.cpu_count() or 1
#: The head's object store: the tests' results are small, and CI's memory is shared.
OBJECT_STORE_BYTES = 256 * 1024**2


def isolated() -> bool:
    """Whether this process is in a network namespace with no interface but ``lo``."""
    return [name for _, name in socket.if_nameindex()] == ["lo"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def ray_command() -> str:
    """The ``ray`` command of this interpreter's environment."""
    return str(Path(sys.executable).with_name("ray"))


@contextlib.contextmanager
def cluster() -> Iterator[str]:
    """Starts the head (:data:`CPUS` CPUs) and yields its address (``127.0.0.1:PORT``), with
    ``RAY_AUTH_TOKEN_PATH`` set in this process for the drivers; stops the head on exit, also
    when the body fails."""
    if not isolated():
        raise RuntimeError("a test cluster needs a private network namespace (unshare -n)")
    # A short temporary directory: Ray's socket paths must stay under 108 bytes.
    temp = Path(tempfile.mkdtemp(prefix="ray", dir="/tmp"))
    token = temp / "token"
    token.write_text(secrets.token_hex(32))
    port = _free_port()
    env = os.environ | {"RAY_AUTH_TOKEN_PATH": str(token)}
    head = subprocess.Popen(
        [
            ray_command(),
            "start",
            "--head",
            "--node-ip-address=127.0.0.1",
            f"--port={port}",
            f"--num-cpus={CPUS}",
            "--include-dashboard=false",
            "--disable-usage-stats",
            f"--temp-dir={temp}",
            f"--object-store-memory={OBJECT_STORE_BYTES}",
            "--block",
        ],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    previous = os.environ.get("RAY_AUTH_TOKEN_PATH")
    os.environ["RAY_AUTH_TOKEN_PATH"] = str(token)
    address = f"127.0.0.1:{port}"
    try:
        _wait_until_up(head, address, env)
        yield address
    finally:
        if previous is None:
            os.environ.pop("RAY_AUTH_TOKEN_PATH", None)
        else:
            os.environ["RAY_AUTH_TOKEN_PATH"] = previous
        _stop(head)


def _wait_until_up(head: subprocess.Popen[bytes], address: str, env: dict[str, str]) -> None:
    deadline = time.monotonic() + START_TIMEOUT
    while time.monotonic() < deadline:
        if head.poll() is not None:
            raise RuntimeError(f"ray start exited with status {head.returncode}")
        status = subprocess.run(
            [ray_command(), "status", f"--address={address}"],
            env=env,
            capture_output=True,
            check=False,
        )
        if status.returncode == 0:
            return
        time.sleep(0.5)
    raise RuntimeError(f"the Ray head at {address} did not come up in {START_TIMEOUT:.0f} s")


def _stop(head: subprocess.Popen[bytes]) -> None:
    """Ends the head: ``ray start --block`` stops its node's processes on SIGTERM; whatever
    is left of its session (the process group) is killed after a grace period."""
    with contextlib.suppress(ProcessLookupError):
        head.send_signal(signal.SIGTERM)
    with contextlib.suppress(subprocess.TimeoutExpired):
        head.wait(timeout=30)
    with contextlib.suppress(ProcessLookupError):
        os.killpg(head.pid, signal.SIGKILL)
    head.wait()


def worker_pids(task_name: str) -> list[int]:
    """The processes running the Ray task ``task_name`` (Ray titles them ``ray::NAME``)."""
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            title = (entry / "cmdline").read_bytes().split(b"\0")[0].decode(errors="replace")
        except OSError:
            continue
        if title.startswith(f"ray::{task_name}"):
            pids.append(int(entry.name))
    return pids
