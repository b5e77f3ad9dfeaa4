"""A server with a token, a small queue and configured host names: POST and DELETE need
the bearer token (scheme in any case), GET does not; a full queue answers 429 and takes
the job once there is room; only the configured hosts and loopback names are served."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.api.server import Server, follow, tiny_spec

TOKEN = "s3cret-token"


@pytest.fixture(scope="module")
def guarded(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    root: Path = tmp_path_factory.mktemp("guarded")
    srv = Server(root / "data", env={"MSK_API_TOKEN": TOKEN, "MSK_MAX_QUEUED_JOBS": "1",
                                     "MSK_ALLOWED_HOSTS": "msk.example.org, *.lab.example"})
    yield srv.start()
    srv.stop()


def test_mutations_need_the_bearer_token(guarded: Server) -> None:
    with guarded.client() as anonymous, guarded.client(TOKEN) as owner, \
            guarded.client("wrong") as intruder:
        assert anonymous.get("/health").json()["auth_required"] is True
        for client in (anonymous, intruder):
            r = client.post("/jobs", json=tiny_spec(1))
            assert r.status_code == 401 and "Bearer" in r.json()["detail"]
            assert r.headers["www-authenticate"] == "Bearer"
        r = owner.post("/jobs", json=tiny_spec(1))
        assert r.status_code == 201
        job_id = r.json()["id"]
        assert anonymous.post(f"/jobs/{job_id}/cancel").status_code == 401
        assert anonymous.get(f"/jobs/{job_id}").status_code == 200  # reading is open
        follow(anonymous, job_id)


def test_a_full_queue_answers_429(guarded: Server) -> None:
    with guarded.client(TOKEN) as c:
        codes = [c.post("/jobs", json=tiny_spec(1, name=f"q{i}")).status_code
                 for i in range(4)]
        assert codes[0] == 201 and 429 in codes  # at most one waits; the runner takes one
        for job in c.get("/jobs").json()["items"]:
            if job["status"] in ("queued", "running"):
                follow(c, job["id"])


def test_the_scheme_is_any_case_and_the_token_must_match_exactly(guarded: Server) -> None:
    with guarded.client() as c:
        for value, code in ((f"bearer {TOKEN}", 404), (f"BEARER   {TOKEN}", 404),
                            (f"Bearer {TOKEN}", 404), (f"Bearer {TOKEN}x", 401),
                            (f"Bearer {TOKEN[:-1]}", 401), (f"Basic {TOKEN}", 401),
                            ("Bearer", 401), (TOKEN, 401),
                            ("Bearer s3cret-t\u00f6ken", 401)):
            # an unknown job: 404 once the token is accepted, 401 before
            for method, path in (("POST", "/jobs/nosuchjob/cancel"),
                                 ("DELETE", "/jobs/nosuchjob")):
                r = c.request(method, path, headers={"Authorization": value.encode("latin-1")})
                assert r.status_code == code, (value, method, r.text)


def test_with_a_token_the_token_decides_not_the_origin(guarded: Server) -> None:
    with guarded.client(TOKEN) as owner, guarded.client() as anonymous:
        evil = {"Origin": "http://evil.example", "Sec-Fetch-Site": "cross-site"}
        assert owner.post("/jobs/nosuchjob/cancel", headers=evil).status_code == 404
        assert anonymous.post("/jobs/nosuchjob/cancel", headers=evil).status_code == 401


def test_only_the_configured_hosts_and_loopback_names_are_served(guarded: Server) -> None:
    with guarded.client() as c:
        for host, code in (("msk.example.org", 200), ("MSK.example.org:8443", 200),
                           ("a.lab.example", 200), ("lab.example", 400),
                           ("evil.example", 400), ("msk.example.org.evil.example", 400),
                           (f"127.0.0.1:{guarded.port}", 200), ("localhost", 200), ("", 400)):
            assert c.get("/health", headers={"Host": host}).status_code == code, host


def test_a_server_bound_to_every_address_serves_this_machines_names() -> None:
    import socket

    from msk_api.hosts import AllowedHosts, served_hosts

    hosts = served_hosts(None, "0.0.0.0")
    assert {"localhost", "127.0.0.1", "::1", socket.gethostname().lower()} <= set(hosts)
    assert served_hosts(None, "10.1.2.3")[-1] == "10.1.2.3"
    assert served_hosts(["a.example"], "10.1.2.3")[-1] == "a.example"
    guard = AllowedHosts(None, served_hosts(None, "::"))  # type: ignore[arg-type]
    assert guard.allows("[::1]:8000") and not guard.allows("evil.example")
