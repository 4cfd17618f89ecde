"""``python -m hybrid_opt.cli``: the ``hybrid-opt`` command."""

import sys

from hybrid_opt.cli import main

sys.exit(main())
