"""Real `pacinglab serve` processes of the tests: started on a free loopback port, waited for
until /healthz answers, stopped with Ctrl-C as an operator stops them."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import httpx
from sqlalchemy.orm import Session

from pacinglab.db.engine import make_engine
from pacinglab.settings import Settings
from pacinglab.users import service as users_service

BACKEND = Path(__file__).resolve().parents[2] / "backend"
SERVER_START_S = 60.0
"""How long a server may take to start: migrations, then uvicorn binding its port."""
SERVER_STOP_S = 30.0
SERVING = re.compile(r"serving (http://\S+)")
"""The line `pacinglab serve` prints once it listens, with its address."""


def environment(**variables: str) -> dict[str, str]:
    """This process's environment without any `PACINGLAB_` variable, and `variables`."""
    clean = {k: v for k, v in os.environ.items() if not k.startswith("PACINGLAB_")}
    return clean | variables


def wait_until(condition: Callable[[], bool], timeout_s: float, what: str) -> None:
    """Poll `condition` every 0.2 s; fail, naming `what`, when it is still false after
    `timeout_s`."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"{what} did not happen within {timeout_s:.0f} s")
        time.sleep(0.2)


def printed_url(server: subprocess.Popen[bytes], log: Path) -> str:
    """The address the server prints in `log` once it listens; fails when the server stops
    first or prints none within `SERVER_START_S`."""
    deadline = time.monotonic() + SERVER_START_S
    while time.monotonic() < deadline:
        match = SERVING.search(log.read_text(errors="replace"))
        if match:
            return match.group(1)
        assert server.poll() is None, f"the server stopped at start:\n{log.read_text()}"
        time.sleep(0.05)
    raise AssertionError(f"the server printed no address in {SERVER_START_S:.0f} s")


def healthy_url(server: subprocess.Popen[bytes], log: Path) -> str:
    """The address the server prints in `log`, once its /healthz answers 200 there."""
    url = printed_url(server, log)

    def answering() -> bool:
        assert server.poll() is None, f"the server stopped at start:\n{log.read_text()}"
        try:
            return httpx.get(f"{url}/healthz", timeout=5).status_code == 200
        except httpx.TransportError:
            return False

    wait_until(answering, SERVER_START_S, "the server answering /healthz")
    return url


def interrupt(server: subprocess.Popen[bytes]) -> int:
    """Ctrl-C to the server: its exit code. One still running after `SERVER_STOP_S` is killed,
    and the test fails."""
    server.send_signal(signal.SIGINT)
    try:
        return server.wait(timeout=SERVER_STOP_S)
    except subprocess.TimeoutExpired:
        server.kill()
        server.wait()
        raise


class Server:
    """One `pacinglab serve` process of the test (embedded job queue) on `settings`,
    restartable, each start logged to its own file in `log_dir`; `environment` adds variables
    of its own (`PACINGLAB_TRUSTED_PROXIES`)."""

    def __init__(
        self, settings: Settings, log_dir: Path, environment: dict[str, str] | None = None
    ) -> None:
        self.settings, self.log_dir = settings, log_dir
        self.environment = environment or {}
        self.process: subprocess.Popen[bytes] | None = None
        self.starts = 0

    def start(self) -> str:
        """Start the server: the URL of its API once /healthz answers."""
        variables = environment(
            PYTHONPATH=str(BACKEND),
            PACINGLAB_DATABASE_URL=self.settings.url,
            PACINGLAB_DATA_DIR=str(self.settings.data_dir),
            PACINGLAB_BLOB_SWEEP_AFTER_S=str(self.settings.blob_sweep_after_s),
            PACINGLAB_WORKERS="1",
            **self.environment,
        )
        log_path = self.log_dir / f"serve-{self.starts}.log"
        self.starts += 1
        command = [sys.executable, "-m", "pacinglab.cli", "serve", "--host", "127.0.0.1"]
        with log_path.open("wb") as log:
            self.process = subprocess.Popen(
                [*command, "--port", "0", "--no-access-log"],
                env=variables,
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        return f"{healthy_url(self.process, log_path)}/api/v1"

    def kill(self) -> None:
        assert self.process is not None
        os.killpg(self.process.pid, signal.SIGKILL)
        self.process.wait(timeout=10)

    def stop(self) -> None:
        if self.process is not None and self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout=SERVER_STOP_S)
            except subprocess.TimeoutExpired:
                self.kill()


def coach_token(settings: Settings, email: str) -> str:
    """An API token of a new coach `email` in the database of `settings`."""
    engine = make_engine(settings.url)
    try:
        with Session(engine) as db_session:
            coach = users_service.create(
                db_session=db_session,
                email=email,
                password="correct horse battery staple",
                role="coach",
            )
            _, token = users_service.create_token(db_session=db_session, user=coach, name="t")
            db_session.commit()
    finally:
        engine.dispose()
    return token
