"""The one Zenoh config builder: safe defaults, flags over files, clear errors."""

from __future__ import annotations

import json

import pytest
import zenoh
from net_helpers import endpoint, free_port

from agent.zenoh_config import ZenohFlags, build_config, open_session
from swarical.errors import UserError


def _get(conf: zenoh.Config, key: str):
    return json.loads(conf.get_json(key))


def test_router_listens_on_loopback_only_with_scouting_and_shared_memory_off():
    conf = build_config(ZenohFlags(mode="router"))
    assert _get(conf, "listen/endpoints") == ["tcp/127.0.0.1:7447"]
    assert _get(conf, "scouting/multicast/enabled") is False
    assert _get(conf, "scouting/delay") == 0
    assert _get(conf, "transport/shared_memory/enabled") is False
    assert _get(conf, "transport/unicast/max_sessions") >= 10_000


def test_client_connects_to_the_local_hub_by_default_and_listens_nowhere():
    conf = build_config(ZenohFlags(mode="client"))
    assert _get(conf, "connect/endpoints") == ["tcp/127.0.0.1:7447"]
    assert _get(conf, "listen/endpoints") == []


def test_flags_override_a_config_file_but_multicast_scouting_stays_off(tmp_path):
    path = tmp_path / "z.json5"
    path.write_text('{ mode: "peer", scouting: { multicast: { enabled: true } }, '
                    'transport: { link: { tx: { lease: 2000 } } }, listen: { endpoints: ["tcp/127.0.0.1:1"] } }')
    conf = build_config(ZenohFlags(mode="router", listen=("tcp/127.0.0.1:2",), config_file=str(path)))
    assert _get(conf, "mode") == "router"
    assert _get(conf, "listen/endpoints") == ["tcp/127.0.0.1:2"]
    assert _get(conf, "scouting/multicast/enabled") is False
    assert _get(conf, "transport/link/tx/lease") == 2000


def test_bad_config_file_is_a_user_error(tmp_path):
    with pytest.raises(UserError, match="no such Zenoh configuration file"):
        build_config(ZenohFlags(mode="client", config_file=str(tmp_path / "missing.json5")))
    bad = tmp_path / "bad.json5"
    bad.write_text("{ mode: ")
    with pytest.raises(UserError, match="not a valid Zenoh configuration"):
        build_config(ZenohFlags(mode="client", config_file=str(bad)))


def test_unreachable_router_gives_a_clear_error_within_the_wait():
    flags = ZenohFlags(mode="client", connect=(endpoint(free_port()),))
    with pytest.raises(UserError, match=r"cannot open a Zenoh client session with tcp/127\.0\.0\.1:\d+ \(waited 0\.5"):
        open_session(flags, wait_s=0.5)


def test_client_reaches_a_router_built_from_the_same_flags():
    port = free_port()
    router = open_session(ZenohFlags(mode="router", listen=(endpoint(port),)))
    try:
        client = open_session(ZenohFlags(mode="client", connect=(endpoint(port),)))
        try:
            assert list(client.info.routers_zid()) == [router.info.zid()]
        finally:
            client.close()
    finally:
        router.close()
