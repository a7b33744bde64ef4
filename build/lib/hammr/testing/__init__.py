"""Tools for people who write a RobotBackend: the conformance kit.

``check_backend(backend, task="pick_and_lift")`` returns a :class:`Report` of named checks
(frames and the intrinsics convention, typed errors, state unchanged after a refusal, holding,
``stop()``); ``assert_conforms`` raises AssertionError with that report, for pytest. See
docs/backends.md.
"""

from hammr.testing.conformance import Check, Report, assert_conforms, check_backend

__all__ = ["Check", "Report", "assert_conforms", "check_backend"]
