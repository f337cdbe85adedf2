"""``python -m benchmarks.run`` from the repository = ``cgda bench`` (the
runner lives in the package, :mod:`cgda_gym.app.bench`, so that it works from
a wheel too)::

    python -m benchmarks.run --preset smoke
    python -m benchmarks.run --preset paper --dry-run
"""

import sys

from cgda_gym.app.bench import main

if __name__ == "__main__":
    sys.exit(main())
