"""Pole placement against the Riccati (DLQR, unit weights) gain on the paper's discrete models.

The paper found MATLAB's `place` gave gains of order 1000 and huge ΔΘ; this prints, for each model,
the largest gain entry and the first control change ΔΘ = −G Z_1 from Θ = 0 for
- the Riccati gain (rotortrim.dlqr, Q = I, R = I),
- rotortrim.place (Ackermann after a cyclic pre-feedback) and
- scipy.signal.place_poles (Kautsky–Nichols–Van Dooren, the robust method MATLAB's place uses),
all placing or reaching poles inside the unit circle.

    python tools/place_vs_riccati.py
"""

import warnings

import numpy as np
import rotortrim
import scipy.signal as ss


def rows():
    out = []
    for name in ("flap", "flap-lag-torsion"):
        m = rotortrim.models.get(name)
        n = m.n_states
        J = rotortrim.jacobian(m, np.zeros(n), np.zeros(m.n_controls))
        A, B = rotortrim.discrete_model(J, n)
        lqr = rotortrim.dlqr(A, B)
        poles = np.linspace(0.05, 0.45, A.shape[0])
        gains = {"riccati": lqr.G, "place (Ackermann)": rotortrim.place(A, B, poles)}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            gains["scipy place_poles (KNV)"] = ss.place_poles(A, B, poles).gain_matrix
        x1, g = rotortrim.period_map(m, np.zeros(n), np.zeros(m.n_controls))
        Z1 = np.concatenate([x1, g - m.targets])
        for label, G in gains.items():
            rho = np.max(np.abs(np.linalg.eigvals(A - B @ G)))
            out.append((name, label, np.abs(G).max(), np.degrees(np.abs(G @ Z1).max()), rho))
    return out


if __name__ == "__main__":
    print(f"{'model':<18} {'design':<26} {'max|G|':>10} {'max|ΔΘ_1| (deg)':>16} {'ρ(A−BG)':>9}")
    for r in rows():
        print(f"{r[0]:<18} {r[1]:<26} {r[2]:>10.3g} {r[3]:>16.3g} {r[4]:>9.3f}")
