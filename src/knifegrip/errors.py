"""Exceptions raised by knifegrip.

`InputError` and its subclasses are the user's mistakes (a malformed knife file, an
out-of-range parameter, an unknown knife): the command line prints their message as one
sentence and exits with status 2. Anything else is a bug.
"""

from __future__ import annotations


class KnifegripError(Exception):
    """Base class of every error knifegrip raises on purpose."""


class InputError(KnifegripError):
    """Bad input from the user; the message is one sentence that names what is wrong."""


class KnifeFileError(InputError):
    """A knife file that cannot be read, parsed or validated."""


class UnknownKnifeError(InputError):
    """A built-in knife name that does not exist (the message lists the names that do)."""


class ParameterError(InputError):
    """A physical or control parameter outside its allowed range."""
