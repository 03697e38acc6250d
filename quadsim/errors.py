"""Errors that the command line turns into one clear line and exit status 2."""


class InputError(ValueError):
    """Bad user input: a file, the field in it, and what is wrong.

    The message is the whole user-facing line: ``FILE: FIELD: what is wrong``.
    """

    def __init__(self, source: str, field: str, problem: str):
        self.source = str(source)
        self.field = field
        self.problem = problem
        super().__init__(f"{self.source}: {field}: {problem}")
