"""A worker type for the executors' tests. Its module ends any process but the one named by
``MUKADE_TEST_WORKER_DIES`` (a pid) that imports it: a worker process, as it starts, dies as
one does whose imports crash, or that the OOM killer or a kill -9 ends."""

from __future__ import annotations

import os

_KEEP = os.environ.get("MUKADE_TEST_WORKER_DIES")
if _KEEP and int(_KEEP) != os.getpid():
    os._exit(7)


class Echo:
    def __init__(self, setup):
        self.size = len(setup)

    def run(self, items):
        return [(item, self.size) for item in items]
