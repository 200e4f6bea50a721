"""Gaussian mixture regression: the conditional of a joint mixture over ``[inputs, x]`` given the
inputs (time alone for the reach library, a motion's current state for the window predictor)."""

import numpy as np


def gmr(weights, means, covariances, inputs, cov_mode="calinon"):
    """Mean ``(n, D-d)`` and covariance ``(n, D-d, D-d)`` of ``x`` given ``inputs`` (n, d), or (n,)
    for ``d = 1``, for a mixture whose first ``d`` dimensions are the inputs.

    ``cov_mode="calinon"`` weighs the components' conditional covariances by the squared
    responsibilities (Calinon's form, as the CoMOTO authors); ``"mixture"`` is the exact
    covariance of the conditional mixture.
    """
    inputs = np.asarray(inputs, dtype=float)
    inputs = inputs[:, None] if inputs.ndim == 1 else inputs
    d = inputs.shape[1]
    mi, mx = means[:, :d], means[:, d:]
    sii, sxi, sxx = covariances[:, :d, :d], covariances[:, d:, :d], covariances[:, d:, d:]
    diff = inputs[:, None, :] - mi[None]  # (n, K, d)
    solved = np.linalg.solve(sii[None], diff[..., None])[..., 0]  # sii^-1 (input - mean), (n, K, d)
    log_det = np.linalg.slogdet(sii)[1]
    log_beta = np.log(weights) - 0.5 * (d * np.log(2 * np.pi) + log_det + np.einsum("nkd,nkd->nk", diff, solved))
    # numpy's ufunc reduction, not scipy.special.logsumexp: the same values, and scipy's
    # array-API dispatch took 0.1 ms per call, most of a prediction's time with it.
    beta = np.exp(log_beta - np.logaddexp.reduce(log_beta, axis=1, keepdims=True))  # (n, K)
    component_means = mx[None] + np.einsum("kad,nkd->nka", sxi, solved)  # (n, K, D-d)
    component_covariances = sxx - sxi @ np.linalg.solve(sii, np.swapaxes(sxi, 1, 2))  # (K, D-d, D-d)
    mean = np.einsum("nk,nka->na", beta, component_means)
    if cov_mode == "calinon":
        covariance = np.einsum("nk,kab->nab", beta**2, component_covariances)
    elif cov_mode == "mixture":
        second = component_covariances[None] + np.einsum("nka,nkb->nkab", component_means, component_means)
        covariance = np.einsum("nk,nkab->nab", beta, second) - np.einsum("na,nb->nab", mean, mean)
    else:
        raise ValueError(f"cov_mode: expected 'calinon' or 'mixture', got {cov_mode!r}")
    return mean, covariance
