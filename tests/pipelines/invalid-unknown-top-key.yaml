# expect-error: invalid-unknown-top-key.yaml:8:1 unknown key 'egdes'; did you mean 'edges'\?; valid keys: amflow, name
amflow: 1
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10 }
egdes:
  - src.out -> dst.in
