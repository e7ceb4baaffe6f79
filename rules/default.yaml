# tinvalidate default rules: structure, manifold and topology failures are errors;
# element geometry is reported as warnings.
name: default
description: errors for structure/manifold/topology, warnings for geometry
select: [S, M, T, G]
severities: {G: warning}
expected: {components: 1, holes: 0}
max_findings: 50
checks:
  coincident-vertices: {severity: error}
