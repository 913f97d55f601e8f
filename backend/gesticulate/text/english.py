"""What placement needs to know of English words: which carry no meaning of their own, which negate.

Closed word classes, listed rather than learned: they are small, they do not change, and the
retriever's windows are too short (3-7 words) to learn them from. A semantic gesture shows what
a word means, so it is never anchored on an article or a preposition ("the" got COME on the
BEAT2 take), and a negated word is not shown ("if I'm not that tired" got TIRED).
"""

from __future__ import annotations


def _listed(text: str) -> frozenset[str]:
    return frozenset(text.split())


# Articles, prepositions, conjunctions, auxiliaries, particles and pronouns. A deictic type's own keywords ("you",
# "me", "we", "here") anchor it before this list is asked: only a word that no keyword of the type names is checked.
FUNCTION_WORDS = _listed("""
a an the and or but nor so yet if then than because as of at by for from in into on onto to with within
without about above across after against along among around before behind below beneath beside between
beyond during except inside like near off out outside over past since through till toward towards under
until up upon via is am are was were be been being do does did doing done have has had having will would
shall should can could may might must i'm it's that's there's he's she's it its i'd i'll i've you're
you've you'd we're we've they're they've a's um uh er ah oh just really very quite also too even well
which who whom whose what when where while whether how why own such some any each every both either
i me my mine myself you your yours he him his she her hers we us our they them their it this that these those
""")

NEGATORS = _listed("""
not never no nobody none nothing nowhere neither nor without don't doesn't didn't isn't aren't wasn't weren't
can't cannot couldn't won't wouldn't shouldn't haven't hasn't hadn't mustn't ain't dont doesnt didnt isnt
arent wasnt cant wont wouldnt shouldnt havent hasnt
""")

NEGATION_REACH = 3  # a negator negates a word up to this many words after it ("not that very tired")


def negated(words: list[str], i: int) -> bool:
    """Whether word ``i`` of normalised ``words`` follows a negator closely (``NEGATION_REACH``)."""
    return any(w in NEGATORS for w in words[max(0, i - NEGATION_REACH) : i])


def is_function_word(word: str) -> bool:
    return word in FUNCTION_WORDS
