"""Every way issue 11 broke ``msk serve``, as a regression test over real HTTP on SQLite
and PostgreSQL: a poison spec, non-finite numbers, out-of-range parameters and
headers, cross-site writes, foreign hosts, coerced types, oversized and undecodable
bodies, bidirectional names, and rows an older version wrote that no longer parse.
Each case also checks that a finished job and its iterations, recorded before any
case ran, are still there unchanged."""

from __future__ import annotations

import json
import math
import time
from collections.abc import Iterator
from typing import Any

import httpx
import pytest
import sqlalchemy as sa

from msk_services.sqlstore import SqlJobStore, iterations, jobs
from tests.api.server import Server, follow, strict_json, tiny_spec

POISON = {"name": "poison", "nodes": 2, "optimizer": {"max_iterations": 1, "ftol": "Infinity"}}
CROSS_SITE = {"Origin": "http://evil.example", "Sec-Fetch-Site": "cross-site"}

# every float of the spec (a path into it), with the value a test may put there
FLOAT_FIELDS: list[tuple[str, ...]] = [
    ("node_spacing_s",), ("time_limit_s",), ("penalty_weight",),
    ("model", "tau_rise_s"), ("model", "tau_fall_s"), ("model", "timestep_s"),
    ("model", "mtp_stiffness_nm_per_rad"), ("model", "mtp_damping_nms_per_rad"),
    ("model", "force_length_width"), ("model", "toe_spring_offset_m"),
    ("model", "strength_scale", "VAS"),
    ("model", "ground", "mu"), ("model", "ground", "kh"),
    ("optimizer", "gtol"), ("optimizer", "ftol"), ("optimizer", "xtol"),
    ("optimizer", "fd_step"), ("optimizer", "fd_min_step"), ("optimizer", "trust_radius"),
    ("optimizer", "max_trust_radius"), ("initial_guess", "value"),
    ("initial_guess", "perturbation"), ("initial_guess", "values", 0, 0),
    ("constraints", 0, "lower"), ("constraints", 0, "upper"), ("excitation_bounds", 0, "from_s"),
    ("excitation_bounds", 0, "to_s"), ("excitation_bounds", 0, "lower"),
    ("excitation_bounds", 0, "upper"),
]


def with_value(path: tuple[str | int, ...], value: Any) -> dict[str, Any]:
    """A tiny spec with ``value`` at ``path`` (lists made as the path needs)."""
    spec: dict[str, Any] = tiny_spec(1, name="nonfinite")
    if path[0] == "initial_guess" and "values" in path:
        spec["initial_guess"] = {"kind": "values", "values": [[0.5] * 27] * 2}
    if path[0] == "constraints":
        spec["constraints"] = [{"quantity": "liftoff_time_s", "lower": 0.1, "upper": 0.5}]
    if path[0] == "excitation_bounds":
        spec["excitation_bounds"] = [{"muscle": "GAS", "from_s": 0.0, "to_s": 0.15,
                                      "lower": 0.0, "upper": 0.5}]
    node: Any = spec
    for key in path[:-1]:
        node = node[key] if isinstance(key, int) else node.setdefault(key, {})
    node[path[-1]] = value
    return spec


def post_raw(c: httpx.Client, body: bytes, **headers: str) -> httpx.Response:
    return c.post("/jobs", content=body, headers={"content-type": "application/json",
                                                   **headers})


def locs(response: httpx.Response) -> list[list[Any]]:
    return [e["loc"] for e in strict_json(response)["detail"]]


def snapshot(c: httpx.Client, job_id: str) -> dict[str, Any]:
    """What must never change about a finished job: its record, iterations, iterates."""
    its = c.get(f"/jobs/{job_id}/iterations").json()["items"]
    return {"detail": c.get(f"/jobs/{job_id}").json(), "iterations": its,
            "iterates": [c.get(f"/jobs/{job_id}/iterations/{r['iteration']}").json()
                         for r in its]}


@pytest.fixture(scope="module")
def witness(server: Server) -> str:
    """A job run to its end before the cases, with its iteration recorded."""
    with server.client() as c:
        job_id = str(c.post("/jobs", json=tiny_spec(1, name="witness")).json()["id"])
        assert follow(c, job_id)[-1].data["status"] == "iteration_limit"
        return job_id


@pytest.fixture
def intact(server: Server, witness: str) -> Iterator[httpx.Client]:
    """A client; after the test, the witness job reads exactly as before and every
    listing answers 200."""
    with server.client() as c:
        before = snapshot(c, witness)
        assert len(before["iterations"]) == 1
        yield c
        assert snapshot(c, witness) == before
        for params in ({}, {"status": "iteration_limit"}, {"status": "queued"},
                       {"status": "invalid"}, {"limit": 500}):
            r = c.get("/jobs", params=params)
            assert r.status_code == 200, (params, r.text)
            strict_json(r)
        listed = c.get("/jobs", params={"status": "iteration_limit", "limit": 500}).json()
        assert witness in [j["id"] for j in listed["items"]]
        assert c.get("/health").json()["status"] == "ok"


def test_the_poison_spec_is_refused_and_nothing_is_stored(intact: httpx.Client) -> None:
    c = intact
    total = c.get("/jobs").json()["total"]
    r = c.post("/jobs", json=POISON)
    assert r.status_code == 422 and ["body", "optimizer", "ftol"] in locs(r)
    literal = json.dumps(POISON).replace('"Infinity"', "Infinity").encode()
    r = post_raw(c, literal)
    assert r.status_code == 422, r.text
    (entry,) = strict_json(r)["detail"]
    assert entry["loc"] == ["body", "optimizer", "ftol"] and entry["input"] == "Infinity"
    assert c.get("/jobs").json()["total"] == total


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf], ids=["nan", "inf", "-inf"])
@pytest.mark.parametrize("path", FLOAT_FIELDS, ids=[".".join(map(str, p)) for p in FLOAT_FIELDS])
def test_non_finite_numbers_are_refused_naming_the_field(intact: httpx.Client,
                                                         path: tuple[str | int, ...],
                                                         value: float) -> None:
    body = json.dumps(with_value(path, value), allow_nan=True).encode()
    r = post_raw(intact, body)
    assert r.status_code == 422, r.text
    detail = strict_json(r)["detail"]  # the echo of the NaN is JSON too
    loc = ["body", *path]
    hits = [e for e in detail if e["loc"][:len(loc)] == loc or e["loc"] == loc[:-1]]
    assert hits, detail
    if hits[0]["loc"] == loc:
        assert hits[0]["input"] in ("NaN", "Infinity", "-Infinity")


def test_types_are_not_coerced(intact: httpx.Client) -> None:
    for change, loc in (({"nodes": "8"}, ["body", "nodes"]),
                        ({"symmetric": "yes"}, ["body", "symmetric"]),
                        ({"nodes": 8.0}, ["body", "nodes"]),
                        ({"penalty_weight": "0.001"}, ["body", "penalty_weight"]),
                        ({"optimizer": {"max_iterations": True}},
                         ["body", "optimizer", "max_iterations"]),
                        ({"model": {"ligaments": 1}}, ["body", "model", "ligaments"])):
        r = intact.post("/jobs", json={**tiny_spec(1), **change})
        assert r.status_code == 422 and loc in locs(r), (change, r.text)
    r = intact.post("/jobs/nosuchjob/resume", json={"max_iterations": "8"})
    assert r.status_code == 422


def test_bounds_hold_where_a_limit_makes_sense(intact: httpx.Client) -> None:
    for change, loc in (
            ({"optimizer": {"ftol": 1e300}}, ["body", "optimizer", "ftol"]),
            ({"optimizer": {"gtol": 10.0}}, ["body", "optimizer", "gtol"]),
            ({"model": {"ground": {"mu": 1e9}}}, ["body", "model", "ground"]),
            ({"model": {"tau_rise_s": 1e-300}}, ["body", "model", "tau_rise_s"]),
            ({"constraints": [{"quantity": "peak_vgrf_n", "upper": 1e300}]},
             ["body", "constraints", 0]),
            ({"initial_guess": {"kind": "values", "values": [[0.5] * 27] * 65}},
             ["body", "initial_guess", "values"])):
        r = intact.post("/jobs", json={**tiny_spec(1), **change})
        assert r.status_code == 422 and loc in [x[:len(loc)] for x in locs(r)], (change, r.text)


def test_query_parameters_and_headers_are_parsed_defensively(intact: httpx.Client,
                                                             witness: str) -> None:
    c = intact
    for path, params in ((f"/jobs/{witness}/iterations", {"after": 2**63}),
                         (f"/jobs/{witness}/iterations", {"after": -2}),
                         (f"/jobs/{witness}/iterations", {"after": "1e3"}),
                         (f"/jobs/{witness}/iterations/{2**63}", {}),
                         (f"/jobs/{witness}/events", {"after": 2**63}),
                         (f"/jobs/{witness}/trajectory", {"fps": 1000}),
                         (f"/jobs/{witness}/trajectory", {"fps": "nan"}),
                         (f"/jobs/{witness}/trajectory", {"fps": "inf"}),
                         (f"/jobs/{witness}/trajectory", {"fps": 0}),
                         ("/jobs", {"limit": 10**30}), ("/jobs", {"offset": -1}),
                         ("/jobs", {"status": "INVALID"})):
        r = c.get(path, params=params)
        assert r.status_code == 422, (path, params, r.status_code, r.text)
        strict_json(r)
    assert c.get(f"/jobs/{witness}/trajectory", params={"fps": 500}).status_code == 200
    for value in ("--5", "abc", "1e3", "99999999999999999999", "", "0 0", "+1"):
        seen = follow(c, witness, last_event_id=value)
        assert [e.event for e in seen] == ["status", "iteration", "end"], value
    assert [e.event for e in follow(c, witness, last_event_id=1)] == ["status", "end"]


def test_cross_site_writes_are_refused_and_same_origin_ones_pass(server: Server,
                                                                 intact: httpx.Client) -> None:
    c = intact
    total = c.get("/jobs").json()["total"]
    own = {"Origin": server.url, "Sec-Fetch-Site": "same-origin"}
    for headers in (CROSS_SITE, {"Origin": "http://evil.example"}, {"Origin": "null"},
                    {"Sec-Fetch-Site": "same-site"}, {"Sec-Fetch-Site": "cross-site"},
                    {"Origin": server.url.replace("127.0.0.1", "localhost")}):
        # what a page's fetch(url, {method: "POST", mode: "no-cors"}) sends
        r = c.post("/jobs", content=json.dumps(tiny_spec(1)).encode(),
                   headers={"content-type": "text/plain", **headers})
        assert r.status_code == 403 and "cross-site" in r.json()["detail"], (headers, r.text)
    assert c.get("/jobs").json()["total"] == total

    r = c.post("/jobs", json=tiny_spec(3, name="same-origin"), headers=own)
    assert r.status_code == 201, r.text
    job_id = r.json()["id"]
    for method in ("POST", "DELETE"):
        path = f"/jobs/{job_id}/cancel" if method == "POST" else f"/jobs/{job_id}"
        assert c.request(method, path, headers=CROSS_SITE).status_code == 403
    assert c.get(f"/jobs/{job_id}").json()["cancel_requested"] is False
    r = c.delete(f"/jobs/{job_id}", headers=own)
    assert r.status_code == 409 and "cancel it first" in r.json()["detail"]
    assert c.post(f"/jobs/{job_id}/cancel", headers={"Sec-Fetch-Site": "none"}).status_code == 200
    assert follow(c, job_id)[-1].data["status"] == "cancelled"
    assert c.delete(f"/jobs/{job_id}", headers=own).status_code == 204
    for path in (f"/jobs/{job_id}", f"/jobs/{job_id}/iterations", f"/jobs/{job_id}/exports"):
        assert c.get(path).status_code == 404, path
    assert c.delete(f"/jobs/{job_id}").status_code == 404
    assert not (server.data_dir / "runs" / job_id).exists()


def test_a_foreign_host_is_refused(server: Server, intact: httpx.Client) -> None:
    c = intact
    total = c.get("/jobs").json()["total"]
    for method, path in (("GET", "/jobs"), ("GET", "/health"), ("GET", "/"),
                         ("POST", "/jobs"), ("GET", "/static/app.js")):
        r = c.request(method, path, headers={"Host": f"evil.example:{server.port}"},
                      json=tiny_spec(1) if method == "POST" else None)
        assert r.status_code == 400 and "evil.example" in r.json()["detail"], (path, r.text)
    assert c.get("/jobs").json()["total"] == total
    for host in (f"localhost:{server.port}", f"[::1]:{server.port}", "127.0.0.1",
                 f"LOCALHOST.:{server.port}"):
        assert c.get("/health", headers={"Host": host}).status_code == 200, host


def test_bodies_over_the_limit_or_not_json_answer_413_and_422(intact: httpx.Client) -> None:
    c = intact
    total = c.get("/jobs").json()["total"]
    blob = b'{"name": "' + b"x" * 1_500_000 + b'"}'

    def chunks() -> Iterator[bytes]:
        for i in range(0, len(blob), 64_000):
            yield blob[i:i + 64_000]

    r = c.post("/jobs", content=chunks(), headers={"content-type": "application/json"})
    assert r.status_code == 413 and "larger than" in r.json()["detail"]
    assert post_raw(c, blob).status_code == 413
    for body in (b'{"name": "\xff\xfe"}', b'{"name": "caf\xc3"}', b"[" * 100_000,
                 b'{"nodes": ' + b"9" * 5000 + b"}", b"{not json"):
        r = post_raw(c, body)
        assert r.status_code == 422, (body[:20], r.status_code, r.text)
        assert strict_json(r)["detail"][0]["loc"][0] == "body"
    assert c.get("/jobs").json()["total"] == total


def test_names_that_display_otherwise_are_refused(intact: httpx.Client) -> None:
    c = intact
    for name in ("evil\u202egpj.exe", "a\u2066b", "tab\there", "nul\x00", "line\u2028two"):
        r = c.post("/jobs", json=tiny_spec(1, name=name))
        assert r.status_code == 422 and ["body", "name"] in locs(r), (repr(name), r.text)
    r = post_raw(c, b'{"name": "\\ud800"}')  # a lone surrogate, escaped
    assert r.status_code == 422 and ["body", "name"] in locs(r)
    r = post_raw(c, b'{"colour": "\\ud800", "\\udfff": 1}')  # echoed back, still JSON
    assert r.status_code == 422 and strict_json(r)["detail"]


def test_a_name_of_any_script_round_trips(intact: httpx.Client) -> None:
    c = intact
    name = "Zürich • 跳躍 • قفز 🦘"
    r = c.post("/jobs", json=tiny_spec(1, name=name))
    assert r.status_code == 201 and r.json()["name"] == name
    job_id = r.json()["id"]
    c.post(f"/jobs/{job_id}/cancel")
    follow(c, job_id)
    assert c.get(f"/jobs/{job_id}").json()["spec"]["name"] == name
    assert c.delete(f"/jobs/{job_id}").status_code == 204


def _insert_rows(server: Server) -> dict[str, str]:
    """Rows as an older version could have left them; returns id -> what is wrong."""
    store = SqlJobStore(server.database_url)
    now = time.time()
    good = json.dumps(tiny_spec(1, name="old"))
    nulled = json.dumps({**POISON, "optimizer": {"max_iterations": 1, "ftol": None}})
    rows = {"oldpoison001": ("queued", nulled, None),
            "oldstatus002": ("paused", good, None),
            "oldresult003": ("converged", good, "{not json"),
            "oldnotjson04": ("failed", "{", None)}
    try:
        with store.engine.begin() as conn:
            for job_id, (status, spec, result) in rows.items():
                conn.execute(sa.insert(jobs).values(
                    id=job_id, name=job_id, spec=spec, status=status, created_at=now,
                    message="", result=result, cancel_requested=False, updated_at=now))
            conn.execute(sa.insert(iterations).values(job_id="oldpoison001", iteration=1,
                                                      objective=-0.1, extra="{}"))
    finally:
        store.close()
    return {"oldpoison001": "optimizer.ftol", "oldstatus002": "paused",
            "oldresult003": "result", "oldnotjson04": "spec"}


def test_rows_that_no_longer_parse_are_listed_as_invalid_and_can_be_deleted(
        server: Server, intact: httpx.Client) -> None:
    c = intact
    bad = _insert_rows(server)
    listed = {j["id"]: j for j in c.get("/jobs", params={"limit": 500}).json()["items"]}
    for job_id, why in bad.items():
        assert listed[job_id]["status"] == "invalid" and why in listed[job_id]["error"]
    page = c.get("/jobs", params={"status": "invalid", "limit": 500}).json()
    assert set(bad) <= {j["id"] for j in page["items"]} and page["total"] >= len(bad)
    for job_id in bad:
        detail = c.get(f"/jobs/{job_id}").json()
        assert detail["status"] == "invalid" and detail["spec"] is None
        kinds = [e.event for e in follow(c, job_id)]  # the one recorded iteration, then end
        assert kinds == ["status", *["iteration"] * (job_id == "oldpoison001"), "end"]
        for method, path in (("POST", "cancel"), ("POST", "resume")):
            assert c.request(method, f"/jobs/{job_id}/{path}").status_code == 409
        for path in ("result", "trajectory"):
            assert c.get(f"/jobs/{job_id}/{path}").status_code == 409
    assert c.get("/jobs/oldpoison001/iterations").json()["items"][0]["iteration"] == 1
    for job_id in bad:
        assert c.delete(f"/jobs/{job_id}").status_code == 204
        assert c.get(f"/jobs/{job_id}").status_code == 404
    engine = sa.create_engine(server.database_url)
    try:
        with engine.connect() as conn:
            left = conn.execute(sa.select(sa.func.count()).select_from(iterations).where(
                iterations.c.job_id.in_(list(bad)))).scalar()
    finally:
        engine.dispose()
    assert left == 0
