"""Settings for the test suite: the production settings with a throwaway key allowed."""
import os
import tempfile

os.environ.setdefault("VPL_ALLOW_INSECURE_KEY", "1")

from evalsite.settings import *  # noqa: E402,F401,F403
from evalsite.settings import DATABASES  # noqa: E402

if DATABASES["default"]["ENGINE"].endswith("sqlite3"):
    # A file, not :memory:, so tests exercise WAL and concurrent connections (server processes) like
    # production; one per process, so concurrent test runs never share a database.
    DATABASES["default"]["TEST"] = {"NAME": os.path.join(tempfile.gettempdir(), f"vpl-test-{os.getpid()}.sqlite3")}
