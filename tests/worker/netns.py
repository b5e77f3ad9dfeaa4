"""Separate hosts on one machine, for the cross-host test: network namespaces
that the test makes itself, on one private link of its own.

``PrivateLink`` makes a broker namespace holding a Linux bridge (the link, with
the broker's address on it) and one namespace per worker, each joined to the
bridge by a veth pair; the test process itself (the coordinator) stays in the
root namespace and joins the bridge by one more veth pair. Addresses are on a
private /24 of 10.201.0.0/16 that no interface or route of this machine uses;
no namespace has any other route, so traffic only flows between the namespaces
made here. Names end in a per-run tag, so runs never collide, and ``close``
(also registered with ``atexit``) kills what was started in the namespaces and
deletes the namespaces and the root side veth, whatever happened before.

Needs root and ``ip`` (iproute2); ``PrivateLink.make`` skips the test with the
reason where namespaces cannot be made.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import re
import shutil
import signal
import subprocess
from collections.abc import Mapping, Sequence
from pathlib import Path

import pytest


class NetnsUnavailableError(RuntimeError):
    """Namespaces (or the link between them) cannot be made here."""


def _ip(*args: str, check: bool = True) -> subprocess.CompletedProcess[str]:
    done = subprocess.run(["ip", *args], capture_output=True, text=True, timeout=20)
    if check and done.returncode != 0:
        why = done.stderr.strip() or f"exit status {done.returncode}"
        raise NetnsUnavailableError(f"ip {' '.join(args)}: {why}")
    return done


def _free_subnet(start: int) -> int:
    """A third octet X such that nothing here uses 10.201.X.0/24."""
    used = _ip("-4", "addr", "show").stdout + _ip("-4", "route", "show", "table", "all").stdout
    for k in range(254):
        x = 1 + (start + k) % 254
        if f"10.201.{x}." not in used and "10.201.0.0/16" not in used:
            return x
    raise NetnsUnavailableError("no free 10.201.X.0/24 subnet for the test link")


def sweep_stale() -> list[str]:
    """Delete the namespaces (and root veths) of earlier runs whose process is gone
    (killed before it could clean up), ending what still runs in them; returns
    the namespaces deleted."""
    swept = []
    listing = _ip("netns", "list", check=False).stdout
    for ns, pid in re.findall(r"^(msk(?:b|w\d+)-(\d+))\b", listing, flags=re.M):
        if Path(f"/proc/{pid}").exists():
            continue  # its run is still going (or the pid was reused: leave it)
        for p in _ip("netns", "pids", ns, check=False).stdout.split():
            with contextlib.suppress(ProcessLookupError, ValueError):
                os.kill(int(p), signal.SIGKILL)
        _ip("netns", "del", ns, check=False)
        _ip("link", "del", f"mskc{pid}", check=False)
        swept.append(ns)
    return swept


class PrivateLink:
    """A broker namespace with a bridge, ``workers`` worker namespaces, and the
    root namespace, all on 10.201.X.0/24 (broker .1, worker i .(11+i), root .100)."""

    def __init__(self, workers: int = 2, *, tag: str | None = None) -> None:
        self.tag = tag or str(os.getpid())  # pid_max is at most 2**22: 7 digits
        self.broker_ns = f"mskb-{self.tag}"
        self.worker_ns = [f"mskw{i + 1}-{self.tag}" for i in range(workers)]
        self.root_veth = f"mskc{self.tag}"  # at most 15 characters
        self.x = 0
        self.procs: list[subprocess.Popen[bytes]] = []
        self._made: list[str] = []
        self._closed = False

    # -- addresses -------------------------------------------------------
    @property
    def broker_addr(self) -> str:
        return f"10.201.{self.x}.1"

    def worker_addr(self, i: int) -> str:
        return f"10.201.{self.x}.{11 + i}"

    @property
    def root_addr(self) -> str:
        return f"10.201.{self.x}.100"

    # -- making ----------------------------------------------------------
    @classmethod
    def make(cls, workers: int = 2) -> PrivateLink:
        """A link ready for use, or ``pytest.skip`` with the reason it cannot be made."""
        if shutil.which("ip") is None:
            pytest.skip("no `ip` (iproute2) here: cannot make network namespaces for the "
                        "cross-host test (apt-get install -y iproute2)")
        if os.geteuid() != 0:
            pytest.skip("the cross-host test makes network namespaces and needs root")
        link = cls(workers)
        try:
            link.setup()
        except (NetnsUnavailableError, OSError, subprocess.TimeoutExpired) as exc:
            link.close()
            pytest.skip(f"cannot make network namespaces here ({exc}); the cross-host test "
                        f"needs root with `ip netns add` allowed (CAP_SYS_ADMIN, CAP_NET_ADMIN)")
        return link

    def setup(self) -> None:
        atexit.register(self.close)
        sweep_stale()
        self.x = _free_subnet(os.getpid())
        for ns in (self.broker_ns, *self.worker_ns):
            _ip("netns", "add", ns)
            self._made.append(ns)
            _ip("-n", ns, "link", "set", "lo", "up")
        b = self.broker_ns
        _ip("-n", b, "link", "add", "br0", "type", "bridge")
        _ip("-n", b, "addr", "add", f"{self.broker_addr}/24", "dev", "br0")
        _ip("-n", b, "link", "set", "br0", "up")
        for i, ns in enumerate(self.worker_ns):
            # one end in the worker's namespace, the other on the broker's bridge
            _ip("link", "add", "eth0", "netns", ns, "type", "veth",
                "peer", "name", f"w{i + 1}", "netns", b)
            self._join(f"w{i + 1}")
            _ip("-n", ns, "addr", "add", f"{self.worker_addr(i)}/24", "dev", "eth0")
            _ip("-n", ns, "link", "set", "eth0", "up")
        # the coordinator (this process) stays where it is, on a veth of its own
        _ip("link", "add", self.root_veth, "type", "veth", "peer", "name", "c0", "netns", b)
        self._join("c0")
        _ip("addr", "add", f"{self.root_addr}/24", "dev", self.root_veth)
        _ip("link", "set", self.root_veth, "up")

    def _join(self, port: str) -> None:
        _ip("-n", self.broker_ns, "link", "set", port, "master", "br0")
        _ip("-n", self.broker_ns, "link", "set", port, "up")

    # -- using -----------------------------------------------------------
    def popen(self, ns: str, argv: Sequence[str], *, env: Mapping[str, str] | None = None,
              log: Path | None = None) -> subprocess.Popen[bytes]:
        """Start ``argv`` inside namespace ``ns`` (in a process group of its own, so
        that ``close`` ends it with its children)."""
        cmd = ["ip", "netns", "exec", ns, *argv]
        if log is None:
            proc = subprocess.Popen(cmd, env=None if env is None else dict(env),
                                    stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT,
                                    process_group=0)
        else:
            with log.open("wb") as out:
                proc = subprocess.Popen(cmd, env=None if env is None else dict(env),
                                        stdout=out, stderr=subprocess.STDOUT, process_group=0)
        self.procs.append(proc)
        return proc

    def cut(self, i: int) -> None:
        """Take worker ``i``'s end of the link down: it stays alive, unreachable."""
        _ip("-n", self.worker_ns[i], "link", "set", "eth0", "down")

    def close(self) -> None:
        """Kill every process started here, delete the namespaces and the root veth."""
        if self._closed:
            return
        self._closed = True
        for p in self.procs:
            if p.poll() is None:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(p.pid, signal.SIGKILL)
                with contextlib.suppress(subprocess.TimeoutExpired):
                    p.wait(10)
        for ns in reversed(self._made):  # a namespace takes its veth ends with it
            _ip("netns", "del", ns, check=False)
        if _ip("link", "show", self.root_veth, check=False).returncode == 0:
            _ip("link", "del", self.root_veth, check=False)
        with contextlib.suppress(Exception):
            atexit.unregister(self.close)
