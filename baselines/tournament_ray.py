"""The tournament's chunks of scenes on Ray actors (``gtp-udrive evaluate --backend ray``).

For tournaments that outgrow one machine: each actor (one CPU) builds the agents once
(:func:`baselines.tournament_play.setup_worker`, as a pool worker does) and plays the
chunks it is handed (:func:`baselines.tournament_play.run_chunk`); an
``ActorPool`` hands them out as actors free up. The records are those of the process
pool, whatever actor played them (a chunk's play depends on its scenes alone; the
tournament sorts the records). On a cluster (``--ray-address``) every node needs this
package installed, with the agents' model files and checkpoints at the same paths.
"""

from __future__ import annotations

from typing import Any

from baselines import tournament_play
from baselines.ray_session import ray_session


class ChunkPlayer:
    """A Ray actor's state: the tournament's agents, built once (:func:`setup_worker`)."""

    def __init__(self, setup: dict[str, Any]) -> None:
        tournament_play.setup_worker(setup)

    def run(self, task: tuple[int, list[tuple[int, int]]]) -> list[dict[str, Any]]:
        """:func:`baselines.tournament_play.run_chunk` of one task."""
        return tournament_play.run_chunk(task)


def play_on_ray(
    setup: dict[str, Any], tasks: list, workers: int, bar: Any, address: str | None = None
) -> list[dict[str, Any]]:
    """Every task's episode records, played by ``workers`` Ray actors (one CPU each).

    Args:
        setup: the tournament's setup (agent specs, mode, scenario, ...).
        tasks: its chunks ``(seed index, [(episode index, scene seed), ...])``.
        workers: actors (>= 1; at most the cluster's CPUs are used at once).
        bar: a progress bar (``update(n)``).
        address: an existing Ray cluster, or None (a local session on this machine).

    Raises:
        the error a chunk raised in its actor (its own type, as with the process pool).
    """
    import ray
    from ray.util import ActorPool

    with ray_session(address):
        player = ray.remote(num_cpus=1)(ChunkPlayer)
        actors = [player.remote(setup) for _ in range(min(workers, len(tasks)) or 1)]
        records: list[dict[str, Any]] = []
        try:
            for res in ActorPool(actors).map_unordered(lambda a, t: a.run.remote(t), tasks):
                records += res
                bar.update(len(res))
        except ray.exceptions.RayTaskError as err:
            raise err.as_instanceof_cause() from None
        finally:
            for actor in actors:
                ray.kill(actor)
    return records
