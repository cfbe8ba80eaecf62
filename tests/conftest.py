import os
import tempfile

# keep compiled kernels of the test run out of the user's cache unless one is configured
os.environ.setdefault("ROBUSTCTL_CACHE_DIR", os.path.join(tempfile.gettempdir(), "robustctl-test-cache"))
