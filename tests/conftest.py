"""Test-session environment: no network but Meshcat's localhost server, and a headless matplotlib.

Drake 1.51's ``Parser`` declares the remote ``drake_models`` package when it is constructed, and with
``DRAKE_ALLOW_NETWORK=meshcat`` that declaration throws unless Drake's download cache already holds the
package. Our models reference no ``package://`` URI, so the session points Drake's cache (``TEST_TMPDIR``,
which Drake looks at first) to a fresh folder holding an empty stand-in: nothing can be downloaded, and
any use of ``drake_models`` would fail loudly instead.
"""

import hashlib
import json
import os
import tempfile
from pathlib import Path

import pydrake

os.environ["DRAKE_ALLOW_NETWORK"] = "meshcat"
os.environ.setdefault("MPLBACKEND", "Agg")
_manifest = Path(pydrake.__file__).parent / "share" / "drake" / "multibody" / "parsing" / "drake_models.json"
_remote = json.loads(_manifest.read_text())
_cache_root = Path(tempfile.mkdtemp(prefix="acpp_drake_tests_"))
# Drake 1.51 names a cached package "<archive sha256>-<sha256 of strip_prefix>".
_stand_in = f"{_remote['sha256']}-{hashlib.sha256(_remote['strip_prefix'].encode()).hexdigest()}"
(_cache_root / ".cache" / "drake" / "package_map" / _stand_in).mkdir(parents=True)
os.environ["TEST_TMPDIR"] = str(_cache_root)
