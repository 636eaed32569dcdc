# Lint rpllearn spec projects in another repository (see the README's "pre-commit" section):
#   - repo: <this repository>
#     rev: v0.1.0
#     hooks: [{id: rpllearn-validate}]
# pre-commit passes the changed YAML files; the hook validates, once each, the spec projects
# that hold them (a file's directory and the parents that hold rpllearn documents too) and
# skips YAML files outside every project. The environment is rpllearn's core install
# (pydantic, typer, rich, pyyaml, numpy, pint, jinja2, ruff): no torch, DuckDB or matplotlib.
- id: rpllearn-validate
  name: rpllearn validate
  description: Validate the rpllearn spec projects holding the changed YAML files (located errors, exit 2 on invalid specs).
  entry: rpllearn-validate-hook
  language: python
  files: \.ya?ml$
  pass_filenames: true
  require_serial: true
