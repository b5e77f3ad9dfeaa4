"""The API's response and request bodies (docs/api.md), as pydantic models."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from msk_services.iteration import Iteration as IterationRecord
from msk_services.jobs import Job, JobProgress, JobStatus
from msk_services.results import never_left_ground
from msk_services.spec import ProblemSpec


class JobSummary(BaseModel):
    id: str
    name: str
    status: JobStatus
    created_at: float
    started_at: float | None
    finished_at: float | None
    updated_at: float | None
    message: str
    error: str | None = Field(description="why it failed, or why its record is invalid")
    cancel_requested: bool
    owner: str | None
    iterations_done: int = Field(description="iterations recorded so far")
    max_iterations: int = Field(description="the job's iteration budget (0: invalid)")
    n_unknowns: int
    best_jump_height_m: float | None = Field(description="best of the recorded iterations")
    no_liftoff: bool = Field(False, description="its result never left the ground within "
                                                "its time limit: its height is no jump")
    last_objective: float | None
    seconds_per_iteration: float | None
    eta_s: float | None = Field(description="running jobs: upper bound from the budget")

    @classmethod
    def of(cls, job: Job, progress: JobProgress | None) -> JobSummary:
        spec = _spec_of(job)
        budget = spec.optimizer.max_iterations if spec is not None else 0
        done = progress.iterations_done if progress else 0
        last = progress.last_iteration if progress else 0
        per_it = progress.mean_iteration_s if progress else None
        eta = None
        if job.status is JobStatus.RUNNING and per_it is not None:
            eta = max(0, budget - last) * per_it
        return cls(id=job.id, name=job.name, status=job.status, created_at=job.created_at,
                   started_at=job.started_at, finished_at=job.finished_at,
                   updated_at=job.updated_at, message=job.message, error=job.error,
                   cancel_requested=job.cancel_requested, owner=job.owner,
                   iterations_done=done, max_iterations=budget,
                   n_unknowns=spec.n_unknowns if spec is not None else 0,
                   best_jump_height_m=progress.best_jump_height_m if progress else None,
                   no_liftoff=job.result is not None and never_left_ground(job.result),
                   last_objective=progress.last_objective if progress else None,
                   seconds_per_iteration=per_it,
                   eta_s=eta)


def _spec_of(job: Job) -> ProblemSpec | None:
    """The job's spec; None for an invalid job (its record does not parse)."""
    if job.status is JobStatus.INVALID:
        return None
    return job.problem_spec()


class JobDetail(JobSummary):
    spec: ProblemSpec | None = Field(description="null when the job is invalid")
    result: dict[str, Any] | None

    @classmethod
    def of_job(cls, job: Job, progress: JobProgress | None) -> JobDetail:
        summary = JobSummary.of(job, progress)
        return cls(**summary.model_dump(), spec=_spec_of(job), result=job.result)


class JobPage(BaseModel):
    items: list[JobSummary]
    total: int
    limit: int
    offset: int


class Iteration(BaseModel):
    """``msk_services.iteration.Iteration.to_json()``, field for field (a test holds the
    two equal); null where a number is not finite or was not recorded."""

    model_config = ConfigDict(extra="forbid")

    iteration: int
    objective: float | None = Field(None, description="-f, to be maximized (m)")
    f: float | None = None
    decrease: float | None = None
    step_norm: float | None = None
    trust_radius: float | None = None
    rho: float | None = None
    violation: float | None = None
    projected_gradient: float | None = None
    gradient_s: float | None = None
    wall_s: float | None = None
    max_iterations: int | None = None
    jump_height_m: float | None = None
    liftoff_time_s: float | None = None
    penalty: float | None = None
    iteration_s: float | None = None
    sim_s: float | None = None
    optimizer_s: float | None = None
    sims: int | None = None
    node_start_saving: float | None = None
    invalid: str | None = Field(None, description="why a stored record did not parse")

    @classmethod
    def of(cls, record: IterationRecord) -> Iteration:
        return cls(**record.to_json())


class IterationPage(BaseModel):
    items: list[Iteration]


class IterateOut(BaseModel):
    iteration: int
    iterate: list[float] = Field(description="the unknowns after this iteration, in [0, 1]")


class ComparisonRow(BaseModel):
    metric: str
    unit: str
    result: str
    paper: str
    subjects: str
    within: str
    source: str


class ResultOut(BaseModel):
    summary: dict[str, Any]
    comparison: list[ComparisonRow]
    no_liftoff: str | None = Field(
        None, description="set when the result never left the ground within its time "
                          "limit: why its height is no jump (results.no_liftoff_text)")


class ExportItem(BaseModel):
    name: str
    url: str
    media_type: str


class ExportList(BaseModel):
    items: list[ExportItem]


class ResumeRequest(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)

    max_iterations: int | None = Field(None, ge=1, le=100_000,
                                       description="a new iteration budget")


class Worker(BaseModel):
    name: str
    kind: Literal["local", "celery"]
    concurrency: int
    threads: int
    active_tasks: int
    busy: float = Field(ge=0.0, le=1.0)
    processed: int | None
    numerics: str | None = Field(
        None, description="fingerprint of the worker's floating point: workers that differ "
                          "give valid but not bit-identical results (null: not yet known)")


class WorkerList(BaseModel):
    mode: Literal["embedded", "distributed"]
    workers: list[Worker]
    error: str | None = None
    numerics_agree: bool = Field(
        True, description="false when two workers report different numerics fingerprints")


class StatusList(BaseModel):
    statuses: list[JobStatus] = Field(description="every job status")
    resumable: list[JobStatus] = Field(description="those POST /jobs/{id}/resume accepts")
    terminal: list[JobStatus] = Field(description="those of a finished job")


class Health(BaseModel):
    status: Literal["ok"]
    mode: Literal["embedded", "distributed"]
    database: str
    auth_required: bool
    version: str
    jobs: dict[str, int]


class Example(BaseModel):
    name: str
    spec: ProblemSpec


class ExampleList(BaseModel):
    items: list[Example]


class ConstraintQuantity(BaseModel):
    """A quantity a spec's ``constraints`` may bound, and the range its bounds may take."""

    quantity: str
    unit: str
    description: str
    min: float
    max: float


class ModelInfo(BaseModel):
    muscles: list[str]
    coordinates: list[str]
    defaults: ProblemSpec
    constraints: list[ConstraintQuantity]
