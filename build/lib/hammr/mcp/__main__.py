"""``python -m hammr.mcp``: see :mod:`hammr.mcp.cli`."""

import os
import sys

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("LITELLM_LOCAL_MODEL_COST_MAP", "True")

from hammr.mcp.cli import main

sys.exit(main())
