"""The shared settings: one default database and run directory for every entry point,
read from the environment once, with flags on top and errors naming the variable."""

from __future__ import annotations

from pathlib import Path

import pytest

from msk_api.settings import ApiSettings
from msk_services.settings import Settings, SettingsError, database_url
from msk_worker.settings import WorkerSettings


def test_every_entry_point_defaults_to_the_same_database_and_runs() -> None:
    shared, api = Settings.from_env({}), ApiSettings.from_env({})
    assert shared.resolved_database_url == api.resolved_database_url == "sqlite:///data/msk.db"
    assert shared.runs_dir == api.runs_dir == Path("data/runs")


def test_the_data_directory_moves_both_and_flags_win(tmp_path: Path) -> None:
    s = Settings.from_env({"MSK_DATA_DIR": str(tmp_path)})
    assert s.resolved_database_url == database_url(tmp_path / "msk.db")
    assert s.runs_dir == tmp_path / "runs"
    flagged = Settings.from_env({"MSK_DATA_DIR": str(tmp_path), "MSK_RUNS_DIR": "elsewhere"},
                                database_url="postgresql://u@h:5432/db", runs_dir=None)
    assert flagged.resolved_database_url == "postgresql+psycopg://u@h:5432/db"
    assert flagged.runs_dir == Path("elsewhere")


def test_the_older_variable_is_read_where_the_new_one_is_unset() -> None:
    assert Settings.from_env({"MSK_JOBS_DB": "old.db"}).resolved_database_url == \
        "sqlite:///old.db"
    assert Settings.from_env({"MSK_JOBS_DB": "old.db", "MSK_DATABASE_URL": "new.db",
                              "MSK_BROKER_URL": ""}).database_url == "new.db"


def test_a_bad_value_names_its_variable() -> None:
    with pytest.raises(SettingsError, match="MSK_MAX_QUEUED_JOBS"):
        ApiSettings.from_env({"MSK_MAX_QUEUED_JOBS": "many"})
    with pytest.raises(SettingsError, match="MSK_NO_SUCH"):
        Settings.from_env({}, no_such=1)


def test_the_worker_takes_its_broker_from_the_shared_settings() -> None:
    shared = Settings(broker_url="redis://broker:6379/1")
    assert WorkerSettings.from_env({}, shared=shared).broker_url == "redis://broker:6379/1"
    assert WorkerSettings.from_env({"MSK_BROKER_URL": "redis://env:6379/0"}).broker_url == \
        "redis://env:6379/0"
    assert WorkerSettings.from_env({}, shared=shared,
                                   broker_url="redis://flag:6379/0").broker_url == \
        "redis://flag:6379/0"
