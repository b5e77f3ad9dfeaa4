"""``msk jobs`` without ``--db`` uses the database ``msk serve`` (and so ``make run``)
uses: the shared settings' default, data/msk.db under the working directory."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from msk_api.settings import ApiSettings
from msk_cli.main import main
from msk_services.sqlstore import SqlJobStore


def test_jobs_submitted_without_db_are_in_the_servers_database(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    for var in ("MSK_DATABASE_URL", "MSK_JOBS_DB", "MSK_DATA_DIR", "MSK_RUNS_DIR"):
        monkeypatch.delenv(var, raising=False)
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"name": "default-db", "nodes": 2, "time_limit_s": 0.45}))
    assert main(["jobs", "submit", str(spec)]) == 0
    job_id = capsys.readouterr().out.strip()
    assert (tmp_path / "data" / "msk.db").is_file()
    server = SqlJobStore(ApiSettings.from_env({}, data_dir="data").resolved_database_url)
    try:
        assert [j.id for j in server.list()] == [job_id]
    finally:
        server.close()
    assert main(["jobs", "list", "--json"]) == 0
    assert [j["id"] for j in json.loads(capsys.readouterr().out)] == [job_id]
