"""Workers trust no message, and a TLS broker is checked: real Redis, real workers.

A worker started with small budgets refuses, before it builds a model, a message
that anyone on the broker sends over them, and says why; the coordinator's
evaluator turns that into an error naming the budget; the worker goes on serving.
Over a ``rediss://`` broker with a password (the URL in the environment, never on
the worker's command line), a solve's batch runs when the CA is named, and a client
that does not know the CA is refused on both the broker and the result backend.
"""

from __future__ import annotations

import shutil
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import redis
from kombu.exceptions import OperationalError

from msk_services.evaluators import Batch, EvaluationError, LocalEvaluator
from msk_services.spec import ProblemSpec
from msk_worker.celery_app import create_app
from msk_worker.codec import encode_batch
from msk_worker.evaluator import CeleryEvaluator
from msk_worker.local import LocalWorkers, purge_namespace
from msk_worker.settings import TASK_NAME, SettingsError, WorkerSettings
from tests.worker.harness import Cluster, fresh_settings, require_broker


def test_a_worker_refuses_a_message_over_its_budget_whoever_sent_it(
        micro_spec: ProblemSpec, tmp_path: Path) -> None:
    require_broker()
    cluster = Cluster(1, log_dir=tmp_path, settings=fresh_settings(
        max_steps_per_simulation=100, max_simulations_per_message=50))
    try:
        controls = np.full((2, micro_spec.n_unknowns), 0.5)
        # straight onto the queue, as anyone who reaches the broker could
        sent = cluster.app.send_task(TASK_NAME, args=(micro_spec.model_dump_json(),
                                                      encode_batch(Batch(controls))),
                                     queue=cluster.settings.queue)
        out = sent.get(timeout=60)
        assert out["kind"] == "BudgetError", out
        assert "500 integration steps" in out["error"] and "allows 100" in out["error"]
        too_many = ProblemSpec(name="short", nodes=2, node_spacing_s=0.005,
                               time_limit_s=0.01)  # 50 steps: within the step budget
        big = encode_batch(Batch(np.full((51, too_many.n_unknowns), 0.5)))
        out = cluster.app.send_task(TASK_NAME, args=(too_many.model_dump_json(), big),
                                    queue=cluster.settings.queue).get(timeout=60)
        assert out["kind"] == "BudgetError" and "51 simulations" in out["error"]
        out = cluster.app.send_task(TASK_NAME, args=("{", {"controls": 1}),
                                    queue=cluster.settings.queue).get(timeout=60)
        assert set(out) == {"error", "kind"}
        with pytest.raises(EvaluationError, match="MSK_MAX_STEPS_PER_SIMULATION"):
            cluster.evaluator().evaluate(micro_spec, Batch(controls))
        log = (tmp_path / "worker-0.log").read_text()
        assert "succeeded" in log and "Traceback" not in log  # refused, not crashed
        assert cluster.app.control.ping(timeout=2.0)  # still serving
    finally:
        cluster.close()


def _openssl(*args: str, cwd: Path) -> None:
    subprocess.run(["openssl", *args], cwd=cwd, check=True, capture_output=True)


@pytest.fixture(scope="module")
def tls_redis(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[int, Path, str]]:
    """A redis-server of its own on TLS only, with a password and a CA made here:
    (port, CA file, password)."""
    exe, openssl = shutil.which("redis-server"), shutil.which("openssl")
    if exe is None or openssl is None:
        pytest.skip("needs redis-server (built with TLS) and openssl")
    d = tmp_path_factory.mktemp("tls")
    _openssl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", "ca.key", "-out",
             "ca.pem", "-days", "1", "-subj", "/CN=msk-test-ca", cwd=d)
    _openssl("req", "-newkey", "rsa:2048", "-nodes", "-keyout", "server.key", "-out",
             "server.csr", "-subj", "/CN=127.0.0.1", cwd=d)
    (d / "ext.cnf").write_text("subjectAltName=IP:127.0.0.1\n")
    _openssl("x509", "-req", "-in", "server.csr", "-CA", "ca.pem", "-CAkey", "ca.key",
             "-CAcreateserial", "-out", "server.pem", "-days", "1", "-extfile", "ext.cnf",
             cwd=d)
    from tests.api.server import free_port

    port, password = free_port(), "pw-" + d.name
    conf = d / "redis.conf"  # the password in a file, not on redis-server's command line
    conf.write_text(f"port 0\ntls-port {port}\nbind 127.0.0.1\ntls-cert-file {d}/server.pem\n"
                    f"tls-key-file {d}/server.key\ntls-ca-cert-file {d}/ca.pem\n"
                    f"tls-auth-clients no\nrequirepass {password}\nsave \"\"\n"
                    "appendonly no\n")
    proc = subprocess.Popen([exe, str(conf)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    settings = WorkerSettings(broker_url=_url(port, password, d / "ca.pem"))
    try:
        # until it answers, not a number of tries: a refused connection returns at once,
        # and 100 of them passed before redis-server was listening on a fast host
        deadline = time.monotonic() + 30.0
        while True:
            try:
                settings.check_broker(timeout_s=0.5)
                break
            except SettingsError:
                if proc.poll() is not None:
                    pytest.skip("redis-server did not start on TLS (built without it?)")
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.05)
        yield port, d / "ca.pem", password
    finally:
        proc.terminate()
        proc.wait(10)


def _url(port: int, password: str, ca: Path | None) -> str:
    query = f"?ssl_ca_certs={ca}" if ca is not None else ""
    return f"rediss://:{password}@127.0.0.1:{port}/0{query}"


def test_a_tls_broker_without_the_ca_is_refused_on_both_sides(
        tls_redis: tuple[int, Path, str]) -> None:
    port, _ca, password = tls_redis
    app = create_app(WorkerSettings(broker_url=_url(port, password, None)))
    try:
        with pytest.raises(OperationalError, match="CERTIFICATE_VERIFY_FAILED"):
            app.connection_for_write().ensure_connection(max_retries=0)
        with pytest.raises(redis.ConnectionError, match="CERTIFICATE_VERIFY_FAILED"):
            app.backend.client.ping()
    finally:
        app.close()
    with pytest.raises(SettingsError, match=r"rediss://:\*\*\*@"):  # the password redacted
        WorkerSettings(broker_url=_url(port, password, None)).check_broker(timeout_s=2.0)


def test_a_batch_runs_over_a_tls_broker_with_the_password_from_the_environment(
        tls_redis: tuple[int, Path, str], micro_spec: ProblemSpec, tmp_path: Path) -> None:
    port, ca, password = tls_redis
    settings = WorkerSettings(broker_url=_url(port, password, ca),
                              queue="msk-tls", namespace="msk-tls")
    with LocalWorkers(settings, 1, log_dir=tmp_path) as workers:
        app = create_app(settings)
        try:
            workers.wait_ready(app)
            argv = Path(f"/proc/{workers.procs[0].pid}/cmdline").read_bytes()
            assert password.encode() not in argv  # it came through MSK_BROKER_URL
            rng = np.random.default_rng(3)
            batch = Batch(rng.uniform(0.0, 1.0, (4, micro_spec.n_unknowns)))
            remote = CeleryEvaluator(app, workers=1).evaluate(micro_spec, batch)
            local = LocalEvaluator(1).evaluate(micro_spec, batch)
            assert [e.outcome for e in remote] == [e.outcome for e in local]
        finally:
            app.close()
            purge_namespace(settings)
