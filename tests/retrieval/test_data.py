from dataclasses import replace

import numpy as np

from gesticulate.constants import FPS
from gesticulate.library.texts import load_texts
from gesticulate.retrieval.augment import add_noise, pitch_shift, reverb, stretch_index, take
from gesticulate.retrieval.data import NULL, TEST_VOICE, TRAIN_VOICES, Item, RetrievalData, make_items, spread_words
from gesticulate.retrieval.inference import KeywordIndex
from gesticulate.text.frames import frame_word_vectors
from gesticulate.transcript.words import Word


def test_split_holds_out_sentences_and_voice_per_type_and_for_neutral_speech() -> None:
    texts = load_texts()
    items = make_items({k: t.sentences for k, t in texts.types.items()}, texts.neutral)
    train = [it for it in items if it.split == "train"]
    test = [it for it in items if it.split == "test"]
    assert not ({it.text for it in train} & {it.text for it in test})
    assert {it.voice for it in test} == {TEST_VOICE.name}
    assert {it.voice for it in train} == {v.name for v in TRAIN_VOICES}
    for kind in [*texts.types, NULL]:
        n_test = sum(it.type == kind for it in test)
        n_train = sum(it.type == kind for it in train)
        assert n_test >= 1 and 2.5 <= n_train / n_test <= 3.5, kind
    assert sum(it.type == NULL for it in test) >= 100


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


def test_keyword_hits_take_inflections_and_phrases_in_order() -> None:
    index = KeywordIndex([("wave", "hello"), ("go away",), ("thank you",)])
    np.testing.assert_array_equal(index.hits(["She", "waved"]), [1, 0, 0])
    np.testing.assert_array_equal(index.hits(["please", "go", "away", "now"]), [0, 1, 0])
    np.testing.assert_array_equal(index.hits(["away", "we", "go"]), [0, 0, 0])
    np.testing.assert_array_equal(index.hits(["thank", "you", "all"]), [0, 0, 1])
    assert index.word_matches("Waving", 0) and not index.word_matches("away", 1)  # phrases match as phrases only


def _toy(types: list[str], lengths: list[int], item_types: list[str]) -> RetrievalData:
    rng = np.random.default_rng(0)
    items = [Item(f"s{i}", t, "v", 0, 150, "train") for i, t in enumerate(item_types)]
    audio = [np.zeros((int(rng.integers(40, 200)), 44), np.float16) for _ in items]
    motion = [np.zeros((n, 4), np.float16) for n in lengths]
    names = sorted(set(types))
    return RetrievalData(items, audio, {}, [[] for _ in items], [it.text for it in items], list(range(len(items))),
                         np.zeros((len(items), 384)), [np.zeros((0, 384)) for _ in items], motion,
                         [f"{i}_{t}" for i, t in enumerate(types)], types, [() for _ in types], names,
                         [() for _ in names], np.zeros((len(names), 384)))


def test_batches_hold_each_type_once_and_cover_the_epoch() -> None:
    from gesticulate.retrieval.batches import type_batches

    kinds = [f"T{k}" for k in range(20)]
    data = _toy(kinds, [50] * 20, [kinds[i % 20] for i in range(120)])
    batches = type_batches(data, list(range(120)), 8, np.random.default_rng(0))
    covered = [i for b in batches for i in b]
    assert len(covered) == len(set(covered)) >= 0.9 * 120  # only a chunk's last clips of one type can stay out
    assert all(len({data.items[i].type for i in b}) == len(b) <= 8 for b in batches)


def test_a_clip_pairs_with_a_unit_of_its_type_near_its_length() -> None:
    from gesticulate.retrieval.batches import pair_unit

    data = _toy(["A", "A", "A", "B"], [40, 400, 60, 50], ["A", "B", NULL])
    data.audio[0] = np.zeros((55, 44), np.float16)
    assert pair_unit(data, 0, None) == 2
    rng = np.random.default_rng(0)
    assert {pair_unit(data, 0, rng) for _ in range(50)} == {0, 1, 2}  # all A units (PAIR_CHOICES >= 3)
    assert pair_unit(data, 1, rng) == 3 and pair_unit(data, 2, rng) == -1
    assert data.label(2) == len(data.types) and data.label(1) == 1


def test_a_clip_in_context_has_other_speech_around_it_and_its_frames_where_it_lies() -> None:
    from gesticulate.retrieval.augment import AugmentConfig
    from gesticulate.retrieval.batches import MotionStats, make_batch

    aug = AugmentConfig(p_speed=0, p_pitch=0, p_noise=0, p_reverb=0, sentence_noise=0, word_noise=0, word_drop=0,
                        p_context=1.0, context_s=2.0)
    data = _toy(["A"], [90], ["A", NULL])
    data.audio[:] = [np.full((90, 44), 1.0, np.float16), np.full((100, 44), 2.0, np.float16)]
    data.words[1] = [Word("early", 0.1, 0.5), Word("late", 2.8, 3.2)]
    data.word_vecs[1] = np.stack([np.full(384, 5.0), np.full(384, 6.0)])
    data.type_keywords[0] = ("early",)
    keywords = KeywordIndex(data.type_keywords)
    stats = MotionStats.of(data.motion)
    alone = make_batch(data, [0], stats, keywords, np.random.default_rng(0), replace(aug, p_context=0.0), None,
                       context_pool=[1])
    assert alone.offset is None and alone.audio.shape[1] == 90 and not alone.keywords.any()
    b = make_batch(data, [0], stats, keywords, np.random.default_rng(0), aug, None, context_pool=[1])
    assert b.offset is not None and b.speech_valid is not None
    # 2 s (60 frames) of the other clip's end before, 60 frames of its start after; the motion is the clip's own.
    assert int(b.offset[0]) == 60 and b.audio.shape[1] == 210 and b.motion.shape[1] == 90 and b.speech_valid.all()
    assert len(np.unique(b.audio[0, 60:150, 0])) == 1 and b.audio[0, 59, 0] != b.audio[0, 60, 0] != b.audio[0, 150, 0]
    # "late" (2.8 s in its clip, whose first 40 frames are cut) at 1.47 s; "early" only after the clip, at 5.1 s
    assert np.allclose(b.text[0, 45], 6.0) and np.allclose(b.text[0, 155], 5.0) and not np.any(b.text[0, :40] == 5.0)
    assert b.keywords[0, 0] == 1.0  # the context's words are heard, as in running speech
