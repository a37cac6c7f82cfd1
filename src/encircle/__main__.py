"""``python -m encircle``: the same command line as ``encircle``."""

from .cli import main

if __name__ == "__main__":
    main()
