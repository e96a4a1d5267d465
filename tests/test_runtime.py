"""The evaluator runtime (perturb/runtime) as ordinary Python: checks, collocation, shipping, export."""

from __future__ import annotations

import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from perturb.codegen.runtime import export, runtime_files, runtime_sources, runtime_stamp
from perturb.runtime import checks, collocation, spectral

ROOT = Path(__file__).resolve().parents[1]


def _module(**kw):
    return checks.Module("demo", {"a": "amplitude", "mu": "damping"}, "1/eps", validity_time=lambda eps: 1 / eps,
                         **kw)


def test_inputs_returns_checked_values_and_shape():
    eps, params, args, shape = _module().inputs("f", 0.1, {"a": [1, 2], "mu": 0.5}, {}, {"t": np.zeros((3, 1))})
    assert eps == 0.1 and params[0].dtype == float and params[0].shape == (2,)
    assert args[0].shape == (3, 1) and shape == (3, 2)


def test_keywords_and_required_named():
    m = _module()
    with pytest.raises(TypeError, match=r"f\(\) got unknown parameter\(s\) b; allowed: eps, a, mu"):
        m.inputs("f", 0.1, {"a": 1.0}, {"b": 2})
    with pytest.raises(TypeError, match=r"missing required parameter\(s\): a \(amplitude\)"):
        m.inputs("f", 0.1, {"a": checks.REQUIRED}, {})


@pytest.mark.parametrize(("value", "error", "match"), [
    (np.nan, ValueError, "eps must be finite"), (np.inf, ValueError, "eps must be finite"),
    ("0.1", TypeError, "eps must be a real number"), (0.1j, TypeError, "eps must be real"),
    (0.0, ValueError, "eps must be > 0"), (-1, ValueError, "eps must be > 0"),
    ([0.1, 0.2], ValueError, "eps must be a scalar"),
])
def test_eps_refused_by_name(value, error, match):
    with pytest.raises(error, match=match):
        checks.eps_value("f", value)


def test_eps_float32_is_the_decimal_typed_and_large_eps_warns():
    assert checks.eps_value("f", np.float32(0.1)) == 0.1
    assert checks.eps_value("f", np.float16(0.25)) == 0.25
    with pytest.warns(checks.ValidityWarning, match="not small"):
        checks.eps_value("f", 0.5)


def test_eps_float32_in_a_zero_dimensional_array_is_read_as_typed():
    # numpy.asarray(np.float32(0.1)) or a reduction result: the same value, the same reading
    assert checks.eps_value("f", np.array(0.1, dtype=np.float32)) == 0.1
    assert checks.eps_value("f", np.float32([0.1, 0.2]).min()) == 0.1
    assert checks.eps_value("f", np.array(0.02, dtype=np.float16)) == float(np.format_float_positional(
        np.float16(0.02), unique=True))


def test_conditions_refuse_or_warn_with_the_measure():
    cond = (checks.Condition(("eps", "a"), lambda eps, a: eps * a**2 > 0.3, "eps*a**2 = {value} is not small",
                             False, lambda eps, a: eps * a**2),
            checks.Condition(("mu",), lambda mu: mu <= 0, "mu must be > 0", True))
    m = _module(conditions=cond)
    with pytest.warns(checks.ValidityWarning, match=r"f\(\): eps\*a\*\*2 = 1000 is not small"):
        m.inputs("f", 0.1, {"a": [1.0, 100.0], "mu": 1.0}, {})
    with pytest.raises(ValueError, match=r"f\(\): mu must be > 0"):
        m.inputs("f", 0.1, {"a": 1.0, "mu": [1.0, -1.0]}, {})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m.inputs("f", 0.1, {"a": 1.0, "mu": 1.0}, {})
        m.inputs("g", 0.1, {"mu": 1.0}, {})        # a function without a: that condition does not apply


def test_checked_decorator_and_validity_function():
    m = checks.Module("demo", {"a": "amplitude"}, "2/eps", defaults={"a": 1.0})
    validity_time = m.validity_function(lambda eps, a: 2 * a / eps)
    assert validity_time(eps=0.1) == 20.0 and validity_time(eps=0.1, a=2) == 40.0
    with pytest.raises(ValueError, match="validity_time\\(\\): eps must be > 0"):
        validity_time(eps=0)

    @m.checked("f", time="t", free=("y",))
    def f(t, y, *, eps, a=1.0, **other):
        return t, y, eps, a

    t, y, eps, a = f([0, 1], 3, eps=np.float32(0.1), a=2)
    assert t.dtype == float and y.dtype == float and eps == 0.1 and a.dtype == float
    assert f.__wrapped__(1, 2, eps=3) == (1, 2, 3, 1.0)
    with pytest.warns(checks.ValidityWarning, match=r"t in \[0, 30\] leaves .* 2/eps = 20"):
        f([0.0, 30.0], 1.0, eps=0.1)
    with pytest.raises(TypeError, match=r"f\(\): missing a required argument: 'eps'"):
        f(1.0, 2.0)
    with pytest.raises(TypeError, match=r"f\(\) got unknown parameter\(s\) b"):
        f(1.0, 2.0, eps=0.1, b=1)


def test_time_warns_only_past_validity():
    m = _module()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m.inputs("f", 0.1, {}, {}, {"t": [0.0, 10.0]}, time="t")
    with pytest.warns(checks.ValidityWarning, match=r"f\(\): t in \[0, 11\] leaves .* 1/eps = 10"):
        m.inputs("f", 0.1, {}, {}, {"t": [0.0, 11.0]}, time="t")
    with pytest.warns(checks.ValidityWarning, match=r"tau in \[0, 2\] leaves .* eps\*\(1/eps\) = 1"):
        m.inputs("f", 0.1, {}, {}, {"tau": [0.0, 2.0]}, slow="tau")


def test_collocation_matches_closed_forms():
    tau = np.linspace(0, 6, 50).reshape(5, 10)
    got = collocation.solve(lambda s, y: y * (1 - y), [0.1], tau)       # logistic
    exact = 0.1 * np.exp(tau) / (1 - 0.1 + 0.1 * np.exp(tau))
    assert got.shape == (1, 5, 10) and np.max(np.abs(got[0] - exact)) < 1e-13
    rot = collocation.solve(lambda s, y: np.stack([-y[1], y[0]]), [1.0, 0.0], [0.0, 30.0])
    np.testing.assert_allclose(rot[:, 1], [np.cos(30.0), np.sin(30.0)], atol=1e-12)
    with pytest.raises(ValueError, match="tau must be finite and >= 0"):
        collocation.solve(lambda s, y: y, [1.0], [-1.0])


def test_linear_flow_is_exp_tau_m_at_and_off_the_transition():
    from scipy.linalg import expm

    for M in ([[0.1, 1.0], [-2.0, 0.3]], [[0.5, 1.0], [1.0, 0.2]], [[0.0, 1.0], [0.0, 0.0]]):
        tau = np.array([0.0, 0.7, 3.0])
        got = collocation.linear_flow(M, [0.3, -0.4], tau)
        ref = np.stack([expm(np.array(M) * s) @ [0.3, -0.4] for s in tau], axis=1)
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-14)


def test_barycentric_is_exact_at_nodes_and_interpolates():
    x, _, _, w = collocation.nodes()
    W = spectral.barycentric(np.concatenate([x[:3], [0.123]]), x, w)
    np.testing.assert_array_equal(W[:3], np.eye(len(x))[:3])
    assert abs(W[3] @ np.cos(x) - np.cos(0.123)) < 1e-14


def test_runtime_is_numpy_only_and_shipped_verbatim():
    import ast

    allowed = {"numpy"} | set(sys.stdlib_module_names)   # numpy and the standard library only
    for name, data in runtime_sources().items():
        for node in ast.walk(ast.parse(data)):
            if isinstance(node, ast.Import):
                assert {a.name.split(".")[0] for a in node.names} <= allowed, (name, ast.dump(node))
            elif isinstance(node, ast.ImportFrom):
                assert node.level == 1 or node.module.split(".")[0] in allowed, (name, node.module)
        assert runtime_files()[f"_runtime/{name}"] == (ROOT / "perturb" / "runtime" / name).read_bytes()
    init = runtime_files()["_runtime/__init__.py"].decode()
    assert runtime_stamp() in init and init.startswith("# generated by perturb")


def test_export_is_self_contained(tmp_path):
    src = (ROOT / "generated" / "duffing_forced.py").read_text()
    (tmp_path / "forced.py").write_text(export(src))
    code = ("import sys; sys.modules['scipy'] = None; sys.modules['sympy'] = None; sys.modules['perturb'] = None\n"
            f"sys.path.insert(0, {str(tmp_path)!r}); import forced, numpy\n"
            "print(forced.x(numpy.array([0.0, 5.0]), eps=0.1).shape, forced.ValidityWarning.__module__)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    shape, origin = out.stdout.split(") ")
    assert shape == "(2," and origin.strip().startswith("_perturb_runtime_")


def test_perturb_export_writes_one_importable_file(tmp_path):
    out = tmp_path / "duffing_alone.py"
    run = subprocess.run([sys.executable, "-m", "perturb.cli", "export", "duffing", "-o", str(out)], cwd=ROOT,
                         capture_output=True, text=True, check=False)
    assert run.returncode == 0, run.stderr
    code = ("import sys; sys.modules['perturb'] = None; sys.modules['sympy'] = None\n"
            f"sys.path.insert(0, {str(tmp_path)!r}); import duffing_alone as m, numpy\n"
            "print(float(m.x(numpy.array([1.0]), eps=0.1)[0]))")
    got = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False, cwd=tmp_path)
    assert got.returncode == 0, got.stderr
    from generated import duffing

    assert float(got.stdout) == float(duffing.x(np.array([1.0]), eps=0.1)[0])


def test_rotate_and_a_rotating_frame_flow():
    # dA/dtau = i w A - A + f e^{i w tau} (damped, forced): in the frame B = A e^{-i w tau} it settles
    w, fo = 0.7, 0.3
    tau = np.array([0.0, 1.0, 5e3])

    def frame(s, y):   # y = (P, Q), B = P + i Q: dB/dtau = -B + f
        return np.stack(np.broadcast_arrays(-y[0] + fo, -y[1] + 0 * s))

    Y = collocation.solve(frame, [1.0, 0.0], tau)
    pq = collocation.rotate(Y, (w,), tau)
    B = fo + (1 - fo) * np.exp(-tau)
    np.testing.assert_allclose(pq[0] + 1j * pq[1], B * np.exp(1j * w * tau), rtol=1e-12, atol=1e-13)
