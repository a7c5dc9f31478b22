"""Optimal control: the BoB problems (whole body, LIP), their direct transcription to one NLP,
IPOPT's option sets and the compiled derivative blocks."""
