"""The deployment files, checked with what runs here: the compose file against
the Compose Specification's JSON schema (vendored by check-jsonschema), the
Helm chart rendered (by ``helm template`` where helm exists, else by the
subset renderer in gotemplate.py) and its objects checked."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path
from typing import Any

import pytest
import yaml

from msk_worker.settings import WorkerSettings
from tests.worker.gotemplate import render_chart

ROOT = Path(__file__).resolve().parents[2]
CHART = ROOT / "deploy" / "helm" / "msk-opt"
RECOMMENDED = ("app.kubernetes.io/name", "app.kubernetes.io/instance",
               "app.kubernetes.io/version", "app.kubernetes.io/managed-by",
               "app.kubernetes.io/component", "helm.sh/chart")


@pytest.fixture(scope="module")
def compose() -> dict[str, Any]:
    return yaml.safe_load((ROOT / "docker-compose.yml").read_text())


def test_compose_files_follow_the_compose_specification() -> None:
    r = subprocess.run([sys.executable, "-m", "check_jsonschema", "--builtin-schema",
                        "vendor.compose-spec", str(ROOT / "docker-compose.yml"),
                        str(ROOT / "deploy" / "compose.dev.yml")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr


def test_compose_services_scale_and_wait_for_health(compose: dict[str, Any]) -> None:
    s = compose["services"]
    assert set(s) == {"redis", "postgres", "api", "coordinator", "worker", "flower"}
    worker = s["worker"]
    # --scale worker=N: no fixed container name, no host port
    assert "container_name" not in worker and "ports" not in worker
    assert worker["depends_on"]["redis"]["condition"] == "service_healthy"
    for name in ("api", "coordinator"):
        assert s[name]["depends_on"]["postgres"]["condition"] == "service_healthy"
    for name in ("redis", "postgres", "api", "worker"):
        assert "healthcheck" in s[name], name
    assert "noeviction" in s["redis"]["command"]
    assert s["flower"]["profiles"] == ["monitoring"]
    env = worker["environment"]
    assert env["MSK_BROKER_URL"].startswith("redis://redis:")
    grace = re.fullmatch(r"(\d+)m", worker["stop_grace_period"])
    assert grace and int(grace.group(1)) * 60 > WorkerSettings().task_time_limit_s


def test_the_image_holds_every_package_and_builds_the_core() -> None:
    dockerfile = (ROOT / "deploy" / "Dockerfile").read_text()
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    folders = {p.split("/")[0] for p in pyproject["tool"]["setuptools"]["package-dir"].values()}
    for folder in folders:
        assert re.search(rf"^COPY {folder} {folder}$", dockerfile, re.M), folder
    assert "native.build()" in dockerfile
    assert re.search(r"^USER (?!root)\w+", dockerfile, re.M)


def test_every_install_pins_the_tested_versions() -> None:
    """make install and the image both install under constraints.txt, which pins each of
    pyproject's dependencies (with its extras' packages) to one version."""
    pins = {}
    for line in (ROOT / "constraints.txt").read_text().splitlines():
        if line and not line.startswith("#"):
            name, _, version = line.partition("==")
            assert version, f"constraints.txt: {line!r} is not name==version"
            pins[re.sub(r"[-_.]+", "-", name).lower()] = version
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    wanted = pyproject["project"]["dependencies"] + pyproject["project"][
        "optional-dependencies"]["dev"]
    for requirement in wanted:
        name = re.match(r"[A-Za-z0-9_.-]+", requirement)
        assert name and re.sub(r"[-_.]+", "-", name.group(0)).lower() in pins, requirement
    dockerfile = (ROOT / "deploy" / "Dockerfile").read_text()
    assert re.search(r"^COPY .*constraints\.txt", dockerfile, re.M)
    assert "pip install --no-cache-dir -c constraints.txt" in dockerfile
    assert "-c constraints.txt -e '.[dev]'" in (ROOT / "Makefile").read_text()


def _render(overrides: dict[str, Any] | None = None) -> dict[str, list[dict[str, Any]]]:
    """Objects by kind/name: helm's rendering where helm is installed."""
    helm = shutil.which("helm")
    if helm is None:
        docs = [d for ds in render_chart(CHART, overrides).values() for d in ds]
    else:
        sets = [a for k, v in (overrides or {}).items()
                for a in ("--set-json", f"{k}={json.dumps(v)}")]
        out = subprocess.run([helm, "template", "test", str(CHART), *sets], check=True,
                             capture_output=True, text=True, timeout=60).stdout
        docs = [d for d in yaml.safe_load_all(out) if d]
    objects: dict[str, list[dict[str, Any]]] = {}
    for d in docs:
        objects.setdefault(d["kind"], []).append(d)
    return objects


def _worker(objects: dict[str, list[dict[str, Any]]]) -> dict[str, Any]:
    return next(d for d in objects["Deployment"]
                if d["metadata"]["labels"]["app.kubernetes.io/component"] == "worker")


def test_chart_metadata_and_values() -> None:
    chart = yaml.safe_load((CHART / "Chart.yaml").read_text())
    assert chart["apiVersion"] == "v2" and chart["name"] == "msk-opt" and chart["version"]
    values = yaml.safe_load((CHART / "values.yaml").read_text())
    assert values["worker"]["terminationGracePeriodSeconds"] > \
        values["worker"]["taskTimeLimitSeconds"]
    assert values["worker"]["taskTimeLimitSeconds"] * 2 <= \
        values["worker"]["visibilityTimeoutSeconds"]


def test_worker_deployment_asks_for_the_cores_it_uses_and_outlives_a_batch() -> None:
    objects = _render({"worker": {"concurrency": 2, "threads": 3, "replicas": 5}})
    w = _worker(objects)
    pod = w["spec"]["template"]["spec"]
    c = pod["containers"][0]
    assert w["spec"]["replicas"] == 5
    assert c["resources"]["requests"]["cpu"] == c["resources"]["limits"]["cpu"] == "6"
    assert c["resources"]["requests"]["memory"] == "1024Mi"
    assert c["command"][:2] == ["msk", "worker"] and c["command"][-1] == "2"
    env = {e["name"]: e for e in c["env"]}
    assert env["MSK_WORKER_THREADS"]["value"] == "3"
    assert env["MSK_BROKER_URL"]["valueFrom"]["secretKeyRef"]["key"] == "brokerUrl"
    assert pod["terminationGracePeriodSeconds"] > float(env["MSK_TASK_TIME_LIMIT_S"]["value"])
    for key in RECOMMENDED:
        assert key in w["metadata"]["labels"], key
    selector = w["spec"]["selector"]["matchLabels"]
    assert selector.items() <= w["spec"]["template"]["metadata"]["labels"].items()
    secret = objects["Secret"][0]
    assert secret["stringData"]["brokerUrl"].startswith("redis://")
    assert "ScaledObject" not in objects


def test_keda_scales_the_workers_on_the_simulation_queue() -> None:
    objects = _render({"keda": {"enabled": True, "maxReplicas": 8},
                       "broker": {"namespace": "prod", "existingSecret": "broker"}})
    so = objects["ScaledObject"][0]
    w = _worker(objects)
    assert so["spec"]["scaleTargetRef"]["name"] == w["metadata"]["name"]
    assert so["spec"]["maxReplicaCount"] == 8
    trigger = so["spec"]["triggers"][0]
    assert trigger["type"] == "redis"
    # the Redis list Celery keeps the queue in: namespace prefix + queue name
    settings = WorkerSettings(queue="msk.simulations", namespace="prod")
    assert trigger["metadata"]["listName"] == f"{settings.key_prefix}{settings.queue}"
    assert "replicas" not in w["spec"]  # KEDA owns the count
    assert "Secret" not in objects  # the existing one is used
    env = {e["name"]: e for e in w["spec"]["template"]["spec"]["containers"][0]["env"]}
    assert env["MSK_BROKER_URL"]["valueFrom"]["secretKeyRef"]["name"] == "broker"


def test_the_subset_renderer_trims_like_go_and_refuses_unknown_values(tmp_path: Path) -> None:
    (tmp_path / "templates").mkdir()
    (tmp_path / "Chart.yaml").write_text("apiVersion: v2\nname: c\nversion: 1.0.0\n")
    (tmp_path / "values.yaml").write_text("a: {b: 3, enabled: true, list: [x, y]}\n")
    (tmp_path / "templates" / "_h.tpl").write_text(
        '{{- define "l" -}}\nk: {{ .Values.a.b | quote }}\n{{- end -}}\n')
    (tmp_path / "templates" / "t.yaml").write_text(
        "m:\n  {{- include \"l\" . | nindent 2 }}\n  n: {{ mul .Values.a.b 2 }}\n"
        "  {{- if not .Values.a.enabled }}\n  off: 1\n  {{- else }}\n  l:\n"
        "    {{- toYaml .Values.a.list | nindent 4 }}\n  {{- end }}\n")
    assert render_chart(tmp_path)["t.yaml"] == [{"m": {"k": "3", "n": 6, "l": ["x", "y"]}}]
    (tmp_path / "templates" / "t.yaml").write_text("x: {{ .Values.a.c }}\n")
    with pytest.raises(ValueError, match=r"no value 'Values.a.c'"):
        render_chart(tmp_path)
