"""`python -m dlomimic ...`: the `dlomimic` command."""
import sys

from .cli import main

sys.exit(main())
