"""Argument checks shared by the public API: numpy in, clear comoto errors out."""

import numpy as np

from .errors import InputError, InputTypeError


def as_float_array(value, name, ndim=None, shape=None):
    """``value`` as a float array, checked for type (real numbers), dimensions, shape (``None``
    entries are free) and finiteness."""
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
    if not np.all(np.isfinite(array)):
        raise InputError(f"{name}: contains NaN or infinite values")
    return np.ascontiguousarray(array)
