"""Study storage: the ``studies`` and ``study_variants`` tables, on the job store's
database and SQLAlchemy ``metadata`` (migration 0003).

A study is created in one transaction with its jobs, one per variant (the
``study_variants`` row links the job to its study and holds the variant's overrides), so
a study is never seen half made. With ``warm_start: true`` the base job is queued and
the variants wait *held*: their jobs exist as ``waiting`` (a status no coordinator
claims), and ``release_ready`` requeues each with the base job's last iterate as its
initial guess once the base job has ended (docs/decisions/0035-studies.md).
"""

from __future__ import annotations

import builtins
import contextlib
import json
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import sqlalchemy as sa

from msk_services.jobs import JobError, JobStateError, JobStatus, UnknownJobError, delete_job
from msk_services.spec import ProblemSpec
from msk_services.sqlstore import SqlJobStore, jobs, metadata
from msk_services.studies.spec import StudySpec
from msk_services.studies.warm import last_iterate, warm_source, warm_spec

studies = sa.Table(
    "studies", metadata,
    sa.Column("seq", sa.Integer, primary_key=True, autoincrement=True),
    sa.Column("id", sa.String(32), nullable=False, unique=True),
    sa.Column("name", sa.Text, nullable=False),
    sa.Column("spec", sa.Text, nullable=False),
    sa.Column("created_at", sa.Float, nullable=False),
    sa.Column("cancel_requested", sa.Boolean, nullable=False, server_default=sa.false()),
    sa.Column("base_job_id", sa.String(32), nullable=True),
)

study_variants = sa.Table(
    "study_variants", metadata,
    sa.Column("study_id", sa.String(32), sa.ForeignKey("studies.id", ondelete="CASCADE"),
              primary_key=True),
    sa.Column("position", sa.Integer, primary_key=True),
    sa.Column("job_id", sa.String(32), nullable=False, unique=True),
    sa.Column("overrides", sa.Text, nullable=False),
    sa.Column("held", sa.Boolean, nullable=False, server_default=sa.false()),
)

WAITING = JobStatus.WAITING.value
"""The status of a held variant's job until it is released."""


class UnknownStudyError(UnknownJobError):
    """No study has this id (a 404, like an unknown job)."""

    def __init__(self, study_id: str) -> None:
        super().__init__(study_id)
        self.args = (f"unknown study id {study_id!r}",)


@dataclass(frozen=True)
class StudyVariant:
    position: int
    job_id: str
    overrides: dict[str, Any]
    held: bool


@dataclass(frozen=True)
class Study:
    """A stored study; ``variants`` in variant order."""

    id: str
    name: str
    spec: StudySpec
    created_at: float
    cancel_requested: bool
    base_job_id: str | None
    variants: list[StudyVariant]

    def job_ids(self) -> builtins.list[str]:
        """Every job of the study: the base job (if any) first, then the variants'."""
        base = [self.base_job_id] if self.base_job_id else []
        return base + [v.job_id for v in self.variants]


def _job_row(job_id: str, spec: ProblemSpec, *, held_by: str | None) -> dict[str, Any]:
    """A jobs row as ``SqlJobStore.submit`` writes it; held: waiting."""
    now = time.time()
    return {"id": job_id, "name": spec.name, "spec": spec.model_dump_json(),
            "status": (JobStatus.WAITING if held_by else JobStatus.QUEUED).value,
            "created_at": now, "updated_at": now, "cancel_requested": False,
            "message": f"waiting for the study's base job {held_by}" if held_by else ""}


class StudyStore:
    """Studies in the database of ``jobs`` (a ``SqlJobStore``)."""

    def __init__(self, jobs_store: SqlJobStore) -> None:
        self.jobs = jobs_store

    def create(self, spec: StudySpec) -> Study:
        """Store the study and queue its jobs (see the module docstring for warm
        starts); a named warm-start job must have a recorded iterate (``JobError``)."""
        variants = spec.expand()
        specs = [v.spec for v in variants]
        if isinstance(spec.warm_start, str):
            source, x = warm_source(self.jobs, spec.warm_start)
            specs = [warm_spec(s, source, x) for s in specs]
        study_id = uuid.uuid4().hex[:12]
        base_id = uuid.uuid4().hex[:12] if spec.warm_start is True else None
        ids = [uuid.uuid4().hex[:12] for _ in variants]
        rows = [_job_row(i, s, held_by=base_id) for i, s in zip(ids, specs, strict=True)]
        if base_id is not None:
            base = spec.base.model_copy(update={"name": f"{spec.name} [base]"[:200]})
            rows.insert(0, _job_row(base_id, base, held_by=None))
        with self.jobs._write() as conn:
            conn.execute(sa.insert(studies).values(
                id=study_id, name=spec.name, spec=spec.model_dump_json(),
                created_at=time.time(), cancel_requested=False, base_job_id=base_id))
            conn.execute(sa.insert(jobs), rows)
            conn.execute(sa.insert(study_variants), [
                {"study_id": study_id, "position": v.index, "job_id": jid,
                 "overrides": json.dumps(v.overrides), "held": base_id is not None}
                for v, jid in zip(variants, ids, strict=True)])
        return self.get(study_id)

    def get(self, study_id: str) -> Study:
        found = self._load([study_id] if _plausible(study_id) else [])
        if not found:
            raise UnknownStudyError(study_id)
        study: Study = found[0]
        return study

    def list(self, *, limit: int = 50, offset: int = 0) -> builtins.list[Study]:
        """Studies, newest first."""
        query = sa.select(studies.c.id).order_by(studies.c.seq.desc()).limit(limit) \
            .offset(offset)
        with self.jobs._read() as conn:
            ids = list(conn.execute(query).scalars())
        return self._load(ids)

    def count(self) -> int:
        with self.jobs._read() as conn:
            return int(conn.execute(sa.select(sa.func.count()).select_from(studies))
                       .scalar() or 0)

    def _load(self, ids: builtins.list[str]) -> builtins.list[Study]:
        if not ids:
            return []
        with self.jobs._read() as conn:
            rows = conn.execute(sa.select(studies).where(studies.c.id.in_(ids))).all()
            links = conn.execute(sa.select(study_variants)
                                 .where(study_variants.c.study_id.in_(ids))
                                 .order_by(study_variants.c.position)).all()
        by_study: dict[str, builtins.list[StudyVariant]] = {}
        for link in links:
            by_study.setdefault(link.study_id, []).append(StudyVariant(
                link.position, link.job_id, json.loads(link.overrides), bool(link.held)))
        out = {r.id: Study(r.id, r.name, StudySpec.model_validate_json(r.spec), r.created_at,
                           bool(r.cancel_requested), r.base_job_id, by_study.get(r.id, []))
               for r in rows}
        return [out[i] for i in ids if i in out]

    def study_of(self, job_id: str) -> str | None:
        """The study a job belongs to (as a variant or its base job), if any."""
        with self.jobs._read() as conn:
            found = conn.execute(sa.select(study_variants.c.study_id)
                                 .where(study_variants.c.job_id == job_id)).scalar()
            if found is None:
                found = conn.execute(sa.select(studies.c.id)
                                     .where(studies.c.base_job_id == job_id)).scalar()
        return None if found is None else str(found)

    def cancel(self, study_id: str) -> Study:
        """Cancel every waiting, queued or running job of the study (a held variant is
        never released after this)."""
        study = self.get(study_id)
        with self.jobs._write() as conn:
            conn.execute(sa.update(studies).where(studies.c.id == study_id)
                         .values(cancel_requested=True))
            conn.execute(sa.update(study_variants).where(study_variants.c.study_id == study_id)
                         .values(held=False))
        for job_id in study.job_ids():
            with contextlib.suppress(JobStateError, UnknownJobError):  # ended, or deleted
                self.jobs.request_cancel(job_id)
        return self.get(study_id)

    def delete(self, study_id: str, run_root: Path | None = None) -> None:
        """Delete a study whose jobs are all neither queued nor running, with its jobs
        (``JobStateError`` otherwise, and nothing is deleted)."""
        study = self.get(study_id)
        for job_id in study.job_ids():
            try:
                status = self.jobs.get(job_id).status
            except UnknownJobError:
                continue
            if not status.terminal:  # a held variant waits on its base job, not terminal
                raise JobStateError(study_id, f"study {study_id} has jobs still queued or "
                                    "running; cancel it first")
        for job_id in study.job_ids():
            with contextlib.suppress(UnknownJobError):
                delete_job(self.jobs, job_id, run_root)
        with self.jobs._write() as conn:
            conn.execute(sa.delete(studies).where(studies.c.id == study_id))

    def release_ready(self) -> int:
        """Requeue the held variants whose base job has ended, warm-started from its last
        iterate (its initial guess if it recorded none); returns how many."""
        query = (sa.select(study_variants.c.study_id).where(study_variants.c.held)
                 .distinct())
        with self.jobs._read() as conn:
            waiting = list(conn.execute(query).scalars())
        released = 0
        for study in self._load(waiting):
            released += self._release(study)
        return released

    def _release(self, study: Study) -> int:
        assert study.base_job_id is not None
        try:
            base = self.jobs.get(study.base_job_id)
        except UnknownJobError:
            base = None
        if base is not None and not base.status.terminal:
            return 0
        x = None if base is None else last_iterate(self.jobs, base.id)
        count = 0
        for v in study.variants:
            if not v.held:
                continue
            with self.jobs._write() as conn:  # one releaser per variant
                claimed = conn.execute(sa.update(study_variants).where(
                    study_variants.c.job_id == v.job_id, study_variants.c.held)
                    .values(held=False)).rowcount
            if not claimed:
                continue
            spec = self.jobs.get(v.job_id).problem_spec()
            if x is not None and base is not None:
                spec = warm_spec(spec, base.problem_spec(), x)
            try:
                self.jobs.requeue(v.job_id, spec)
                count += 1
            except (JobError, UnknownJobError):
                pass  # resumed or deleted by hand meanwhile
        return count


def _plausible(study_id: object) -> bool:
    return isinstance(study_id, str) and 0 < len(study_id) <= 32 and "\x00" not in study_id
