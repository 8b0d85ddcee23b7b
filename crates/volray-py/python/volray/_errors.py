"""The exceptions volray raises. Every one is a :class:`VolrayError`; a bad argument or scene key
is also a :class:`ValueError`, a missing file also a :class:`FileNotFoundError`."""


class VolrayError(Exception):
    """An error volray reports: a damaged or unsupported file, or the more specific kinds below."""


class VolrayValueError(VolrayError, ValueError):
    """A bad argument or scene key; the message names it (``volume[0].shading: ...``)."""


class VolrayFileNotFoundError(VolrayError, FileNotFoundError):
    """A file or folder that does not exist; the message names it."""


class VolrayWarning(UserWarning):
    """What a scene asks for that will not show as its author likely meant (a colormap that
    makes a volume invisible, NaN voxels): the warnings ``volray render`` prints."""
