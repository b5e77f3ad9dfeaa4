"""The numerics fingerprint: the same in every process of this host, and moved by any
change of a simulation's bits."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace

from msk_model.fingerprint import fingerprint_of, numerics_fingerprint
from msk_model.options import ModelOptions


def test_another_process_on_this_host_has_the_same_fingerprint() -> None:
    mine = numerics_fingerprint()
    assert len(mine) == 12 and int(mine, 16) >= 0
    theirs = subprocess.run(
        [sys.executable, "-c",
         "from msk_model.fingerprint import numerics_fingerprint as f; print(f())"],
        check=True, capture_output=True, text=True).stdout.strip()
    assert theirs == mine


def test_a_small_change_of_the_model_moves_it() -> None:
    """A rise time 0.1 us longer changes the reference run's bits, and so the fingerprint."""
    base = ModelOptions()
    nudged = replace(base, tau_rise=base.tau_rise + 1e-7)
    assert fingerprint_of(base) == numerics_fingerprint()
    assert fingerprint_of(nudged) != fingerprint_of(base)
