"""Settings, page tokens, the compose file: the service's configuration, without Redis."""

from __future__ import annotations

from pathlib import Path

import pytest

from api.errors import _loc_to_field
from api.settings import ApiSettings
from services.jobs import decode_page_token, encode_page_token
from services.settings import ServiceSettings
from tcfpp_core.exceptions import InvalidOption

ROOT = Path(__file__).resolve().parents[1]


def test_api_keys_come_comma_separated_from_the_environment(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setenv("TCFPP_API_KEYS", " alpha, beta ,,")
    s = ApiSettings()
    assert [k.get_secret_value() for k in s.api_keys] == ["alpha", "beta"]
    assert "alpha" not in repr(s)  # secrets are not printed
    assert len(set(s.key_digests())) == 2


def test_no_default_secrets_and_no_default_redis(monkeypatch: pytest.MonkeyPatch) -> None:
    for var in ("TCFPP_API_KEYS", "TCFPP_REDIS_URL"):
        monkeypatch.delenv(var, raising=False)
    s = ApiSettings()
    assert s.api_keys == [] and s.redis_url is None


def test_visibility_timeout_is_above_the_longest_allowed_training() -> None:
    s = ServiceSettings(max_timesteps=1_000_000, min_training_rate=100.0, job_overhead_s=300)
    longest_hard_limit = s.job_time_limit_s(s.max_timesteps) + s.hard_limit_margin_s
    assert s.job_time_limit_s(1_000_000) == pytest.approx(10_300.0)
    assert s.effective_visibility_timeout_s > longest_hard_limit
    assert ServiceSettings(visibility_timeout_s=20).effective_visibility_timeout_s == 20


def test_page_tokens_round_trip_and_reject_anything_else() -> None:
    member = "01797290163879220:job_" + "a" * 32
    assert decode_page_token(encode_page_token(member)) == member
    for bad in ("", "abc", encode_page_token("1:job_x"), "!!!!"):
        with pytest.raises(InvalidOption) as err:
            decode_page_token(bad)
        assert err.value.field == "page_token"


@pytest.mark.parametrize(
    ("loc", "field"),
    [
        (("body", "problem", "map", "obstacles", 0, "rectangle", "min"),
         "problem.map.obstacles[0].min"),
        (("body", "cable", "nodes", 3, 1), "cable.nodes[3][1]"),
        (("query", "k"), "k"),
        (("body",), "body"),
    ],
)  # fmt: skip
def test_validation_locations_become_dotted_fields(loc: tuple, field: str) -> None:
    assert _loc_to_field(loc) == field


def test_compose_file_has_persistent_redis_api_and_scalable_worker() -> None:
    yaml = pytest.importorskip("yaml")
    spec = yaml.safe_load((ROOT / "docker-compose.yml").read_text())
    services = spec["services"]
    assert set(services) == {"redis", "api", "worker", "flower"}
    cmd = " ".join(services["redis"]["command"])
    assert "--appendonly yes" in cmd and "--maxmemory-policy noeviction" in cmd
    assert "--maxmemory ${TCFPP_REDIS_MAXMEMORY:-2gb}" in cmd
    # a password, with no default: compose refuses to start without one
    assert "--requirepass ${TCFPP_REDIS_PASSWORD:?" in cmd
    assert any(v.endswith(":/data") for v in services["redis"]["volumes"])
    assert "redis-data" in spec["volumes"]
    worker = services["worker"]
    # `--scale worker=4` needs no fixed container name and no host port.
    assert "container_name" not in worker and "ports" not in worker
    assert worker["command"][:2] == ["tcfpp", "worker"]
    # Flower is optional (a profile), loads the workers' Celery app and stays on localhost.
    flower = services["flower"]
    assert flower["profiles"] == ["monitor"]
    assert flower["command"][:3] == ["celery", "--app", "worker.tasks"]
    assert flower["build"]["args"]["EXTRAS"] == "[monitor]"
    assert all(p.startswith("127.0.0.1:") for p in flower["ports"])
    for name in ("api", "worker", "flower"):
        env = services[name]["environment"]
        assert env["TCFPP_REDIS_URL"].startswith("redis://:${TCFPP_REDIS_PASSWORD:?")
        assert env["TCFPP_REDIS_URL"].endswith("}@redis:6379/0")


def test_api_keys_may_be_a_json_list(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("TCFPP_API_KEYS", '["alpha-key", "beta-key"]')
    s = ApiSettings()
    assert [k.get_secret_value() for k in s.api_keys] == ["alpha-key", "beta-key"]


@pytest.mark.parametrize(
    "value",
    ['["alpha-key","beta-key"', 'alpha,"beta"', "alpha,be'ta", '["a", 3]', "a]b"],
)
def test_api_keys_with_brackets_or_quotes_are_refused(
    monkeypatch: pytest.MonkeyPatch, value: str
) -> None:
    from pydantic import ValidationError

    monkeypatch.setenv("TCFPP_API_KEYS", value)
    with pytest.raises(ValidationError, match="TCFPP_API_KEYS"):
        ApiSettings()


def test_serve_refuses_bad_keys_with_one_line_and_exit_2() -> None:
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if not k.startswith("TCFPP_")}
    for keys, extra in (('alpha,"beta"', []), ("", ["--host", "0.0.0.0"])):
        r = subprocess.run(
            [sys.executable, "-m", "cli.main", "serve", *extra],
            cwd=ROOT,
            env={**env, "TCFPP_API_KEYS": keys, "TCFPP_REDIS_URL": "redis://127.0.0.1:1/0"},
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert r.returncode == 2, r.stderr
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and "TCFPP_API_KEYS" in lines[0], r.stderr


@pytest.mark.parametrize(
    ("host", "public", "keys", "refused"),
    [
        ("127.0.0.1", None, [], False),
        ("0.0.0.0", None, [], True),
        ("0.0.0.0", "127.0.0.1", [], False),  # compose: bound inside, published on loopback
        ("0.0.0.0", "0.0.0.0", [], True),
        ("0.0.0.0", "0.0.0.0", ["k"], False),
        ("::", None, [], True),
        ("localhost", None, [], False),
    ],
)
def test_publishing_beyond_loopback_needs_keys(
    host: str, public: str | None, keys: list[str], refused: bool
) -> None:
    s = ApiSettings(host=host, public_addr=public, api_keys=keys, redis_url="redis://x:1/0")
    assert (s.exposure_problem() is not None) == refused


def test_compose_publishes_on_loopback_unless_told_and_tells_the_api() -> None:
    yaml = pytest.importorskip("yaml")
    spec = yaml.safe_load((ROOT / "docker-compose.yml").read_text())
    api = spec["services"]["api"]
    assert api["ports"] == ["${TCFPP_PUBLISH_ADDR:-127.0.0.1}:8000:8000"]
    assert api["environment"]["TCFPP_PUBLIC_ADDR"] == "${TCFPP_PUBLISH_ADDR:-127.0.0.1}"
    # what the API then sees: the defaults start, 0.0.0.0 without keys does not
    for addr, refused in (("127.0.0.1", False), ("0.0.0.0", True)):
        s = ApiSettings(host="0.0.0.0", public_addr=addr, api_keys=[], redis_url="redis://x:1/0")
        assert (s.exposure_problem() is not None) == refused
