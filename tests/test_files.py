"""Files a user hands us: bounded in size and nesting, refused in one line, quickly."""

from __future__ import annotations

import time

import pytest

from suspensim._checks import SuspensionError
from suspensim._files import MAX_FILE_BYTES, MAX_NESTING, read_json, read_text, read_toml
from suspensim.cli import main

DEEP = 100_000

#: Each file that once ended in a traceback, ran out of memory or never ended, and the
#: refusal it now meets.
HOSTILE = {
    "latin1.toml": (b"name = \"caf\xe9\"\n", "is not UTF-8 text \\(byte 11 is 0xe9\\)"),
    "arrays.toml": (b"ms = " + b"[" * DEEP + b"]" * DEEP, f"nests more than {MAX_NESTING}"),
    "tables.toml": (b"a = " + b"{b = " * DEEP + b"1" + b"}" * DEEP, "nests more than"),
    "dotted.toml": (b"a" + b".b" * DEEP + b" = 1", "nests more than"),
    "header.toml": (b"[" + b".".join([b'"x"'] * DEEP) + b"]", "nests more than"),
    "huge.toml": (b"# " + b"x" * MAX_FILE_BYTES + b"\n", "is larger than 1 MiB, the limit"),
}


@pytest.mark.parametrize("name", sorted(HOSTILE))
def test_hostile_files_are_refused_quickly(tmp_path, name):
    content, message = HOSTILE[name]
    path = tmp_path / name
    path.write_bytes(content)
    start = time.perf_counter()
    with pytest.raises(SuspensionError, match=message):
        read_toml(path, "study file")
    assert time.perf_counter() - start < 5.0


def test_an_endless_file_is_read_only_up_to_the_limit():
    start = time.perf_counter()
    with pytest.raises(SuspensionError, match="'/dev/zero' is larger than 1 MiB"):
        read_text("/dev/zero", "vehicle file")
    assert time.perf_counter() - start < 5.0


def test_missing_directory_and_unreadable(tmp_path):
    with pytest.raises(SuspensionError, match="does not exist"):
        read_toml(tmp_path / "nope.toml", "vehicle file")
    with pytest.raises(SuspensionError, match="is a directory"):
        read_toml(tmp_path, "vehicle file")


@pytest.mark.parametrize("text", [
    'a = "[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[.a.b.c.d"\n',
    "a = '''{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{\n'''\n",
    'a = """x.y.z\\"""" # [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[\n',
    "x = [" + "1.5, " * 200 + "2.5]\n",
    "[[roads]]\nkind.a.b = 1979-05-27T07:32:00.999\n",
])
def test_brackets_and_dots_inside_strings_and_floats_do_not_count(tmp_path, text):
    path = tmp_path / "fine.toml"
    path.write_text(text)
    read_toml(path, "study file")


def test_json_too_deep_or_invalid(tmp_path):
    path = tmp_path / "m.json"
    path.write_text("[" * DEEP + "]" * DEEP)
    with pytest.raises(SuspensionError, match="'.*m.json' nests too deeply"):
        read_json(path, "study manifest")
    path.write_text("{")
    with pytest.raises(SuspensionError, match="is not valid JSON"):
        read_json(path, "study manifest")


@pytest.mark.parametrize("argv", [
    ["design", "fslqr", "--vehicle", "{file}"],
    ["study", "run", "{file}", "--out", "{out}"],
])
@pytest.mark.parametrize("name", ["latin1.toml", "arrays.toml", "dotted.toml", "/dev/zero"])
def test_the_cli_refuses_in_one_line(tmp_path, capsys, argv, name):
    if name.startswith("/"):
        path = name
    else:
        path = tmp_path / name
        path.write_bytes(HOSTILE[name][0])
    argv = [a.format(file=path, out=tmp_path / "run") for a in argv]
    with pytest.raises(SystemExit) as exc:
        main(argv)
    err = capsys.readouterr().err
    assert exc.value.code == 2
    assert err.count("\n") == 1 and err.startswith("suspensim: error: ")
    assert "file" in err and str(path) in err
    assert not (tmp_path / "run").exists()
