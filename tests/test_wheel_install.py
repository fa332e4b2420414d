"""A wheel built from the checkout runs on its own once installed: in a fresh virtual
environment outside the checkout, `pacinglab db upgrade` finds the migrations and
`pacinglab serve` the dashboard inside the installed package.

The new environment takes its dependencies from this one's site-packages through a `.pth`
line (a path appended to `sys.path`; the `.pth` files in that folder, the checkout's
editable install among them, are not run), and the wheel itself is installed with
`--no-deps`, so `import pacinglab` there finds the wheel's copy and nothing of the checkout.
"""

from __future__ import annotations

import os
import re
import sqlite3
import subprocess
import sys
import sysconfig
import time
import venv
from pathlib import Path

import httpx
import pytest
from alembic.script import ScriptDirectory

from support.servers import SERVER_START_S, interrupt, printed_url

CHECKOUT_DIR = Path(__file__).resolve().parents[1]
REQUEST_TIMEOUT_S = 30.0


class Installed:
    """A virtual environment with the wheel installed, and where it keeps its data."""

    def __init__(self, root: Path) -> None:
        self.venv_dir = root / "venv"
        self.work_dir = root / "work"
        self.data_dir = root / "data"
        self.database = root / "new.db"

    @property
    def python(self) -> Path:
        return self.venv_dir / "bin" / "python"

    @property
    def pacinglab(self) -> Path:
        return self.venv_dir / "bin" / "pacinglab"

    def env(self) -> dict[str, str]:
        """The environment of a command run there: none of this process's Python path or
        PacingLab settings, the database and data folder in the temporary directory."""
        kept = {
            name: value
            for name, value in os.environ.items()
            if not name.startswith("PACINGLAB_")
            and name not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")
        }
        return {
            **kept,
            "PACINGLAB_DATA_DIR": str(self.data_dir),
            "PACINGLAB_DATABASE_URL": f"sqlite:///{self.database}",
        }

    def run(self, *argv: str | Path) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [str(arg) for arg in argv],
            cwd=self.work_dir,
            env=self.env(),
            capture_output=True,
            text=True,
            timeout=300,
        )


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Installed:
    root = tmp_path_factory.mktemp("wheel")
    target = Installed(root)
    wheel_dir = root / "dist"
    _pip(target, "wheel", "--no-deps", "--no-build-isolation", "-w", wheel_dir, CHECKOUT_DIR)
    (wheel,) = wheel_dir.glob("pacinglab-*.whl")

    target.work_dir.mkdir()
    venv.create(target.venv_dir, symlinks=True, with_pip=False)
    site_packages = Path(
        subprocess.check_output(
            [target.python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
            text=True,
        ).strip()
    )
    dependencies = dict.fromkeys(sysconfig.get_path(kind) for kind in ("purelib", "platlib"))
    (site_packages / "project-dependencies.pth").write_text(
        "".join(f"{path}\n" for path in dependencies), encoding="utf-8"
    )
    _pip(target, "--python", target.python, "install", "--no-deps", "--no-index", wheel)
    return target


def _pip(target: Installed, *argv: str | Path) -> None:
    """This environment's pip, with the new environment's variables: without PYTHONPATH, the
    checkout's own metadata (`backend/pacinglab.egg-info`) would pass for an installed
    pacinglab and the wheel would not be installed."""
    done = subprocess.run(
        [sys.executable, "-m", "pip", "-q", *(str(arg) for arg in argv)],
        env=target.env(),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stdout + done.stderr


def test_the_environment_imports_the_wheels_copy_with_its_files(installed: Installed) -> None:
    """The package, its dashboard and its migrations are all under the new environment: the
    checkout is not on the path, and nothing is looked for in it."""
    done = installed.run(
        installed.python,
        "-c",
        "import pacinglab, pacinglab.resources as r; "
        "print(pacinglab.__file__); print(r.FRONTEND_DIR); print(r.MIGRATIONS_DIR)",
    )
    assert done.returncode == 0, done.stderr
    package, frontend, migrations = (Path(line) for line in done.stdout.splitlines())
    for path in (package, frontend, migrations):
        assert path.is_relative_to(installed.venv_dir), path
        assert not path.is_relative_to(CHECKOUT_DIR), path
    assert (frontend / "index.html").is_file()
    assert (migrations / "env.py").is_file()
    # every migration of the checkout, and no other
    checkout_versions = sorted(p.name for p in (CHECKOUT_DIR / "migrations/versions").glob("*.py"))
    assert sorted(p.name for p in (migrations / "versions").glob("*.py")) == checkout_versions


def test_db_upgrade_brings_a_new_database_to_the_checkouts_newest_migration(
    installed: Installed,
) -> None:
    done = installed.run(installed.pacinglab, "db", "upgrade")
    assert done.returncode == 0, done.stdout + done.stderr
    head = ScriptDirectory(str(CHECKOUT_DIR / "migrations")).get_current_head()
    with sqlite3.connect(installed.database) as connection:
        (revision,) = connection.execute("SELECT version_num FROM alembic_version").fetchone()
    assert revision == head
    assert f"to {head} (head)" in done.stdout


def test_serve_answers_the_dashboard_its_files_and_the_docs(installed: Installed) -> None:
    """The page, each file it names under /static and the docs' own script answer 200 with the
    checkout's bytes: the wheel carries the dashboard whole."""
    log = installed.work_dir / "serve.log"
    with log.open("w") as stream:
        server = subprocess.Popen(
            [str(installed.pacinglab), "serve", "--port", "0", "--no-access-log"],
            cwd=installed.work_dir,
            env=installed.env(),
            stdout=stream,
            stderr=subprocess.STDOUT,
        )
    try:
        url = printed_url(server, log)
        page = _get(f"{url}/")
        assert page.status_code == 200, page.text
        assert "<title>PacingLab</title>" in page.text
        static_paths = set(re.findall(r'(?:href|src)="(/static/[^"]+)"', page.text))
        assert {"/static/css/app.css", "/static/js/app.js", "/static/favicon.svg"} <= static_paths
        (plotly_path,) = re.findall(r'name="pacinglab-plotly" content="([^"]+)"', page.text)

        docs = _get(f"{url}/docs")
        assert docs.status_code == 200, docs.text
        assert '<script src="/static/docs/swagger-init.js">' in docs.text
        static_paths.add("/static/docs/swagger-init.js")

        for path in sorted(static_paths):
            answer = _get(f"{url}{path}")
            assert answer.status_code == 200, path
            expected = (CHECKOUT_DIR / "frontend" / path.removeprefix("/static/")).read_bytes()
            assert answer.content == expected, path
        plotly = _get(f"{url}{plotly_path}")
        assert plotly.status_code == 200
        assert plotly.headers["content-type"].startswith("text/javascript")
    finally:
        code = interrupt(server)
    assert code == 0, log.read_text()


def _get(url: str) -> httpx.Response:
    """GET `url`, waiting while the server is not yet listening."""
    deadline = time.monotonic() + SERVER_START_S
    while True:
        try:
            return httpx.get(url, timeout=REQUEST_TIMEOUT_S)
        except httpx.TransportError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.05)
