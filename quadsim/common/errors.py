"""Errors that the command line turns into one clear line and exit status 2."""

# A message is one line of readable length, whatever a file's values hold.
_MAX_PART_CHARS = {"source": 300, "field": 200, "problem": 600}


def one_line(text: str, limit: int) -> str:
    """``text`` with line breaks escaped and cut to ``limit`` characters."""
    text = str(text).replace("\r", "\\r").replace("\n", "\\n")
    return text if len(text) <= limit else text[: limit - 3] + "..."


class InputError(ValueError):
    """Bad user input: a file, the field in it, and what is wrong.

    The message is the whole user-facing line: ``FILE: FIELD: what is wrong``.
    """

    def __init__(self, source: str, field: str, problem: str):
        self.source = one_line(source, _MAX_PART_CHARS["source"])
        self.field = one_line(field, _MAX_PART_CHARS["field"])
        self.problem = one_line(problem, _MAX_PART_CHARS["problem"])
        super().__init__(f"{self.source}: {self.field}: {self.problem}")
