"""``python -m hybrid_opt.cli``: the ``hybrid-opt`` command."""

import sys

from hybrid_opt.cli import main

if __name__ == "__main__":  # importing the module (the API docs do) runs nothing
    sys.exit(main())
