"""Style prompts: embeddings of Bandai style labels and paraphrases, WordNet prompt inversion, automatic gamma."""
