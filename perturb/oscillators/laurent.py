"""Laurent polynomials in fast exponentials, and their real form.

A right-hand side of an order equation is a finite sum  R = sum_k c_k e^{i k T0}: the *fast frequency*
k is an exact SymPy number or a linear form in frequency symbols (omega_1, Omega, ...), the coefficient
c_k a polynomial in the complex amplitudes A_j, conj(A_j) (independent symbols), the parameters, and
explicit slow phases exp(I*sigma*T1).  Such a sum is stored as a dict {k: c_k}; products expand each
pair of terms once.  Conjugation swaps A_j <-> conj(A_j) and I -> -I (parameters are real).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import sympy as sp

Laurent = dict  # {fast frequency (sympy Expr): coefficient (sympy Expr)}


def _linear_term(t: sp.Expr) -> bool:
    """A number, a symbol or a number times a symbol (a term of an expanded linear form)."""
    return t.is_Number or t.is_Symbol or (t.is_Mul and len(t.args) == 2 and t.args[0].is_Number
                                          and t.args[1].is_Symbol)


def canon(key: sp.Expr) -> sp.Expr:
    """Canonical form of a fast frequency (an expanded linear form; one already in that form, a sum of
    numbers times symbols, is returned as it is: Add collects like terms)."""
    key = sp.sympify(key)
    if key.is_Number or all(_linear_term(t) for t in sp.Add.make_args(key)):
        return key
    return sp.expand(key)


def _trig_of_expanded(f: sp.Expr) -> bool:
    """sin or cos of an expanded sum of monomials (as expand would leave it)."""
    return isinstance(f, (sp.sin, sp.cos)) and all(_is_monomial(t) and not isinstance(t, (sp.sin, sp.cos))
                                                   for t in sp.Add.make_args(f.args[0]))


def _is_monomial(term: sp.Expr) -> bool:
    """A product of numbers, symbols, powers of symbols, exponentials and sin/cos of expanded sums (no
    sum inside otherwise)."""
    if term.is_Atom:
        return True
    if term.is_Pow:
        return term.base.is_Atom and term.exp.is_Integer
    if term.is_Mul:
        return all(f.is_Atom or (f.is_Pow and f.base.is_Atom and f.exp.is_Integer) or isinstance(f, sp.exp)
                   or _trig_of_expanded(f) for f in term.args)
    return isinstance(term, sp.exp) or _trig_of_expanded(term)


def expanded(expr: sp.Expr) -> sp.Expr:
    """``expr`` as a sum of monomials: returned as it is when it already is one (a structural check, much
    cheaper than ``sp.expand`` of an expanded sum), otherwise ``sp.expand(expr)``."""
    if all(_is_monomial(t) for t in sp.Add.make_args(expr)):
        return expr
    return sp.expand(expr)


def _strict_monomial(term: sp.Expr) -> bool:
    """A monomial (:func:`_is_monomial`) that ``sp.expand`` leaves as it is: exponentials only of monomials
    (expand expands the argument and splits exp(a + b) into exp(a) exp(b)).  The product of two such monomials is one again (Mul combines
    powers of equal bases and numbers only), so sums of them multiply term by term."""
    return _is_monomial(term) and not any(isinstance(f, sp.exp) and (f.args[0].is_Add or not _is_monomial(f.args[0])
                                                                  or f.args[0].has(sp.exp))
                                          for f in sp.Mul.make_args(term))


def _strict_sum(expr: sp.Expr) -> bool:
    return all(_strict_monomial(t) for t in sp.Add.make_args(expr))


def product(left: sp.Expr, right: sp.Expr) -> sp.Expr:
    """``sp.expand(left*right)``: term by term (:func:`distribute`) when both are sums of monomials that
    expand leaves as they are, otherwise by ``sp.expand``."""
    left, right = sp.sympify(left), sp.sympify(right)
    if _strict_sum(left) and _strict_sum(right):
        return distribute(left, right)
    return sp.expand(left * right)


def minor(p: sp.Expr, q: sp.Expr, u: sp.Expr, v: sp.Expr) -> sp.Expr:
    """``sp.expand(p*q - u*v)`` (a 2 x 2 determinant, Cramer's rule): term by term (:func:`product`) when all
    four are sums of monomials that expand leaves as they are, otherwise by ``sp.expand``."""
    if all(_strict_sum(sp.sympify(x)) for x in (p, q, u, v)):
        return sp.Add(product(p, q), product(-1, product(u, v)))
    return sp.expand(p * q - u * v)


_INFINITE = (sp.S.Infinity, sp.S.NegativeInfinity, sp.S.ComplexInfinity, sp.S.NaN)


def power(base: sp.Expr, e) -> sp.Expr:
    """``base**e`` for a rational exponent; a power of a sum with symbols is built unevaluated.

    SymPy leaves such a power as it is (``Add._eval_power`` simplifies only sums of numbers and sums
    with an infinite term), but to find that out it asks whether each term of a two-term sum is
    infinite, a cascade of assumption queries that cost more than the rest of a stability analysis.
    The result is the same expression (``tests/test_oscillators_fast_algebra.py`` checks it against
    ``base**e``)."""
    base, e = sp.sympify(base), sp.sympify(e)
    if base.is_Add and e.is_Rational and e != 0 and e != 1 and not base.is_number \
            and not base.has(*_INFINITE):
        return sp.Pow(base, e, evaluate=False)
    return base**e


def powsimp(expr: sp.Expr) -> sp.Expr:
    """``sp.powsimp(expr)``, skipped when it cannot change ``expr``: a product free of exponentials and of
    ``I``, every exponent rational, no sum and no power of a product among its factors, and no two factors
    with the same non-integer exponent up to sign.

    Mul already combines equal bases (``x**a*x**b``), numbers under roots (``sqrt(2)*sqrt(3)``) and leaves
    integer powers of different bases apart; what powsimp adds is ``exp(a)*exp(b) = exp(a + b)``,
    ``x**y*z**y = (x*z)**y`` for a symbolic ``y``, ``sqrt(2)*sqrt(k + 1) = sqrt(2*k + 2)`` (a non-integer
    exponent shared by two factors), ``x*y*(x*y)**(1/2) = (x*y)**(3/2)`` (a power of a product with its
    factors), ``I*sqrt(k + 1) = sqrt(-k - 1)``, and, rebuilding the product and the sums in it, a
    coefficient distributed into a sum (``(a + b)/3`` becomes ``a/3 + b/3``, ``-(x + 1)`` becomes
    ``-x - 1``).  Each of those goes to ``sp.powsimp``, and so does a product with equal bases or a product
    inside it (an unevaluated one).  (``tests/test_oscillators_fast_algebra.py`` compares the result with ``sp.powsimp``,
    as trees, on products of every shape the parameter-domain conditions build and on a random sample of
    others.)"""
    expr = sp.sympify(expr)
    if expr.has(sp.exp, sp.I) or any(not p.exp.is_Rational for p in expr.atoms(sp.Pow)):
        return sp.powsimp(expr)
    shared: set = set()
    bases: set = set()
    for f in sp.Mul.make_args(expr):
        if f.is_Add or f.is_Mul:          # powsimp rebuilds sums, distributing coefficients into them (and
            return sp.powsimp(expr)       # flattens a product left unevaluated inside this one)
        base = f.as_base_exp()[0]
        if base in bases:                 # equal bases of an unevaluated product: x**2*sqrt(x) = x**(5/2)
            return sp.powsimp(expr)
        bases.add(base)
        if f.is_Pow and f.base.is_Mul:     # (x*y)**(3/2) joins x and y: (x*y)**(5/2)
            return sp.powsimp(expr)
        if f.is_Pow and not f.exp.is_Integer:
            e = abs(f.exp)
            if e in shared:
                return sp.powsimp(expr)
            shared.add(e)
    return expr


def expand(expr: sp.Expr) -> sp.Expr:
    """``sp.expand(expr)``, skipped when ``expr`` is a sum of monomials that expand leaves as it is (a
    structural check, far cheaper than expanding an expanded sum again)."""
    expr = sp.sympify(expr)
    return expr if _strict_sum(expr) else sp.expand(expr)


def expand_xreplace(expr: sp.Expr, sub: Mapping) -> sp.Expr:
    """``sp.expand(expr.xreplace(sub))`` computed term by term, for a sum of monomials in which each key
    of ``sub`` (a symbol) occurs to the first power, at most one per term, its value a sum of monomials:
    a term c*key becomes the terms c*v of its value (the same expression: expand distributes exactly
    so).  Anything else by ``sp.expand`` of the whole."""
    keys = set(sub)
    strict: dict = {}
    out: list = []
    for term in sp.Add.make_args(expr):
        if not _strict_monomial(term):
            return sp.expand(expr.xreplace(dict(sub)))
        facs = sp.Mul.make_args(term)
        hit = [i for i, f in enumerate(facs) if f in keys]
        if not hit:
            if term.has(*keys):
                return sp.expand(expr.xreplace(dict(sub)))
            out.append(term)
            continue
        if len(hit) > 1:
            return sp.expand(expr.xreplace(dict(sub)))
        key = facs[hit[0]]
        rest = sp.Mul(*(facs[:hit[0]] + facs[hit[0] + 1:]))
        if rest.has(*keys):
            return sp.expand(expr.xreplace(dict(sub)))
        if key not in strict:
            val = sp.sympify(sub[key])
            strict[key] = sp.Add.make_args(val) if _strict_sum(val) else None
        if strict[key] is None:
            return sp.expand(expr.xreplace(dict(sub)))
        out.extend(rest * v for v in strict[key])
    return sp.Add(*out)


def distribute(left: sp.Expr, right: sp.Expr) -> sp.Expr:
    """The product of two sums of monomials, expanded term by term (Add collects like terms)."""
    left, right = sp.sympify(left), sp.sympify(right)
    return sp.Add(*[t1 * t2 for t1 in sp.Add.make_args(left) for t2 in sp.Add.make_args(right)])


def diff(expr: sp.Expr, sym: sp.Symbol) -> sp.Expr:
    """d expr / d sym of a sum of monomials, term by term: a power sym^k gives k sym^(k-1), an exponential
    exp(g) gives g' exp(g), sin(g) and cos(g) give g' cos(g) and -g' sin(g); any other factor holding
    ``sym`` falls back to ``sp.diff`` of that term."""
    out = []
    for term in sp.Add.make_args(expr):
        if not term.has(sym):
            continue
        facs = sp.Mul.make_args(term)
        hits = [i for i, f in enumerate(facs) if f.has(sym)]
        if len(hits) != 1:
            out.append(sp.diff(term, sym))
            continue
        i = hits[0]
        f = facs[i]
        rest = facs[:i] + facs[i + 1:]
        if f == sym:      # ==, not `is`: equal symbols need not be one object (SymPy's cache evicts)
            out.append(sp.Mul(*rest))
        elif f.is_Pow and f.base == sym and f.exp.is_Integer:
            out.append(sp.Mul(f.exp, sym ** (f.exp - 1), *rest))
        elif isinstance(f, sp.exp):
            out.append(distribute(_diff_arg(f.args[0], sym), term))
        elif isinstance(f, (sp.sin, sp.cos)):
            d = sp.cos(f.args[0]) if isinstance(f, sp.sin) else -sp.sin(f.args[0])
            out.append(distribute(_diff_arg(f.args[0], sym), sp.Mul(d, *rest)))
        else:
            out.append(sp.diff(term, sym))
    return sp.Add(*out)


def _diff_arg(arg: sp.Expr, sym: sp.Symbol) -> sp.Expr:
    """``expand(d arg / d sym)`` of the argument of exp/sin/cos: term by term (:func:`diff`) when ``arg`` is a
    sum of monomials in ``sym`` (a phase linear in t, a polynomial), else ``sp.diff``."""
    if all(_monomial_in(term, sym) for term in sp.Add.make_args(arg)):
        return diff(arg, sym)
    return expanded(sp.diff(arg, sym))


def _monomial_in(term: sp.Expr, sym: sp.Symbol) -> bool:
    """Whether ``term`` is a product whose only factor holding ``sym`` is ``sym`` or an integer power of it."""
    for fac in sp.Mul.make_args(term):
        if fac.has(sym) and not (fac == sym or fac.is_Pow and fac.base == sym and fac.exp.is_Integer):
            return False
    return True


def jacobian(rows, cols) -> sp.Matrix:
    """d rows_i / d cols_j of sums of monomials, term by term (:func:`diff`)."""
    return sp.Matrix([[diff(expanded(r), c) for c in cols] for r in rows])


def add_into(target: Laurent, key: sp.Expr, coeff: sp.Expr) -> None:
    """target[key] += coeff (in place), dropping coefficients that vanish."""
    if coeff == 0:
        return
    key = canon(key)
    coeff = expanded(sp.sympify(coeff))
    old = target.get(key)
    new = coeff if old is None else old + coeff      # sums of monomials: Add collects like terms
    if new == 0:
        target.pop(key, None)
    else:
        target[key] = new


def _collect(acc: dict) -> Laurent:
    """{key: [terms]} -> {key: their sum} (one Add per key, far cheaper than adding term by term, which
    re-flattens the growing sum each time), dropping keys whose sum vanishes."""
    out: Laurent = {}
    for k, terms in acc.items():
        c = expanded(sp.Add(*terms))
        if c != 0:
            out[k] = c
    return out


def add(*terms: Laurent) -> Laurent:
    """Sum of Laurent polynomials."""
    acc: dict = {}
    for term in terms:
        for k, c in term.items():
            if c != 0:
                acc.setdefault(canon(k), []).extend(sp.Add.make_args(c))
    return _collect(acc)


def scale(term: Laurent, factor: sp.Expr) -> Laurent:
    """factor * term (factor free of the fast time)."""
    out: Laurent = {}
    factor = expanded(sp.sympify(factor))
    for k, c in term.items():
        add_into(out, k, distribute(factor, c))
    return out


def mul(left: Laurent, right: Laurent) -> Laurent:
    """Product of two Laurent polynomials: e^{ikT0} e^{ilT0} = e^{i(k+l)T0}; the products of the terms
    of each coefficient pair are collected per frequency and summed once."""
    acc: dict = {}
    for k1, c1 in left.items():
        t1 = sp.Add.make_args(expanded(sp.sympify(c1)))
        for k2, c2 in right.items():
            t2 = sp.Add.make_args(expanded(sp.sympify(c2)))
            acc.setdefault(canon(k1 + k2), []).extend(a * b for a in t1 for b in t2)
    return _collect(acc)


def d0(term: Laurent) -> Laurent:
    """The fast derivative D0 = d/dT0: multiplies the coefficient of e^{ikT0} by i k."""
    return {k: distribute(expanded(sp.I * k), c) for k, c in term.items() if k != 0}


def conj_map(pairs: Iterable[tuple[sp.Symbol, sp.Symbol]]) -> dict:
    """The substitution A_j <-> conj(A_j) for the given (A_j, conj A_j) pairs."""
    swap: dict = {}
    for a, b in pairs:
        swap[a] = b
        swap[b] = a
    return swap


def conjugate(expr: sp.Expr, swap: Mapping) -> sp.Expr:
    """Complex conjugate of a coefficient: swap the amplitude symbols and I -> -I (parameters real)."""
    return expand(expr.xreplace(dict(swap)).xreplace({sp.I: -sp.I}))     # (a sum of monomials stays one)


def sorted_keys(term: Laurent) -> list:
    """Keys in a deterministic order."""
    return sorted(term, key=sp.default_sort_key)


def _phase_split(term: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """Split a product c * exp(i theta1) * exp(i theta2) ... into (c, theta)."""
    coeff, theta = sp.Integer(1), sp.Integer(0)
    for factor in sp.Mul.make_args(term):
        base, expo = factor.as_base_exp()
        if isinstance(base, sp.exp) or base is sp.E:
            arg = base.args[0] if isinstance(base, sp.exp) else sp.Integer(1)
            theta += arg * expo / sp.I
        else:
            coeff *= factor
    return coeff, sp.expand(theta)


def _re_im_monomial(c: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """(Re c, Im c) of a coefficient whose symbols are real: a product of factors free of i and at most
    one factor i directly (a factor free of i is real: the same rule as conjugation I -> -I), anything
    else by conjugation and expansion."""
    if c.is_Mul or c.is_Atom or c.is_Pow:
        facs = sp.Mul.make_args(c)
        n_i = sum(1 for f in facs if f is sp.I)
        if all(f is sp.I or f.is_Rational or (f.is_Symbol or f.is_Pow and f.base.is_Symbol)
               or not f.has(sp.I) for f in facs) and n_i <= 1:      # a factor free of i is real
            if n_i == 0:
                return c, sp.Integer(0)
            return sp.Integer(0), sp.Mul(*[f for f in facs if f is not sp.I])
    cc = c.xreplace({sp.I: -sp.I})
    return sp.expand((c + cc) / 2), sp.expand((c - cc) / (2 * sp.I))


def _sign_normal(theta: sp.Expr) -> tuple[sp.Expr, int]:
    """Return (theta', s) with theta = s*theta' and theta' having a positive leading coefficient."""
    if theta == 0:
        return theta, 1
    terms = sorted(sp.Add.make_args(theta), key=sp.default_sort_key)
    lead = terms[0].as_coeff_Mul()[0]
    return (theta, 1) if lead > 0 else (sp.expand(-theta), -1)


def real_imag(expr: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """Real and imaginary parts of sum_m c_m exp(i theta_m), theta_m and the symbols real.

    Returns (Re, Im) as sums of C_theta cos(theta) + S_theta sin(theta), grouped by phase.
    """
    groups: dict = {}
    phases: dict = {}
    for term in sp.Add.make_args(expanded(sp.sympify(expr))):
        c, theta = _phase_split(term)
        if theta not in phases:
            phases[theta] = _sign_normal(theta)
        theta, s = phases[theta]
        re_c, im_c = _re_im_monomial(c)
        g = groups.setdefault(theta, ([], [], [], []))  # Re: cos, sin ; Im: cos, sin (summed once below)
        g[0].append(re_c)
        g[1].append(-s * im_c)
        g[2].append(im_c)
        g[3].append(s * re_c)
    re_part, im_part = sp.Integer(0), sp.Integer(0)
    for theta in sorted(groups, key=sp.default_sort_key):
        g = [expanded(sp.Add(*v)) for v in groups[theta]]
        if theta == 0:
            re_part += g[0]
            im_part += g[2]
        else:
            re_part += g[0] * sp.cos(theta) + g[1] * sp.sin(theta)
            im_part += g[2] * sp.cos(theta) + g[3] * sp.sin(theta)
    return re_part, im_part


def _times(x: sp.Expr, y: sp.Expr) -> list[sp.Expr]:
    """The terms of x*y, x a sum of monomials and y one factor."""
    return [t * y for t in sp.Add.make_args(x)] if x != 0 else []


def real_part_grouped(terms: Iterable[tuple[sp.Expr, sp.Expr]]) -> sp.Expr:
    """Re sum_m c_m exp(i theta_m) from the pairs ``(c_m, theta_m)`` (as :func:`real_imag_terms`), grouped by
    phase as :func:`real_imag` groups it: sum_theta (C_theta cos theta + S_theta sin theta), phases in
    ``default_sort_key`` order (the same expression as ``real_imag(sum)[0]``)."""
    phases: dict = {}
    groups: dict = {}
    for c, theta in terms:
        if c == 0:
            continue
        if theta not in phases:
            phases[theta] = _sign_normal(theta)
        th, s = phases[theta]
        r, u = _re_im_monomial(c)
        g = groups.setdefault(th, ([], []))
        g[0].append(r)
        g[1].append(-s * u)
    out = sp.Integer(0)
    for th in sorted(groups, key=sp.default_sort_key):
        cs, sn = (expanded(sp.Add(*v)) for v in groups[th])
        out += cs if th == 0 else cs * sp.cos(th) + sn * sp.sin(th)
    return out


def real_imag_terms(terms: Iterable[tuple[sp.Expr, sp.Expr]], real: bool = True,
                    imag: bool = True) -> tuple[sp.Expr, sp.Expr]:
    """Real and imaginary parts of sum_m c_m exp(i theta_m), given as the pairs ``(c_m, theta_m)`` (c_m a
    monomial whose symbols are real, possibly with a factor i; theta_m real and expanded), as expanded
    sums of monomials times cos/sin of the sign-normalised phase: with theta = s theta', c = r + i u,
    Re = r cos theta' - s u sin theta', Im = u cos theta' + s r sin theta'.  The same expressions as
    ``expand`` of :func:`real_imag` of the sum, built term by term (no expansion of products).
    ``real``/``imag`` = False skips that part (returned as 0)."""
    phases: dict = {}
    trig: dict = {}
    re_out: list = []
    im_out: list = []
    for c, theta in terms:
        if c == 0:
            continue
        if theta not in phases:
            phases[theta] = _sign_normal(theta)
        th, s = phases[theta]
        r, u = _re_im_monomial(c)
        if th == 0:
            if real:
                re_out += _times(r, sp.Integer(1))
            if imag:
                im_out += _times(u, sp.Integer(1))
            continue
        if th not in trig:
            trig[th] = (sp.cos(th), sp.sin(th))
        cs, sn = trig[th]
        if real:
            re_out += _times(r, cs) + _times(-s * u, sn)
        if imag:
            im_out += _times(u, cs) + _times(s * r, sn)
    return sp.Add(*re_out), sp.Add(*im_out)


def expand_subs(x: sp.Expr, sub: Mapping, fix=None) -> sp.Expr:
    """``expand(fix(x.xreplace(sub)))`` for a sum of terms (coefficient) * cos/sin(phase) ..., computed per
    term: the coefficient and each phase are substituted and expanded once (phases cached), then
    distributed; the same expression as the expansion of the whole (expand does not combine trig
    factors).  ``fix``: a further substitution applied after ``sub`` (default none)."""
    fix = fix or (lambda e: e)
    phases: dict = {}
    coeffs: dict = {}
    out: list = []
    for term in sp.Add.make_args(x):
        trig, rest = [], []
        for fac in sp.Mul.make_args(term):
            (trig if isinstance(fac, (sp.sin, sp.cos)) else rest).append(fac)
        new = []
        for fac in trig:
            arg = fac.args[0]
            if arg not in phases:
                phases[arg] = expand(fix(arg.xreplace(sub)))
            new.append(fac.func(phases[arg]))
        c = sp.Mul(*rest)
        if c not in coeffs:
            coeffs[c] = expand(fix(c.xreplace(sub)))
        out.append(distribute(coeffs[c], sp.Mul(*new)) if new else coeffs[c])
    return sp.Add(*out)


def trig_phases(expr: sp.Expr, variables: Iterable[sp.Symbol]) -> list[sp.Expr]:
    """The distinct (sign-normalised) arguments of sin/cos in expr that contain any of ``variables``."""
    variables = tuple(variables)
    out = set()
    for f in expr.atoms(sp.sin, sp.cos):
        arg = sp.expand(f.args[0])
        if arg.has(*variables):
            out.add(_sign_normal(arg)[0])
    return sorted(out, key=sp.default_sort_key)
