"""Evaluation: ``evaluate`` (SPEC section 5's report on a fixed test set), ``tables``
(the paper's tables on the shipped policies) and ``render`` (an episode as pictures)."""
