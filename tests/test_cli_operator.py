"""Operating the web service from the command line: accounts, tokens, migrations, demo data,
and `serve`. Each test has a fresh SQLite database in its own PACINGLAB_DATA_DIR."""

from __future__ import annotations

import json
import os
import re
import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from pacinglab.athletes.models import Athlete
from pacinglab.courses.models import Course
from pacinglab.db import make_engine
from pacinglab.db.base import as_utc
from pacinglab.db.revision import head_revision
from pacinglab.seed import DEMO_COACH_EMAIL, SUBJECT_14_PROFILE
from pacinglab.settings import Settings
from pacinglab.users import service as users_service
from pacinglab.users.models import User

from support.servers import healthy_url, interrupt

PASSWORD = "correct horse battery staple"


@pytest.fixture
def data_dir(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> Path:
    """An empty data folder that every command in the test uses (SQLite inside it)."""
    folder = tmp_path / "data"
    monkeypatch.setenv("PACINGLAB_DATA_DIR", str(folder))
    for name in ("PACINGLAB_DATABASE_URL", "PACINGLAB_ENV", "PACINGLAB_SECRET_KEY"):
        monkeypatch.delenv(name, raising=False)
    return folder


@pytest.fixture
def db_session(data_dir: Path) -> Iterator[Session]:
    """A session of the test's database, opened after the commands have made it."""
    engine = make_engine(Settings().url)
    with Session(engine) as session:
        yield session
    engine.dispose()


def create_coach(cli, email: str = "coach@example.org") -> str:
    """Migrate the test's database and add a coach; what `users create` printed."""
    assert cli("db", "upgrade")[0] == 0
    code, out, err = cli(
        "users", "create", "--email", email, "--role", "coach", "--password", PASSWORD
    )
    assert (code, err) == (0, ""), err
    return out


def test_users_create_then_tokens_create_gives_a_token_that_authenticates(
    cli, data_dir: Path
) -> None:
    out = create_coach(cli, "Coach@Example.org")
    # the address is stored in lower case; the first user of a new database has id 1
    assert out.strip() == "created coach coach@example.org with id 1"

    code, out, err = cli("tokens", "create", "--email", "coach@example.org", "--name", "ci")
    assert code == 0
    token = out.splitlines()[-1]
    assert out == token + "\n"  # nothing after the token, so `$(pacinglab tokens create ...)`
    assert token.startswith(users_service.TOKEN_PREFIX)
    assert "shown once" in err

    engine = make_engine(Settings().url)
    with Session(engine) as db_session:
        user = users_service.authenticate_token(db_session=db_session, token=token)
        assert (user.id, user.email, user.role) == (1, "coach@example.org", "coach")
        assert (
            users_service.authenticate(
                db_session=db_session, email="coach@example.org", password=PASSWORD
            ).id
            == user.id
        )
        (row,) = users_service.list_tokens(db_session=db_session, user=user)
        assert row.name == "ci"
        assert row.expires_at is None  # until it is revoked
    engine.dispose()


def test_a_token_name_with_a_right_to_left_override_is_stored_and_shown_cleaned(
    cli, data_dir: Path
) -> None:
    create_coach(cli)
    # U+202E would show "laptop\u202epot" as "laptoptop"; the name is stored without it
    code, out, err = cli(
        "tokens", "create", "--email", "coach@example.org", "--name", "laptop\u202epot", "--json"
    )
    assert code == 0, err
    assert json.loads(out)["name"] == "laptoppot"
    engine = make_engine(Settings().url)
    with Session(engine) as db_session:
        user = users_service.get_by_email(db_session=db_session, email="coach@example.org")
        (row,) = users_service.list_tokens(db_session=db_session, user=user)
        assert row.name == "laptoppot"
    engine.dispose()
    code, _, err = cli("tokens", "create", "--email", "coach@example.org", "--name", "\u202e")
    assert code == 2, err
    assert "give the token a name of 1 to 100 characters" in err
    assert "right-to-left override" in err


def test_tokens_create_with_an_expiry(cli, data_dir: Path) -> None:
    create_coach(cli)
    code, out, err = cli(
        "tokens", "create", "--email", "coach@example.org", "--expires-in-days", "7"
    )
    assert code == 0, err
    assert out.strip().startswith(users_service.TOKEN_PREFIX)
    assert ", valid until " in err
    engine = make_engine(Settings().url)
    with Session(engine) as db_session:
        user = users_service.get_by_email(db_session=db_session, email="coach@example.org")
        (row,) = users_service.list_tokens(db_session=db_session, user=user)
        days = (as_utc(row.expires_at) - as_utc(row.created_at)).total_seconds() / 86400
        assert days == pytest.approx(7.0, abs=1e-3)
        assert f"{as_utc(row.expires_at):%Y-%m-%d %H:%M}" in err
    engine.dispose()
    code, _, err = cli("tokens", "create", "--email", "coach@example.org", "--expires-in-days", "0")
    assert code == 2
    assert "expires_in_days = 0 is outside 1–3650 days" in err


def test_db_upgrade_twice_reports_the_head_revision(cli, data_dir: Path) -> None:
    head = head_revision(Settings())  # the newest migration's revision
    code, out, _ = cli("db", "upgrade")
    assert code == 0
    assert out.strip().endswith(f"upgraded from revision none to {head} (head)")
    assert (data_dir / "pacinglab.db").is_file()
    code, out, _ = cli("db", "upgrade")
    assert code == 0
    assert out.strip().endswith(f"is already at revision {head} (head)")


def test_seed_twice_makes_the_demo_once(cli, data_dir: Path, db_session: Session) -> None:
    code, first, _ = cli("seed")
    assert code == 0
    match = re.search(rf"demo coach: {re.escape(DEMO_COACH_EMAIL)}  password: (\S+)", first)
    assert match, first
    password = match.group(1)
    assert "demo athlete: Subject 14 (Table II)" in first
    assert "demo course: Demo rolling 20 km" in first

    code, second, _ = cli("seed")
    assert code == 0
    assert "already exists; its password is unchanged" in second
    assert password not in second
    assert first.splitlines()[-1] == second.splitlines()[-1]  # the same ids

    counts = [db_session.scalar(select(func.count()).select_from(m)) for m in (User, Athlete)]
    assert counts == [1, 1]
    assert db_session.scalar(select(func.count()).select_from(Course)) == 1
    athlete = db_session.scalars(select(Athlete)).one()
    assert {k: athlete.profile[k] for k in SUBJECT_14_PROFILE} == SUBJECT_14_PROFILE
    course = db_session.scalars(select(Course)).one()
    assert course.length_m == pytest.approx(20_000.0)
    coach = users_service.authenticate(
        db_session=db_session, email=DEMO_COACH_EMAIL, password=password
    )
    assert coach.role == "coach"


def test_seed_reset_password_prints_a_new_one_that_works(
    cli, data_dir: Path, db_session: Session
) -> None:
    assert cli("seed")[0] == 0
    code, out, _ = cli("seed", "--reset-password")
    assert code == 0
    match = re.search(r"new password: (\S+)", out)
    assert match and "unchanged" not in out
    users_service.authenticate(
        db_session=db_session, email=DEMO_COACH_EMAIL, password=match.group(1)
    )


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (
            ["users", "create", "--email", "coach@example.org", "--role", "coach",
             "--password", PASSWORD],
            "coach@example.org is already registered",
        ),
        (["tokens", "create", "--email", "nobody@example.org"], "no user nobody@example.org"),
        (
            ["users", "create", "--email", "new@example.org", "--role", "coach",
             "--password", "short"],
            "the password has 5 characters; choose at least 10",
        ),
        (
            ["users", "create", "--email", "new@example.org", "--role", "admin",
             "--password", PASSWORD],
            "invalid choice: 'admin'",
        ),
        (
            ["users", "create", "--email", "not-an-address", "--role", "coach",
             "--password", PASSWORD],
            "is not an address like name@example.org",
        ),
        (["serve", "--port", "70000"], "--port 70000 is not a TCP port"),
        (
            ["serve", "--trusted-proxies", "10.0.0.7/8"],
            "--trusted-proxies: '10.0.0.7/8' has bits set past its /8 prefix; write the "
            "network as 10.0.0.0/8",
        ),
        (
            ["users", "create", "--email", "b@example.org", "--role", "coach",
             "--password", "Qwertyuiop"],
            "the password is one of the most commonly used passwords",
        ),
    ],
)  # fmt: skip
def test_bad_input_exits_2_with_one_line(
    cli, data_dir: Path, argv: list[str], expected: str
) -> None:
    create_coach(cli)
    code, _, err = cli(*argv)
    assert code == 2
    assert expected in err
    assert len(err.strip().splitlines()) == 1
    assert "Traceback" not in err


def test_a_malformed_trusted_proxy_stops_serve_naming_the_variable_or_the_flag(
    cli, monkeypatch: pytest.MonkeyPatch, data_dir: Path
) -> None:
    """Refused before anything is written; the flag is read over the variable, so its
    error names the flag even where the variable is good."""
    monkeypatch.setenv("PACINGLAB_TRUSTED_PROXIES", "127.0.0.1,proxy.internal")
    code, _, err = cli("serve", "--port", "0")
    assert code == 2
    assert "PACINGLAB_TRUSTED_PROXIES: 'proxy.internal' is not an IP address" in err
    assert len(err.strip().splitlines()) == 1
    monkeypatch.setenv("PACINGLAB_TRUSTED_PROXIES", "127.0.0.1")
    code, _, err = cli("serve", "--port", "0", "--trusted-proxies", "*,127.0.0.1")
    assert code == 2
    assert "--trusted-proxies: '*' trusts every peer, so it cannot stand beside" in err
    assert not data_dir.exists()


def test_accounts_are_not_made_in_a_database_that_does_not_exist(cli, data_dir: Path) -> None:
    """Run outside the service's folder, `users create` says so instead of making a new
    database there; `tokens create` likewise."""
    for argv in (
        ["users", "create", "--email", "a@example.org", "--role", "coach", "--password", PASSWORD],
        ["tokens", "create", "--email", "a@example.org"],
    ):
        code, _, err = cli(*argv)
        assert code == 2
        assert "there is no database at sqlite:///" in err
        assert len(err.strip().splitlines()) == 1
    assert not (data_dir / "pacinglab.db").exists()


@pytest.mark.parametrize("argv", [["serve"], ["seed"], ["db", "upgrade"]], ids=" ".join)
def test_a_published_secret_is_refused_in_production(
    cli,
    monkeypatch: pytest.MonkeyPatch,
    data_dir: Path,
    argv: list[str],
) -> None:
    monkeypatch.setenv("PACINGLAB_ENV", "production")
    monkeypatch.setenv("PACINGLAB_SECRET_KEY", "changeme")
    code, _, err = cli(*argv)
    assert code == 2
    assert "PACINGLAB_SECRET_KEY is a published default" in err
    assert len(err.strip().splitlines()) == 1
    assert not data_dir.exists()  # refused before anything was written


def test_serve_on_a_taken_port_exits_2_with_one_line(cli, data_dir: Path) -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        code, _, err = cli("serve", "--port", str(port))
    assert code == 2
    assert f"port {port} on 127.0.0.1 is already in use" in err
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("access_log", [True, False], ids=["access-log", "no-access-log"])
def test_serve_migrates_and_answers_until_interrupted(
    tmp_path: Path, data_dir: Path, access_log: bool
) -> None:
    """The real server in a child process on a free port: /healthz answers, Ctrl-C stops it;
    a line per request unless --no-access-log."""
    pytest.importorskip("pacinglab.api.app")
    log = tmp_path / "serve.log"
    quiet = [] if access_log else ["--no-access-log"]
    with log.open("w") as stream:
        server = subprocess.Popen(
            [sys.executable, "-m", "pacinglab.cli", "serve", "--port", "0", *quiet],
            stdout=stream,
            stderr=subprocess.STDOUT,
            env={**os.environ, "PACINGLAB_DATA_DIR": str(data_dir)},
        )
    try:
        url = healthy_url(server, log)
        response = httpx.get(f"{url}/healthz", timeout=5)
        assert response.status_code == 200
        assert (data_dir / "pacinglab.db").is_file()  # migrated before serving
        # uvicorn says nothing of itself (server_header=False); the security headers are on
        # the real server's answers, a page's and an error's alike
        for answer in (response, httpx.get(f"{url}/account"), httpx.get(f"{url}/api/v1/x")):
            assert "server" not in answer.headers
            assert answer.headers["x-content-type-options"] == "nosniff"
            assert answer.headers["content-security-policy"].startswith("default-src 'self'")
    finally:
        code = interrupt(server)
    assert code == 0, log.read_text()
    assert ('"GET /healthz HTTP/1.1" 200' in log.read_text()) is access_log


def test_the_operator_commands_print_json(cli, data_dir: Path) -> None:
    head = head_revision(Settings())
    code, out, err = cli("db", "upgrade", "--json")
    assert code == 0, err
    upgraded = json.loads(out)
    assert (upgraded["revision_before"], upgraded["revision"]) == (None, head)
    assert upgraded["head"] is True and upgraded["upgraded"] is True
    code, out, err = cli("db", "upgrade", "--json")
    assert json.loads(out)["upgraded"] is False

    code, out, err = cli(
        "users", "create", "--email", "Coach@Example.org", "--role", "coach",
        "--password", PASSWORD, "--json",
    )  # fmt: skip
    assert code == 0, err
    assert json.loads(out) == {"id": 1, "email": "coach@example.org", "role": "coach"}

    code, out, err = cli(
        "tokens", "create", "--email", "coach@example.org", "--name", "ci",
        "--expires-in-days", "7", "--json",
    )  # fmt: skip
    assert code == 0, err
    created = json.loads(out)
    assert (created["id"], created["name"], created["email"]) == (1, "ci", "coach@example.org")
    assert created["token"].startswith(users_service.TOKEN_PREFIX)
    engine = make_engine(Settings().url)
    with Session(engine) as db_session:
        user = users_service.authenticate_token(db_session=db_session, token=created["token"])
        (row,) = users_service.list_tokens(db_session=db_session, user=user)
        assert created["expires_at"] == as_utc(row.expires_at).isoformat()
    engine.dispose()

    code, out, err = cli("seed", "--json")
    assert code == 0, err
    seeded = json.loads(out)
    assert seeded["coach_email"] == DEMO_COACH_EMAIL and seeded["password"]
    assert {"coach_id", "athlete_id", "course_id", "database"} <= set(seeded)
    code, out, err = cli("seed", "--json")
    again = json.loads(out)
    # a second run changes nothing: the same rows, and no password to show
    assert again["password"] is None
    assert [again[k] for k in ("coach_id", "athlete_id", "course_id")] == [
        seeded[k] for k in ("coach_id", "athlete_id", "course_id")
    ]
