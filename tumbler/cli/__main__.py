"""``python -m tumbler.cli``: the same as the ``tumbler`` command."""

import sys

from . import main

sys.exit(main())
