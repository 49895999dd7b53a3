# Includes the file that includes it (see invalid-include-cycle.yaml).
amflow: 1
include: [../invalid-include-cycle.yaml]
