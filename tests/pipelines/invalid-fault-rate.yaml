# expect-error: invalid-fault-rate.yaml:12:11 faults.x.rate: rate is a probability per message \(per step for node faults\), in \(0, 1\], got 1.5
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
faults:
  x:
    input: dst.in
    kind: drop
    rate: 1.5
