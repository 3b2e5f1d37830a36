"""Exception hierarchy of aotfit: small subclasses of the standard exceptions.

Messages name the file, the line or key, and what was expected, so the CLI can
print them as one line and exit with code 2.
"""


class LogFormatError(ValueError):
    """A lab log cannot be read: the message names file, line, column and what was expected."""


class ProfileError(LogFormatError):
    """A rig profile (TOML) is malformed: the message names the file, the key, what was expected."""


class ModelSpecError(ValueError):
    """A model spec string is malformed or names an unknown term."""


class FitInputError(ValueError):
    """Logs or options handed to the identifier do not fit together."""


class DatabaseError(RuntimeError):
    """The parameter database is unusable (wrong schema version, missing record, ...)."""
