"""``python -m camchar``: the ``camchar`` command line (see :mod:`camchar.cli`)."""

from camchar.cli import main

if __name__ == "__main__":
    main()
