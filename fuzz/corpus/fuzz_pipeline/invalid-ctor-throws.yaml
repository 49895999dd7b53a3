# expect-error: invalid-ctor-throws.yaml:6:3 node 'dev' \(type 'needs_hardware' from plugin 'broken_ctor_throws'\): constructor threw: serial device /dev/ttyACM7 not found
amflow: 2
plugins: [broken_ctor_throws]
clock: { duration: 1.0 }
nodes:
  dev: { type: needs_hardware }
