"""One error type for bad user input, raised before any work starts."""


class ConfigError(ValueError):
    """A config value that cannot work: the message names the key, the value and what is allowed."""

    def __init__(self, key: str, value, allowed: str):
        self.key, self.value, self.allowed = key, value, allowed
        end = "" if allowed.endswith(("?", ".")) else "."
        super().__init__(f"{key}={value!r} is not allowed: {allowed}{end}")
