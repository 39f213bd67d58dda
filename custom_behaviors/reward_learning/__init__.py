"""Adaptive learning from scores, the paper's method section as one package.

- `scoring_buffer`: the scoring buffer D, whole trajectories and every score, in SQLite;
- `labels`: Bradley-Terry targets from two scores (hard, soft, adaptive smoothing);
- `pair_sampling`: which scored pairs train a batch (priority s^beta, uniform, entropy);
- `query_selection`: which new trajectories to score (k-means on predicted returns);
- `reward_model`: r_theta, its update and its per-step predictions;
- `ranking`: Kendall tau, how well one list of returns ranks like another;
- `synthetic_scores`: a known-reward problem for tests and benchmarks.

The PEBBLE baseline (`--feedback preferences`) beside it:
- `preference_buffer`: segment-pair queries and every answer, in the scoring buffer's file;
- `reward_ensemble`: reward nets trained by Bradley-Terry on answered segment pairs;
- `segment_queries`: which segment pairs to ask about (ensemble disagreement, or uniform).
"""
