"""Errors that the command line turns into one clear line instead of a traceback."""


class InputError(ValueError):
    """Bad input from the user: a missing file, an unreadable video, a wrong parameter.

    The message says what is wrong and what to do about it.
    """
