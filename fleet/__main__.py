"""`python -m fleet ...` is the `fleet` command."""

import sys

from fleet.apps.cli import main

sys.exit(main())
