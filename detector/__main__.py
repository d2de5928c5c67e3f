"""``python -m detector ...`` (and ``torchrun --nproc-per-node N -m detector train ...``)."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
