# expect-error: include-cycle-b.yaml:3:11 include: include cycle: invalid-include-cycle.yaml -> include-cycle-b.yaml -> invalid-include-cycle.yaml
amflow: 2
include: [common/include-cycle-b.yaml]
plugins: [testkit]
nodes:
  src: { type: counter, rate: 10 }
