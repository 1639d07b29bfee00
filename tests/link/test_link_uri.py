"""The URI table: every scheme we accept, and a one-line error naming the UAV for the rest."""

from __future__ import annotations

import pytest

from rrtapf_flight.errors import LinkError
from rrtapf_flight.link import SCHEMES, parse_uri


@pytest.mark.parametrize(
    "uri",
    [
        "radio://0/80/2M/E7E7E7E701",
        "radio://0/80/2M",
        "radio://0/80",
        "radio://0",
        "radio://1/125/250K/E7E7E7E7E7?rate_limit=100",
        "udp://127.0.0.1:19850",
        "udp://localhost:19859",
        "usb://0",
        "tcp://192.168.4.1:5000",
        "simradio://127.0.0.1:19850",
        "simradio://127.0.0.1:19850?ack_timeout_ms=2.5&retries=100",
    ],
)
def test_that_well_formed_uris_of_every_scheme_are_accepted(uri: str) -> None:
    parsed = parse_uri(uri, "cf1")

    assert parsed.uri == uri
    assert parsed.scheme is SCHEMES[uri.split("://")[0]]


def test_that_the_table_holds_exactly_the_five_transports() -> None:
    assert list(SCHEMES) == ["radio", "udp", "usb", "tcp", "simradio"]


def test_that_an_unknown_scheme_names_the_uav_and_lists_the_valid_forms() -> None:
    with pytest.raises(LinkError) as caught:
        parse_uri("serial://ttyUSB0", "cf7")

    message = str(caught.value)
    assert "UAV cf7" in message and "'serial'" in message
    for scheme in SCHEMES.values():
        assert scheme.form in message


def test_that_a_uri_without_a_scheme_is_refused() -> None:
    with pytest.raises(LinkError, match="no scheme.*udp://HOST:PORT"):
        parse_uri("127.0.0.1:19850", "cf1")


@pytest.mark.parametrize(
    ("uri", "problem"),
    [
        ("radio://0/126/2M", "channel '126' must be an integer 0..125"),
        ("radio://0/80/3M", "data rate '3M'"),
        ("radio://0/80/2M/XYZ", "address 'XYZ'"),
        ("radio://0/80/2M/E7E7E7E701/extra", "too many path parts"),
        ("radio:///80", "missing dongle"),
        ("radio://0/80?speed=1", "unknown query option"),
        ("udp://127.0.0.1", "port must be"),
        ("udp://127.0.0.1:99999", "port must be"),
        ("udp://:19850", "missing host"),
        ("udp://127.0.0.1:19850/x", "only host:port"),
        ("usb://first", "expected usb://N"),
        ("tcp://host:port", "port must be"),
        ("simradio://127.0.0.1:19850?speed=1", "unknown option"),
        ("simradio://127.0.0.1:19850?retries=0", "retries >= 1"),
        ("simradio://127.0.0.1", "port must be"),
    ],
)
def test_that_a_malformed_uri_says_what_is_wrong_and_shows_the_form(uri: str, problem: str) -> None:
    with pytest.raises(LinkError) as caught:
        parse_uri(uri, "cf2")

    message = str(caught.value)
    assert message.startswith(f"UAV cf2: URI {uri!r}: ")
    assert problem in message
    assert "(form: " in message
