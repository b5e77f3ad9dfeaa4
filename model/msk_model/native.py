"""Build and load the compiled core (``csrc/*.c``) with ctypes.

The C files are compiled once per (source, MuJoCo version) against the headers
and shared library that the ``mujoco`` wheel ships, and cached. Nothing here
runs per integration step: Python calls into C once per simulation batch. On
load the library's layout table is checked against ``layout.py`` and the ctypes
mirrors below (``NativeLayoutError`` on any difference).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import subprocess
import sys
import sysconfig
import tempfile
import threading
from functools import cache
from pathlib import Path

import mujoco

from msk_model import layout

CSRC = Path(__file__).parent / "csrc"


class NativeBuildError(RuntimeError):
    """The C core could not be compiled on this machine."""


class NativeLayoutError(NativeBuildError):
    """The compiled core and the Python side disagree on where a value lives."""


class MskOptions(ctypes.Structure):
    """Mirror of ``msk_options`` in msk_core.h."""

    _fields_ = [
        ("t_end", ctypes.c_double),
        ("max_steps", ctypes.c_int),
        ("nnode", ctypes.c_int),
        ("node_t", ctypes.POINTER(ctypes.c_double)),
        ("liftoff_min_t", ctypes.c_double),
        ("record_every", ctypes.c_int),
        ("max_rec", ctypes.c_int),
        ("nsave", ctypes.c_int),
        ("save_t", ctypes.POINTER(ctypes.c_double)),
        ("follow_flight", ctypes.c_int),
    ]


class MskResult(ctypes.Structure):
    """Mirror of ``msk_result`` in msk_core.h."""

    _fields_ = [
        ("status", ctypes.c_int),
        ("steps", ctypes.c_int),
        ("t_final", ctypes.c_double),
        ("t_liftoff", ctypes.c_double),
        ("com_y", ctypes.c_double),
        ("com_vy", ctypes.c_double),
        ("penalty_integral", ctypes.c_double),
        ("peak_fy", ctypes.c_double),
        ("height", ctypes.c_double),
        ("discounted", ctypes.c_double),
        ("t_clear", ctypes.c_double),
        ("relanded", ctypes.c_int),
        ("t_reland", ctypes.c_double),
        ("peak_reland", ctypes.c_double),
        ("com_y_min", ctypes.c_double),
        ("nrec", ctypes.c_int),
        ("nsaved", ctypes.c_int),
        ("diverged_step", ctypes.c_int),
        ("message", ctypes.c_char * 120),
    ]


def _mujoco_dir() -> Path:
    return Path(mujoco.__file__).parent


def _mujoco_library() -> Path:
    libs = sorted(_mujoco_dir().glob("libmujoco.so*"))
    if not libs:
        raise NativeBuildError(f"no libmujoco.so in {_mujoco_dir()}")
    return libs[0]


def _cache_dir() -> Path:
    env = os.environ.get("MSK_NATIVE_CACHE")
    candidates = [Path(env)] if env else []
    candidates += [Path(__file__).parent / "_build", Path.home() / ".cache" / "msk-opt"]
    for c in candidates:
        try:
            c.mkdir(parents=True, exist_ok=True)
            if os.access(c, os.W_OK):
                return c
        except OSError:
            continue
    return Path(tempfile.mkdtemp(prefix="msk-native-"))


# Optimisation without changing a bit of the results: no -ffast-math and no -march
# (0038). -flto and -fno-semantic-interposition let the compiler inline the core's
# exported curve functions into the muscle and ground loops.
CFLAGS: tuple[str, ...] = ("-O3", "-flto", "-fno-semantic-interposition", "-fPIC", "-shared",
                           "-fvisibility=hidden", "-std=c11", "-D_GNU_SOURCE")


def _source_key() -> str:
    h = hashlib.sha256()
    for f in sorted(CSRC.glob("*.[ch]")):
        h.update(f.read_bytes())
    h.update(" ".join(CFLAGS).encode())
    h.update(mujoco.__version__.encode())
    h.update(sys.platform.encode())
    return h.hexdigest()[:16]


def build(force: bool = False) -> Path:
    """Compile the core if needed; returns the path of the shared library."""
    out = _cache_dir() / f"libmsk_core-{_source_key()}.so"
    if out.exists() and not force:
        return out
    lib = _mujoco_library()
    # a name of this process and thread: threads of one process may build at once
    tmp = f"{out}.{os.getpid()}.{threading.get_ident()}.tmp"
    cc = os.environ.get("CC") or sysconfig.get_config_var("CC") or "cc"
    cmd = [
        *cc.split()[:1],
        *CFLAGS,
        f"-I{_mujoco_dir() / 'include'}",
        *(str(f) for f in sorted(CSRC.glob("*.c"))),
        "-o",
        tmp,
        str(lib),
        f"-Wl,-rpath,{lib.parent}",
        "-lm",
        "-lpthread",
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise NativeBuildError(f"compiling msk_core failed:\n{' '.join(cmd)}\n{proc.stderr}")
    os.replace(tmp, out)
    return out


@cache
def library() -> ctypes.CDLL:
    """The loaded core with argument types declared; builds it on first use."""
    lib = ctypes.CDLL(str(build()))
    vp, dp, ip = ctypes.c_void_p, ctypes.POINTER(ctypes.c_double), ctypes.c_int
    d = ctypes.c_double
    sig: dict[str, tuple[object, list[object]]] = {
        "msk_install": (None, []),
        "msk_uninstall": (None, []),
        "msk_is_msk_model": (ip, [vp]),
        "msk_state_size": (ip, [vp]),
        "msk_record_size": (ip, [vp]),
        "msk_layout_size": (ip, []),
        "msk_layout_name": (ctypes.c_char_p, [ip]),
        "msk_layout_value": (ctypes.c_long, [ip]),
        "msk_fl": (d, [vp, d]),
        "msk_fpe": (d, [vp, d]),
        "msk_fv": (d, [vp, d]),
        "msk_fv_inv": (d, [vp, d]),
        "msk_force_rate": (d, [vp, ip, d, d, d, d]),
        "msk_force_rate_slope": (d, [vp, ip, d, d, d, d]),
        "msk_isometric_force": (d, [vp, ip, d, d]),
        "msk_fiber_state": (None, [vp, ip, d, d, dp, dp]),
        "msk_rollout": (
            None,
            [vp, vp, dp, d, d, d, d, dp, ctypes.POINTER(MskOptions), dp, dp,
             ctypes.POINTER(MskResult)],
        ),
        "msk_rollout_batch": (
            None,
            [vp, ctypes.POINTER(vp), ip, ip, dp, dp, dp, dp, dp, dp, ctypes.POINTER(MskOptions),
             dp,
             ctypes.POINTER(MskResult)],
        ),
    }
    for name, (res, args) in sig.items():
        fn = getattr(lib, name)
        fn.restype = res
        fn.argtypes = args
    check_layout(lib)
    lib.msk_install()
    return lib


def exported_layout(lib: ctypes.CDLL) -> dict[str, int]:
    """The library's layout table: name -> index, offset or size."""
    n = int(lib.msk_layout_size())
    return {lib.msk_layout_name(i).decode(): int(lib.msk_layout_value(i)) for i in range(n)}


def expected_layout() -> dict[str, int]:
    """The layout the Python side uses: ``layout.expected()`` and the ctypes mirrors."""
    out = layout.expected()
    for prefix, struct in (("result", MskResult), ("options", MskOptions)):
        out[f"{prefix}.size"] = ctypes.sizeof(struct)
        for field_name, *_ in struct._fields_:
            out[f"{prefix}.{field_name}"] = int(getattr(struct, field_name).offset)
    return out


def check_layout(lib: ctypes.CDLL) -> None:
    """Raise ``NativeLayoutError`` naming every entry on which ``lib`` and the Python
    side (``expected_layout``) differ, or that only one of them has."""
    c, py = exported_layout(lib), expected_layout()
    bad = [f"{k}: C {c.get(k, 'missing')}, Python {py.get(k, 'missing')}"
           for k in sorted(set(c) | set(py)) if c.get(k) != py.get(k)]
    if bad:
        raise NativeLayoutError(
            "the compiled core (csrc/msk_core.h) and msk_model/layout.py or the ctypes "
            "mirrors in native.py disagree: " + "; ".join(bad))


def address(obj: mujoco.MjModel | mujoco.MjData) -> int:
    """The C pointer behind a MuJoCo Python object."""
    return int(obj._address)
