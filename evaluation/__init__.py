"""Evaluation: agents scored against the labeler's boundaries (:mod:`.scoring`), the replay of
optimal recoveries in MuJoCo (:mod:`.replay` with its tracker), the push-recovery demo and the
bLIPM paper's Fig. 5 experiments (:mod:`.blipm_fig5`)."""
