"""Other resonances of the harmonic cable (issue 11): what the engine derives about the residue classes
outside the closed sub-chain (not yet solved: no evaluator ships for Omega = 2 pi, 3 pi)."""

import pytest

from perturb.amplitude import SubChain
from perturb.compiler import compile


def test_3pi_low_modes_continue_the_stencil_as_a_bi_infinite_chain():
    from derivations import vertical_string_harmonic as h
    spec = h.problem.with_ordering(ordering=h.resonance(3), variants=())
    sol = compile(spec, 1, stop_after="solve")["solution"]
    assert isinstance(sol, SubChain) and sol.step == 3
    assert "bi-infinite chain" in sol.unsolved and "A_(-n) = -conj(A_n)" in sol.unsolved
    # and it is refused as an evaluator, by name
    with pytest.raises(Exception, match="not solved"):
        raise sol.refuse("an evaluator of u")
