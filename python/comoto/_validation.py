"""Argument checks shared by the public API: numpy in, clear comoto errors out."""

import numpy as np

from .errors import InputError, InputTypeError


def as_float_array(value, name, ndim=None, shape=None, allow_inf=False):
    """``value`` as a float array, checked for type (real numbers), dimensions, shape (``None``
    entries are free) and finiteness (``+inf`` allowed with ``allow_inf``, NaN never)."""
    try:
        array = np.asarray(value)
        if array.dtype.kind == "c":
            raise InputTypeError(f"{name}: expected real numbers, got complex ones")
        array = array.astype(float, copy=False)
    except (TypeError, ValueError) as error:
        raise InputTypeError(f"{name}: expected an array of numbers ({error})") from None
    if shape is not None:
        ndim = len(shape)
    if ndim is not None and array.ndim != ndim:
        raise InputError(f"{name}: expected {ndim} dimension(s), got shape {array.shape}")
    if shape is not None and any(s is not None and s != a for s, a in zip(shape, array.shape)):
        wanted = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"
        raise InputError(f"{name}: expected shape {wanted}, got {array.shape}")
    if not np.all(np.isfinite(array) | (allow_inf & np.isposinf(array))):
        raise InputError(f"{name}: contains NaN or infinite values" if not allow_inf else f"{name}: contains NaN or -inf")
    return np.ascontiguousarray(array)


def as_rate_limits(value, name, dof):
    """Per-joint velocity or acceleration limits (dof,): positive, ``inf`` for a joint without
    one (as a URDF joint whose velocity limit is 0 or absent)."""
    limits = as_float_array(value, name, shape=(dof,), allow_inf=True)
    if np.any(limits <= 0):
        raise InputError(f"{name}: must be positive (inf for no limit), got {limits}")
    return limits
