# expect-error: invalid-include-missing.yaml:3:11 include: included file '.*common/nowhere.yaml' not found
amflow: 2
include: [common/nowhere.yaml]
nodes: {}
