"""The perturb command line on a throw-away project built from fixture IRs."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from codegen_fixtures import make_project, snapshot

from perturb import cli
from perturb.cli import main

COMMANDS = ["list", "derive", "regen", "latex", "check", "sweep"]


@pytest.fixture
def project(tmp_path):
    root = make_project(tmp_path / "proj")
    return root


def run(root, *args):
    return main(["--root", str(root), *args])


def test_top_level_help_lists_every_command(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for cmd in COMMANDS:
        assert cmd in out
    assert "exit codes" in out


@pytest.mark.parametrize("cmd", COMMANDS)
def test_every_command_has_help(cmd, capsys):
    with pytest.raises(SystemExit) as exc:
        main([cmd, "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert f"perturb {cmd}" in out and len(out.splitlines()) > 4


def test_usage_errors_exit_2(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["regen", "--bogus"])
    assert exc.value.code == 2
    with pytest.raises(SystemExit) as exc:
        main([])
    assert exc.value.code == 2


@pytest.mark.parametrize(("argv", "message"), [
    (["check", "duffing", "--eps", "abc"],
     "perturb: error: check: argument --eps: invalid float value: 'abc' (see `perturb check --help`)"),
    (["sweep", "duffing", "--grid", "a0=0:1:3"],
     "perturb: error: sweep: the following arguments are required: --eps (see `perturb sweep --help`)"),
    (["check", "duffing", "--tmax"],
     "perturb: error: check: argument --tmax: expected one argument (see `perturb check --help`)"),
])
def test_argument_errors_are_one_line(capsys, argv, message):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert capsys.readouterr().err.splitlines() == [message]


def test_unknown_derivation(project, capsys):
    assert run(project, "derive", "nope") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["perturb: error: derivations: no derivation named 'nope' -> available: harmonic, logistic"]


def test_no_project(tmp_path, monkeypatch, capsys):
    """Outside a project the CLI refuses (it never silently uses the clone perturb is installed from)."""
    monkeypatch.chdir(tmp_path)
    for cmd in (["list"], ["regen", "--check"], ["check", "duffing"]):
        assert main(cmd) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and f"no derivations/ directory in {tmp_path.resolve()} or any parent" in err[0]
        assert "--root DIR" in err[0]
    installed = Path(cli.__file__).resolve().parent.parent
    assert f"(perturb is installed from the project {installed})" in err[0]


def test_list_before_and_after_regen(project, capsys):
    assert run(project, "list") == 0
    out = capsys.readouterr().out
    assert "harmonic" in out and "not generated" in out
    assert run(project, "regen", "--jobs", "1") == 0
    out = capsys.readouterr().out
    assert "regenerated 2 derivation(s)" in out and "x, x_complex, frequency" in out
    assert run(project, "list") == 0
    out = capsys.readouterr().out
    assert out.count("spec hash ok") == 2 and "Harmonic test oscillator" in out
    spec = project / "derivations" / "harmonic.py"
    spec.write_text(spec.read_text() + "# changed\n")
    assert run(project, "list") == 0
    assert "spec changed: run perturb regen" in capsys.readouterr().out


def test_regen_with_two_workers(project, capsys):
    assert run(project, "regen", "--jobs", "2") == 0
    assert run(project, "regen", "--check") == 0
    from perturb.codegen.runtime import runtime_files

    assert f"generated/ is current ({7 + len(runtime_files())} files, 2 derivations" in capsys.readouterr().out


def test_derive_prints_and_writes_only_with_out(project, tmp_path, capsys):
    assert run(project, "derive", "harmonic", "--show") == 0
    out = capsys.readouterr().out
    assert "harmonic: Harmonic test oscillator (order 1, oscillator)" in out
    assert "FREQUENCY_CORRECTION = 3*a**2/8" in out
    assert "Eq(x(t), a*cos(" in out          # --show prints the equations of each step
    assert not (project / "generated").exists()
    assert run(project, "derive", "harmonic", "logistic", "--out", str(tmp_path / "o")) == 0
    assert sorted(snapshot(tmp_path / "o")) == ["harmonic.py", "harmonic.tex", "harmonic_body.tex",
                                                "logistic.py", "logistic.tex", "logistic_body.tex"]


def test_generated_is_an_importable_package(project):
    assert run(project, "regen", "--jobs", "1") == 0
    code = "import generated.harmonic as m, generated; print(m.x(0.0, eps=0.1, a=0.5), 'harmonic' in generated.__doc__)"
    proc = subprocess.run([sys.executable, "-c", code], cwd=project, capture_output=True, text=True,
                          check=False)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["0.5", "True"]


def test_latex_writes_appendix_and_pdf(project, capsys):
    import shutil

    assert run(project, "latex", "harmonic") == 0
    assert sorted(snapshot(project / "generated")) == ["harmonic.tex", "harmonic_body.tex"]
    if shutil.which("pdflatex") is None and not os.environ.get("CI"):
        pytest.skip("pdflatex not installed")
    assert run(project, "latex", "harmonic", "--pdf") == 0
    assert (project / "out" / "harmonic" / "harmonic.pdf").stat().st_size > 1000


def test_latex_pdf_without_pdflatex(project, monkeypatch, capsys):
    monkeypatch.setattr(cli.shutil, "which", lambda name: None)
    assert run(project, "latex", "harmonic", "--pdf") == 1
    err = capsys.readouterr().err
    assert "pdflatex not found" in err and "texlive-latex-base" in err
    assert "compile generated/harmonic.tex yourself" in err and "{name}" not in err
    assert (project / "generated" / "harmonic.tex").is_file()


FAKE_ENGINE = """#!{python}
import sys
from pathlib import Path
out = Path([a.split("=", 1)[1] for a in sys.argv if a.startswith("-output-directory=")][0])
name = Path(sys.argv[-1]).stem
runs = out / "runs.txt"
n = int(runs.read_text()) + 1 if runs.exists() else 1
runs.write_text(str(n))
(out / (name + ".aux")).write_text("aux %d" % min(n, {settle}))   # changes until run {settle}
(out / (name + ".pdf")).write_text("%PDF fake")
"""


def _fake_engine(tmp_path, settle):
    exe = tmp_path / "bin" / "pdflatex"
    exe.parent.mkdir(exist_ok=True)
    exe.write_text(FAKE_ENGINE.format(python=sys.executable, settle=settle))
    exe.chmod(0o755)
    return exe


@pytest.mark.parametrize(("settle", "runs"), [(1, 2), (2, 3), (9, 4)])
def test_latex_reruns_pdflatex_until_the_aux_files_settle(project, tmp_path, monkeypatch, capsys, settle, runs):
    exe = _fake_engine(tmp_path, settle)
    monkeypatch.setattr(cli.shutil, "which", lambda name: str(exe) if name == "pdflatex" else None)
    assert run(project, "latex", "harmonic", "--pdf") == 0
    assert (project / "out" / "harmonic" / "runs.txt").read_text() == str(runs)
    out, err = capsys.readouterr()
    assert f"(pdflatex, {runs} runs)" in out
    assert ("still changed after 4 pdflatex runs" in err) == (settle > 3)


def test_latex_uses_latexmk_when_installed(project, tmp_path, monkeypatch, capsys):
    exe = _fake_engine(tmp_path, 1)
    latexmk = tmp_path / "bin" / "latexmk"
    latexmk.write_text(f"#!{sys.executable}\nimport sys\nopen(sys.argv[-1] + '.args', 'w').write(' '.join(sys.argv[1:]))\n")
    latexmk.chmod(0o755)
    monkeypatch.setattr(cli.shutil, "which", lambda name: str({"pdflatex": exe, "latexmk": latexmk}[name]))
    assert run(project, "latex", "harmonic", "--pdf") == 0
    args = (project / "generated" / "harmonic.tex.args").read_text()
    assert args.startswith("-pdf -silent -interaction=nonstopmode -halt-on-error -output-directory=")
    assert "(latexmk)" in capsys.readouterr().out


def test_check_passes_writes_figures_and_table(project, tmp_path, capsys):
    out = tmp_path / "figs"
    assert run(project, "check", "harmonic", "--out", str(out)) == 0
    text = capsys.readouterr().out
    assert "harmonic: ok (slope 1.000" in text
    assert "0.005" in text and "synthetic" in text       # the table: eps values and resolution
    assert (out / "harmonic_sweep.png").stat().st_size > 1000
    assert (out / "harmonic_traces.png").stat().st_size > 1000


def test_check_fails_with_exit_1_on_wrong_slope(project, tmp_path, capsys):
    assert run(project, "check", "harmonic", "--tmax", "99", "--eps", "0.04", "0.02", "0.01",
               "--out", str(tmp_path / "f")) == 1
    err = capsys.readouterr().err
    assert "harmonic: check failed: fitted slope" in err and "outside [0.8, 1.2]" in err


def test_check_uses_a_fresh_build_when_generated_is_stale(project, tmp_path, capsys):
    assert run(project, "regen", "--jobs", "1") == 0
    (project / "generated" / "logistic.py").write_text("raise RuntimeError('stale file imported')\n")
    capsys.readouterr()
    assert run(project, "check", "logistic", "--out", str(tmp_path / "f")) == 0
    assert "re-deriving logistic: generated/logistic.py is stale (the spec changed)" in capsys.readouterr().err
    (project / "generated" / "logistic.py").unlink()
    assert run(project, "check", "logistic", "--out", str(tmp_path / "f")) == 0
    assert "re-deriving logistic: generated/logistic.py is missing" in capsys.readouterr().err


def test_check_reuses_the_current_generated_module_without_deriving(project, tmp_path, monkeypatch, capsys):
    assert run(project, "regen", "--jobs", "1") == 0
    capsys.readouterr()

    builds, real_build = [], cli._build
    monkeypatch.setattr(cli, "_build", lambda *a, **k: builds.append(a[2]) or real_build(*a, **k))
    assert run(project, "check", "harmonic", "--out", str(tmp_path / "f")) == 0
    assert "using generated/harmonic.py (spec hash current; not re-derived)" in capsys.readouterr().err
    assert builds == []
    run(project, "check", "harmonic", "--order", "2", "--out", str(tmp_path / "f"))  # not what is generated
    assert "re-deriving harmonic: generated/harmonic.py is of order 1, not 2" in capsys.readouterr().err
    assert run(project, "check", "harmonic", "--rederive", "--out", str(tmp_path / "f")) == 0
    assert "re-deriving harmonic: --rederive" in capsys.readouterr().err
    assert builds == [["harmonic"], ["harmonic"]]


BAD_CHECK_ARGS = {
    "negative eps": (["--eps", "-0.1", "0.1"], "--eps: eps must be finite and > 0, got -0.1"),
    "zero eps": (["--eps", "0", "0.1"], "--eps: eps must be finite and > 0, got 0"),
    "nan eps": (["--eps", "nan", "0.1"], "--eps: eps must be finite and > 0, got nan"),
    "inf eps": (["--eps", "0.1", "inf"], "--eps: eps must be finite and > 0, got inf"),
    "duplicate eps": (["--eps", "0.1", "0.1"], "--eps: a slope needs at least two distinct eps values, got 0.1 0.1"),
    "one eps": (["--eps", "0.1"], "--eps: a slope needs at least two distinct eps values, got 0.1"),
    "negative tmax": (["--tmax", "-1"], "--tmax: tmax must be finite and > 0, got -1"),
    "nan tmax": (["--tmax", "nan"], "--tmax: tmax must be finite and > 0, got nan"),
    "zero order": (["--order", "0"], "--order: order must be >= 1, got 0"),
}


@pytest.mark.parametrize("kind", sorted(BAD_CHECK_ARGS))
def test_bad_check_arguments_exit_2_with_one_line(project, tmp_path, capsys, kind):
    args, message = BAD_CHECK_ARGS[kind]
    assert run(project, "check", "harmonic", *args, "--out", str(tmp_path / "f")) == 2
    err = capsys.readouterr().err
    assert err.strip().splitlines() == [f"perturb: error: {message}" + err.split(message, 1)[1].rstrip()]
    assert message in err and "internal error" not in err and not (tmp_path / "f").exists()


def test_check_warns_when_eps_is_not_small(project, tmp_path, capsys):
    assert run(project, "regen", "--jobs", "1") == 0
    capsys.readouterr()
    assert run(project, "check", "harmonic", "--eps", "0.5", "0.6", "--out", str(tmp_path / "f")) == 0
    err = capsys.readouterr().err
    assert "warning: eps = 0.5 is not small (> 0.3)" in err and "warning: eps = 0.6 is not small" in err
    assert run(project, "check", "harmonic", "--eps", "0.2", "0.1", "--out", str(tmp_path / "f")) == 0
    assert "not small" not in capsys.readouterr().err


def test_check_record_is_stored_and_stale_records_are_reported(project, tmp_path, capsys):
    from perturb import registry
    from perturb.verify import load_record

    assert run(project, "regen", "--jobs", "1") == 0
    assert run(project, "check", "harmonic", "--record", "--out", str(tmp_path / "f")) == 0
    out = capsys.readouterr().out
    assert "recorded generated/harmonic_verification.json (order 1" in out
    rec = load_record("harmonic", project)
    assert rec.sha256 == registry.sha256("harmonic", project) and rec.order == 1 and rec.ok
    assert rec.eps == (0.04, 0.02, 0.01, 0.005) and rec.errors == (0.08, 0.04, 0.02, 0.01)
    assert rec.tmax == pytest.approx(1.0)          # read off the traces: t in [0, 1/eps]
    text = (project / "generated" / "harmonic_verification.json").read_bytes()
    assert run(project, "check", "harmonic", "--record", "--out", str(tmp_path / "f")) == 0
    assert (project / "generated" / "harmonic_verification.json").read_bytes() == text   # rerun: same bytes
    capsys.readouterr()
    assert run(project, "regen", "--check") == 1          # the appendix does not show the new record yet
    assert "stale: generated/harmonic_body.tex" in capsys.readouterr().out
    assert run(project, "regen", "--jobs", "1") == 0
    assert run(project, "regen", "--check") == 0
    assert "stale record" not in capsys.readouterr().out
    assert run(project, "list") == 0
    listing = capsys.readouterr().out
    assert "verification record" in listing and "slope 1.000 ok" in listing
    # the spec changes: the record is reported as stale, and the exit code stays that of the files
    spec = project / "derivations" / "harmonic.py"
    spec.write_text(spec.read_text() + "# edited\n")
    assert run(project, "regen", "--jobs", "1") == 0
    assert "stale record: generated/harmonic_verification.json (spec changed); run `perturb check harmonic --record`" \
        in capsys.readouterr().out
    assert run(project, "regen", "--check") == 0
    out = capsys.readouterr().out
    assert "stale record: generated/harmonic_verification.json (spec changed)" in out
    assert "generated/ is current" in out
    assert run(project, "list") == 0
    assert "stale: spec changed" in capsys.readouterr().out
    # a record of a derivation that no longer exists
    (project / "generated" / "ghost_verification.json").write_bytes(text)
    assert run(project, "regen", "--check") == 0
    assert "stale record: generated/ghost_verification.json (no derivation 'ghost'); delete it" in capsys.readouterr().out


def test_sweep_with_map_point(project, tmp_path, capsys):
    assert run(project, "regen", "--jobs", "1") == 0
    out = tmp_path / "map"
    assert run(project, "sweep", "logistic", "--grid", "r0=0.1:0.5:3", "--grid", "omega=1:2:2", "--eps", "0.01",
               "--scheduler", "serial", "--out", str(out)) == 0
    text = capsys.readouterr().out
    assert "6 points" in text and "growth" in text
    data = np.load(out / "logistic_map.npz")
    np.testing.assert_allclose(data["growth"], 2 * np.linspace(0.1, 0.5, 3)[:, None] * np.ones((3, 2)))
    np.testing.assert_allclose(data["error"], 0.01 * np.ones((3, 1)) * np.array([1.0, 2.0]))
    assert (out / "logistic_map_growth.png").stat().st_size > 1000


def test_sweep_falls_back_to_sample(project, tmp_path, capsys):
    assert run(project, "regen", "--jobs", "1") == 0
    out = tmp_path / "map"
    assert run(project, "sweep", "harmonic", "--grid", "beta=0:1:2", "--eps", "0.02",
               "--scheduler", "serial", "--out", str(out)) == 0
    data = np.load(out / "harmonic_map.npz")
    np.testing.assert_allclose(data["error"], [0.04, 0.04])     # the fixture's sample: error = 2 eps


def test_sweep_bad_grid_exits_2(project, capsys):
    assert run(project, "sweep", "harmonic", "--grid", "alpha=oops", "--eps", "0.01") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot read grid spec 'alpha=oops'" in err[0]


@pytest.mark.parametrize(("args", "message"), [
    (["--grid", "zz=0:1:3", "--eps", "0.01"], "--grid: harmonic has no parameter 'zz' -> grid one of: a, beta"),
    (["--grid", "a=0:1:3", "--eps", "-0.01"],
     "--eps: eps must be finite and > 0, got -0.01 -> the small parameter, e.g. --eps 0.01"),
    (["--grid", "a=0:1:3", "--eps", "nan"], "--eps: eps must be finite and > 0, got nan -> the small parameter, e.g. --eps 0.01"),
    (["--grid", "a=0:1:3", "--eps", "0.01", "--workers", "0"], "--workers: workers must be >= 1, got 0 -> e.g. --workers 2"),
])
def test_sweep_bad_arguments_exit_2_with_one_line(project, tmp_path, capsys, args, message):
    assert run(project, "regen", "--jobs", "1") == 0
    capsys.readouterr()
    assert run(project, "sweep", "harmonic", *args, "--scheduler", "serial", "--out", str(tmp_path / "m")) == 2
    assert capsys.readouterr().err.strip().splitlines() == [f"perturb: error: {message}"]
    assert not (tmp_path / "m").exists()


def test_sweep_refuses_a_stale_generated_module(project, tmp_path, capsys):
    assert run(project, "sweep", "harmonic", "--grid", "a=0:1:3", "--eps", "0.01", "--scheduler", "serial") == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        ("perturb: error: sweep: generated/harmonic.py is missing -> run `perturb regen harmonic` first "
         "(the map evaluates the generated module)")]


def test_sweep_on_a_local_dask_cluster(project, tmp_path, capsys):
    pytest.importorskip("distributed") if not os.environ.get("CI") else None
    assert run(project, "regen", "--jobs", "1") == 0
    out = tmp_path / "map"
    assert run(project, "sweep", "logistic", "--grid", "r0=0.1:0.3:3", "--eps", "0.01", "--workers", "1",
               "--out", str(out)) == 0
    np.testing.assert_allclose(np.load(out / "logistic_map.npz")["growth"], [0.2, 0.4, 0.6])


def test_readme_quick_start_matches_ci_and_the_example_is_the_real_spec():
    root = Path(__file__).resolve().parent.parent
    readme = (root / "README.md").read_text()
    blocks = readme.split("```bash\n")
    assert len(blocks) == 2, "exactly one bash block (the Quick start)"
    commands = blocks[1].split("```", 1)[0].strip().splitlines()
    assert len(commands) == 2
    ci = (root / ".ci" / "run").read_text().strip().splitlines()
    assert ci[-1] == commands[1]
    example = readme.split("```python\n", 1)[1].split("```", 1)[0]
    assert example.strip() in (root / "derivations" / "duffing.py").read_text()


def test_check_record_refuses_when_the_spec_changes_during_the_check(project, tmp_path, monkeypatch, capsys):
    from perturb import verify

    real_check, spec = verify.check, project / "derivations" / "harmonic.py"

    def edit_then_check(*args, **kwargs):
        spec.write_text(spec.read_text() + "# edited meanwhile\n")
        return real_check(*args, **kwargs)

    monkeypatch.setattr(verify, "check", edit_then_check)
    assert run(project, "check", "harmonic", "--record", "--out", str(tmp_path / "f")) == 1
    assert "derivations/harmonic.py changed while it was being checked: no record stored" in capsys.readouterr().err
    assert verify.load_record("harmonic", project) is None


@pytest.mark.parametrize("source", ["TITLE = 't'\nORDER = 2\n", "NAME, TITLE, ORDER = 'n', 't', 2\n",
                                    "ORDER: int = 2\nTITLE: str = 't'\n"])
def test_module_facts_read_every_layout_of_the_constants(tmp_path, source):
    (tmp_path / "m.py").write_text(source + "def x(t):\n    return t\n")
    assert cli._module_facts(tmp_path / "m.py") == {"TITLE": "t", "ORDER": 2, "functions": ["x"]}


def test_the_appendix_reads_the_record_of_the_project_given_by_root(project, tmp_path, monkeypatch, capsys):
    assert run(project, "regen", "--jobs", "1") == 0
    assert run(project, "check", "harmonic", "--record", "--out", str(tmp_path / "f")) == 0
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)                  # not inside the project: only --root names it
    assert run(project, "regen", "--jobs", "2") == 0
    body = (project / "generated" / "harmonic_body.tex").read_text()
    assert "No current verification record" not in body and "perturb check harmonic --record" in body
    assert "No current verification record" in (project / "generated" / "logistic_body.tex").read_text()
    assert run(project, "regen", "--check") == 0
