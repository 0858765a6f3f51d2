"""The best rigid motion between two labelled point sets (Kabsch, mass
weights): the scripts' copy of src/geometry/rigid_fit.rs, for measuring a
deformation from the artifacts."""
import numpy as np


def rigid_fit(a, b, m):
    """(R, c_a, c_b) minimising Σ w |b − R(a − c_a) − c_b|² with w = m / Σm."""
    w = m / m.sum()
    ca, cb = w @ a, w @ b
    u, _, vt = np.linalg.svd(((a - ca) * w[:, None]).T @ (b - cb))
    d = np.sign(np.linalg.det(vt.T @ u.T))
    return vt.T @ np.diag([1, 1, d]) @ u.T, ca, cb


def non_rigid_rms(a, b, m):
    """Rms displacement (mass-weighted) between a and b left after the best rigid motion."""
    r, ca, cb = rigid_fit(a, b, m)
    res = (b - cb) - (a - ca) @ r.T
    w = m / m.sum()
    return float(np.sqrt((w * (res ** 2).sum(1)).sum()))
