"""Reproducibility of generated/: byte-identical regeneration, atomic writes, staleness, bad specs."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from codegen_fixtures import background, make_project, real_build, snapshot

from perturb import registry
from perturb.cli import main
from perturb.codegen import render_init
from perturb.codegen.runtime import runtime_files
from perturb.verify import RECORD_SUFFIX

ROOT = Path(__file__).resolve().parent.parent
RUNTIME = sorted(runtime_files())      # generated/_runtime/*.py, shipped with every regen


def run_cli(args, cwd, seed="0"):
    env = {**os.environ, "PYTHONHASHSEED": seed}
    return subprocess.run([sys.executable, "-m", "perturb.cli", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600, check=False)


def popen_cli(args, cwd, seed):
    env = {**os.environ, "PYTHONHASHSEED": seed}
    return subprocess.Popen([sys.executable, "-m", "perturb.cli", *args], cwd=cwd, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def finish(proc):
    out, err = proc.communicate(timeout=600)
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def test_fixture_regen_is_byte_identical_across_hash_seeds(tmp_path):
    a = make_project(tmp_path / "a")
    b = make_project(tmp_path / "b")
    ra = run_cli(["regen"], a, seed="0")
    rb = run_cli(["regen"], b, seed="4242")
    assert ra.returncode == 0 and rb.returncode == 0, ra.stderr + rb.stderr
    sa, sb = snapshot(a / "generated"), snapshot(b / "generated")
    assert sorted(sa) == sorted(["__init__.py", "harmonic.py", "harmonic.tex", "harmonic_body.tex",
                                 "logistic.py", "logistic.tex", "logistic_body.tex", *RUNTIME])
    assert sa == sb
    for data in sa.values():
        text = data.decode()
        assert str(tmp_path) not in text and "/tmp" not in text  # no absolute paths


def test_real_derivations_regen_identical_across_seeds_and_current():
    """CI's check: the committed generated/ equals a regeneration, byte for byte, under two
    PYTHONHASHSEEDs: a build with seed 1 (shared with test_codegen_generated.py) and
    `perturb regen --check` of the real tree with seed 98765."""
    check = background([sys.executable, "-m", "perturb.cli", "regen", "--check"], "98765", str(ROOT))  # = run_cli
    assert check.returncode == 0, check.stdout + check.stderr
    assert "generated/ is current" in check.stdout
    from perturb.codegen.runtime import runtime_files  # generated/_runtime/, shipped by regen

    fresh = {"__init__.py": render_init(registry.names(ROOT)), **runtime_files()}
    for (_ir, files) in real_build(str(ROOT)).values():
        fresh.update(files)
    # verification records are written by `perturb check --record`, not by regen (which only reads them)
    committed = {k: v for k, v in snapshot(ROOT / "generated").items()
                 if "__pycache__" not in k and not k.endswith(RECORD_SUFFIX)}
    assert sorted(fresh) == sorted(committed)
    for name in sorted(fresh):
        assert fresh[name] == committed[name], f"generated/{name} differs between PYTHONHASHSEED 1 and 98765"


def test_regen_check_names_stale_missing_and_extra_files(tmp_path, capsys):
    root = make_project(tmp_path)
    assert main(["--root", str(root), "regen", "--jobs", "1"]) == 0
    assert main(["--root", str(root), "regen", "--check", "--jobs", "1"]) == 0
    gen = root / "generated"
    (gen / "harmonic.tex").write_text("edited by hand\n")
    (gen / "logistic.py").unlink()
    (gen / "removed_derivation.py").write_text("# old\n")
    capsys.readouterr()
    assert main(["--root", str(root), "regen", "--check", "--jobs", "1"]) == 1
    out = capsys.readouterr().out
    assert "stale: generated/harmonic.tex" in out
    assert "missing: generated/logistic.py" in out
    assert "extra: generated/removed_derivation.py" in out
    # a named regen leaves other files alone; the full regen repairs and prunes
    assert main(["--root", str(root), "regen", "harmonic", "--jobs", "1"]) == 0
    assert (gen / "removed_derivation.py").exists()
    (gen / ".harmonic.py.abc123.tmp").write_text("left by a killed run")
    assert main(["--root", str(root), "regen", "--jobs", "1"]) == 0
    assert not (gen / "removed_derivation.py").exists()
    assert not (gen / ".harmonic.py.abc123.tmp").exists()
    assert main(["--root", str(root), "regen", "--check", "--jobs", "1"]) == 0


def test_regen_removes_files_of_removed_derivations(tmp_path):
    root = make_project(tmp_path)
    assert main(["--root", str(root), "regen", "--jobs", "1"]) == 0
    (root / "derivations" / "logistic.py").unlink()
    assert main(["--root", str(root), "regen", "--jobs", "1"]) == 0
    assert sorted(snapshot(root / "generated")) == sorted(["__init__.py", "harmonic.py", "harmonic.tex",
                                                           "harmonic_body.tex", *RUNTIME])
    assert "logistic" not in (root / "generated" / "__init__.py").read_text()


BAD_SPECS = {
    "syntax": ("problem = (\n", "derivations/bad.py: syntax error"),
    "no_problem": ("x = 1\n", "derivations/bad.py: defines no module-level `problem`"),
    "spec_error_on_derive": (
        ("from perturb.errors import SpecError\n"
        "class P:\n    def derive(self, order=None):\n"
        "        raise SpecError('parameter mu has no ordering', hint='add mu to ordering', where='ordering')\n"
        "problem = P()\n"),
        "derivations/bad.py (ordering): parameter mu has no ordering -> add mu to ordering"),
    "spec_error_on_import": (
        "from perturb.errors import SpecError\nraise SpecError('unknown symbol q in equation')\n",
        "derivations/bad.py:2: unknown symbol q in equation"),
    "exception_on_import": ("1 / 0\n", "derivations/bad.py:1: loading the spec failed: ZeroDivisionError"),
    "wrong_name": (("import sys\nsys.path.insert(0, {tests!r})\nfrom codegen_fixtures import harmonic_ir\n"
                   "class P:\n    def derive(self, order=None):\n        return harmonic_ir('other')\n"
                   "problem = P()\n"), "derived module is named 'other', not 'bad'"),
}


@pytest.mark.parametrize("kind", sorted(BAD_SPECS))
def test_bad_spec_exits_2_with_one_message_and_writes_nothing(kind, tmp_path, capsys):
    root = make_project(tmp_path)
    assert main(["--root", str(root), "regen", "--jobs", "1"]) == 0
    before = snapshot(root / "generated")
    source, message = BAD_SPECS[kind]
    (root / "derivations" / "bad.py").write_text(source.format(tests=str(Path(__file__).parent)))
    capsys.readouterr()
    for args in (["regen"], ["regen", "bad"], ["regen", "--check"], ["latex", "bad"]):
        assert main(["--root", str(root), *args, "--jobs", "1"] if args[0] == "regen"
                    else ["--root", str(root), *args]) == 2, args
        err = [line for line in capsys.readouterr().err.splitlines() if line.startswith("perturb:")]
        assert len(err) == 1 and message in err[0], (args, err)
        assert snapshot(root / "generated") == before


def test_bad_spec_from_the_console_script_has_no_traceback(tmp_path):
    root = make_project(tmp_path)
    (root / "derivations" / "bad.py").write_text("problem = (\n")
    proc = run_cli(["regen"], root)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert "perturb: error: derivations/bad.py: syntax error" in proc.stderr
    assert not (root / "generated").exists()


def test_writes_are_all_or_nothing(tmp_path, monkeypatch, capsys):
    from perturb.codegen import writer

    root = make_project(tmp_path)
    assert main(["--root", str(root), "regen", "--jobs", "1"]) == 0
    gen = root / "generated"
    before = snapshot(gen)
    # change the spec so that every file would be rewritten, then make the 3rd temporary write fail
    spec = root / "derivations" / "harmonic.py"
    spec.write_text(spec.read_text() + "\n# edited\n")
    real_fdopen, calls = os.fdopen, []

    def failing_fdopen(fd, *args, **kwargs):
        calls.append(fd)
        if len(calls) == 3:
            os.close(fd)
            raise OSError("disk full")
        return real_fdopen(fd, *args, **kwargs)

    monkeypatch.setattr(writer.os, "fdopen", failing_fdopen)
    assert main(["--root", str(root), "regen", "--jobs", "1"]) == 3   # internal error, reported
    assert "disk full" in capsys.readouterr().err
    assert len(calls) == 3
    assert snapshot(gen) == before          # nothing replaced, no temporary files left behind
    monkeypatch.undo()
    assert main(["--root", str(root), "regen", "--jobs", "1"]) == 0
    assert snapshot(gen) != before


def test_derivation_names_must_be_identifiers(tmp_path, capsys):
    root = make_project(tmp_path)
    (root / "derivations" / "my-problem.py").write_text("problem = None\n")
    assert main(["--root", str(root), "regen", "--jobs", "1"]) == 2
    err = capsys.readouterr().err
    assert "derivations/my-problem.py: the derivation name 'my-problem' is not a Python identifier" in err
    assert not (root / "generated").exists()


# --- faults: stray temporary files, killed runs, broken specs, progress ----------------------------

def test_stray_temporary_files_are_reported_by_check_and_removed_by_the_next_regen(tmp_path, capsys):
    root = make_project(tmp_path)
    assert main(["--root", str(root), "regen", "--jobs", "1"]) == 0
    gen = root / "generated"
    old_style = gen / ".harmonic.py.k3j9x_2a.tmp"      # as an interrupted earlier version left it
    dead = gen / ".logistic.tex.999999999-abcd.tmp"    # its writer (pid 999999999) is gone
    live = gen / f".logistic.py.{os.getpid()}-abcd.tmp"  # being written by a running process: not a stray
    for p in (old_style, dead, live):
        p.write_text("partial")
    capsys.readouterr()
    assert main(["--root", str(root), "regen", "--check"]) == 1
    out = capsys.readouterr().out
    assert f"stray: generated/{old_style.name}" in out and f"stray: generated/{dead.name}" in out
    assert live.name not in out
    # --check reported them (exit 1) and removed them: a stray's writer is gone, it can never complete
    assert not old_style.exists() and not dead.exists() and live.exists()
    assert f"removed stray temporary file generated/{dead.name}" in out
    for p in (old_style, dead):
        p.write_text("partial")
    assert main(["--root", str(root), "regen", "harmonic", "--jobs", "1"]) == 0   # a partial regen too
    out = capsys.readouterr().out
    assert f"removed stray temporary file generated/{old_style.name}" in out
    assert not old_style.exists() and not dead.exists() and live.exists()
    live.unlink()
    assert main(["--root", str(root), "regen", "--check"]) == 0


SLOW_SPEC = '''import sys, time
from pathlib import Path
sys.path.insert(0, {tests!r})
from codegen_fixtures import harmonic_ir


class P:
    def derive(self, order=None):
        Path({marker!r}).write_text("derived")
        time.sleep({seconds})
        return harmonic_ir({name!r})


problem = P()
'''


def _slow_project(root: Path, specs: dict[str, float]) -> Path:
    (root / "derivations").mkdir(parents=True)
    for name, seconds in specs.items():
        (root / "derivations" / f"{name}.py").write_text(SLOW_SPEC.format(
            tests=str(Path(__file__).parent), marker=str(root / f"{name}.derived"), seconds=seconds, name=name))
    return root


def _children(pid: int) -> list[int]:
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            out.append(int(stat.parent.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="needs /proc (Linux)")
def test_kill_9_of_regen_leaves_no_worker_behind(tmp_path):
    import signal
    import time

    root = _slow_project(tmp_path / "p", {"slow_a": 120, "slow_b": 120})
    proc = subprocess.Popen([sys.executable, "-m", "perturb.cli", "regen", "--jobs", "2"], cwd=root,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 60
        while not ((root / "slow_a.derived").exists() and (root / "slow_b.derived").exists()):
            assert time.monotonic() < deadline and proc.poll() is None, "the workers never started"
            time.sleep(0.1)
        workers = _children(proc.pid)
        assert len(workers) >= 2
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    deadline = time.monotonic() + 5
    while any(_alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    left = [w for w in workers if _alive(w)]
    for w in left:
        os.kill(w, signal.SIGKILL)
    assert left == [], "workers survived the kill of perturb regen"


def test_a_broken_spec_is_reported_before_any_derivation_runs(tmp_path, capsys):
    root = _slow_project(tmp_path / "p", {"a_slow": 30})
    (root / "derivations" / "b_bad.py").write_text("problem = (\n")
    (root / "derivations" / "c_bad.py").write_text("x = 1\n")
    assert main(["--root", str(root), "regen", "--jobs", "2"]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if line.startswith("perturb:")]
    assert len(err) == 2 and "derivations/b_bad.py: syntax error" in err[0]
    assert "derivations/c_bad.py: defines no module-level `problem`" in err[1]
    assert not (root / "a_slow.derived").exists()      # nothing was derived
    assert not (root / "generated").exists()


def test_regen_reports_each_derivation_as_it_completes(tmp_path, capsys):
    root = _slow_project(tmp_path / "p", {"a_slow": 3, "b_fast": 0})
    assert main(["--root", str(root), "regen", "--jobs", "2"]) == 0
    out, err = capsys.readouterr()
    lines = [line.strip() for line in err.splitlines() if line.strip().startswith("derived ")]
    assert [line.split()[1] for line in lines] == ["b_fast", "a_slow"]     # completion order
    table = [line.split()[0] for line in out.splitlines()[2:4]]
    assert table == ["a_slow", "b_fast"]                                    # the table stays in name order


def test_the_slowest_derivation_starts_first_and_quick_ones_follow(tmp_path):
    import json

    from perturb.codegen.build import expected_seconds, submission_order

    root = _slow_project(tmp_path / "p", {"big": 0, "mid": 0, "s1": 0, "s2": 0, "new": 0})
    assert expected_seconds(root, ["big"]) == {"big": (root / "derivations" / "big.py").stat().st_size / 100}
    timings = root / "out" / ".perturb" / "derive_seconds.json"
    timings.parent.mkdir(parents=True)
    timings.write_text(json.dumps({"big": 60.0, "mid": 50.0, "s1": 1.0, "s2": 2.0}))
    # 'new' has no measured time: its spec size stands in (a few seconds)
    assert submission_order(root, ["big", "mid", "new", "s1", "s2"], 2) == ["big", "s1", "s2", "new", "mid"]
    assert submission_order(root, ["big", "mid", "new", "s1", "s2"], 3) == ["big", "mid", "s1", "s2", "new"]
    assert main(["--root", str(root), "regen", "--jobs", "1"]) == 0      # a regen measures the times anew
    measured = json.loads(timings.read_text())
    assert sorted(measured) == ["big", "mid", "new", "s1", "s2"] and measured["big"] < 60
