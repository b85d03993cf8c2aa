"""The one exception type for mistakes a user can make (bad file, bad flag, bad value).

The command-line front ends print its message as one line and exit with code 2; every other exception is a
programming error and keeps its traceback.
"""


class UserError(Exception):
    """A problem with the user's input, worded for a person: name the file, field or value and what was expected."""
