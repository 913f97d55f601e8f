from __future__ import annotations

import itertools

import numpy as np

from gesticulate.transcript.vad import VadConfig, plan_chunks, speech_mask

RATE = 16000


def tone_bursts(bursts: list[tuple[float, float]], total: float, noise: float = 1e-3) -> np.ndarray:
    t = np.arange(round(total * RATE)) / RATE
    x = np.random.default_rng(1).normal(0, noise, len(t))
    for a, b in bursts:
        on = (t >= a) & (t < b)
        x[on] += 0.3 * np.sin(2 * np.pi * 220 * t[on]) * (1 + 0.5 * np.sin(2 * np.pi * 4 * t[on]))
    return x.astype(np.float32)


def test_chunks_cut_at_pauses_and_keep_short_ones_inside() -> None:
    # Pauses of 1.0 s and 0.6 s cut; 0.15 s (inside a phrase) does not.
    x = tone_bursts([(0.5, 1.5), (1.65, 2.5), (3.5, 4.5), (5.1, 6.0)], 7.0)
    config = VadConfig(target_chunk_s=0)  # no joining: one chunk per pause-separated stretch
    chunks = [c.seconds(RATE) for c in plan_chunks(x, RATE, config)]
    assert len(chunks) == 3
    for (a, b), (sa, sb) in zip(chunks, [(0.5, 2.5), (3.5, 4.5), (5.1, 6.0)], strict=True):
        assert sa - config.pad_s - 0.02 <= a <= sa and sb <= b <= sb + config.pad_s + 0.02


def test_silence_and_clicks_give_no_chunks() -> None:
    assert plan_chunks(np.zeros(RATE * 2, np.float32), RATE) == []
    clicks = tone_bursts([(0.5, 0.53), (1.2, 1.23)], 2.0)  # 30 ms blips: not speech
    assert not speech_mask(clicks, RATE).any()
    assert plan_chunks(np.zeros(0, np.float32), RATE) == []


def test_long_speech_is_cut_at_its_quietest_moment() -> None:
    # 12 s without a pause long enough to cut; a dip at 7 s is the only quiet frame in the allowed window.
    x = tone_bursts([(0.2, 7.0), (7.12, 12.2)], 12.5)
    chunks = plan_chunks(x, RATE, VadConfig(max_chunk_s=8.0))
    assert len(chunks) == 2
    cut = chunks[0].end / RATE
    assert 7.0 <= cut <= 7.12 and chunks[1].start == chunks[0].end
    assert all((c.end - c.start) / RATE <= 8.0 for c in chunks)


def test_chunks_do_not_overlap_and_are_deterministic() -> None:
    x = tone_bursts([(0.3, 1.0), (1.35, 2.0), (2.4, 3.0)], 3.3)  # pauses just over min_pause: padding overlaps
    config = VadConfig(target_chunk_s=0)
    first, again = plan_chunks(x, RATE, config), plan_chunks(x.copy(), RATE, config)
    assert first == again and len(first) == 3
    assert all(a.end <= b.start for a, b in itertools.pairwise(first))


def test_neighbours_join_up_to_the_target_length() -> None:
    # Phrases 2 s long, 1 s apart, then a 3 s silence: join while the span stays within 7 s.
    bursts = [(0.5, 2.5), (3.5, 5.5), (6.5, 8.5), (11.5, 13.5)]
    chunks = [c.seconds(RATE) for c in plan_chunks(tone_bursts(bursts, 14.0), RATE, VadConfig(target_chunk_s=7.0))]
    assert len(chunks) == 3
    assert chunks[0][0] < 0.5 and 5.5 < chunks[0][1] < 6.0  # the first two joined: 5 s
    assert 6.0 < chunks[1][0] < 6.5 and chunks[1][1] < 9.0  # the third would make 8.5 s: alone
    assert chunks[2][0] > 11.0  # after a pause longer than max_join_gap_s: never joined


def test_cut_points_lie_in_the_middle_of_pauses() -> None:
    from gesticulate.transcript.vad import cut_points, quietest_sample

    x = tone_bursts([(0.5, 1.5), (2.5, 4.0), (4.6, 6.0)], 7.0)
    cuts = [c / RATE for c in cut_points(x, RATE)]
    assert len(cuts) == 2 and abs(cuts[0] - 2.0) < 0.05 and abs(cuts[1] - 4.3) < 0.05
    assert cut_points(np.zeros(RATE, np.float32), RATE) == []
    # Without a pause, the quietest 10 ms frame in the range.
    y = tone_bursts([(0.0, 3.0)], 3.0)
    y[round(1.7 * RATE) : round(1.71 * RATE)] = 0.0
    assert abs(quietest_sample(y, RATE, RATE, 2 * RATE) / RATE - 1.7) < 0.011
