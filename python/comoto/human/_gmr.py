"""Gaussian mixture regression on time: the conditional of a joint mixture over ``[tau, x]``
given ``tau``."""

import numpy as np
from scipy.special import logsumexp


def gmr(weights, means, covariances, tau, cov_mode="calinon"):
    """Mean ``(n, D-1)`` and covariance ``(n, D-1, D-1)`` of ``x`` given ``tau`` (n,), for a mixture
    whose first dimension is ``tau``.

    ``cov_mode="calinon"`` weighs the components' conditional covariances by the squared
    responsibilities (Calinon's form, as the CoMOTO authors); ``"mixture"`` is the exact
    covariance of the conditional mixture.
    """
    tau = np.asarray(tau, dtype=float)
    mt, st = means[:, 0], covariances[:, 0, 0]
    mx, sxt, sxx = means[:, 1:], covariances[:, 1:, 0], covariances[:, 1:, 1:]
    log_beta = np.log(weights) - 0.5 * (np.log(2 * np.pi * st) + (tau[:, None] - mt) ** 2 / st)
    beta = np.exp(log_beta - logsumexp(log_beta, axis=1, keepdims=True))  # (n, K)
    component_means = mx[None] + sxt[None] * ((tau[:, None] - mt) / st)[..., None]  # (n, K, D-1)
    component_covariances = sxx - np.einsum("ka,kb->kab", sxt, sxt) / st[:, None, None]  # (K, D-1, D-1)
    mean = np.einsum("nk,nka->na", beta, component_means)
    if cov_mode == "calinon":
        covariance = np.einsum("nk,kab->nab", beta**2, component_covariances)
    elif cov_mode == "mixture":
        second = component_covariances[None] + np.einsum("nka,nkb->nkab", component_means, component_means)
        covariance = np.einsum("nk,nkab->nab", beta, second) - np.einsum("na,nb->nab", mean, mean)
    else:
        raise ValueError(f"cov_mode: expected 'calinon' or 'mixture', got {cov_mode!r}")
    return mean, covariance
