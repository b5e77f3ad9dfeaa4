"""The pieces of distributed evaluation that need no broker: payloads, settings,
message sizing, the task body."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from msk_services.evaluators import Batch, Evaluation
from msk_services.problem import Outcome
from msk_services.spec import ProblemSpec
from msk_worker.celery_app import create_app
from msk_worker.codec import (
    CODEC_VERSION,
    CodecVersionError,
    decode_batch,
    decode_evaluations,
    encode_batch,
    encode_evaluations,
)
from msk_worker.evaluator import CeleryEvaluator
from msk_worker.settings import SettingsError, WorkerSettings
from msk_worker.tasks import Budget, evaluate_payload


def _outcome(**kw: object) -> Outcome:
    base: dict[str, object] = dict(objective=0.1, jump_height_m=0.11, penalty=0.01,
                                   liftoff_time_s=0.3, peak_vgrf_n=1500.0, status="liftoff",
                                   message="lift-off at t = 0.3 s", steps=1500)
    return Outcome(**{**base, **kw})  # type: ignore[arg-type]


def test_payloads_are_json_and_exact_to_the_bit() -> None:
    import json

    rng = np.random.default_rng(1)
    saved = rng.standard_normal((4, 7))
    evs = [Evaluation(_outcome(objective=float(rng.random()) / 3), saved),
           Evaluation(_outcome(objective=-np.inf, liftoff_time_s=None, status="diverged",
                               message="diverged at t = 0.1 s")),
           Evaluation(_outcome(jump_height_m=5e-324, steps=0, countermovement_m=0.0301))]
    back = decode_evaluations(json.loads(json.dumps(encode_evaluations(evs))))
    assert [e.outcome for e in back] == [e.outcome for e in evs]
    assert np.array_equal(back[0].saved_states, saved) and back[1].saved_states is None
    batch = Batch(rng.random((5, 3)), rng.random((5, 2)), np.arange(5.0), None, rng.random(5),
                  save_states=True, start_com_min=np.array([0.8, np.inf, 0.7, 0.6, 0.5]))
    part = decode_batch(json.loads(json.dumps(encode_batch(batch, np.array([4, 1])))))
    assert np.array_equal(part.controls, batch.controls[[4, 1]])
    assert np.array_equal(part.start_states, batch.start_states[[4, 1]])  # type: ignore[index]
    assert np.array_equal(part.start_com_min, [0.5, np.inf])  # type: ignore[arg-type]
    assert part.start_penalty is None and part.save_states


def test_a_payload_of_another_release_is_refused_by_name() -> None:
    """Batches and results carry the codec's version; one without it (before
    countermovement_m, version 1) or of another is refused naming both versions, not
    misread (a saved-state row of the old layout would shift every state entry)."""
    batch = encode_batch(Batch(np.zeros((1, 3))))
    result = encode_evaluations([Evaluation(_outcome())])
    assert batch["codec"] == result["codec"] == CODEC_VERSION
    for p, decode, what in ((batch, decode_batch, "batch"), (result, decode_evaluations,
                                                             "result")):
        old = {k: v for k, v in p.items() if k != "codec"}
        with pytest.raises(CodecVersionError, match=f"{what} payload of codec version 1, "
                           f"this process reads {CODEC_VERSION}"):
            decode(old)  # type: ignore[operator]
        with pytest.raises(CodecVersionError, match="version 99"):
            decode({**p, "codec": 99})  # type: ignore[operator]


def test_settings_come_from_the_environment_and_name_what_is_wrong() -> None:
    s = WorkerSettings.from_env({"MSK_BROKER_URL": "redis://h:1/2", "MSK_QUEUE": "q",
                                 "MSK_WORKER_THREADS": "3", "MSK_NAMESPACE": "ns"},
                                broker_url=None)
    assert (s.broker_url, s.backend_url, s.queue, s.threads) == ("redis://h:1/2",) * 2 + ("q", 3)
    assert WorkerSettings.from_env(s.to_env()) == s
    assert WorkerSettings.from_env({}, broker_url="redis://x:6379/0").broker_url == \
        "redis://x:6379/0"
    with pytest.raises(SettingsError, match="MSK_WORKER_THREADS"):
        WorkerSettings.from_env({"MSK_WORKER_THREADS": "many"})
    with pytest.raises(SettingsError, match="broker_url"):
        WorkerSettings(broker_url="amqp://guest@localhost//")
    with pytest.raises(SettingsError, match="visibility_timeout_s"):
        WorkerSettings(task_time_limit_s=2000.0, visibility_timeout_s=3600.0)


def test_celery_is_configured_for_json_late_acks_and_one_message_at_a_time() -> None:
    conf = create_app(WorkerSettings(namespace="ns")).conf
    assert conf.task_serializer == conf.result_serializer == "json"
    assert list(conf.accept_content) == ["json"]
    assert conf.task_acks_late and conf.worker_prefetch_multiplier == 1
    assert conf.task_time_limit * 2 <= conf.broker_transport_options["visibility_timeout"]
    assert conf.task_soft_time_limit < conf.task_time_limit and conf.result_expires > 0
    assert conf.broker_transport_options["global_keyprefix"] == "ns:"
    assert conf.result_backend_transport_options["global_keyprefix"] == "ns:"


def test_messages_interleave_the_batch_and_carry_enough_work() -> None:
    ev = CeleryEvaluator(create_app(WorkerSettings()), workers=4, message_s=2.0)
    first = ev.split(10)
    assert len(first) == 4  # no cost known yet: one message per worker
    ev._sim_s, ev._threads = 0.05, 2  # 0.05 thread-seconds a simulation, 2 threads a worker
    parts = ev.split(432)
    assert np.array_equal(np.sort(np.concatenate(parts)), np.arange(432))
    assert all(np.all(np.diff(p) == len(parts)) for p in parts)  # interleaved
    least = math.ceil(2.0 * 2 / 0.05)
    assert all(len(p) >= least for p in parts) and len(parts) == 432 // least
    ev._sim_s = 0.5  # dear simulations: at most two messages per worker
    assert len(ev.split(432)) == 8
    assert [len(p) for p in ev.split(1)] == [1]


def test_the_task_reports_a_bad_batch_instead_of_failing() -> None:
    out = evaluate_payload('{"nodes": 1}', encode_batch(Batch(np.zeros((1, 27)))), threads=1)
    assert out["kind"] == "ValidationError" and "nodes" in out["error"]


def test_an_unreachable_broker_is_named_without_its_password() -> None:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # closed once the block ends: nothing listens there
    settings = WorkerSettings(broker_url=f"redis://user:secret@127.0.0.1:{port}/0")
    with pytest.raises(SettingsError, match=rf"broker at redis://user:\*\*\*@127.0.0.1:{port}/0"):
        settings.check_broker(timeout_s=0.5)


def _micro() -> ProblemSpec:
    return ProblemSpec(name="micro", nodes=2, node_spacing_s=0.05, time_limit_s=0.1)


@pytest.mark.parametrize(("batch", "budget", "says"), [
    (encode_batch(Batch(np.full((2, 54), 0.5))), Budget(100, 10), "500 integration steps"),
    (encode_batch(Batch(np.full((11, 54), 0.5))), Budget(15_000, 10), "11 simulations"),
    (encode_batch(Batch(np.full((2, 27), 0.5))), Budget(), "shape (nsim, 54), got (2, 27)"),
    ({"controls": {"shape": [2, 54], "b64": "AAAA"}}, Budget(), "does not match"),
    ({"controls": {"shape": [10**9, 54], "b64": "AAAA"}}, Budget(), "10**9"),
    ({"controls": {"shape": "x", "b64": ""}}, Budget(), "shape"),
    ({"controls": "x"}, Budget(), ""),
    ({}, Budget(), "controls"),
])
def test_a_message_over_the_budget_or_malformed_is_refused_with_a_reason(
        batch: dict[str, object], budget: Budget, says: str) -> None:
    out = evaluate_payload(_micro().model_dump_json(), batch, threads=1, budget=budget)
    assert set(out) == {"error", "kind"}, out
    assert says.replace("10**9", str(10**9)) in out["error"], out
    if "integration steps" in says:
        assert out["kind"] == "BudgetError" and "MSK_MAX_STEPS_PER_SIMULATION" in out["error"]
    assert evaluate_payload("not json", batch, threads=1)["kind"] == "ValidationError"
    assert evaluate_payload(b"{}", "x", threads=1)["kind"] == "BudgetError"  # type: ignore[arg-type]


def test_the_budgets_come_from_the_environment() -> None:
    s = WorkerSettings.from_env({"MSK_MAX_STEPS_PER_SIMULATION": "100",
                                 "MSK_MAX_SIMULATIONS_PER_MESSAGE": "7"})
    assert (s.max_steps_per_simulation, s.max_simulations_per_message) == (100, 7)
    assert WorkerSettings.from_env(s.to_env()) == s
    with pytest.raises(SettingsError, match="max_steps_per_simulation"):
        WorkerSettings(max_steps_per_simulation=0)
    ev = CeleryEvaluator(create_app(s), workers=1, max_message_sims=7)
    parts = ev.split(50)
    assert max(len(p) for p in parts) <= 7
    assert np.array_equal(np.sort(np.concatenate(parts)), np.arange(50))
    assert CeleryEvaluator.connect(s).max_message_sims == 7


def test_a_tls_broker_checks_certificates_unless_told_otherwise() -> None:
    import ssl

    conf = create_app(WorkerSettings(broker_url="rediss://h:6380/0")).conf
    assert conf.broker_use_ssl == {"ssl_cert_reqs": ssl.CERT_REQUIRED}
    assert conf.redis_backend_use_ssl == {"ssl_cert_reqs": ssl.CERT_REQUIRED}
    url = "rediss://:pw@h:6380/0?ssl_ca_certs=/etc/ca.pem&ssl_cert_reqs=optional"
    conf = create_app(WorkerSettings(broker_url=url, result_backend="redis://h:6379/1")).conf
    assert conf.broker_use_ssl == {"ssl_cert_reqs": ssl.CERT_OPTIONAL,
                                   "ssl_ca_certs": "/etc/ca.pem"}
    assert not conf.get("redis_backend_use_ssl")
    assert not create_app(WorkerSettings()).conf.get("broker_use_ssl")
    with pytest.raises(SettingsError, match="ssl_cert_reqs"):
        WorkerSettings(broker_url="rediss://h:6380/0?ssl_cert_reqs=maybe")


def test_a_message_on_a_shared_queue_is_not_late_for_waiting_behind_other_jobs() -> None:
    from msk_worker.evaluator import _Message

    def lateness(shared_by: int) -> float:
        ev = CeleryEvaluator(create_app(WorkerSettings()), workers=2, shared_by=shared_by)
        ev._sim_s, ev._largest = 0.1, 216  # a quick job's gradient: 216 simulations
        return ev._lateness(_Message(np.arange(1), {}))

    alone, shared = lateness(1), lateness(4)
    assert alone == 10.0  # min_late_s: a nominal simulation alone on the queue
    # behind three other jobs' 216-simulation batches on 2 workers: 3 * 10.8 s, times 3
    assert shared == pytest.approx(3.0 * (0.1 + 3 * 216 * 0.1 / 2))


def test_a_resend_after_a_broker_outage_does_not_spend_the_messages_attempts(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """A broker that comes back empty may resend every pending message, as often as
    it restarts; only late and failed resends count against max_attempts."""
    from msk_worker import evaluator as evaluator_module
    from msk_worker.evaluator import WorkersUnavailableError, _Message

    sent: list[int] = []

    class Group:
        def __init__(self, sigs: list[Any]) -> None:
            self.sigs = sigs

        def apply_async(self) -> None:
            sent.append(len(self.sigs))

    monkeypatch.setattr(evaluator_module, "group", Group)
    ev = CeleryEvaluator(create_app(WorkerSettings()), workers=1, max_attempts=3)
    m = _Message(np.arange(2), {})
    owner: dict[str, _Message] = {}
    ev._send("{}", [m], owner)
    for _ in range(5):
        ev._resend("{}", m, owner, why="lost", count=False)
    ev._resend("{}", m, owner, why="late")
    ev._resend("{}", m, owner, why="late")
    assert (m.charged, len(m.attempts), len(owner), sent) == (3, 8, 8, [1] * 8)
    with pytest.raises(WorkersUnavailableError, match="was late 3 times"):
        ev._resend("{}", m, owner, why="late")
    assert len(sent) == 8 and ev.stats.resubmitted == 7


def test_replies_carry_the_workers_numerics_and_a_mix_is_logged(
        caplog: pytest.LogCaptureFixture) -> None:
    """Every reply names its worker's numerics fingerprint; the evaluator keeps the set it
    has seen and warns once when it holds two (iterates no longer bit-reproducible)."""
    from msk_model.fingerprint import numerics_fingerprint

    spec = ProblemSpec(name="n", nodes=2, node_spacing_s=0.1, time_limit_s=0.05)
    batch = encode_batch(Batch(np.full((1, spec.n_unknowns), 0.3)))
    reply = evaluate_payload(spec.model_dump_json(), batch, threads=1)
    assert reply["numerics"] == numerics_fingerprint()
    ev = CeleryEvaluator(create_app(WorkerSettings()), workers=2)
    with caplog.at_level("WARNING", logger="msk_worker.evaluator"):
        ev._learn(reply, 1)
        ev._learn(reply, 1)
        assert ev.stats.numerics == {reply["numerics"]} and not caplog.records
        ev._learn({**reply, "numerics": "0123456789ab"}, 1)
        ev._learn({**reply, "numerics": "0123456789ab"}, 1)
    assert ev.stats.numerics == {reply["numerics"], "0123456789ab"}
    assert len(caplog.records) == 1
    assert "no longer bit-reproducible" in caplog.records[0].getMessage()
