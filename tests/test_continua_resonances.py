"""Other resonances of the harmonic cable (issue 11): what the engine derives about the residue classes
outside the closed sub-chain (solved on the whole line: tests/test_continua_2pi.py)."""

from perturb.amplitude.solutions import LineChain
from perturb.compiler import compile


def test_3pi_low_modes_continue_the_stencil_as_a_bi_infinite_chain():
    from derivations import vertical_string_harmonic as h
    spec = h.problem.with_ordering(ordering=h.resonance(3), variants=())
    sol = compile(spec, 1, stop_after="solve")["solution"]
    assert isinstance(sol, LineChain) and sol.step == 3
    assert "bi-infinite" in sol.describe() and "A_(-n) = -conj(A_n)" in sol.describe()
    assert sol.chain.defects == ()   # at 3 pi the low modes are exactly the continued stencil
