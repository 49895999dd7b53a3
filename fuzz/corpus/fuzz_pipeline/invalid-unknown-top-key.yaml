# expect-error: invalid-unknown-top-key.yaml:7:1 unknown key 'recrod'; did you mean 'record'\?; valid keys: amflow, name
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10 }
recrod: [src.out]
