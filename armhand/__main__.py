"""``python -m armhand`` runs the command line."""

import sys

from armhand.cli import main

sys.exit(main())
