# Several fault errors in one file: every one is reported at once
# (tests/test_faults.cpp checks them all).
# expect-error: invalid-faults-several.yaml:12:11 faults.a.kind: unknown fault kind 'dorp'
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
faults:
  a:
    kind: dorp
    input: dst.in
    window: [1, 2]
  b:
    input: dts.in
    kind: drop
    rate: 0.5
  c:
    node: src
    kind: overrun
    duration: -0.1
    window: [2, 1]
  d:
    output: src.out
    kind: delay
    delay: 0.1
