"""The project's error hierarchy: every message names the field, the value and
what was expected, so the CLI can print it as one line."""


class RadarmapError(Exception):
    """Base of all errors radarmap reports to a user."""


class InputError(RadarmapError, ValueError):
    """A bad file, parameter or request."""


class SceneError(InputError):
    """A scene file that does not follow the scene format (SPEC §4)."""


class LogError(InputError):
    """A log (MCAP, CARMEN, bag, ...) that cannot be read; names file and record."""


class InputWarning(UserWarning):
    """Input that is usable only after a repair (broken time stamps, a cut-off log); said once per input."""
