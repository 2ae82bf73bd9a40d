"""Exception hierarchy of the offline tools.

Every error a user can cause (bad file, bad argument, missing topic, a data set
that cannot be calibrated) is a :class:`ToolError`; the command-line wrapper
turns it into one line on stderr and exit code 2.  Anything else is a bug and
keeps its traceback.
"""


class ToolError(Exception):
    """Base class: a user-facing failure with a one-line message."""

    exit_code = 2


class UsageError(ToolError):
    """Inconsistent or out-of-range command-line arguments."""


class InputError(ToolError):
    """An input file or folder is missing, empty, unreadable or malformed."""


class BagError(InputError):
    """A bag cannot be read or lacks what was asked for."""


class TopicNotFoundError(BagError):
    """The bag has no such topic (or it has an unsupported type)."""


class CalibrationError(ToolError):
    """Not enough usable data to calibrate, or the result is degenerate."""


class DetectionError(ToolError):
    """A required pattern or marker was not found."""


class OutputError(ToolError):
    """An output cannot be written."""


class DependencyError(ToolError):
    """An optional dependency (e.g. the C++ bindings) is not importable."""
