"""A Ray session for the baselines that scale out on Ray (RLlib training, the tournament).

:func:`ray_session` joins the session already running in this process, an existing
cluster (``address``: ``host:port``, ``ray://host:port`` or ``auto``), or starts a new local
one on this machine's cores and shuts it down on exit. A cluster's nodes need this package
installed (the same environment as the driver): its workers import ``gtp_env``,
``agents`` and ``baselines`` (``docs/marl.md``, the cluster recipe).

Ray's usage-stats reporting (on by default, it sends to the internet) is turned off for the
sessions started here unless the user set ``RAY_USAGE_STATS_ENABLED`` (:data:`USAGE_STATS`).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from typing import Any

USAGE_STATS = "RAY_USAGE_STATS_ENABLED"
"""Ray's switch of its usage-stats reporting: ``"0"`` here unless the user set it."""


@contextlib.contextmanager
def ray_session(address: str | None = None) -> Iterator[dict[str, Any]]:
    """A Ray session (module docstring). Yields ``{"address", "cpus"}``: ``"local"`` or the
    address given, and the CPUs of the session's cluster."""
    import ray

    started = not ray.is_initialized()
    if started:
        os.environ.setdefault(USAGE_STATS, "0")
        if address is None:
            ray.init(  # "local": a new session, whatever cluster `ray start` left running
                address="local",
                num_cpus=os.cpu_count() or 1,
                include_dashboard=False,
                log_to_driver=False,
                configure_logging=False,
            )
        else:
            ray.init(address=address, log_to_driver=False, configure_logging=False)
    try:
        cpus = int(ray.cluster_resources().get("CPU", 1))
        yield {"address": address or "local", "cpus": cpus}
    finally:
        if started:
            ray.shutdown()
