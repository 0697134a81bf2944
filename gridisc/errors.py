"""Exceptions raised by gridisc.

Every error a user can cause by input is a :class:`ConfigError` whose message says what to
change; the CLI prints it on one line, without a traceback, and exits non-zero.
"""


class GridiscError(Exception):
    """Base class of all gridisc errors."""


class ConfigError(GridiscError, ValueError):
    """Bad input: an unknown or ambiguous key, a bad value, incompatible physics."""


class PhysicalStateError(GridiscError, RuntimeError):
    """The solution became unphysical (NaN, or negative density or energy)."""


class OutputError(GridiscError, OSError):
    """An output could not be written (disk full, directory gone or unwritable, a failed
    HDF5 write). The file being written is left out entirely (no temporary file, no partial
    file); every output written before it is intact. It is also an ``OSError``, so code that
    handled the raw error still does."""
