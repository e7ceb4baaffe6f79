# pre-commit (https://pre-commit.com) hooks: run the gate on the meshes a commit touches.
# In a mesh repository's .pre-commit-config.yaml:
#   - repo: <this repository's URL>
#     rev: <a tag>
#     hooks:
#       - id: tinvalidate
#         args: [--rules, strict]      # optional: rule set, --expect-holes N, ...
# The staged mesh files are passed to one `tinvalidate run`, which exits with the worst
# status (0 pass, 1 fail, 2 unreadable), so any failing mesh blocks the commit and the
# text report says why.
- id: tinvalidate
  name: tinvalidate mesh quality gate
  description: Topology-aware quality gate for triangulated terrain and bathymetry meshes.
  entry: tinvalidate run
  language: python
  # generated from the format registry (tinvalidate/io/formats.py: precommit_pattern)
  files: '(?i)(^|/)((fort\.14|fort\.grd)[^/]*|[^/]+\.(14|2dm|gr3|grd|inp|med|mesh|msh|nc|nc4|node|obj|off|ply|selafin|slf|srf|stl|vtk|vtu|xdmf|xmf))$'
  types: [file]
  pass_filenames: true
  require_serial: true
