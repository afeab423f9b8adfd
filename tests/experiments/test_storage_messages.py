"""What ``tune``, ``sweep`` and ``report`` say about a ``--storage`` they cannot use: one line
naming it and what is wrong, never its password, and never a write to a file that is no
journal."""

from __future__ import annotations

import json
import os

import pytest

optuna = pytest.importorskip("optuna")

from agents.cli import main  # noqa: E402
from agents.experiments.storage import mask, open_storage, rdb_url, storage_label  # noqa: E402


def commands(storage: str, tmp_path) -> dict[str, list[str]]:
    """Each command, as a user runs it on ``storage``; none gets to train or evaluate."""
    root = ["--root", str(tmp_path / "runs")]
    return {
        "tune": ["tune", "--policy", "controller", "--study", "s", "--n-trials", "1",
                 "--episodes", "8", "--storage", storage, *root],
        "sweep": ["sweep", "--study", "s", "--seeds", "0", "--episodes", "1",
                  "--storage", storage, *root],
        "report": ["report", "--study", "s", "--storage", storage,
                   "--out", str(tmp_path / "out")],
    }  # fmt: skip


def run_all(storage: str, tmp_path, capsys) -> dict[str, tuple[str, str]]:
    """``{command: (stdout, its error line)}``; each must exit 2 with one error line."""
    said = {}
    for name, argv in commands(storage, tmp_path).items():
        assert main(argv) == 2, name
        out, err = capsys.readouterr()
        (line,) = err.splitlines()
        assert line.startswith(f"simplecar {name}: error: "), line
        said[name] = (out, line)
    return said


@pytest.mark.parametrize(
    ("storage", "shown"),
    [
        # does not parse (the port): the password was printed as given
        ("postgresql://u:PASSWORD@host:abc/db", "postgresql://u:***@host:abc/db"),
        # "@host" forgotten: SQLAlchemy reads the password as the port, and echoes it
        ("postgresql://u:PASSWORD/db", "postgresql://u:***/db"),
        # an unescaped "@" in the password: SQLAlchemy takes "WORD@host" for the host name
        ("postgresql://u:PASS@WORD@host/db", "postgresql://u:***@host/db"),
    ],
)
def test_no_message_shows_the_password_of_a_storage_url(storage, shown, tmp_path, capsys):
    for name, (out, line) in run_all(storage, tmp_path, capsys).items():
        assert "PASS" not in out + line and "WORD" not in out + line, (name, out, line)
        assert shown in line, (name, line)
    assert storage_label("postgresql://h/db?password=PASSWORD") == "postgresql://h/db?password=***"


def test_a_message_is_masked_of_the_password_as_written_and_as_the_driver_reads_it():
    url = "postgresql://u:p%40ss@h/db"
    assert mask("auth failed: p%40ss, p@ss", url) == "auth failed: ***, ***"
    assert mask("auth failed for u", url) == "auth failed for u"
    assert mask("x", "runs/a:b@c.journal") == "x"  # a journal path holds no password


def test_a_storage_that_is_no_journal_file_is_named_and_left_untouched(tmp_path, capsys):
    text = tmp_path / "notes.txt"
    text.write_text("root:x:0:0:root:/root:/bin/bash\n")  # one line: Optuna would append to it
    damaged = tmp_path / "damaged.journal"
    entry = {"op_code": 0, "worker_id": "w-0", "study_name": "s", "directions": [1]}
    damaged.write_text(f"{json.dumps(entry)}\nnot json\n{json.dumps(entry)}\n")
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    cases = {
        str(text): f"--storage {text} is not an Optuna journal file",
        os.devnull: f"--storage {os.devnull} is not a regular file",
        str(fifo): f"--storage {fifo} is not a regular file",
        str(damaged): f"--storage {damaged} is a damaged Optuna journal file",
        str(tmp_path): f"--storage {tmp_path}: is a folder",
        str(text / "x.journal"): f"--storage {text / 'x.journal'}: cannot use it",
    }
    before = {p: p.read_bytes() for p in (text, damaged)}
    for storage, message in cases.items():
        for name, (_, line) in run_all(storage, tmp_path, capsys).items():
            if name == "report" and "cannot use it" in message:  # a report reads: none there
                message = f"no journal file {storage}"
            assert line.startswith(f"simplecar {name}: error: {message}"), (storage, line)
            assert "Errno" not in line and "Expecting value" not in line, line
    assert {p: p.read_bytes() for p in before} == before  # nothing appended
    assert sorted(p.name for p in tmp_path.iterdir()) == ["damaged.journal", "notes.txt", "pipe"]


def test_an_empty_file_and_a_journal_are_still_storages(tmp_path):
    empty = tmp_path / "new.journal"
    empty.touch()  # created by a worker that has not written yet
    study = optuna.create_study(study_name="s", storage=open_storage(str(empty)))
    study.optimize(lambda t: t.suggest_float("x", 0, 1), n_trials=1)
    again = optuna.load_study(study_name="s", storage=open_storage(str(empty)))
    assert len(again.trials) == 1


def test_an_at_sign_after_the_host_is_no_part_of_the_password():
    # sslrootcert's path holds an "@": the password ends at the first one, the host is shown
    url = "postgresql://u:pw@host/db?sslrootcert=/home/a@b/ca.pem"
    assert storage_label(url) == "postgresql://u:***@host/db?sslrootcert=/home/a@b/ca.pem"
    assert rdb_url(url) == "postgresql+psycopg://u:pw@host/db?sslrootcert=/home/a@b/ca.pem"
    assert mask("cannot connect to host as u (pw)", url) == "cannot connect to host as u (***)"
    assert storage_label("postgresql://u:pw@h?sslcert=a@b.pem") == (
        "postgresql://u:***@h?sslcert=a@b.pem"
    )
    # an "@" with no "/" or "?" after the first is the password's own: refused, all masked
    with pytest.raises(ValueError, match="URL-escaped, as %40") as refused:
        rdb_url("postgresql://u:PASS@WORD@host/db?sslrootcert=/a@b")
    assert "PASS" not in str(refused.value) and "WORD" not in str(refused.value)


def test_the_client_key_password_of_the_query_is_masked_too():
    url = "postgresql://u@h/db?sslmode=require&sslpassword=KEYPASS&password=PLAIN"
    assert storage_label(url) == (
        "postgresql://u@h/db?sslmode=require&sslpassword=***&password=***"
    )
    assert mask("could not decrypt key with KEYPASS; PLAIN refused", url) == (
        "could not decrypt key with ***; *** refused"
    )
    assert storage_label("postgresql://h/db?ssl_password=K") == "postgresql://h/db?ssl_password=***"


def test_a_report_on_a_dangling_link_creates_nothing_at_its_target(tmp_path, capsys):
    link = tmp_path / "study.journal"
    target = tmp_path / "gone" / "s.journal"
    target.parent.mkdir()
    link.symlink_to(target)  # a journal on a shared disk, unmounted or deleted
    argv = commands(str(link), tmp_path)["report"]
    assert main(argv) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line == (
        f"simplecar report: error: no journal file {link} (a link to no file): is the path right?"
    )
    assert not os.path.lexists(target)  # Optuna's JournalFileBackend would have created it
    assert sorted(p.name for p in tmp_path.iterdir()) == ["gone", "study.journal"]
    assert list(target.parent.iterdir()) == []
    # a missing path as well: neither it nor its folder is made
    missing = tmp_path / "nowhere" / "s.journal"
    assert main(commands(str(missing), tmp_path)["report"]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line == f"simplecar report: error: no journal file {missing}: is the path right?"
    assert not (tmp_path / "nowhere").exists()


def test_a_report_on_a_missing_sqlite_database_creates_nothing(tmp_path, capsys):
    """SQLite creates the file it is pointed at on connect; a reader must not."""
    typo = tmp_path / "typo.db"
    link = tmp_path / "link.db"
    link.symlink_to(tmp_path / "gone" / "s.db")
    for path, shown in ((typo, ""), (link, " (a link to no file)")):
        url = f"sqlite:///{path}"
        assert main(commands(url, tmp_path)["report"]) == 2
        (line,) = capsys.readouterr().err.splitlines()
        assert line == (
            f"simplecar report: error: no SQLite database {path}{shown} ({url}): is the path right?"
        )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.db"]  # no typo.db, no gone/
    # a database that exists is read as before (an empty study list: no such study)
    real = tmp_path / "real.db"
    open_storage(f"sqlite:///{real}")  # a writer creates it
    assert main(commands(f"sqlite:///{real}", tmp_path)["report"]) == 2
    assert "no study" in capsys.readouterr().err


def test_an_at_sign_that_may_be_the_passwords_is_refused_and_all_of_it_masked(tmp_path, capsys):
    # u:p@ss/x@host/db: SQLAlchemy would take "p" for the password and "ss" for the host,
    # and print "ss/x" in its lookup error. Ambiguous: refused, masked up to the last "@".
    url = "postgresql://u:p@ss/x@host/db"
    assert storage_label(url) == "postgresql://u:***@host/db"
    with pytest.raises(ValueError, match="%40"):
        rdb_url(url)
    for command, (out, err) in run_all(url, tmp_path, capsys).items():
        assert "ss/x" not in out + err and "p@" not in out + err, command
