# expect-error: invalid-type-mismatch.yaml:7:46 type mismatch: output 'imu.imu' sends amflow.msgs.Imu but input 'dst.in' expects amflow.msgs.Scalar
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  imu: { type: imu_source, rate: 200 }
  dst: { type: sink, rate: 10, inputs: { in: imu.imu } }
