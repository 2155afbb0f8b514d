"""The CLI's files and addresses: refused in one line, exit 2, before any work where possible."""

from __future__ import annotations

import re
import socket
import time

import pytest

import suspensim.cli.run as run_module
from suspensim.cli import main

SIMULATE = ["simulate", "--controller", "passive", "--road", "bump", "--duration", "0.2"]


def refused(argv, capsys) -> str:
    """The one line of a refusal (exit status 2, no traceback)."""
    with pytest.raises(SystemExit) as exc:
        main(argv)
    out, err = capsys.readouterr()
    assert exc.value.code == 2, err
    assert err.startswith("suspensim: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    return err


@pytest.fixture
def no_simulation(monkeypatch):
    """Fail the test if the command simulates: the refusal must come first."""
    def simulate(*args, **kwargs):
        raise AssertionError("simulated before refusing")
    monkeypatch.setattr(run_module, "simulate", simulate)


@pytest.mark.parametrize("option, name, message", [
    ("--plot", "x.foo", r"unknown image format '.foo'; use one of .*\.png.*\.svg"),
    ("--plot", "missing/x.png", "directory '.*missing' does not exist"),
    ("--csv", "missing/x.csv", "directory '.*missing' does not exist"),
    ("--plot", "", "must be a file name"),
    ("--csv", ".", "is a directory"),
])
def test_bad_output_names_are_refused_before_simulating(tmp_path, monkeypatch, capsys,
                                                       no_simulation, option, name, message):
    monkeypatch.chdir(tmp_path)
    err = refused([*SIMULATE, option, name], capsys)
    assert f"'{option}'" in err
    assert re.search(message, err), err


@pytest.mark.parametrize("option", ["--plot", "--csv"])
def test_an_output_that_cannot_be_written_is_one_line(capsys, option):
    err = refused([*SIMULATE, option, "/dev/full"], capsys)
    assert "cannot write '/dev/full': No space left on device" in err


def test_frequency_figure_that_cannot_be_written_is_one_line(capsys):
    err = refused(["frequency", "--points", "3", "--plot", "/dev/full"], capsys)
    assert "cannot write '/dev/full'" in err


def test_image_formats_in_any_case_and_a_bare_name_is_png(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    for name in ("upper.PNG", "bare"):
        with pytest.raises(SystemExit) as exc:
            main([*SIMULATE, "--plot", name])
        assert exc.value.code == 0
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    capsys.readouterr()


def test_a_scheduler_that_is_no_address_is_refused_before_the_run(tmp_path, capsys):
    pytest.importorskip("distributed")
    study = tmp_path / "s.toml"
    study.write_text('schema_version = 1\n[[controllers]]\nname = "passive"\n'
                     '[[roads]]\nkind = "bump"\nspeed_kmh = 35\n[simulation]\nsamples = 2\n')
    start = time.perf_counter()
    err = refused(["study", "run", str(study), "--out", str(tmp_path / "run"),
                   "--scheduler", "not a url"], capsys)
    assert "scheduler must be an address such as tcp://HOST:PORT; got 'not a url'" in err
    assert time.perf_counter() - start < 20
    assert not (tmp_path / "run").exists()


def test_a_port_in_use_is_refused(capsys):
    pytest.importorskip("uvicorn")
    with socket.socket() as held:
        held.bind(("127.0.0.1", 0))
        held.listen()
        port = held.getsockname()[1]
        err = refused(["app", "--port", str(port)], capsys)
    assert f"port {port} on 127.0.0.1 is in use" in err


@pytest.mark.parametrize("host, message", [
    ("not a host", "'not a host' is not a host name or address"),
    ("999.1.1.1", "is not a host name or address"),
    ("192.0.2.1", "cannot listen on '192.0.2.1'"),
])
def test_an_invalid_host_is_refused(capsys, host, message):
    pytest.importorskip("uvicorn")
    err = refused(["app", "--host", host, "--port", "1"], capsys)
    assert message in err and "'--host'" in err
