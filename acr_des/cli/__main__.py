"""``python -m acr_des.cli``: the ``acr-des`` command."""

import sys

from acr_des.cli import main

sys.exit(main())
