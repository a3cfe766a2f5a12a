"""Test-session environment (the tests and the docstring examples of the package): no network but Meshcat's localhost server, and a headless matplotlib.

Drake 1.51's ``Parser`` declares the remote ``drake_models`` package when it is constructed, and with
``DRAKE_ALLOW_NETWORK=meshcat`` that declaration throws unless Drake's download cache already holds the
package. Our models reference no ``package://`` URI, so the session points Drake's cache (``TEST_TMPDIR``,
which Drake looks at first) to a fresh folder holding an empty stand-in: nothing can be downloaded, and
any use of ``drake_models`` would fail loudly instead.
"""

import os

from acpp_drake.arms.specs import offline_package_cache

os.environ["DRAKE_ALLOW_NETWORK"] = "meshcat"
os.environ.setdefault("MPLBACKEND", "Agg")
offline_package_cache()
