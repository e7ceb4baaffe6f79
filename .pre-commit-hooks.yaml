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
  files: '(^|/)(fort\.(14|grd)[^/]*|[^/]+\.(14|grd|gr3|2dm|ply|obj|off|vtk|vtu|stl|msh|nc))$'
  types: [file]
  pass_filenames: true
  require_serial: true
