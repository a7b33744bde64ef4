"""``python -m hammr.evaluation``: the same as ``hammr eval``."""

from hammr.evaluation.cli import main

if __name__ == "__main__":  # worker processes import this module again: run only once
    raise SystemExit(main())
