"""The ``skyloc`` command line. The only part of skyloc that prints."""
