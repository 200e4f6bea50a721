"""Exceptions raised by comoto. Every one derives from :class:`ComotoError`."""


class ComotoError(Exception):
    """Base class of every error that comoto raises."""


class URDFError(ComotoError, ValueError):
    """A robot description that cannot be read: the message names the element and what is wrong."""


class MeshError(URDFError):
    """A mesh of a robot description that cannot be resolved or loaded."""


class InputError(ComotoError, ValueError):
    """An invalid argument: the message names the argument and what is wrong."""


class InputTypeError(InputError, TypeError):
    """An argument of the wrong type (a string or complex numbers where real ones belong): both an
    :class:`InputError` and a ``TypeError``."""


class MissingDataError(ComotoError, FileNotFoundError):
    """Data that is not where it was looked for: a folder that does not exist or holds no motion
    files. Also a ``FileNotFoundError``."""


class UnknownLinkError(InputError, LookupError):
    """A link name that the robot does not have; the message lists the ones it has."""


class GeometryError(ComotoError, ValueError):
    """A degenerate shape or an unanswerable geometric query."""


class InternalError(ComotoError, RuntimeError):
    """A fault inside comoto's core, never one of the input (a panic, caught where pyo3 would raise
    a ``BaseException``): please report it with the call that raised it."""


__all__ = ["ComotoError", "URDFError", "MeshError", "InputError", "InputTypeError", "MissingDataError", "UnknownLinkError", "GeometryError", "InternalError"]
