"""The product's own exceptions. The CLI turns each into one `Error: …` line and an exit code."""


class DoeError(Exception):
    """A problem the user can fix: bad input, a missing file. Printed as one line, exit code 1."""

    exit_code = 1


class StudyError(DoeError):
    """A study file that does not validate. Exit code 2, like a usage error.

    `location` is "file:line" when known; `path` is the dotted key path (``factors.EN.levels[2]``).
    """

    exit_code = 2

    def __init__(self, message: str, *, file: str | None = None, line: int | None = None,
                 path: str | None = None):
        self.message = message
        self.file = file
        self.line = line
        self.path = path
        super().__init__(self.format())

    def format(self) -> str:
        where = ""
        if self.file:
            where = f"{self.file}:{self.line}: " if self.line else f"{self.file}: "
        key = f"{self.path}: " if self.path else ""
        return f"{where}{key}{self.message}"


class ImageError(DoeError, ValueError):
    """An image file that is missing or cannot be decoded or encoded; the message names it.
    A ValueError too, for callers of the image functions that are not the CLI."""


def did_you_mean(word: str, choices) -> str:
    """' (did you mean 'X'?)' for the closest choice, or '' when nothing is close."""
    import difflib

    close = difflib.get_close_matches(str(word), [str(c) for c in choices], n=1, cutoff=0.6)
    if not close:
        # Case slips (`ace` for `ACE`) are the most common misspelling of level names.
        lowered = {str(c).lower(): str(c) for c in choices}
        hit = lowered.get(str(word).lower())
        close = [hit] if hit else []
    return f" (did you mean '{close[0]}'?)" if close else ""


def check_parameter_names(owner: str, params, allowed) -> None:
    """ValueError naming the first key of `params` that `owner` (an EN method, a TECH
    technique) has no parameter of: "alpah: ACE has no parameter 'alpah' (did you mean …)"."""
    for key in params or {}:
        if key not in allowed:
            known = ", ".join(allowed) or "none"
            raise ValueError(f"{key}: {owner} has no parameter {key!r}"
                             f"{did_you_mean(key, allowed)} (parameters: {known})")
