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
        assert env["TCFPP_REDIS_URL"] == "redis://redis:6379/0"
