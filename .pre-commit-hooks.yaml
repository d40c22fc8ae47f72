# Hooks for pre-commit (https://pre-commit.com).  Use them from another repository with
#
#   repos:
#     - repo: <this project's URL>
#       rev: <tag or commit>
#       hooks:
#         - id: bgconvert-validate
#         - id: bgconvert-verify
#
# bgconvert-validate runs on every commit: the same check as `bgconvert validate` and every
# `--to` target (the format, parameter values, causality, the equations).
# bgconvert-verify is in the manual stage (it runs every target's tool, which takes seconds
# per model): run it with `pre-commit run --hook-stage manual bgconvert-verify --all-files`.
# The two hooks share one environment, which installs rumoca, so bgconvert-verify's default
# targets (python, modelica, modelica-equations) need nothing else; octave and matlab need
# octave-cli and fmu needs gcc on the machine: add them with
# args: [--targets, "python,modelica,octave,fmu"].
#
# Both hooks receive every staged .xml/.json file and skip, silently, those that are not
# bond graphs (no <bondgraph> XML root, no "bondgraph" JSON key); a file that does not even
# parse counts as a bond graph when its first 4 KB mention `<bondgraph` or `"bondgraph"`.
# They print one `file:line:col: message` line per problem and exit 1 on any problem.
- id: bgconvert-validate
  name: bgconvert validate (format, values, causality, equations)
  description: Check bond-graph models exactly as `bgconvert validate` and every conversion do; a file that passes converts to every target.
  entry: bgconvert hook-validate
  language: python
  # The verify hook's dependencies too: pre-commit then builds one environment for both.
  additional_dependencies: ["rumoca>=0.10"]
  files: \.(xml|json)$
  types: [file]
- id: bgconvert-verify
  name: bgconvert verify (emit, run and compare targets)
  description: Emit the changed models to python, modelica and modelica-equations (or the targets given with args [--targets, LIST]), run each in its own tool and compare it with a reference simulation. Manual stage.
  entry: bgconvert hook-verify
  language: python
  additional_dependencies: ["rumoca>=0.10"]
  files: \.(xml|json)$
  types: [file]
  require_serial: true
  stages: [manual]
