# tinvalidate strict rules: the paper's three layers and the cross-checks, every failure
# an error.
name: strict
description: every layer on, every failure an error (paper's three layers + cross-checks)
extends: default
select: [S, M, T, G, B, F, X]
severities: {S: error, M: error, T: error, G: error, B: error, F: error, X: error}
