"""Inputs at their edges (issue 20, items 9, 10 and 12): what `check` reads, --set, sweep files,
analyze and report on damaged files, folders that cannot be written; each ends in one line."""

import os
import shutil
import threading

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from crushsim.cli import app
from crushsim.scenario import ScenarioError, load, loads, with_settings
from helpers import SCENARIOS, tmpfs

runner = CliRunner()
OEDOMETER = SCENARIOS / "oedometer.toml"


def one_line_error(result, code: int = 2) -> str:
    assert result.exit_code == code, result.output
    assert "Traceback" not in result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.output
    return lines[0]


def test_a_byte_order_mark_is_read_past(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + OEDOMETER.read_bytes())
    assert load(path) == load(OEDOMETER)


def test_check_neither_waits_on_a_fifo_nor_reads_a_device_or_a_huge_file(tmp_path):
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)
    huge = tmp_path / "huge.toml"
    huge.write_text("# " + "x" * (2 << 20) + "\n" + OEDOMETER.read_text())
    for path, message in ((fifo, "not a regular file"), ("/dev/zero", "not a regular file"),
                          (huge, "larger than 1024 kB")):
        done = []
        worker = threading.Thread(target=lambda: done.append(
            runner.invoke(app, ["check", str(path)])), daemon=True)
        worker.start()
        worker.join(20)
        assert done, f"check {path} did not return"
        assert message in one_line_error(done[0])


def test_an_unknown_key_of_a_megabyte_is_not_echoed_whole():
    text = OEDOMETER.read_text().replace("[disks]\n", "[disks]\n" + "k" * 1_000_000 + " = 1\n")
    with pytest.raises(ScenarioError) as info:
        loads(text)
    assert "unknown key 'kkk" in str(info.value) and len(str(info.value)) < 300


@pytest.mark.parametrize("setting, message", [
    ("disks.mu=0.5\nb = 2", "one setting a --set, on one line"),
    ("disks.mu=0.5 b = 2", "the value is not TOML"),
    ("disks.mu=" + "[" * 900 + "]" * 900, "nests too deep"),
    ("disks.mu=" + "[" * 20 + "]" * 20, "nested"),
])
def test_a_set_holds_one_value(setting, message):
    with pytest.raises(ScenarioError) as info:
        with_settings(load(OEDOMETER), [setting])
    assert message in str(info.value) and "\n" not in str(info.value)


def test_a_set_that_switches_a_mode_on_says_so(capsys):
    from crushsim.cli import read

    assert load(OEDOMETER).viscous is None
    sc = read(OEDOMETER, ["viscous.beta_n=0.1"])
    assert sc.viscous.beta_n == 0.1
    assert "note: --set switches [viscous] on" in capsys.readouterr().err
    read(OEDOMETER, ["disks.mu=0.5"])
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("body, message", [
    ('[vary]\n"run.seed" = ' + "[" * 900 + "1" + "]" * 900, "nested too deep"),
    ('[vary]\n"run.seed" = [[[[[[[[[[1]]]]]]]]]]', "levels deep; a sweep file nests at most 8"),
])
def test_a_sweep_file_nested_too_deep_is_one_line(tmp_path, body, message):
    path = tmp_path / "s.toml"
    path.write_text(f'[sweep]\nscenario = "{OEDOMETER}"\n{body}\n')
    assert message in one_line_error(runner.invoke(app, ["sweep", str(path), "--out",
                                                         str(tmp_path / "out")]))


@pytest.mark.parametrize("address", ["nonsense://", "tcp://", "two words"])
def test_a_scheduler_address_that_is_none_is_one_line(tmp_path, address):
    path = tmp_path / "s.toml"
    path.write_text(f'[sweep]\nscenario = "{OEDOMETER}"\n[vary]\n"run.seed" = [1]\n')
    line = one_line_error(runner.invoke(app, ["sweep", str(path), "--scheduler", address,
                                              "--out", str(tmp_path / "out")]))
    assert f"--scheduler {address}: not a scheduler address" in line
    assert not (tmp_path / "out").exists()


def test_report_on_a_folder_without_runs_says_so(tmp_path):
    assert "no run files" in one_line_error(runner.invoke(app, ["report", str(tmp_path)]))


@pytest.mark.parametrize("damage", ["scenario not TOML", "history NaN"])
def test_analyze_and_report_on_a_damaged_run_file_are_one_line(tiny, tmp_path, damage):
    folder = tmp_path / "runs"
    folder.mkdir()
    path = folder / "run.h5"
    shutil.copy(tiny.crushable, path)
    with h5py.File(path, "r+") as f:
        if damage == "scenario not TOML":
            f["scenario"].attrs["toml"] = "this is [ not TOML"
        else:
            for ds in f["history"].values():  # the counts are int64: no NaN, but no sense
                ds[...] = np.nan if ds.dtype.kind == "f" else np.iinfo(ds.dtype).min
    one_line_error(runner.invoke(app, ["analyze", str(path), "--out", str(tmp_path / "a")]))
    one_line_error(runner.invoke(app, ["report", str(folder), "--scenarios", str(SCENARIOS)]))


@pytest.fixture
def read_only_folder(tmp_path):
    """A folder no one may write into: a read-only tmpfs for root (who writes anywhere else),
    a folder without write permission for anyone else."""
    folder = tmp_path / "ro"
    folder.mkdir()
    if os.geteuid() != 0:
        folder.chmod(0o555)
        yield folder
        folder.chmod(0o755)
        return
    with tmpfs(folder, "ro,size=64k"):
        yield folder


def test_outputs_into_a_read_only_folder_are_one_line(tiny, read_only_folder, tmp_path):
    ro = read_only_folder
    for args in (["run", str(tiny.scenario), "--sample", str(tiny.sample), "-o",
                  str(ro / "run.h5"), "--quiet"],
                 ["sample", str(tiny.scenario), "-o", str(ro / "s.h5"), "--quiet"],
                 ["run", str(tiny.scenario), "-o", str(ro / "sub" / "run.h5"), "--quiet"]):
        assert "cannot write into" in one_line_error(runner.invoke(app, args)), args
    line = one_line_error(runner.invoke(app, ["study", str(tiny.scenario), "--out",
                                              str(ro / "study")]))
    assert "cannot write" in line and "--out" in line
