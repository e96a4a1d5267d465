"""The docstring parts the runtime assembles for every generated module (perturb/runtime/checks.py):
the module's paragraphs of functions and parameters (Module.module_doc) and a function's numpydoc
Parameters section (Module.documented), each from the module's own PARAMETERS and DEFAULTS."""

import inspect

from perturb.runtime.checks import REQUIRED, Module


def _module(conditions=()):
    return Module("demo", {"mu": "mass ratio, eps*mu", "gamma": "tension amplitude"}, "1/eps", conditions,
                  {"gamma": 0.0})


def test_module_doc_appends_derivation_functions_and_parameters():
    doc = _module().module_doc("Title.\n\nSummary.\n", ("amplitudes", "u"), "perturb 9.9 from derivations/demo.py",
                               2)
    head, derived, params = doc.split("\n\n")[0], doc.split("\n\n")[2], doc.split("\n\n")[3]
    assert head == "Title."
    flat = " ".join(derived.split())
    assert flat.startswith("Derived by perturb 9.9 from derivations/demo.py (multiple timescales, order 2; "
                           "every step in generated/demo.tex). Functions: amplitudes, u, validity_time")
    assert "valid for t in [0, 1/eps]." in flat and "(`perturb export demo`: one file)" in flat
    assert " ".join(params.split()) == "Parameters: mu = mass ratio, eps*mu; gamma = tension amplitude (default 0.0)."
    assert max(len(line) for line in doc.splitlines()) <= 100
    assert "in the parameter domain (VALIDITY_CONDITIONS)" in _module(conditions=(object(),)).module_doc(
        "T.", (), "x", 1)
    assert _module().module_doc(None, (), "x", 1) is None          # python -OO: no docstrings


def test_documented_writes_the_parameters_section_from_the_signature():
    M = _module()

    @M.documented("tau", "eps", "PARAMETERS", "a, b", "modes : None or an int K", returns="Returns an array.")
    def amplitudes(tau, *, eps, mu=REQUIRED, gamma=0.0, a, b, modes=None, **other):
        r"""Slow amplitudes.

        A_k(0) = a_k/2
        """

    lines = inspect.cleandoc(amplitudes.__doc__).splitlines()
    assert lines == ["Slow amplitudes.", "", "A_k(0) = a_k/2", "", "Parameters", "----------",
                     "tau : array_like, slow time eps*t", "eps : float, the small parameter",
                     "mu : mass ratio, eps*mu", "gamma : tension amplitude (default 0.0)",
                     "a, b : 1-D sequences of finite sine coefficients of u(x, 0) and u_t(x, 0) on the initial domain",
                     "modes : None or an int K", "", "Returns an array."]
    assert amplitudes.__name__ == "amplitudes" and not hasattr(amplitudes, "__wrapped__")   # not wrapped


def test_a_generated_string_module_documents_every_parameter():
    import generated.vertical_string_damped as m

    for fn in (m.amplitudes, m.u):
        for name, meaning in m.PARAMETERS.items():
            assert f"{name} : {meaning}" in fn.__doc__, (fn.__name__, name)
    assert all(f"{name} = " in m.__doc__ for name in m.PARAMETERS)
    assert f"order {m.ORDER};" in " ".join(m.__doc__.split())
