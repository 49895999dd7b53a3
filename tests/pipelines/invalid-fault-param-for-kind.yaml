# expect-error: invalid-fault-param-for-kind.yaml:12:5 faults.x.sigma: parameter 'sigma' does not apply to kind 'drop' \(it takes none\)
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
    sigma: 0.1
    window: [1, 2]
