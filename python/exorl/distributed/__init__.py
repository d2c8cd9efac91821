"""Training and evaluation on a Ray cluster (the optional extra ``pip install 'exorl[ray]'``).

``exorl train --ray [ADDRESS]`` samples each PPO rollout on Ray actors, each owning a block of the
run's envs (``training.RaySampling``); ``exorl evaluate --ray [ADDRESS]`` shards the episodes over Ray
tasks and merges them (``evaluation.collect_sharded``). Both give what the single-process commands
give for the same seed (see ``docs/cluster.md``). Nothing else in exorl imports Ray.

``ADDRESS``: ``local`` (what a bare ``--ray`` means) starts a Ray instance on this machine for the
command; ``auto``, ``HOST:PORT`` or ``ray://HOST:10001`` joins a running cluster. A process already
connected to Ray (``ray.init`` before) keeps its connection.
"""

from __future__ import annotations

from types import ModuleType

from exorl import ExorlError

#: What a bare ``--ray`` stands for: a Ray instance started on this machine for the command.
LOCAL = "local"


def address_help(what: str) -> str:
    """The help text of a command's ``--ray [ADDRESS]`` option; ``what`` says what Ray does there."""
    return (f"{what}: a bare --ray starts Ray on this machine; auto, HOST:PORT or ray://HOST:10001 "
            "joins a cluster (needs pip install 'exorl[ray]')")


class DistributedError(ExorlError):
    """Ray is missing, or the cluster cannot host the workers asked for; the message says why."""


def require_ray() -> ModuleType:
    """The ``ray`` module; ``DistributedError`` naming the extra to install when it is missing."""
    try:
        import ray
    except ModuleNotFoundError as e:
        raise DistributedError("--ray needs Ray: pip install 'exorl[ray]' (or pip install 'ray[default]')") from e
    return ray


def connect(address: str) -> bool:
    """Connect this process to Ray: start a local instance (``address`` = ``LOCAL``) or join the
    cluster at ``address``; True when this call connected (the caller then calls ``ray.shutdown``),
    False when the process was connected already."""
    ray = require_ray()
    if ray.is_initialized():
        return False
    if address == LOCAL:
        ray.init(include_dashboard=False)
    else:
        ray.init(address=address)
    return True


def placement_group(bundles: int, cpus: float, timeout_s: float = 120.0):
    """A ready placement group of ``bundles`` bundles of ``cpus`` CPUs, spread over the nodes;
    ``DistributedError`` when the cluster cannot host it within ``timeout_s``."""
    ray = require_ray()
    from ray.util.placement_group import placement_group as make, remove_placement_group

    pg = make([{"CPU": cpus}] * bundles, strategy="SPREAD")
    ready, _ = ray.wait([pg.ready()], timeout=timeout_s)
    if not ready:
        remove_placement_group(pg)
        raise DistributedError(
            f"the Ray cluster cannot host {bundles} workers of {cpus:g} CPUs within {timeout_s:.0f} s "
            f"(it has {ray.cluster_resources().get('CPU', 0):g} CPUs); ask for fewer --workers or --worker-cpus")
    return pg
