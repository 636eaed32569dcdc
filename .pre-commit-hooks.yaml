# Lint rpllearn spec projects in other repositories' CI:
#   - repo: <this repository>
#     rev: v0.1.0
#     hooks: [{id: rpllearn-validate, args: [specs/]}]
- id: rpllearn-validate
  name: rpllearn validate
  description: Validate rpllearn spec documents (located errors, exit 2 on invalid specs).
  entry: rpllearn validate
  language: python
  files: \.ya?ml$
  pass_filenames: false
