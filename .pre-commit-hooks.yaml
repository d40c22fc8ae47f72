# Hooks for pre-commit (https://pre-commit.com).  Use them from another repository with
#
#   repos:
#     - repo: <this project's URL>
#       rev: <tag or commit>
#       hooks:
#         - id: bgconvert-validate
#         - id: bgconvert-verify        # optional; runs with `pre-commit run --hook-stage manual`
#           args: [--targets, "python,octave"]
#
# Both hooks receive every staged .xml/.json file and skip, silently, those that are not
# bond graphs (no <bondgraph> XML root, no "bondgraph" JSON key); a file that does not even
# parse counts as a bond graph when its first 4 KB mention `<bondgraph` or `"bondgraph"`.
# They print one `file:line:col: message` line per problem and exit 1 on any problem.
- id: bgconvert-validate
  name: bgconvert validate (schema, semantics, causality)
  description: Check bond-graph models against FORMAT.md and assign causality; causal conflicts fail.
  entry: bgconvert hook-validate
  language: python
  files: \.(xml|json)$
  types: [file]
- id: bgconvert-verify
  name: bgconvert verify (emit, run and compare every target)
  description: Emit every target for the changed models, run each with its tool and compare with a reference simulation. Slow, and needs the targets' tools (octave, rumoca, ...); pick them with args [--targets, LIST].
  entry: bgconvert hook-verify
  language: python
  files: \.(xml|json)$
  types: [file]
  require_serial: true
  stages: [manual]
