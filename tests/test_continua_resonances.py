"""Other resonances of the harmonic cable (issue 11): what the engine derives about the residue classes
outside the closed sub-chain (solved on the whole line: tests/test_continua_2pi.py)."""

from perturb.amplitude.solutions import LineChain


def test_3pi_low_modes_continue_the_stencil_as_a_bi_infinite_chain():
    from derivations import vertical_string_harmonic as h
    from derivations import vertical_string_harmonic_3pi as h3
    assert h3.problem.ordering == h.resonance(3)    # the shipped 3 pi spec is the harmonic cable at 3 pi
    sol = h3.problem.analyse(1).solution             # the session's analysis (tests/conftest.py)
    assert isinstance(sol, LineChain) and sol.step == 3
    assert "bi-infinite" in sol.describe() and "A_(-n) = -conj(A_n)" in sol.describe()
    assert sol.chain.defects == ()   # at 3 pi the low modes are exactly the continued stencil
