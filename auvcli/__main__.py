"""Allow ``python -m auvcli``."""

from auvcli.cli import main

if __name__ == "__main__":
    main()
