"""docs/flightlog.md says what the code does: its channel tables and its API list."""

from __future__ import annotations

import inspect
from pathlib import Path

from rrtapf_flight.flightlog import FlightLog, FlightLogWriter
from rrtapf_flight.flightlog.channels import CHANNELS, channels_markdown

DOC = Path(__file__).resolve().parents[2] / "docs" / "flightlog.md"


def test_that_the_docs_hold_the_channel_tables_generated_from_the_code():
    assert channels_markdown() in DOC.read_text(encoding="utf-8")


def test_that_the_generated_tables_name_every_channel_and_field():
    text = channels_markdown()
    for spec in CHANNELS:
        assert f"`{spec.topic}`" in text
        for field in spec.fields:
            assert f"| `{field.name}` |" in text


def test_that_the_docs_list_every_public_writer_method_and_reader_accessor():
    text = DOC.read_text(encoding="utf-8")
    for name, _ in inspect.getmembers(FlightLogWriter, inspect.isfunction):
        if not name.startswith("_") and name != "write":
            assert f"log.{name}(" in text, name
    for name, _ in inspect.getmembers(FlightLog, inspect.isfunction):
        if not name.startswith("_"):
            assert f"flight.{name}(" in text, name
