# expect-error: invalid-record.yaml:7:10 record: node 'src' has no output 'outt'; did you mean 'out'\?; outputs: out
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10 }
record: [src.outt]
