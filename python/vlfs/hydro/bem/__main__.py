"""``python -m vlfs.hydro.bem``: :func:`vlfs.hydro.bem.cli.main`."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
