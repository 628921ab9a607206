"""The exceptions a command reports as one line: bad input (before work starts) and faults that
stop a run (non-finite numbers, a full or read-only disk)."""


class ConfigError(ValueError):
    """A user-facing configuration or input error; its message is a single line that names the
    offending key and the values that would be right."""


class RunError(RuntimeError):
    """A fault that stops a run after it started; what was written before stays valid."""


class NumericalError(RunError):
    """A loss or value went non-finite."""


def check_finite(name: str, value: float) -> float:
    if value != value or value in (float("inf"), float("-inf")):
        raise NumericalError(f"{name} is {value}; lower the learning rate or check the rewards")
    return value
