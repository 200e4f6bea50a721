"""The numpy reference gradients (used by the SciPy benchmark) against central differences."""

import numpy as np

import numpy_reference as ref


def central(f, x, h=1e-6):
    g = np.zeros_like(x)
    for i in np.ndindex(x.shape):
        plus, minus = x.copy(), x.copy()
        plus[i] += h
        minus[i] -= h
        g[i] = (f(plus) - f(minus)) / (2 * h)
    return g


def test_reference_gradients(rng):
    t = 6
    points = rng.uniform(-0.5, 0.5, (t, 7, 3))
    ee = rng.uniform(-0.5, 0.5, (t, 3))
    q = rng.uniform(-1, 1, (t, 7))
    means = rng.uniform(0.2, 1.0, (t, 11, 3))
    a = rng.normal(scale=0.1, size=(t, 11, 3, 3))
    covariances = a @ np.swapaxes(a, -1, -2) + 1e-2 * np.eye(3)
    target, goal, others = np.array([0.5, 0.2, 0.1]), ee[-1].copy(), np.array([[0.3, -0.2, 0.1]])
    pairs = [
        (lambda p: ref.distance(p, means, covariances), ref.distance_grad(points, means, covariances), points),
        (lambda e: ref.visibility(e, means[:, 5], covariances[:, 5], target), ref.visibility_grad(ee, means[:, 5], covariances[:, 5], target), ee),
        (lambda e: ref.legibility_dragan(e, goal, others), ref.legibility_dragan_grad(ee, goal, others), ee),
        (lambda e: ref.nominal(e, ee[::-1]), ref.nominal_grad(ee, ee[::-1]), ee),
        (ref.smoothness, ref.smoothness_grad(q), q),
    ]
    for f, analytic, x in pairs:
        np.testing.assert_allclose(analytic, central(f, x), rtol=1e-6, atol=1e-6 * max(1.0, abs(f(x))))


def test_numpy_kinematics_match_the_core_and_their_differences(rng):
    """The SciPy benchmark's vectorized kinematics, from the URDF alone: the same points as the
    core's FK, Jacobians equal to the core's and to central differences."""
    from pathlib import Path

    import comoto
    from numpy_kinematics import Chain

    robot = comoto.Robot.iiwa14()
    chain = Chain.from_urdf(Path(comoto.__file__).parent / "data" / "iiwa14.urdf", robot.tip_link)
    body = robot.cost_points() + [(robot.tip_link, np.array([0.01, -0.02, 0.03]))]
    q = rng.uniform(robot.lower_limits, robot.upper_limits, (5, robot.dof))
    points, jacobians = chain.points(q, body), chain.jacobians(q, body)
    for t in range(len(q)):
        for p, (link, offset) in enumerate(body):
            pose = robot.fk(q[t], link)
            np.testing.assert_allclose(points[t, p], pose[:3, :3] @ offset + pose[:3, 3], atol=1e-12)
            np.testing.assert_allclose(jacobians[t, p], robot.jacobian(q[t], link, offset)[:3], atol=1e-12)
    for p in range(len(body)):
        numeric = np.stack([central(lambda x: chain.points(x[None], body)[0, p, a], q[0]) for a in range(3)])
        np.testing.assert_allclose(jacobians[0, p], numeric, atol=1e-8)
