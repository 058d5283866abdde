"""Errors shown to users as one readable line instead of a traceback."""


class InputError(ValueError):
    """Bad user input (data file, case file, argument): the message names the source, field, value
    and what is allowed."""
