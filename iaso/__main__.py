"""``python -m iaso``: the ``iaso`` command."""

from iaso.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
