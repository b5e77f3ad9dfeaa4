"""``GET /model/export``: the model files over HTTP, in-process on a real SQLite store."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import mujoco
import pytest
from fastapi.testclient import TestClient

from msk_api.app import create_app
from msk_api.settings import ApiSettings
from msk_services.sqlstore import SqlJobStore, sqlite_url


@pytest.fixture(scope="module")
def client(tmp_path_factory: pytest.TempPathFactory) -> Iterator[TestClient]:
    root: Path = tmp_path_factory.mktemp("export-api")
    app = create_app(ApiSettings(data_dir=root), SqlJobStore(sqlite_url(root / "msk.db")))
    with TestClient(app, base_url="http://127.0.0.1") as c:  # a served host (0024)
        yield c


def test_mjcf_download_loads_in_mujoco(client: TestClient) -> None:
    r = client.get("/model/export", params={"format": "mjcf"})
    assert r.status_code == 200 and r.headers["content-type"].startswith("application/xml")
    assert 'filename="anderson_pandy_1999.xml"' in r.headers["content-disposition"]
    m = mujoco.MjModel.from_xml_string(r.text)
    assert m.nu == 54 and m.nkey == 2


def test_osim_download(client: TestClient) -> None:
    r = client.get("/model/export?format=osim")
    assert r.status_code == 200
    assert 'filename="anderson_pandy_1999.osim"' in r.headers["content-disposition"]
    assert r.text.startswith("<?xml") and "<OpenSimDocument" in r.text
    assert r.text.count("<Thelen2003Muscle ") == 54


@pytest.mark.parametrize("query", ["", "?format=urdf", "?format="])
def test_bad_format_is_422_naming_the_field(client: TestClient, query: str) -> None:
    r = client.get("/model/export" + query)
    assert r.status_code == 422
    assert r.json()["detail"][0]["loc"] == ["query", "format"]


def test_listed_in_the_schema(client: TestClient) -> None:
    schema = client.get("/openapi.json").json()
    assert "/model/export" in schema["paths"]
