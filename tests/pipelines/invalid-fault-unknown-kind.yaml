# expect-error: invalid-fault-unknown-kind.yaml:11:11 faults.x.kind: unknown fault kind 'dorp'; did you mean 'drop'\?; edge kinds: drop, delay, freeze, noise, spike, nonfinite, degrade, black; node kinds: throw, overrun
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
faults:
  x:
    input: dst.in
    kind: dorp
    window: [1, 2]
