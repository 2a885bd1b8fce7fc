"""``python -m skyloc``: the same as the ``skyloc`` command."""

from .cli.entry import main

main()
