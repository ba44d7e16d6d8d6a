"""A campaign's missions as Ray tasks (`rascal evaluate --ray auto|ADDRESS`), one CPU
each. Ray schedules them over the cluster; this process only submits, waits and
stores. `auto` connects to RAY_ADDRESS or the cluster running on this machine and never
starts one. Ray is the optional extra `rascal-nav[ray]`: nothing else imports it.

Every node needs rascal-nav installed (the same build: a mission's record carries the
code's fingerprint, and the campaign refuses rows of another build).
"""

from __future__ import annotations

import os

from rascal_nav.errors import InvalidConfig

#: What one mission asks of a node: a core, and the memory a 10-minute mission peaks at
#: (its map, the simulator's world and the classifier, with room to spare).
TASK_RESOURCES = {"num_cpus": 1, "memory": 1 << 30}


def connect(address: str):
    try:
        import ray
    except ImportError:
        raise InvalidConfig(
            "--ray needs Ray, the optional extra: pip install 'rascal-nav[ray]'"
        ) from None
    target = (os.environ.get("RAY_ADDRESS") or "auto") if address == "auto" else address
    _reachable(address, target)
    try:
        ray.init(
            address=target, log_to_driver=False, logging_level="ERROR", configure_logging=False
        )
    except ConnectionError as e:
        hint = (
            "start one (ray start --head) or set RAY_ADDRESS: --ray auto never starts a cluster"
            if address == "auto"
            else "is the head running and reachable?"
        )
        raise InvalidConfig(f"--ray {address}: no Ray cluster found ({e}); {hint}") from None
    except Exception as e:  # noqa: BLE001 - Ray's own errors are many; each is named here
        text = str(e)
        if "auth" in text.lower() or "token" in text.lower():
            raise InvalidConfig(
                f"--ray {address}: the cluster asks for an auth token ({text}); set "
                "RAY_AUTH_TOKEN to it, or start the head with RAY_AUTH_MODE=disabled"
            ) from None
        raise InvalidConfig(
            f"--ray {address}: could not connect ({type(e).__name__}: {text})"
        ) from None
    return ray


def _reachable(address: str, target: str, timeout_s: float = 5.0) -> None:
    """The cluster's head answers, checked before ray.init: it retries an address that
    nobody serves for minutes. `auto` is resolved as Ray resolves it (RAY_ADDRESS, then
    the cluster last started on this machine)."""
    import socket

    try:
        from ray._private.services import canonicalize_bootstrap_address

        resolved = canonicalize_bootstrap_address(target)
    except Exception:  # noqa: BLE001 - Ray's private helper moved or failed: let init say
        return
    if resolved is None:
        raise InvalidConfig(
            f"--ray {address}: no Ray cluster is running here; start one (ray start --head) "
            "or set RAY_ADDRESS: --ray auto never starts a cluster"
        )
    host, _, port = str(resolved).rpartition(":")
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except (OSError, ValueError) as e:
        raise InvalidConfig(
            f"--ray {address}: no Ray head answers at {resolved} ({e}); start one "
            "(ray start --head) or set RAY_ADDRESS: --ray auto never starts a cluster"
        ) from None


def run(todo: list, keep: tuple, address: str, finished) -> None:
    """Runs `todo` on the cluster; `finished(mission, record)` as each one ends."""
    from rascal_nav.campaign import one_recorded

    ray = connect(address)
    task = ray.remote(max_retries=0, **TASK_RESOURCES)(one_recorded)
    pending = {task.remote(m, keep): m for m in todo}
    try:
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                m = pending.pop(ref)
                try:
                    record = ray.get(ref)
                except ray.exceptions.RayError as e:  # the worker or its node died
                    from rascal_nav.campaign import _identity, code_fingerprint

                    record = _identity(m) | {
                        "status": "failed", "code": code_fingerprint(),
                        "error": f"{type(e).__name__}: {str(e).splitlines()[0]}",
                    }  # fmt: skip
                finished(m, record)
    except BaseException:
        for ref in pending:  # interrupted: the queued and running missions end
            ray.cancel(ref, force=True)
        raise
    finally:
        ray.shutdown()


def namespace_available() -> bool:
    """Whether this process may make a network namespace (unshare -n: root, Linux)."""
    import shutil
    import subprocess

    if shutil.which("unshare") is None:
        return False
    return subprocess.run(["unshare", "-n", "true"], capture_output=True).returncode == 0


def with_private_head(argv: list[str], cpus: int = 2, timeout_s: float = 900.0):
    """Runs `argv` beside a Ray head of `cpus` started for it alone, in a network
    namespace of its own (its only interface loopback, which Ray then binds: it takes the
    machine's own address otherwise). Tests and benches use it; it needs root. Recent Ray
    refuses a head without an auth token unless RAY_AUTH_MODE=disabled, set here."""
    import shlex
    import shutil
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    ray_bin = Path(sys.executable).parent / "ray"
    temp = tempfile.mkdtemp(prefix="ray", dir="/tmp")  # Ray's socket paths must be short
    script = f"""
set -e
ip link set lo up
export RAY_AUTH_MODE=disabled RAY_USAGE_STATS_ENABLED=0
trap '{ray_bin} stop --force >/dev/null 2>&1' EXIT
{ray_bin} start --head --port=6390 --num-cpus={int(cpus)} --include-dashboard=false \\
  --disable-usage-stats --temp-dir={temp} >/dev/null 2>&1
{shlex.join(argv)}
"""
    try:
        return subprocess.run(
            ["unshare", "-n", "bash", "-c", script], capture_output=True, text=True,
            timeout=timeout_s,
        )  # fmt: skip
    finally:
        shutil.rmtree(temp, ignore_errors=True)
