"""``python -m hammr.mcp``: see :mod:`hammr.mcp.cli`."""

import os
import sys

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("LITELLM_LOCAL_MODEL_COST_MAP", "True")

from hammr.mcp.cli import main

status = main()  # the server has stopped the arm, closed the operator and said why
sys.stdout.flush()
sys.stderr.flush()
# After a signal, the stdio transport's thread may still block reading stdin: the process
# ends here, after the clean-up, with the status main() returned.
os._exit(status)
