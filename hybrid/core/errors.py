"""The one exception type a user sees.

Anything raised as :class:`HybridError` is an expected problem with the
user's input or machine: the CLI prints its message as one line and exits
with status 2. Every other exception is a bug and keeps its traceback.
"""


class HybridError(Exception):
    """A user-facing error: one line, exit code 2."""
