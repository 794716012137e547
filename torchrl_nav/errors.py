"""One error type for bad user input, raised before any work starts."""

import argparse
import sys


class ConfigError(ValueError):
    """A config value that cannot work: the message names the key, the value and what is allowed."""

    def __init__(self, key: str, value, allowed: str):
        self.key, self.value, self.allowed = key, value, allowed
        end = "" if allowed.endswith(("?", ".")) else "."
        super().__init__(f"{key}={value!r} is not allowed: {allowed}{end}")


class OneLineArgumentParser(argparse.ArgumentParser):
    """argparse whose refusals are one line and exit code 2, as every other refusal here (argparse's own
    prints the usage first)."""

    def error(self, message: str):  # type: ignore[override]
        if message.startswith("argument "):  # "argument --episodes: invalid int value: '1e3'"
            name, _, why = message[len("argument ") :].partition(": ")
            kind, _, value = why.partition(" value: ")
            name = name.split("/")[-1]
            types = {"int": "an integer", "float": "a number"}
            if kind.startswith("invalid ") and value:
                what = types.get(kind[len("invalid ") :], kind[len("invalid ") :])
                message = f"{name}={value} is not allowed: it must be {what}"
            else:
                message = f"{name} is not allowed: {why}"
        print(f"error: {message} (see --help)", file=sys.stderr)
        sys.exit(2)
