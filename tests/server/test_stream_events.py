"""A take's motion streamed over its event stream (`/events?pieces=true`): pieces in order, the finished take's frames."""

from __future__ import annotations

import itertools
import json
import time
from typing import Any

import pytest

from tests.server.helpers import espeak, post_take

LONG = ("Hello everyone, thank you for coming. Let me count: one, two, three. I am very happy to see you. "
        "Please raise your hand if you have a question.")


@pytest.fixture(scope="module")
def client(shared_client: Any) -> Any:
    return shared_client


def follow(client: Any, take_id: str, query: str) -> list[tuple[str, Any, float]]:
    events: list[tuple[str, Any, float]] = []
    with client.stream("GET", f"/api/takes/{take_id}/events{query}") as stream:
        name = None
        for line in stream.iter_lines():
            if line.startswith("event: "):
                name = line[7:]
            elif line.startswith("data: "):
                events.append((str(name), json.loads(line[6:]), time.perf_counter()))
    return events


def test_pieces_arrive_in_order_before_done_and_are_the_take(client: Any) -> None:
    r = post_take(client, espeak(LONG), seed=4)
    assert r.status_code == 202, r.text
    take_id = r.json()["id"]
    events = follow(client, take_id, "?pieces=true")
    names = [n for n, _, _ in events]
    assert names[-1] == "done" and set(names) == {"progress", "piece", "done"}
    pieces = [d for n, d, _ in events if n == "piece"]
    total = events[-1][1]["frames"]
    assert [p["index"] for p in pieces] == list(range(len(pieces)))
    assert pieces[0]["start"] == 0 and all(p["total"] == total and p["fps"] == 30 for p in pieces)
    assert all(a["start"] + len(a["frames"]) == b["start"] for a, b in itertools.pairwise(pieces))
    # The first piece is out while the take is still being made.
    first_piece_at = next(t for n, _, t in events if n == "piece")
    assert first_piece_at < events[-1][2]
    motion = client.get(f"/api/takes/{take_id}/motion").json()
    streamed = [f for p in pieces for f in p["frames"]]
    assert streamed == motion["frames"][: len(streamed)], "each piece is the finished take's frames"
    assert motion["meta"]["streamed"] is True
    assert pieces[-1]["words"] and set(pieces[0]["joints"]) == set(motion["joints"])


def test_without_the_query_no_pieces_are_sent(client: Any) -> None:
    r = post_take(client, espeak("One more take."), seed=1)
    events = follow(client, r.json()["id"], "")
    assert [n for n, _, _ in events][-1] == "done" and "piece" not in {n for n, _, _ in events}


def test_pieces_of_a_finished_take_are_its_motion_only(client: Any) -> None:
    """A client that comes late gets `done` at once and reads the finished motion, as before."""
    r = post_take(client, espeak("Late."), seed=2)
    take_id = r.json()["id"]
    follow(client, take_id, "")
    events = follow(client, take_id, "?pieces=true")
    assert [n for n, _, _ in events] == ["done"]
