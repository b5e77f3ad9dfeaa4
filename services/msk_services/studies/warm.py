"""Warm starts: a variant's initial guess from another job's iterate.

The iterate of a job is its unknowns x (nodes * muscles per node, in [0, 1]); a variant
with other nodes, node spacing or symmetry gets it resampled: linear interpolation in
time per muscle (held constant past the source's last node), both sides from the right
for a symmetric source, the right side for a symmetric target.
"""

from __future__ import annotations

import numpy as np

from msk_services.jobs import JobError, JobStore
from msk_services.spec import InitialGuess, ProblemSpec


def node_table(spec: ProblemSpec, x: np.ndarray) -> np.ndarray:
    """The (nodes, 54) excitations of unknowns ``x`` of ``spec``."""
    u = np.asarray(x, dtype=np.float64).reshape(spec.nodes, spec.muscles_per_node)
    return np.concatenate([u, u], axis=1) if spec.symmetric else u


def warm_spec(target: ProblemSpec, source: ProblemSpec, x: np.ndarray) -> ProblemSpec:
    """``target`` whose initial guess is ``source``'s unknowns ``x``, resampled to it (the
    target's own perturbation, if any, still applies on top)."""
    table = node_table(source, x)
    if target.nodes != source.nodes or target.node_spacing_s != source.node_spacing_s:
        t_src, t_dst = source.node_times(), target.node_times()
        table = np.stack([np.interp(t_dst, t_src, table[:, j])
                          for j in range(table.shape[1])], axis=1)
    if target.symmetric:
        table = table[:, :27]
    values = np.clip(table, 0.0, 1.0).tolist()
    guess = InitialGuess.model_validate(
        {**target.initial_guess.model_dump(), "kind": "values", "values": values})
    return target.model_copy(update={"initial_guess": guess})


def last_iterate(store: JobStore, job_id: str) -> np.ndarray | None:
    """The iterate of the job's last recorded iteration (None: it recorded none)."""
    records = store.iterations(job_id)
    for record in reversed(records):
        x = store.iterate(job_id, record.iteration)
        if x is not None:
            return x
    return None


def warm_source(store: JobStore, job_id: str) -> tuple[ProblemSpec, np.ndarray]:
    """The spec and last iterate of a named job (``JobError`` if it has none)."""
    job = store.get(job_id)
    x = last_iterate(store, job_id)
    if x is None:
        raise JobError(f"warm_start: job {job_id} has no recorded iterate to start from")
    spec = job.problem_spec()
    if x.size != spec.n_unknowns:
        raise JobError(f"warm_start: job {job_id}'s iterate has {x.size} values, not "
                       f"{spec.n_unknowns}")
    return spec, x
