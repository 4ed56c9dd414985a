#!/usr/bin/env python3
"""Derive the `flap-lag-torsion` model: rigid, centrally hinged blade with flap, lag and pitch.

The blade is a rigid body hinged at the shaft axis (hinge sequence lag -> flap -> feathering),
restrained by springs K_beta, K_zeta at the hinge and by the control-system spring K_theta
between its pitch theta and the pilot's input theta_b = theta0 + theta_s sin(psi) +
theta_c cos(psi). Its centre of mass and its aerodynamic centre (quarter chord) lie on the
feathering axis; its principal axes there are the feathering axis (J_theta), the chord
(J_beta) and the normal to the chord (J_zeta). Quasi-steady strip theory with lift slope a,
profile drag c_d, the thin-airfoil pitch-rate term (angle of attack at the 3/4 chord, moment
-pi rho b^3 U omega about the quarter chord), uniform inflow lambda, no reversed flow, no stall.

Everything is nondimensional: lengths by R, time by psi = Omega t (()' = d/dpsi), moments by
J_beta Omega^2. Ordering scheme (bookkeeping parameter epsilon):

    beta, zeta, theta, their rates, theta_b, lambda = O(eps);   c_d/a = O(eps^2);
    mu, b, gamma, P, omega_zeta, omega_theta, J_zeta, J_theta = O(1).

The flap and pitch equations are kept to O(eps^2), the lag equation to O(eps^3): the in-plane
loads (drag, lift tilted by the inflow angle) are one order smaller than the lift, so the lag
equation needs one more order for its leading damping terms (profile drag c_d zeta', induced
drag lambda theta zeta', the Coriolis and flap-lag products) to appear at all.

Run as a script it prints the equations (``--equations``, the default), the first-order right-hand
side (``--rhs``) or Rust code for it (``--rust``). Imported, it offers :func:`equations`,
:func:`first_order_rhs`, :func:`constraint_integrands` and the symbol tuples ``STATES``,
``CONTROLS``, ``PARAMS`` and ``PSI`` for lambdifying.
"""

from __future__ import annotations

import argparse
from functools import cache
from pathlib import Path

import sympy as sp

# --------------------------------------------------------------------------- symbols
PSI = sp.Symbol("psi", real=True)
R = sp.Symbol("r", positive=True)  # radial station r/R
EPS = sp.Symbol("epsilon", positive=True)  # ordering parameter

beta, zeta, theta = sp.symbols("beta zeta theta", real=True)
beta_dot, zeta_dot, theta_dot = sp.symbols("beta_dot zeta_dot theta_dot", real=True)
beta_ddot, zeta_ddot, theta_ddot = sp.symbols("beta_ddot zeta_ddot theta_ddot", real=True)
theta0, theta_s, theta_c = sp.symbols("theta0 theta_s theta_c", real=True)
(b, cd_over_a, dpl, P, gamma, mu, omega_zeta, omega_theta, J_zeta, J_theta, lam) = sp.symbols(
    "b cd_over_a dpl P gamma mu omega_zeta omega_theta J_zeta J_theta lam", real=True
)

#: State vector, in the order of the Rust model (rates are d/dpsi).
STATES = (beta, beta_dot, zeta, zeta_dot, theta, theta_dot)
#: Controls (rad).
CONTROLS = (theta0, theta_s, theta_c)
#: Parameters that enter the right-hand side (lam is the inflow ratio actually used).
PARAMS = (b, cd_over_a, dpl, P, gamma, mu, omega_zeta, omega_theta, J_zeta, J_theta, lam)

Q = (beta, zeta, theta)
QD = (beta_dot, zeta_dot, theta_dot)
QDD = (beta_ddot, zeta_ddot, theta_ddot)
#: Order in eps to which each equation (flap, lag, pitch) is kept.
ORDER = (2, 3, 2)
NMAX = 4  # order of the truncated kinetic energy (one above the highest equation order)

theta_b = theta0 + theta_s * sp.sin(PSI) + theta_c * sp.cos(PSI)


# --------------------------------------------------------------------------- helpers
def _trunc(expr, n):
    """Expand ``expr`` (a polynomial in EPS) and drop powers of EPS above n."""
    e = sp.expand(expr)
    return sp.Add(*[e.coeff(EPS, k) * EPS**k for k in range(n + 1)])


def _tvec(v, n):
    return sp.Matrix([_trunc(c, n) for c in v])


def _sin(x, n):
    """Taylor polynomial of sin(eps x) through eps^n."""
    return sum(
        (-1) ** k * (EPS * x) ** (2 * k + 1) / sp.factorial(2 * k + 1) for k in range((n + 1) // 2)
    )


def _cos(x, n):
    """Taylor polynomial of cos(eps x) through eps^n."""
    return sum((-1) ** k * (EPS * x) ** (2 * k) / sp.factorial(2 * k) for k in range(n // 2 + 1))


def _ddpsi(e):
    """Total derivative d/dpsi along the motion (q' = QD, q'' = QDD)."""
    return sum(e.diff(Q[n]) * QD[n] + e.diff(QD[n]) * QDD[n] for n in range(3)) + e.diff(PSI)


# --------------------------------------------------------------------------- kinematics
@cache
def kinematics():
    """Frames, angular velocity and section velocities, as polynomials in EPS (scaled states).

    Rotating hub frame (i radial at azimuth psi, j in the direction of rotation, k up the shaft);
    lag frame: rotation -zeta about k (zeta > 0 lags, i.e. moves against the rotation);
    flap frame: rotation -beta about the lagged j (beta > 0 flaps up); blade frame: rotation
    +theta about the feathering axis (theta > 0 nose up). Returns a dict.
    """
    n = NMAX
    i, j, k = sp.Matrix([1, 0, 0]), sp.Matrix([0, 1, 0]), sp.Matrix([0, 0, 1])
    cz, sz = _cos(zeta, n), _sin(zeta, n)
    cb, sb = _cos(beta, n), _sin(beta, n)
    ct, st = _cos(theta, n), _sin(theta, n)
    ex1, ey1 = cz * i - sz * j, sz * i + cz * j  # lag frame
    ex2, ey2, ez2 = _tvec(cb * ex1 + sb * k, n), ey1, _tvec(-sb * ex1 + cb * k, n)  # flap frame
    exb, eyb, ezb = ex2, _tvec(ct * ey2 + st * ez2, n), _tvec(-st * ey2 + ct * ez2, n)  # blade
    e = EPS
    # absolute angular velocity / Omega: shaft, lag rate, flap rate, pitch rate
    omega = (1 - e * zeta_dot) * k - e * beta_dot * ey1 + e * theta_dot * ex2
    # air velocity relative to the hub / (Omega R), in the rotating frame: free stream mu from
    # the front (the blade at psi = 0 points aft), inflow lambda down through the disk
    v_air = sp.Matrix([mu * sp.cos(PSI), -mu * sp.sin(PSI), -e * lam])
    v_point = omega.cross(R * ex2)  # velocity of the feathering-axis point at radius r
    w = v_air - v_point  # air relative to the section
    U_T = _trunc(-w.dot(ey2), 3)  # tangential, towards the leading edge
    U_P = _trunc(-w.dot(ez2), 3)  # perpendicular, down through the blade
    omega_x = _trunc(omega.dot(ex2), 3)  # section rotation rate about the feathering axis
    return {
        "ex2": ex2,
        "ey2": ey2,
        "ez2": ez2,
        "exb": exb,
        "eyb": eyb,
        "ezb": ezb,
        "omega": omega,
        "v_point": v_point,
        "U_T": U_T,
        "U_P": U_P,
        "omega_x": omega_x,
    }


# --------------------------------------------------------------------------- equations
@cache
def equations():
    """Lagrange's equations E_q = 0 (q = beta, zeta, theta), split into their parts.

    Returns a dict with, for each q (lists in the order beta, zeta, theta), the inertial part
    ``inertia`` = d/dpsi(dT/dq') - dT/dq, the structural part ``structure`` (springs, damper),
    the aerodynamic generalized force ``Q_aero`` (spanwise integral done), and ``E`` =
    inertia + structure - Q_aero, all with EPS set to 1 and truncated to ORDER. Also the
    section loads ``f_z``, ``f_x``, ``m`` (per unit span, by (1/2) rho a c (Omega R)^2 and
    (1/2) rho a c (Omega R)^2 R), the velocities and the blade-element thrust integrand.
    """
    kin = kinematics()
    om = kin["omega"]
    w1, w2, w3 = (_trunc(om.dot(e), NMAX) for e in (kin["exb"], kin["eyb"], kin["ezb"]))
    # kinetic energy / (J_beta Omega^2), principal inertias (J_theta, 1, J_zeta)
    T = _trunc(
        sp.Rational(1, 2)
        * (
            J_theta * _trunc(w1**2, NMAX + 1)
            + _trunc(w2**2, NMAX + 1)
            + J_zeta * _trunc(w3**2, NMAX + 1)
        ),
        NMAX + 1,
    )
    # potential: springs; K_beta/(Omega^2 J_beta) = P - 1 (the centrifugal stiffness of the
    # thin-plate blade supplies the 1), K_zeta/(Omega^2 J_beta) = omega_zeta^2,
    # K_theta/(Omega^2 J_beta) = J_theta omega_theta^2
    structure = [
        (P - 1) * beta,
        omega_zeta**2 * zeta + 2 * dpl * omega_zeta * zeta_dot,
        J_theta * omega_theta**2 * (theta - theta_b),
    ]
    inertia = []
    for n in range(3):
        e = (_ddpsi(T.diff(QD[n])) - T.diff(Q[n])) / EPS  # states scaled by EPS
        inertia.append(_trunc(e, ORDER[n]))

    # quasi-steady section loads, exact through the orders kept (see the module docstring):
    # lift with the 3/4-chord angle of attack theta - U_P/U_T + b omega_x/U_T, drag c_d
    U_T, U_P, om_x = kin["U_T"], kin["U_P"], kin["omega_x"]
    e = EPS
    f_z = _trunc(U_T**2 * e * theta - U_P * U_T + b * om_x * U_T, 2)  # normal to the blade, up
    f_x = _trunc(U_P * U_T * e * theta - U_P**2 + b * om_x * U_P + e**2 * cd_over_a * U_T**2, 3)
    m = _trunc(-(b**2) / 2 * U_T * om_x, 2)  # thin-airfoil moment about the quarter chord
    # generalized forces by partial velocities: force f_z e_z'' - f_x e_y'' at the feathering
    # axis, moment m e_x''; (gamma/2) int_0^1 (...) dr
    Q_aero = []
    for n in range(3):
        dv = kin["v_point"].diff(QD[n]) / e
        dw = om.diff(QD[n]) / e
        pz = _trunc(kin["ez2"].dot(dv), 3)
        py = _trunc(kin["ey2"].dot(dv), 3)
        pm = _trunc(kin["ex2"].dot(dw), 3)
        integrand = _trunc(f_z * pz - f_x * py + m * pm, ORDER[n])
        Q_aero.append(gamma / 2 * sp.integrate(integrand, (R, 0, 1)))
    # blade-element thrust coefficient over solidity and lift slope: vertical force
    # f_z cos(beta) (the drag-direction force has no vertical component), (1/2) int_0^1 dr
    cb = _cos(beta, 2)
    ct_sa = sp.integrate(_trunc(f_z * cb, 2), (R, 0, 1)) / 2

    one = {EPS: 1}
    inertia = [sp.expand(x.subs(one)) for x in inertia]
    structure = [sp.expand(x) for x in structure]
    Q_aero = [sp.expand(x.subs(one)) for x in Q_aero]
    E = [sp.expand(inertia[n] + structure[n] - Q_aero[n]) for n in range(3)]
    return {
        "T": T.subs(one),
        "inertia": inertia,
        "structure": structure,
        "Q_aero": Q_aero,
        "E": E,
        "f_z": f_z.subs(one),
        "f_x": f_x.subs(one),
        "m": m.subs(one),
        "U_T": U_T.subs(one),
        "U_P": U_P.subs(one),
        "omega_x": om_x.subs(one),
        "CT_over_sigma_a": sp.expand(ct_sa.subs(one)),
    }


@cache
def accelerations():
    """(beta'', zeta'', theta'') solved from E = 0 consistently with the ordering.

    The mass matrix is M0 + M1 + M2 + ... (M0 = diag(1, J_zeta, J_theta)); with the
    accelerations expanded as a1 + a2 + a3 (orders eps, eps^2, eps^3),
    a_k = -M0^{-1} (h_k + sum_{m>=1} M_m a_{k-m}), flap and pitch through a2, lag through a3.
    """
    E = equations()["E"]
    # re-insert the ordering parameter: every state, rate, acceleration, control and lambda is
    # O(eps), c_d/a is O(eps^2)
    scale = {x: EPS * x for x in Q + QD + QDD + CONTROLS + (lam,)}
    scale[cd_over_a] = EPS**2 * cd_over_a
    Es = [sp.expand(x.xreplace(scale)) for x in E]
    kmax = max(ORDER)
    # coefficient of eps^k in E_n: sum_j Mk[n][j] * qdd_j  (Mk = M_{k-1}) + h_k
    Mparts = {}
    h = {}
    for n in range(3):
        for k in range(1, ORDER[n] + 1):
            ck = Es[n].coeff(EPS, k)
            rest = ck
            for jj in range(3):
                Mparts[(k - 1, n, jj)] = ck.coeff(QDD[jj])
                rest = rest - ck.coeff(QDD[jj]) * QDD[jj]
            h[(k, n)] = sp.expand(rest)
    M0 = [Mparts[(0, n, n)] for n in range(3)]
    for n in range(3):
        for jj in range(3):
            if jj != n:
                assert Mparts[(0, n, jj)] == 0, "M0 is not diagonal"
    a = {}
    for k in range(1, kmax + 1):
        for n in range(3):
            if k > ORDER[n]:
                continue
            s = h[(k, n)]
            for mm in range(1, k):
                for jj in range(3):
                    c = Mparts.get((mm, n, jj), 0)
                    if c != 0:
                        s += c * a[(k - mm, jj)]
            a[(k, n)] = sp.expand(-s / M0[n])
    acc = [sp.expand(sum(a[(k, n)] for k in range(1, ORDER[n] + 1))) for n in range(3)]
    return tuple(acc)


def first_order_rhs():
    """x' = f(x, psi, Theta) for x = (beta, beta', zeta, zeta', theta, theta') (d/dpsi).

    Returns a list of six SymPy expressions in ``STATES``, ``CONTROLS``, ``PSI`` and ``PARAMS``.
    """
    bdd, zdd, tdd = accelerations()
    return [beta_dot, bdd, zeta_dot, zdd, theta_dot, tdd]


def constraint_integrands(variant: str = "coning"):
    """Constraint integrands G(x, psi, Theta) (their period means are the constraints).

    ``"coning"``: (beta, 2 beta cos psi, 2 beta sin psi) -> (beta0, beta1c, beta1s);
    ``"thrust"``: (blade-element C_T/(sigma a), 2 beta cos psi, 2 beta sin psi).
    """
    tilts = [2 * beta * sp.cos(PSI), 2 * beta * sp.sin(PSI)]
    if variant == "coning":
        return [beta] + tilts
    if variant == "thrust":
        return [equations()["CT_over_sigma_a"]] + tilts
    raise ValueError(f"unknown variant {variant!r}; expected 'coning' or 'thrust'")


# --------------------------------------------------------------------------- printing
_TRIG = {sp.sin(PSI): sp.Symbol("s"), sp.cos(PSI): sp.Symbol("c")}


def _collect_terms(expr, gens):
    """Group expr as sum over monomials in gens of (coefficient); returns list of (mono, coef)."""
    poly = sp.Poly(sp.expand(expr), *gens)
    out = []
    for monom, coef in sorted(poly.terms(), key=lambda t: (sum(t[0]), t[0]), reverse=False):
        mono = sp.Mul(*[g**p for g, p in zip(gens, monom)])
        out.append((mono, sp.factor_terms(sp.simplify(sp.expand(coef)))))
    return out


def format_equations() -> str:
    """The equations of motion, term by term, for the documentation."""
    eq = equations()
    gens = list(QDD) + list(Q) + list(QD) + list(CONTROLS) + [lam]
    lines = []
    names = ["flap (beta)", "lag (zeta)", "pitch (theta)"]
    for n in range(3):
        lines.append(f"## {names[n]} equation, kept to O(eps^{ORDER[n]})")
        lines.append("inertia + structure:")
        for mono, coef in _collect_terms(eq["inertia"][n] + eq["structure"][n], gens):
            lines.append(f"    + ({coef}) * {mono}")
        lines.append("= aerodynamic generalized force Q:")
        for mono, coef in _collect_terms(eq["Q_aero"][n], gens):
            lines.append(f"    + ({sp.trigsimp(coef)}) * {mono}")
        lines.append("")
    lines.append("## blade-element C_T/(sigma a) integrand")
    for mono, coef in _collect_terms(eq["CT_over_sigma_a"], gens):
        lines.append(f"    + ({coef}) * {mono}")
    return "\n".join(lines)


_PRETTY = {
    beta: "β",
    beta_dot: "β'",
    beta_ddot: "β''",
    zeta: "ζ",
    zeta_dot: "ζ'",
    zeta_ddot: "ζ''",
    theta: "θ",
    theta_dot: "θ'",
    theta_ddot: "θ''",
    theta0: "θ0",
    theta_s: "θs",
    theta_c: "θc",
    b: "b",
    cd_over_a: "cda",
    dpl: "dpl",
    P: "P",
    gamma: "γ",
    mu: "μ",
    omega_zeta: "ωζ",
    omega_theta: "ωθ",
    J_zeta: "Jζ",
    J_theta: "Jθ",
    lam: "λ",
    PSI: "ψ",
}


def _pretty(e) -> str:
    """A compact plain-text rendering with Greek names (cda = c_d/a, s = sinψ, c = cosψ)."""
    e = sp.expand(sp.expand_trig(e)).xreplace(_TRIG)
    names = {k: sp.Symbol(v) for k, v in _PRETTY.items()}
    txt = sp.sstr(sp.factor_terms(e.xreplace(names)), order="none")
    return txt.replace("**", "^").replace("*", "·")


def format_markdown() -> str:
    """The equations as Markdown code blocks: each line one monomial in the motion variables
    with its coefficient (s = sinψ, c = cosψ, cda = c_d/a)."""
    eq = equations()
    gens = list(QDD) + list(Q) + list(QD) + list(CONTROLS) + [lam]
    blocks = []
    titles = ["Flap", "Lag", "Pitch"]
    for n in range(3):
        lines = [
            f"{titles[n]} equation (kept to O(ε^{ORDER[n]})):",
            "",
            "    inertia and structure",
        ]
        for mono, coef in _collect_terms(eq["inertia"][n] + eq["structure"][n], gens):
            lines.append(f"      + [{_pretty(coef)}] {_pretty(mono)}")
        lines.append("    = aerodynamic generalized force")
        for mono, coef in _collect_terms(eq["Q_aero"][n], gens):
            lines.append(f"      + [{_pretty(coef)}] {_pretty(mono)}")
        blocks.append("\n".join(lines))
    lines = ["Blade-element C_T/(σa) integrand:", ""]
    for mono, coef in _collect_terms(eq["CT_over_sigma_a"], gens):
        lines.append(f"      + [{_pretty(coef)}] {_pretty(mono)}")
    blocks.append("\n".join(lines))
    return "\n\n".join(blocks)


# Rust names for the symbols (snake case; P is a keyword-free but non-snake name)
_RUST_NAMES = {P: "p", J_zeta: "j_zeta", J_theta: "j_theta"}


def _rust_expr(e) -> str:
    """Rust source for a polynomial expression in symbols (f64 arithmetic)."""
    if e.is_Symbol:
        return _RUST_NAMES.get(e, str(e))
    if e.is_Integer:
        return f"{int(e)}.0"
    if e.is_Rational:
        return f"({int(e.p)}.0 / {int(e.q)}.0)"
    if e.is_Add:
        terms = [_rust_expr(a) for a in e.as_ordered_terms()]
        s = terms[0]
        for t in terms[1:]:
            s += f" - {t[1:]}" if t.startswith("-") else f" + {t}"
        return s
    if e.is_Mul:
        c, rest = e.as_coeff_Mul()
        factors = []
        for f in sp.Mul.make_args(rest):
            sf = _rust_expr(f)
            factors.append(f"({sf})" if f.is_Add else sf)
        body = " * ".join(factors)
        if c == 1:
            return body
        if c == -1:
            return "-" + body
        if c < 0:
            return "-" + _rust_expr(-c) + " * " + body
        return _rust_expr(c) + " * " + body
    if e.is_Pow and e.exp.is_Integer:
        base = _rust_expr(e.base)
        base = f"({base})" if not e.base.is_Symbol else base
        if e.exp > 0:
            return f"{base}.powi({int(e.exp)})"
        return f"{base}.powi({int(e.exp)})"
    raise ValueError(f"cannot print {e!r} as Rust")


RUST_BEGIN = (
    "// ---- BEGIN GENERATED {name}: tools/derive_flap_lag_torsion.py --write-rust; do not edit ----"
)
RUST_END = "// ---- END GENERATED {name} ----"

_PARAM_RUST = [_RUST_NAMES.get(x, str(x)) for x in PARAMS]


def _rust_block(name, exprs, targets, prefix):
    """A Rust block: parameter bindings, common subexpressions, then ``target = expr;``."""
    exprs = [sp.expand(e.xreplace(_TRIG)) for e in exprs]
    repl, red = sp.cse(exprs, symbols=sp.numbered_symbols(prefix), optimizations="basic")
    free = set().union(*[e.free_symbols for e in exprs])
    used = [n for x, n in zip(PARAMS, _PARAM_RUST) if x in free]
    out = [RUST_BEGIN.format(name=name)]
    out.append("let Coeffs { " + ", ".join(used) + ", .. } = self.k;")
    for sym, val in repl:
        out.extend(_wrap(f"let {sym} = {_rust_expr(val)};"))
    for tgt, val in zip(targets, red):
        out.extend(_wrap(f"{tgt} = {_rust_expr(val)};"))
    out.append(RUST_END.format(name=name))
    return out


def _wrap(line, width=110):
    """Break a long Rust statement before top-level ' + ' / ' - ' (continuations indented)."""
    if len(line) <= width:
        return [line]
    pieces, depth, start = [], 0, 0
    for pos, ch in enumerate(line):
        depth += ch == "("
        depth -= ch == ")"
        if depth == 0 and line.startswith((" + ", " - "), pos) and pos > start:
            pieces.append(line[start:pos])
            start = pos + 1
    pieces.append(line[start:])
    lines, cur = [], pieces[0]
    for piece in pieces[1:]:
        if len(cur) + 1 + len(piece) > width:
            lines.append(cur)
            cur = "    " + piece
        else:
            cur += " " + piece
    lines.append(cur)
    return lines


def rust_code():
    """Rust statements for the model: the accelerations and the thrust integrand.

    The rhs block expects in scope ``s``, ``c`` (sin psi, cos psi), the states and controls under
    their SymPy names and ``self.k`` (a ``Coeffs`` with the parameters, ``p`` for P); it writes
    ``dx[1]``, ``dx[3]``, ``dx[5]`` (the rates ``dx[0,2,4]`` are the states themselves). The
    thrust block assigns ``ct_over_sigma_a``.
    """
    bdd, zdd, tdd = accelerations()
    rhs = _rust_block("rhs", [bdd, zdd, tdd], ["dx[1]", "dx[3]", "dx[5]"], "t")
    ct = _rust_block("thrust", [constraint_integrands("thrust")[0]], ["let ct_over_sigma_a"], "u")
    return "\n".join(rhs) + "\n\n" + "\n".join(ct)


def write_rust(path):
    """Replace the generated blocks in the Rust model file ``path`` (keeping their indentation)."""
    text = Path(path).read_text()
    blocks = rust_code().split("\n\n")
    for name, block in zip(("rhs", "thrust"), blocks):
        begin, end = RUST_BEGIN.format(name=name), RUST_END.format(name=name)
        i, j = text.index(begin), text.index(end) + len(end)
        indent = text[text.rindex("\n", 0, i) + 1 : i]
        lines = block.split("\n")
        text = text[:i] + ("\n" + indent).join(lines) + text[j:]
    Path(path).write_text(text)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--equations", action="store_true", help="print the equations of motion (default)"
    )
    ap.add_argument("--markdown", action="store_true", help="print the equations for the docs")
    ap.add_argument("--rhs", action="store_true", help="print the first-order right-hand side")
    ap.add_argument("--rust", action="store_true", help="print Rust code for the right-hand side")
    ap.add_argument("--loads", action="store_true", help="print the section velocities and loads")
    ap.add_argument(
        "--write-rust", metavar="PATH", help="refresh the generated blocks of the Rust model file"
    )
    args = ap.parse_args(argv)
    if args.loads:
        eq = equations()
        for key in ("U_T", "U_P", "omega_x", "f_z", "f_x", "m"):
            print(f"{key} = {eq[key]}")
    if args.rhs:
        for name, e in zip(
            ["beta", "beta_dot", "zeta", "zeta_dot", "theta", "theta_dot"], first_order_rhs()
        ):
            print(f"d({name})/dpsi = {e}\n")
    if args.rust:
        print(rust_code())
    if args.write_rust:
        write_rust(args.write_rust)
    if args.markdown:
        print(format_markdown())
    if args.equations or not (
        args.rhs or args.rust or args.loads or args.write_rust or args.markdown
    ):
        print(format_equations())


if __name__ == "__main__":
    main()
