"""Style labels of the Bandai takes as prompts, with paraphrases to train and test free text on."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from gesticulate.text.encoder import TextEncoder

# Each Bandai label (dataset-1 and dataset-2) -> the words a user might type for it. Training
# draws one at random per window, so that nearby free text lands near the style it means.
STYLE_PROMPTS: dict[str, tuple[str, ...]] = {
    "normal": ("normal", "neutral", "plain and ordinary", "calm and natural"),
    "happy": ("happy", "cheerful", "joyful", "glad and smiling", "in a good mood"),
    "sad": ("sad", "unhappy", "sorrowful", "gloomy and down", "depressed"),
    "angry": ("angry", "furious", "annoyed", "mad and irritated", "aggressive"),
    "proud": ("proud", "confident", "like a confident teacher", "self-assured", "dignified"),
    "not-confident": ("not confident", "shy", "insecure", "timid", "hesitant and unsure"),
    "masculinity": ("masculine", "manly", "macho", "like a tough man"),
    "feminine": ("feminine", "ladylike", "graceful and feminine", "like an elegant woman"),
    "childish": ("childish", "like a child", "playful kid", "immature"),
    "old": ("old", "elderly", "like an old man", "aged and frail"),
    "tired": ("tired", "exhausted", "weary", "sleepy", "worn out"),
    "active": ("active", "excited", "energetic", "lively", "enthusiastic"),
    "musical": ("musical", "like a musical actor", "theatrical", "dramatic like on stage"),
    "giant": ("giant", "huge and heavy", "like a giant", "big and slow"),
    "chimpira": ("like a thug", "street punk", "delinquent", "swaggering gangster"),
    # dataset-2
    "elderly": ("elderly", "old", "like a grandparent", "aged"),
    "exhausted": ("exhausted", "tired", "drained", "worn out"),
    "masculine": ("masculine", "manly", "like a strong man"),
    "youthful": ("youthful", "young", "childlike", "like a teenager"),
}

# Labels the style classifier (evaluation) treats as one: dataset-2 renamed some of dataset-1's.
STYLE_ALIASES: dict[str, str] = {"elderly": "old", "exhausted": "tired", "masculine": "masculinity", "youthful": "childish"}


def canonical_style(label: str) -> str:
    return STYLE_ALIASES.get(label, label)


def style_prompt_table(encoder: TextEncoder) -> tuple[list[str], NDArray[np.float32], dict[str, list[int]]]:
    """All paraphrases, their embeddings and, per label, the rows that belong to it."""
    texts: list[str] = []
    rows: dict[str, list[int]] = {}
    for label, prompts in STYLE_PROMPTS.items():
        rows[label] = list(range(len(texts), len(texts) + len(prompts)))
        texts.extend(prompts)
    return texts, encoder.embed(texts), rows
