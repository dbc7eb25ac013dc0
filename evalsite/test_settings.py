"""Settings for the test suite: the production settings with a throwaway key allowed."""
import os

os.environ.setdefault("VPL_ALLOW_INSECURE_KEY", "1")

from evalsite.settings import *  # noqa: E402,F401,F403
