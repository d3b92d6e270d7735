"""``python -m tumbler``: the same as the ``tumbler`` command."""

import sys

from .cli import main

sys.exit(main())
