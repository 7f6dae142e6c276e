"""`python -m dlomimic.cli ...`: the `dlomimic` command."""
import sys

from . import main

sys.exit(main())
