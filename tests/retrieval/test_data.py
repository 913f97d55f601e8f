import numpy as np

from gesticulate.constants import FPS
from gesticulate.library import load_library
from gesticulate.retrieval.augment import add_noise, pitch_shift, reverb, stretch_index, take
from gesticulate.retrieval.data import TEST_VOICE, TRAIN_VOICES, make_items, spread_words
from gesticulate.retrieval.inference import _stem
from gesticulate.text.frames import frame_word_vectors


def test_split_holds_out_sentences_and_voice() -> None:
    items = make_items(load_library().units)
    train = [it for it in items if it.split == "train"]
    test = [it for it in items if it.split == "test"]
    assert len(test) > 500 and len(train) > 2 * len(test)
    assert not ({it.text for it in train} & {it.text for it in test})
    assert {it.voice for it in test} == {TEST_VOICE.name}
    assert TEST_VOICE.name not in {it.voice for it in train}
    assert {it.voice for it in train} == {v.name for v in TRAIN_VOICES}
    # Every unit keeps training speech, in at least two voices.
    by_unit: dict[int, set[str]] = {}
    for it in train:
        by_unit.setdefault(it.unit, set()).add(it.voice)
    assert len(by_unit) == len(load_library()) and min(len(v) for v in by_unit.values()) >= 2


def test_words_spread_over_the_voiced_span_by_length() -> None:
    words = spread_words("Let me count: one, two, three.", (0.5, 2.5))
    assert [w.text for w in words] == ["let", "me", "count", "one", "two", "three"]
    assert words[0].start == 0.5 and abs(words[-1].end - 2.5) < 1e-9
    assert words[2].duration > words[1].duration
    vecs = np.eye(6, 384, dtype=np.float32)
    f = frame_word_vectors(words, vecs, 90, FPS)
    assert not f[:15].any() and f[16, 0] == 1.0 and not f[76:].any()


def _features(n: int = 60) -> np.ndarray:
    rng = np.random.default_rng(0)
    f = rng.normal(-4, 1, (n, 44)).astype(np.float32)
    f[:, 41] = 1.0
    f[:, 40] = 2.0
    f[:, 42] = -2.0
    return f


def test_augmentations_act_as_their_physics() -> None:
    f = _features()
    up = pitch_shift(f, 12.0)
    np.testing.assert_allclose(up[:, 40], 3.0)  # one octave up in log2(f0 / 55)
    noisy = add_noise(f, 0.0, np.random.default_rng(1))
    assert (noisy[:, :40] > f[:, :40]).all()  # noise only adds power
    wet = reverb(f, 0.5)
    assert np.abs(np.diff(wet[:, :40], axis=0)).mean() < np.abs(np.diff(f[:, :40], axis=0)).mean()
    idx = stretch_index(60, 1.2)
    assert len(idx) == 50 and take(f, idx).shape == (50, 44)


def test_stem_matches_keyword_inflections() -> None:
    assert _stem("Counting,") == _stem("count") == _stem("counts")


def test_batches_never_repeat_a_unit_and_cover_the_epoch() -> None:
    from gesticulate.retrieval.batches import unique_unit_batches
    from gesticulate.retrieval.data import Item, RetrievalData

    rng = np.random.default_rng(0)
    items = [Item(u, k, "t", "v", 0, 100, 0, "train") for u in range(30) for k in range(4)]
    audio = [np.zeros((int(rng.integers(40, 200)), 44), np.float16) for _ in items]
    data = RetrievalData(items, audio, {}, [], [], [], [], np.zeros((0, 384)), [], np.zeros((0, 384)), [], [], [])
    batches = unique_unit_batches(data, list(range(len(items))), 8, rng)
    assert sorted(i for b in batches for i in b) == list(range(len(items)))
    assert all(len({items[i].unit for i in b}) == len(b) <= 8 for b in batches)


def test_ceilings_count_what_an_ambiguous_sentence_allows() -> None:
    from gesticulate.retrieval.data import Item, RetrievalData
    from gesticulate.retrieval.evaluate import ceilings

    # One held-out sentence spoken by units of types A, B, A; the two A units differ in length from each other.
    items = [Item(u, 0, "same words", "v", 0, 100, 0, "test") for u in range(3)]
    motion = [np.zeros((n, 4), np.float16) for n in (10, 10, 20)]
    data = RetrievalData(items, [], {}, motion, [], [], [], np.zeros((0, 384)), [], np.zeros((0, 384)), ["a", "b", "c"],
                         ["A", "B", "A"], [(), (), ()])
    c = ceilings(data)
    assert c["type_top1"] == 2 / 3 and c["top1_text_only"] == 1 / 3 and c["top1_text_and_length"] == 2 / 3


def test_unit_texts_split_description_into_gloss() -> None:
    from gesticulate.retrieval.data import unit_texts

    d = "Raises the left hand: I volunteer, I have a question. (style active, take 001)"
    assert unit_texts(d, ("raise", "hand")) == (d, "I volunteer, I have a question.", "raise hand")
