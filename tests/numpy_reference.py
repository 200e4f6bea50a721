"""Plain numpy implementations of the CoMOTO cost formulas (ALGORITHMS.md section 4), written
from the specification and independent of the core: the tests compare the core with them, and the
SciPy benchmark optimizes them. Positions come in as arrays: ``points`` (T, P, 3) robot points,
``ee`` (T, 3) end effector, ``q`` (T, dof) joints."""

import numpy as np


def distance(points, means, covariances, epsilon=1e-4):
    """sum_t sum_i sum_j 1 / (d' S^-1 d + eps), d = mu_i(t) - p_j(t)."""
    d = means[:, :, None, :] - points[:, None, :, :]  # (T, J, P, 3)
    precision = np.linalg.inv(covariances)  # (T, J, 3, 3)
    m = np.einsum("tjpa,tjab,tjpb->tjp", d, precision, d)
    return np.sum(1.0 / (m + epsilon))


def angle(a, b):
    cos = np.sum(a * b, axis=-1) / (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1))
    return np.arccos(np.clip(cos, -1.0, 1.0))


def visibility(ee, head, head_covariance, target, scale="diag_norm"):
    """sum_t angle(O - h(t), e(t) - h(t)) / sigma(t), sigma the norm of the head's variances."""
    sigma = np.linalg.norm(np.diagonal(head_covariance, axis1=1, axis2=2), axis=1) if scale == "diag_norm" else 1.0
    return np.sum(angle(target - head, ee - head) / sigma)


def legibility_dragan(ee, goal, others):
    """1 - sum_{t=1}^{T-1} f(t) P(G_R | e_t) / sum f, f = T - t, P normalized over the goals."""
    n = len(ee)
    goals = np.vstack([goal, np.reshape(others, (-1, 3))])
    start = ee[0]
    scores = np.linalg.norm(start - goals, axis=1)[None, :] - np.linalg.norm(ee[:, None, :] - goals[None], axis=2)
    p = np.exp(scores[:, 0]) / np.exp(scores).sum(axis=1)
    t = np.arange(1, n)
    f = n - t
    return 1.0 - np.sum(f * p[t]) / np.sum(f)


def legibility_comoto_code(ee, goal):
    """sum_{i=0}^{T-2} f_i P_i / sum f_i, P_i = exp(-sum_{k<i} |e_{k+1} - e_k| - |G - e_{i+1}| + |G - e_0|)."""
    n = len(ee)
    segments = np.linalg.norm(np.diff(ee, axis=0), axis=1)
    i = np.arange(n - 1)
    path = np.concatenate([[0.0], np.cumsum(segments)])[i]
    p = np.exp(-path - np.linalg.norm(goal - ee[i + 1], axis=1) + np.linalg.norm(goal - ee[0]))
    f = n - i
    return np.sum(f * p) / np.sum(f)


def nominal(ee, ee_nominal):
    """sum_t |e(t) - e_nom(t)|^2."""
    return np.sum((ee - ee_nominal) ** 2)


def smoothness(q):
    """sum_{t=1}^{T-2} |q_{t+1} - 2 q_t + q_{t-1}|^2."""
    return np.sum((q[2:] - 2 * q[1:-1] + q[:-2]) ** 2)


def joint_velocity(q):
    """sum_t |q_{t+1} - q_t|^2."""
    return np.sum(np.diff(q, axis=0) ** 2)


def path_length(ee):
    """sum_t |e(t+1) - e(t)|."""
    return np.sum(np.linalg.norm(np.diff(ee, axis=0), axis=1))


# Gradients with respect to the positions (and joints), for the SciPy reference optimizer.


def _unit(v):
    """``v`` normalized along its last axis (zero where ``v`` is zero)."""
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.divide(v, n, out=np.zeros_like(v), where=n > 0)


def distance_grad(points, means, covariances, epsilon=1e-4):
    """d distance / d points, (T, P, 3)."""
    d = means[:, :, None, :] - points[:, None, :, :]
    precision = np.linalg.inv(covariances)
    pd = np.einsum("tjab,tjpb->tjpa", precision, d)
    m = np.einsum("tjpa,tjpa->tjp", d, pd) + epsilon
    return np.sum(2.0 * pd / m[..., None] ** 2, axis=1)


def visibility_grad(ee, head, head_covariance, target, scale="diag_norm"):
    """d visibility / d ee, (T, 3)."""
    sigma = np.linalg.norm(np.diagonal(head_covariance, axis1=1, axis2=2), axis=1) if scale == "diag_norm" else np.ones(len(ee))
    u = target - head
    u = u / np.linalg.norm(u, axis=1, keepdims=True)
    v = ee - head
    length = np.linalg.norm(v, axis=1, keepdims=True)
    v = v / length
    cos = np.clip(np.sum(u * v, axis=1, keepdims=True), -1, 1)
    sin = np.sqrt(np.maximum(1 - cos**2, 1e-24))
    return -(u - v * cos) / (length * sin) / sigma[:, None]


def legibility_dragan_grad(ee, goal, others):
    """d legibility_dragan / d ee, (T, 3)."""
    n = len(ee)
    goals = np.vstack([goal, np.reshape(others, (-1, 3))])
    start = ee[0]
    to_goals = ee[:, None, :] - goals[None]  # (T, G, 3)
    de = -_unit(to_goals)  # d score / d e
    ds = _unit(start - goals)  # d score / d start
    scores = np.linalg.norm(start - goals, axis=1)[None, :] - np.linalg.norm(to_goals, axis=2)
    w = np.exp(scores - scores.max(axis=1, keepdims=True))
    w /= w.sum(axis=1, keepdims=True)  # P_G at each t
    p = w[:, 0]
    dp_de = p[:, None] * (de[:, 0] - np.einsum("tg,tga->ta", w, de))
    dp_ds = p[:, None] * (ds[None, 0] - w @ ds)
    f = np.zeros(n)
    f[1:] = (n - np.arange(1, n)) / np.sum(n - np.arange(1, n))
    grad = -f[:, None] * dp_de
    grad[0] -= np.sum(f[:, None] * dp_ds, axis=0)
    return grad


def nominal_grad(ee, ee_nominal):
    return 2 * (ee - ee_nominal)


def smoothness_grad(q):
    a = q[2:] - 2 * q[1:-1] + q[:-2]
    g = np.zeros_like(q)
    g[2:] += 2 * a
    g[1:-1] -= 4 * a
    g[:-2] += 2 * a
    return g
