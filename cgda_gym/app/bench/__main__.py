"""``python -m cgda_gym.app.bench`` = ``cgda bench``."""

import sys

from . import main

sys.exit(main())
