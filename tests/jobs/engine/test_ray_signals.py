"""Ray through the command line, in real processes: an address where something other than Ray
listens fails within the stated timeout, quietly under -q; SIGTERM stops a Ray run like a
local one (status 143, one line, resumable)."""

from __future__ import annotations

import signal
import socket
import subprocess
import threading
import time

import pytest
from helpers import MUKADE

from mukade.jobs.engine.executors import CONNECT_TIMEOUT_S

pytest.importorskip("ray")
pytestmark = pytest.mark.slow


class Listener:
    """Something that is not Ray on a port of this machine: silent, or answering as HTTP/1.1."""

    def __init__(self, answer: bytes | None):
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(8)
        self.port = self.sock.getsockname()[1]
        self.answer, self.held = answer, []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self):
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            self.held.append(conn)
            if self.answer is not None:
                conn.sendall(self.answer)

    def close(self):
        for conn in self.held:
            conn.close()
        self.sock.close()


@pytest.mark.parametrize("answer, said", [
    (None, f"no answer within {CONNECT_TIMEOUT_S:g} s"),
    (b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n", "not a Ray head node"),
    (b"SSH-2.0-OpenSSH_9.2\r\n", "not a Ray head node"),
])
def test_an_address_where_something_else_listens_fails_in_time_and_quietly(
        answer, said, tiny_job, tmp_path):
    listener = Listener(answer)
    try:
        job = tiny_job("job.duration=1.0")
        started = time.monotonic()
        res = subprocess.run([MUKADE, "run", str(job), "--out", str(tmp_path / "out"), "-q",
                              "--executor", "ray", "--address", f"127.0.0.1:{listener.port}"],
                             capture_output=True, text=True, timeout=120)
        took = time.monotonic() - started
    finally:
        listener.close()
    assert res.returncode == 1, res.stderr
    assert took < 30, took
    assert res.stderr.count("\n") == 1 and "cannot connect to Ray at 127.0.0.1" in res.stderr
    assert said in res.stderr and res.stdout == ""
    assert not (tmp_path / "out").exists()


def test_sigterm_stops_a_ray_run_with_143_and_one_line(tiny_job, tmp_path, llvm_variant):
    job = tiny_job("job.duration=8.0", "stills.times=[4.0]", "stills.contact_sheet=0")
    out = tmp_path / "out"
    proc = subprocess.Popen([MUKADE, "run", str(job), "--out", str(out), "--executor", "ray",
                             "--workers", "2"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    ledger = out / ".mukade" / "frames.jsonl"
    deadline = time.time() + 180
    while time.time() < deadline and proc.poll() is None:
        if ledger.exists() and len(ledger.read_text().splitlines()) >= 3:
            break
        time.sleep(0.05)
    assert proc.poll() is None, proc.stderr.read()
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err
    lines = [line for line in err.splitlines() if not line.startswith("rendering ")]
    assert len(lines) == 1, err
    assert "stopped by SIGTERM" in lines[0] and "run the same command again" in lines[0]
    assert "Traceback" not in err and "SIGTERM received" not in err
    assert not (out / "manifest.json").exists()
