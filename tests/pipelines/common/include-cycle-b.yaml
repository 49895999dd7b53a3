# Includes the file that includes it (see invalid-include-cycle.yaml).
amflow: 2
include: [../invalid-include-cycle.yaml]
