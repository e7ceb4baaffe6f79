# tinvalidate lenient rules: only what breaks a model run is an error; the rest informs.
name: lenient
description: structure and index errors only; topology and manifold findings as warnings
extends: default
select: [S, M, T]
checks:
  coincident-vertices: {severity: warning}
  orphan-vertex: {severity: warning}
  duplicate-face: {severity: warning}
  non-manifold-vertex: {severity: warning}
  inconsistent-orientation: {severity: warning}
  boundary-loop: {severity: warning}
  euler-residual: {severity: warning}
  component-count: {severity: warning}
  hole-count: {severity: warning}
  intrinsic-euler: {severity: warning}
