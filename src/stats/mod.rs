//! Statistics: summaries, Wilcoxon signed-rank test, ordinary least squares (§5.3).
