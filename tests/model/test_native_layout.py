"""The compiled core exports its layout, and a library that disagrees with the Python side
is refused with the entry named."""

from __future__ import annotations

import ctypes

import pytest

from msk_model import layout, native


class FakeCore:
    """A stand-in library whose table is ``entries``."""

    def __init__(self, entries: dict[str, int]) -> None:
        self.names = list(entries)
        self.values = list(entries.values())

    def msk_layout_size(self) -> int:
        return len(self.names)

    def msk_layout_name(self, i: int) -> bytes:
        return self.names[i].encode()

    def msk_layout_value(self, i: int) -> int:
        return self.values[i]


def test_the_built_core_has_the_python_layout() -> None:
    lib = native.library()
    exported = native.exported_layout(lib)
    assert exported == native.expected_layout()
    assert exported["userdata.size"] == layout.NUSERDATA
    assert exported["numeric.sites"] == layout.NUMERIC["sites"] == 29
    assert exported["result.message"] == native.MskResult.message.offset
    assert exported["options.size"] == ctypes.sizeof(native.MskOptions)


def test_a_core_that_disagrees_is_refused_naming_the_entry() -> None:
    entries = native.expected_layout()
    entries["userdata.state_forces"] += 1
    del entries["dynprm.a_min"]
    entries["numeric.extra"] = 99
    with pytest.raises(native.NativeLayoutError) as err:
        native.check_layout(FakeCore(entries))  # type: ignore[arg-type]
    text = str(err.value)
    assert "userdata.state_forces: C 71, Python 70" in text
    assert "dynprm.a_min: C missing, Python 8" in text
    assert "numeric.extra: C 99, Python missing" in text
    native.check_layout(FakeCore(native.expected_layout()))  # type: ignore[arg-type]
