"""The project's exceptions: the CLI turns each into one line on stderr and exit status 2."""


class FormationError(Exception):
    """Base of every error the CLI reports as one line."""


class ScenarioError(FormationError):
    """A scenario file or override is malformed.

    Args:
        source: the file (or ``--set``) the bad value came from.
        key: dotted key path of the bad value, e.g. ``control.k_f``.
        message: what is wrong.
    """

    def __init__(self, source: str, key: str, message: str) -> None:
        self.source, self.key, self.message = source, key, message
        super().__init__(f"{source}: {key}: {message}" if key else f"{source}: {message}")

    def __reduce__(self):  # so that a worker process can send it back to a sweep
        return type(self), (self.source, self.key, self.message)


class ConfigError(ValueError):
    """A bad value found where the file's name is not known (a config check, a plant builder).

    It names the dotted key; whoever holds the file's name turns it into a ScenarioError. A
    ValueError, so that pydantic validators may raise it and keep the key.
    """

    def __init__(self, key: str, message: str) -> None:
        self.key, self.message = key, message
        super().__init__(message)


class DivergenceError(FormationError):
    """The simulation produced a MuJoCo warning or a non-finite value."""
