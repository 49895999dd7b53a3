# expect-error: invalid-input-unknown-node.yaml:7:46 nodes.dst.inputs.in: input 'dst.in' takes 'scr.out': no node named 'scr'; did you mean 'src'\?
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: scr.out } }
