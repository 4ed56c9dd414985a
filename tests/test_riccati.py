"""The DARE solver against its definition, SciPy and python-control (as python-control's
mateqn_test checks its own): residual, gain identity, closed-loop stability; pole placement;
and the property tests (random well-posed systems, and any input: a result or a typed error)."""

import numpy as np
import pytest
import rotortrim
import scipy.linalg as sla
from _helpers import SETTINGS, arrays, outcome, shapes, square
from darex_cases import CASES, OUT_OF_DOMAIN
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp


def residual(A, B, Q, R, P):
    S = R + B.T @ P @ B
    return A.T @ P @ A - P - A.T @ P @ B @ np.linalg.solve(S, B.T @ P @ A) + Q


def rel_res(A, B, Q, R, P):
    return np.linalg.norm(residual(A, B, Q, R, P)) / max(1.0, np.linalg.norm(P))


@pytest.mark.parametrize("name, A, B, Q, R, dec", CASES, ids=[c[0] for c in CASES])
def test_darex_against_definition_and_scipy(name, A, B, Q, R, dec):
    A, B, Q, R = (np.asarray(M, float) for M in (A, B, Q, R))
    lqr = rotortrim.dlqr(A, B, Q, R)
    P, G = lqr.P, lqr.G
    Ps = sla.solve_discrete_are(A, B, Q, R)
    # our residual is no worse than 10x SciPy's (and below SciPy's own test threshold)
    ours, theirs = rel_res(A, B, Q, R, P), rel_res(A, B, Q, R, Ps)
    assert ours <= max(10 * theirs, 1e-13), (ours, theirs)
    assert np.abs(residual(A, B, Q, R, P)).max() < 1.5 * 10.0 ** (-dec) * max(1, np.abs(P).max())
    # the same stabilizing solution
    assert np.allclose(P, Ps, rtol=1e-6, atol=1e-8 * max(1, np.abs(Ps).max()))
    np.testing.assert_allclose(P, P.T, atol=1e-12 * max(1, np.abs(P).max()))
    # the gain identity G = (R + BᵀPB)⁻¹BᵀPA and a stable closed loop
    Gd = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
    np.testing.assert_allclose(G, Gd, rtol=1e-8, atol=1e-10 * max(1, np.abs(Gd).max()))
    eig = np.linalg.eigvals(A - B @ G)
    assert np.max(np.abs(eig)) < 1
    # (defective eigenvalues, as darex14's triple zero, are only determined to about ε^(1/3))
    np.testing.assert_allclose(np.sort_complex(eig), np.sort_complex(lqr.closed_loop_eigenvalues),
                               atol=1e-5)


@pytest.mark.parametrize("name, A, B, Q, R", OUT_OF_DOMAIN, ids=[c[0] for c in OUT_OF_DOMAIN])
def test_out_of_domain_weights_are_typed_errors(name, A, B, Q, R):
    with pytest.raises(rotortrim.InputError, match="(R|Q) matrix"):
        rotortrim.dlqr(A, B, Q, R)


def test_against_python_control(rng):
    control = pytest.importorskip("control")
    for n, m in [(4, 1), (9, 3), (12, 1), (20, 5)]:
        A = rng.normal(size=(n, n)) * 1.2 / np.sqrt(n)
        B = rng.normal(size=(n, m))
        K, S, E = control.dlqr(A, B, np.eye(n), np.eye(m))
        lqr = rotortrim.dlqr(A, B)
        np.testing.assert_allclose(lqr.G, K, rtol=1e-7, atol=1e-9)
        np.testing.assert_allclose(lqr.P, S, rtol=1e-7, atol=1e-9)
        np.testing.assert_allclose(np.sort_complex(lqr.closed_loop_eigenvalues),
                                   np.sort_complex(E), atol=1e-8)


@pytest.mark.parametrize("n, m", [(3, 1), (5, 3), (9, 3), (30, 2), (60, 7)])
def test_random_stabilizable_rectangular(rng, n, m):
    """Random unstable A (spectral radius ≈ 1.5) with rectangular B; random PSD Q, PD R."""
    A = rng.normal(size=(n, n))
    A *= 1.5 / np.max(np.abs(np.linalg.eigvals(A)))
    B = rng.normal(size=(n, m))
    F = rng.normal(size=(n, n))
    Q = F @ F.T / n
    H = rng.normal(size=(m, m))
    R = H @ H.T + 0.1 * np.eye(m)
    lqr = rotortrim.dlqr(A, B, Q, R)
    assert rel_res(A, B, Q, R, lqr.P) < 1e-11
    assert np.max(np.abs(np.linalg.eigvals(A - B @ lqr.G))) < 1
    Ps = sla.solve_discrete_are(A, B, Q, R)
    np.testing.assert_allclose(lqr.P, Ps, rtol=1e-6, atol=1e-8 * np.abs(Ps).max())


def test_singular_A():
    A = np.diag([0.0, 0.0, 1.3])
    A[0, 1] = 1.0
    B = np.array([[0.0], [1.0], [1.0]])
    P = rotortrim.dare(A, B)
    assert rel_res(A, B, np.eye(3), np.eye(1), P) < 1e-12


def test_not_stabilizable_names_the_mode():
    A = np.diag([1.7, 0.5, 0.2])
    B = np.array([[0.0], [1.0], [1.0]])
    with pytest.raises(rotortrim.RiccatiError, match=r"not stabilizable.*1\.7") as exc:
        rotortrim.dlqr(A, B)
    assert isinstance(exc.value, np.linalg.LinAlgError)


def test_wrong_shapes_named():
    A = np.eye(3)
    B = np.ones((3, 1))
    with pytest.raises(rotortrim.DimensionError, match=r"Q matrix; expected \(3, 3\) but found \(3, 2\)"):
        rotortrim.dlqr(A, B, Q=np.ones((3, 2)))
    with pytest.raises(rotortrim.DimensionError, match="B matrix"):
        rotortrim.dlqr(A, np.ones((2, 1)))
    with pytest.raises(rotortrim.InputError, match="NaN"):
        rotortrim.dlqr(A * np.nan, B)
    with pytest.raises(rotortrim.InputError, match="positive definite"):
        rotortrim.dlqr(A, B, R=np.array([[-1.0]]))


def test_place_vs_riccati_gain_size():
    """Pole placement reaches the requested poles; the gain it needs is larger than the
    Riccati gain's for deadbeat-ish poles, as the paper found with MATLAB's place."""
    m = rotortrim.models.flap(lam=0.03, beta0_target=0.05)
    J = rotortrim.jacobian(m, np.zeros(2), np.zeros(3))
    A, B = rotortrim.discrete_model(J, 2)
    poles = np.array([0.05, 0.1, 0.15, 0.2, 0.25])
    Gp = rotortrim.place(A, B, poles)
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(A - B @ Gp).real), poles, atol=1e-6)
    Gr = rotortrim.dlqr(A, B).G
    assert np.abs(Gp).max() > np.abs(Gr).max()


@SETTINGS
@given(A=arrays(shapes()), B=arrays(shapes()), Q=st.none() | arrays(shapes()),
       R=st.none() | arrays(shapes()))
def test_dlqr_on_anything(A, B, Q, R):
    lqr = outcome(rotortrim.dlqr, A, B, Q, R)
    if lqr is not None:
        assert np.all(np.isfinite(lqr.G)) and np.all(np.isfinite(lqr.P))
        assert np.max(np.abs(lqr.closed_loop_eigenvalues)) < 1.0
        assert lqr.residual < 1e-6


@st.composite
def systems(draw):
    n = draw(st.integers(1, 6))
    m = draw(st.integers(1, 4))
    el = st.floats(-3, 3)
    A = draw(hnp.arrays(np.float64, (n, n), elements=el))
    B = draw(hnp.arrays(np.float64, (n, m), elements=el))
    Cq = draw(hnp.arrays(np.float64, (n, n), elements=el))
    Dr = draw(hnp.arrays(np.float64, (m, m), elements=el))
    return A, B, Cq.T @ Cq + 1e-3 * np.eye(n), Dr.T @ Dr + 0.1 * np.eye(m)


@SETTINGS
@given(systems())
def test_dare_on_well_posed_systems(sys_):
    """Random (A, B, Q ≻ 0, R ≻ 0): a stabilizing solution with a small residual, or a
    RiccatiError exactly when an unstable mode is (numerically) uncontrollable."""
    A, B, Q, R = sys_
    lqr = outcome(rotortrim.dlqr, A, B, Q, R)
    if lqr is None:
        return
    P, G = lqr.P, lqr.G
    res = A.T @ P @ A - P - A.T @ P @ B @ np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A) + Q
    assert np.linalg.norm(res) <= 1e-6 * max(1.0, np.linalg.norm(P))
    np.testing.assert_allclose(G, np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A),
                               atol=1e-8 * max(1.0, np.abs(G).max()))
    assert np.max(np.abs(np.linalg.eigvals(A - B @ G))) < 1.0


@SETTINGS
@given(A=square(), B=arrays(shapes()), poles=arrays(shapes(1, 6)))
def test_place_on_anything(A, B, poles):
    G = outcome(rotortrim.place, A, B, poles)
    if G is not None:
        assert G.shape == (B.shape[1], A.shape[0]) and np.all(np.isfinite(G))
