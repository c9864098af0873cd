"""``python -m hybrid``: the command line, as the ``hybrid`` script runs it (:func:`hybrid.cli.main`)."""

from .cli import main

if __name__ == "__main__":
    main()
