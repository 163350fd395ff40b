"""A plugin module that calls ``sys.exit`` when imported (a test double)."""

import sys

sys.exit(3)
